"""The study runner under faults, on real Dask clusters on loopback (no mock): worker counts out of
range, scheduler addresses where nothing, an HTTP server or another protocol answers, a scheduler
that dies during a run, a table of another study or without a study table's columns, resumed
failures, a second writer, torn reads and an interrupt.

The point tasks are :mod:`tests.study_tasks` (``run_study(task=...)``), so that no MuJoCo runs:
each test takes seconds. Servers started here listen on 127.0.0.1 and stop by themselves.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from tests import study_tasks
from tests.study_files import synthetic_boundary_study
from validation.cli import main
from validation.experiments.studies.cluster import SchedulerError, check_scheduler, make_client
from validation.experiments.studies.runner import Progress, run_study
from validation.experiments.studies.spec import load_study
from validation.experiments.studies.table import TableError, read_table, study_metadata, write_table

ROOT = Path(__file__).resolve().parents[3]
STUDY = """
name = "NAME"
case = "drops_section5"
point = "drops_fidelity"
[set]
"validation.count" = 1
[vary]
"validation.seed" = {values = SEEDS}
"""


def _study(tmp_path: Path, seeds=(1, 2, 3, 4), name: str = "faults"):
    p = tmp_path / f"{name}.toml"
    p.write_text(STUDY.replace("NAME", name).replace("SEEDS", json.dumps(list(seeds))))
    return p


def _cli(argv, capsys) -> tuple[int, str]:
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    return rc, err


@pytest.fixture(scope="module")
def client():
    c, cluster = make_client(None, 2)
    yield c
    c.close()
    cluster.close()


# ---- worker counts ------------------------------------------------------------------------------


@pytest.mark.parametrize("n", [-1, 0, 10**6])
def test_worker_count_out_of_range_is_refused_before_any_cluster(tmp_path, capsys, n):
    t0 = time.perf_counter()
    rc, err = _cli(["study", _study(tmp_path), "--workers", n, "--out", tmp_path / "t.parquet"],
                   capsys)  # fmt: skip
    assert rc == 2 and "--workers must be an integer from 1 to" in err and f"got {n}" in err, err
    assert time.perf_counter() - t0 < 10 and not (tmp_path / "t.parquet").exists()
    with pytest.raises(ValueError, match="--workers must be an integer from 1"):
        run_study(load_study(_study(tmp_path)), tmp_path / "u.parquet", n_workers=n)


# ---- scheduler addresses ------------------------------------------------------------------------


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class _Server:
    """A TCP server on loopback that runs ``serve(conn)`` per connection, for at most
    ``lifetime`` seconds (it stops by itself)."""

    def __init__(self, serve, lifetime: float = 30.0):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.stop_at = time.monotonic() + lifetime
        self.serve = serve
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def _loop(self):
        while time.monotonic() < self.stop_at:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            threading.Thread(target=self.serve, args=(conn,), daemon=True).start()
        self.sock.close()

    def close(self):
        self.stop_at = 0.0
        self.thread.join(timeout=5)


def _http_like(conn):
    """Waits for a request (as an HTTP server does), answers it, closes."""
    with conn:
        conn.settimeout(10)
        try:
            conn.recv(1024)
            conn.sendall(b"HTTP/1.0 400 Bad Request\r\n\r\n")
        except OSError:
            pass


def _ssh_like(conn):
    """Speaks first, with a banner: read as Dask's length prefix it is petabytes."""
    with conn:
        try:
            conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n")
            time.sleep(1)
        except OSError:
            pass


def test_scheduler_where_nothing_listens_is_named(tmp_path):
    port = _closed_port()
    t0 = time.perf_counter()
    with pytest.raises(SchedulerError, match=f"nothing listens at 127.0.0.1:{port}"):
        check_scheduler(f"tcp://127.0.0.1:{port}", timeout=2)
    with pytest.raises(SchedulerError, match="nothing listens"):
        run_study(load_study(_study(tmp_path)), tmp_path / "t.parquet",
                  scheduler=f"tcp://127.0.0.1:{port}", progress=False, timeout=2)  # fmt: skip
    assert time.perf_counter() - t0 < 10


