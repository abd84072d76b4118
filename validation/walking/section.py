"""The report's walking section (issue 6): runs the walking study (:mod:`validation.walking.study`),
draws its figures (:mod:`validation.figures.walking`) and returns a
:class:`validation.report.section.Section` with tables, checks and text. The pieces: the tables
(:func:`_tables`), the figures (:func:`_figures`), the summary numbers (:func:`_summary`), the
checks (:func:`_checks`) and the text (:func:`_text`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from validation.figures.walking import (
    fig_closed_loop,
    fig_fidelity,
    fig_fidelity_grid,
    fig_headings,
    fig_skill,
    fig_step_errors,
    fig_trails,
    render_strip,
)
from validation.report.section import Check, Section

from .closed_loop import BANDS
from .compare import comparison_table, geometry_table
from .study import (
    FREE,
    MAIN_FRACTION,
    ONE_STEP,
    ONE_STEP_COMP,
    PUSH_OFF_VARIANTS,
    WalkingStudy,
    control_table,
    fidelity_table,
    gait_summary,
    run_study,
    step_error_tables,
)

__all__ = ["walking_section"]


def walking_section(
    out_dir: Path,
    *,
    steps: int = 20,
    warmup: int = 10,
    progress: Callable[[str], None] | None = None,
    study: WalkingStudy | None = None,
    strip: bool = True,
) -> Section:
    """Run the walking study (or use ``study``) and write its figures into ``out_dir``."""
    t_all = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    study = study or run_study(steps=steps, warmup=warmup, progress=progress)
    say = progress or (lambda msg: None)
    summ = gait_summary(study.main, warmup=study.warmup)
    say("tables and figures")
    tabs = _tables(study)
    figs, t_strip = _figures(study, tabs, out, strip=strip, say=say)
    tabs.per_step.to_csv(out / "walking_steps.csv", index=False)
    tabs.fid.to_csv(out / "walking_fidelity.csv", index=False)
    tabs.geo.to_csv(out / "walking_geometry.csv", index=False)
    tabs.skill.to_csv(out / "walking_skill.csv", index=False)
    summary = _summary(study, tabs, summ, t_strip)
    sec = Section(
        "walking",
        "Walking (Section IV): MuJoCo gait against the reduced model",
        _text(study, tabs, summ, summary, steps=steps, t_strip=t_strip),
        _section_tables(tabs),
        figs,
        summary,
        _checks(study, tabs, summ, summary),
    )
    sec.wall_s = time.perf_counter() - t_all
    summary["wall_s"]["section_s"] = sec.wall_s
    return sec


# ----------------------------------------------------------------------------------------------
# tables
# ----------------------------------------------------------------------------------------------


@dataclass
class _Tables:
    """The section's tables: the main share's one-step comparisons (``tn`` not compensated,
    ``tc`` compensated), the per-step table, the gait geometry, the fidelity study, the push-off
    readings and the gait at every share; and the fidelity study's one-step rows by share."""

    tn: pd.DataFrame
    tc: pd.DataFrame
    per_step: pd.DataFrame
    geo: pd.DataFrame
    fid: pd.DataFrame
    po: pd.DataFrame
    summaries: pd.DataFrame
    skill: pd.DataFrame
    energy: pd.DataFrame
    turn_geo: pd.DataFrame | None
    divergence: pd.DataFrame  # closed loop, per case and step
    bands: pd.DataFrame  # closed loop, per case and metric: first step out of its band
    attribution: pd.DataFrame  # closed loop: which part of the foot switch breaks
    grid_points: pd.DataFrame
    grid_skill: pd.DataFrame

    @property
    def one_step_plain(self) -> pd.DataFrame:
        fs = self.fid[(self.fid["mode"] == "one_step")]
        return fs[~fs["compensated"]].set_index("leg_mass_fraction")

    @property
    def one_step_compensated(self) -> pd.DataFrame:
        fs = self.fid[(self.fid["mode"] == "one_step")]
        return fs[fs["compensated"]].set_index("leg_mass_fraction")

    @property
    def free_plain(self) -> pd.DataFrame:
        fid = self.fid
        return fid[(fid["mode"] == "free") & (~fid["compensated"])].set_index("leg_mass_fraction")


