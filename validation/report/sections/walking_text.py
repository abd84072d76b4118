"""The walking section's prose (:mod:`.walking`): :func:`walking_text` and the paragraph
builders it joins (skill, impact energy, turn, closed loop, fidelity grid), from the typed result
of the walking study (:class:`validation.experiments.walking.study_result.WalkingResult`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...experiments.walking.result_tables import WalkingTables
from ...experiments.walking.study import MAIN_FRACTION, WalkingStudy
from ...experiments.walking.study_result import WalkingResult

__all__ = ["walking_text", "same_timing_text", "window_text"]


def walking_text(res: WalkingResult, *, t_strip: float) -> str:
    """The section's text (``t_strip``: the time the rendered strip took, s)."""
    study, tabs, summ = res.study, res.tables, res.gait
    run, tn, tc = study.main, tabs.tn, tabs.tc
    fmin, fmax = min(study.runs), max(study.runs)
    e_ratio = res.impact_energy_error_ratio
    w = study.wall
    design = run.walker.design
    a_, b_, c_ = design.foot_semi_axes
    g = res.geometry
    shares = ", ".join(f"{100 * f:g} %" for f in sorted(study.runs))
    ctrl = res.control_no_push_off
    ctrl_txt = (
        f" Without push-off (control run, {100 * fmin:g} % legs) the one-step trail error "
        f"drops to {ctrl.trail_rms_mm:.2f} mm and the step-time error to "
        f"{ctrl.step_time_err_ms:+.1f} ms: at small leg shares what is left is the "
        "push-off, a change of the body's shape that a torque on a rigid body can only "
        "stand in for."
        if ctrl
        else ""
    )
    return (
        f"A full MuJoCo multibody biped ({design.total_mass:g} kg, legs 0.8 m, ellipsoidal "
        f"soles {list(design.foot_semi_axes)} m: roll radius b^2/c = {b_ * b_ / c_:.3f} m, "
        f"pitch radius a^2/c = {a_ * a_ / c_:.2f} m; contact profile `{design.profile}`) walks "
        "on flat ground with the controller of `mujoco_models/walkers/controller.py` (phase machine "
        "on foot contacts, stance leg locked by stiff servos, torso pitch held by the stance hip, "
        "Kuo/Raibert foot placement, ankle push-off; see `docs/walking.md`). "
        f"With the legs {100 * MAIN_FRACTION:g} % of the mass it walked "
        f"{summ.steps_without_fall} steps (stop: {summ.stop_reason}). After "
        f"{study.warmup} warm-up steps: step period {summ.period_s:.3f} s "
        f"(sd {1e3 * summ.period_std_s:.1f} ms), step length {summ.step_length_m:.3f} m, "
        f"step width {summ.step_width_m:.3f} m, speed {summ.speed_m_s:.3f} m/s, heading "
        f"{summ.heading_error_deg:+.2f} deg off the commanded one (drift "
        f"{summ.heading_drift_deg_per_stride:+.3f} deg per stride, lateral deviation "
        f"{1e3 * summ.lateral_deviation_m:+.1f} mm over {summ.distance_m:.2f} m). "
        f"Every leg share of the fidelity study ({shares}) walks with the same controller "
        "parameters (the swing gains scale with each joint's inertia).\n\n"
        "The reduced model of each step (one-step-ahead: from MuJoCo's pre-impact state; Eq. 27 on "
        "the locked inertia at the configuration of impact, Theorem 1 rolling without spin, "
        "push-off as an external torque about the ankle axis) predicts the contact trail within "
        f"{tn['trail_rms_mm'].mean():.2f} mm RMS (mean over the steps; "
        f"{tc['trail_rms_mm'].mean():.2f} mm with the swing leg compensated by its measured hip "
        f"wrench), the post-impact rolling axis within {100 * tn['w_plus_rel_err'].mean():.2f} % "
        f"and the step time within {1e3 * tn['step_time_err_s'].abs().mean():.1f} ms. Eq. 27 "
        "gets the energy lost by the locked-equivalent motion "
        f"({tn['energy_lost_pred_J'].mean():.3f} J against "
        f"{tn['energy_lost_mj_locked_J'].mean():.3f} J) but MuJoCo loses "
        f"{tn['energy_lost_mj_J'].mean():.3f} J: the rest is the swing leg's own kinetic energy "
        f"({100 * tn['relative_ke_share'].mean():.0f} % of the total before the strike; hypotheses "
        f"2 and 5). That error grows {e_ratio:.1f}x from {100 * fmin:g} % to {100 * fmax:g} % "
        f"legs.{ctrl_txt} These are *input replay* numbers (the landing foot, the push-off torque "
        "and the hip wrench are read from MuJoCo during the step): a diagnostic, not a "
        "prediction.\n\n" + _skill_text(tabs) + _energy_text(tabs) + "\n\n"
        f"Walking directions (steps after the warm-up): Eq. 29 from the reduced rolling axes is "
        f"within {g.err29_max_abs_deg:.2f} deg of MuJoCo's heading (the CoM's displacement over "
        f"two steps), Eq. 30 within {g.err30_max_abs_deg:.2f} deg (Eq. 30 also needs the two "
        "steps' pitch rates to be equal, which the gait reaches only slowly after its start). "
        "On the steady gait the heading moves by less than a degree, so this has little power; "
        + _turn_text(tabs)
        + f" Eq. 31's step length (midpoints of the axis crossings) is "
        f"{g.step_length_eq31_m:.4f} m against {g.step_length_mj_m:.4f} m measured. It "
        "is not an identity of the contacts: rotating every axis by a random 5 deg moves it by "
        "12 mm (`tests/validation/experiments/test_walking_prediction.py`), so its 3 mm check "
        "(tightened from 10 mm) "
        "can fail. The causal predictor's landing point is the test of the foot placement.\n\n"
        + _closed_loop_text(study, tabs)
        + "\n\n"
        + _grid_text(tabs)
        + "\n\n"
        f"Runtime: MuJoCo walks {w.get('mujoco_s', 0):.1f} s, reduced predictions "
        f"{w.get('reduced_s', 0):.1f} s, control experiment {w.get('control_s', 0):.1f} s, strip "
        f"{t_strip:.1f} s, causal predictor, closed loop and cases {w.get('cases_s', 0):.1f} s, "
        f"fidelity grid and attribution {w.get('grid_s', 0):.1f} s. Trimmed for time: "
        "the replay's two extra push-off readings, the no-push-off control run, the input "
        "replay on every case but the turn, the 10 % share (now a grid point); cases walk 8 + 10 "
        "steps (the turn 8 + 20, for its 20 deg), closed loops 6 steps (10 on the steady gait), "
        "grid points 6 + 3 (the 30 % / default / 0 point is the steady case)."
    )


