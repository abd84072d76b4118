"""The one place where the paper's conventions meet pinocchio's and MuJoCo's.

===================  ==========================================  ===============================
quantity             paper / this package                        pinocchio / MuJoCo
===================  ==========================================  ===============================
twist                ``(omega, v)``, angular first               pinocchio Motion ``(v, omega)``
wrench, momentum     ``(tau, f)``, ``(L, p)``                     pinocchio Force ``(f, tau)``
spatial inertia      6x6 in (angular, linear) order              pinocchio 6x6 in (linear, angular)
free-floating base   ``(H_b0, T_b0_b)``: pose and body twist     pinocchio ``q = (p, x, y, z, w)``,
                                                                 ``v = (v_b, omega_b)`` (both body);
                                                                 MuJoCo ``qpos = (p, w, x, y, z)``,
                                                                 ``qvel = (v_world, omega_b)``
quaternion           ``(w, x, y, z)`` (scalar first, as MuJoCo)  pinocchio ``(x, y, z, w)``
===================  ==========================================  ===============================

``T_b0_b = (omega_b, v_b)`` is the twist of the base relative to the world, expressed in the base
frame (paper: ``^1T_1^0``): ``omega_b = R^T omega_world`` and ``v_b = R^T pdot`` where ``pdot`` is
the world velocity of the base frame's origin.

For a free-floating mechanism the paper's generalized velocity is ``Tbar = (T_b0_b, qdot)``
(Eq. 3). :func:`pinocchio_velocity_map` and :func:`mujoco_velocity_map` return the matrix ``K``
with ``v_other = K Tbar``, so that mass matrices convert as ``M_paper = K^T M_other K`` and
momenta as ``Pbar_paper = K^T Pbar_other``.
"""

from __future__ import annotations

import numpy as np

from .spatial import homogeneous, matrix_to_quat, quat_normalize, quat_to_matrix

__all__ = [
    "SWAP",
    "motion_from_pinocchio",
    "motion_to_pinocchio",
    "force_from_pinocchio",
    "force_to_pinocchio",
    "inertia_from_pinocchio",
    "inertia_to_pinocchio",
    "quat_wxyz_to_xyzw",
    "quat_xyzw_to_wxyz",
    "base_state_from_mujoco",
    "base_state_to_mujoco",
    "base_state_from_pinocchio",
    "base_state_to_pinocchio",
    "pinocchio_velocity_map",
    "mujoco_velocity_map",
]

#: Swaps the two 3-blocks of a 6-vector: (linear, angular) <-> (angular, linear). Its own inverse.
SWAP = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])