def _tables(study: WalkingStudy) -> _Tables:
    tn = study.table(MAIN_FRACTION, ONE_STEP)
    tc = study.table(MAIN_FRACTION, ONE_STEP_COMP)
    per_step = tn[
        [
            "step",
            "stance",
            "status",
            "step_time_mj_s",
            "step_time_pred_s",
            "step_time_err_s",
            "trail_rms_mm",
            "trail_max_mm",
            "trail_frechet_mm",
            "trail_length_mj_mm",
            "contact_err_mm",
            "w_plus_err_rad_s",
            "w_plus_rel_err",
            "vcom_plus_err_m_s",
            "energy_lost_mj_J",
            "energy_lost_mj_locked_J",
            "energy_lost_pred_J",
            "energy_lost_err_J",
            "relative_ke_share",
            "push_off_work_mj_J",
            "push_off_work_pred_J",
        ]
    ].copy()
    per_step["trail_rms_comp_mm"] = tc["trail_rms_mm"].to_numpy()
    per_step["step_time_err_comp_s"] = tc["step_time_err_s"].to_numpy()
    geo = geometry_table(study.main, study.predictions[(MAIN_FRACTION, ONE_STEP)])
    geo_cols = [
        "step",
        "foot",
        "heading_mj_deg",
        "heading29_deg",
        "heading30_deg",
        "err29_deg",
        "err30_deg",
        "err29_deg_mjaxes",
        "err30_deg_mjaxes",
        "p_x_m",
        "p_y_m",
        "pbar_x_m",
        "pbar_y_m",
        "step_length_m",
        "step_length_mj_m",
        "lateral_offset_m",
    ]
    geo = geo[[c for c in geo_cols if c in geo.columns]]
    summaries = pd.DataFrame(
        [gait_summary(r, warmup=study.warmup) for _, r in sorted(study.runs.items())]
    )
    fid = fidelity_table(study)
    skill = (
        pd.concat([c.skill for c in study.cases.values()], ignore_index=True)
        if study.cases
        else pd.DataFrame()
    )
    turn = study.cases.get("turn")
    turn_geo = None
    if turn is not None and len(turn.replay) >= 3:
        turn_geo = geometry_table(turn.run, turn.replay)
    return _Tables(
        tn,
        tc,
        per_step,
        geo,
        fid,
        _push_off_table(study),
        summaries,
        skill,
        _energy_table(fid),
        turn_geo,
        *_closed_loop_tables(study),
    )


def _closed_loop_tables(study: WalkingStudy):
    """Per-step divergence and band exits of the closed loop (every case), the attribution, the
    fidelity grid's point and skill tables."""
    divs, bands = [], []
    for name, c in study.cases.items():
        if c.divergence is not None:
            divs.append(c.divergence.assign(case=name))
            for m, b in c.bands.items():
                bands.append({"case": name, "metric": m, "status": c.closed.status, **b})
    g = study.grid
    gs = pd.DataFrame()
    if g is not None and len(g.skill):
        gs = g.skill[
            ["leg_share", "sole_roll_radius_m", "torso_com_height_m", "predictor", "metric",
             "model", "same_foot", "skill_same_foot", "steps", "steps_failed"]
        ]  # fmt: skip
    return (
        pd.concat(divs, ignore_index=True) if divs else pd.DataFrame(),
        pd.DataFrame(bands),
        study.attribution if study.attribution is not None else pd.DataFrame(),
        g.points if g is not None else pd.DataFrame(),
        gs,
    )


