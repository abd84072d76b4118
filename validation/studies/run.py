"""Running a study on dask.distributed, streaming its tidy results table to parquet.

One task per point (:func:`validation.studies.points.run_point`), on a ``LocalCluster`` (one
single-threaded worker process per core, loopback only) or on an existing cluster given by its
scheduler address: the same code path either way, only the :class:`~distributed.Client` differs.
Results come back as they finish (``as_completed``); the table is rewritten atomically (a temporary
file, then ``os.replace``) at most every ``flush_s`` seconds and at the end, also when the run is
interrupted, so ``resume=True`` re-runs only the points that have no ``ok`` row yet.

The table (``pandas.read_parquet(path)``) has a row per point and repeat: ``point_id``, ``point``
(index of the parameter combination), ``repeat``, one column per varied dotted path, one
``perturbed:<path>`` column per repeat perturbation, the metrics (units in the names), ``status``
(``ok``/``failed``), ``error``, ``wall_s``, ``cpu_s``, ``worker``, ``git_rev`` and ``run_id`` (the start time
of the run that produced the row).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import pandas as pd

from .points import run_point, warm_up
from .spec import Study

__all__ = ["StudyRun", "git_revision", "make_client", "read_table", "run_study"]

ROOT = Path(__file__).resolve().parents[2]
#: One thread per worker process for numpy/MuJoCo: two workers must not oversubscribe two cores.
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
META = ("point_id", "point", "repeat")
TAIL = ("status", "error", "wall_s", "cpu_s", "worker", "git_rev", "run_id")


def git_revision() -> str:
    """``HEAD``'s short hash, with ``+dirty`` if tracked files differ from it; ``unknown`` outside
    a git checkout."""
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "--short=12", "HEAD"],
            cwd=ROOT, capture_output=True, text=True, timeout=10, check=True,
        ).stdout.strip()  # fmt: skip
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=ROOT, capture_output=True, text=True, timeout=10,
        ).stdout.strip()  # fmt: skip
        return rev + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def make_client(scheduler: str | None = None, n_workers: int | None = None):
    """A Client on the cluster at ``scheduler``, or on a new LocalCluster of ``n_workers``
    (default: one per core). Returns ``(client, cluster_or_None)``; close both."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        return Client(scheduler, timeout="20s"), None
    os.environ.update(THREAD_ENV)  # inherited by the spawned worker processes
    cluster = LocalCluster(
        n_workers=n_workers or os.cpu_count() or 1,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        host="127.0.0.1",
        env=dict(THREAD_ENV),
    )
    return Client(cluster), cluster


def read_table(path: str | Path) -> pd.DataFrame:
    """The results table of a study (empty if it has not been written yet)."""
    path = Path(path)
    return pd.read_parquet(path) if path.exists() else pd.DataFrame()


def _write(rows: list[dict], path: Path, columns: list[str]) -> None:
    df = pd.DataFrame(rows)
    metrics = sorted(c for c in df.columns if c not in columns and c not in TAIL)
    order = [c for c in columns if c in df.columns] + metrics + [c for c in TAIL if c in df]
    df = df[order]
    for c in ("error", "worker", "git_rev", "run_id", "status"):
        if c in df:
            df[c] = df[c].astype("string")
    tmp = path.with_name(f".{path.name}.tmp")
    path.parent.mkdir(parents=True, exist_ok=True)
    df.to_parquet(tmp, index=False)
    os.replace(tmp, path)