def _vec(x, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {a.shape}")
    return a


def motion_from_pinocchio(v_lin_ang) -> np.ndarray:
    """Pinocchio Motion vector ``(v, w)`` -> paper twist ``(w, v)``."""
    v = _vec(v_lin_ang, 6, "pinocchio motion")
    return np.concatenate([v[3:], v[:3]])


def motion_to_pinocchio(T) -> np.ndarray:
    """Paper twist ``(w, v)`` -> pinocchio Motion vector ``(v, w)``."""
    T = _vec(T, 6, "twist")
    return np.concatenate([T[3:], T[:3]])


def force_from_pinocchio(f_lin_ang) -> np.ndarray:
    """Pinocchio Force vector ``(f, tau)`` -> paper wrench ``(tau, f)``."""
    return motion_from_pinocchio(f_lin_ang)


def force_to_pinocchio(W) -> np.ndarray:
    """Paper wrench ``(tau, f)`` -> pinocchio Force vector ``(f, tau)``."""
    return motion_to_pinocchio(W)


def inertia_from_pinocchio(I_pin) -> np.ndarray:
    """Pinocchio's 6x6 inertia (linear, angular) -> the paper's (angular, linear): ``S I S``."""
    I_pin = np.asarray(I_pin, dtype=float)
    if I_pin.shape != (6, 6):
        raise ValueError(f"spatial inertia must have shape (6, 6), got {I_pin.shape}")
    return SWAP @ I_pin @ SWAP


def inertia_to_pinocchio(I) -> np.ndarray:
    """Paper 6x6 inertia (angular, linear) -> pinocchio's (linear, angular)."""
    return inertia_from_pinocchio(I)


def quat_wxyz_to_xyzw(q) -> np.ndarray:
    q = _vec(q, 4, "quaternion (w, x, y, z)")
    return np.array([q[1], q[2], q[3], q[0]])


def quat_xyzw_to_wxyz(q) -> np.ndarray:
    q = _vec(q, 4, "quaternion (x, y, z, w)")
    return np.array([q[3], q[0], q[1], q[2]])


def base_state_from_mujoco(qpos7, qvel6) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo free joint ``qpos = (p, quat_wxyz)``, ``qvel = (v_world, w_body)`` -> ``(H_b0, T_b0_b)``."""
    qpos7 = _vec(qpos7, 7, "free-joint qpos")
    qvel6 = _vec(qvel6, 6, "free-joint qvel")
    R = quat_to_matrix(qpos7[3:])
    H = homogeneous(R, qpos7[:3])
    T = np.concatenate([qvel6[3:], R.T @ qvel6[:3]])
    return H, T


def base_state_to_mujoco(H_b0, T_b0_b) -> tuple[np.ndarray, np.ndarray]:
    """``(H_b0, T_b0_b)`` -> MuJoCo free joint ``(qpos7, qvel6)``.

    The inverse of :func:`base_state_from_mujoco`."""
    H = np.asarray(H_b0, dtype=float)
    T = _vec(T_b0_b, 6, "T_b0_b")
    R = H[:3, :3]
    qpos = np.concatenate([H[:3, 3], matrix_to_quat(R)])
    qvel = np.concatenate([R @ T[3:], T[:3]])
    return qpos, qvel


def base_state_from_pinocchio(q7, v6) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio free flyer ``q = (p, quat_xyzw)``, ``v = (v_b, w_b)`` -> ``(H_b0, T_b0_b)``."""
    q7 = _vec(q7, 7, "free-flyer q")
    v6 = _vec(v6, 6, "free-flyer v")
    R = quat_to_matrix(quat_normalize(quat_xyzw_to_wxyz(q7[3:])))
    return homogeneous(R, q7[:3]), motion_from_pinocchio(v6)


def base_state_to_pinocchio(H_b0, T_b0_b) -> tuple[np.ndarray, np.ndarray]:
    """``(H_b0, T_b0_b)`` -> pinocchio free flyer ``(q7, v6)``."""
    H = np.asarray(H_b0, dtype=float)
    q = np.concatenate([H[:3, 3], quat_wxyz_to_xyzw(matrix_to_quat(H[:3, :3]))])
    return q, motion_to_pinocchio(T_b0_b)


def pinocchio_velocity_map(n_joints: int) -> np.ndarray:
    """``K`` with ``v_pin = K Tbar`` for a free-flyer model with ``n_joints`` joint velocities."""
    if n_joints < 0:
        raise ValueError(f"n_joints must be >= 0, got {n_joints}")
    K = np.eye(6 + n_joints)
    K[:6, :6] = SWAP
    return K


def mujoco_velocity_map(R_b0, n_joints: int) -> np.ndarray:
    """``K`` with ``qvel_mj = K Tbar`` for a MuJoCo free joint whose body has orientation ``R_b0``.

    ``qvel = (R v_b, w_b, qdot)`` while ``Tbar = (w_b, v_b, qdot)``.
    """
    if n_joints < 0:
        raise ValueError(f"n_joints must be >= 0, got {n_joints}")
    R = np.asarray(R_b0, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"R_b0 must have shape (3, 3), got {R.shape}")
    K = np.eye(6 + n_joints)
    K[:6, :6] = 0.0
    K[:3, 3:6] = R
    K[3:6, :3] = np.eye(3)
    return K