def _energy_table(fid: pd.DataFrame) -> pd.DataFrame:
    """Hypothesis 2, both readings, per leg share, beside MuJoCo's measured loss."""
    t = fid[(fid["mode"] == "one_step") & (~fid["compensated"])]
    out = pd.DataFrame(
        {
            "leg_mass_fraction": t["leg_mass_fraction"],
            "eq27_locked_mechanism_J": t["energy_lost_pred_J_mean"],
            "every_joint_locks_J": t["energy_lost_all_joints_lock_J_mean"],
            "mujoco_all_J": t["energy_lost_mj_J_mean"],
            "mujoco_locked_equivalent_J": t["energy_lost_mj_locked_J_mean"],
        }
    )
    out["eq27_missed_share"] = 1.0 - out["eq27_locked_mechanism_J"] / out["mujoco_all_J"]
    out["every_joint_locks_rel_err"] = out["every_joint_locks_J"] / out["mujoco_all_J"] - 1.0
    return out.reset_index(drop=True)


def _push_off_table(study: WalkingStudy) -> pd.DataFrame:
    """The three readings of the push-off as an external wrench, mean errors over the steps."""
    po_rows = []
    for lab, v in (
        ("ankle_torque (paper: torque on the foot)", ONE_STEP),
        ("reaction (torque on the shank)", PUSH_OFF_VARIANTS[0]),
        ("none", PUSH_OFF_VARIANTS[1]),
    ):
        if (MAIN_FRACTION, v) not in study.predictions:
            continue
        t = study.table(MAIN_FRACTION, v)
        po_rows.append(
            {
                "push-off model": lab,
                "trail_rms_mm": t["trail_rms_mm"].mean(),
                "step_time_err_ms": 1e3 * t["step_time_err_s"].mean(),
                "push_off_work_pred_J": t["push_off_work_pred_J"].mean(),
                "push_off_work_mj_J": t["push_off_work_mj_J"].mean(),
            }
        )
    return pd.DataFrame(po_rows)


def _section_tables(tabs: _Tables) -> list[tuple[str, pd.DataFrame]]:
    return [
        ("Gait at every leg share (steps after the warm-up)", tabs.summaries),
        (
            f"Per-step comparison, legs {100 * MAIN_FRACTION:g} %, one-step-ahead (not compensated; "
            "two compensated columns)",
            tabs.per_step,
        ),
        ("Gait geometry (Section IV-A) per pair of steps", tabs.geo),
        ("Fidelity study: mean errors per leg share and variant", tabs.fid),
        ("Push-off as an external wrench: three readings", tabs.po),
        (
            "Prediction skill: causal predictor and input replay (diagnostic) against naive "
            "baselines, per case (skill = 1 - e_model / e_baseline)",
            tabs.skill,
        ),
        ("Impact energy, hypothesis 2 in both readings, per leg share", tabs.energy),
    ] + (
        [("Gait geometry on the turn (Eq. 29-30 over a changing heading)", tabs.turn_geo)]
        if tabs.turn_geo is not None
        else []
    ) + [
        ("Closed-loop reduced walker: per-step errors against MuJoCo's step of the same index, "
         "per case", tabs.divergence),
        ("Closed-loop walker: first step at which each metric leaves its band (bands and "
         "reasons in validation/walking/closed_loop.py)", tabs.bands),
        ("Which assumption of the foot switch breaks: step k+1 from the closed loop's strike "
         "state with one part taken from MuJoCo", tabs.attribution),
        ("Fidelity grid (legs x sole roll radius x torso CoM height): points", tabs.grid_points),
        ("Fidelity grid: causal predictor and closed loop against the same-foot baseline",
         tabs.grid_skill),
    ]  # fmt: skip


# ----------------------------------------------------------------------------------------------
# figures
# ----------------------------------------------------------------------------------------------


