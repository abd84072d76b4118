"""Study files and their execution on a real dask.distributed cluster (no mock).

A module-scoped LocalCluster of 2 single-threaded worker processes runs tiny studies of the drops
case (one drop per point); a scheduler and a worker started as separate processes run the same
study file by address. Everything listens on 127.0.0.1.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from validation.studies.maps import summarize
from validation.studies.run import make_client, run_study
from validation.studies.spec import StudyError, load_study, parse_study

METRICS = ["loss_rel_err_eq27_max", "angvel_err_eq27_max_rad_s", "linvel_err_eq27_max_m_s",
           "restitution_eff_mean"]  # fmt: skip

TINY = """
name = "tiny"
case = "drops_section5"
point = "drops_fidelity"
[set]
"validation.count" = 1
[vary]
"mujoco.damping_ratio" = {values = [0.7, 1.0]}
[repeat]
count = REPEATS
seed = 3
"validation.seed" = {uniform = [1, 1000]}
[bounds]
loss_rel_err_eq27_max = 0.03
"""


def _study(tmp_path: Path, text: str = TINY, repeats: int = 1, name: str = "tiny.toml"):
    p = tmp_path / name
    p.write_text(text.replace("REPEATS", str(repeats)))
    return p


@pytest.fixture(scope="module")
def client():
    c, cluster = make_client(None, 2)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def local_table(client, tmp_path_factory):
    """The tiny study (2 points) on the LocalCluster, shared by the end-to-end tests."""
    d = tmp_path_factory.mktemp("local")
    r = run_study(load_study(_study(d)), d / "tiny.parquet", client=client, progress=False)
    return r


def test_tiny_study_end_to_end(local_table):
    t = local_table.table
    assert len(t) == 2 and set(t["status"]) == {"ok"}
    assert t["error"].isna().all()
    for col in ("point_id", "repeat", "mujoco.damping_ratio", "perturbed:validation.seed",
                *METRICS, "wall_s", "cpu_s", "worker", "git_rev", "run_id"):  # fmt: skip
        assert col in t.columns, col
    assert t["point_id"].is_unique
    assert (t["wall_s"] > 0).all() and t["worker"].str.startswith("tcp://127.0.0.1:").all()
    # the file on disk is the table
    disk = pd.read_parquet(local_table.path)
    pd.testing.assert_frame_equal(disk, t)
    s = summarize(t, ["mujoco.damping_ratio"], {"loss_rel_err_eq27_max": ("<=", 0.03)})
    assert set(s["metric"]) >= set(METRICS)


def test_point_loss_error_matches_the_drops_runner(local_table):
    """The point function's energy-loss error against the drops case runner's own (a separate
    implementation of the same drops), for the same case data."""
    from validation.cases import parse_validation_case

    try:
        from validation.kinds import run_case
    except ImportError:
        from validation.harness import run_case
    study = load_study(local_table.path.with_suffix(".toml"))
    p = study.points[0]
    sec = run_case(parse_validation_case(p.data, "point 0"))
    row = local_table.table.set_index("point_id").loc[p.id]
    ref = sec.summary["metrics"]["loss_rel_err_eq27_max"]
    assert row["loss_rel_err_eq27_max"] == pytest.approx(ref, rel=1e-9)  # same MuJoCo run


def test_resume_reruns_no_finished_point(client, tmp_path):
    study = load_study(_study(tmp_path, repeats=2))
    out = tmp_path / "tiny.parquet"
    first = run_study(study, out, client=client, progress=False, max_points=2)  # interrupted
    assert first.submitted == 2 and len(first.table) == 2
    with pytest.raises(FileExistsError, match="--resume"):
        run_study(study, out, client=client, progress=False)
    second = run_study(study, out, client=client, progress=False, resume=True)
    assert second.skipped == 2 and second.submitted == 2
    t = second.table
    assert len(t) == 4 and t["point_id"].is_unique and set(t["status"]) == {"ok"}
    # the rows of the first run are kept as they were: not re-run
    kept = t.set_index("point_id").loc[first.table["point_id"]]
    assert (kept["run_id"].to_numpy() == first.table["run_id"].to_numpy()).all()
    assert np.array_equal(kept["wall_s"].to_numpy(), first.table["wall_s"].to_numpy())
    third = run_study(study, out, client=client, progress=False, resume=True)
    assert third.submitted == 0 and len(third.table) == 4


def test_failing_point_is_recorded_and_the_study_goes_on(client, tmp_path):
    # a 0.5 m gap is a valid case (gap_mm > 0) but no drop reaches the floor in the recorded 0.2 s
    text = TINY.replace('"mujoco.damping_ratio" = {values = [0.7, 1.0]}',
                        '"validation.gap_mm" = {values = [1.0, 500.0]}')  # fmt: skip
    r = run_study(load_study(_study(tmp_path, text)), tmp_path / "f.parquet", client=client,
                  progress=False)  # fmt: skip
    t = r.table.set_index("validation.gap_mm")
    assert r.failed == 1 and t.loc[1.0, "status"] == "ok"
    assert t.loc[500.0, "status"] == "failed" and "no impact" in t.loc[500.0, "error"]
    assert np.isnan(t.loc[500.0, "loss_rel_err_eq27_max"])
    s = summarize(r.table, ["validation.gap_mm"], {})
    assert s.set_index("validation.gap_mm").loc[500.0, "breaks"].all()


@pytest.mark.parametrize(
    "old, new, field",
    [
        ('"mujoco.damping_ratio" = {values', '"mujoco.damping_rate" = {values', "damping_rate"),
        ("{values = [0.7, 1.0]}", "{values = [0.7, -1.0]}", "vary.mujoco.damping_ratio"),
        ("{values = [0.7, 1.0]}", "{linspace = [0.7], num = 3}", "vary.mujoco.damping_ratio"),
        ("{values = [0.7, 1.0]}", "{linspace = [0.7, 1.0]}", "vary.mujoco.damping_ratio"),
        ('"validation.count" = 1', '"validation.count" = 0', "set.validation.count"),
        ('"validation.seed" = {uniform', '"validation.sed" = {uniform', "repeat.validation.sed"),
        ("loss_rel_err_eq27_max = 0.03", "loss_err = 0.03", "bounds.loss_err"),
        ('point = "drops_fidelity"', 'point = "drops"', "point"),
        ('case = "drops_section5"', 'case = "no_such_case"', "case"),
        ('"mujoco.damping_ratio"', '"feet.right.semi_axes[7]"', "feet.right.semi_axes[7]"),
    ],
)
def test_bad_study_file_is_rejected_naming_the_field(tmp_path, old, new, field):
    assert old in TINY
    with pytest.raises(StudyError) as e:
        load_study(_study(tmp_path, TINY.replace(old, new)))
    assert field in str(e.value), str(e.value)


def test_study_points_are_stable_and_seeded():
    a, b = load_study("impact_fidelity", "report"), load_study("impact_fidelity", "report")
    assert [p.id for p in a.points] == [p.id for p in b.points]
    assert len({p.id for p in a.points}) == len(a.points) == 4 * 4 * 2
    # the same perturbation at every point (common random numbers), another at each repeat
    seeds = {(p.repeat, p.perturbed["validation.seed"]) for p in a.points}
    assert len(seeds) == 2
    assert len(load_study("impact_fidelity", "bench").points) == 40
    s = parse_study(
        {"name": "r", "case": "drops_section5", "point": "drops_fidelity",
         "vary": {"mujoco.damping_ratio": {"uniform": [0.5, 1.5]},
                  "mujoco.time_constant": {"values": [0.001, 0.002]}},
         "sample": {"count": 3, "seed": 5}},
        "inline",
    )  # fmt: skip
    assert len(s.points) == 6
    assert all(0.5 <= p.params["mujoco.damping_ratio"] <= 1.5 for p in s.points)


@pytest.fixture(scope="module")
def external_scheduler(tmp_path_factory):
    """``dask scheduler`` and ``dask worker`` as separate processes on loopback; they also stop by
    themselves (scheduler idle timeout, worker death timeout) if this process dies."""
    d = tmp_path_factory.mktemp("dask")
    sf = d / "scheduler.json"
    dask = str(Path(sys.executable).with_name("dask"))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}  # fmt: skip
    sched = subprocess.Popen(
        [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(sf), "--idle-timeout", "300"],
        cwd=d, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    procs = [sched]
    try:
        t0 = time.monotonic()
        while not sf.exists() and time.monotonic() - t0 < 30:
            time.sleep(0.1)
        assert sf.exists(), "the dask scheduler did not start"
        procs.append(subprocess.Popen(
            [dask, "worker", "--scheduler-file", str(sf), "--nworkers", "1", "--nthreads", "1",
             "--host", "127.0.0.1", "--no-dashboard", "--death-timeout", "60"],
            cwd=d, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        ))  # fmt: skip
        yield json.loads(sf.read_text())["address"]
    finally:
        for p in reversed(procs):
            p.terminate()
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)


def test_same_study_file_on_a_cluster_by_address(external_scheduler, local_table, tmp_path):
    from distributed import Client

    with Client(external_scheduler, timeout="20s") as c:
        c.wait_for_workers(1, timeout=60)
    assert external_scheduler.startswith("tcp://127.0.0.1:")
    r = run_study(load_study(local_table.path.with_suffix(".toml")), tmp_path / "x.parquet",
                  scheduler=external_scheduler, progress=False)  # fmt: skip
    assert r.n_workers == 1 and set(r.table["status"]) == {"ok"}
    a = local_table.table.set_index("point_id").sort_index()
    b = r.table.set_index("point_id").sort_index()
    assert list(a.index) == list(b.index)
    # the same MuJoCo runs in another process: equal to the last bit
    np.testing.assert_array_equal(a[METRICS].to_numpy(), b[METRICS].to_numpy())


@pytest.mark.parametrize("n_params", [1, 2, 3])
def test_fidelity_maps_draw_lines_heatmaps_and_small_multiples(tmp_path, n_params):
    """A synthetic results table (no simulation): the maps are drawn and mark the breaking
    region; the summary's band contains the mean and the bound decides ``breaks``."""
    axes = {
        "mujoco.time_constant": {"geomspace": [0.001, 0.01], "num": 3},
        "mujoco.damping_ratio": {"values": [0.5, 1.0]},
        "validation.tilt_deg_max": {"values": [4.0, 8.0]},
    }
    vary = dict(list(axes.items())[:n_params])
    study = parse_study(
        {"name": "syn", "case": "drops_section5", "point": "drops_fidelity", "vary": vary,
         "repeat": {"count": 3, "seed": 1, "validation.seed": {"uniform": [1, 100]}},
         "bounds": {"loss_rel_err_eq27_max": {"max": 0.05}}},
        "inline",
    )  # fmt: skip
    rng = np.random.default_rng(0)
    rows = [
        {"point_id": p.id, "point": p.index, "repeat": p.repeat, **p.params,
         "loss_rel_err_eq27_max": 10 * p.params["mujoco.time_constant"] + 0.01 * rng.random(),
         "status": "ok" if p.index != 1 else "failed", "error": None, "wall_s": 0.1}
        for p in study.points
    ]  # fmt: skip
    from validation.figures.studies import plot_study

    s = summarize(pd.DataFrame(rows), study.params, study.bounds)
    ok = s[s["n_failed"] == 0]
    assert (ok["lo"] <= ok["mean"]).all() and (ok["mean"] <= ok["hi"]).all()
    assert (ok["breaks"] == (ok["mean"] > 0.05)).all() and s[s["n_failed"] > 0]["breaks"].all()
    figs = plot_study(s, study, tmp_path)
    assert len(figs) == 1 and figs[0][1].stat().st_size > 10_000