def _exit_text(r) -> str:
    out = r.first_step_out
    return "never out" if out is None or out != out else f"out after {r.steps_in_band}"


def _closed_loop_text(study: WalkingStudy, tabs: WalkingTables) -> str:
    d, b, a = tabs.divergence, tabs.bands, tabs.attribution
    if not len(d):
        return ""
    parts = []
    for case in dict.fromkeys(d["case"]):
        dc = d[d["case"] == case]
        bc = b[b["case"] == case].set_index("metric")
        exits = ", ".join(f"{m} {_exit_text(r)}" for m, r in bc.iterrows())
        parts.append(
            f"{case} ({len(dc)} steps, {bc['status'].iloc[0]}): step time "
            f"{dc['step_time_ms'].iloc[0]:.1f} ms at the first step, "
            f"{dc['step_time_ms'].iloc[1:].mean():.0f} ms mean after; trail "
            f"{dc['trail_rms_mm'].mean():.0f} mm; post-impact CoM velocity "
            f"{dc['vcom_post_mm_s'].iloc[1:].mean():.0f} mm/s; steps in band: {exits}"
        )
    att = attribution_text(a, study.warmup + 1)
    return (
        "**Closed-loop reduced walker** (`reduced_model/walking/closed_loop.py`: the same laws drive "
        "the hybrid reduced model, rolling, Eq. 27 impacts and foot switches, from one MuJoCo "
        "heel-strike state; each next configuration from the laws' swing pose with the torso "
        "re-uprighted through the stance hip pitch, the locked body's momentum carried; errors "
        "against MuJoCo's step of the same index; bands in the code with their reasons): "
        + "; ".join(parts)
        + "."
        + att
        + closed_loop_wins_text(tabs.skill)
    )