def _figures(study: WalkingStudy, tabs: _Tables, out: Path, *, strip: bool, say):
    """The section's figures (caption, path) and the time the strip took."""
    run = study.main
    pn = study.predictions[(MAIN_FRACTION, ONE_STEP)]
    figs = [
        (
            "Contact trails: MuJoCo against the reduced model (one-step and free-running); "
            "axis crossings p_k and midpoints (Eq. 31)",
            fig_trails(
                run.trajectory,
                pn,
                study.predictions[(MAIN_FRACTION, ONE_STEP_COMP)],
                study.predictions.get((MAIN_FRACTION, FREE), []),
                geometry_table(run, pn),
                out / "walking_trails.png",
                leg_share=MAIN_FRACTION,
            ),
        ),
        (
            "Per-step errors of the reduced model",
            fig_step_errors(
                step_error_tables(study), out / "walking_steps.png", leg_share=MAIN_FRACTION
            ),
        ),
        (
            "Fidelity study over the legs' share of the mass",
            fig_fidelity(
                tabs.fid,
                out / "walking_fidelity.png",
                control=control_table(study),
                control_share=min(study.runs),
            ),
        ),
        (
            "Walking direction by Eq. 29 and Eq. 30 against the measured heading",
            fig_headings(tabs.geo, out / "walking_headings.png"),
        ),
    ]
    if len(tabs.skill):
        figs.append(
            (
                "Skill against the previous same-foot step, per metric and case",
                fig_skill(tabs.skill, out / "walking_skill.png"),
            )
        )
    divs = {n: c.divergence for n, c in study.cases.items() if c.divergence is not None}
    if divs:
        figs.append(
            (
                "Closed-loop reduced walker against MuJoCo, per step and case, with the bands",
                fig_closed_loop(divs, BANDS, out / "walking_closed_loop.png"),
            )
        )
    if len(tabs.grid_skill):
        figs.append(
            (
                "Fidelity grid: skill against the previous same-foot step, per predictor, "
                "metric and grid point",
                fig_fidelity_grid(tabs.grid_skill, out / "walking_fidelity_grid.png"),
            )
        )
    t_strip = time.perf_counter()
    if strip:
        say("rendering a strip of the gait")
        try:
            k0 = min(12, max(len(run.steps) - 3, 0))
            figs.append(
                (
                    f"The gait, legs {100 * MAIN_FRACTION:g} % (side view, two steps from "
                    f"heel strike {k0}, equal time intervals)",
                    render_strip(run, study.frames, out / "walking_strip.png", first_step=k0),
                )
            )
        except Exception as exc:  # no OpenGL: say so, keep the rest of the section
            say(f"strip not rendered: {exc}")
    return figs, time.perf_counter() - t_strip


# ----------------------------------------------------------------------------------------------
# summary, checks, text
# ----------------------------------------------------------------------------------------------


def _summary(study: WalkingStudy, tabs: _Tables, summ: dict, t_strip: float) -> dict:
    """The section's numbers (the report's ``summary.json``)."""
    per_step, fid, po, summaries = tabs.per_step, tabs.fid, tabs.po, tabs.summaries
    steady_geo = tabs.geo[tabs.geo["step"] >= study.warmup]
    fmin = min(study.runs)
    summary = {
        "gait": summ,
        "gait_by_leg_share": summaries.to_dict(orient="records"),
        "per_step_mean": per_step.drop(columns=["stance", "status"]).mean().to_dict(),
        "geometry": {
            "err29_max_abs_deg": float(steady_geo["err29_deg"].abs().max()),
            "err30_max_abs_deg": float(steady_geo["err30_deg"].abs().max()),
            "err29_mean_deg": float(steady_geo["err29_deg"].mean()),
            "err30_mean_deg": float(steady_geo["err30_deg"].mean()),
            "step_length_eq31_m": float(steady_geo["step_length_m"].mean()),
            "step_length_mj_m": float(steady_geo["step_length_mj_m"].mean()),
        },
        "fidelity": fid.to_dict(orient="records"),
        "skill": tabs.skill.to_dict(orient="records"),
        "impact_energy_hypothesis_2": tabs.energy.to_dict(orient="records"),
        "push_off_models": po.to_dict(orient="records"),
        "closed_loop": {
            "bands": tabs.bands.to_dict(orient="records"),
            "attribution": tabs.attribution.to_dict(orient="records"),
            "failure_rate": _cl_failure_rate(study),
        },
        "fidelity_grid": tabs.grid_points.to_dict(orient="records"),
        "wall_s": {**study.wall, "strip_s": t_strip},
    }
    if study.no_push_off_predictions:
        tcn = comparison_table(study.no_push_off_predictions)
        summary["control_no_push_off"] = {
            "leg_mass_fraction": fmin,
            "stop_reason": study.no_push_off.stop_reason,
            "trail_rms_mm": float(tcn["trail_rms_mm"].mean()),
            "step_time_err_ms": float(1e3 * tcn["step_time_err_s"].mean()),
            "gait": gait_summary(study.no_push_off, warmup=study.warmup),
        }
    return summary


