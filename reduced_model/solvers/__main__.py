"""``python -m reduced_model.solvers --warm``: compile (first run) or load every numba kernel of
the ``"compiled"`` method and print the cost and where the cache is."""

from __future__ import annotations

import argparse

from .compiled import PARTS, warm


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        prog="python -m reduced_model.solvers", description="The rolling model's integrators."
    )
    ap.add_argument("--warm", action="store_true", help="compile or load every cached kernel")
    ap.add_argument(
        "--parts", nargs="+", default=list(PARTS), help="the kernel parts to warm"
    )
    args = ap.parse_args(argv)
    if args.warm:
        from .kernel_cache import project_kernels

        for key, v in warm(args.parts).items():
            print(f"{key:>22}: {v:.3f}")
        print(f"{'kernel cache':>22}: {project_kernels()[1].describe()}")


if __name__ == "__main__":
    main()
