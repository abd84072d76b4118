"""Spatial inertia of rigid bodies and the locked inertia of a mechanism (Section II of the paper).

All 6x6 inertias are in the paper's (angular, linear) order, so the momentum of a body with twist
``T = (w, v)`` is ``P = I T = (L, p)``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .spatial import Ad, hat

__all__ = [
    "spatial_inertia",
    "principal_inertia",
    "transform_inertia",
    "locked_inertia",
    "InertiaDecomposition",
    "decompose_inertia",
    "kinetic_coenergy",
    "equivalent_ellipsoid",
    "check_spatial_inertia",
]


def _sym3(J, name: str) -> np.ndarray:
    J = np.asarray(J, dtype=float)
    if J.shape != (3, 3):
        raise ValueError(f"{name} must have shape (3, 3), got {J.shape}")
    if not np.all(np.isfinite(J)):
        raise ValueError(f"{name} has non-finite entries: {J.tolist()}")
    scale = max(np.abs(J).max(), 1e-300)
    if np.abs(J - J.T).max() > 1e-9 * scale:
        raise ValueError(f"{name} must be symmetric, got {J.tolist()}")
    return 0.5 * (J + J.T)


def check_rotational_inertia(J, name: str = "rotational inertia") -> np.ndarray:
    """Validate a 3x3 rotational inertia about the centre of mass: symmetric, positive definite,
    and satisfying the triangle inequalities ``J_i <= J_j + J_k`` of a physical mass distribution."""
    J = _sym3(J, name)
    eig = np.linalg.eigvalsh(J)
    if eig[0] <= 0.0:
        raise ValueError(f"{name} must be positive definite, got eigenvalues {eig.tolist()}")
    tol = 1e-9 * eig[-1]
    if eig[2] > eig[0] + eig[1] + tol:
        raise ValueError(
            f"{name} violates the triangle inequality J_max <= J_a + J_b of a physical body: "
            f"principal moments {eig.tolist()}"
        )
    return J


def spatial_inertia(mass: float, com, J_com) -> np.ndarray:
    """6x6 spatial inertia, in (angular, linear) order, of a rigid body with ``mass``, centre of mass
    ``com`` and rotational inertia ``J_com`` about the centre of mass, all in one frame.

    ``I = [[J_c - m c^ c^, m c^], [m c^^T, m I3]]``; with ``com = 0`` and principal axes this is the
    diagonal form of Eq. (1) of the paper, ``I = diag(J, m I3)``.
    """
    if not np.isfinite(mass) or mass <= 0.0:
        raise ValueError(f"mass must be a positive finite number, got {mass}")
    c = np.asarray(com, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"com must be a finite 3-vector, got {np.asarray(com).tolist()}")
    J = check_rotational_inertia(J_com, "J_com")
    C = hat(c)
    return np.block([[J - mass * C @ C, mass * C], [mass * C.T, mass * np.eye(3)]])


def principal_inertia(mass: float, moments) -> np.ndarray:
    """Eq. (1): ``diag(J_x, J_y, J_z, m, m, m)`` in a principal frame at the centre of mass."""
    moments = np.asarray(moments, dtype=float)
    if moments.shape != (3,):
        raise ValueError(f"principal moments must be 3 numbers, got shape {moments.shape}")
    return spatial_inertia(mass, np.zeros(3), np.diag(moments))


def transform_inertia(I_a, H_ba) -> np.ndarray:
    """Express in frame ``b`` an inertia given in frame ``a``: ``I_b = Ad(H_ba)^T I_a Ad(H_ba)``.

    ``H_ba`` is the pose of frame ``b`` in frame ``a`` (``Ad(H_ba)`` maps twists expressed in ``b`` to
    twists expressed in ``a``), so ``T_b^T I_b T_b = T_a^T I_a T_a``. This is each term of Eq. (2)
    (read with the indexing of Eq. (6): ``Ad_{H_1^i}`` maps twists in the reference frame to body i).
    """
    I_a = np.asarray(I_a, dtype=float)
    if I_a.shape != (6, 6):
        raise ValueError(f"spatial inertia must have shape (6, 6), got {I_a.shape}")
    A = Ad(H_ba)
    return A.T @ I_a @ A


def locked_inertia(body_inertias: Iterable, H_jb: Iterable) -> np.ndarray:
    """Eq. (2): the locked inertia ``I_tot^j = sum_i Ad(H_ji)^T I_i^i Ad(H_ji)``.

    ``body_inertias[i]`` is body i's inertia in its own frame; ``H_jb[i]`` is the pose of the
    target frame ``j`` in body i's frame (``H_ji``). Equivalently pass ``inverse_pose(H_ij)`` for
    poses of the bodies in ``j``.
    """
    total = np.zeros((6, 6))
    n = 0
    for I_i, H in zip(body_inertias, H_jb, strict=True):
        total += transform_inertia(I_i, H)
        n += 1
    if n == 0:
        raise ValueError("locked_inertia needs at least one body")
    return total


def check_spatial_inertia(I, *, rtol: float = 1e-9) -> np.ndarray:
    """Validate the structure of a 6x6 (angular, linear) spatial inertia and return it symmetrised.

    It must be symmetric, positive definite, and its linear block must be ``m I3`` (a rigid-body
    inertia, not an arbitrary SPD matrix).
    """
    I = np.asarray(I, dtype=float)
    if I.shape != (6, 6):
        raise ValueError(f"spatial inertia must have shape (6, 6), got {I.shape}")
    if not np.all(np.isfinite(I)):
        raise ValueError("spatial inertia has non-finite entries")
    scale = np.abs(I).max()
    if np.abs(I - I.T).max() > rtol * scale:
        raise ValueError(
            f"spatial inertia must be symmetric; max |I - I^T| = {np.abs(I - I.T).max():.3g}"
        )
    I = 0.5 * (I + I.T)
    m = np.trace(I[3:, 3:]) / 3.0
    if m <= 0 or np.abs(I[3:, 3:] - m * np.eye(3)).max() > rtol * scale:
        raise ValueError(
            f"the linear block of a rigid-body inertia must be m*I3 with m > 0, got {I[3:, 3:].tolist()}"
        )
    C = I[:3, 3:] / m
    if np.abs(C + C.T).max() > rtol * scale / m:
        raise ValueError("the coupling block of a rigid-body inertia must be m*hat(c) (skew)")
    eig = np.linalg.eigvalsh(I)
    if eig[0] <= 0:
        raise ValueError(
            f"spatial inertia must be positive definite, got eigenvalues {eig.tolist()}"
        )
    return I


@dataclass(frozen=True)
class InertiaDecomposition:
    """The form of Eq. (1) recovered from a spatial inertia expressed in some frame ``j``.

    ``mass``; ``com`` (in ``j``); ``J_com`` (3x3 about the CoM, axes of ``j``); ``principal_moments``
    (ascending) and ``principal_axes`` (columns, in ``j``, right-handed) with
    ``J_com = axes @ diag(moments) @ axes.T``.
    """

    mass: float
    com: np.ndarray
    J_com: np.ndarray
    principal_moments: np.ndarray
    principal_axes: np.ndarray

    @property
    def H_principal(self) -> np.ndarray:
        """Pose of the principal frame (origin at CoM, axes along principal axes) in frame j."""
        H = np.eye(4)
        H[:3, :3] = self.principal_axes
        H[:3, 3] = self.com
        return H


def decompose_inertia(I) -> InertiaDecomposition:
    """Decompose a spatial inertia back into the form of Eq. (1): mass, CoM, principal moments/axes."""
    I = check_spatial_inertia(I)
    m = float(np.trace(I[3:, 3:]) / 3.0)
    C = I[:3, 3:] / m
    c = np.array([C[2, 1], C[0, 2], C[1, 0]])
    Ch = hat(c)
    J_com = I[:3, :3] + m * Ch @ Ch
    J_com = 0.5 * (J_com + J_com.T)
    moments, axes = np.linalg.eigh(J_com)
    if np.linalg.det(axes) < 0:
        axes[:, 2] = -axes[:, 2]
    return InertiaDecomposition(m, c, J_com, moments, axes)


def kinetic_coenergy(I, T) -> float:
    """Kinetic co-energy ``E* = 1/2 T^T I T`` (Eq. 5 for a single / locked body)."""
    T = np.asarray(T, dtype=float)
    I = np.asarray(I, dtype=float)
    if I.shape != (T.shape[0], T.shape[0]):
        raise ValueError(f"inertia shape {I.shape} does not match velocity of length {T.shape[0]}")
    return 0.5 * float(T @ I @ T)


def equivalent_ellipsoid(mass: float, principal_moments) -> np.ndarray:
    """Semi-axes ``(a, b, c)`` of the uniform solid ellipsoid with the given mass and principal
    moments (the Reaction Mass Pendulum of Lee & Goswami, ref. [19] of the paper).

    A uniform ellipsoid has ``J_x = m (b^2 + c^2) / 5`` and cyclic, so
    ``a^2 = 5 (J_y + J_z - J_x) / (2 m)`` and cyclic.
    """
    if mass <= 0:
        raise ValueError(f"mass must be positive, got {mass}")
    moments = np.asarray(principal_moments, dtype=float)
    if moments.shape != (3,):
        raise ValueError(f"expected 3 principal moments, got shape {moments.shape}")
    Jx, Jy, Jz = moments
    sq = 5.0 / (2.0 * mass) * np.array([Jy + Jz - Jx, Jz + Jx - Jy, Jx + Jy - Jz])
    if np.any(sq <= 0):
        raise ValueError(
            f"principal moments {[Jx, Jy, Jz]} violate the strict triangle inequality; "
            "no uniform ellipsoid has them"
        )
    return np.sqrt(sq)
