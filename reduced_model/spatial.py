"""Spatial (screw) algebra in the paper's conventions.

Conventions (Section II of the paper, after Stramigioli):

* A twist is ``T = (omega, v)``: angular part first, then linear. ``T_ab_c`` is the twist of
  body ``a`` relative to body ``b`` expressed in frame ``c`` (paper: ``^cT_a^b``).
* A wrench is ``W = (tau, f)`` and a momentum screw ``P = (L, p)``, again angular first; they are
  dual to twists, so ``W^T T`` is a power.
* ``H_ab`` is the pose of frame ``a`` in frame ``b`` (paper: ``H_a^b``): it maps homogeneous
  coordinates in ``a`` to coordinates in ``b``, ``x_b = H_ab x_a``.
* ``Ad(H_ab)`` maps a twist expressed in ``a`` to the same twist expressed in ``b``:
  ``T_b = Ad(H_ab) T_a`` with ``Ad_H = [[R, 0], [p^ R, R]]``.
* ``ad(T)`` is the Lie-algebra adjoint, ``ad_T = [[w^, 0], [v^, w^]]``, so ``ad(T1) T2`` is the Lie
  bracket ``[T1, T2]``. Its transpose ``ad(T)^T`` is the dual (co-adjoint) action on wrenches
  and momenta that appears in Eq. 7 and Eq. 37: ``dP/dt = ad(T)^T P + W``.

Conversions to pinocchio's (linear, angular) order and to MuJoCo's free-joint convention live in
:mod:`reduced_model.conventions`.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "hat",
    "vee",
    "twist_hat",
    "twist_vee",
    "homogeneous",
    "rotation_of",
    "translation_of",
    "inverse_pose",
    "Ad",
    "Ad_inv",
    "ad",
    "ad_dual",
    "transform_twist",
    "transform_wrench",
    "so3_exp",
    "so3_log",
    "se3_exp",
    "se3_log",
    "geodesic_angle",
    "quat_to_matrix",
    "matrix_to_quat",
    "quat_multiply",
    "quat_conjugate",
    "quat_normalize",
    "quat_from_axis_angle",
    "quat_derivative_body",
]

_EYE3 = np.eye(3)


def _vec3(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {a.shape}")
    return a


def _vec6(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (6,):
        raise ValueError(f"{name} must be a 6-vector (angular, linear), got shape {a.shape}")
    return a


def _pose(H) -> np.ndarray:
    H = np.asarray(H, dtype=float)
    if H.shape != (4, 4):
        raise ValueError(f"a homogeneous transform must have shape (4, 4), got {H.shape}")
    return H


def hat(w) -> np.ndarray:
    """Skew-symmetric matrix ``w^`` with ``hat(w) @ x == cross(w, x)``."""
    x, y, z = _vec3(w, "w")
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def vee(W) -> np.ndarray:
    """Inverse of :func:`hat` (uses the antisymmetric part of ``W``)."""
    W = np.asarray(W, dtype=float)
    if W.shape != (3, 3):
        raise ValueError(f"vee expects a 3x3 matrix, got shape {W.shape}")
    return 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])


def twist_hat(T) -> np.ndarray:
    """The 4x4 matrix form ``T~ = [[w^, v], [0, 0]]`` of a twist (e.g. ``T_ab_a~ = H_ba Hdot_ab``)."""
    T = _vec6(T, "T")
    M = np.zeros((4, 4))
    M[:3, :3] = hat(T[:3])
    M[:3, 3] = T[3:]
    return M


def twist_vee(M) -> np.ndarray:
    """Inverse of :func:`twist_hat`."""
    M = np.asarray(M, dtype=float)
    if M.shape != (4, 4):
        raise ValueError(f"twist_vee expects a 4x4 matrix, got shape {M.shape}")
    return np.concatenate([vee(M[:3, :3]), M[:3, 3]])


def homogeneous(R=None, p=None) -> np.ndarray:
    """Homogeneous transform ``H = [[R, p], [0, 1]]`` (identity parts where omitted)."""
    H = np.eye(4)
    if R is not None:
        R = np.asarray(R, dtype=float)
        if R.shape != (3, 3):
            raise ValueError(f"R must have shape (3, 3), got {R.shape}")
        H[:3, :3] = R
    if p is not None:
        H[:3, 3] = _vec3(p, "p")
    return H


def rotation_of(H) -> np.ndarray:
    return _pose(H)[:3, :3]


def translation_of(H) -> np.ndarray:
    return _pose(H)[:3, 3]


def inverse_pose(H) -> np.ndarray:
    """``H_ba`` from ``H_ab``: ``[[R^T, -R^T p], [0, 1]]``."""
    H = _pose(H)
    R, p = H[:3, :3], H[:3, 3]
    return homogeneous(R.T, -R.T @ p)


def Ad(H) -> np.ndarray:
    """Adjoint of ``H_ab``: ``T_b = Ad(H_ab) T_a`` with ``Ad_H = [[R, 0], [p^ R, R]]`` (Eq. 2, 4)."""
    H = _pose(H)
    R, p = H[:3, :3], H[:3, 3]
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[3:, 3:] = R
    A[3:, :3] = hat(p) @ R
    return A


def Ad_inv(H) -> np.ndarray:
    """``Ad(H)^-1 = Ad(H^-1)`` computed in closed form."""
    return Ad(inverse_pose(H))


def ad(T) -> np.ndarray:
    """Lie-algebra adjoint ``ad_T = [[w^, 0], [v^, w^]]``; ``ad(T1) @ T2`` is the bracket [T1, T2]."""
    T = _vec6(T, "T")
    A = np.zeros((6, 6))
    W = hat(T[:3])
    A[:3, :3] = W
    A[3:, 3:] = W
    A[3:, :3] = hat(T[3:])
    return A


def ad_dual(T, P) -> np.ndarray:
    """Dual (co-adjoint) action ``ad_T^T P`` on a momentum or wrench ``P = (L, p)``.

    This is the gyroscopic term of the Euler-Poincare equation Eq. 7 / Eq. 37,
    ``dP/dt = ad_T^T P + W``; in components ``ad_T^T P = (L x w + p x v, p x w)``.
    """
    T = _vec6(T, "T")
    P = _vec6(P, "P")
    w, v = T[:3], T[3:]
    L, p = P[:3], P[3:]
    return np.concatenate([np.cross(L, w) + np.cross(p, v), np.cross(p, w)])


def transform_twist(H_ab, T_a) -> np.ndarray:
    """Re-express a twist from frame a to frame b: ``T_b = Ad(H_ab) T_a``."""
    return Ad(H_ab) @ _vec6(T_a, "T_a")


def transform_wrench(H_ab, W_a) -> np.ndarray:
    """Re-express a wrench (or momentum) from frame a to frame b: ``W_b = Ad(H_ba)^T W_a``.

    Chosen so that the power ``W^T T`` is frame independent.
    """
    return Ad(inverse_pose(H_ab)).T @ _vec6(W_a, "W_a")


# ----------------------------------------------------------------------------------------------
# exp / log
# ----------------------------------------------------------------------------------------------


def so3_exp(w) -> np.ndarray:
    """Rodrigues' formula: rotation matrix ``exp(w^)``."""
    w = _vec3(w, "w")
    th = np.linalg.norm(w)
    W = hat(w)
    if th < 1e-8:
        # Taylor expansion to third order keeps ~1e-24 relative error here.
        return _EYE3 + W + 0.5 * W @ W
    return _EYE3 + np.sin(th) / th * W + _one_minus_cos_over_sq(th) * W @ W


