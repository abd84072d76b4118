"""``testbed validate CASE|--all``: run validation cases and check their regression bounds."""

from __future__ import annotations

import json
import sys


def register(sub) -> None:
    p = sub.add_parser(
        "validate",
        help="run validation case(s): reduced model vs MuJoCo, with the case's regression bounds",
    )
    p.add_argument("case", nargs="?", help="a validation case file or bundled case name")
    p.add_argument("--all", action="store_true", help="run every bundled validation case")
    p.add_argument("--figures", metavar="DIR", help="write the case figures to DIR")
    p.add_argument("--json", action="store_true", help="print metrics and checks as JSON")
    p.set_defaults(func=run)


def _record(sec, name: str, kind: str) -> dict:
    return {
        "case": name,
        "kind": kind,
        "wall_s": sec.wall_s,
        "metrics": sec.summary.get("metrics", {}),
        "checks": [c.as_row() for c in sec.checks],
        **({"error": sec.summary["error"]} if "error" in sec.summary else {}),
        **({"span": sec.summary["span"]} if "span" in sec.summary else {}),
    }


def _print_section(sec) -> None:
    if "error" in sec.summary:
        print(f"  ERROR: {sec.summary['error']}")
    sp = sec.summary.get("span")
    if sp is not None and sp["compared_s"] < sp["duration_s"] * (1 - 1e-9):
        print(
            f"  stopped early: reduced model at {sp['reduced_end_s']:.6g} s "
            f"({sp['reduced_stop']}), MuJoCo at {sp['mujoco_end_s']:.6g} s ({sp['mujoco_stop']}); "
            f"metrics over the common {sp['compared_s']:.6g} s"
        )
    for k, v in sec.summary.get("metrics", {}).items():
        print(f"  {k:28s} {v:.6g}")
    for c in sec.checks:
        mark = "pass" if c.passed else "FAIL"
        print(
            f"  [{mark}] {c.name.split(': ', 1)[-1]} = {c.value:.4g} (bound {c.kind} {c.bound:g})"
        )
    print(f"  ({sec.wall_s:.1f} s)")


def run(args) -> int:
    """Run the case(s). A case that cannot be run is recorded with its error (a failing check
    ``ran``) and the others still run; the exit status is 1 if any check failed. A single CASE
    that cannot be read is a usage error (exit 2, from the CLI)."""
    from validation.cases import check_output_dir, load_validation_case, validation_case_paths
    from validation.kinds import run_case_isolated

    if args.all == bool(args.case):
        raise ValueError(
            "give a CASE or --all (not both); bundled validation cases: "
            + ", ".join(validation_case_paths())
        )
    if args.figures is not None:
        check_output_dir(args.figures, "--figures")
    # A single case is read first: a bad file is an error naming the file and the field.
    cases = list(validation_case_paths()) if args.all else [load_validation_case(args.case)]
    results, failed, errors = [], 0, 0
    for case in cases:
        name = getattr(case, "name", str(case))
        if not args.json:
            what = f" ({case.kind}): {case.description}" if hasattr(case, "kind") else ""
            print(f"case {name}{what}", file=sys.stderr)
        sec = run_case_isolated(case, fig_dir=args.figures)
        failed += sum(not c.passed for c in sec.checks)
        errors += "error" in sec.summary
        results.append(_record(sec, name, getattr(case, "kind", sec.summary.get("kind", ""))))
        if not args.json:
            _print_section(sec)
    if args.json:
        print(json.dumps(results, indent=2, default=float))
    elif failed:
        extra = f", {errors} case(s) did not run" if errors else ""
        print(f"{failed} check(s) failed{extra}", file=sys.stderr)
    return 1 if failed else 0
