"""Where each claim breaks, as typed results: the stored boundary and sensitivity studies
(:mod:`.store`), one :class:`ClaimBoundary` per one-parameter boundary study, one
:class:`ClaimContour` per two-parameter one (its contour, cell by cell) and one
:class:`ClaimSensitivity` per sensitivity study, gathered in :class:`ClaimBoundaries` (the
report's part ``boundaries``, read by attribute).

Each result keeps what the report states: the claim the study tests (its file's ``[report]``
table), the parameter and its range, the bound declared in the study file and its reason, the
crossing(s) with their interval, the range where the claim holds, the evaluations the search used
against a uniform grid at the same resolution, and where the result came from (read from the
stored table or run, at which commit).

Checks, two-sided where a collapse would mean a broken comparison (:class:`BoundaryChecks`): the
search resolved every crossing to its ``xtol``; the interval is not a point (the repeats differ:
a collapsed interval would be repeats that perturb nothing); the smallest mean error over the
range is at least 1 % of the bound (an error near zero everywhere would be the model compared
with itself). A contour (:class:`ContourChecks`): its finest cell within each axis's resolution,
its widest band along a cell edge not a point, the same floor. For a sensitivity study: no
sample failed and the first-order indices sum to at most 1.2 (Sobol's first-order indices sum
to at most 1 up to sampling error; much more is a broken estimator).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ...results import Check, CheckSet
from .boundary import BoundaryResult, ContourResult, Crossing, Status
from .sensitivity import SensitivityResult
from .spec import Study, load_study
from .store import StoredStudy, load_or_run, stored_studies

__all__ = [
    "BoundaryChecks",
    "ContourChecks",
    "ClaimBoundary",
    "ClaimContour",
    "ClaimBoundaries",
    "ClaimSensitivity",
    "SensitivityChecks",
    "claim_boundary",
    "claim_contour",
    "claim_sensitivity",
    "holding_segments",
    "where_claims_break",
]


@dataclass(frozen=True)
class BoundaryChecks(CheckSet):
    #: every crossing's final bracket at most xtol wide
    resolved: Check | None
    #: the widest interval has a width (repeats that differ)
    interval_not_collapsed: Check | None
    #: the smallest mean error over the range, against 1 % of the bound
    error_floor: Check | None


@dataclass(frozen=True)
class ContourChecks(CheckSet):
    #: the finest cell at most each axis's resolution
    resolved: tuple[Check, Check]
    #: the widest band along a cell edge has a width (repeats that differ)
    interval_not_collapsed: Check | None
    #: the smallest mean error over the two ranges, against 1 % of the bound
    error_floor: Check | None


@dataclass(frozen=True)
class SensitivityChecks(CheckSet):
    failed_samples: Check
    first_order_sum: tuple[Check, Check] | None


def holding_segments(result: BoundaryResult) -> tuple[tuple[float, float], ...]:
    """The parts of the range where the claim holds, from the states of the evaluated points
    split at each crossing's estimate (an empty tuple: it breaks everywhere)."""
    lo, hi = result.range
    if result.status is Status.HOLDS_EVERYWHERE:
        return ((lo, hi),)
    if result.status is Status.BREAKS_EVERYWHERE:
        return ()
    cuts = [lo, *(c.x for c in result.crossings), hi]
    pts = result.points.sort_values(result.parameter)
    x, breaks = pts[result.parameter].to_numpy(float), pts["breaks"].to_numpy(bool)
    out = []
    for a, b in zip(cuts, cuts[1:], strict=False):
        inside = (x >= a) & (x <= b)
        if inside.any() and not breaks[inside].any():
            out.append((float(a), float(b)))
    return tuple(out)


class _FromResult:
    """An attribute of a claim's typed result read from its stored study's result (the one
    source), optionally converted (lists read back from storage into tuples)."""

    def __init__(self, convert=None):
        self.convert = convert

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        v = getattr(obj.result, self.name)
        return self.convert(v) if self.convert is not None else v


