"""Benchmark (issue 7): the Section V sweep with the fast path, the reference path and MuJoCo.

One process, one grid, one machine. For every point of the Section V sweep (foot width x initial
speed, rollouts of ``t_step = 1 s``) we run

* the **fast path** exactly as the design study does (:class:`reduced_model.design.Evaluator`:
  batched fixed-step DOP853 tableau, ``setup.n_steps`` steps, :mod:`reduced_model.fast`), timed
  ``fast_repeats`` times (median reported);
* the **reference path**: :func:`reduced_model.rolling.simulate_rolling` (adaptive DOP853 with
  events) at its default tolerance (rtol 1e-10, atol 1e-12), one rollout after another;
* **MuJoCo** ``mujoco.rollout`` with one compiled model per foot width (passed as a list), for the
  ``no_spin`` profile (near-rigid settings + torsional friction, condim 4: the Section V case
  without rotation about ``w_z``, the like-for-like comparison) and the ``near_rigid`` profile
  (condim 3, free spin), each with ``implicitfast`` and ``RK4`` at the profile's 0.5 ms step.

Endpoint errors are the distance on the floor between a method's contact point at ``t = 1 s`` and
the **exact rolling** endpoint: ``simulate_rolling`` at rtol 1e-13, atol 1e-15, computed once for
every grid point of the run (no spin; with free spin too, the like-for-like reference of the
condim 3 profile). Errors are taken over the points where exact rolling reaches ``t_step`` (the
others lift off or leave the foot: the model's assumptions end, and the fast path must flag
them, which the benchmark checks).

MuJoCo's endpoint is the geometric lowest point of the foot ellipsoid at MuJoCo's final pose (the
contact point of a rigid floor), from the final ``qpos`` of the rollout. MuJoCo's own contact
position (``contact.pos - dist/2 n`` after ``mj_forward`` on the final state) is reported beside it
as a check; on a plane the two agree to rounding. A MuJoCo rollout counts as having lost contact
when the lowest point rises above the floor at any of the sampled steps (every 10th step).

Wall times: the fast path's includes building the batched feet and initial states; MuJoCo's
``rollout_s`` is the ``rollout`` call alone (compiling the models and setting the initial states
is ``prepare_s``, reported separately), which favours MuJoCo. The design-loop timing is the full
21 x 26 sweep plus the Newton solve from its best point (:func:`reduced_model.design.sweep`,
:func:`reduced_model.design.newton_solve`), median of 3 runs, with the number of rollouts Newton
needs after the sweep to reach ``d <= 1e-9 m``.

Quick mode runs the same methods on a stated sub-grid (every 5th width and every 5th speed of the
21 x 26 grid: 5 x 6 = 30 points), with the exact reference at rtol 1e-12, atol 1e-14; the
design-loop timing always uses the full grid. On a small
grid the fast path's time is dominated by per-step numpy overhead, so its ratios to MuJoCo are
lower than on the full grid: quick-mode ratios are honest for that grid, not for the full one.
"""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from mujoco import rollout as mj_rollout  # noqa: E402

from mujoco_models import state as mj_state  # noqa: E402
from mujoco_models.profiles import get_profile  # noqa: E402
from mujoco_models.single_body import build_single_body  # noqa: E402
from reduced_model import _batch as B  # noqa: E402, N812
from reduced_model import design  # noqa: E402
from reduced_model.body import GRAVITY  # noqa: E402
from reduced_model.fast import BatchedEllipsoidFoot  # noqa: E402
from reduced_model.rolling import initial_state, simulate_rolling  # noqa: E402

from .report.section import Check, Section  # noqa: E402

__all__ = [
    "MUJOCO_VARIANTS",
    "QUICK_STRIDE",
    "EXACT_TOL",
    "QUICK_EXACT_TOL",
    "REFERENCE_TOL",
    "TARGETS",
    "grid_points",
    "exact_endpoints",
    "reference_path",
    "fast_path",
    "mujoco_sweep",
    "design_loop",
    "run_bench",
    "methods_table",
    "targets_table",
    "format_bench",
    "bench_section",
]