def closed_loop_wins_text(sk: pd.DataFrame) -> str:
    """How often the closed loop beats persistence in the skill table's (case, metric) cells."""
    cl = sk[sk["predictor"] == "closed loop"] if len(sk) else sk
    cl = cl[np.isfinite(cl["skill_same_foot"])] if len(cl) else cl
    if not len(cl):
        return ""
    wins = cl[cl["skill_same_foot"] > 0]
    which = ": " + ", ".join(f"{r.case}/{r.metric}" for r in wins.itertuples()) if len(wins) else ""
    return (
        f" Against persistence the closed loop wins {len(wins)} of {len(cl)} (case, metric) "
        f"cells{which}; it is told only the start, the baselines every measured step before k."
    )


def _grid_text(tabs: WalkingTables) -> str:
    gp, gs = tabs.grid_points, tabs.grid_skill
    if not len(gp):
        return ""
    wide = gp[gp["sole_roll_radius_m"] > 0.2]
    c = gs[gs["predictor"].str.startswith("causal")]
    cl = gs[gs["predictor"] == "closed loop"]

    def mean(t, m, col="model"):
        return float(t.loc[t["metric"] == m, col].mean())

    by = c.groupby(["torso_com_height_m", "metric"])["model"].mean()
    return (
        f"**Fidelity grid** ({len(gp)} points: legs "
        f"{sorted(gp['leg_share'].unique().tolist())}, sole roll "
        f"radius b^2/c {sorted(gp['sole_roll_radius_m'].round(3).unique().tolist())} m, torso CoM "
        f"{sorted(gp['torso_com_height_m'].unique().tolist())} m above the hip axis; "
        f"{int(gp['walked'].sum())} of {len(gp)} walk). The wide sole's contact trail bends "
        f"sideways by {wide['trail_lateral_mm'].min():.1f}-{wide['trail_lateral_mm'].max():.1f} "
        f"mm per step (default sole "
        f"{gp.loc[gp['sole_roll_radius_m'] < 0.2, 'trail_lateral_mm'].mean():.1f} mm). "
        f"Causal predictor, mean over the grid: step time {mean(c, 'step_time_ms'):.1f} ms, trail "
        f"{mean(c, 'trail_rms_mm'):.1f} mm, landing {mean(c, 'landing_mm'):.0f} mm; closed loop: "
        f"{mean(cl, 'step_time_ms'):.0f} ms, {mean(cl, 'trail_rms_mm'):.0f} mm, "
        f"{mean(cl, 'landing_mm'):.0f} mm. Where it degrades: the torso CoM above the hip (the "
        "torso's turning relative to the stance leg now moves mass the locked body does not "
        f"move): causal trail {by.get((0.0, 'trail_rms_mm'), float('nan')):.1f} -> "
        f"{by.get((max(gp['torso_com_height_m']), 'trail_rms_mm'), float('nan')):.1f} mm and step "
        f"time {by.get((0.0, 'step_time_ms'), float('nan')):.1f} -> "
        f"{by.get((max(gp['torso_com_height_m']), 'step_time_ms'), float('nan')):.1f} ms; the wide "
        "sole worsens the step time and the post-impact rotation. Persistence (same-foot step) "
        f"beats the model at {int((gs['skill_same_foot'] <= 0).sum())} of {len(gs)} (point, "
        f"predictor, metric) cells; the model wins {int((gs['skill_same_foot'] > 0).sum())} "
        "(the causal step time or post-impact CoM velocity at a few points)."
    )


#: a part of the closed loop's strike state -> (its words, the assumption that taking the part
#: from MuJoCo tests)
ATTRIBUTION_PARTS = {
    "closed loop, momentum from MuJoCo": (
        "MuJoCo's momentum", "the locked body's momentum carried through Eq. 27"),
    "closed loop, new swing leg from MuJoCo": (
        "MuJoCo's new swing leg", "the swing leg's pose after the switch"),
    "closed loop, stance foot pose from MuJoCo": (
        "MuJoCo's stance foot pose", "the stance foot's pose at the strike"),
    "closed loop, new stance leg from MuJoCo": (
        "MuJoCo's landing (new stance) leg",
        "the massless, perfectly tracked swing foot at the laws' landing point"),
}  # fmt: skip


