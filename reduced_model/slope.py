"""An inclined floor, as a rotated gravity.

The rolling model is written in the floor's frame: the floor is the plane ``z = 0`` with normal
``e_z`` (Eq. 32-34). A floor inclined by ``angle`` with its downhill direction at ``direction``
(measured in the floor plane from the floor's ``x`` axis) is, in that frame, the same level floor
under a gravity turned by ``angle`` towards the downhill direction:

    g_0 = g (sin(angle) cos(direction), sin(angle) sin(direction), -cos(angle)).

Everything else (the contact geometry, Theorem 1, the impacts of Eq. 27) is unchanged, so a slope
is the gravity vector ``g_0`` given to the model instead of the magnitude ``g``: gravity's wrench
on the body is ``(c x f_b, f_b)`` with ``f_b = m R^T g_0`` and its potential energy
``-m g_0 . c_0``. MuJoCo gets the same ``g_0`` as ``MjModel.opt.gravity``, its floor staying the
plane ``z = 0`` of its world.
"""

from __future__ import annotations

import numpy as np

__all__ = ["gravity_vector", "as_gravity_vector", "is_level"]


def gravity_vector(g: float, angle_deg: float = 0.0, direction_deg: float = 0.0) -> np.ndarray:
    """Gravity ``g_0`` (m/s^2) in the floor frame of a floor inclined by ``angle_deg`` whose
    downhill direction is ``direction_deg`` from the floor's x axis.

    Raises:
        ValueError: for a non-finite or negative ``g``, or an angle outside ``[0, 90)`` degrees.
    """
    for name, v in (("g", g), ("angle_deg", angle_deg), ("direction_deg", direction_deg)):
        if not np.isfinite(v):
            raise ValueError(f"slope {name} must be finite, got {v}")
    if g < 0:
        raise ValueError(f"gravity must be >= 0 m/s^2, got {g}")
    if not 0.0 <= angle_deg < 90.0:
        raise ValueError(f"slope angle must be in [0, 90) degrees, got {angle_deg}")
    a, d = np.radians(angle_deg), np.radians(direction_deg)
    return g * np.array([np.sin(a) * np.cos(d), np.sin(a) * np.sin(d), -np.cos(a)])


def as_gravity_vector(g) -> np.ndarray:
    """``g`` as a gravity vector in the floor frame: a number is ``(0, 0, -g)``, a 3-vector is
    returned as is (checked finite)."""
    a = np.asarray(g, dtype=float)
    if a.shape == ():
        return np.array([0.0, 0.0, -float(a)])
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"gravity must be a number or a finite 3-vector (m/s^2), got {g!r}")
    return a


def is_level(g) -> bool:
    """Whether ``g`` is a plain magnitude (a level floor, the paper's case)."""
    return np.ndim(g) == 0
