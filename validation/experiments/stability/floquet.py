"""Return-map numerics, model-agnostic: Floquet multipliers of a stride map by central finite
differences with the perturbation size chosen by a convergence check
(:func:`floquet_multipliers`), and the edge of a basin slice by bisection
(:func:`bisect_boundaries`).

A stride map is handed in as a batch function ``F(dX) -> Y``: ``dX`` (n, d) are perturbations of
the section coordinates about the fixed point ``x*``, ``Y`` (n, K, d) the section coordinates
at the next ``K`` crossings of the section (NaN where the walker fell). With ``K = 1`` the
Jacobian is ``D_1 = dP/dx`` of the one-stride map on the perturbed coordinates only (the others
held at the fixed point's values). With ``K >= 3`` the map is also fitted on the later strides:
``D_k = d x_k / d x_0`` (central differences) and ``A`` the least-squares solution of
``D_{k+1} = A D_k`` over ``k = 1 .. K-1``: after the first stride the coordinates not perturbed
(the configuration at the strike) have followed the perturbation, so ``A`` is the stride map with
them free, seen through the section coordinates; the fit's relative residual says how well ``d``
coordinates carry it. Floquet multipliers are the eigenvalues of ``A`` (or ``D_1`` with ``K <
3``), sorted by modulus, largest first.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "EPS_SEQUENCE",
    "FloquetResult",
    "BasinEdge",
    "spectrum_distance",
    "floquet_multipliers",
    "bisect_boundaries",
    "decay_ratio",
]

#: The perturbation sizes tried, largest first (units of the section coordinates).
EPS_SEQUENCE = (1e-2, 3e-3, 1e-3, 3e-4)


@dataclass(frozen=True)
class FloquetResult:
    """Multipliers at every perturbation size tried and the one the convergence check chose.

    ``eps``: the sizes tried; ``multipliers[j]``: the eigenvalues at ``eps[j]`` (sorted by modulus,
    largest first; NaN if a perturbed walk fell); ``change[j]``: the spectrum's distance
    (:func:`spectrum_distance`) from the one at ``eps[j-1]`` (NaN for ``j = 0``); ``chosen``: the
    index of the first size whose change is below ``tol`` (else the smallest change,
    ``converged`` False); ``D1``: the one-stride Jacobian at the chosen size; ``A``: the stride map
    fitted on the later strides (``None`` with fewer than 3 strides); ``fit_residual``: its
    relative residual."""

    eps: tuple[float, ...]
    multipliers: tuple[np.ndarray, ...]
    change: tuple[float, ...]
    tol: float
    chosen: int
    converged: bool
    D1: np.ndarray
    A: np.ndarray | None
    fit_residual: float

    @property
    def eps_chosen(self) -> float:
        return self.eps[self.chosen]

    @property
    def chosen_multipliers(self) -> np.ndarray:
        return self.multipliers[self.chosen]

    @property
    def max_modulus(self) -> float:
        return float(np.max(np.abs(self.chosen_multipliers)))


def spectrum_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The Hausdorff distance between two sets of eigenvalues (complex plane): the largest
    distance from an eigenvalue of one to the nearest of the other (inf if either has NaN)."""
    a, b = np.asarray(a, complex), np.asarray(b, complex)
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return float("inf")
    d = np.abs(a[:, None] - b[None, :])
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def _sorted_eig(M: np.ndarray) -> np.ndarray:
    if not np.all(np.isfinite(M)):
        return np.full(len(M), np.nan, complex)
    ev = np.linalg.eigvals(M)
    return ev[np.argsort(-np.abs(ev), kind="stable")]


def _fit(D: np.ndarray, rcond: float) -> tuple[np.ndarray | None, float]:
    """``A`` with ``D[k+1] = A D[k]`` for ``k >= 1`` in the least-squares sense, and the
    relative residual."""
    K = len(D)
    if K < 3 or not np.all(np.isfinite(D)):
        return None, float("nan")
    X = np.hstack(list(D[1 : K - 1]))
    Y = np.hstack(list(D[2:K]))
    A = Y @ np.linalg.pinv(X, rcond=rcond)
    res = np.linalg.norm(Y - A @ X) / max(np.linalg.norm(Y), 1e-300)
    return A, float(res)