def test_scheduler_on_an_http_port_is_refused_within_the_timeout(tmp_path, capsys, monkeypatch):
    import validation.limits as limits

    srv = _Server(_http_like)
    try:
        t0 = time.perf_counter()
        with pytest.raises(SchedulerError, match="sent no Dask handshake within 1 s"):
            check_scheduler(f"tcp://127.0.0.1:{srv.port}", timeout=1)
        assert time.perf_counter() - t0 < 5
        monkeypatch.setattr(limits, "SCHEDULER_TIMEOUT_S", 1.0)
        out = tmp_path / "t.parquet"
        rc, err = _cli(["study", _study(tmp_path), "--scheduler", f"tcp://127.0.0.1:{srv.port}",
                        "--out", out], capsys)  # fmt: skip
        assert rc == 2 and "not a Dask scheduler" in err and str(srv.port) in err, err
        assert time.perf_counter() - t0 < 20
    finally:
        srv.close()


def test_scheduler_speaking_another_protocol_is_named_not_a_huge_allocation():
    srv = _Server(_ssh_like)
    try:
        with pytest.raises(SchedulerError, match="not with Dask's protocol") as e:
            check_scheduler(f"127.0.0.1:{srv.port}", timeout=2)
        assert "SSH-2.0" in str(e.value) and "EiB" not in str(e.value)
    finally:
        srv.close()


@pytest.mark.parametrize("address", ["tcp://127.0.0.1", "http://127.0.0.1:80", "tcp://:99",
                                     "tcp://127.0.0.1:70000"])  # fmt: skip
def test_malformed_scheduler_address_is_named(address):
    with pytest.raises(SchedulerError, match="--scheduler"):
        check_scheduler(address, timeout=1)


@pytest.fixture
def external_cluster(tmp_path):
    """A ``dask scheduler`` and one ``dask worker`` process on loopback (they find this
    checkout's ``tests.study_tasks`` through PYTHONPATH); both stop by themselves if this process
    dies (idle timeout, death timeout)."""
    sf = tmp_path / "scheduler.json"
    dask = str(Path(sys.executable).with_name("dask"))
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
    quiet = dict(env=env, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    sched = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                              "--no-dashboard", "--scheduler-file", str(sf),
                              "--idle-timeout", "120"], **quiet)  # fmt: skip
    procs = [sched]
    try:
        t0 = time.monotonic()
        while not sf.exists() and time.monotonic() - t0 < 30:
            time.sleep(0.1)
        assert sf.exists(), "the dask scheduler did not start"
        procs.append(subprocess.Popen([dask, "worker", "--scheduler-file", str(sf), "--nworkers",
                                       "1", "--nthreads", "1", "--host", "127.0.0.1",
                                       "--no-dashboard", "--death-timeout", "20"], **quiet))  # fmt: skip
        from distributed import Client

        address = json.loads(sf.read_text())["address"]
        with Client(address, timeout="20s") as c:
            c.wait_for_workers(1, timeout=60)
        yield address, sched
    finally:
        for p in reversed(procs):
            p.kill()
            p.wait(timeout=10)


def test_scheduler_death_records_the_pending_points_as_lost(tmp_path, external_cluster):
    address, sched = external_cluster
    study = load_study(_study(tmp_path))
    out = tmp_path / "t.parquet"

    def kill_once_the_first_point_is_in():
        t0 = time.monotonic()
        while time.monotonic() - t0 < 30:
            if out.exists() and len(pd.read_parquet(out)):
                break
            time.sleep(0.05)
        sched.kill()

    threading.Thread(target=kill_once_the_first_point_is_in, daemon=True).start()
    t0 = time.perf_counter()
    r = run_study(study, out, scheduler=address, progress=False, task=study_tasks.sleepy,
                  timeout=3, flush_s=0.0)  # fmt: skip
    assert time.perf_counter() - t0 < 30
    t = read_table(out).set_index("point_id")
    assert len(t) == 4, t  # nothing lost: every point has its row
    assert r.lost == 3 and (t["status"] == "lost").sum() == 3 and (t["status"] == "ok").sum() == 1
    for err in t.loc[t["status"] == "lost", "error"]:
        assert err.startswith("the scheduler died") and address in err, err
    assert "None" not in set(t["error"].dropna())


