"""The stability study's figure, drawn from its stored table
(:func:`validation.experiments.stability.study.stability_table`): both models' Floquet multipliers
in the unit circle, and the largest push each survives per direction."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .style import new_figure

__all__ = ["stability_figure", "MODEL_WORDS"]

#: model -> its words and colour
MODEL_WORDS = {"mujoco": ("MuJoCo biped", "C0"), "reduced": ("reduced walker (closed loop)", "C3")}


def stability_figure(table: pd.DataFrame) -> Figure:
    """Left: the multipliers of each model's stride map (at the perturbation size its
    convergence check chose) against the unit circle. Right: per push direction, the largest
    CoM velocity change at the strike each model survives (bar), with the bracket of the
    bisection (the smallest change that made it fall) as an error bar; a hatched bar survived the
    largest push tried."""
    fig, (ax, bx) = new_figure(1, 2, figsize=(10.0, 4.4))
    th = np.linspace(0, 2 * np.pi, 256)
    ax.plot(np.cos(th), np.sin(th), color="0.5", lw=1.0)
    ax.axhline(0, color="0.85", lw=0.8)
    ax.axvline(0, color="0.85", lw=0.8)
    for m, (words, col) in MODEL_WORDS.items():
        mu = table[(table["model"] == m) & (table["kind"] == "multiplier")]
        fit = table[(table["model"] == m) & (table["kind"] == "eps") & (table["name"] == "fit")]
        if len(fit) and (fit["status"] == "not_converged").any():
            words = f"{words}: size check not converged"
        if len(mu):
            ax.scatter(mu["value"], mu["im"], s=36, color=col, label=words,
                       marker="o" if m == "mujoco" else "x", zorder=3)  # fmt: skip
    ax.set_aspect("equal")
    lim = max(1.1, float(np.nanmax(np.hypot(table.loc[table["kind"] == "multiplier", "value"],
                                            table.loc[table["kind"] == "multiplier", "im"]),
                                   initial=0.0)) * 1.1)  # fmt: skip
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("Re λ")
    ax.set_ylabel("Im λ")
    ax.set_title("Floquet multipliers of the stride map")
    ax.legend(loc="lower left", fontsize=8.5)
    dirs = list(dict.fromkeys(table.loc[table["kind"] == "basin", "name"]))
    x = np.arange(len(dirs))
    w = 0.38
    for j, (m, (words, col)) in enumerate(MODEL_WORDS.items()):
        b = table[(table["model"] == m) & (table["kind"] == "basin")].set_index("name")
        if not len(b):
            continue
        b = b.reindex(dirs)
        lo = b["lo"].to_numpy(float)
        hi = np.where(np.isfinite(b["hi"]), b["hi"], lo)
        hatch = ["//" if s == "survived_max" else "" for s in b["status"]]
        bars = bx.bar(x + (j - 0.5) * w, lo, w, color=col, alpha=0.8, label=words,
                      yerr=[np.zeros_like(lo), hi - lo], capsize=3)  # fmt: skip
        for bar, h in zip(bars, hatch, strict=True):
            bar.set_hatch(h)
    bx.set_xticks(x, dirs)
    bx.set_ylabel("largest CoM velocity change survived (m/s)")
    bx.set_title("Push basin slice (push at the strike)")
    bx.legend(fontsize=8.5)
    return fig
