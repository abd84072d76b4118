"""The walking section's numbers and checks (:mod:`validation.walking.section`): the summary
(:func:`_summary`, the report's ``summary.json``) and the checks on comparisons that can fail
(:func:`_checks`), from the tables of :mod:`.section_tables`.
"""

from __future__ import annotations

from validation.report.section import Check

from .compare import comparison_table
from .section_tables import _Tables
from .study import WalkingStudy, gait_summary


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