# ---- tables -------------------------------------------------------------------------------------


def test_resume_refuses_the_table_of_another_study(client, tmp_path, capsys):
    three = load_study(_study(tmp_path, (1, 2, 3), name="three"))
    out = tmp_path / "t.parquet"
    run_study(three, out, client=client, progress=False, task=study_tasks.quick)
    assert study_metadata(out)["spec_hash"] == three.spec_hash
    one = load_study(_study(tmp_path, (1,), name="one"))
    with pytest.raises(TableError) as e:
        run_study(one, out, client=client, progress=False, resume=True, task=study_tasks.quick)
    msg = str(e.value)
    assert "'three'" in msg and "'one'" in msg and three.spec_hash in msg and one.spec_hash in msg
    assert len(read_table(out)) == 3  # the other study's table is left as it was
    rc, err = _cli(["study", _study(tmp_path, (1,), name="one"), "--resume", "--out", out], capsys)
    assert rc == 2 and "continues only the same study" in err, err


@pytest.mark.parametrize("drop", ["status", "point_id"])
def test_table_without_a_study_column_is_a_named_error(tmp_path, capsys, drop):
    out = tmp_path / "t.parquet"
    cols = {"point_id": ["a"], "point": [0], "repeat": [0], "status": ["ok"]}
    cols.pop(drop)
    pd.DataFrame(cols).to_parquet(out)
    with pytest.raises(TableError, match=rf"lacks the column\(s\) \['{drop}'\]"):
        read_table(out)
    rc, err = _cli(["study", _study(tmp_path), "--resume", "--out", out], capsys)
    assert rc == 2 and f"lacks the column(s) ['{drop}']" in err and str(out) in err, err


def test_a_table_that_is_not_parquet_or_not_a_file_is_named(tmp_path):
    bad = tmp_path / "t.parquet"
    bad.write_text("not parquet")
    with pytest.raises(ValueError, match="not a readable parquet file"):
        read_table(bad)
    with pytest.raises(ValueError, match="not a regular file"):
        read_table("/dev/zero")


def test_failed_points_run_again_on_resume_unless_kept(client, tmp_path):
    study = load_study(_study(tmp_path))
    out = tmp_path / "t.parquet"
    first = run_study(study, out, client=client, progress=False, task=study_tasks.fails_on_odd)
    assert first.failed == 2 and sorted(first.table["status"]) == ["failed", "failed", "ok", "ok"]
    kept = run_study(study, out, client=client, progress=False, resume=True, keep_failed=True,
                     task=study_tasks.quick)  # fmt: skip
    assert (
        kept.submitted == 0 and kept.skipped == 4 and (kept.table["status"] == "failed").sum() == 2
    )
    again = run_study(study, out, client=client, progress=False, resume=True,
                      task=study_tasks.quick)  # fmt: skip
    assert again.submitted == 2 and again.skipped == 2
    t = again.table
    assert len(t) == 4 and t["point_id"].is_unique and set(t["status"]) == {"ok"}


WALKING = f"""
name = "falls"
case = "{ROOT / "validation/experiments/studies/walking_case.toml"}"
point = "synthetic_boundary"
[vary]
"validation.leg_share" = {{values = [0.1, 0.45]}}
"""


