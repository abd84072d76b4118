"""Instantaneous impacts as momentum projections (Section III of the paper).

A velocity constraint ``sdot = A Tbar`` (Eq. 10) becomes active at an impact; the impulse
``A^T lambda`` (Eq. 11-12) brings ``sdot`` to zero (plastic impact) or, beyond the paper, to
``-e`` times its pre-impact normal value (Newton restitution on selected rows).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

__all__ = [
    "ContactRows",
    "ImpactResult",
    "momentum_projection",
    "velocity_projection",
    "impulse",
    "impact",
    "locked_momentum_projection",
    "locked_impact",
]


def _check_mass_matrix(M) -> tuple[np.ndarray, tuple]:
    M = np.asarray(M, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1]:
        raise ValueError(f"the mass matrix must be square, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError("the mass matrix has non-finite entries")
    scale = max(np.abs(M).max(), 1e-300)
    asym = np.abs(M - M.T).max()
    if asym > 1e-9 * scale:
        raise ValueError(f"the mass matrix must be symmetric; max |M - M^T| = {asym:.3g}")
    M = 0.5 * (M + M.T)
    try:
        cho = scipy.linalg.cho_factor(M, lower=True)
    except np.linalg.LinAlgError:
        eig = np.linalg.eigvalsh(M)
        raise ValueError(
            f"the mass matrix must be positive definite; smallest eigenvalue {eig[0]:.3g}"
        ) from None
    # cho_factor accepts some nearly singular matrices; guard with a condition estimate.
    d = np.diag(cho[0])
    if d.min() <= 1e-12 * d.max():
        eig = np.linalg.eigvalsh(M)
        raise ValueError(
            f"the mass matrix is numerically singular; eigenvalues range {eig[0]:.3g}..{eig[-1]:.3g}"
        )
    return M, cho


def _check_constraint(A, n: int, *, rank_tol: float = 1e-10) -> np.ndarray:
    A = np.asarray(A, dtype=float)
    if A.ndim == 1:
        A = A[None, :]
    if A.ndim != 2 or A.shape[1] != n:
        raise ValueError(f"the constraint matrix A must have shape (k, {n}), got {A.shape}")
    if A.shape[0] == 0:
        raise ValueError("the constraint matrix A has no rows")
    if not np.all(np.isfinite(A)):
        raise ValueError("the constraint matrix A has non-finite entries")
    s = np.linalg.svd(A, compute_uv=False)
    rank = int(np.sum(s > rank_tol * max(s[0], 1e-300)))
    if rank < A.shape[0]:
        raise ValueError(
            f"the constraint matrix A must have full row rank ({A.shape[0]}), got rank {rank} "
            f"(singular values {np.array2string(s, precision=3)}); remove redundant constraint rows"
        )
    return A


def _delassus(cho, A) -> tuple[np.ndarray, np.ndarray]:
    """``M^-1 A^T`` and the Delassus matrix ``G = A M^-1 A^T``."""
    MinvAT = scipy.linalg.cho_solve(cho, A.T)
    G = A @ MinvAT
    return MinvAT, 0.5 * (G + G.T)


def momentum_projection(M, A) -> np.ndarray:
    """Eq. (17): ``P(q) = I - A^T (A M^-1 A^T)^-1 A M^-1``, so that ``Pbar_+ = P Pbar_-`` (Eq. 16)."""
    M, cho = _check_mass_matrix(M)
    A = _check_constraint(A, M.shape[0])
    MinvAT, G = _delassus(cho, A)
    return np.eye(M.shape[0]) - A.T @ np.linalg.solve(G, MinvAT.T)


def velocity_projection(M, A) -> np.ndarray:
    """Eq. (18): ``P_T(q) = I - M^-1 A^T (A M^-1 A^T)^-1 A``, so that ``Tbar_+ = P_T Tbar_-``."""
    M, cho = _check_mass_matrix(M)
    A = _check_constraint(A, M.shape[0])
    MinvAT, G = _delassus(cho, A)
    return np.eye(M.shape[0]) - MinvAT @ np.linalg.solve(G, A)


def impulse(M, A, P_minus) -> np.ndarray:
    """Eq. (15): ``lambda = -(A M^-1 A^T)^-1 A M^-1 Pbar_-``, the plastic impulse magnitude."""
    M, cho = _check_mass_matrix(M)
    A = _check_constraint(A, M.shape[0])
    P_minus = np.asarray(P_minus, dtype=float)
    if P_minus.shape != (M.shape[0],):
        raise ValueError(f"P_minus must have shape ({M.shape[0]},), got {P_minus.shape}")
    _, G = _delassus(cho, A)
    return -np.linalg.solve(G, A @ scipy.linalg.cho_solve(cho, P_minus))


@dataclass(frozen=True)
class ContactRows:
    """Which rows of ``A`` belong to one point contact: one normal row and its tangential rows.

    Used to report the friction an impulse needs and to apply normal restitution. The normal row
    must measure the separating velocity (positive = moving away from the surface).
    """

    normal: int
    tangential: tuple[int, ...] = ()


@dataclass(frozen=True)
class ImpactResult:
    """Outcome of an impact. Velocities and momenta in the caller's generalized coordinates."""

    T_plus: np.ndarray
    P_plus: np.ndarray
    impulse: np.ndarray  # lambda, one entry per row of A
    energy_before: float
    energy_after: float
    constraint_velocity_before: np.ndarray  # A T_-
    constraint_velocity_after: np.ndarray  # A T_+
    friction_ratio: np.ndarray = field(default_factory=lambda: np.zeros(0))
    normal_impulse: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def energy_lost(self) -> float:
        return self.energy_before - self.energy_after

    @property
    def admissible(self) -> bool:
        """True when every contact pushes (``lambda_n >= 0``); see :meth:`needs_friction`."""
        return bool(np.all(self.normal_impulse >= -1e-12 * max(1.0, np.abs(self.impulse).max())))

    def needs_friction(self, mu: float) -> bool:
        """True when a Coulomb cone of coefficient ``mu`` holds the impulse (no slip during impact)."""
        return bool(self.admissible and np.all(self.friction_ratio <= mu))


