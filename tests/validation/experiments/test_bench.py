"""The benchmark's machinery on a tiny grid: what it reports is consistent and its MuJoCo endpoints
match an independent plain ``mj_step`` loop. No timing assertions: timing targets live in the
benchmark's output only (docs/performance.md)."""

from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest

from mujoco_models import state as mj_state
from mujoco_models.profiles import get_profile
from mujoco_models.single_body import build_single_body
from reduced_model.design.problem import default_setup
from reduced_model.design.sweep import sweep
from reduced_model.dynamics.state import initial_state
from validation.cli import build_parser, main
from validation.experiments import bench
from validation.experiments.bench import equal_accuracy as wp
from validation.experiments.bench import probes as perf

TINY = (10, 13)  # 3 widths x 2 speeds of the 21 x 26 grid
VARIANTS = (("no_spin", "implicitfast"), ("near_rigid", "implicitfast"))


@pytest.fixture(scope="module")
def setup():
    return default_setup()


@pytest.fixture(scope="module")
def result(setup):
    # the work-precision curves on the same tiny grid; the machine measurements (full-grid
    # timings, scaling, start-up) are timing only and stay out of the tests
    return bench.run_bench(
        setup, stride=TINY, variants=VARIANTS, fast_repeats=2, design_repeats=1, measure=False
    )


@pytest.fixture(scope="module")
def measured(setup):
    """The machine measurements at their smallest (timing only: structure and consistency are
    tested, never a time)."""
    from validation.experiments.bench.machine import performance

    return performance(
        setup, repeats=1, scaling_sizes=(1, 40), startup=False, numpy_max=40, quick=True,
        crossover_sizes=(8, 40), latency_repeats=3, fixed_cost_repeats=(3, 20),
    )  # fmt: skip


def test_machine_measurements_are_reported(result, measured):
    """The kernel's flops and rate against the measured peak, the fixed cost and the thread
    crossover reach the summary, its tables, its targets and the printed report."""
    k = measured["kernel"]
    flops = k["flops_per_rhs"]
    assert flops["free"] == flops["no_spin"] > 500  # one branch-free body for both spin modes
    for spin, r in k["rhs"].items():
        assert r["gflops"] == pytest.approx(flops[spin] * r["rhs_per_s"] / 1e9, rel=1e-12)
        assert k["fraction_of_peak"][spin] == pytest.approx(
            r["gflops"] / k["peak_gflops"]["peak"], rel=1e-12
        )
    fc = measured["fixed_cost"]
    assert fc["rollout_fixed_us"] == pytest.approx(fc["rollout_us"] - fc["kernel_us"], rel=1e-9)
    for case in ("as_is", "cores_busy"):
        c = measured["thread_crossover"][case]
        assert [r["batch"] for r in c["rows"]] == [8, 40]
        assert c["crossover"] == perf.crossover_of(c["rows"])
    assert measured["thread_crossover"]["cores_busy"]["busy_processes"] == os.cpu_count()
    s = {**result, "performance": measured}
    s["targets"] = bench.tables.targets(s)
    names = " | ".join(t["target"] for t in s["targets"])
    assert "fixed cost of a small call" in names and "on 1 thread (per core" in names
    assert len(bench.kernel_table(s)) == 2 and len(bench.crossover_table(s)) == 4
    text = bench.format_bench(s)
    assert "% of the FMA peak" in text and "crossover" in text and "fixed cost" in text


def test_crossover_is_where_threads_keep_paying():
    rows = lambda sp: [{"batch": b, "speedup": v} for b, v in zip((8, 16, 32, 64), sp, strict=True)]  # noqa: E731
    assert perf.crossover_of(rows([0.6, 0.9, 1.2, 1.5])) == 32
    assert perf.crossover_of(rows([0.6, 1.1, 0.9, 1.5])) == 64
    assert perf.crossover_of(rows([0.6, 0.9, 0.9, 0.99])) is None
    assert perf.crossover_of(rows([1.1, 1.2, 1.3, 1.9])) == 8


def test_grid_points_are_the_sweep_grid(setup):
    W, S = bench.grid_points(setup)
    tab = sweep(setup).table
    np.testing.assert_array_equal(W, tab["width_m"].to_numpy())
    np.testing.assert_array_equal(S, tab["speed_rad_s"].to_numpy())
    Wq, Sq = bench.grid_points(setup, bench.QUICK_STRIDE)
    assert len(Wq) == 5 * 6
    assert set(Wq) <= set(W) and set(Sq) <= set(S)
    with pytest.raises(ValueError, match="stride must be two positive integers"):
        bench.grid_points(setup, (0, 1))