class _StudyOutcome:
    """What a boundary study of either kind decided, read from its stored result (``result``):
    the bound as declared in the study file, the criterion, the crossing probability and the
    interval's level, the seeded repeats, the status and its message, and the search's cost
    against a grid at the finest resolution."""

    bound = _FromResult()
    criterion = _FromResult()
    probability = _FromResult()
    level = _FromResult()
    repeats = _FromResult()
    status = _FromResult()
    message = _FromResult()
    #: the search's repeat evaluations, and a uniform grid's at the finest resolution with as
    #: many repeats, and its points
    evaluations = _FromResult()
    grid_evaluations = _FromResult()
    grid_points = _FromResult()
    grid_ratio = _FromResult()


@dataclass(frozen=True, kw_only=True, eq=False)
class ClaimBoundary(_StudyOutcome):
    """One boundary study's result, as the report states it."""

    #: the claim it tests (a key of the report's claims) and the study
    claim: str
    study: str
    description: str
    #: the metric and the reason the study file gives for its bound
    metric: str
    bound_reason: str
    #: where the claim holds on the range
    holds: tuple[tuple[float, float], ...]
    #: failed repeats (falls, solver failures), with their reasons and counts
    failures: pd.DataFrame = field(repr=False)
    #: the stored study: its result (BoundaryResult), table and provenance
    stored: StoredStudy = field(repr=False)
    checks: BoundaryChecks

    # read from the stored result (beside :class:`_StudyOutcome`'s): the varied parameter (a
    # dotted path of the case), its range, the resolution and the crossings
    parameter = _FromResult()
    range = _FromResult(tuple)
    xtol = _FromResult()
    crossings = _FromResult(tuple)

    @property
    def result(self) -> BoundaryResult:
        return self.stored.result

    @property
    def points(self) -> int:
        """Parameter values evaluated."""
        return len(self.result.points)

    @property
    def crossing(self) -> Crossing | None:
        return self.crossings[0] if self.crossings else None


@dataclass(frozen=True, kw_only=True, eq=False)
class ClaimContour(_StudyOutcome):
    """One two-parameter boundary study's result, as the report states it: the contour where
    the claim's error crosses its bound, one row per crossing on a cell edge (``contour``: both
    parameters, the band's ends along the edge, the edge's axis), and which side breaks."""

    claim: str
    study: str
    description: str
    metric: str
    bound_reason: str
    failures: pd.DataFrame = field(repr=False)
    stored: StoredStudy = field(repr=False)
    checks: ContourChecks

    @property
    def result(self) -> ContourResult:
        return self.stored.result

    # read from the stored result (beside :class:`_StudyOutcome`'s): both parameters, their
    # ranges, the refinement's tolerance and finest cell per axis
    parameters = _FromResult(tuple)
    ranges = _FromResult(lambda r: tuple(tuple(x) for x in r))
    tol = _FromResult(tuple)
    cell = _FromResult(tuple)
    #: a row per crossing on a cell edge
    contour = _FromResult()
    #: the evaluated points (both parameters, mean, breaks)
    points = _FromResult()

    def crossings_along_first(self) -> pd.DataFrame:
        """The contour's crossings on edges along the first parameter (at a fixed value of the
        second), sorted by the second then the first."""
        a, b = self.parameters
        k = self.contour[self.contour["edge_axis"] == a]
        return k.sort_values([b, a]).reset_index(drop=True)

    def breaks_below_first(self, at: float) -> bool | None:
        """Whether, at the evaluated value of the second parameter nearest ``at``, the claim
        breaks at the smallest evaluated value of the first (``None`` without points)."""
        a, b = self.parameters
        pts = self.points
        if pts is None or not len(pts):
            return None
        near = pts.loc[(pts[b] - at).abs() == (pts[b] - at).abs().min()]
        return bool(near.sort_values(a)["breaks"].iloc[0])


@dataclass(frozen=True, kw_only=True, eq=False)
class ClaimSensitivity:
    """One sensitivity study's indices, as the report states them."""

    claim: str
    study: str
    description: str
    metric: str
    method: str
    level: float
    n: int
    #: parameter -> (low, high)
    parameters: dict
    #: a row per parameter (Sobol: S1, ST with their interval ends; Morris: mu_star, sigma)
    indices: pd.DataFrame
    failure: str
    n_failed: int
    evaluations: int
    stored: StoredStudy = field(repr=False)
    checks: SensitivityChecks