#: (profile, integrator) of the MuJoCo runs; ``no_spin`` is the like-for-like Section V setting.
MUJOCO_VARIANTS = (
    ("no_spin", "implicitfast"),
    ("no_spin", "RK4"),
    ("near_rigid", "implicitfast"),
    ("near_rigid", "RK4"),
)
#: Quick mode: every 5th foot width and every 5th speed of the 21 x 26 grid (5 x 6 points).
QUICK_STRIDE = (5, 5)
#: Tolerances (rtol, atol) of the exact rolling reference (full run; quick mode: QUICK_EXACT_TOL)
#: and of the timed reference path. Each run checks its exact reference against the other tight
#: tolerance on 5 points (the two agree to ~1e-14 m).
EXACT_TOL = (1e-13, 1e-15)
QUICK_EXACT_TOL = (1e-12, 1e-14)
REFERENCE_TOL = (1e-10, 1e-12)
#: The issue's targets (as ratios / values measured in one run).
TARGETS = {
    "speedup_vs_mujoco_min": 10.0,
    "fast_endpoint_error_max_m": 1e-6,
    "design_loop_wall_max_s": 1.0,
    "newton_rollouts_max": 40,
    "newton_d_max_m": 1e-9,
}
STANCE = "right"


# ----------------------------------------------------------------------------------------------
# the grid
# ----------------------------------------------------------------------------------------------


def grid_points(setup: design.Section5Setup, stride=(1, 1)) -> tuple[np.ndarray, np.ndarray]:
    """Foot widths and speeds of the sweep grid (``indexing='ij'``, widths outer, as
    :func:`reduced_model.design.sweep`), keeping every ``stride``-th value along each axis."""
    sw, ss = (int(v) for v in stride)
    if sw < 1 or ss < 1:
        raise ValueError(f"stride must be two positive integers, got {tuple(stride)}")
    nw, ns = setup.grid
    widths = np.linspace(*setup.width_range, nw)[::sw]
    speeds = np.linspace(*setup.speed_range, ns)[::ss]
    W, S = np.meshgrid(widths, speeds, indexing="ij")
    return W.ravel(), S.ravel()


def _error_stats(err: np.ndarray, mask: np.ndarray) -> dict:
    e = np.asarray(err, dtype=float)[mask]
    e = e[np.isfinite(e)]
    if len(e) == 0:
        return {"n": 0, "max_m": float("nan"), "median_m": float("nan"), "p95_m": float("nan")}
    return {
        "n": int(len(e)),
        "max_m": float(e.max()),
        "median_m": float(np.median(e)),
        "p95_m": float(np.percentile(e, 95)),
    }


# ----------------------------------------------------------------------------------------------
# reduced model: exact, reference path, fast path
# ----------------------------------------------------------------------------------------------


def _adaptive(setup, W, S, spin: str, rtol: float, atol: float) -> dict:
    """``simulate_rolling`` (DOP853 with events) for every point, one after another, timed."""
    n = len(W)
    end = np.full((n, 2), np.nan)
    reason = np.empty(n, dtype=object)
    t_stop = np.full(n, np.nan)
    fn_min = np.full(n, np.nan)
    n_rhs = 0
    t0 = time.perf_counter()
    for i, (w, s) in enumerate(zip(W, S, strict=True)):
        body = setup.rigid_body(float(w))
        w_init = setup.initial_angular_velocity(float(s))
        y0 = initial_state(body, STANCE, setup.orientation, w_init, spin=spin, contact=[0.0, 0.0])
        r = simulate_rolling(
            body, STANCE, y0, spin=spin, duration=setup.t_step, sample_dt=None, rtol=rtol, atol=atol
        )
        end[i], reason[i], t_stop[i] = r.final_contact, r.stop_reason, r.stop_time
        fn_min[i] = float(r.table["normal_force_N"].min())  # over the solver's steps
        n_rhs += r.n_rhs
    wall = time.perf_counter() - t0
    return {
        "end": end,
        "stop_reason": reason,
        "stop_time": t_stop,
        "min_normal_force_N": fn_min,
        "valid": reason == "duration",
        "wall_s": wall,
        "n_rhs": int(n_rhs),
        "rtol": rtol,
        "atol": atol,
        "spin": spin,
    }


def exact_endpoints(setup, W, S, *, spin: str = "no_spin", tol=EXACT_TOL) -> dict:
    """The tight-tolerance ("exact rolling") endpoints of every point; see the module docstring."""
    return _adaptive(setup, W, S, spin, *tol)


def reference_path(setup, W, S, *, tol=REFERENCE_TOL) -> dict:
    """The reference path at its default tolerance, timed (no spin, the Section V case)."""
    return _adaptive(setup, W, S, "no_spin", *tol)