def impact(
    M,
    A,
    T_minus,
    *,
    restitution: float = 0.0,
    contacts: Sequence[ContactRows] = (),
) -> ImpactResult:
    """Impact of a mechanism with mass matrix ``M`` on constraints ``sdot = A Tbar`` (Eq. 10-18).

    With ``restitution = 0`` this is the paper's plastic impact: ``lambda`` from Eq. (15),
    ``Pbar_+ = P(q) Pbar_-`` (Eq. 16-17) and ``Tbar_+ = P_T(q) Tbar_-`` (Eq. 18). With
    ``0 < restitution <= 1`` (beyond the paper) the normal rows named in ``contacts`` are given a
    post-impact separating velocity ``-e`` times their pre-impact value, the tangential and any
    other rows still go to zero: ``lambda = -(A M^-1 A^T)^-1 (I + E) A Tbar_-``.

    For each contact the result reports the friction ratio ``|lambda_t| / lambda_n`` that the impulse
    needs, and ``lambda_n``: the plastic no-slip impact is physically admissible only if every
    ``lambda_n >= 0`` and the friction ratio is within the friction coefficient.
    """
    M, cho = _check_mass_matrix(M)
    n = M.shape[0]
    A = _check_constraint(A, n)
    T_minus = np.asarray(T_minus, dtype=float)
    if T_minus.shape != (n,):
        raise ValueError(f"T_minus must have shape ({n},), got {T_minus.shape}")
    if not (0.0 <= restitution <= 1.0):
        raise ValueError(f"restitution must lie in [0, 1], got {restitution}")
    k = A.shape[0]
    for c in contacts:
        for r in (c.normal, *c.tangential):
            if not 0 <= r < k:
                raise ValueError(f"contact row {r} is outside the {k} rows of A")
    if restitution > 0.0 and not contacts:
        raise ValueError("restitution > 0 needs `contacts` naming the normal rows of A")

    MinvAT, G = _delassus(cho, A)
    u_minus = A @ T_minus
    target = np.zeros(k)
    if restitution > 0.0:
        for c in contacts:
            target[c.normal] = -restitution * u_minus[c.normal]
    lam = np.linalg.solve(G, target - u_minus)
    T_plus = T_minus + MinvAT @ lam
    P_plus = M @ T_plus
    ratios = []
    normals = []
    for c in contacts:
        ln = lam[c.normal]
        lt = np.linalg.norm(lam[list(c.tangential)]) if c.tangential else 0.0
        normals.append(ln)
        ratios.append(lt / ln if ln > 0 else np.inf)
    return ImpactResult(
        T_plus=T_plus,
        P_plus=P_plus,
        impulse=lam,
        energy_before=0.5 * float(T_minus @ M @ T_minus),
        energy_after=0.5 * float(T_plus @ M @ T_plus),
        constraint_velocity_before=u_minus,
        constraint_velocity_after=A @ T_plus,
        friction_ratio=np.array(ratios),
        normal_impulse=np.array(normals),
    )


def locked_momentum_projection(I_locked, A11) -> np.ndarray:
    """Eq. (27): ``P = I - A11^T (A11 I_tot^-1 A11^T)^-1 A11 I_tot^-1`` on the locked inertia.

    Eq. (26) shows that for a locked mechanism (``qdot_- = 0``, joints held by impulsive torques) the
    base twist after impact is Eq. (15) with ``A -> A11`` and ``M -> I_tot`` (the locked inertia).
    """
    return momentum_projection(I_locked, A11)


def locked_impact(I_locked, A11, T_minus, **kwargs) -> ImpactResult:
    """Impact of a locked mechanism treated as one rigid body with its locked inertia (Eq. 26-28).

    ``T_minus`` is the base twist before impact; the result's ``T_plus`` is Eq. (28),
    ``T_+ = I_tot^-1 P_+`` with ``P_+`` from Eq. (27).
    """
    I_locked = np.asarray(I_locked, dtype=float)
    if I_locked.shape != (6, 6):
        raise ValueError(f"the locked inertia must have shape (6, 6), got {I_locked.shape}")
    return impact(I_locked, A11, T_minus, **kwargs)
