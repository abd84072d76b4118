"""The benchmark as a report section."""

from __future__ import annotations

import importlib
import time
from pathlib import Path

from ..report.section import Check, Section
from .runner import run_bench
from .tables import (
    TARGETS,
    equal_accuracy_table,
    format_bench,
    methods_table,
    scaling_table,
    targets_table,
    work_precision_table,
)

__all__ = ["REPORT_SIZE", "bench_section"]

#: What the report runs (with ``quick``: the 5 x 6 sub-grid): fewer repeats, and the numpy
#: reference timed up to the 546-rollout sweep only, to keep the section near 20 s.
#: ``testbed bench`` runs the full size.
REPORT_SIZE = {"fast_repeats": 3, "design_repeats": 1, "numpy_max": 546}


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
    threads: int | None = None,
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
        else run_bench(
            quick=quick, threads=threads, progress=progress, **{**REPORT_SIZE, **bench_kwargs}
        )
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
    wp = work_precision_table(s)
    if len(wp):
        sec.tables.append(("work-precision (wall time vs max endpoint error)", wp))
        sec.tables.append(("speedup of the fast path at equal accuracy", equal_accuracy_table(s)))
    if len(scaling_table(s)):
        sec.tables.append(("time per rollout against batch size", scaling_table(s)))
    sec.tables.append(("targets (met / missed in this run)", targets_table(s)))
    sec.checks = _checks(s)
    sec.summary = {k: v for k, v in s.items() if k != "points"}
    if out_dir is not None:
        path = fig_time_vs_error(
            methods,
            Path(out_dir) / "bench_time_vs_error.png",
            target_m=TARGETS["fast_endpoint_error_max_m"],
        )
        sec.figures.append(
            (
                "Wall time vs endpoint error of each method at the report's settings: lower left "
                "is better; the fast path should sit far left and far down of every MuJoCo point",
                path,
            )
        )
        if len(wp):
            from ..figures.bench import fig_work_precision

            path = fig_work_precision(
                wp, Path(out_dir) / "bench_work_precision.png", points=s["grid"]["points"]
            )
            sec.figures.append(
                (
                    "Work-precision diagram (log-log): each curve is one method over its step, "
                    "tolerance or timestep; read the speedup at equal accuracy horizontally "
                    "between the curves, and see that MuJoCo's error stops falling with its "
                    "timestep",
                    path,
                )
            )
    sec.wall_s = time.perf_counter() - t0
    return sec