def fast_path(setup, W, S, *, repeats: int = 5) -> dict:
    """The design study's fast path over all points in one batch, timed ``repeats`` times.

    Every repeat must give bit-identical endpoints (the benchmark reports it)."""
    if repeats < 1:
        raise ValueError(f"fast-path repeats must be >= 1, got {repeats}")
    ev = design.Evaluator(setup)
    ev.rollouts(W[:2], S[:2])  # warm-up: first-call costs (imports, caches) are not the method's
    walls, ends = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = ev.rollouts(W, S)
        walls.append(time.perf_counter() - t0)
        ends.append(res.final_contact.copy())
    return {
        "end": ends[0],
        "valid": res.valid,
        "left_surface_at": res.left_surface_at,
        "lift_off_at": res.lift_off_at,
        "wall_s": float(np.median(walls)),
        "wall_s_min": float(np.min(walls)),
        "wall_s_all": [float(w) for w in walls],
        "deterministic": bool(all(np.array_equal(e, ends[0]) for e in ends)),
        "n_rhs_calls": int(res.n_rhs),
        "method": setup.method,
        "n_steps": setup.n_steps,
    }


# ----------------------------------------------------------------------------------------------
# MuJoCo
# ----------------------------------------------------------------------------------------------


def mujoco_sweep(
    setup, W, S, *, profile: str, integrator: str, threads: int = 1, check_every: int = 10
) -> dict:
    """The sweep with ``mujoco.rollout``: one model per foot width, each rollout started from the
    reduced model's initial state (:func:`mujoco_models.state.set_state_from_rolling`)."""
    if threads < 1:
        raise ValueError(f"threads must be >= 1, got {threads}")
    prof = get_profile(profile, integrator=integrator)
    spec_full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    t0 = time.perf_counter()
    sims = {}
    for w in np.unique(W):
        sims[float(w)] = build_single_body(setup.rigid_body(float(w)), STANCE, profile=prof)
    t_compile = time.perf_counter() - t0
    t0 = time.perf_counter()
    models, x0 = [], []
    for w, s in zip(W, S, strict=True):
        sim = sims[float(w)]
        data = mujoco.MjData(sim.model)
        body = sim.reduced
        w_init = setup.initial_angular_velocity(float(s))
        y0 = initial_state(
            body, STANCE, setup.orientation, w_init, spin="no_spin", contact=[0.0, 0.0]
        )
        mj_state.set_state_from_rolling(sim, data, y0, STANCE, "no_spin")
        x = np.empty(mujoco.mj_stateSize(sim.model, spec_full))
        mujoco.mj_getState(sim.model, data, x, spec_full)
        models.append(sim.model)
        x0.append(x)
    x0 = np.array(x0)
    t_prepare = time.perf_counter() - t0
    m0 = models[0]
    nstep = int(round(setup.t_step / prof.timestep))
    if abs(nstep * prof.timestep - setup.t_step) > 1e-12:
        raise ValueError(
            f"t_step {setup.t_step} s is not a whole number of {prof.timestep} s steps"
        )
    datas = [mujoco.MjData(m0) for _ in range(threads)]
    mj_rollout.rollout(models[:1], datas[:1], x0[:1], nstep=10)  # warm-up
    t0 = time.perf_counter()
    states, _ = mj_rollout.rollout(models, datas if threads > 1 else datas[0], x0, nstep=nstep)
    t_rollout = time.perf_counter() - t0
    # state layout: [time, qpos (7), qvel (6), ...]
    iq = mujoco.mj_stateSize(m0, mujoco.mjtState.mjSTATE_TIME)
    final = states[:, -1]
    if np.abs(final[:, 0] - setup.t_step).max() > 1e-9:
        raise RuntimeError("MuJoCo's final states are not at t_step")
    finite = np.all(np.isfinite(final), axis=1)
    semi = np.stack([sims[float(w)].reduced.foot(STANCE).semi_axes for w in W])
    foot0 = setup.foot(float(W[0]))
    feet = BatchedEllipsoidFoot(semi, foot0.center, foot0.orientation, foot0.max_tilt_deg)

    def lowest_point(qpos):  # (N, 7) -> world lowest point of each foot ellipsoid (N, 3)
        R = B.quat_to_matrix(qpos[:, 3:7])
        return qpos[:, 0:3] + B.matvec(R, feet.point_with_normal(-R[:, 2, :]))

    end = lowest_point(final[:, iq : iq + 7])[:, :2]
    height = np.stack(
        [
            lowest_point(states[:, k, iq : iq + 7])[:, 2]
            for k in range(check_every - 1, nstep, check_every)
        ],
        axis=1,
    )
    lost = np.any(height > 0.0, axis=1)
    # MuJoCo's own contact point at the final state, for comparison with the geometric one
    end_contact = np.full((len(W), 2), np.nan)
    for i, sim in enumerate(sims[float(w)] for w in W):
        d = mujoco.MjData(sim.model)
        mujoco.mj_setState(sim.model, d, final[i], spec_full)
        mujoco.mj_forward(sim.model, d)
        c = mj_state.foot_contact(sim, d, STANCE)
        if c is not None:
            end_contact[i] = c.point_floor[:2]
    return {
        "end": end,
        "end_contact": end_contact,
        "contact_lost": lost,
        "finite": finite,
        "max_penetration_m": float(max(0.0, -np.nanmin(height))),
        "compile_s": t_compile,
        "prepare_s": t_prepare,
        "rollout_s": t_rollout,
        "wall_s": t_rollout,
        "nstep": nstep,
        "timestep_s": prof.timestep,
        "profile": profile,
        "integrator": integrator,
        "condim": prof.condim,
        "reduced_spin": prof.reduced_spin,
        "threads": threads,
    }


