"""What each verdict row says besides its criteria: the run's numbers that explain it (with
units, and what was measured), one function per claim (:data:`CONTEXT`, by claim key).

A function reads what it can: a part or number the run does not have is left out of the text,
never a reason for the row's status (the status is the criteria's and the guards', decided in
:mod:`.verdicts`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .numbers import num
from .readings import (
    ARENA_METRIC,
    HEAVY_LEG_SHARE,
    HYP2_WINDOW,
    Missing,
    arena_cell,
    causal_cells,
    hyp2_window_ms,
    resolve,
)

__all__ = ["CONTEXT"]


def _get(results, path: str):
    """The object at ``path``, or None where the run does not have it."""
    try:
        return resolve(results, path)
    except Missing:
        return None


def _join(parts) -> str:
    return "; ".join(p for p in parts if p)


def _pct(x: float) -> str:
    return num(100 * x, "%")


def _eq2(r) -> str:
    robots = _get(r, "robots")
    lb = _get(r, "cases.locked_biped")
    return _join([
        f"on {robots.postures} robot postures" if robots is not None else "",
        (f"a welded MuJoCo biped and one body with its locked inertia agree to "
         f"{num(lb.metrics.weld_vs_single_pos_mm, 'mm')}") if lb is not None else "",
    ])  # fmt: skip


def _impacts(r) -> str:
    d = _get(r, "cases.drops_section5")
    hd = _get(r, "cases.humanoid_drop")
    rb = _get(r, "cases.rocking_biped")
    return _join([
        (f"{int(d.metrics.impacts)} drops under near-rigid contact (MuJoCo profile "
         f"`{d.profile}`), mean error {_pct(d.metrics.loss_rel_err_eq27_mean)}"),
        f"within {_pct(hd.metrics.loss_rel_err_eq27_max)} on a welded TALOS" if hd else "",
        (f"energy after each of a rocking biped's impacts within "
         f"{_pct(rb.metrics.energy_after_rel_err_max)}") if rb else "",
    ])  # fmt: skip


def _theorem1(r) -> str:
    m = _get(r, "cases.heel_to_toe").metrics
    conv = _get(r, "convergence")
    k = conv.checks.trail_shrinks_along_a if conv is not None else None
    return _join([
        (f"{num(m.trail_max_mm, 'mm')} over a {num(m.trail_length_ref_mm, 'mm', 3)} roll, "
         "MuJoCo near-rigid contact"),
        f"the reduced model conserves energy to {num(m.reduced_energy_drift_rel)}",
        (f"the deviation falls to {num(100 * k.value, '%')} of its coarsest value as MuJoCo's "
         "contact stiffens") if k is not None else "",
    ])  # fmt: skip


def _hyp2(r) -> str:
    hd = _get(r, "cases.humanoid_drop")
    m, df = hd.metrics, hd.impacts
    window = ""
    if df is not None and HYP2_WINDOW in df:
        lo, hi = hyp2_window_ms(hd)
        window = (f" (the striking foot's contact dissipation from the energy ledger, over "
                  f"{num(lo, 'ms')} to {num(hi, 'ms')} from the last state before the contact: "
                  "to that foot's first normal-force minimum)")  # fmt: skip
    mixed = ""
    if df is not None and {"joints", "rel_err_eq27"} <= set(df.columns):
        servo = df[df["joints"] != "weld"]
        if len(servo):
            mixed = (f"against the KE + PE drop over 4 contact time constants, which also holds "
                     f"the servos' work (up to {_pct(m.servo_actuator_share_max)} of it over "
                     f"the contact's window), Eq. 27 over-predicts by up to "
                     f"{_pct(float(servo['rel_err_eq27'].max()))}")  # fmt: skip
    return _join([
        (f"with servo-held joints Eq. 27 over-predicts MuJoCo's contact dissipation by up to "
         f"{_pct(m.contact_rel_err_eq27_servo_max)}{window}; Eq. 17 (joints free) is within "
         f"{_pct(m.contact_rel_err_eq17_servo_max)}"),
        mixed,
        (f"the same impacts run again with every joint locked from the strike (equality "
         f"constraints switched on): Eq. 27 within {_pct(m.contact_rel_err_eq27_locked_max)}; "
         f"welded: within {_pct(m.contact_rel_err_eq27_max)}"),
    ])  # fmt: skip


def _hyp5(r) -> str:
    energy = sorted(_get(r, "walking.impact_energy"), key=lambda e: e.leg_mass_fraction)
    lo, hi = energy[0], energy[-1]
    wf = _get(r, "study_walking_fidelity")
    return _join([
        "against the striking sole's contact dissipation (energy ledger, to its first "
        "normal-force minimum), Eq. 27 on the locked inertia is off by "
        + ", ".join(f"{_pct(e.eq27_contact_rel_err)} with legs at {_pct(e.leg_mass_fraction)} "
                    f"({num(e.mujoco_contact_window_ms, 'ms')})" for e in energy)
        + " of the mass"
        + (", already at the lightest legs: most of the miss is not the legs' mass (the joints "
           "are servo-held, not locked: hypothesis 2's row)"
           if abs(lo.eq27_contact_rel_err) > 0.03 else ""),
        (f"reading hypothesis 2 as every joint locking: within "
         f"{_pct(abs(lo.every_joint_locks_rel_err))} at {_pct(lo.leg_mass_fraction)}, "
         f"{_pct(abs(hi.every_joint_locks_rel_err))} at {_pct(hi.leg_mass_fraction)}"),
        _hyp5_mixed(energy),
        (f"the causal step-time error is {num(wf.step_time_ratio_heavy_light_legs)}x larger "
         f"with legs at {_pct(wf.heavy_leg_share)} than at {_pct(wf.light_leg_share)} (walking "
         "fidelity study)") if wf is not None else "",
    ])  # fmt: skip


def _hyp5_mixed(energy) -> str:
    """The KE + PE drop over 3 ms (the servos' work included), which the criterion does not
    read, beside the contact dissipation it reads: how much the window and the servos add."""
    vals = [(e.leg_mass_fraction, e.eq27_missed_share) for e in energy]
    if not all(x is not None and np.isfinite(x) for _, x in vals):
        return ""
    return ("against MuJoCo's KE + PE drop over 3 ms instead (the servos' work included; not "
            "the criterion) Eq. 27 misses "
            + ", ".join(f"{_pct(x)} at {_pct(f)}" for f, x in vals))  # fmt: skip


def _prediction(r) -> str:
    walking = _get(r, "walking")
    cells = causal_cells(walking.skill)
    k = cells["skill_same_foot"].astype(float)
    wins = cells[k > 0]
    steady = cells[cells["case"] == "steady"]
    failed = walking.checks.causal_steps_failed.value
    return _join([
        (f"the model beats persistence in {len(wins)} of {len(cells)} (case, metric) cells and "
         f"in {int((steady['skill_same_foot'] > 0).sum())} of {len(steady)} on the steady gait"),
        ("where it wins: " + ", ".join(f"{w.metric} on {w.case}" for w in wins.itertuples())
         if len(wins) else ""),
        f"{num(failed)} predicted steps failed",
    ])  # fmt: skip


def _humanoid(r) -> str:
    g1 = _get(r, "g1_walking")
    red = g1.reduced
    b = red.side_by_side.set_index("metric") if red is not None else None

    def row(metric, unit):
        x = b.loc[metric]
        t = x.get("talos_model", np.nan)
        return (f"G1 {num(x['g1_model'], unit)}" + (f", TALOS {num(t, unit)}" if t == t else "")
                + f" (the biped's {num(x['biped_model'], unit)})")  # fmt: skip

    parts = [f"G1 walks {g1.steps_walked} steps at {num(g1.gait.speed_m_s, 'm/s')} in MuJoCo"]
    if b is not None:
        parts += [
            "whole robot locked at each strike (Eq. 2)",
            (f"the biped's own reduced model: trail {num(b.loc['trail_rms_mm', 'biped_model'], 'mm')}"
             f", step time {num(b.loc['step_time_ms', 'biped_model'], 'ms')}"),
            "post-impact CoM velocity " + row("vcom_post_mm_s", "mm/s"),
            ("G1's upper body turns about its servo-held stance hip: the whole robot is not one "
             "rigid body during the step"),
        ]  # fmt: skip
        if red.talos is None:
            parts.append(f"TALOS not compared ({red.talos_steps} steps, {red.talos_stop})")
    return _join(parts)


def _gait(r) -> str:
    walking = _get(r, "walking")
    h = walking.tables.turn_geo["heading_mj_deg"].dropna()
    geo = walking.geometry
    e31 = walking.checks.step_length_eq31_vs_mujoco
    return _join([
        f"over a {num(h.max() - h.min() if len(h) else 0.0, 'deg')} turn",
        (f"on the steady gait within {num(geo.err29_max_abs_deg, 'deg')}"
         if geo is not None else ""),
        (f"Eq. 31's step length within {num(1e3 * e31.value, 'mm')} of MuJoCo's (steady gait; "
         "a test shows it is not an identity)"),
    ])  # fmt: skip


def _design(r) -> str:
    s5 = _get(r, "section5")
    o, paper = s5.optimum, s5.paper_optimum
    parts = [
        (f"ours 2r_y = {num(o.width_m, 'm', 4)}, |w_init| = {num(o.speed_rad_s, 'rad/s', 4)}, "
         f"d = {num(o.d_fast_m, 'm')} (reference integrator {num(o.d_reference_m, 'm')}), beside "
         f"the paper's 2r_y = {paper[0]} m, |w_init| = {paper[1]} rad/s, d = 0"),
        ("reproduced: d = 0 at an interior optimum of the sweep and optimiser, confirmed in "
         "MuJoCo; fitted, not predicted: the paper's two numbers, matched only by fitting "
         "gamma's roll and beta at each pitch (two free parameters to two numbers)"),
    ]  # fmt: skip
    rob = _get(r, "study_section5_robustness")
    if rob is not None:
        rng = rob.family_converged_pitch_range_deg
        mins = rob.family_no_solution_residual_min_m
        parts.append(
            f"the fitted family converges at {rob.family_converged} of {rob.family_pitches} "
            "pitches" + (f" ({rng[0]:g} to {rng[1]:g} deg)" if rng else "")
            + f"; no solution at {rob.family_no_solution} (no sign change of the residual over "
            "the searched set" + (f", its minimum {num(1e3 * min(mins), 'mm')} to "
                                  f"{num(1e3 * max(mins), 'mm', 3)}" if mins else "")
            + f"); the solver failed at {rob.family_solver_failed}"
        )  # fmt: skip
    return _join(parts)


def _interval(row, unit: str) -> str:
    return (f"{num(row['error'], unit, 3)} [{num(row['error_ci_low'], '', 3)}, "
            f"{num(row['error_ci_high'], '', 3)}]")  # fmt: skip


def _alip_heavy_legs(r) -> str:
    arena = _get(r, "arena")
    b = arena.leaderboard
    one = b[(b["mode"] == "one-step") & (b["robot"] == "biped") & (b["metric"] == ARENA_METRIC)]
    shares = sorted({float(x) for x in one["leg_share"].dropna() if x >= HEAVY_LEG_SHARE - 1e-12})
    parts = []
    for sh in shares:
        for case in sorted(set(one.loc[one["leg_share"].astype(float) == sh, "case"])):
            try:
                a, lip = (
                    arena_cell(b, m, ARENA_METRIC, "biped", case, sh) for m in ("alip", "lip")
                )
            except Missing:
                continue
            fails = ", ".join(f"{n} failed {int(x['failures'])} of {int(x['scored_steps'])} steps"
                              for n, x in (("ALIP", a), ("LIP", lip)) if x["failures"])  # fmt: skip
            parts.append(f"{case}, legs {num(100 * sh, '%')}: ALIP {_interval(a, 'mm/s')}, LIP "
                         f"{_interval(lip, 'mm/s')} over {int(a['repeats'])} repeats"
                         + (f" ({fails})" if fails else ""))  # fmt: skip
    parts.append(
        f"{arena.logs} stored logs, mean over the seeded repeats [95 % bootstrap interval]"
    )
    return _join(parts)


#: claim key -> its context text from a run's results
CONTEXT: dict[str, Callable] = {
    "eq2": _eq2,
    "impacts": _impacts,
    "theorem1": _theorem1,
    "hyp2": _hyp2,
    "hyp5": _hyp5,
    "prediction": _prediction,
    "humanoid": _humanoid,
    "gait": _gait,
    "design": _design,
    "alip_heavy_legs": _alip_heavy_legs,
}
