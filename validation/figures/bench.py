"""The benchmark's figure, drawn from its methods table (:func:`validation.bench.methods_table`)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .style import new_figure, save

__all__ = ["fig_time_vs_error"]


def fig_time_vs_error(methods: pd.DataFrame, path: str | Path, *, target_m: float) -> Path:
    """Wall time against endpoint error (filled: max, open: median) of every method, with the
    fast path's error target ``target_m`` as a dotted line. ``methods``: columns ``method``,
    ``rollouts``, ``wall_s``, ``err_no_spin_max_m``, ``err_no_spin_median_m``."""
    fig, ax = new_figure(figsize=(7, 4.5))
    for row in methods.itertuples(index=False):
        key = row.method
        marker = "o" if key == "fast" else ("s" if key == "reference" else "^")
        ax.loglog(row.wall_s, max(row.err_no_spin_max_m, 1e-16), marker, ms=9, label=f"{key} (max)")
        ax.loglog(
            row.wall_s,
            max(row.err_no_spin_median_m, 1e-16),
            marker,
            ms=5,
            mfc="none",
            color=ax.lines[-1].get_color(),
        )
    ax.axhline(target_m, color="0.5", ls=":", lw=1)
    n = int(methods["rollouts"].iloc[0]) if len(methods) else 0
    ax.set_xlabel(f"wall time for the sweep [s] ({n} rollouts of 1 s)")
    ax.set_ylabel("endpoint error vs exact rolling, no spin [m]\n(filled: max, open: median)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="best")
    ax.set_title("Section V sweep: time vs accuracy, one process, same machine", fontsize=9)
    return save(fig, path, dpi=120)
