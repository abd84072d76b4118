"""The benchmark's machinery on a tiny grid: what it reports is consistent and its MuJoCo endpoints
match an independent plain ``mj_step`` loop. No timing assertions: timing targets live in the
benchmark's output only (docs/performance.md)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mujoco_models import state as mj_state
from mujoco_models.profiles import get_profile
from mujoco_models.single_body import build_single_body
from reduced_model import design
from reduced_model.rolling import initial_state
from validation import bench
from validation.cli import build_parser, main

TINY = (10, 13)  # 3 widths x 2 speeds of the 21 x 26 grid
VARIANTS = (("no_spin", "implicitfast"), ("near_rigid", "implicitfast"))


@pytest.fixture(scope="module")
def setup():
    return design.default_setup()


@pytest.fixture(scope="module")
def result(setup):
    return bench.run_bench(setup, stride=TINY, variants=VARIANTS, fast_repeats=2, design_repeats=1)


def test_grid_points_are_the_sweep_grid(setup):
    W, S = bench.grid_points(setup)
    tab = design.sweep(setup).table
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
    # fixed-step DOP853 at 10 steps: integration error only (tests/test_fast.py)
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
    sec = bench.bench_section(tmp_path, result=result)
    assert sec.key == "bench" and sec.passed, sec.checks_table()
    assert (tmp_path / "bench_time_vs_error.png").stat().st_size > 0
    assert len(sec.tables[0][1]) == 4
    assert "points" not in sec.summary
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
        "import sys, validation.bench, validation.section5, validation.report.build, "
        "validation.figures.bench, validation.figures.section5; "
        "sys.exit('matplotlib.pyplot' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