@dataclass(frozen=True, kw_only=True, eq=False)
class ClaimBoundaries:
    """Every stored boundary and sensitivity study: the report's "Where each claim breaks"."""

    boundaries: tuple[ClaimBoundary, ...]
    sensitivities: tuple[ClaimSensitivity, ...]
    #: study name -> error of a study that could not be read or run
    errors: dict
    wall_s: float
    #: the two-parameter boundary studies
    contours: tuple[ClaimContour, ...] = ()

    def for_claim(self, claim: str) -> tuple[ClaimBoundary, ...]:
        """The boundary studies of ``claim`` (a key of the report's claims)."""
        return tuple(b for b in self.boundaries if b.claim == claim)

    @property
    def claims_with_crossing(self) -> tuple[str, ...]:
        """The claims for which a study found a crossing with its interval."""
        return tuple(dict.fromkeys(b.claim for b in self.boundaries if b.crossings))

    @property
    def evaluations(self) -> int:
        """The repeat evaluations of every boundary search, one- and two-parameter."""
        return sum(b.evaluations for b in (*self.boundaries, *self.contours))

    @property
    def grid_evaluations(self) -> int:
        """What uniform grids at the same resolutions would have used."""
        return sum(b.grid_evaluations for b in (*self.boundaries, *self.contours))

    @property
    def checks(self) -> tuple[Check, ...]:
        out = [c for b in self.boundaries for c in b.checks]
        out += [c for b in self.contours for c in b.checks]
        out += [c for s in self.sensitivities for c in s.checks]
        out += [Check(f"boundaries: study {n} ran", 0.0, 1.0, ">=") for n in self.errors]
        return tuple(out)


def _failures(table: pd.DataFrame) -> pd.DataFrame:
    t = table[table["failed"]]
    if not len(t):
        return pd.DataFrame(columns=["reason", "repeats"])
    reasons = t["reason"].astype(str).str.replace(r"= [-0-9.e+]+ ", "= x ", regex=True)
    return reasons.value_counts().rename_axis("reason").reset_index(name="repeats")


def _boundary_checks(name: str, r: BoundaryResult) -> BoundaryChecks:
    k = f"boundaries: {name}"
    resolved = widest = None
    if r.crossings:
        resolved = Check(f"{k}: widest final bracket", max(c.bracket[1] - c.bracket[0]
                                                           for c in r.crossings),
                         r.xtol * (1 + 1e-9), "<=")  # fmt: skip
        widest = Check(f"{k}: widest crossing interval",
                       max(c.high - c.low for c in r.crossings), 1e-9 * (r.range[1] - r.range[0]),
                       ">=")  # fmt: skip
    floor = None
    if r.criterion == "mean" and "min_mean" in r.extremes:
        floor = Check(f"{k}: smallest mean error over the range", float(r.extremes["min_mean"]),
                      0.01 * abs(r.bound.value), ">=")  # fmt: skip
    elif r.criterion == "probability" and r.table["value"].notna().any():
        floor = Check(f"{k}: smallest error of a repeat over the range",
                      float(r.table["value"].min()), 0.01 * abs(r.bound.value), ">=")  # fmt: skip
    return BoundaryChecks(resolved=resolved, interval_not_collapsed=widest, error_floor=floor)


def claim_boundary(stored: StoredStudy) -> ClaimBoundary:
    """The typed result of a stored boundary study (one parameter)."""
    study, r = stored.study, stored.result
    if isinstance(r, ContourResult) or not isinstance(r, BoundaryResult):
        raise ValueError(f"study {study.label!r}: a one-parameter boundary result is expected, got "
                         f"{type(r).__name__}")  # fmt: skip
    spec = study.boundary
    return ClaimBoundary(
        claim=study.report.claim, study=study.name, description=study.description,
        metric=spec.metric, bound_reason=study.report.bound_reason, holds=holding_segments(r),
        failures=_failures(r.table), stored=stored, checks=_boundary_checks(study.name, r),
    )  # fmt: skip