def test_a_fall_is_a_result_kept_on_resume(client, tmp_path):
    """A walking point that falls (``walked = 0``) ran: its row is ``ok`` and is not re-run;
    only a point that raised is a failure."""
    from validation.experiments.studies.points import SYNTHETIC_FALL_SHARE

    p = tmp_path / "falls.toml"
    p.write_text(WALKING)
    study = load_study(p)
    out = tmp_path / "t.parquet"
    first = run_study(study, out, client=client, progress=False)
    t = first.table.set_index("validation.leg_share")
    assert 0.45 > SYNTHETIC_FALL_SHARE and t.loc[0.45, "walked"] == 0.0
    assert set(t["status"]) == {"ok"} and first.failed == 0
    again = run_study(study, out, client=client, progress=False, resume=True)
    assert again.submitted == 0 and again.skipped == 2


BOUNDARY = synthetic_boundary_study()


def test_an_adaptive_search_reruns_its_failed_points_on_resume(client, tmp_path):
    """The search's failed rows (a point that raised) run again on resume, as a grid's do; its
    falls (``walked = 0``: a failure of the claim, not of the point) are reused."""
    p = tmp_path / "b.toml"
    p.write_text(BOUNDARY)
    study = load_study(p)
    out = tmp_path / "b.parquet"
    first = run_study(study, out, client=client, progress=False,
                      task=study_tasks.synthetic_failing_low)  # fmt: skip
    n_failed = int((first.table["status"] == "failed").sum())
    n_fell = int((first.table["walked"] == 0).sum())
    assert n_failed > 0 and n_fell > 0
    again = run_study(study, out, client=client, progress=False, resume=True)
    # none of the failed rows is reused; the search asks again for those it still needs
    assert again.skipped == len(first.table) - n_failed and 0 < again.submitted <= n_failed
    assert (again.table["status"] == "ok").all() and (again.table["walked"] == 0).sum() >= n_fell
    kept = run_study(study, out, client=client, progress=False, resume=True, keep_failed=True)
    assert kept.submitted == 0


# ---- one writer, atomic tables, interrupts ------------------------------------------------------


def test_a_second_writer_is_refused_with_the_holders_pid(client, tmp_path, capsys):
    study = load_study(_study(tmp_path))
    out = tmp_path / "t.parquet"
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        lock = out.with_name(f".{out.name}.lock")
        lock.write_text(str(holder.pid))
        with pytest.raises(FileExistsError, match=f"being written by process {holder.pid}"):
            run_study(study, out, client=client, progress=False, task=study_tasks.quick)
        rc, err = _cli(["study", _study(tmp_path), "--out", out], capsys)
        assert rc == 2 and str(holder.pid) in err, err
        assert not out.exists() and lock.read_text() == str(holder.pid)
    finally:
        holder.kill()
        holder.wait()
    # its writer gone, the lock is stale: taken over, and removed after the run
    r = run_study(study, out, client=client, progress=False, task=study_tasks.quick)
    assert len(r.table) == 4 and not lock.exists()


def test_tables_are_replaced_atomically_under_concurrent_writers_and_readers(tmp_path):
    out = tmp_path / "t.parquet"
    cols = ["point_id", "point", "repeat"]
    rows = {n: [{"point_id": f"p{i}", "point": i, "repeat": 0, "status": "ok", "v": float(n)}
                for i in range(n)] for n in (50, 80)}  # fmt: skip
    write_table(rows[50], out, cols)
    errors, reads = [], []

    def writer(n):
        try:
            for _ in range(40):
                write_table(rows[n], out, cols, {"spec_hash": "x"})
        except Exception as exc:  # noqa: BLE001 - collected for the assertion
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(n,)) for n in (50, 80)]
    for th in threads:
        th.start()
    while any(th.is_alive() for th in threads):
        df = read_table(out)  # never torn: the old table or the new one
        reads.append(len(df))
        assert set(df["v"]) <= {50.0, 80.0} and len(df) == df["v"].iloc[0]
    for th in threads:
        th.join()
    assert not errors, errors
    assert reads and set(reads) <= {50, 80}
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary file left