def floquet_multipliers(
    F: Callable[[np.ndarray], np.ndarray],
    d: int,
    eps: Sequence[float] = EPS_SEQUENCE,
    *,
    tol: float = 0.02,
    rcond: float = 1e-6,
) -> FloquetResult:
    """The Floquet multipliers of the stride map ``F`` (module docstring) about its fixed point.

    Every size of ``eps`` is tried (one batch of ``2 d len(eps)`` perturbations, ``+-eps e_i``);
    the chosen one is the first whose multipliers moved less than ``tol`` (distance of the
    spectra, :func:`spectrum_distance`) from the previous, larger size's: below the sizes where
    the map's curvature shows, above those where the simulation's own noise does.

    Args:
        F: the stride map, ``F(dX) -> Y`` of shapes (n, d) -> (n, K, d).
        d: the number of section coordinates.
        eps: the perturbation sizes, largest first.
        tol: the convergence tolerance on the multipliers (absolute, complex plane).
        rcond: singular values of the fit's regressor below ``rcond`` times the largest are cut.

    Raises:
        ValueError: fewer than 2 sizes, a size that is not positive, or ``F``'s output shape.
    """
    eps = tuple(float(e) for e in eps)
    if len(eps) < 2 or min(eps) <= 0:
        raise ValueError(f"eps needs >= 2 positive sizes, got {eps}")
    if d < 1:
        raise ValueError(f"d must be >= 1, got {d}")
    dX = np.concatenate([np.vstack([e * np.eye(d), -e * np.eye(d)]) for e in eps])
    Y = np.asarray(F(dX), float)
    if Y.ndim != 3 or Y.shape[0] != len(dX) or Y.shape[2] != d:
        raise ValueError(f"F must return (n, K, d) = ({len(dX)}, K, {d}), got {Y.shape}")
    out = []
    for j, e in enumerate(eps):
        y = Y[2 * d * j : 2 * d * (j + 1)]
        D = np.transpose((y[:d] - y[d:]) / (2.0 * e), (1, 2, 0))  # (K, out, in)
        A, res = _fit(D, rcond)
        out.append((D[0], A, res, _sorted_eig(D[0] if A is None else A)))
    mult = tuple(o[3] for o in out)
    change = (float("nan"),) + tuple(
        spectrum_distance(mult[j], mult[j - 1]) for j in range(1, len(eps))
    )
    ok = [j for j in range(1, len(eps)) if change[j] < tol]
    if ok:
        chosen, converged = ok[0], True
    else:
        finite = [j for j in range(1, len(eps)) if np.isfinite(change[j])]
        chosen = min(finite, key=lambda j: change[j]) if finite else len(eps) - 1
        converged = False
    D1, A, res, _ = out[chosen]
    return FloquetResult(eps, mult, change, float(tol), chosen, converged, D1, A, res)


@dataclass(frozen=True)
class BasinEdge:
    """The edge of a basin slice along one direction: ``survived`` the largest size that was
    survived, ``fell`` the smallest that was not (``inf`` if none up to the range's top),
    ``status`` ``"bracketed"`` (the edge lies in ``[survived, fell]``, at most the resolution
    wide), ``"survived_max"`` (survived the largest size tried) or ``"fell_at_zero"`` (the
    unperturbed walk fell: no basin)."""

    survived: float
    fell: float
    status: str
    evaluations: int


def bisect_boundaries(
    survives: Callable[[np.ndarray], np.ndarray],
    n: int,
    hi: float,
    resolution: float,
) -> list[BasinEdge]:
    """The edges of ``n`` basin slices at once, by bisection on ``[0, hi]`` to ``resolution``.

    ``survives(a) -> bool (n,)`` runs the walk with the perturbation of size ``a[i]`` along
    direction ``i`` (one batch per call; NaN: direction ``i`` is not asked this time, its answer
    is ignored). Size 0 and ``hi`` are tried first; each direction is
    then bisected until its bracket is at most ``resolution`` wide. The survive/fall outcome is
    assumed monotone in the size along a direction (one edge); where it is not, the bisection
    finds one of the edges.

    Raises:
        ValueError: ``n < 1``, ``hi <= 0`` or a resolution outside ``(0, hi)``.
    """
    if n < 1 or not hi > 0 or not 0 < resolution < hi:
        raise ValueError(
            f"need n >= 1, hi > 0 and 0 < resolution < hi; got {n}, {hi}, {resolution}"
        )
    at0 = np.asarray(survives(np.zeros(n)), bool)
    athi = np.asarray(survives(np.full(n, float(hi))), bool)
    lo, up = np.zeros(n), np.full(n, float(hi))
    live = at0 & ~athi
    evals = np.full(n, 2)
    while np.any(live & (up - lo > resolution)):
        act = live & (up - lo > resolution)
        mid = 0.5 * (lo + up)
        s = np.asarray(survives(np.where(act, mid, np.nan)), bool)
        evals += act
        lo = np.where(act & s, mid, lo)
        up = np.where(act & ~s, mid, up)
    edges = []
    for i in range(n):
        if not at0[i]:
            edges.append(BasinEdge(0.0, 0.0, "fell_at_zero", int(evals[i])))
        elif athi[i]:
            edges.append(BasinEdge(float(hi), float("inf"), "survived_max", int(evals[i])))
        else:
            edges.append(BasinEdge(float(lo[i]), float(up[i]), "bracketed", int(evals[i])))
    return edges


def decay_ratio(residuals: Sequence[float], n: int = 5) -> float:
    """The settling walk's decay per stride: ``(r_last / r_{last-n}) ** (1/n)`` of the successive
    differences ``r_k = ||x_{k+1} - x_k||`` (NaN with fewer than ``n + 1``): an estimate of the
    slowest mode the settling excites, independent of the finite differences (and meaningless
    where the residuals are at the simulation's noise)."""
    r = np.asarray(residuals, float)
    if len(r) < n + 1 or not (r[-1] > 0 and r[-1 - n] > 0):
        return float("nan")
    return float((r[-1] / r[-1 - n]) ** (1.0 / n))
