"""Descriptions both simulators are built from: a parametric 3D biped, and the ellipsoidal soles
attached to the real humanoids.

Parametric biped
    :class:`BipedDescription` is a pelvis/torso segment and two legs, each with a 3-DOF hip
    (yaw, roll, pitch), a knee (pitch) and a 2-DOF ankle (pitch, roll) carrying an ellipsoidal foot.
    Every segment is a :class:`~reduced_model.body.RigidBody` described in its own frame; the right
    leg is the mirror image of the left one in the pelvis's x-z plane. Its forward kinematics
    (:meth:`BipedDescription.segment_poses`) and its locked inertia by Eq. (2)
    (:meth:`BipedDescription.locked_inertia`) are plain numpy; :meth:`BipedDescription.locked_body`
    returns the single :class:`~reduced_model.body.RigidBody` that the reduced model uses for the
    locked biped. ``mujoco_models.biped`` builds the MuJoCo model from the same object.

Frames (all right-handed, ``x`` forward, ``y`` left, ``z`` up at the neutral posture)
    ``pelvis``: midway between the two hip joint centres. ``{side}_thigh``: at the hip joint centre,
    ``(0, +-hip_width/2, 0)`` in the pelvis frame. ``{side}_shank``: at the knee,
    ``(0, 0, -thigh_length)`` in the thigh frame. ``{side}_foot``: at the ankle,
    ``(0, 0, -shank_length)`` in the shank frame. A segment's joints sit at its frame origin and act
    in order: ``H_parent_segment(q) = Trans(offset) Rot(a_1, q_1) ... Rot(a_k, q_k)`` with each axis
    ``a_i`` in the frame left by the previous joints (the way MuJoCo composes several joints of one
    body). Both legs use the same axes (hip yaw ``z``, roll ``x``, pitch ``y``; knee and ankle pitch
    ``y``; ankle roll ``x``), so a mirror-symmetric posture has equal pitch angles and opposite roll
    and yaw angles on the two sides.

Robot soles
    The ellipsoidal soles of the real humanoids (:class:`RobotSole`, :data:`ROBOT_SOLES`,
    :func:`robot_soles`) are in :mod:`reduced_model.soles`, re-exported here.

This module is numpy/scipy only; it never imports MuJoCo. It is longer than most because it is one
thing: the parametric biped, its description, kinematics and locked inertia together with the
parameter record (:class:`BipedParams`) that builds it.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from .body import RigidBody
from .foot import EllipsoidFoot
from .inertia import locked_inertia
from .soles import ROBOT_SOLES, RobotSole, robot_soles
from .spatial import homogeneous, inverse_pose, so3_exp

__all__ = [
    "SIDES",
    "other_side",
    "JointSpec",
    "SegmentSpec",
    "BipedDescription",
    "BipedParams",
    "parametric_biped",
    "uniform_cylinder_inertia",
    "uniform_box_inertia",
    "uniform_ellipsoid_inertia",
    "ellipsoids_overlap",
    "RobotSole",
    "ROBOT_SOLES",
    "robot_soles",
]

SIDES = ("left", "right")


def other_side(side: str) -> str:
    """The other foot: ``"left"`` for ``"right"`` and the other way round."""
    return "left" if side == "right" else "right"


#: ``diag(1, -1, 1)``: the reflection in the pelvis's x-z plane that maps the left leg to the right.
_MIRROR = np.diag([1.0, -1.0, 1.0])

_AXES = {
    "x": np.array([1.0, 0.0, 0.0]),
    "y": np.array([0.0, 1.0, 0.0]),
    "z": np.array([0.0, 0.0, 1.0]),
}

#: Joints of one leg, in kinematic order: (suffix, segment it moves, axis in that segment's frame).
_LEG_JOINTS = (
    ("hip_yaw", "thigh", "z"),
    ("hip_roll", "thigh", "x"),
    ("hip_pitch", "thigh", "y"),
    ("knee", "shank", "y"),
    ("ankle_pitch", "foot", "y"),
    ("ankle_roll", "foot", "x"),
)


@dataclass(frozen=True)
class JointSpec:
    """A hinge at its segment's frame origin: ``name`` and unit ``axis`` in the segment frame."""

    name: str
    axis: tuple[float, float, float]


