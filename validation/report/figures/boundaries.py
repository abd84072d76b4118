"""Figures of where each claim breaks (:mod:`validation.experiments.studies.claim_boundaries`), drawn from
the typed results.

- :func:`boundary_map`: one boundary study. Top: every repeat's error against the parameter (the
  mean over the repeats with its 95 % band for the mean criterion; the share of repeats that break
  on a second axis for the probability criterion), the bound, the part of the range where the
  claim holds (green) or breaks (red), the crossing and its interval (orange). Bottom: the error
  field, each evaluated parameter value x each seeded repeat coloured by its error (a labelled
  colour bar), failed repeats marked, the crossing and its interval over it.
- :func:`holds_summary_figure`: one row per claim: the parameter's range, where the claim holds
  and where it breaks, the crossing with its interval; for the report's first screen.
- :func:`sensitivity_figure`: Sobol indices (first-order and total) or Morris ``mu_star`` with
  their intervals, per parameter.

Parameters and metrics are named in words with their unit (:func:`quantity`, from
:data:`QUANTITIES`, else from the case kind's field docs), in the unit they are shown in.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from .studies import BREAK, metric_label, parameter_label
from .style import new_figure

__all__ = ["QUANTITIES", "quantity", "label", "boundary_map", "contour_map",
           "holds_summary_figure", "sensitivity_figure"]  # fmt: skip

HOLD = "tab:green"
CROSS = "tab:orange"

#: name (a dotted path, or a metric) -> (words, unit shown, scale from the stored value)
QUANTITIES = {
    "mujoco.friction": ("the floor's sliding friction coefficient", "1", 1.0),
    "mujoco.time_constant": ("the contact's time constant (MuJoCo solref[0])", "ms", 1e3),
    "mujoco.damping_ratio": ("the contact's damping ratio (MuJoCo solref[1])", "1", 1.0),
    "validation.width_m": ("the foot's width 2 r_y", "m", 1.0),
    "validation.leg_share": ("the legs' share of the total mass", "%", 100.0),
    "validation.turn_rate_rad_s": ("the heading command's turn rate", "rad/s", 1.0),
    "loss_rel_err_eq27_max": ("Eq. 27's largest relative energy-loss error", "%", 100.0),
    "trail_max_share_pct": ("the trails' largest distance over MuJoCo's trail length", "%", 1.0),
    "d_mujoco_mm": ("MuJoCo's contact point from the target after 1 s", "mm", 1.0),
    "step_time_ms_causal": ("the causal predictor's step-time error", "ms", 1.0),
    "eq29_heading_err_max_deg": ("Eq. 29's largest walking-direction error", "deg", 1.0),
}
#: metric -> the few words of a colour bar
SHORT = {
    "loss_rel_err_eq27_max": "Eq. 27's loss error",
    "trail_max_share_pct": "trail distance / length",
    "d_mujoco_mm": "end point from target",
    "step_time_ms_causal": "step-time error",
    "eq29_heading_err_max_deg": "Eq. 29 heading error",
}


def quantity(study, name: str) -> tuple[str, str, float]:
    """``(words, unit, scale)`` of a parameter (dotted path) or metric of ``study``: from
    :data:`QUANTITIES`, else the case kind's docs (:func:`~.studies.parameter_label`,
    :func:`~.studies.metric_label`) at scale 1."""
    if name in QUANTITIES:
        return QUANTITIES[name]
    text = parameter_label(study, name) if "." in name else metric_label(study, name)
    words, _, unit = text.rpartition(" [")
    return (words, unit.rstrip("]"), 1.0) if words else (text, "", 1.0)


def label(study, name: str) -> str:
    """``"words [unit]"`` of :func:`quantity`."""
    words, unit, _ = quantity(study, name)
    return f"{words} [{unit}]" if unit else words


def _spans(ax, holds, lo, hi, sx):
    """Green where the claim holds, red elsewhere on ``[lo, hi]`` (scaled by ``sx``)."""
    edges = [lo, *[v for seg in holds for v in seg], hi]
    ax.axvspan(lo * sx, hi * sx, color=BREAK, alpha=0.07, lw=0, label="the claim breaks")
    for i, (a, b) in enumerate(holds):
        ax.axvspan(a * sx, b * sx, color=HOLD, alpha=0.12, lw=0,
                   label="the claim holds" if i == 0 else None)  # fmt: skip
    return edges


def _crossings(ax, cb, sx, *, labels: bool):
    for i, c in enumerate(cb.crossings):
        ax.axvspan(c.low * sx, c.high * sx, color=CROSS, alpha=0.35, lw=0,
                   label=f"{100 * cb.level:g} % interval of the crossing" if labels and i == 0
                   else None)  # fmt: skip
        ax.axvline(c.x * sx, color=CROSS, lw=1.5,
                   label=f"crossing {c.x * sx:.4g} [{c.low * sx:.4g}, {c.high * sx:.4g}]"
                   if labels else None)  # fmt: skip


def boundary_map(cb, study, *, title: str = ""):
    """The map of one boundary study (a :class:`~validation.experiments.studies.claim_boundaries.
    ClaimBoundary`; see the module)."""
    r = cb.result
    name = r.parameter
    _, _, sx = quantity(study, name)
    mw, mu, sy = quantity(study, cb.metric)
    fig, axs = new_figure(2, 2, figsize=(7.8, 6.4), sharex="col",
                          gridspec_kw={"height_ratios": [3.0, 1.6], "width_ratios": [1.0, 0.03]})  # fmt: skip
    (ax, empty), (af, cax) = axs
    empty.set_visible(False)
    lo, hi = r.range
    _spans(ax, cb.holds, lo, hi, sx)
    tab = r.table
    ok, bad = tab[~tab["failed"]], tab[tab["failed"]]
    ax.plot(ok[name] * sx, ok["value"] * sy, ".", ms=3.5, color="tab:gray", alpha=0.7,
            label=f"repeats ({r.repeats} per value)")  # fmt: skip
    pts = r.points.sort_values(name)
    top = float(np.nanmax([ok["value"].max() * sy if len(ok) else np.nan, r.bound.value * sy]))
    if r.criterion == "mean":
        m = pts[pts["n_failed"] == 0]
        half = stats.t.ppf(0.975, np.maximum(m["n"] - 1, 1)) * m["sd"] / np.sqrt(m["n"])
        ax.fill_between(m[name] * sx, (m["mean"] - half) * sy, (m["mean"] + half) * sy,
                        color="tab:blue", alpha=0.25, lw=0, label="95 % band of the mean")  # fmt: skip
        ax.plot(m[name] * sx, m["mean"] * sy, "o-", ms=3.5, lw=1.0, color="tab:blue",
                label="mean over the repeats")  # fmt: skip
    else:
        a2 = ax.twinx()
        a2.step(pts[name] * sx, pts["p_break"], where="mid", color="tab:purple", lw=1.2,
                label="share of repeats that break")  # fmt: skip
        a2.axhline(r.probability, color="tab:purple", ls=":", lw=1,
                   label=f"level {r.probability:g}")  # fmt: skip
        a2.set_ylim(-0.03, 1.03)
        a2.set_ylabel("share of repeats that break the bound [1]", color="tab:purple")
        a2.legend(fontsize=7, loc="center right")
    op = "<=" if r.bound.kind == "max" else ">="
    ax.axhline(r.bound.value * sy, color=BREAK, ls="--", lw=1.1,
               label=f"bound {op} {r.bound.value * sy:g} {mu}")  # fmt: skip
    if len(bad):
        ax.plot(bad[name] * sx, np.full(len(bad), top), "x", color=BREAK, ms=6,
                label=f"{len(bad)} failed repeat(s): break the claim")  # fmt: skip
    vals = ok["value"].to_numpy(float) * sy
    if len(vals) and np.all(vals > 0) and vals.max() / vals.min() > 30:
        ax.set_yscale("log")
    _crossings(ax, cb, sx, labels=True)
    ax.set_ylabel(f"{mw} [{mu}]")
    ax.set_xlim(lo * sx, hi * sx)
    ax.legend(fontsize=6.5, loc="best")
    ax.grid(alpha=0.25)
    ax.set_title(title or cb.description, fontsize=9)
    if r.criterion == "probability":
        ax.set_title((title or cb.description) + "\n(criterion: half of the repeats break)",
                     fontsize=9)  # fmt: skip
    # the error field: evaluated values x repeats
    xs = np.sort(pts[name].to_numpy(float))
    seeds = np.sort(tab["seed"].unique())
    Z = np.full((len(seeds), len(xs)), np.nan)
    F = np.zeros_like(Z, dtype=bool)
    col = {x: j for j, x in enumerate(xs)}
    row = {s: i for i, s in enumerate(seeds)}
    for x, s, v, f in zip(tab[name], tab["seed"], tab["value"], tab["failed"], strict=True):
        i, j = row[s], col[float(x)]
        Z[i, j], F[i, j] = v * sy, f
    mid = 0.5 * (xs[1:] + xs[:-1])
    xe = np.concatenate([[lo], mid, [hi]]) * sx
    _field(fig, af, cax, xe, Z, F, xs * sx, r.bound.value * sy,
           f"{SHORT.get(cb.metric, mw)} [{mu}]")  # fmt: skip
    _crossings(af, cb, sx, labels=False)
    af.set_ylabel("repeat (seed)")
    af.set_yticks(np.arange(len(seeds)) + 0.5, [str(int(s)) for s in seeds], fontsize=6)
    af.set_xlabel(label(study, name))
    return fig


def _field(fig, ax, cax, xe, Z, F, xs, bound, clabel) -> None:
    """The error field ``Z`` (repeats x values) on a diverging scale centred on the bound (green
    holds, red breaks; on log10 of the error when it spans more than 30x), failed repeats grey
    with a red x; its colour bar in ``cax``, labelled ``clabel``."""
    from matplotlib.colors import TwoSlopeNorm

    finite = Z[np.isfinite(Z)]
    log = len(finite) and finite.min() > 0 and bound > 0 and finite.max() / finite.min() > 30
    V = np.log10(np.where(Z > 0, Z, np.nan)) if log else Z
    b = np.log10(bound) if log else bound
    fv = V[np.isfinite(V)]
    lo_v, hi_v = (float(fv.min()), float(fv.max())) if len(fv) else (b - 1.0, b + 1.0)
    pad = 0.05 * max(hi_v - lo_v, abs(b), 1e-12)
    norm = TwoSlopeNorm(vcenter=b, vmin=min(lo_v, b - pad), vmax=max(hi_v, b + pad))
    ny = Z.shape[0]
    im = ax.pcolormesh(xe, np.arange(ny + 1), np.ma.masked_invalid(V), cmap="RdYlGn_r", norm=norm)
    for i, j in zip(*np.nonzero(F), strict=True):
        ax.add_patch(_cell(xe[j], xe[j + 1], i))
        ax.plot([xs[j]], [i + 0.5], "x", color=BREAK, ms=4)
    cb = fig.colorbar(im, cax=cax)
    if log:
        ticks = [t for t in (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1, 3, 10, 30, 100, 300, 1e3)
                 if norm.vmin <= np.log10(t) <= norm.vmax]  # fmt: skip
        cb.set_ticks(np.log10(ticks), labels=[f"{t:g}" for t in ticks])
    cb.set_label(clabel + (" (log scale)" if log else ""))
    cb.ax.axhline(b, color="k", lw=1.0)


def _cell(x0, x1, i):
    from matplotlib.patches import Rectangle

    return Rectangle((x0, i), x1 - x0, 1, facecolor="0.75", edgecolor="none")


def _holds_text(cb, sx, unit) -> str:
    if not cb.holds:
        return "breaks on the whole range"
    if len(cb.holds) == 1 and cb.holds[0] == tuple(cb.range):
        return "holds on the whole range"
    u = "" if unit == "1" else f" {unit}"
    parts = []
    for c in cb.crossings:
        side = "below" if c.breaks_above else "above"
        parts.append(f"holds {side} {c.x * sx:.3g}{u} ({100 * cb.level:g} % interval "
                     f"{c.low * sx:.3g} to {c.high * sx:.3g}{u})")  # fmt: skip
    return "; ".join(parts)


def holds_summary_figure(rows):
    """Per claim, the range of its parameter where it holds: ``rows`` is a list of
    ``(claim title, ClaimBoundary, study)``; a row per entry, each on its own parameter's axis
    (in words with its unit): green where the claim holds, red where it breaks, the crossing
    with its interval in orange."""
    from matplotlib.patches import Patch

    n = max(len(rows), 1)
    fig, axs = new_figure(n + 1, 1, figsize=(8.6, 1.05 * n + 1.2), squeeze=False,
                          gridspec_kw={"height_ratios": [1.0] * n + [0.3]})  # fmt: skip
    key = axs[-1, 0]
    key.axis("off")
    for ax, (title, cb, study) in zip(axs[:-1, 0], rows, strict=False):
        _, unit, sx = quantity(study, cb.parameter)
        lo, hi = cb.range
        ax.axvspan(lo * sx, hi * sx, ymin=0.25, ymax=0.75, color=BREAK, alpha=0.55, lw=0)
        for a, b in cb.holds:
            ax.axvspan(a * sx, b * sx, ymin=0.25, ymax=0.75, color=HOLD, alpha=0.8, lw=0)
        for c in cb.crossings:
            ax.axvspan(c.low * sx, c.high * sx, ymin=0.1, ymax=0.9, color=CROSS, alpha=0.8, lw=0)
            ax.axvline(c.x * sx, ymin=0.05, ymax=0.95, color="k", lw=1.2)
        ax.set_xlim(lo * sx, hi * sx)
        ax.set_yticks([])
        ax.tick_params(axis="x", labelsize=7, pad=1)
        ax.set_xlabel(label(study, cb.parameter), fontsize=7, labelpad=1)
        ax.set_title(f"{title}: {_holds_text(cb, sx, unit)}", fontsize=7.5, loc="left", pad=2)
        for s in ("top", "right", "left"):
            ax.spines[s].set_visible(False)
    key.legend(handles=[Patch(color=HOLD, alpha=0.8, label="the claim holds"),
                        Patch(color=BREAK, alpha=0.55, label="it breaks"),
                        Patch(color=CROSS, alpha=0.8, label="95 % interval of the crossing")],
               loc="center", ncol=3, fontsize=7, frameon=False)  # fmt: skip
    fig.suptitle("Where each claim holds, over the physical parameter its study varies",
                 fontsize=9)  # fmt: skip
    return fig


def sensitivity_figure(cs, study):
    """Indices of one sensitivity study (a :class:`~validation.experiments.studies.claim_boundaries.
    ClaimSensitivity`) with their intervals, a row per parameter named in words."""
    idx = cs.indices
    names = [label(study, p) for p in idx["parameter"]]
    y = np.arange(len(names))
    fig, ax = new_figure(figsize=(7.4, 0.6 * len(names) + 1.6))
    if cs.method == "sobol":
        for k, (col, color, dy) in enumerate(
            (("S1", "tab:blue", -0.17), ("ST", "tab:orange", 0.17))
        ):
            v = idx[col].to_numpy(float)
            err = [v - idx[f"{col}_low"].to_numpy(float), idx[f"{col}_high"].to_numpy(float) - v]
            ax.barh(y + dy, v, height=0.32, color=color, xerr=np.maximum(err, 0), capsize=3,
                    label=("first-order index S1" if k == 0 else "total index ST")
                    + f" ({100 * cs.level:g} % interval)")  # fmt: skip
        ax.set_xlabel("share of the error's variance [1]")
        ax.axvline(0, color="k", lw=0.8)
    else:
        v = idx["mu_star"].to_numpy(float)
        err = [v - idx["mu_star_low"].to_numpy(float), idx["mu_star_high"].to_numpy(float) - v]
        ax.barh(y, v, height=0.5, xerr=np.maximum(err, 0), capsize=3,
                label=f"mu* ({100 * cs.level:g} % interval)")  # fmt: skip
        ax.set_xlabel("mean |elementary effect| per unit range [metric's unit]")
    ax.set_yticks(y, names, fontsize=7.5)
    ax.invert_yaxis()
    ax.legend(fontsize=7)
    ax.grid(axis="x", alpha=0.3)
    mw, mu, _ = quantity(study, cs.metric)
    ax.set_title(f"{cs.method.capitalize()} indices of {mw} [{mu}] ({cs.evaluations} samples)",
                 fontsize=9)  # fmt: skip
    return fig


def contour_map(c, study):
    """A two-parameter boundary study (:class:`~validation.experiments.studies.claim_boundaries.
    ClaimContour`) in the report's units: every evaluated point coloured by its mean error, the
    contour where the error crosses its bound and each crossing's band along its cell edge
    (:func:`~.studies.contour_figure`, axes and colour bar in words with units)."""
    import dataclasses

    from .studies import contour_figure

    (px, py), r = c.parameters, c.result
    (wx, ux, sx), (wy, uy, sy) = quantity(study, px), quantity(study, py)
    wm, um, sm = quantity(study, c.metric)
    pts = r.points.copy()
    pts[px], pts[py] = pts[px] * sx, pts[py] * sy
    if "mean" in pts:
        pts["mean"] = pts["mean"] * sm
    k = r.contour.copy()
    for col in (px, f"{px}_low", f"{px}_high"):
        k[col] = k[col] * sx
    for col in (py, f"{py}_low", f"{py}_high"):
        k[col] = k[col] * sy
    scaled = dataclasses.replace(
        r, points=pts, contour=k, segments=np.asarray(r.segments) * np.array([sx, sy]),
        ranges=((r.ranges[0][0] * sx, r.ranges[0][1] * sx), (r.ranges[1][0] * sy,
                                                            r.ranges[1][1] * sy)),
    )  # fmt: skip
    op = "<=" if c.bound.kind == "max" else ">="
    bound = f"{c.bound.value * sm:g}{'' if um in ('', '1') else ' ' + um}"
    title = (f"the boundary of {SHORT.get(c.metric, wm)} {op} {bound}\n{c.evaluations} evaluations, "
             f"{c.grid_ratio:.1f}x fewer than a uniform grid at the same resolution")  # fmt: skip
    return contour_figure(
        scaled, xlabel=f"{wx} [{ux}]" if ux else wx, ylabel=f"{wy} [{uy}]" if uy else wy,
        clabel=f"{SHORT.get(c.metric, wm)} [{um}]" if um else SHORT.get(c.metric, wm),
        title=title,
    )  # fmt: skip