def attribution_text(a: pd.DataFrame, step: int) -> str:
    """Which part of the closed loop's strike state, taken from MuJoCo, removes most of its
    step-time error at step ``step`` (the attribution table: one row per state at strike
    ``k + 1``); the sentence names the part with the smallest remaining error."""
    if not len(a) or "step_time_err_ms" not in a:
        return ""
    e = a.set_index("state at strike k+1")["step_time_err_ms"]
    if "closed loop" not in e:
        return ""
    parts = {k: float(e[k]) for k in ATTRIBUTION_PARTS if k in e and np.isfinite(e[k])}
    if not parts:
        return ""
    best = min(parts, key=lambda k: abs(parts[k]))
    own = float(e["closed loop"])
    listed = ", ".join(f"{ATTRIBUTION_PARTS[k][0]} {v:+.1f} ms" for k, v in parts.items())
    if abs(parts[best]) < 0.5 * abs(own):
        verdict = (
            f"The assumption that breaks is {ATTRIBUTION_PARTS[best][1]}: taking "
            f"{ATTRIBUTION_PARTS[best][0]} alone removes {1 - abs(parts[best]) / abs(own):.0%} of "
            "the error; the other parts leave most of it."
        )
    else:
        verdict = (
            "No single part removes half of the error: the miss is not one assumption's."
        )
    return (
        f" Which assumption breaks (step {step} predicted from the closed loop's strike state, "
        f"one part at a time from MuJoCo): the closed loop's own state gives {own:+.1f} ms; "
        f"{listed}. {verdict}"
    )


def losing_margin_text(sk: pd.DataFrame, pred: str) -> str:
    """How far the model is from persistence where it loses, per case: its mean landing and
    next-strike CoM-velocity errors against the same-foot step's (both read from the skill
    table)."""
    bits = []
    for case in dict.fromkeys(sk["case"]):
        for m, what, unit in (("landing_mm", "landing point", "mm"),
                              ("vcom_next_mm_s", "CoM velocity at the next strike", "mm/s")):  # fmt: skip
            r = _row(sk, case, pred, m)
            if r is None or not np.isfinite(r["model"]) or not r["same_foot"] > 0:
                continue
            if r["skill_same_foot"] <= 0:
                bits.append(
                    f"{case}: {what} {r['model']:.3g} {unit} against {r['same_foot']:.3g} "
                    f"({r['model'] / r['same_foot']:.1f}x)"
                )
    if not bits:
        return ""
    return (
        "Where it loses to persistence, the model's mean miss against the same-foot step's is "
        + "; ".join(bits)
        + ": a periodic gait is predicted best by its own last period, and the reduced model "
        "leaves out the push-off's energy and the swing foot's mass. "
    )


def _row(sk, case, pred, metric):
    t = sk[(sk["case"] == case) & (sk["predictor"] == pred) & (sk["metric"] == metric)]
    return None if not len(t) else t.iloc[0]


def _skill_text(tabs: WalkingTables) -> str:
    sk = tabs.skill
    if not len(sk):
        return ""
    pred = "causal, push-off none, lag"
    parts = []
    for case in dict.fromkeys(sk["case"]):
        bits = []
        for m in ("step_time_ms", "trail_rms_mm", "landing_mm", "vcom_next_mm_s"):
            r = _row(sk, case, pred, m)
            if r is None:
                continue
            bits.append(
                f"{m} {r['model']:.3g} against {r['same_foot']:.3g} (skill {r['skill_same_foot']:+.2f})"
            )
        parts.append(f"{case}: " + ", ".join(bits))
    beats = sk[(sk["predictor"] == pred) & (sk["skill_same_foot"] > 0)]
    loses = sk[(sk["predictor"] == pred) & (sk["skill_same_foot"] <= 0)]
    return (
        "**Causal one-step predictor** (from MuJoCo's state at heel strike k only; the "
        "controller's foot placement, swing path and push-off laws evaluated on the reduced "
        "model's state, `reduced_model/walking/causal.py`; push-off left out, its servo-torque "
        "reading is an order of magnitude too strong) against the previous same-foot step "
        "(model error against baseline error, skill = 1 - e_model / e_baseline): "
        + "; ".join(parts)
        + f". The model beats persistence in {len(beats)} of {len(beats) + len(loses)} "
        "(case, metric) pairs: "
        + ", ".join(f"{r.case}/{r.metric}" for r in beats.itertuples())
        + ". "
        + losing_margin_text(sk, pred)
        + same_timing_text(sk, pred)
        + window_text(getattr(tabs, "window_skill", None), pred)
    )


