"""One figure style for the report: figures on :class:`matplotlib.figure.Figure`, saved as PNG.

``Figure.savefig`` renders through the Agg canvas without pyplot, so no module needs to switch the
matplotlib backend and no global figure state is kept.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

__all__ = ["DPI", "new_figure", "save"]

#: Resolution of every report figure.
DPI = 110


def new_figure(nrows: int = 1, ncols: int = 1, *, figsize=(6.4, 4.8), **subplot_kw):
    """A figure and its axes (``Figure.subplots``: one ``Axes`` or an array of them)."""
    fig = Figure(figsize=figsize)
    axs = fig.subplots(nrows, ncols, **subplot_kw)
    return fig, axs


def save(fig: Figure, path: str | Path, *, dpi: int = DPI, tight: bool = True) -> Path:
    """Write ``fig`` to ``path`` (PNG) and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if tight:
        fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    return path
