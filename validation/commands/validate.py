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


def run(args) -> int:
    from validation.cases import load_validation_case, validation_case_paths
    from validation.kinds import run_case

    if args.all == bool(args.case):
        raise ValueError(
            "give a CASE or --all (not both); bundled validation cases: "
            + ", ".join(validation_case_paths())
        )
    names = list(validation_case_paths()) if args.all else [args.case]
    results, failed = [], 0
    for name in names:
        case = load_validation_case(name)
        if not args.json:
            print(f"case {case.name} ({case.kind}): {case.description}", file=sys.stderr)
        sec = run_case(case, fig_dir=args.figures)
        failed += sum(not c.passed for c in sec.checks)
        results.append(
            {
                "case": case.name,
                "kind": case.kind,
                "wall_s": sec.wall_s,
                "metrics": sec.summary.get("metrics", {}),
                "checks": [c.as_row() for c in sec.checks],
            }
        )
        if not args.json:
            for k, v in sec.summary.get("metrics", {}).items():
                print(f"  {k:28s} {v:.6g}")
            for c in sec.checks:
                mark = "pass" if c.passed else "FAIL"
                print(
                    f"  [{mark}] {c.name.split(': ', 1)[-1]} = {c.value:.4g} (bound {c.kind} {c.bound:g})"
                )
            print(f"  ({sec.wall_s:.1f} s)")
    if args.json:
        print(json.dumps(results, indent=2, default=float))
    elif failed:
        print(f"{failed} check(s) failed", file=sys.stderr)
    return 1 if failed else 0