def test_an_interrupt_cancels_the_running_tasks_and_keeps_the_results(client, tmp_path,
                                                                       monkeypatch):  # fmt: skip
    study = load_study(_study(tmp_path, (1, 2, 3, 4, 5, 6)))
    out = tmp_path / "t.parquet"
    real = Progress.update

    def interrupted(self, ok):  # Ctrl-C arriving while the results come in
        real(self, ok)
        raise KeyboardInterrupt

    monkeypatch.setattr(Progress, "update", interrupted)
    with pytest.raises(KeyboardInterrupt) as e:
        run_study(study, out, client=client, progress=True, task=study_tasks.sleepy)
    assert e.value is not None  # the traceback (and the run's futures) are still referenced

    def tasks():
        return client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks))

    t0 = time.monotonic()
    while tasks() and time.monotonic() - t0 < 5:
        time.sleep(0.05)
    assert tasks() == 0, "the interrupted run left tasks on the cluster"
    t = read_table(out)
    assert len(t) == 1 and t["status"].iloc[0] == "ok"  # the finished point is kept
    assert not out.with_name(f".{out.name}.lock").exists()


def test_study_out_that_cannot_be_written_is_refused_before_computing(tmp_path, capsys,
                                                                      monkeypatch):  # fmt: skip
    import validation.experiments.studies.runner as run

    def never(*a, **k):
        raise AssertionError("the study ran before its --out was checked")

    monkeypatch.setattr(run, "run_study", never)
    rc, err = _cli(["study", _study(tmp_path), "--out", "/sys/testbed/t.parquet"], capsys)
    assert rc == 2 and "--out '/sys/testbed/t.parquet' cannot be written" in err, err


def test_plot_without_a_table_runs_the_study_then_draws_it(tmp_path, capsys, client):
    """``--plot`` with no table yet runs the study into its table first, then draws the maps
    from it; a second ``--plot`` reads the table and runs nothing."""
    out = tmp_path / "t.parquet"
    study = _study(tmp_path, seeds=(1, 2), name="plotted")
    argv = ["study", study, "--plot", "--scheduler", client.scheduler.address, "--out", out]
    rc, err = _cli(argv, capsys)
    assert rc == 0, err
    assert "no results table yet: the study runs first" in err and "2 point(s) run" in err, err
    assert len(read_table(out)) == 2 and any((tmp_path / "t").glob("*.png"))
    rc, err = _cli(argv, capsys)
    assert rc == 0 and "point(s) run" not in err, err


def test_plot_after_a_run_with_a_failed_point_exits_1(tmp_path, capsys, client, monkeypatch):
    """The run ``--plot`` starts reports its failed points by the exit status, as a run without
    ``--plot`` does (the figures are still drawn from the rows that ran)."""
    import dataclasses

    from validation.experiments.studies import runner

    real = runner.run_study

    def one_failed(*a, **k):
        return dataclasses.replace(real(*a, **k), failed=1)

    monkeypatch.setattr(runner, "run_study", one_failed)
    out = tmp_path / "t.parquet"
    argv = ["study", _study(tmp_path, seeds=(1, 2), name="plotted_failing"), "--plot",
            "--scheduler", client.scheduler.address, "--out", out]  # fmt: skip
    rc, err = _cli(argv, capsys)
    assert rc == 1 and "(1 failed)" in err and any((tmp_path / "t").glob("*.png")), err


def test_module_study_check_states_the_work_and_runs_nothing(capsys, monkeypatch):
    import validation.experiments.studies.section5_robustness as s5

    def never(*a, **k):
        raise AssertionError("--check ran the study")

    monkeypatch.setattr(s5, "run_sizes", never)
    for size, optima in (("report", 8), ("full", 16)):
        assert main(["study", "section5_robustness", "--check", "--size", size]) == 0
        out = capsys.readouterr().out
        assert f"({optima} optima)" in out and "nothing run" in out, out