# ----------------------------------------------------------------------------------------------
# the design loop
# ----------------------------------------------------------------------------------------------


def design_loop(setup, *, repeats: int = 3, tol: float = 1e-9) -> dict:
    """Full sweep + Newton from its best point, timed ``repeats`` times (median reported)."""
    if repeats < 1:
        raise ValueError(f"design-loop repeats must be >= 1, got {repeats}")
    runs = []
    for _ in range(repeats):
        ev = design.Evaluator(setup)
        t0 = time.perf_counter()
        sw = design.sweep(setup, ev)
        t_sweep = time.perf_counter() - t0
        b = sw.best()
        n_sweep = ev.n_rollouts
        nt = design.newton_solve(setup, [b["width_m"], b["speed_rad_s"]], tol=tol, evaluator=ev)
        t_all = time.perf_counter() - t0
        runs.append(
            {
                "sweep_s": t_sweep,
                "newton_s": t_all - t_sweep,
                "total_s": t_all,
                "sweep_rollouts": n_sweep,
                "newton_rollouts": nt.n_rollouts,
                "newton_batches": ev.n_batches - 1,
                "newton_iterations": nt.n_iterations,
                "d_m": nt.d,
                "converged": nt.converged,
                "x": nt.x.tolist(),
                "sweep_valid": int(sw.table["valid"].sum()),
            }
        )
    i = int(np.argsort([r["total_s"] for r in runs])[len(runs) // 2])
    out = dict(runs[i])
    out["total_s_all"] = [r["total_s"] for r in runs]
    out["grid"] = list(setup.grid)
    out["tol_m"] = tol
    return out


# ----------------------------------------------------------------------------------------------
# the benchmark
# ----------------------------------------------------------------------------------------------


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _machine(threads: int) -> dict:
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {
        "load_average_1_5_15min": [round(v, 2) for v in load],
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "processor": _cpu_name(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
        "mujoco_threads": threads,
    }


def run_bench(
    setup: design.Section5Setup | None = None,
    *,
    quick: bool = False,
    threads: int = 1,
    fast_repeats: int = 5,
    design_repeats: int = 3,
    free_spin_reference: bool = True,
    stride=None,
    variants=MUJOCO_VARIANTS,
    progress=None,
) -> dict:
    """Run the benchmark; return a JSON-able summary (arrays of per-point results under
    ``"points"``). ``stride`` overrides the grid subset (default: full grid, or
    :data:`QUICK_STRIDE` with ``quick``)."""
    say = progress or (lambda msg: None)
    t_all = time.perf_counter()
    machine = _machine(threads)
    t0 = time.perf_counter()
    setup = setup or design.default_setup()
    t_setup = time.perf_counter() - t0
    stride = tuple(stride) if stride is not None else (QUICK_STRIDE if quick else (1, 1))
    W, S = grid_points(setup, stride)
    n = len(W)
    nw, ns = len(np.unique(W)), len(np.unique(S))
    say(f"grid {nw} x {ns} = {n} points (stride {stride} of {setup.grid[0]} x {setup.grid[1]})")

    tol = QUICK_EXACT_TOL if quick else EXACT_TOL
    say(f"exact rolling (no spin), simulate_rolling rtol {tol[0]:g}: {n} rollouts")
    exact = {"no_spin": exact_endpoints(setup, W, S, spin="no_spin", tol=tol)}
    if free_spin_reference and any(get_profile(p).reduced_spin == "free" for p, _ in variants):
        say(f"exact rolling (free spin), simulate_rolling rtol {tol[0]:g}: {n} rollouts")
        exact["free"] = exact_endpoints(setup, W, S, spin="free", tol=tol)
    ok = exact["no_spin"]["valid"]

    say(f"fast path ({setup.method}, {setup.n_steps} steps), {fast_repeats} repeats")
    fast = fast_path(setup, W, S, repeats=fast_repeats)
    say(f"reference path (DOP853 rtol {REFERENCE_TOL[0]:g}): {n} rollouts")
    ref = reference_path(setup, W, S)
    mj = {}
    for prof, integ in variants:
        say(f"MuJoCo rollout, profile {prof}, {integ}: {n} rollouts")
        mj[f"mujoco_{prof}_{integ}"] = mujoco_sweep(
            setup, W, S, profile=prof, integrator=integ, threads=threads
        )
    say(
        f"design loop: full {setup.grid[0]} x {setup.grid[1]} sweep + Newton, {design_repeats} "
        "repeats"
    )
    loop = design_loop(setup, repeats=design_repeats)

    def err(end, spin="no_spin"):
        return np.linalg.norm(np.asarray(end) - exact[spin]["end"], axis=1)

    methods = {}
    e_fast = err(fast["end"])
    methods["fast"] = {
        "label": f"fast path ({fast['method']}, {fast['n_steps']} fixed steps, batched)",
        "wall_s": fast["wall_s"],
        "wall_s_min": fast["wall_s_min"],
        "wall_s_all": fast["wall_s_all"],
        "deterministic": fast["deterministic"],
        "error_vs_exact_no_spin": _error_stats(e_fast, ok & fast["valid"]),
        "valid": int(fast["valid"].sum()),
        "validity_mismatches": int(np.sum(fast["valid"] != ok)),
    }
    e_ref = err(ref["end"])
    methods["reference"] = {
        "label": f"reference path (adaptive DOP853 + events, rtol {REFERENCE_TOL[0]:g})",
        "wall_s": ref["wall_s"],
        "n_rhs": ref["n_rhs"],
        "error_vs_exact_no_spin": _error_stats(e_ref, ok & ref["valid"]),
        "valid": int(ref["valid"].sum()),
        "validity_mismatches": int(np.sum(ref["valid"] != ok)),
    }
    for key, r in mj.items():
        good = ok & r["finite"] & ~r["contact_lost"]
        m = {
            "label": f"MuJoCo rollout, {r['profile']} (condim {r['condim']}), {r['integrator']}, "
            f"dt {r['timestep_s'] * 1e3:g} ms",
            "wall_s": r["rollout_s"],
            "prepare_s": r["prepare_s"],
            "compile_s": r["compile_s"],
            "total_s": r["rollout_s"] + r["prepare_s"] + r["compile_s"],
            "profile": r["profile"],
            "integrator": r["integrator"],
            "condim": r["condim"],
            "reduced_spin": r["reduced_spin"],
            "like_for_like": r["reduced_spin"] == "no_spin",
            "error_vs_exact_no_spin": _error_stats(err(r["end"]), good),
            "contact_lost": int(r["contact_lost"].sum()),
            "contact_lost_where_exact_valid": int(np.sum(r["contact_lost"] & ok)),
            # how close those points come to lift-off in exact rolling (compare the weight m g)
            "exact_min_normal_force_where_lost_N": float(
                np.max(exact["no_spin"]["min_normal_force_N"][r["contact_lost"] & ok])
            )
            if np.any(r["contact_lost"] & ok)
            else float("nan"),
            "contact_vs_geometric_endpoint_max_m": float(
                np.nanmax(np.linalg.norm(r["end_contact"] - r["end"], axis=1))
            )
            if np.any(np.isfinite(r["end_contact"]))
            else float("nan"),
            "max_penetration_m": r["max_penetration_m"],
        }
        if "free" in exact:
            okf = exact["free"]["valid"] & r["finite"] & ~r["contact_lost"]
            m["error_vs_exact_free"] = _error_stats(err(r["end"], "free"), okf)
        methods[key] = m
    for m in methods.values():
        m["ratio_to_fast"] = m["wall_s"] / methods["fast"]["wall_s"]

    # the tight reference's own convergence: against the other tight tolerance on a few points
    pick = np.linspace(0, n - 1, min(5, n)).astype(int)
    tol2 = EXACT_TOL if quick else QUICK_EXACT_TOL
    chk = _adaptive(setup, W[pick], S[pick], "no_spin", *tol2)
    both = chk["valid"] & ok[pick]
    d_self = np.linalg.norm(chk["end"][both] - exact["no_spin"]["end"][pick][both], axis=1)
    exact_self = {
        "rtol": tol2[0],
        "atol": tol2[1],
        "n": int(both.sum()),
        "max_m": float(d_self.max()) if len(d_self) else float("nan"),
    }

    like = [k for k, m in methods.items() if m.get("like_for_like")]
    summary = {
        "quick": quick,
        "machine": machine,
        "load_average_at_end": _machine(threads)["load_average_1_5_15min"],
        "setup": {
            "body_source": setup.body_source,
            "gamma_deg": list(setup.gamma_deg),
            "beta_deg": setup.beta_deg,
            "t_step_s": setup.t_step,
            "width_range_m": list(setup.width_range),
            "speed_range_rad_s": list(setup.speed_range),
            "setup_s": t_setup,
            "weight_N": float(setup.body.mass * GRAVITY),
        },
        "grid": {"full": list(setup.grid), "stride": list(stride), "shape": [nw, ns], "points": n},
        "exact": {
            spin: {
                "rtol": e["rtol"],
                "atol": e["atol"],
                "wall_s": e["wall_s"],
                "reach_t_step": int(e["valid"].sum()),
                "stop_reasons": {
                    str(k): int(v) for k, v in pd.Series(e["stop_reason"]).value_counts().items()
                },
            }
            for spin, e in exact.items()
        },
        "exact_self_check": exact_self,
        "methods": methods,
        "design_loop": loop,
        "like_for_like": like,
    }
    summary["targets"] = _targets(summary)
    summary["points"] = {
        "width_m": W.tolist(),
        "speed_rad_s": S.tolist(),
        "exact_no_spin_valid": ok.tolist(),
        "fast_error_m": e_fast.tolist(),
        "reference_error_m": e_ref.tolist(),
        **{f"{k}_error_m": err(r["end"]).tolist() for k, r in mj.items()},
    }
    summary["wall_s"] = time.perf_counter() - t_all
    return summary


def _targets(s: dict) -> list[dict]:
    T, M = TARGETS, s["methods"]
    rows = []
    fast_err = M["fast"]["error_vs_exact_no_spin"]["max_m"]
    grid = f"{s['grid']['shape'][0]} x {s['grid']['shape'][1]} grid"
    for key, m in M.items():
        if not key.startswith("mujoco_"):
            continue
        tag = "like-for-like" if m["like_for_like"] else "condim 3, free spin"
        rows.append(
            {
                "target": f"fast path >= {T['speedup_vs_mujoco_min']:g}x faster than "
                f"{m['profile']} {m['integrator']} ({tag}), {grid}",
                "value": m["ratio_to_fast"],
                "bound": f">= {T['speedup_vs_mujoco_min']:g}",
                "unit": "x",
                "met": bool(m["ratio_to_fast"] >= T["speedup_vs_mujoco_min"]),
                "kind": "timing",
            }
        )
    rows.append(
        {
            "target": "fast path endpoint error vs exact rolling (max)",
            "value": fast_err,
            "bound": f"<= {T['fast_endpoint_error_max_m']:g}",
            "unit": "m",
            "met": bool(fast_err <= T["fast_endpoint_error_max_m"]),
            "kind": "accuracy",
        }
    )
    d = s["design_loop"]
    rows.append(
        {
            "target": f"{d['grid'][0]} x {d['grid'][1]} sweep + Newton wall time",
            "value": d["total_s"],
            "bound": f"<= {T['design_loop_wall_max_s']:g}",
            "unit": "s",
            "met": bool(d["total_s"] <= T["design_loop_wall_max_s"]),
            "kind": "timing",
        }
    )
    rows.append(
        {
            "target": "rollouts after the sweep to d <= 1e-9 m",
            "value": d["newton_rollouts"],
            "bound": f"<= {T['newton_rollouts_max']}",
            "unit": "rollouts",
            "met": bool(d["converged"] and d["newton_rollouts"] <= T["newton_rollouts_max"]),
            "kind": "count",
        }
    )
    rows.append(
        {
            "target": "d at the Newton optimum",
            "value": d["d_m"],
            "bound": f"<= {T['newton_d_max_m']:g}",
            "unit": "m",
            "met": bool(d["d_m"] <= T["newton_d_max_m"]),
            "kind": "accuracy",
        }
    )
    return rows


# ----------------------------------------------------------------------------------------------
# presentation
# ----------------------------------------------------------------------------------------------


def methods_table(s: dict) -> pd.DataFrame:
    rows = []
    for key, m in s["methods"].items():
        e = m["error_vs_exact_no_spin"]
        row = {
            "method": key,
            "description": m["label"],
            "rollouts": s["grid"]["points"],
            "wall_s": m["wall_s"],
            "ratio_to_fast": m["ratio_to_fast"],
            "err_no_spin_max_m": e["max_m"],
            "err_no_spin_median_m": e["median_m"],
            "err_points": e["n"],
        }
        ef = m.get("error_vs_exact_free")
        row["err_free_spin_max_m"] = ef["max_m"] if ef else float("nan")
        row["err_free_spin_median_m"] = ef["median_m"] if ef else float("nan")
        row["prepare_s"] = m.get("prepare_s", 0.0) + m.get("compile_s", 0.0)
        row["contact_lost"] = m.get("contact_lost", 0)
        rows.append(row)
    return pd.DataFrame(rows)


def targets_table(s: dict) -> pd.DataFrame:
    return pd.DataFrame(s["targets"])


def format_bench(s: dict) -> str:
    """The benchmark's printed report."""
    g, mc, M = s["grid"], s["machine"], s["methods"]
    out = [
        f"testbed bench{' --quick' if s['quick'] else ''}: Section V sweep, "
        f"{g['shape'][0]} x {g['shape'][1]} = {g['points']} rollouts of "
        f"{s['setup']['t_step_s']:g} s (stride {tuple(g['stride'])} of the {g['full'][0]} x "
        f"{g['full'][1]} grid), one process",
        f"machine: {mc['cpus']} CPUs, {mc['processor']}, Python {mc['python']}, numpy "
        f"{mc['numpy']}, MuJoCo {mc['mujoco']} ({mc['mujoco_threads']} rollout thread(s)); "
        f"load average {mc['load_average_1_5_15min']} at start, {s['load_average_at_end']} at end",
    ]
    for spin, e in s["exact"].items():
        out.append(
            f"exact rolling ({spin}): simulate_rolling rtol {e['rtol']:g} atol "
            f"{e['atol']:g}, {e['wall_s']:.1f} s; stop reasons {e['stop_reasons']}"
        )
    c = s["exact_self_check"]
    out.append(
        f"  (its own convergence: against rtol {c['rtol']:g} atol {c['atol']:g} the "
        f"endpoints differ by {c['max_m']:.1e} m on {c['n']} points)"
    )
    out.append("")
    hdr = (
        f"{'method':<64} {'wall s':>8} {'x fast':>7}  {'endpoint error vs exact [m]':<34} {'n':>4}"
    )
    out.append(hdr)
    out.append("-" * len(hdr))
    for _key, m in M.items():
        e = m["error_vs_exact_no_spin"]
        err = f"no-spin max {e['max_m']:.1e} med {e['median_m']:.1e}"
        tag = ""
        if "like_for_like" in m:
            tag = "  like-for-like" if m["like_for_like"] else "  (free spin: not the V case)"
        out.append(
            f"{m['label']:<64} {m['wall_s']:8.3f} {m['ratio_to_fast']:7.1f}  {err:<34}"
            f" {e['n']:>4}{tag}"
        )
        if "error_vs_exact_free" in m:
            f = m["error_vs_exact_free"]
            near = ""
            if m["contact_lost_where_exact_valid"]:
                near = (
                    f", whose exact min normal force is <= "
                    f"{m['exact_min_normal_force_where_lost_N']:.3g} N of a weight "
                    f"{s['setup']['weight_N']:.0f} N"
                )
            out.append(
                f"{'':>6}vs exact free-spin rolling: max {f['max_m']:.1e} med "
                f"{f['median_m']:.1e} (n {f['n']}); compile + initial states "
                f"{m['compile_s'] + m['prepare_s']:.2f} s; contact lost "
                f"{m['contact_lost']} (where exact no-spin rolling reaches t_step: "
                f"{m['contact_lost_where_exact_valid']}{near}); MuJoCo contact pos "
                f"vs geometric "
                f"endpoint {m['contact_vs_geometric_endpoint_max_m']:.1e} m"
            )
    f = M["fast"]
    out.append("")
    out.append(
        f"fast path: repeats {[round(w, 3) for w in f['wall_s_all']]} s, deterministic "
        f"{f['deterministic']}; flags {f['valid']} valid / {g['points']} "
        f"({f['validity_mismatches']} disagree with exact rolling's stop reasons)"
    )
    d = s["design_loop"]
    out.append(
        f"design loop ({d['grid'][0]} x {d['grid'][1]}): sweep {d['sweep_s']:.3f} s "
        f"({d['sweep_rollouts']} rollouts, {d['sweep_valid']} valid) + Newton "
        f"{d['newton_s']:.3f} s ({d['newton_rollouts']} rollouts in {d['newton_batches']} "
        f"batched calls, {d['newton_iterations']} iterations, d = {d['d_m']:.2e} m) = "
        f"{d['total_s']:.3f} s (repeats {[round(t, 3) for t in d['total_s_all']]}); "
        f"setup (loading the robot) {s['setup']['setup_s']:.2f} s, not included"
    )
    out.append("")
    out.append("targets:")
    for t in s["targets"]:
        v = t["value"]
        vs = f"{v:.3g}" if isinstance(v, float) else str(v)
        out.append(
            f"  [{'met' if t['met'] else 'MISSED'}] {t['target']}: {vs} {t['unit']} ({t['bound']})"
        )
    out.append(f"benchmark wall time {s['wall_s']:.1f} s")
    return "\n".join(out)


def _figure(s: dict, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for key, m in s["methods"].items():
        e = m["error_vs_exact_no_spin"]
        marker = "o" if key == "fast" else ("s" if key == "reference" else "^")
        ax.loglog(m["wall_s"], max(e["max_m"], 1e-16), marker, ms=9, label=f"{key} (max)")
        ax.loglog(
            m["wall_s"],
            max(e["median_m"], 1e-16),
            marker,
            ms=5,
            mfc="none",
            color=ax.lines[-1].get_color(),
        )
    ax.axhline(TARGETS["fast_endpoint_error_max_m"], color="0.5", ls=":", lw=1)
    ax.set_xlabel(f"wall time for the sweep [s] ({s['grid']['points']} rollouts of 1 s)")
    ax.set_ylabel("endpoint error vs exact rolling, no spin [m]\n(filled: max, open: median)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="best")
    ax.set_title("Section V sweep: time vs accuracy, one process, same machine", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def bench_section(
    out_dir,
    quick: bool = True,
    *,
    threads: int = 1,
    progress=None,
    result: dict | None = None,
    **bench_kwargs,
) -> Section:
    """The benchmark as a report section (``result``: an already computed :func:`run_bench`
    summary; otherwise it runs, with ``bench_kwargs`` passed on). Timing targets are listed in a
    table, not as checks (a check is a regression assertion and timing must not fail a test on a
    slow machine); the checks are the accuracy and evaluation-count targets, which do not depend on
    the machine."""
    t0 = time.perf_counter()
    s = (
        result
        if result is not None
        else run_bench(quick=quick, threads=threads, progress=progress, **bench_kwargs)
    )
    doc = __doc__.split("\n\n", 1)[1]
    sec = Section(
        "bench",
        "Performance: fast path vs reference path vs MuJoCo rollout",
        text=doc + "\n\n```\n" + format_bench(s) + "\n```\n",
    )
    sec.tables.append(
        ("methods (wall time, ratio to the fast path, endpoint error)", methods_table(s))
    )
    sec.tables.append(("targets", targets_table(s)))
    M, d = s["methods"], s["design_loop"]
    sec.checks = [
        Check(
            "bench: fast path endpoint error vs exact rolling (max)",
            M["fast"]["error_vs_exact_no_spin"]["max_m"],
            TARGETS["fast_endpoint_error_max_m"],
            unit="m",
        ),
        Check(
            "bench: fast path flags disagreeing with exact rolling",
            M["fast"]["validity_mismatches"],
            0,
        ),
        Check(
            "bench: Newton rollouts after the sweep to d <= 1e-9 m",
            d["newton_rollouts"] if d["converged"] else float("nan"),
            TARGETS["newton_rollouts_max"],
            unit="rollouts",
        ),
        Check("bench: d at the Newton optimum", d["d_m"], TARGETS["newton_d_max_m"], unit="m"),
    ]
    sec.summary = {k: v for k, v in s.items() if k != "points"}
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        path = out / "bench_time_vs_error.png"
        _figure(s, path)
        sec.figures.append(("Wall time vs endpoint error of each method", path))
    sec.wall_s = time.perf_counter() - t0
    return sec