@dataclass(frozen=True, eq=False)
class SegmentSpec:
    """One rigid segment of the biped: its parent, the offset of its frame origin in the parent
    frame at the neutral posture, its joints (in order) and its mass properties and feet in its own
    frame."""

    name: str
    parent: str | None
    offset: np.ndarray
    joints: tuple[JointSpec, ...]
    body: RigidBody


def _mirror_body(body: RigidBody) -> RigidBody:
    """The mirror image of a segment in its x-z plane: ``c -> S c``, ``J -> S J S``, feet too."""
    feet = {}
    for name, f in body.feet.items():
        if not isinstance(f, EllipsoidFoot):
            raise ValueError(
                f"only ellipsoid feet can be mirrored, foot {name!r} is {type(f).__name__}"
            )
        feet[name] = EllipsoidFoot(
            f.semi_axes, _MIRROR @ f.center, _MIRROR @ f.R_fb @ _MIRROR, f.max_tilt_deg, f.name
        )
    return RigidBody(body.mass, _MIRROR @ body.com, _MIRROR @ body.J_com @ _MIRROR, feet, body.name)


def _rot(axis, angle: float) -> np.ndarray:
    return so3_exp(np.asarray(axis, dtype=float) * angle)


def ellipsoids_overlap(a: EllipsoidFoot, b: EllipsoidFoot, *, tol: float = 1e-9) -> bool:
    """True when two ellipsoids (described in the same frame) share interior points.

    ``max(f_a(x), f_b(x))`` of the implicit functions is convex, so its minimum is found reliably by
    a local solver; the ellipsoids overlap when it is below ``-tol``.
    """

    def worst(x):
        return max(float(a.implicit(x)), float(b.implicit(x)))

    # min t  s.t.  f_a(x) <= t, f_b(x) <= t, started from the midpoint of the centres.
    x0 = np.concatenate([0.5 * (a.center + b.center), [worst(0.5 * (a.center + b.center))]])
    cons = (
        {"type": "ineq", "fun": lambda z: z[3] - float(a.implicit(z[:3]))},
        {"type": "ineq", "fun": lambda z: z[3] - float(b.implicit(z[:3]))},
    )
    res = minimize(
        lambda z: z[3],
        x0,
        constraints=cons,
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 200},
    )
    return bool(worst(res.x[:3]) < -tol)