def _cl_failure_rate(study: WalkingStudy) -> dict:
    """Closed-loop runs that failed (cases and grid points), never dropped."""
    runs = [c.closed for c in study.cases.values() if c.closed is not None]
    if study.grid is not None:
        runs += [r.closed for r in study.grid.results.values() if r is not None and r.closed]
    runs = list({id(r): r for r in runs}.values())  # the steady case is also a grid point
    n_fail = sum(r.failed for r in runs)
    return {"runs": len(runs), "failed": n_fail, "rate": n_fail / len(runs) if runs else 1.0,
            "reasons": [r.status for r in runs if r.failed]}  # fmt: skip


def _e_ratio(study: WalkingStudy, tabs: _Tables) -> float:
    """Impact-energy error at the largest leg share over that at the smallest."""
    nc = tabs.one_step_plain
    fmin, fmax = min(study.runs), max(study.runs)
    return float(nc.loc[fmax, "energy_lost_err_J_mean"] / nc.loc[fmin, "energy_lost_err_J_mean"])


def _turn_geometry(tabs: _Tables) -> dict:
    g = tabs.turn_geo
    if g is None or not len(g):
        return {"err29_max_abs_deg": float("nan"), "heading_range_deg": 0.0}
    h = g["heading_mj_deg"].dropna()
    return {
        "err29_max_abs_deg": float(g["err29_deg"].abs().max()),
        "err30_max_abs_deg": float(g["err30_deg"].abs().max()),
        "heading_range_deg": float(h.max() - h.min()) if len(h) else 0.0,
    }


def _checks(study: WalkingStudy, tabs: _Tables, summ: dict, summary: dict) -> list[Check]:
    """Checks on comparisons that can fail. Issue 11 removed: the post-impact axis (the
    model's own projection of MuJoCo's momentum on both sides); the free-running replay's
    ">= 2 steps" (it let the divergence pass); Eq. 29 and Eq. 30 on the steady gait (its heading
    moves < 1 deg; Eq. 29 is checked on the turn instead). Eq. 31's bound is 3 mm (was 10)."""
    run, tn = study.main, tabs.tn
    nc, cp = tabs.one_step_plain, tabs.one_step_compensated
    fmax = max(study.runs)
    e_ratio = _e_ratio(study, tabs)
    tg = _turn_geometry(tabs)
    sk = tabs.skill
    causal = sk[sk["predictor"].str.startswith("causal")] if len(sk) else sk
    failed = float(causal["steps_failed"].sum()) if len(causal) else float("nan")
    return [
        Check("steps_without_fall", summ["steps_without_fall"], 20, ">=", "steps"),
        Check("walk_completed_without_fall", 0.0 if run.fell else 1.0, 1.0, ">=", ""),
        Check(
            "all_leg_shares_walk",
            float(
                all(
                    not r.fell and len(r.completed_steps) >= study.warmup + 10
                    for r in study.runs.values()
                )
            ),
            1.0,
            ">=",
            "",
        ),
        Check(
            "all_cases_walk",
            float(all(not c.run.fell for c in study.cases.values())) if study.cases else 0.0,
            1.0,
            ">=",
            "",
        ),
        Check("heading_error_abs", abs(summ["heading_error_deg"]), 1.0, "<=", "deg"),
        Check("turn_heading_range", tg["heading_range_deg"], 20.0, ">=", "deg"),
        # A regression band around the measured 3.9 deg (not the claim: the 2 deg first set for
        # Eq. 29 on a turn is missed, and the text says so); the floor catches a comparison that
        # collapses to zero.
        Check("turn_eq29_heading_err_max_abs", tg["err29_max_abs_deg"], 8.0, "<=", "deg"),
        Check("turn_eq29_heading_err_max_abs_floor", tg["err29_max_abs_deg"], 1.0, ">=", "deg"),
        Check("causal_steps_failed", failed, 0.0, "<=", "steps"),
        Check(
            "step_length_eq31_vs_mujoco",
            abs(
                summary["geometry"]["step_length_eq31_m"] - summary["geometry"]["step_length_mj_m"]
            ),
            0.003,
            "<=",
            "m",
        ),
        Check("input_replay_trail_rms_mean", float(tn["trail_rms_mm"].mean()), 4.0, "<=", "mm"),
        Check(
            "compensation_helps_at_max_share",
            float(nc.loc[fmax, "trail_rms_mm_mean"] - cp.loc[fmax, "trail_rms_mm_mean"]),
            0.0,
            ">=",
            "mm",
        ),
        Check("impact_energy_error_ratio_max_to_min_share", e_ratio, 4.0, ">=", ""),
    ] + _closed_loop_checks(study, tabs)