def test_reported_numbers_are_consistent(result):
    s = result
    M, P = s["methods"], s["points"]
    assert s["grid"]["points"] == 6 == len(P["width_m"])
    assert set(M) == {
        "fast",
        "reference",
        "mujoco_no_spin_implicitfast",
        "mujoco_near_rigid_implicitfast",
    }
    for m in M.values():
        assert m["ratio_to_fast"] == pytest.approx(m["wall_s"] / M["fast"]["wall_s"], rel=1e-12)
    # the summary statistics are those of the per-point errors, over the points exact rolling
    # carries to t_step
    ok = np.array(P["exact_no_spin_valid"])
    assert 0 < ok.sum() < len(ok)  # the tiny grid includes a lift-off point
    for key, col in (
        ("fast", "fast_error_m"),
        ("reference", "reference_error_m"),
        ("mujoco_no_spin_implicitfast", "mujoco_no_spin_implicitfast_error_m"),
    ):
        e = np.array(P[col])[ok]
        stats = M[key]["error_vs_exact_no_spin"]
        assert stats["n"] == ok.sum()
        assert stats["max_m"] == pytest.approx(e.max(), rel=1e-12)
        assert stats["median_m"] == pytest.approx(np.median(e), rel=1e-12)
    assert [t["met"] for t in s["targets"] if t["kind"] != "timing"] == [True] * 3


def test_errors_against_exact_rolling(result):
    M = result["methods"]
    # fixed-step DOP853 at 10 steps: integration error only (tests/reduced_model/test_fast.py)
    assert M["fast"]["error_vs_exact_no_spin"]["max_m"] <= 1e-6
    assert M["fast"]["deterministic"]
    assert M["fast"]["validity_mismatches"] == 0 and M["reference"]["validity_mismatches"] == 0
    assert M["reference"]["error_vs_exact_no_spin"]["max_m"] <= 1e-9  # rtol 1e-10
    ns, nr = M["mujoco_no_spin_implicitfast"], M["mujoco_near_rigid_implicitfast"]
    assert ns["like_for_like"] and not nr["like_for_like"]
    # MuJoCo's soft contact: sub-millimetre against the model it matches, centimetres against the
    # other spin mode (condim 3 lets the body spin about the normal)
    assert ns["error_vs_exact_no_spin"]["max_m"] < 2e-3
    assert nr["error_vs_exact_free"]["max_m"] < 2e-3
    assert nr["error_vs_exact_no_spin"]["median_m"] > 5e-3
    # MuJoCo's contact point and the geometric lowest point of the final pose agree
    assert ns["contact_vs_geometric_endpoint_max_m"] < 1e-12


def test_mujoco_rollout_matches_a_plain_step_loop(setup):
    """``mujoco.rollout`` over a list of models against ``mj_step`` one model at a time."""
    W = np.array([0.14, 0.26])
    S = np.array([1.3, 1.45])
    r = bench.mujoco_sweep(setup, W, S, profile="no_spin", integrator="implicitfast")
    prof = get_profile("no_spin", integrator="implicitfast")
    for i in range(2):
        body = setup.rigid_body(W[i])
        sim = build_single_body(body, "right", profile=prof)
        data = mujoco.MjData(sim.model)
        y0 = initial_state(
            body,
            "right",
            setup.orientation,
            setup.initial_angular_velocity(S[i]),
            spin="no_spin",
            contact=[0.0, 0.0],
        )
        mj_state.set_state_from_rolling(sim, data, y0, "right", "no_spin")
        for _ in range(r["nstep"]):
            mujoco.mj_step(sim.model, data)
        mujoco.mj_forward(sim.model, data)
        c = mj_state.foot_contact(sim, data, "right")
        assert c is not None
        np.testing.assert_allclose(r["end"][i], c.point_floor[:2], rtol=0, atol=1e-12)
    assert not r["contact_lost"].any()
    with pytest.raises(ValueError, match="threads must be >= 1"):
        bench.mujoco_sweep(setup, W, S, profile="no_spin", integrator="RK4", threads=0)


def test_report_section_and_text(result, tmp_path):
    from validation.report.sections.bench import section

    res = bench.bench_result(result)
    sec = section(res, tmp_path)
    assert sec.key == "bench" and sec.passed, sec.checks_table()
    assert len(sec.checks) == len(res.checks) == 4 and res.checks.passed
    assert (tmp_path / "bench_time_vs_error.png").stat().st_size > 0
    assert (tmp_path / "bench_work_precision.png").stat().st_size > 0
    assert len(sec.tables[0][1]) == 4
    assert "points" not in res.record
    # the typed fields are the record's numbers
    assert res.grid_points == result["grid"]["points"] == 6
    for k, m in result["methods"].items():
        assert res.methods[k].ratio_to_fast == m["ratio_to_fast"]
        assert res.methods[k].err_no_spin_max_m == m["error_vs_exact_no_spin"]["max_m"]
    assert [t.met for t in res.targets] == [t["met"] for t in result["targets"]]
    text = bench.format_bench(result)
    for m in result["methods"].values():
        assert m["label"] in text
    assert "targets:" in text and "like-for-like" in text