@dataclass(frozen=True, eq=False)
class BipedDescription:
    """A parametric 3D biped: pelvis/torso plus two mirrored legs (see the module docstring).

    ``pelvis``, ``thigh``, ``shank`` and ``foot`` are the mass properties of the segments in their
    own frames (the left leg's; the right leg is mirrored). ``foot.feet`` must hold exactly one
    :class:`~reduced_model.foot.EllipsoidFoot`, the sole, in the foot segment frame (at the ankle).
    Lengths in metres, masses in kg, inertias in kg m^2.
    """

    pelvis: RigidBody
    thigh: RigidBody
    shank: RigidBody
    foot: RigidBody
    hip_width: float
    thigh_length: float
    shank_length: float
    name: str = "biped"

    def __post_init__(self):
        for field_name in ("hip_width", "thigh_length", "shank_length"):
            v = getattr(self, field_name)
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"biped {field_name} must be a positive length in metres, got {v}")
        for field_name in ("pelvis", "thigh", "shank", "foot"):
            if not isinstance(getattr(self, field_name), RigidBody):
                raise ValueError(
                    f"biped {field_name} must be a RigidBody, got {type(getattr(self, field_name))}"
                )
        if len(self.foot.feet) != 1 or not isinstance(
            next(iter(self.foot.feet.values())), EllipsoidFoot
        ):
            raise ValueError(
                f"the biped's foot segment must carry exactly one EllipsoidFoot (its sole), got "
                f"{ {k: type(v).__name__ for k, v in self.foot.feet.items()} }"
            )
        feet = self.locked_body().feet
        if ellipsoids_overlap(feet["left"], feet["right"]):
            raise ValueError(
                f"the feet of biped {self.name!r} overlap at the neutral posture: hip width "
                f"{self.hip_width} m is too small for foot semi-axes "
                f"{self.sole.semi_axes.tolist()} m centred at {self.sole.center.tolist()} m"
            )

    # ------------------------------------------------------------------------------------------
    # structure
    # ------------------------------------------------------------------------------------------

    @property
    def sole(self) -> EllipsoidFoot:
        """The left foot's ellipsoid in the left foot segment frame."""
        return next(iter(self.foot.feet.values()))

    @property
    def leg_length(self) -> float:
        """Hip joint centre to the sole's lowest point at the neutral posture (m)."""
        lowest = self.sole.center[2] - self.sole.semi_axes[2]
        return self.thigh_length + self.shank_length - lowest

    @property
    def total_mass(self) -> float:
        return self.pelvis.mass + 2.0 * (self.thigh.mass + self.shank.mass + self.foot.mass)

    @property
    def leg_mass_fraction(self) -> float:
        """Share of the total mass carried by both legs (thighs, shanks, feet)."""
        return 2.0 * (self.thigh.mass + self.shank.mass + self.foot.mass) / self.total_mass

    def with_leg_mass_fraction(self, fraction: float) -> BipedDescription:
        """The same biped with the legs carrying ``fraction`` of the unchanged total mass.

        Each segment's mass and rotational inertia are scaled by one factor (shape kept), so the
        leg segments keep their mass ratios and centres of mass.
        """
        if not 0.0 < fraction < 1.0:
            raise ValueError(f"leg mass fraction must lie strictly between 0 and 1, got {fraction}")
        k_leg = fraction / self.leg_mass_fraction
        k_pel = (1.0 - fraction) / (1.0 - self.leg_mass_fraction)

        def scaled(b: RigidBody, k: float) -> RigidBody:
            return RigidBody(b.mass * k, b.com, b.J_com * k, b.feet, b.name)

        return dataclasses.replace(
            self,
            pelvis=scaled(self.pelvis, k_pel),
            thigh=scaled(self.thigh, k_leg),
            shank=scaled(self.shank, k_leg),
            foot=scaled(self.foot, k_leg),
        )

    @property
    def joint_names(self) -> tuple[str, ...]:
        """All joints in kinematic order: left leg then right leg, hip yaw/roll/pitch, knee, ankle
        pitch/roll."""
        return tuple(f"{side}_{j}" for side in SIDES for j, _, _ in _LEG_JOINTS)

    @property
    def segment_names(self) -> tuple[str, ...]:
        return ("pelvis",) + tuple(
            f"{s}_{seg}" for s in SIDES for seg in ("thigh", "shank", "foot")
        )

    @property
    def foot_segments(self) -> dict[str, str]:
        """Foot name (``left``, ``right``) -> the segment carrying it."""
        return {side: f"{side}_foot" for side in SIDES}

    def segments(self) -> tuple[SegmentSpec, ...]:
        """Every segment: parent, neutral offset, joints, mass properties; parents first (built
        once per description: the description and its segments are immutable, the offsets
        read-only)."""
        return self._segments

    @functools.cached_property
    def _segments(self) -> tuple[SegmentSpec, ...]:
        segs = [
            SegmentSpec("pelvis", None, np.zeros(3), (), self._named(self.pelvis, "pelvis", None))
        ]
        for side in SIDES:
            sgn = 1.0 if side == "left" else -1.0
            parents = {"thigh": "pelvis", "shank": f"{side}_thigh", "foot": f"{side}_shank"}
            offsets = {
                "thigh": np.array([0.0, sgn * 0.5 * self.hip_width, 0.0]),
                "shank": np.array([0.0, 0.0, -self.thigh_length]),
                "foot": np.array([0.0, 0.0, -self.shank_length]),
            }
            for seg in ("thigh", "shank", "foot"):
                joints = tuple(
                    JointSpec(f"{side}_{j}", tuple(_AXES[ax]))
                    for j, s, ax in _LEG_JOINTS
                    if s == seg
                )
                body = getattr(self, seg)
                if side == "right":
                    body = _mirror_body(body)
                segs.append(
                    SegmentSpec(
                        f"{side}_{seg}",
                        parents[seg],
                        offsets[seg],
                        joints,
                        self._named(body, f"{side}_{seg}", side if seg == "foot" else None),
                    )
                )
        for sg in segs:
            sg.offset.setflags(write=False)
        return tuple(segs)

    @staticmethod
    def _named(body: RigidBody, name: str, foot_name: str | None) -> RigidBody:
        feet = {}
        if foot_name is not None:
            (f,) = body.feet.values()
            feet = {
                foot_name: EllipsoidFoot(f.semi_axes, f.center, f.R_fb, f.max_tilt_deg, foot_name)
            }
        return RigidBody(body.mass, body.com, body.J_com, feet, name)

    # ------------------------------------------------------------------------------------------
    # kinematics and locked inertia
    # ------------------------------------------------------------------------------------------

    def joint_vector(
        self, q: Mapping[str, float] | Sequence[float] | np.ndarray | None
    ) -> np.ndarray:
        """Joint angles (rad) in :attr:`joint_names` order from a mapping (missing joints are 0), a
        sequence of that length, or ``None`` (the neutral posture)."""
        names = self.joint_names
        if q is None:
            return np.zeros(len(names))
        if isinstance(q, Mapping):
            unknown = sorted(set(q) - set(names))
            if unknown:
                raise ValueError(
                    f"unknown joint(s) {unknown} for biped {self.name!r}; "
                    f"valid joints: {list(names)}"
                )
            out = np.array([float(q.get(n, 0.0)) for n in names])
        else:
            out = np.asarray(q, dtype=float)
            if out.shape != (len(names),):
                raise ValueError(
                    f"joint configuration must have {len(names)} angles in the order "
                    f"{list(names)}, "
                    f"got shape {out.shape}"
                )
        if not np.all(np.isfinite(out)):
            raise ValueError(f"joint configuration has non-finite angles: {out.tolist()}")
        return out

    def segment_poses(self, q=None) -> dict[str, np.ndarray]:
        """Forward kinematics: pose ``H_seg_pelvis`` of every segment frame in the pelvis frame."""
        qv = dict(zip(self.joint_names, self.joint_vector(q), strict=True))
        poses: dict[str, np.ndarray] = {}
        for seg in self.segments():
            if seg.parent is None:
                poses[seg.name] = np.eye(4)
                continue
            R = np.eye(3)
            for j in seg.joints:
                R = R @ _rot(j.axis, qv[j.name])
            poses[seg.name] = poses[seg.parent] @ homogeneous(R, seg.offset)
        return poses

    def _frame_pose(self, frame: str, poses: dict[str, np.ndarray]) -> np.ndarray:
        try:
            return poses[frame]
        except KeyError:
            raise ValueError(
                f"unknown frame {frame!r} for biped {self.name!r}; "
                f"valid frames: {list(self.segment_names)}"
            ) from None

    def locked_inertia(self, q=None, frame: str = "pelvis") -> np.ndarray:
        """Eq. (2): ``I_tot^j = sum_i Ad(H_ji)^T I_i^i Ad(H_ji)`` in segment frame ``j = frame`` at
        joint configuration ``q``, in the paper's (angular, linear) order."""
        poses = self.segment_poses(q)
        H_j_pelvis = self._frame_pose(frame, poses)
        segs = self.segments()
        inertias = [s.body.inertia for s in segs]
        # H_ji, the pose of frame j in segment i, is H_i_pelvis^-1 H_j_pelvis.
        H_ji = [inverse_pose(poses[s.name]) @ H_j_pelvis for s in segs]
        return locked_inertia(inertias, H_ji)

    def locked_body(self, q=None, frame: str = "pelvis") -> RigidBody:
        """The locked biped as one :class:`~reduced_model.body.RigidBody` in segment frame
        ``frame``, with both feet (``left``, ``right``) described in that frame: what the reduced
        model uses for a biped with all joints locked at ``q`` (Section II-A, Section IV-C)."""
        poses = self.segment_poses(q)
        H_j_pelvis = self._frame_pose(frame, poses)
        H_pelvis_j = inverse_pose(H_j_pelvis)
        feet = {}
        for seg in self.segments():
            for name, f in seg.body.feet.items():
                feet[name] = f.transformed(H_pelvis_j @ poses[seg.name])
        I = self.locked_inertia(q, frame)
        return RigidBody.from_spatial_inertia(I, feet, f"{self.name}_locked")

    def lowest_point_height(self, q=None) -> float:
        """Height of the lowest foot point below the pelvis origin when the pelvis is level (m)."""
        body = self.locked_body(q)
        return float(min(f.lowest_height(np.eye(4)) for f in body.feet.values()))