def _closed_loop_checks(study: WalkingStudy, tabs: _Tables) -> list[Check]:
    """Closed loop, attribution, the wide sole and the grid. Regression bands are two-sided where
    a collapse to zero would mean a broken comparison (the closed loop reading MuJoCo's state)."""
    out = []
    d = tabs.divergence
    st = d[(d["case"] == "steady") & (d["steps_from_start"] >= 1)] if len(d) else d
    v = float(st["step_time_ms"].mean()) if len(st) else float("nan")
    out += [
        # measured 50-80 ms from the first foot switch on (the landing leg too steep)
        Check("closed_loop_steady_step_time_err_mean", v, 120.0, "<=", "ms"),
        Check("closed_loop_steady_step_time_err_mean_floor", v, 15.0, ">=", "ms"),
        Check("closed_loop_failure_rate", _cl_failure_rate(study)["rate"], 0.25, "<=", ""),
    ]
    a = tabs.attribution
    if len(a) and "step_time_err_ms" in a:
        e = a.set_index("state at strike k+1")["step_time_err_ms"].abs()
        out += [
            Check("attribution_closed_loop_step_time_err", float(e.get("closed loop", float("nan"))),
                  15.0, ">=", "ms"),
            Check("attribution_with_mujoco_landing_leg", float(
                e.get("closed loop, new stance leg from MuJoCo", float("nan"))), 10.0, "<=", "ms"),
        ]  # fmt: skip
    gp = tabs.grid_points
    if len(gp):
        wide = gp[gp["sole_roll_radius_m"] > 0.2]
        out += [
            Check("grid_points_walk", float(gp["walked"].all()), 1.0, ">=", ""),
            Check("wide_sole_trail_lateral_min", float(wide["trail_lateral_mm"].min()), 10.0,
                  ">=", "mm"),
            Check("torso_com_point_walks", float(gp.loc[gp["torso_com_height_m"] > 0,
                                                        "walked"].all()), 1.0, ">=", ""),
        ]  # fmt: skip
    return out


