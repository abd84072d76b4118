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
    fig_fidelity,
    fig_headings,
    fig_step_errors,
    fig_trails,
    render_strip,
)
from validation.report.section import Check, Section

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
    return _Tables(tn, tc, per_step, geo, fidelity_table(study), _push_off_table(study), summaries)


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
    ]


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
        "push_off_models": po.to_dict(orient="records"),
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


def _e_ratio(study: WalkingStudy, tabs: _Tables) -> float:
    """Impact-energy error at the largest leg share over that at the smallest."""
    nc = tabs.one_step_plain
    fmin, fmax = min(study.runs), max(study.runs)
    return float(nc.loc[fmax, "energy_lost_err_J_mean"] / nc.loc[fmin, "energy_lost_err_J_mean"])


def _checks(study: WalkingStudy, tabs: _Tables, summ: dict, summary: dict) -> list[Check]:
    run, tn = study.main, tabs.tn
    nc, cp, free_nc = tabs.one_step_plain, tabs.one_step_compensated, tabs.free_plain
    fmax = max(study.runs)
    e_ratio = _e_ratio(study, tabs)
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
        Check("heading_error_abs", abs(summ["heading_error_deg"]), 1.0, "<=", "deg"),
        Check(
            "eq29_heading_err_max_abs", summary["geometry"]["err29_max_abs_deg"], 0.5, "<=", "deg"
        ),
        Check(
            "eq30_heading_err_max_abs", summary["geometry"]["err30_max_abs_deg"], 4.0, "<=", "deg"
        ),
        Check(
            "step_length_eq31_vs_mujoco",
            abs(
                summary["geometry"]["step_length_eq31_m"] - summary["geometry"]["step_length_mj_m"]
            ),
            0.01,
            "<=",
            "m",
        ),
        Check("one_step_trail_rms_mean", float(tn["trail_rms_mm"].mean()), 4.0, "<=", "mm"),
        Check(
            "one_step_post_impact_axis_rel_err_max",
            float(tn["w_plus_rel_err"].max()),
            0.015,
            "<=",
            "",
        ),
        Check(
            "one_step_step_time_abs_err_mean",
            float(1e3 * tn["step_time_err_s"].abs().mean()),
            6.0,
            "<=",
            "ms",
        ),
        Check(
            "compensation_helps_at_max_share",
            float(nc.loc[fmax, "trail_rms_mm_mean"] - cp.loc[fmax, "trail_rms_mm_mean"]),
            0.0,
            ">=",
            "mm",
        ),
        Check("impact_energy_error_ratio_max_to_min_share", e_ratio, 4.0, ">=", ""),
        Check(
            "free_running_steps_predicted_at_max_share",
            float(free_nc.loc[fmax, "steps_predicted"]) if fmax in free_nc.index else 0.0,
            2.0,
            ">=",
            "steps",
        ),
    ]


def _text(
    study: WalkingStudy, tabs: _Tables, summ: dict, summary: dict, *, steps: int, t_strip: float
) -> str:
    run, tn, tc = study.main, tabs.tn, tabs.tc
    free_nc = tabs.free_plain
    fmin, fmax = min(study.runs), max(study.runs)
    e_ratio = _e_ratio(study, tabs)
    w = study.wall
    a_, b_, c_ = run.design.foot_semi_axes
    g = summary["geometry"]
    n_free = int(free_nc.loc[fmax, "steps_predicted"]) if fmax in free_nc.index else 0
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
        f"legs.{ctrl_txt} Free-running from one measured state, the reduced model keeps stepping "
        f"for {n_free} of the {steps} steps at {100 * fmax:g} % legs, with its errors growing "
        "step by step (the lateral rocking is unstable without the controller's foot "
        "placement).\n\n"
        f"Walking directions (steps after the warm-up): Eq. 29 from the reduced rolling axes is "
        f"within {g['err29_max_abs_deg']:.2f} deg of MuJoCo's heading (the CoM's displacement over "
        f"two steps), Eq. 30 within {g['err30_max_abs_deg']:.2f} deg (Eq. 30 also needs the two "
        "steps' pitch rates to be equal, which the gait reaches only slowly after its start). The "
        f"step length from the midpoints of Eq. 31 is {g['step_length_eq31_m']:.4f} m against "
        f"{g['step_length_mj_m']:.4f} m measured.\n\n"
        f"Runtime: MuJoCo walks {w.get('mujoco_s', 0):.1f} s, reduced predictions "
        f"{w.get('reduced_s', 0):.1f} s, control experiment {w.get('control_s', 0):.1f} s, strip "
        f"{t_strip:.1f} s."
    )
