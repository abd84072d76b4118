"""Ellipsoidal soles of the real humanoids: :class:`RobotSole` (an ellipsoid in a robot's foot
frame of :mod:`reduced_model.robots`) and the table :data:`ROBOT_SOLES`, the one description of
each robot's sole that both simulators are built from. Re-exported from :mod:`reduced_model.biped`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .foot import EllipsoidFoot

__all__ = ["RobotSole", "ROBOT_SOLES", "robot_soles"]


@dataclass(frozen=True)
class RobotSole:
    """An ellipsoidal sole attached to a robot's foot frame.

    ``center`` is the ellipsoid centre in the foot frame (the frame named in
    :mod:`reduced_model.robots`), ``semi_axes`` its semi-axes along the foot frame's axes (m).
    ``source`` says where the numbers come from.
    """

    semi_axes: tuple[float, float, float]
    center: tuple[float, float, float]
    source: str

    def foot(self, name: str) -> EllipsoidFoot:
        return EllipsoidFoot(
            np.asarray(self.semi_axes, dtype=float), np.asarray(self.center, dtype=float), name=name
        )


def _sole_frame(semi_axes, source):
    """A sole frame on the bottom of the foot: the ellipsoid's lowest point is the frame origin."""
    return RobotSole(tuple(semi_axes), (0.0, 0.0, float(semi_axes[2])), source)


#: Soles for the robots whose foot frame and sole are known. The same sole on both feet.
ROBOT_SOLES: dict[str, RobotSole] = {
    "talos": _sole_frame(
        (0.11, 0.07, 0.03), "sole frame *_sole_link on the sole; TALOS foot ~0.22 x 0.14 m"
    ),
    "g1": RobotSole(
        (0.10, 0.04, 0.02),
        (0.035, 0.0, -0.015),
        "ankle frame *_ankle_roll_link; the URDF's four contact spheres span x -0.055..0.125 m, "
        "|y| <= 0.035 m, bottom at z = -0.035 m",
    ),
    "icub": _sole_frame((0.065, 0.03, 0.015), "sole frame [lr]_sole; iCub foot ~0.13 x 0.06 m"),
    "romeo": _sole_frame((0.11, 0.05, 0.025), "sole frame [lr]_sole; Romeo foot ~0.22 x 0.1 m"),
}


def robot_soles(name: str) -> RobotSole:
    """The sole placed on both feet of robot ``name``; a clear error for robots without one."""
    try:
        return ROBOT_SOLES[name]
    except KeyError:
        raise ValueError(
            f"no ellipsoidal sole is defined for robot {name!r}; "
            f"robots with soles: {sorted(ROBOT_SOLES)}"
        ) from None