def window_text(ws, pred: str, metric: str = "step_time_ms") -> str:
    """``metric``'s skill against persistence in each window declared with each case (the
    windows' table, :func:`validation.experiments.walking.gait_cases.window_skill`)."""
    if ws is None or not len(ws):
        return ""
    t = ws[(ws["predictor"] == pred) & (ws["metric"] == metric)]
    parts = []
    for case in dict.fromkeys(t["case"]):
        rows = t[t["case"] == case]
        if len(rows) < 2:
            continue
        parts.append(f"{case}: " + ", ".join(
            f"{r.window} {r.skill_same_foot:+.2f} ({r.steps} steps)" if r.steps else
            f"{r.window} no compared step" for r in rows.itertuples()))  # fmt: skip
    if not parts:
        return ""
    return (
        f"Per window declared with its case before the run, the {metric} skill against "
        "persistence is " + "; ".join(parts) + ". "
    )


def same_timing_text(sk, pred: str) -> str:
    """The post-impact metrics against the baseline that knows what the model knows (MuJoCo's
    pre-impact state at strike k plus the same foot's last impact jump), per case."""
    if "skill_same_timing" not in sk:
        return ""
    bits = []
    for case in dict.fromkeys(sk["case"]):
        for m, what in (("vcom_post_mm_s", "post-impact CoM velocity"),
                        ("w_post_mrad_s", "stance shank's post-impact angular velocity")):  # fmt: skip
            r = _row(sk, case, pred, m)
            if r is None or not np.isfinite(r["skill_same_timing"]):
                continue
            bits.append(
                f"{case}: {what} {r['model']:.3g} against {r['same_timing']:.3g} "
                f"(skill {r['skill_same_timing']:+.2f}; against persistence "
                f"{r['skill_same_foot']:+.2f})"
            )
    if not bits:
        return ""
    return (
        "Persistence copies the quantities after impact k from step k - 2, while the model "
        "starts 0.5 ms before impact k; the baseline of the same timing and information "
        "(MuJoCo's value just before strike k plus the same foot's last impact jump) scores: "
        + "; ".join(bits)
        + ". "
    )


def _energy_text(tabs: WalkingTables) -> str:
    e = tabs.energy
    if not len(e):
        return ""
    rows = "; ".join(
        f"{100 * r.leg_mass_fraction:g} % legs: Eq. 27 {r.eq27_locked_mechanism_J:.3f} J "
        f"(misses {100 * r.eq27_missed_share:.0f} %), every joint locking "
        f"{r.every_joint_locks_J:.3f} J, MuJoCo {r.mujoco_all_J:.3f} J"
        for r in e.itertuples()
    )
    contact = ""
    if "mujoco_contact_J" in e and e["mujoco_contact_J"].notna().all():
        contact = (
            " MuJoCo's number is the drop of KE + PE over 3 ms, which also holds the servos' "
            "work; the impact energy ledger (section 'Impact energy ledger') splits it: "
            + "; ".join(
                f"{100 * r.leg_mass_fraction:g} % legs: the striking sole's contact dissipates "
                f"{r.mujoco_contact_J:.3f} J over {r.mujoco_contact_window_ms:.1f} ms (to its "
                f"first normal-force minimum), the actuators' work {r.mujoco_actuators_J:+.3f} "
                f"J, Eq. 27 {100 * r.eq27_contact_rel_err:+.0f} % of the contact's"
                for r in e.itertuples()
            )
            + "."
        )
    return (
        "**Impact energy, hypothesis 2 in both readings** (the locked mechanism of Eq. 27; every "
        "joint locking at the impact = Eq. 27 plus the kinetic energy not in the locked motion): "
        + rows
        + ". Against the KE + PE drop the second reading is the closer one at every share; the "
        "first misses about half of it already with 1 % legs." + contact
    )


def _turn_text(tabs: WalkingTables) -> str:
    g = tabs.turn_geo
    if g is None or not len(g):
        return "no turn case was run."
    h = g["heading_mj_deg"].dropna()
    return (
        f"on the turn (heading command turning at 0.045 rad/s from 3 s) the measured heading spans "
        f"{h.max() - h.min():.1f} deg and Eq. 29 (rolling axes from Eq. 27 on MuJoCo's "
        f"pre-impact momentum) is within {g['err29_deg'].abs().max():.2f} deg of it, Eq. 30 "
        f"within {g['err30_deg'].abs().max():.2f} deg"
        + (
            " (this misses the 2 deg set beforehand as the bound for Eq. 29 on a turn: the "
            "heading prediction degrades while the heading changes)."
            if g["err29_deg"].abs().max() > 2.0
            else "."
        )
    )