def _one_minus_cos_over_sq(th: float) -> float:
    """``(1 - cos th) / th^2`` written as ``2 sin^2(th/2) / th^2``: no cancellation at small th."""
    s = np.sin(0.5 * th) / (0.5 * th)
    return 0.5 * s * s


def _th_minus_sin_over_cube(th: float) -> float:
    """``(th - sin th) / th^3``; a Taylor series below 0.05 rad avoids the cancellation of
    ``th - sin th`` (truncation error there < th^8 / 4e7 ~ 1e-18)."""
    if th < 0.05:
        t2 = th * th
        return 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362880.0
    return (th - np.sin(th)) / th**3


def so3_log(R) -> np.ndarray:
    """Rotation vector ``w`` with ``so3_exp(w) == R`` and ``|w| <= pi``."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"R must have shape (3, 3), got {R.shape}")
    # The quaternion route is accurate near 0 and near pi alike.
    q = matrix_to_quat(R)
    s = np.linalg.norm(q[1:])
    if s < 1e-12:
        return 2.0 * q[1:]  # q[0] ~ 1 here; first-order exact
    angle = 2.0 * np.arctan2(s, q[0])
    if angle > np.pi:
        angle -= 2.0 * np.pi
    return angle * q[1:] / s


def _so3_left_jacobian(w) -> np.ndarray:
    th = np.linalg.norm(w)
    W = hat(w)
    if th < 1e-8:
        return _EYE3 + 0.5 * W + W @ W / 6.0
    # Cancellation-free coefficients: the naive (1 - cos th) / th^2 multiplies W (first order) and
    # lost up to ~3e-11 absolute accuracy in se3_exp around th ~ 1e-6.
    return _EYE3 + _one_minus_cos_over_sq(th) * W + _th_minus_sin_over_cube(th) * W @ W


def se3_exp(T) -> np.ndarray:
    """``exp(T~)`` for a twist ``T = (w, v)``: the pose reached after unit time."""
    T = _vec6(T, "T")
    w, v = T[:3], T[3:]
    return homogeneous(so3_exp(w), _so3_left_jacobian(w) @ v)


def se3_log(H) -> np.ndarray:
    """Twist ``T`` with ``se3_exp(T) == H``."""
    H = _pose(H)
    w = so3_log(H[:3, :3])
    v = np.linalg.solve(_so3_left_jacobian(w), H[:3, 3])
    return np.concatenate([w, v])


def geodesic_angle(R_a, R_b) -> float:
    """Angle of the relative rotation ``R_a^T R_b`` in radians (the geodesic distance on SO(3))."""
    return float(np.linalg.norm(so3_log(np.asarray(R_a).T @ np.asarray(R_b))))


# ----------------------------------------------------------------------------------------------
# Unit quaternions, scalar first (w, x, y, z) as MuJoCo stores them.
# ----------------------------------------------------------------------------------------------


def _quat(q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (4,):
        raise ValueError(f"a quaternion must have shape (4,) in (w, x, y, z) order, got {q.shape}")
    return q


def quat_normalize(q) -> np.ndarray:
    q = _quat(q)
    n = np.linalg.norm(q)
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"cannot normalise quaternion {q.tolist()}: norm {n}")
    return q / n


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrix of a (not necessarily unit) quaternion ``(w, x, y, z)``."""
    w, x, y, z = quat_normalize(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quat(R) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` with ``w >= 0`` (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"R must have shape (3, 3), got {R.shape}")
    tr = np.trace(R)
    diag = np.diag(R)
    k = int(np.argmax([tr, *diag]))
    if k == 0:
        s = 2.0 * np.sqrt(max(1.0 + tr, 0.0))
        q = np.array(
            [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
        )
    elif k == 1:
        s = 2.0 * np.sqrt(max(1.0 + R[0, 0] - R[1, 1] - R[2, 2], 0.0))
        q = np.array(
            [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
        )
    elif k == 2:
        s = 2.0 * np.sqrt(max(1.0 - R[0, 0] + R[1, 1] - R[2, 2], 0.0))
        q = np.array(
            [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
        )
    else:
        s = 2.0 * np.sqrt(max(1.0 - R[0, 0] - R[1, 1] + R[2, 2], 0.0))
        q = np.array(
            [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
        )
    if q[0] < 0:
        q = -q
    return q / np.linalg.norm(q)


def quat_multiply(a, b) -> np.ndarray:
    """Hamilton product ``a * b`` (rotation ``b`` first, then ``a``)."""
    aw, ax, ay, az = _quat(a)
    bw, bx, by, bz = _quat(b)
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def quat_conjugate(q) -> np.ndarray:
    q = _quat(q)
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_from_axis_angle(axis, angle: float) -> np.ndarray:
    axis = _vec3(axis, "axis")
    n = np.linalg.norm(axis)
    if n < 1e-15:
        raise ValueError(f"rotation axis must be non-zero, got {axis.tolist()}")
    axis = axis / n
    return np.concatenate([[np.cos(0.5 * angle)], np.sin(0.5 * angle) * axis])


def quat_derivative_body(q, w_body) -> np.ndarray:
    """``dq/dt = 1/2 q * (0, w_b)`` for the body-frame angular velocity ``w_b``."""
    return 0.5 * quat_multiply(q, np.concatenate([[0.0], _vec3(w_body, "w_body")]))