def _text(
    study: WalkingStudy, tabs: _Tables, summ: dict, summary: dict, *, steps: int, t_strip: float
) -> str:
    run, tn, tc = study.main, tabs.tn, tabs.tc
    fmin, fmax = min(study.runs), max(study.runs)
    e_ratio = _e_ratio(study, tabs)
    w = study.wall
    a_, b_, c_ = run.design.foot_semi_axes
    g = summary["geometry"]
    shares = ", ".join(f"{100 * f:g} %" for f in sorted(study.runs))
    ctrl = summary.get("control_no_push_off")
    ctrl_txt = (
        f" Without push-off (control run, {100 * fmin:g} % legs) the one-step trail error "
        f"drops to {ctrl['trail_rms_mm']:.2f} mm and the step-time error to "
        f"{ctrl['step_time_err_ms']:+.1f} ms: at small leg shares what is left is the "
        "push-off, a change of the body's shape that a torque on a rigid body can only "
        "stand in for."
        if ctrl
        else ""
    )
    return (
        f"A full MuJoCo multibody biped ({run.design.total_mass:g} kg, legs 0.8 m, ellipsoidal "
        f"soles {list(run.design.foot_semi_axes)} m: roll radius b^2/c = {b_ * b_ / c_:.3f} m, "
        f"pitch radius a^2/c = {a_ * a_ / c_:.2f} m; contact profile `{run.design.profile}`) walks "
        "on flat ground with the controller of `mujoco_models/gait_controller.py` (phase machine "
        "on foot contacts, stance leg locked by stiff servos, torso pitch held by the stance hip, "
        "Kuo/Raibert foot placement, ankle push-off; see `docs/walking.md`). "
        f"With the legs {100 * MAIN_FRACTION:g} % of the mass it walked "
        f"{summ['steps_without_fall']} steps (stop: {summ['stop_reason']}). After "
        f"{study.warmup} warm-up steps: step period {summ['period_s']:.3f} s "
        f"(sd {1e3 * summ['period_std_s']:.1f} ms), step length {summ['step_length_m']:.3f} m, "
        f"step width {summ['step_width_m']:.3f} m, speed {summ['speed_m_s']:.3f} m/s, heading "
        f"{summ['heading_error_deg']:+.2f} deg off the commanded one (drift "
        f"{summ['heading_drift_deg_per_stride']:+.3f} deg per stride, lateral deviation "
        f"{1e3 * summ['lateral_deviation_m']:+.1f} mm over {summ['distance_m']:.2f} m). "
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
        f"within {g['err29_max_abs_deg']:.2f} deg of MuJoCo's heading (the CoM's displacement over "
        f"two steps), Eq. 30 within {g['err30_max_abs_deg']:.2f} deg (Eq. 30 also needs the two "
        "steps' pitch rates to be equal, which the gait reaches only slowly after its start). "
        "On the steady gait the heading moves by less than a degree, so this has little power; "
        + _turn_text(tabs)
        + f" Eq. 31's step length (midpoints of the axis crossings) is "
        f"{g['step_length_eq31_m']:.4f} m against {g['step_length_mj_m']:.4f} m measured. It "
        "is not an identity of the contacts: rotating every axis by a random 5 deg moves it by "
        "12 mm (`tests/test_walking_prediction.py`), so its 3 mm check (tightened from 10 mm) "
        "can fail. The causal predictor's landing point is the test of the foot placement.\n\n"
        + _closed_loop_text(study, tabs)
        + "\n\n"
        + _grid_text(tabs)
        + "\n\n"
        f"Runtime: MuJoCo walks {w.get('mujoco_s', 0):.1f} s, reduced predictions "
        f"{w.get('reduced_s', 0):.1f} s, control experiment {w.get('control_s', 0):.1f} s, strip "
        f"{t_strip:.1f} s, causal predictor, closed loop and cases {w.get('cases_s', 0):.1f} s, "
        f"fidelity grid and attribution {w.get('grid_s', 0):.1f} s. Trimmed for time (issue 11): "
        "the replay's two extra push-off readings, the no-push-off control run, the input "
        "replay on every case but the turn, the 10 % share (now a grid point); cases walk 8 + 10 "
        "steps (the turn 8 + 20, for its 20 deg), closed loops 6 steps (10 on the steady gait), "
        "grid points 6 + 3 (the 30 % / default / 0 point is the steady case)."
    )


def _exit_text(r) -> str:
    out = r.first_step_out
    return "never out" if out is None or out != out else f"out after {r.steps_in_band}"


