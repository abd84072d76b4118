"""``testbed``: the command-line entry point. Each subcommand lives in ``validation.commands``."""

from __future__ import annotations

import argparse
import importlib
import sys

# Subcommand modules, in the order ``testbed --help`` lists them.
COMMANDS = [
    "robots",
    "inertia",
    "roll",
    "design",
    "validate",
    "report",
    "model",
    "walk",
    "bench",
    "study",
]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="testbed",
        description="Reduced locked-inertia rolling-foot models of 3D bipedal gait, validated "
        "against MuJoCo multibody simulations.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(f"validation.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError, KeyError) as exc:
        print(f"testbed {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