def uniform_cylinder_inertia(mass: float, radius: float, length: float) -> np.ndarray:
    """Rotational inertia about the centre of a uniform solid cylinder along ``z``."""
    jt = mass * (3.0 * radius**2 + length**2) / 12.0
    return np.diag([jt, jt, 0.5 * mass * radius**2])


def uniform_box_inertia(mass: float, size) -> np.ndarray:
    """Rotational inertia about the centre of a uniform solid box of edge lengths ``size``."""
    x, y, z = np.asarray(size, dtype=float)
    return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])


def uniform_ellipsoid_inertia(mass: float, semi_axes) -> np.ndarray:
    """Rotational inertia about the centre of a uniform solid ellipsoid."""
    a, b, c = np.asarray(semi_axes, dtype=float)
    return mass / 5.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])


@dataclass(frozen=True, kw_only=True)
class BipedParams:
    """Every physical parameter of the parametric biped, in one frozen record: the reduced model's
    description (:meth:`description`, :func:`parametric_biped`) and the MuJoCo builders
    (``mujoco_models.walkers.biped.build_walker``) are both made from it. Lengths in m, masses in kg.

    ``leg_mass_fraction`` of ``total_mass`` is in the two legs, split between thigh, shank and foot
    by ``leg_segment_shares``; the rest is the pelvis/torso, a uniform box of ``torso_size``
    (depth, width, height) whose centre is ``torso_com_height`` above the hip line. Thigh and shank
    are uniform cylinders; the foot segment is a uniform ellipsoid of the sole's semi-axes. The sole
    is the ellipsoid ``foot_semi_axes`` whose lowest point is ``ankle_height`` below the ankle and
    ``foot_forward`` in front of it, so the leg length (hip to sole) is
    ``thigh_length + shank_length + ankle_height`` (0.8 m by default).

    The sole's radii of curvature at its lowest point are ``a^2/c`` in pitch and ``b^2/c`` in roll
    (0.48 m and 0.083 m by default): curved enough in roll for the walking study's lateral rocking.
    The values are checked when the description is made (:meth:`description` raises
    ``ValueError``).
    """

    total_mass: float = 40.0
    leg_mass_fraction: float = 0.3
    leg_segment_shares: tuple[float, float, float] = (0.6, 0.3, 0.1)
    thigh_length: float = 0.375
    shank_length: float = 0.375
    hip_width: float = 0.2
    foot_semi_axes: tuple[float, float, float] = (0.12, 0.05, 0.03)
    ankle_height: float = 0.05
    foot_forward: float = 0.04
    thigh_radius: float = 0.06
    shank_radius: float = 0.045
    torso_size: tuple[float, float, float] = (0.2, 0.3, 0.5)
    torso_com_height: float = 0.25
    name: str = "biped"

    @property
    def model_name(self) -> str:
        """The name given to the description (and to the MuJoCo model built from it)."""
        return self.name

    def replace(self, **changes) -> BipedParams:
        """A copy with ``changes``; an unknown parameter name raises ``ValueError`` listing the
        valid ones."""
        names = [f.name for f in dataclasses.fields(self)]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            raise ValueError(f"unknown biped parameter(s) {unknown}; valid: {names}")
        return dataclasses.replace(self, **changes)

    def with_leg_mass_fraction(self, fraction: float) -> BipedParams:
        if not 0.0 < fraction < 1.0:
            raise ValueError(f"leg mass fraction must lie strictly between 0 and 1, got {fraction}")
        return dataclasses.replace(self, leg_mass_fraction=float(fraction))

    def description(self) -> BipedDescription:
        """The :class:`BipedDescription` of these parameters (class docstring)."""
        return _describe(self)