def _closed_loop_text(study: WalkingStudy, tabs: _Tables) -> str:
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
    att = ""
    if len(a) and "step_time_err_ms" in a:
        e = a.set_index("state at strike k+1")["step_time_err_ms"]
        att = (
            f" Which assumption breaks (step {study.warmup + 1} predicted from the closed loop's "
            f"strike state, one part at a time from MuJoCo): the closed loop's own state gives "
            f"{e['closed loop']:+.0f} ms; MuJoCo's momentum "
            f"{e['closed loop, momentum from MuJoCo']:+.0f} ms, "
            f"MuJoCo's new swing leg {e['closed loop, new swing leg from MuJoCo']:+.0f} ms, MuJoCo's "
            f"stance foot pose {e['closed loop, stance foot pose from MuJoCo']:+.0f} ms, but MuJoCo's "
            f"landing (new stance) leg {e['closed loop, new stance leg from MuJoCo']:+.1f} ms. The "
            "assumption that breaks is the massless, perfectly tracked swing foot at the laws' "
            "landing point: the laws, on the reduced model's slower CoM (no push-off energy), put "
            "the foot ~25-50 mm short, the new stance leg lands steeper and the next step is ~50 "
            "ms short. The momentum and the re-uprighted torso are not what breaks it."
        )
    return (
        "**Closed-loop reduced walker** (`validation/walking/closed_loop.py`: the same laws drive "
        "the hybrid reduced model, rolling, Eq. 27 impacts and foot switches, from one MuJoCo "
        "heel-strike state; each next configuration from the laws' swing pose with the torso "
        "re-uprighted through the stance hip pitch, the locked body's momentum carried; errors "
        "against MuJoCo's step of the same index; bands in the code with their reasons): "
        + "; ".join(parts)
        + "."
        + att
        + " Against persistence the closed loop never wins: it is told only the "
        "start, the baselines every measured step before k."
    )


def _grid_text(tabs: _Tables) -> str:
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


def _row(sk, case, pred, metric):
    t = sk[(sk["case"] == case) & (sk["predictor"] == pred) & (sk["metric"] == metric)]
    return None if not len(t) else t.iloc[0]


def _skill_text(tabs: _Tables) -> str:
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
        "model's state, `validation/walking/causal.py`; push-off left out, its servo-torque "
        "reading is an order of magnitude too strong) against the previous same-foot step "
        "(model error against baseline error, skill = 1 - e_model / e_baseline): "
        + "; ".join(parts)
        + f". The model beats persistence in {len(beats)} of {len(beats) + len(loses)} "
        "(case, metric) pairs: "
        + ", ".join(f"{r.case}/{r.metric}" for r in beats.itertuples())
        + ". Where it loses, it loses on the steady gait by a wide margin: a periodic gait is "
        "predicted best by its own last period, and the reduced model's misses (the landing "
        "point ~50 mm short, the CoM ~60 mm/s slow at the next strike: the push-off's energy "
        "is missing, the swing foot is massless and tracked perfectly) are far above the "
        "gait's step-to-step variation. On the non-steady steps (push, speed change) the "
        "persistence baselines degrade and the model's step time and post-impact CoM "
        "velocity beat them; its landing point does not. "
    )


def _energy_text(tabs: _Tables) -> str:
    e = tabs.energy
    if not len(e):
        return ""
    rows = "; ".join(
        f"{100 * r.leg_mass_fraction:g} % legs: Eq. 27 {r.eq27_locked_mechanism_J:.3f} J "
        f"(misses {100 * r.eq27_missed_share:.0f} %), every joint locking "
        f"{r.every_joint_locks_J:.3f} J, MuJoCo {r.mujoco_all_J:.3f} J"
        for r in e.itertuples()
    )
    return (
        "**Impact energy, hypothesis 2 in both readings** (the locked mechanism of Eq. 27; every "
        "joint locking at the impact = Eq. 27 plus the kinetic energy not in the locked motion): "
        + rows
        + ". The second reading is the closer one at every share; the first misses about half "
        "of the loss already with 1 % legs."
    )


def _turn_text(tabs: _Tables) -> str:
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