class Progress:
    """``study NAME: 12/40 (1 failed) 2.1 pt/s ETA 14 s`` on stderr: redrawn in place on a
    terminal, else one line every 10 % of the points."""

    def __init__(self, label: str, total: int, done: int = 0, stream=None):
        self.label, self.total, self.done, self.failed = label, total, done, 0
        self.stream = stream or sys.stderr
        self.t0, self.start_done = time.perf_counter(), done
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self.every = max(1, total // 10)

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += not ok
        if self.tty or self.done % self.every == 0 or self.done == self.total:
            dt = time.perf_counter() - self.t0
            rate = (self.done - self.start_done) / dt if dt > 0 else 0.0
            eta = (self.total - self.done) / rate if rate > 0 else float("nan")
            msg = (
                f"study {self.label}: {self.done}/{self.total} ({self.failed} failed) "
                f"{rate:.2f} pt/s ETA {eta:.0f} s"
            )
            self.stream.write(("\r" + msg + " " * 8) if self.tty else msg + "\n")
            if self.tty and self.done == self.total:
                self.stream.write("\n")
            self.stream.flush()


@dataclass
class StudyRun:
    table: pd.DataFrame
    path: Path
    submitted: int  # points run by this call
    skipped: int  # points already ok in the table (resume)
    failed: int  # failed points of this call
    wall_s: float  # first submission to last result (the cluster's start excluded)
    n_workers: int


def run_study(
    study: Study,
    out: str | Path,
    *,
    scheduler: str | None = None,
    n_workers: int | None = None,
    client=None,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
    flush_s: float = 1.0,
    max_points: int | None = None,
) -> StudyRun:
    """Run every point of ``study`` and write the table to ``out`` (parquet).

    Args:
        scheduler: address of an existing Dask scheduler; default: a new LocalCluster.
        n_workers: LocalCluster size (default: one per core).
        client: an existing ``distributed.Client`` to use (neither created nor closed here).
        resume: skip the points that already have an ``ok`` row in ``out``; failed ones re-run.
        overwrite: start again even if ``out`` exists.
        max_points: stop after this many results (an interrupted run, for tests).

    Raises:
        FileExistsError: ``out`` exists and neither ``resume`` nor ``overwrite`` is given.
    """
    out = Path(out)
    if out.exists() and not (resume or overwrite):
        raise FileExistsError(
            f"{out} exists: give --resume to continue that study, or --overwrite to start again"
        )
    old = read_table(out) if resume else pd.DataFrame()
    done = set(old.loc[old["status"] == "ok", "point_id"]) if len(old) else set()
    keep = [r for r in old.to_dict("records") if r["point_id"] in done]
    todo = [p for p in study.points if p.id not in done]
    if max_points is not None:
        todo_run = todo[:max_points]
    else:
        todo_run = todo
    columns = [*META, *study.params, *[f"perturbed:{p.path}" for p in study.perturbations]]
    rev, run_id = git_revision(), datetime.now(UTC).isoformat(timespec="seconds")
    token = uuid.uuid4().hex[:8]  # task keys unique to this call: a resumed run never aliases
    by_id = {p.id: p for p in study.points}
    rows = list(keep)
    prog = Progress(study.label, len(study.points), len(keep)) if progress else None

    own = client is None
    cluster = None
    if own:
        client, cluster = make_client(scheduler, n_workers)
    n = len(client.scheduler_info(n_workers=-1)["workers"]) if todo_run else 0
    failed, last_flush, t0 = 0, time.perf_counter(), time.perf_counter()
    futures = []
    try:
        from distributed import as_completed

        futures = [
            client.submit(
                run_point,
                {"id": p.id, "point": study.point, "data": p.data, "source": study.case},
                key=f"point-{p.id}-{token}",
                pure=False,
            )
            for p in todo_run
        ]
        for fut in as_completed(futures):
            p = by_id[fut.key.split("-")[1]]
            if fut.status == "finished":
                res = fut.result()
            else:  # the task itself died (a worker lost, a cancelled future)
                res = {"point_id": p.id, "status": "failed", "error": repr(fut.exception()),
                       "wall_s": float("nan"), "worker": None}  # fmt: skip
            row = {"point_id": p.id, "point": p.index, "repeat": p.repeat, **p.params}
            row.update({f"perturbed:{k}": v for k, v in p.perturbed.items()})
            row.update(res, git_rev=rev, run_id=run_id)
            rows.append(row)
            failed += row["status"] != "ok"
            if prog:
                prog.update(row["status"] == "ok")
            if time.perf_counter() - last_flush >= flush_s:
                _write(rows, out, columns)
                last_flush = time.perf_counter()
        wall = time.perf_counter() - t0
    finally:
        for f in futures:
            if not f.done():
                f.cancel()
        if rows:
            _write(rows, out, columns)
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
    return StudyRun(read_table(out), out, len(todo_run), len(keep), failed, wall, n)


def bench(study: Study, workers=(1, 2), out_dir: str | Path | None = None, progress=None) -> dict:
    """Wall time of ``study`` on LocalClusters of each size in ``workers`` (warmed up, the
    cluster's start excluded), their ratio, and the per-point scheduling overhead:
    ``(wall - sum(point wall_s) / n_workers) / n_points``, also as % of the mean point time."""
    import tempfile

    say = progress or (lambda m: None)
    out_dir = Path(out_dir or tempfile.mkdtemp(prefix="study-bench-"))
    res = {"points": len(study.points), "runs": []}
    for n in workers:
        t = time.perf_counter()
        client, cluster = make_client(None, n)
        start = time.perf_counter() - t
        try:
            client.run(warm_up)
            r = run_study(
                study, out_dir / f"bench-{n}.parquet", client=client, overwrite=True,
                progress=False,
            )  # fmt: skip
        finally:
            client.close()
            cluster.close()
        ok = r.table[r.table["status"] == "ok"]
        busy = float(r.table["wall_s"].sum())
        over = (r.wall_s - busy / n) / len(r.table)
        run = {
            "workers": n,
            "cluster_start_s": start,
            "wall_s": r.wall_s,
            "point_mean_s": float(ok["wall_s"].mean()),
            "overhead_per_point_s": over,
            "overhead_pct_of_point": 100 * over / float(ok["wall_s"].mean()),
            "failed": int((r.table["status"] != "ok").sum()),
            # CPU time over wall time of the points: 1.0 when each worker had a core to itself
            "cpu_share": float(r.table["cpu_s"].sum() / busy),
        }
        res["runs"].append(run)
        say(
            f"{n} worker(s): {r.wall_s:.2f} s for {len(r.table)} points (cluster start "
            f"{start:.2f} s), mean point {run['point_mean_s']:.3f} s, overhead "
            f"{1e3 * over:.1f} ms/point = {run['overhead_pct_of_point']:.1f} % of a point; "
            f"points got {100 * run['cpu_share']:.0f} % of a core"
        )
    if len(res["runs"]) >= 2:
        res["speedup"] = res["runs"][0]["wall_s"] / res["runs"][-1]["wall_s"]
    return res
