"""``testbed roll CASE``: run one rolling case with the reduced model (Theorem 1)."""

from __future__ import annotations

import json
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("roll", help="run a rolling case file with the reduced model")
    p.add_argument("case", help="path to a case file (TOML), or the name of a bundled case")
    p.add_argument("--out", default=None, help="folder for the trajectory table (default: none)")
    p.add_argument(
        "--format",
        choices=("csv", "parquet"),
        default="csv",
        help="trajectory table format (default %(default)s)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from reduced_model.case import load_toml, parse_rolling_case
    from validation.cases import resolve_case_path

    path = resolve_case_path(args.case)
    case = parse_rolling_case(load_toml(path), str(path))
    res = case.run()
    summary = {
        "case": case.name,
        "file": str(path),
        "body_source": case.body_source,
        "spin": case.spin,
        **res.summary(),
    }
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        f = out / f"{case.name}_trajectory.{args.format}"
        if args.format == "csv":
            res.table.to_csv(f, index=False)
        else:
            res.table.to_parquet(f, index=False)
        summary["trajectory_file"] = str(f)
    if args.json:
        print(json.dumps(summary, indent=2, default=float))
        return 0
    print(f"case {case.name} ({path})")
    if case.description:
        print(f"  {case.description}")
    print(
        f"  body: {case.body.mass:.3f} kg ({case.body_source}); stance foot {case.stance!r}; "
        f"spin {case.spin}"
    )
    print(f"  stopped: {summary['stop_reason']} at t = {summary['stop_time_s']:.4f} s")
    fc = summary["final_contact_floor_m"]
    print(
        f"  final contact on the floor: ({fc[0]:.6f}, {fc[1]:.6f}) m; on the foot: "
        f"{[round(v, 6) for v in summary['final_contact_foot_m']]} m"
    )
    print(
        f"  energy {summary['energy_initial_J']:.6f} J, max relative drift "
        f"{summary['energy_drift_rel']:.2e}"
    )
    print(
        f"  constraint residuals: contact height {summary['max_height_residual_m']:.2e} m, "
        f"slip {summary['max_slip_speed_m_s']:.2e} m/s, trail {summary['max_trail_residual_m']:.2e} m"
    )
    print(
        f"  contact force: min normal {summary['min_normal_force_N']:.3f} N, max |f_t|/f_n "
        f"{summary['max_friction_ratio']:.3f}"
    )
    if "trajectory_file" in summary:
        print(f"  wrote {summary['trajectory_file']}")
    return 0
