"""The section "Where each claim breaks": the stored boundary and sensitivity studies
(:class:`~validation.experiments.studies.claim_boundaries.ClaimBoundaries`), each crossing stated as a
sentence with its interval, its map, the evaluations against a uniform grid's, where the result
came from; the summary figure (per claim, the range where it holds) for the first screen; the
sensitivity indices with their intervals. Nothing here computes: it reads the typed result."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from ...experiments.studies.boundary import Status
from ...experiments.studies.claim_boundaries import (
    ClaimBoundaries,
    ClaimBoundary,
    ClaimContour,
    ClaimSensitivity,
)
from ..claims import CLAIMS, claim
from ..figures.boundaries import (
    boundary_map,
    contour_map,
    holds_summary_figure,
    quantity,
    sensitivity_figure,
)
from ..figures.style import save
from ..section import Section

__all__ = ["section", "crossing_sentence", "contour_sentence", "claim_title"]


def claim_title(key: str) -> str:
    """The claim's label in the report's first screen (the key itself if it is not a claim)."""
    try:
        return claim(key).claim
    except KeyError:
        return key


def _n(v: float, unit: str) -> str:
    u = "" if unit in ("", "1") else f" {unit}"
    return f"{v:.3g}{u}"


def crossing_sentence(b: ClaimBoundary) -> str:
    """Where the claim of ``b`` breaks, in one sentence with the interval (or that it holds or
    breaks on the whole range, with the extreme errors)."""
    study = b.stored.study
    pw, pu, sx = quantity(study, b.parameter)
    mw, mu, sy = quantity(study, b.metric)
    over = "exceeds" if b.bound.kind == "max" else "falls below"
    bound = _n(b.bound.value * sy, mu)
    lo, hi = (_n(v * sx, pu) for v in b.range)
    what = (f"{mw} {over} {bound}" if b.criterion == "mean" else
            f"more than {100 * b.probability:g} % of the repeats break ({mw} {over} {bound}, or "
            "the run fails)")  # fmt: skip
    ext = b.result.extremes
    if b.status is Status.HOLDS_EVERYWHERE:
        worst = (f" (the largest mean {_n(ext['max_mean'] * sy, mu)}, at {_n(ext['at_max'][0] * sx, pu)})"
                 if "max_mean" in ext else "")  # fmt: skip
        return f"The claim holds on the whole range of {pw} ({lo} to {hi}): {mw} stays within {bound}{worst}."
    if b.status is Status.BREAKS_EVERYWHERE:
        best = (f" (the smallest mean {_n(ext['min_mean'] * sy, mu)}, at {_n(ext['at_min'][0] * sx, pu)})"
                if "min_mean" in ext else "")  # fmt: skip
        return (
            f"The claim breaks on the whole range of {pw} ({lo} to {hi}): {what} everywhere{best}."
        )
    parts = []
    for c in b.crossings:
        side = "above" if c.breaks_above else "below"
        parts.append(f"for {pw} {side} **{_n(c.x * sx, pu)}** ({100 * b.level:g} % interval "
                     f"{_n(c.low * sx, pu)} to {_n(c.high * sx, pu)})")  # fmt: skip
    head = "" if b.status is Status.CROSSING else "The claim is not monotone on the range: "
    return f"{head}{what[0].upper()}{what[1:]} " + "; and ".join(parts) + "."


def contour_sentence(c: ClaimContour) -> str:
    """Where the claim of a two-parameter study breaks: the crossing along the first parameter
    (with its band) at the smallest and the largest value of the second where the contour
    crosses it, the side that breaks, and how many cell edges the contour crosses (or that it
    holds or breaks on both whole ranges)."""
    study = c.stored.study
    (px, py), ext = c.parameters, c.result.extremes
    (wx, ux, sx), (wy, uy, sy) = quantity(study, px), quantity(study, py)
    mw, mu, sm = quantity(study, c.metric)
    over = "exceeds" if c.bound.kind == "max" else "falls below"
    bound = _n(c.bound.value * sm, mu)
    box = (f"{wx} {_n(c.ranges[0][0] * sx, ux)} to {_n(c.ranges[0][1] * sx, ux)} x {wy} "
           f"{_n(c.ranges[1][0] * sy, uy)} to {_n(c.ranges[1][1] * sy, uy)}")  # fmt: skip
    if c.status is Status.HOLDS_EVERYWHERE:
        worst = f" (the largest mean {_n(ext['max_mean'] * sm, mu)})" if "max_mean" in ext else ""
        return f"The claim holds over the whole of {box}: {mw} stays within {bound}{worst}."
    if c.status is Status.BREAKS_EVERYWHERE:
        best = f" (the smallest mean {_n(ext['min_mean'] * sm, mu)})" if "min_mean" in ext else ""
        return f"The claim breaks over the whole of {box}: {mw} {over} {bound} everywhere{best}."
    k = c.crossings_along_first()
    parts = []
    for y in dict.fromkeys([k[py].min(), k[py].max()]) if len(k) else ():
        rows = k[k[py] == y]
        below = c.breaks_below_first(float(y))
        side = "below" if below else "above"
        xs = " and ".join(f"**{_n(r[px] * sx, ux)}** ({100 * c.level:g} % band "
                          f"{_n(r[f'{px}_low'] * sx, ux)} to {_n(r[f'{px}_high'] * sx, ux)})"
                          for _, r in rows.iterrows())  # fmt: skip
        parts.append(f"at {wy} {_n(y * sy, uy)}, for {wx} {side} {xs}")
    where = "; ".join(parts) if parts else "the contour crosses only edges along " + wy
    return (f"Over {box}, {mw} {over} {bound} {where}. The contour crosses {len(c.contour)} cell "
            f"edges (finest cell {_n(c.cell[0] * sx, ux)} x {_n(c.cell[1] * sy, uy)}).")


def _bound(result: ClaimBoundary | ClaimContour, scale: float, unit: str) -> str:
    """The claim's bound in the metric's display unit: ``<= 3 %`` or ``>= ...``."""
    op = "<=" if result.bound.kind == "max" else ">="
    return f"{op} {_n(result.bound.value * scale, unit)}"


def _caption_head(result: ClaimBoundary | ClaimContour, scale: float, unit: str) -> str:
    """The start of a study's figure caption: the claim, the study, the metric's bound and its
    reason."""
    return (f"{claim_title(result.claim)}: {result.description}. Bound: {result.metric} "
            f"{_bound(result, scale, unit)} ({result.bound_reason}). ")  # fmt: skip


def _bound_text(result: ClaimBoundary | ClaimContour, scale: float, unit: str) -> str:
    """The claim's bound in the metric's display unit, with the reason the study file gives."""
    return (f"Bound {_bound(result, scale, unit)}, declared in the study file before the run: "
            f"{result.bound_reason or 'no reason given'}.")  # fmt: skip


def _failures_text(failures: pd.DataFrame) -> str:
    """The failed repeats by reason (each counted as breaking the claim), or nothing."""
    if not len(failures):
        return ""
    return " Failed repeats (counted as breaking, never dropped): " + "; ".join(
        f"{r.repeats} x {r.reason}" for r in failures.itertuples()) + "."  # fmt: skip


def _contour_text(c: ClaimContour) -> str:
    study = c.stored.study
    mw, mu, sm = quantity(study, c.metric)
    (px, py) = c.parameters
    (wx, ux, sx), (wy, uy, sy) = quantity(study, px), quantity(study, py)
    return (
        f"**{claim_title(c.claim)}, over two parameters** (`{c.study}`). {contour_sentence(c)} "
        f"{_bound_text(c, sm, mu)} The contour "
        f"is found by refining the cells whose corners differ (to {_n(c.tol[0] * sx, ux)} along "
        f"{wx} and {_n(c.tol[1] * sy, uy)} along {wy}), {c.repeats} seeded repeats at every "
        f"point; each crossing's band is a bootstrap over the repeats at its edge's two ends: "
        f"{c.evaluations} evaluations at {len(c.points)} points, {c.grid_ratio:.1f}x fewer "
        f"than the {c.grid_evaluations} of a uniform grid at the same resolution."
        f"{_failures_text(c.failures)} {_capital(c.stored.provenance_text)}"
    )


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:]


def _cost(b: ClaimBoundary) -> str:
    return (f"{b.evaluations} evaluations at {b.points} parameter values, "
            f"{b.grid_ratio:.1f}x fewer than the {b.grid_evaluations} of a uniform grid at the "
            f"same resolution ({b.grid_points} values x {b.repeats} repeats)")  # fmt: skip


def _study_text(b: ClaimBoundary) -> str:
    study = b.stored.study
    pw, pu, sx = quantity(study, b.parameter)
    mw, mu, sy = quantity(study, b.metric)
    c = b.crossing
    how = f" Interval: {c.method}." if c is not None else ""
    return (
        f"**{claim_title(b.claim)}** (`{b.study}`). {crossing_sentence(b)} "
        f"{_bound_text(b, sy, mu)} "
        f"Searched {pw} from {_n(b.range[0] * sx, pu)} to {_n(b.range[1] * sx, pu)} to a "
        f"resolution of {_n(b.xtol * sx, pu)}, {b.repeats} seeded repeats at every value: "
        f"{_cost(b)}.{how}{_failures_text(b.failures)} {_capital(b.stored.provenance_text)}"
    )


def _summary_table(boundaries) -> pd.DataFrame:
    rows = []
    for b in boundaries:
        study = b.stored.study
        _, pu, sx = quantity(study, b.parameter)
        _, mu, sy = quantity(study, b.metric)
        c = b.crossing
        rows.append({
            "claim": b.claim, "study": b.study, "parameter": b.parameter, "unit": pu,
            "range_low": b.range[0] * sx, "range_high": b.range[1] * sx, "metric": b.metric,
            "bound": f"{'<=' if b.bound.kind == 'max' else '>='} {b.bound.value * sy:g} {mu}",
            "criterion": b.criterion, "status": b.status.value,
            "crossing": c.x * sx if c else float("nan"),
            "crossing_low": c.low * sx if c else float("nan"),
            "crossing_high": c.high * sx if c else float("nan"),
            "breaks": ("above" if c.breaks_above else "below") if c else "",
            "resolution": b.xtol * sx, "repeats": b.repeats, "points": b.points,
            "evaluations": b.evaluations, "grid_points": b.grid_points,
            "grid_evaluations": b.grid_evaluations, "grid_over_search": b.grid_ratio,
            "failed_repeats": int(b.failures["repeats"].sum()) if len(b.failures) else 0,
            "source": b.stored.source, "table_commit": b.stored.commit,
            "spec_hash": b.stored.meta.get("spec_hash"),
            "code_changed_since": b.stored.code_changed,
        })  # fmt: skip
    return pd.DataFrame(rows)


def _range_text(study, path: str, lo: float, hi: float) -> str:
    words, unit, sx = quantity(study, path)
    return f"{words} {_n(lo * sx, unit)} to {_n(hi * sx, unit)}"


def _claim_order(key: str) -> int:
    keys = [c.key for c in CLAIMS]
    return keys.index(key) if key in keys else len(keys)


def _sensitivity_text(s: ClaimSensitivity) -> str:
    study = s.stored.study
    mw, mu, _ = quantity(study, s.metric)
    idx = s.indices
    if s.method == "sobol":
        lead = idx.sort_values("ST", ascending=False).iloc[0]
        pw = quantity(study, lead["parameter"])[0]
        body = (f"{pw} explains the most: total index {lead['ST']:.2f} ({100 * s.level:g} % "
                f"interval {lead['ST_low']:.2f} to {lead['ST_high']:.2f}), first-order "
                f"{lead['S1']:.2f} ({lead['S1_low']:.2f} to {lead['S1_high']:.2f}). ")  # fmt: skip
        body += "Others: " + "; ".join(
            f"{quantity(study, r.parameter)[0]} ST {r.ST:.2f} ({r.ST_low:.2f} to {r.ST_high:.2f})"
            for r in idx.itertuples() if r.parameter != lead["parameter"]) + "."  # fmt: skip
    else:
        lead = idx.sort_values("mu_star", ascending=False).iloc[0]
        body = (f"{quantity(study, lead['parameter'])[0]} has the largest mean |elementary "
                f"effect| mu* = {lead['mu_star']:.3g} ({lead['mu_star_low']:.3g} to "
                f"{lead['mu_star_high']:.3g}). ")  # fmt: skip
    ranges = ", ".join(_range_text(study, p, a, c) for p, (a, c) in s.parameters.items())
    return (f"**Sensitivity of {mw} [{mu}]** (`{s.study}`, {claim_title(s.claim)}): "
            f"{s.method.capitalize()} indices over {ranges} (SALib; {s.evaluations} samples, "
            f"N = {s.n}; {s.failure}). {_capital(body)} Intervals: SALib's bootstrap over the "
            "samples. "
            f"{_capital(s.stored.provenance_text)}")  # fmt: skip


def section(res: ClaimBoundaries, fig_dir: Path) -> Section:
    """The section, its figures written into ``fig_dir``."""
    fig_dir = Path(fig_dir)
    sec = Section("boundaries", "Where each claim breaks")
    ordered = sorted(res.boundaries, key=lambda b: (_claim_order(b.claim), b.study))
    rows = [(claim_title(b.claim), b, b.stored.study) for b in ordered]
    text = [
        "Each claim holds in part of a physical parameter's range and breaks in another. Each "
        "study below varies one physical parameter of the robot, its gait or its contact with "
        "the floor, and finds adaptively (bisection of the brackets where the claim's state "
        "changes, `validation/experiments/studies/boundary.py`) where the claim's prediction error crosses "
        "the bound declared in its study file before the run. Every evaluated value runs the same "
        "seeded repeats (common random numbers); a fall or a run that fails breaks the claim and "
        "is counted, never dropped. The crossing's interval is a bootstrap over the repeats (mean "
        "criterion) or a profile-likelihood interval of a logistic fit of the breaking repeats "
        "(probability criterion). The full-size tables are stored in `reports/studies/` with "
        "their provenance (commit, study spec hash, code hash) and run by `testbed study NAME`; "
        "the report reads a table whose spec hash is the study file's and runs a study again "
        "only when its table is stale.",
    ]
    if res.contours:
        text.append(
            "A two-parameter study finds the contour where the error crosses its bound by "
            "refining the cells of a grid whose corners disagree (`find_contour`), down to a "
            "stated resolution on each axis; each crossing on a cell edge has its band."
        )
    if res.boundaries:
        total = res.grid_evaluations / res.evaluations
        text.append(
            f"Over the {len(res.boundaries) + len(res.contours)} boundary studies the searches used "
            f"{res.evaluations} evaluations where uniform grids at the same resolutions would "
            f"use {res.grid_evaluations}: {total:.1f}x fewer. Claims with a crossing: "
            + ", ".join(claim_title(k) for k in res.claims_with_crossing) + "."
        )  # fmt: skip
        path = save(holds_summary_figure(rows), fig_dir / "boundaries_summary.png")
        cap = ("Where each claim holds, over the physical parameter its study varies: green "
               "holds, red breaks, orange the 95 % interval of the crossing")  # fmt: skip
        sec.figures.append((cap, path))
        sec.first_screen = (cap, path)
    for b in ordered:
        text.append(_study_text(b))
        study = b.stored.study
        _, mu, sy = quantity(study, b.metric)
        path = save(boundary_map(b, study), fig_dir / f"boundary_{b.study}.png")
        sec.figures.append((
            f"{_caption_head(b, sy, mu)}Top: every repeat, the mean and its band, where the "
            "claim holds (green) or breaks (red), the crossing and its interval (orange); "
            "bottom: the error of each repeat at each value, centred on the bound (failed "
            "repeats grey with a red x)", path))  # fmt: skip
    for c in sorted(res.contours, key=lambda c: (_claim_order(c.claim), c.study)):
        text.append(_contour_text(c))
        study = c.stored.study
        _, mu, sm = quantity(study, c.metric)
        path = save(contour_map(c, study), fig_dir / f"contour_{c.study}.png")
        sec.figures.append((
            f"{_caption_head(c, sm, mu)}Every evaluated point coloured by its mean error over the "
            "repeats, the contour where it crosses the bound (black) and each crossing's band "
            "along its cell edge (orange)", path))  # fmt: skip
        sec.tables.append((f"contour of {c.study}: one row per crossing on a cell edge, its "
                           "band along the edge", c.contour))  # fmt: skip
    for s in res.sensitivities:
        text.append(_sensitivity_text(s))
        path = save(sensitivity_figure(s, s.stored.study), fig_dir / f"sensitivity_{s.study}.png")
        sec.figures.append((f"Sensitivity of {s.metric} ({s.study}): {s.method} indices with "
                            f"their {100 * s.level:g} % intervals", path))  # fmt: skip
        sec.tables.append((f"{s.method} indices of {s.metric} ({s.study})", s.indices))
    for name, err in res.errors.items():
        text.append(f"**Study `{name}` could not be read or run:** `{err}`")
    sec.text = "\n\n".join(text)
    if res.boundaries:
        sec.tables.insert(0, ("boundary studies: crossing, interval, evaluations against a "
                              "uniform grid, provenance", _summary_table(ordered)))  # fmt: skip
    sec.checks = list(res.checks)
    return sec