def test_cli():
    args = build_parser().parse_args(["bench", "--quick", "--threads", "2", "--json"])
    assert args.quick and args.threads == 2 and args.json
    assert main(["bench", "--threads", "0"]) == 2


def test_bench_and_report_keep_no_pyplot_state():
    """The benchmark, the design study and the report writer draw on ``Figure`` only."""
    import subprocess
    import sys

    code = (
        "import sys, validation.experiments.bench, validation.experiments.section5, validation.report.build, "
        "validation.report.figures.bench, validation.report.figures.section5; "
        "sys.exit('matplotlib.pyplot' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_equal_accuracy_interpolates_in_log_log():
    """On a power law t = c e^-p (a straight line in log-log) the interpolation is exact; above
    the curve's largest error its cheapest point bounds the time, below its smallest there is no
    equal-accuracy point."""
    c, p = 1e-3, 0.25
    curve = [{"err_max_m": e, "wall_s": c * e**-p} for e in (1e-12, 1e-9, 1e-6, 1e-3)]
    for e in (3e-11, 1e-8, 5e-5):
        t, how = wp.interpolate_time(curve, e)
        assert how == "interpolated"
        assert t == pytest.approx(c * e**-p, rel=1e-12)
    t, how = wp.interpolate_time(curve, 1e-2)
    assert how == "bound" and t == pytest.approx(c * 1e-3**-p, rel=1e-12)
    t, how = wp.interpolate_time(curve, 1e-14)
    assert how == "not reached" and np.isnan(t)
    rows = wp.equal_accuracy(curve, [{"family": "MuJoCo RK4", "setting": "dt 1 ms",
                                      "err_max_m": 1e-8, "wall_s": 2.0}])  # fmt: skip
    assert rows[0]["speedup_at_equal_accuracy"] == pytest.approx(2.0 / (c * 1e-8**-p), rel=1e-12)


def test_max_error_counts_every_rollout():
    """Every point where exact rolling is valid is counted: a rollout that lost contact keeps its
    (large) error, a non-finite endpoint is an infinite error; invalid exact points are left out."""
    exact_end = np.zeros((4, 2))
    valid = np.array([True, True, True, False])
    end = np.array([[1e-6, 0.0], [0.0, 3e-3], [np.nan, 0.0], [5.0, 5.0]])
    e = wp.max_error(end[:2], exact_end[:2], valid[:2])
    assert e["n"] == 2 and e["max_m"] == pytest.approx(3e-3)
    e = wp.max_error(end, exact_end, valid)
    assert e["n"] == 3 and e["max_m"] == np.inf


def test_work_precision_curves_are_consistent(result):
    s = result["work_precision"]
    ok = np.array(result["points"]["exact_no_spin_valid"])
    fams = {c["family"] for c in s["curves"]}
    assert fams == {"fast path", "adaptive", "MuJoCo implicitfast", "MuJoCo RK4"}
    for c in s["curves"]:
        assert c["n"] == ok.sum(), c  # every rollout where exact rolling is valid
    fast = [c for c in s["curves"] if c["family"] == "fast path"]
    assert [c["n_steps"] for c in fast] == sorted({*wp.FAST_STEPS, 10})
    errs = [c["err_max_m"] for c in fast]
    assert errs[0] > 1e3 * errs[-1]  # more steps, smaller error
    # the fast path at the design study's step count is the methods table's fast path
    f10 = next(c for c in fast if c["n_steps"] == 10)
    assert f10["err_max_m"] == pytest.approx(
        result["methods"]["fast"]["error_vs_exact_no_spin"]["max_m"], rel=1e-12
    )
    mj = [c for c in s["curves"] if c["family"].startswith("MuJoCo")]
    assert len(mj) == len(wp.MUJOCO_TIMESTEPS) * len(wp.MUJOCO_INTEGRATORS)
    assert all(c["nthread"] == result["machine"]["mujoco_threads"] for c in mj)
    for r in s["equal_accuracy"]:
        assert r["speedup_at_equal_accuracy"] == pytest.approx(
            r["wall_s"] / r["fast_wall_at_equal_error_s"], rel=1e-12, nan_ok=True
        )
    rows = {t["target"].split(" (")[0]: t for t in result["targets"]}
    eq = next(t for k, t in rows.items() if k.startswith("fast path vs MuJoCo rollout"))
    assert eq["met"] == (eq["value"] >= bench.TARGETS["equal_accuracy_speedup_min"])