def parametric_biped(params: BipedParams | None = None, /, **changes) -> BipedDescription:
    """A human-like default biped built from uniform solids: the description of ``params``
    (default :class:`BipedParams`, which documents every parameter) with ``changes`` applied, e.g.
    ``parametric_biped(leg_mass_fraction=0.1)``. An unknown parameter name raises ``TypeError``
    (as a keyword function would)."""
    p = params if params is not None else BipedParams()
    if changes:
        names = {f.name for f in dataclasses.fields(p)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise TypeError(f"parametric_biped() got unexpected keyword argument(s) {unknown}")
        p = dataclasses.replace(p, **changes)
    return p.description()


def _describe(p: BipedParams) -> BipedDescription:
    total_mass, leg_mass_fraction = p.total_mass, p.leg_mass_fraction
    leg_segment_shares, foot_semi_axes = p.leg_segment_shares, p.foot_semi_axes
    thigh_length, shank_length, hip_width = p.thigh_length, p.shank_length, p.hip_width
    ankle_height, foot_forward = p.ankle_height, p.foot_forward
    thigh_radius, shank_radius = p.thigh_radius, p.shank_radius
    torso_size, torso_com_height, name = p.torso_size, p.torso_com_height, p.model_name
    if not 0.0 < leg_mass_fraction < 1.0:
        raise ValueError(
            f"leg_mass_fraction must lie strictly between 0 and 1, got {leg_mass_fraction}"
        )
    shares = np.asarray(leg_segment_shares, dtype=float)
    if shares.shape != (3,) or np.any(shares <= 0):
        raise ValueError(
            "leg_segment_shares must be 3 positive numbers (thigh, shank, foot), "
            f"got {leg_segment_shares}"
        )
    if not total_mass > 0:
        raise ValueError(f"total_mass must be positive (kg), got {total_mass}")
    shares = shares / shares.sum()
    axes = np.asarray(foot_semi_axes, dtype=float)
    if axes.shape != (3,) or np.any(~np.isfinite(axes)) or np.any(axes <= 0):
        raise ValueError(
            "foot semi-axes must be 3 positive lengths in metres, "
            f"got {np.asarray(foot_semi_axes).tolist()}"
        )
    if ankle_height < axes[2]:
        raise ValueError(
            f"ankle_height {ankle_height} m must be at least the sole's vertical semi-axis "
            f"{axes[2]} m "
            "(the ankle would be inside the foot ellipsoid's lower half)"
        )
    m_leg = 0.5 * leg_mass_fraction * total_mass
    m_th, m_sh, m_ft = m_leg * shares
    m_pel = (1.0 - leg_mass_fraction) * total_mass
    sole = EllipsoidFoot(axes, np.array([foot_forward, 0.0, -ankle_height + axes[2]]), name="sole")
    pelvis = RigidBody(
        m_pel,
        np.array([0.0, 0.0, torso_com_height]),
        uniform_box_inertia(m_pel, torso_size),
        name="pelvis",
    )
    thigh = RigidBody(
        m_th,
        np.array([0.0, 0.0, -0.5 * thigh_length]),
        uniform_cylinder_inertia(m_th, thigh_radius, thigh_length),
        name="thigh",
    )
    shank = RigidBody(
        m_sh,
        np.array([0.0, 0.0, -0.5 * shank_length]),
        uniform_cylinder_inertia(m_sh, shank_radius, shank_length),
        name="shank",
    )
    foot = RigidBody(
        m_ft, sole.center.copy(), uniform_ellipsoid_inertia(m_ft, axes), {"sole": sole}, name="foot"
    )
    return BipedDescription(pelvis, thigh, shank, foot, hip_width, thigh_length, shank_length, name)
