"""The machine measurements of the benchmark: the full 546-rollout sweep on the numpy
reference, the compiled core on one thread and on every core; one 1 s rollout (fast path and
adaptive); the batch-size scaling table (1, 10, 100, 546, 10^4 rollouts); the kernel against the
machine (flops of one right-hand side, its GFlop/s and the fraction of a peak measured in the
same run); the fixed cost of a small call; the batch size from which threads pay, as the machine
is and with every core busy; the start-up cost of a fresh process with warm kernels and the first
use of the design path from an empty cache. The measuring functions are
:mod:`validation.experiments.bench.probes`'s.
"""

from __future__ import annotations

import os

import numpy as np

from validation.experiments.bench import probes as perf

__all__ = ["SCALING_SIZES", "full_sweep_timings", "performance"]

SCALING_SIZES = (1, 10, 100, 546, 10_000)
#: The thread crossover's batch sizes in quick mode (the full run: perf.CROSSOVER_SIZES).
QUICK_CROSSOVER_SIZES = (16, 64, 128, 546)


def full_sweep_timings(setup, repeats: int = 7) -> dict:
    """The full-grid sweep (``setup.n_steps`` steps): numpy, compiled 1 thread, all cores (forced)
    and the default method (s), measured in alternation in this run."""
    from reduced_model.solvers.compiled import Compiled

    ncores = os.cpu_count() or 1
    _, _, foot, y0 = perf.sweep_inputs(setup)
    t = perf.timed(perf.batch_variants(setup, foot, y0, ncores), repeats)
    return {
        "rollouts": int(len(y0)),
        "n_steps": setup.n_steps,
        "numpy_s": t["numpy"],
        "compiled_1_thread_s": t["1 thread"],
        "compiled_all_s": t["all"],
        "compiled_default_s": t["default"],
        "default_threads": Compiled().threads_for(len(y0)),
        "threads": ncores,
        "speedup_vs_numpy": t["numpy"] / t["all"],
        "threads_speedup": t["1 thread"] / t["all"],
        "load_average_1min": float(os.getloadavg()[0]),
    }


def performance(
    setup,
    *,
    repeats: int = 7,
    scaling_sizes=SCALING_SIZES,
    startup: bool = True,
    numpy_max: int = 10_000,
    quick: bool = False,
    crossover_sizes=None,
    latency_repeats: int = 21,
    fixed_cost_repeats: tuple[int, int] = (15, 100),
):
    """Every measurement of this module, JSON-able (tables as lists of records); ``numpy_max``:
    the largest batch timed on the numpy reference in the scaling table; ``quick``: fewer
    crossover sizes (or ``crossover_sizes``), and the first use of the sweep + optimum only (not
    ``testbed design``); ``latency_repeats``: the single rollout's repeats; ``fixed_cost_repeats``:
    the fixed cost's ``(repeats, calls)``."""
    ncores = os.cpu_count() or 1
    sizes = crossover_sizes or (QUICK_CROSSOVER_SIZES if quick else perf.CROSSOVER_SIZES)
    out = {
        "cpu_count": os.cpu_count(),
        "load_average_1min": float(os.getloadavg()[0]),
        "sweep": full_sweep_timings(setup, repeats),
        "latency": perf.single_rollout_latency(setup, latency_repeats).to_dict(orient="records"),
        "scaling": perf.scaling_table(setup, scaling_sizes, repeats=5, numpy_max=numpy_max).to_dict(
            orient="records"
        ),
        "kernel": perf.kernel_rates(repeats=5 if quick else 7),
        "fixed_cost": perf.fixed_cost(
            setup, repeats=fixed_cost_repeats[0], calls=fixed_cost_repeats[1]
        ),
        "thread_crossover": {
            "as_is": perf.thread_crossover(setup, sizes, repeats=5),
            "cores_busy": perf.thread_crossover(setup, sizes, busy=ncores, repeats=5),
        },
    }
    if startup:
        out["startup"] = perf.startup_costs(cold=False).to_dict(orient="records")
        out["first_use"] = perf.first_use(design=not quick, repeats=3)
    out["load_average_1min_end"] = float(os.getloadavg()[0])
    return {k: (v if not isinstance(v, np.generic) else v.item()) for k, v in out.items()}
