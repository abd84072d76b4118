"""The benchmark as a report section."""

from __future__ import annotations

import importlib
import time
from pathlib import Path

from ..report.section import Check, Section
from .runner import run_bench
from .tables import TARGETS, format_bench, methods_table, targets_table

__all__ = ["bench_section"]


def _checks(s: dict) -> list[Check]:
    """The accuracy and evaluation-count targets, which do not depend on the machine."""
    M, d = s["methods"], s["design_loop"]
    return [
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
    from ..figures.bench import fig_time_vs_error

    t0 = time.perf_counter()
    s = (
        result
        if result is not None
        else run_bench(quick=quick, threads=threads, progress=progress, **bench_kwargs)
    )
    # the package docstring after its first paragraph is the section's text
    doc = importlib.import_module(__package__).__doc__.split("\n\n", 1)[1]
    sec = Section(
        "bench",
        "Performance: fast path vs reference path vs MuJoCo rollout",
        text=doc + "\n\n```\n" + format_bench(s) + "\n```\n",
    )
    methods = methods_table(s)
    sec.tables.append(("methods (wall time, ratio to the fast path, endpoint error)", methods))
    sec.tables.append(("targets", targets_table(s)))
    sec.checks = _checks(s)
    sec.summary = {k: v for k, v in s.items() if k != "points"}
    if out_dir is not None:
        path = fig_time_vs_error(
            methods,
            Path(out_dir) / "bench_time_vs_error.png",
            target_m=TARGETS["fast_endpoint_error_max_m"],
        )
        sec.figures.append(("Wall time vs endpoint error of each method", path))
    sec.wall_s = time.perf_counter() - t0
    return sec
