"""What the strike states of a walk say about its completed steps, for the models that read
earlier steps (the baselines of :mod:`reduced_model.models.baselines`) and the templates' causal
step times (:mod:`reduced_model.models.templates`).

Step ``j`` is observed once strike ``j + 1`` is known: its duration ``t_{j+1} - t_j``, its
landing point (the contact at strike ``j + 1``), the CoM and its velocity just before strike
``j + 1`` and the horizontal angular momentum about the stance contact then,
``L_p = L_O - p x m v`` (Eq. (A1) of :mod:`reduced_model.templates.alip` moved from the world
origin to ``p``, the paper's (angular, linear) order of ``P_world``).

The step's frame (:func:`step_frame`): origin at the stance contact at strike ``j`` (xy), x along
the stance foot's yaw there, both known at strike ``j``.
"""

from __future__ import annotations

import math

import numpy as np

from ..dynamics.stop import strike_reason
from ..walking.inputs import StrikeState, WalkInputs

__all__ = [
    "has_point_state",
    "step_frame",
    "to_local",
    "to_world",
    "observed_step",
    "previous_durations",
    "VECTOR_QUANTITIES",
]

#: quantity -> (dimension, mirrored components for the other foot's steps, is a point)
VECTOR_QUANTITIES = {
    "landing_xy_m": (2, (1,), True),
    "com_next_m": (3, (1,), True),
    "vcom_next_m_s": (3, (1,), False),
    "L_stance_next_xy": (2, (0,), False),  # L_x flips sign under y -> -y; L_y does not
}


def has_point_state(s: StrikeState) -> bool:
    """Whether the strike recorded the CoM, the contact point and the mass."""
    return s.com_m is not None and s.contact_m is not None and s.mass_kg is not None


def step_frame(s: StrikeState) -> tuple[np.ndarray, float]:
    """The frame of the step starting at ``s``: origin (xy, m) and yaw ``psi`` (rad)."""
    R = np.asarray(s.H_w_foot)[:3, :3]
    return np.asarray(s.contact_m, float)[:2], math.atan2(R[1, 0], R[0, 0])


def _rot(psi: float) -> np.ndarray:
    c, sn = math.cos(psi), math.sin(psi)
    return np.array([[c, -sn], [sn, c]])


def to_local(frame, key: str, v) -> np.ndarray:
    """A world quantity ``key`` (:data:`VECTOR_QUANTITIES`) in the step frame ``frame``."""
    origin, psi = frame
    v = np.array(v, float, copy=True)
    xy = v[:2] - origin if VECTOR_QUANTITIES[key][2] else v[:2]
    v[:2] = xy @ _rot(psi)
    return v


def to_world(frame, key: str, v) -> np.ndarray:
    """The inverse of :func:`to_local`."""
    origin, psi = frame
    v = np.array(v, float, copy=True)
    v[:2] = _rot(psi) @ v[:2]
    if VECTOR_QUANTITIES[key][2]:
        v[:2] += origin
    return v


def turned(v, frm, to) -> np.ndarray:
    """A free vector ``v`` (world; its xy turned, z kept) carried from step frame ``frm`` to
    step frame ``to``: the same components in ``to`` as it has in ``frm``. Origins play no part."""
    v = np.array(v, float, copy=True)
    v[:2] = _rot(to[1] - frm[1]) @ v[:2]
    return v


def other_foot(stance: str) -> str:
    """The swing foot of a step on ``stance``: ``"left"`` or ``"right"``."""
    return "left" if stance == "right" else "right"


def struck_status(stance: str) -> str:
    """The status of a prediction of a step on ``stance`` that ends at the other foot's
    strike."""
    return strike_reason(other_foot(stance))


def observed_step(inputs: WalkInputs, j: int) -> dict | None:
    """Step ``j`` as observed from strikes ``j`` and ``j + 1`` (world; ``step_time_s``,
    ``heading_rad`` and the :data:`VECTOR_QUANTITIES`), ``None`` if either strike is missing or
    lacks the point state (:func:`has_point_state`)."""
    a, b = inputs.strikes.get(j), inputs.strikes.get(j + 1)
    if a is None or b is None or not (has_point_state(a) and has_point_state(b)):
        return None
    P = np.asarray(b.P_world, float)
    p = np.asarray(a.contact_m, float)
    d = np.asarray(b.com_m) - np.asarray(a.com_m)
    return {
        "step_time_s": b.t_strike - a.t_strike,
        "landing_xy_m": np.asarray(b.contact_m, float)[:2],
        "com_next_m": np.asarray(b.com_m, float),
        "vcom_next_m_s": P[3:] / b.mass_kg,
        "L_stance_next_xy": (P[:3] - np.cross(p, P[3:]))[:2],
        "heading_rad": math.atan2(float(d[1]), float(d[0])),
    }


def previous_durations(inputs: WalkInputs, k: int) -> list[float]:
    """The durations (s) of the steps completed by strike ``k`` (steps ``j < k`` whose strikes
    ``j`` and ``j + 1`` are both recorded), oldest first."""
    st = inputs.strikes
    return [st[j + 1].t_strike - st[j].t_strike for j in sorted(st) if j < k and j + 1 in st]
