"""``testbed bench``: the Section V sweep with the fast path, the reference path and MuJoCo's
``rollout``, in one process: wall times, their ratios and endpoint errors against exact rolling."""

from __future__ import annotations

import json
import sys


def register(sub) -> None:
    p = sub.add_parser(
        "bench",
        help="benchmark the Section V sweep: fast path vs reference path vs MuJoCo rollout",
        description="Run the Section V sweep (21 x 26 rollouts of 1 s) with the batched fast "
        "path, the adaptive reference path and mujoco.rollout (profiles no_spin and near_rigid, "
        "implicitfast and RK4), in one process on this machine; print wall times, their ratios "
        "to the fast path, each method's endpoint error against exact rolling (simulate_rolling "
        "at rtol 1e-13), the sweep + Newton design-loop time and the issue's targets. Takes a "
        "few minutes (exact rolling for every point dominates); --quick runs a 5 x 6 sub-grid.",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="5 x 6 sub-grid (every 5th width and speed), ~20 s; the design loop "
        "still uses the full grid",
    )
    p.add_argument(
        "--threads",
        type=int,
        default=1,
        metavar="N",
        help="threads for mujoco.rollout (default %(default)s; the fast path is numpy "
        "on one thread)",
    )
    p.add_argument(
        "--json", action="store_true", help="print the summary (with per-point errors) as JSON"
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from validation.bench import format_bench, run_bench

    if args.threads < 1:
        raise ValueError(f"--threads must be >= 1, got {args.threads}")
    progress = None if args.json else (lambda m: print(f"  .. {m}", file=sys.stderr, flush=True))
    s = run_bench(quick=args.quick, threads=args.threads, progress=progress)
    if args.json:
        print(json.dumps(s, indent=2, default=float))
    else:
        print(format_bench(s))
    return 0
