"""The report sections of the bundled studies: each study at its ``report`` size, run on a
LocalCluster, its table summarised and drawn as fidelity maps, with regression checks.

The checks are regression bands measured on the 2-core reference machine (about 2x margin), and
two-sided where a collapse would mean a broken comparison: a fidelity map whose breaking region is
empty (every point inside the bound) or everything (the bound or the comparison is broken) fails,
as does an error that collapses to zero.

Sections: (a) :func:`impact_fidelity_section`, (b) :func:`work_precision_section`,
(c) :func:`walking_fidelity_section`, (d) :func:`section5_robustness_section`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..report.section import Check, Section
from .maps import summarize
from .run import run_study
from .spec import load_study

__all__ = [
    "impact_fidelity_section",
    "section5_robustness_section",
    "study_section",
    "walking_fidelity_section",
    "work_precision_section",
]


def study_section(name: str, fig_dir: str | Path, *, size: str = "report", progress=None,
                  text: str = "", metrics=None) -> Section:  # fmt: skip
    """Run study ``name`` at ``size`` (results in ``fig_dir/../data/``) and draw its maps
    (``metrics``: the maps drawn, default every metric)."""
    return _study_run(name, fig_dir, size=size, progress=progress, text=text, metrics=metrics)[0]


def _study_run(name, fig_dir, *, size="report", progress=None, text="", metrics=None):
    """:func:`study_section`'s work: ``(section, results table, summary table, study)``."""
    from ..figures.studies import plot_study

    t0 = time.perf_counter()
    study = load_study(name, size)
    fig_dir = Path(fig_dir)
    out = fig_dir.parent / "data" / f"study_{study.label}.parquet"
    r = run_study(study, out, overwrite=True, progress=progress is not None)
    summ = summarize(r.table, study.params, study.bounds)
    sec = Section(f"study_{study.name}", f"Study: {study.description or study.name}", text=text)
    sec.figures += plot_study(summ, study, fig_dir, metrics=metrics)
    wide = summ.pivot_table(index=study.params, columns="metric", values="mean").reset_index()
    sec.tables += [("fidelity map (mean over repeats)", wide)]
    failed = r.table[r.table["status"] != "ok"]
    if len(failed):
        sec.tables.append(("failed points", failed[["point_id", *study.params, "error"]]))
    sec.summary = {
        "study": study.label,
        "points": len(study.points),
        "failed": int(len(failed)),
        "wall_s": r.wall_s,
        "workers": r.n_workers,
        "breaking_combinations": {
            m: int(g["breaks"].sum()) for m, g in summ.groupby("metric") if g["bound"].notna().any()
        },
        "combinations": int(len(summ) // max(summ["metric"].nunique(), 1)),
    }
    sec.wall_s = time.perf_counter() - t0
    return sec, r.table, summ, study


def _breaking_region_check(sec: Section, metric: str) -> list[Check]:
    """Two-sided: the map of ``metric`` has a breaking region, and not everywhere."""
    n = sec.summary["combinations"]
    b = sec.summary["breaking_combinations"].get(metric, 0)
    name = f"{sec.key}: {metric} breaking combinations (of {n})"
    return [Check(name, b, 1, ">=", "count"), Check(name, b, n - 1, "<=", "count")]


def _band(name: str, value: float, lo: float, hi: float, unit: str = "") -> list[Check]:
    return [Check(name, value, lo, ">=", unit), Check(name, value, hi, "<=", unit)]


def _mean_at(summ: pd.DataFrame, metric: str, **where) -> float:
    g = summ[summ["metric"] == metric]
    for k, v in where.items():
        g = g[np.isclose(g[k].astype(float), v)]
    return float(g["mean"].mean())


def _failed_check(sec: Section) -> Check:
    return Check(f"{sec.key}: failed points", sec.summary["failed"], 0, "<=", "count")


def impact_fidelity_section(fig_dir, progress=None) -> Section:
    """Study (a): impact fidelity vs contact time constant x damping ratio."""
    sec, _, summ, _ = _study_run(
        "impact_fidelity",
        fig_dir,
        progress=progress,
        text=(
            "Every drop of the drops case predicted by Eq. 27 from MuJoCo's pre-impact state and "
            "compared with MuJoCo's post-impact state, over MuJoCo's contact time constant "
            "(solref[0]) and damping ratio (solref[1]); repeats draw other drops (the case's "
            "generator seed). Angular [rad/s] and linear [m/s] post-impact velocity errors are "
            "separate maps. Hatched cells leave the stated bound or failed."
        ),
    )
    sec.checks += [
        _failed_check(sec),
        *_breaking_region_check(sec, "loss_rel_err_eq27_max"),
        *_breaking_region_check(sec, "restitution_eff_mean"),
        # Eq. 27's best cell: measured 0.0047 (mean relative energy-loss error); ~0 would be Eq. 27
        # compared with itself
        *_band(
            f"{sec.key}: best cell's mean energy-loss error",
            float(summ[summ["metric"] == "loss_rel_err_eq27_mean"]["mean"].min()),
            0.001,
            0.02,
        ),  # fmt: skip
        # an underdamped contact rebounds: at tau = 1 ms, damping 0.3 vs 1.0 (measured 35x)
        *_band(
            f"{sec.key}: energy-loss error, damping 0.3 / 1.0 at the stiffest contact",
            _mean_at(
                summ,
                "loss_rel_err_eq27_max",
                **{"mujoco.damping_ratio": 0.3, "mujoco.time_constant": 0.001},
            )
            / _mean_at(
                summ,
                "loss_rel_err_eq27_max",
                **{"mujoco.damping_ratio": 1.0, "mujoco.time_constant": 0.001},
            ),
            5.0,
            200.0,
        ),  # fmt: skip
        # a softer contact is a longer impact: the angular error at damping 1, tau 20 ms vs 1 ms
        # (measured 6.7x)
        *_band(
            f"{sec.key}: angular-velocity error, tau 20 ms / 1 ms at damping 1",
            _mean_at(
                summ,
                "angvel_err_eq27_max_rad_s",
                **{"mujoco.damping_ratio": 1.0, "mujoco.time_constant": 0.02},
            )
            / _mean_at(
                summ,
                "angvel_err_eq27_max_rad_s",
                **{"mujoco.damping_ratio": 1.0, "mujoco.time_constant": 0.001},
            ),
            2.0,
            30.0,
        ),  # fmt: skip
    ]
    return sec


# ----------------------------------------------------------------------------------------------
# study (b): work-precision of MuJoCo against exact rolling, and the fast path's own curve
# ----------------------------------------------------------------------------------------------


def work_precision_section(fig_dir, progress=None) -> Section:
    """Study (b): MuJoCo wall time vs end-point error against exact rolling over timestep x time
    constant x integrator, with the fast path's curve (its step count) on the same axes."""
    from ..figures.studies import work_precision_figure
    from ..figures.style import save
    from .work_precision import fast_path_curve

    sec, table, _, study = _study_run("work_precision", fig_dir, progress=progress,
                                      metrics=["endpoint_err_mm", "mujoco_us_per_step"])  # fmt: skip
    t0 = time.perf_counter()
    fast = fast_path_curve()
    bound = study.bounds.get("endpoint_err_mm", (None, None))[1]
    path = save(work_precision_figure(table, fast, bound=bound),
                Path(fig_dir) / f"{study.label}_work_precision.png")  # fmt: skip
    sec.figures.insert(0, ("Work-precision: MuJoCo (per integrator and contact time constant, "
                           "over the timestep) and the fast path (over its step count), both "
                           "against exact rolling", path))  # fmt: skip
    sec.tables.append(("fast path: one rollout per step count", fast))
    ok = table[table["status"] == "ok"]
    best = ok.loc[ok["endpoint_err_mm"].idxmin()] if len(ok) else None
    e = fast.set_index("n_steps")["endpoint_err_mm"]
    order = float(np.log2(e.loc[4] / e.loc[8]))
    fast10 = float(np.interp(np.log(10), np.log(e.index), np.log(e.to_numpy())))
    sec.summary.update(
        mujoco_best_err_mm=None if best is None else float(best["endpoint_err_mm"]),
        mujoco_best=None if best is None else {
            k: (str(best[k]) if k == "mujoco.integrator" else float(best[k]))
            for k in ("mujoco.timestep", "mujoco.time_constant", "mujoco.integrator")},
        fast_observed_order=order,
        fast_err_mm=e.to_dict(),
        fast_wall_s=fast.set_index("n_steps")["wall_s"].to_dict(),
    )  # fmt: skip
    sec.text = (
        "The Section V optimum rolled for 1 s by MuJoCo (profile no_spin, torsional friction) at "
        "each timestep x contact time constant x integrator, its own stepping timed (`mj_step` in "
        "10 ms chunks, checked between chunks for contact, warnings and non-finite states), and "
        "by the reduced "
        "model's fixed-step fast path at several step counts. Both end points are compared with "
        "exact rolling (adaptive DOP853 at rtol 1e-12 from the same state). MuJoCo's error is "
        "bounded below by its soft contact (it rolls a slightly different foot), not by its "
        "timestep: its best point here is "
        + ("none" if best is None else
           f"{best['endpoint_err_mm']:.3g} mm ({best['mujoco.integrator']}, timestep "
           f"{1e3 * best['mujoco.timestep']:g} ms, time constant "
           f"{1e3 * best['mujoco.time_constant']:g} ms, {best['mujoco_wall_s'] * 1e3:.0f} ms)")
        + f"; the fast path converges at observed order {order:.1f} (4 -> 8 steps) and reaches "
        f"{np.exp(fast10):.2g} mm at the design study's 10 steps, in "
        f"{1e3 * float(fast['wall_s'].median()):.2f} ms a call at every step count (the call's "
        "fixed cost dominates)."
    )  # fmt: skip
    sec.checks += [
        _failed_check(sec),
        *_breaking_region_check(sec, "endpoint_err_mm"),
        # MuJoCo's floor (measured 0.04 mm): near 0 would be MuJoCo compared with exact rolling's
        # own trajectory, a broken comparison; far above, a broken contact profile
        *_band(
            f"{sec.key}: MuJoCo's best end-point error",
            float(ok["endpoint_err_mm"].min()),
            0.005,
            0.2,
            "mm",
        ),  # fmt: skip
        # DOP853 (order 8) with fixed steps: measured 6.6 between 4 and 8 steps
        *_band(f"{sec.key}: fast path observed order (4 -> 8 steps)", order, 4.0, 10.0),
        # the fast path at the design study's 10 steps against MuJoCo's best (measured ~1e5 x)
        Check(
            f"{sec.key}: MuJoCo's best error / fast path's at 10 steps",
            float(ok["endpoint_err_mm"].min()) / float(np.exp(fast10)),
            100.0,
            ">=",
        ),
    ]
    sec.wall_s += time.perf_counter() - t0
    return sec


# ----------------------------------------------------------------------------------------------
# study (c): walking fidelity
# ----------------------------------------------------------------------------------------------

WALKING_MAPS = ["step_time_ms_causal", "landing_mm_causal", "landing_mm_causal_skill",
                "step_time_ms_closed", "vcom_post_mm_s_causal_skill", "walked"]  # fmt: skip


def walking_fidelity_section(fig_dir, progress=None) -> Section:
    """Study (c): the causal predictor's and the closed loop's errors and skills over leg share
    x sole roll radius x torso CoM height, with seeded starts."""
    sec, t, summ, _ = _study_run(
        "walking_fidelity", fig_dir, progress=progress, metrics=WALKING_MAPS,
        text=(
            "Each point is a MuJoCo walk of the biped from a seeded start (the start's angular "
            "velocity offset by a normal draw per repeat), predicted step by step by the causal "
            "one-step predictor (the controller's laws on the reduced model's state, nothing read "
            "from MuJoCo after heel strike k) and by the closed-loop walker, scored against the "
            "previous same-foot step (skill = 1 - e_model / e_persistence; > 0 beats "
            "persistence). Falls and failed closed loops are rows of their own (walked = 0, "
            "closed_loop_ok = 0), counted in the maps, never dropped."
        ),
    )  # fmt: skip
    lp = "validation.leg_share"
    shares = sorted(t[lp].unique())
    ok = t[t["status"] == "ok"]
    ratio = _mean_at(summ, "step_time_ms_causal", **{lp: shares[-1]}) / _mean_at(
        summ, "step_time_ms_causal", **{lp: shares[0]}
    )
    sec.summary.update(
        walked_fraction=float(ok["walked"].mean()) if len(ok) else float("nan"),
        closed_loop_ok_fraction=float(ok["closed_loop_ok"].mean()) if len(ok) else float("nan"),
        step_time_ratio_heavy_light_legs=ratio,
        landing_skill_mean=float(ok["landing_mm_causal_skill"].mean()),
    )
    sec.text += (
        f"\n\nAt this size: {100 * sec.summary['walked_fraction']:.0f} % of the walks walked, the "
        f"closed loop ran in {100 * sec.summary['closed_loop_ok_fraction']:.0f} %; the causal step-time "
        f"error is {ratio:.1f}x larger with legs {100 * shares[-1]:g} % of the mass than with "
        f"{100 * shares[0]:g} % (the reduced model's swing leg is massless); its landing point does "
        f"not beat persistence (mean skill {sec.summary['landing_skill_mean']:.2f})."
    )
    sec.checks += [
        _failed_check(sec),
        Check(f"{sec.key}: walked fraction", sec.summary["walked_fraction"], 1.0, ">="),
        *_breaking_region_check(sec, "step_time_ms_causal"),
        # measured 4.2x at report size (8x with 8 + 6 strikes): the massless swing leg costs more
        # with heavier legs
        *_band(f"{sec.key}: causal step-time error, heavy / light legs", ratio, 2.0, 60.0),
        # the closed loop's step-time error (measured 34-75 ms): ~0 would be MuJoCo's own steps
        *_band(
            f"{sec.key}: closed loop's mean step-time error",
            float(ok["step_time_ms_closed"].mean()),
            10.0,
            200.0,
            "ms",
        ),  # fmt: skip
    ]
    return sec


# ----------------------------------------------------------------------------------------------
# study (d): Section V robustness and the reproduction family
# ----------------------------------------------------------------------------------------------


def section5_robustness_section(fig_dir, progress=None, *, size: str = "report") -> Section:
    """Study (d): where the Section V optimum goes with the unpublished inertia, gamma and beta,
    and the reproduction's one-parameter family of (roll, beta) over pitch."""
    from ..figures.studies import reproduction_figure, robustness_figure
    from ..figures.style import save
    from .section5_robustness import run_sizes

    t0 = time.perf_counter()
    rob, fam = run_sizes(size)
    fig_dir = Path(fig_dir)
    data = fig_dir.parent / "data"
    data.mkdir(parents=True, exist_ok=True)
    rob.to_parquet(data / f"study_section5_robustness-{size}.parquet", index=False)
    fam.to_parquet(data / f"study_section5_reproduction-{size}.parquet", index=False)
    sec = Section("study_section5_robustness",
                  "Study: robustness of the Section V optimum, and the reproduction family")  # fmt: skip
    sec.figures += [
        ("Where the optimum (2 r_y, |w_init|) goes when the inertia, roll, pitch or beta moves",
         save(robustness_figure(rob), fig_dir / "section5_robustness.png")),
        ("The reproduction family: (roll, beta) that put the optimum at the paper's point, by "
         "pitch; red x: Newton failed (its last iterate), not 'no solution'",
         save(reproduction_figure(fam), fig_dir / "section5_reproduction_family.png")),
    ]  # fmt: skip
    sec.tables += [("optimum under one quantity moved", rob), ("reproduction family", fam)]
    conv = fam[fam["status"] == "converged"]
    failed = fam[fam["status"] == "solver_failed"]
    inert = rob[rob["parameter"] == "inertia_scale"]
    beta = rob[rob["parameter"] == "beta_deg"]
    sec.summary = {
        "robustness_rows": len(rob),
        "robustness_failed": int((rob["status"] != "ok").sum()),
        "inertia_dwidth_mm_max": float(inert["dwidth_mm"].abs().max()),
        "inertia_dspeed_rad_s_max": float(inert["dspeed_rad_s"].abs().max()),
        "beta_dwidth_mm_max": float(beta["dwidth_mm"].abs().max()),
        "family_pitches": len(fam),
        "family_converged": len(conv),
        "family_solver_failed": len(failed),
        "family_converged_pitch_range_deg": [float(conv["pitch_deg"].min()),
                                             float(conv["pitch_deg"].max())] if len(conv) else None,
        "family_all_optimal": bool(conv.get("is_optimum", pd.Series(dtype=bool)).all()),
        "wall_s": 0.0,
    }  # fmt: skip
    s = sec.summary
    rng = s["family_converged_pitch_range_deg"]
    sec.text = (
        "The paper does not publish the body's inertia, its initial orientation gamma = (roll, "
        "pitch) or the direction beta of its initial angular velocity. One at a time around the "
        f"documented choice: scaling the rotational inertia by {inert['value'].min():g}..."
        f"{inert['value'].max():g} moves the optimal width 2 r_y by at most "
        f"{s['inertia_dwidth_mm_max']:.1f} mm and |w_init| by {s['inertia_dspeed_rad_s_max']:.3f} "
        f"rad/s, while beta +-{beta['value'].abs().max():g} deg moves 2 r_y by up to "
        f"{s['beta_dwidth_mm_max']:.0f} mm: the optimum is set by gamma and beta far more than by "
        "the inertia.\n\nThe reproduction is a one-parameter family (two equations d = 0 in "
        "roll, pitch, beta at the paper's design point), traced over pitch by continuation "
        "(Levenberg-Marquardt from the neighbour's solution, extrapolated along the family; "
        "then from the previous solution; then from the best point of a coarse (roll, beta) "
        f"grid). Newton converged at {s['family_converged']} of {s['family_pitches']} pitches"
        + (f" (pitch {rng[0]:g} to {rng[1]:g} deg)" if rng else "")
        + f"; at {s['family_solver_failed']} it failed. Those rows are **solver failures**, with "
        "Newton's residual and the reason (a start whose rollout leaves the usable foot surface "
        "cannot even be evaluated; a stalled Newton stops at a local minimum of |r| near that "
        "boundary): they are not evidence that no (roll, beta) exists at that pitch. Every "
        "converged point was checked to be the optimum of its design problem (sweep + Newton "
        "in (width, speed) lands on the paper's values)."
    )
    sec.checks += [
        Check(
            f"{sec.key}: robustness rows without an optimum",
            s["robustness_failed"],
            0,
            "<=",
            "count",
        ),  # fmt: skip
        # measured 2.9 mm for x0.8 / x1.2: ~0 would mean the inertia never reached the problem
        *_band(
            f"{sec.key}: width shift for the inertia scale",
            s["inertia_dwidth_mm_max"],
            0.5,
            10.0,
            "mm",
        ),  # fmt: skip
        # measured 48 mm for beta -5 deg
        *_band(f"{sec.key}: width shift for beta", s["beta_dwidth_mm_max"], 10.0, 150.0, "mm"),
        # measured 8 converged of 21 (pitch -28.5 to -18 deg)
        *_band(
            f"{sec.key}: converged pitches of the family",
            s["family_converged"],
            4,
            s["family_pitches"],
            "count",
        ),  # fmt: skip
        Check(
            f"{sec.key}: converged family rows that are not the optimum",
            float(len(conv) - int(conv.get("is_optimum", pd.Series(dtype=bool)).sum())),
            0,
            "<=",
            "count",
        ),  # fmt: skip
        Check(
            f"{sec.key}: largest residual of a converged row",
            float(conv["residual_m"].max()) if len(conv) else float("nan"),
            1e-9,
            "<=",
            "m",
        ),
    ]
    sec.wall_s = time.perf_counter() - t0
    sec.summary["wall_s"] = sec.wall_s
    return sec