def _contour_checks(name: str, r: ContourResult) -> ContourChecks:
    k = f"boundaries: {name}"
    resolved = tuple(Check(f"{k}: finest cell along {p}", float(c), float(t) * (1 + 1e-9), "<=")
                     for p, c, t in zip(r.parameters, r.cell, r.tol, strict=True))  # fmt: skip
    widest = None
    if len(r.contour):
        widths = [max(row[f"{p}_high"] - row[f"{p}_low"] for p in r.parameters)
                  for _, row in r.contour.iterrows()]  # fmt: skip
        span = min(hi - lo for lo, hi in r.ranges)
        widest = Check(f"{k}: widest band along a cell edge", float(max(widths)), 1e-9 * span,
                       ">=")  # fmt: skip
    floor = None
    if r.criterion == "mean" and "min_mean" in r.extremes:
        floor = Check(f"{k}: smallest mean error over the ranges",
                      float(r.extremes["min_mean"]), 0.01 * abs(r.bound.value), ">=")  # fmt: skip
    return ContourChecks(resolved=resolved, interval_not_collapsed=widest, error_floor=floor)


def claim_contour(stored: StoredStudy) -> ClaimContour:
    """The typed result of a stored two-parameter boundary study (a contour)."""
    study, r = stored.study, stored.result
    if not isinstance(r, ContourResult):
        raise ValueError(f"study {study.label!r}: a two-parameter (contour) result is expected, "
                         f"got {type(r).__name__}")  # fmt: skip
    return ClaimContour(
        claim=study.report.claim, study=study.name, description=study.description,
        metric=study.boundary.metric, bound_reason=study.report.bound_reason,
        failures=_failures(r.table), stored=stored, checks=_contour_checks(study.name, r),
    )  # fmt: skip


def claim_sensitivity(stored: StoredStudy) -> ClaimSensitivity:
    """The typed result of a stored sensitivity study."""
    study, r = stored.study, stored.result
    if not isinstance(r, SensitivityResult):
        raise ValueError(f"study {study.label!r}: a sensitivity result is expected, got "
                         f"{type(r).__name__}")  # fmt: skip
    k = f"boundaries: {study.name}"
    s1 = None
    if r.method == "sobol":
        total = float(np.sum(r.indices["S1"]))
        s1 = (Check(f"{k}: sum of first-order indices", total, -0.2, ">="),
              Check(f"{k}: sum of first-order indices", total, 1.2, "<="))  # fmt: skip
    return ClaimSensitivity(
        claim=study.report.claim, study=study.name, description=study.description,
        metric=study.sensitivity.metric, method=r.method, level=r.level, n=r.n,
        parameters=dict(r.parameters), indices=r.indices, failure=r.failure,
        n_failed=r.n_failed, evaluations=r.evaluations, stored=stored,
        checks=SensitivityChecks(failed_samples=Check(f"{k}: failed samples", r.n_failed, 0,
                                                      "<=", "count"), first_order_sum=s1),
    )  # fmt: skip


def where_claims_break(names=None, *, store=None, n_workers: int | None = 1,
                       progress: Callable[[str], None] | None = None) -> ClaimBoundaries:  # fmt: skip
    """Every stored study (``names``: some of them, default :func:`~.store.stored_studies`)
    read from its table, or run where the table is stale (:func:`~.store.load_or_run`); a study
    that cannot be read or run is recorded in ``errors`` (its error text), the others go on."""
    from .store import stored_path

    t0 = time.perf_counter()
    bounds, contours, sens, errors = [], [], [], {}
    for name in names or stored_studies():
        try:
            study: Study = load_study(name)
            path = stored_path(study, store)
            got = load_or_run(study, path, n_workers=n_workers, progress=progress)
            if study.boundary is not None and isinstance(got.result, ContourResult):
                contours.append(claim_contour(got))
            elif study.boundary is not None:
                bounds.append(claim_boundary(got))
            else:
                sens.append(claim_sensitivity(got))
        except Exception as exc:  # noqa: BLE001 - isolation: the other studies still report
            errors[name] = f"{type(exc).__name__}: {exc}"
    return ClaimBoundaries(boundaries=tuple(bounds), sensitivities=tuple(sens), errors=errors,
                           wall_s=time.perf_counter() - t0, contours=tuple(contours))  # fmt: skip
