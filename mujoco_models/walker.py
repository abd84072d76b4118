"""The parametric biped set up for walking: a motor and a run-time-tunable position servo on every
joint, and the readouts the walking study needs (joint wrenches, foot frames).

:func:`mujoco_models.biped.build_biped` gives each joint one mode. A walking controller needs two
things per joint at once: a position servo whose gains change with the gait phase (stiff locking on
the stance leg, softer tracking on the swing leg, off on the stance hip) and a feed-forward torque
(torso attitude through the stance hip, ankle push-off). :func:`build_walker` therefore builds the
biped with a ``torque`` motor on every joint and adds a ``servo_{joint}`` position actuator whose
``kp`` and ``kv`` are written at run time by :func:`set_servo_gains` (MuJoCo evaluates the servo
inside every integrator stage, which keeps stiff gains stable on light legs under RK4).

The walker is described once, by :class:`WalkerDesign`: the parametric biped's
:class:`reduced_model.biped.BipedParams` (the same record the reduced model's description is made
from) with a compact "hip mass" torso, plus the two parameters only the MuJoCo side has (rotor
inertia and contact profile). :func:`build_walker` takes it (or a ready description).

Readouts follow the paper's conventions (:mod:`reduced_model.conventions`): wrenches are
``(torque, force)``; a wrench "about a point in world axes" is the moment about that point.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from reduced_model.biped import BipedDescription, BipedParams
from reduced_model.spatial import hat

from .biped import build_biped
from .joints import JointDrive
from .profiles import ContactProfile, get_profile
from .sim_model import SimModel, compile_spec

__all__ = [
    "WalkerDesign",
    "build_walker",
    "WalkerActuators",
    "set_servo_gains",
    "joint_wrench_on_parent",
]


@dataclasses.dataclass(frozen=True, kw_only=True)
class WalkerDesign(BipedParams):
    """The walking biped: every physical parameter in one place. The fields are those of
    :class:`~reduced_model.biped.BipedParams` (documented there) with two different defaults, and
    two MuJoCo-side parameters.

    The torso is a compact block (``torso_size`` 0.2 x 0.25 x 0.2 m) whose centre of mass sits on
    the hip axis (``torso_com_height = 0``: a "hip mass", as in passive-dynamic walkers). A walking
    torso has to turn relative to the stance leg by the angle the leg sweeps in a step; with its
    centre of mass on the hip axis that turning moves no mass, so the locked-inertia model of
    Section IV-C is violated only through the torso's own small rotational inertia (0.2 kg m^2,
    ~1 % of the body's inertia about the contact) and the walking study isolates the swing leg
    (hypothesis 5).

    ``foot_semi_axes`` (a, b, c) give the sole's radii of curvature at its lowest point, a^2/c in
    pitch (heel-to-toe rolling) and b^2/c in roll (lateral rocking). ``armature`` (kg m^2) is the
    rotor inertia on every joint; ``profile`` the MuJoCo contact profile (``no_spin``: a sole has
    torsional friction, the reduced model then rolls without rotation about the floor normal, as
    in Section V). ``name`` defaults to ``walker_<legs %>pct_legs``.
    """

    torso_size: tuple[float, float, float] = (0.2, 0.25, 0.2)
    torso_com_height: float = 0.0
    name: str | None = None
    armature: float = 0.01
    profile: str = "no_spin"
    #: sliding friction coefficient of every geom (floor and soles), None = the profile's
    friction: float | None = None

    @property
    def model_name(self) -> str:
        if self.name is not None:
            return self.name
        return f"walker_{100 * self.leg_mass_fraction:g}pct_legs"

    @property
    def spin(self) -> str:
        """The reduced model's spin mode matching the MuJoCo contact profile."""
        return get_profile(self.profile).reduced_spin


@dataclasses.dataclass(frozen=True)
class WalkerActuators:
    """Actuator indices of a walker: ``motor[j]`` (torque, N m) and ``servo[j]`` (target angle, rad)
    for joint ``j`` in :attr:`SimModel.joints` order, and the joints' ``qpos``/``qvel`` addresses."""

    joints: tuple[str, ...]
    motor: np.ndarray
    servo: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray

    def index(self, joint: str) -> int:
        try:
            return self.joints.index(joint)
        except ValueError:
            raise ValueError(f"no joint {joint!r}; joints: {list(self.joints)}") from None


def build_walker(
    design: WalkerDesign | BipedParams | BipedDescription,
    *,
    profile: str | ContactProfile | None = None,
    armature: float | None = None,
    torque_limit: float | None = None,
    name: str | None = None,
) -> tuple[SimModel, WalkerActuators]:
    """The biped of ``design`` with a motor (``torque_{joint}``) and a position servo
    (``servo_{joint}``, gains 0 until :func:`set_servo_gains`) on every joint.

    ``design`` is a :class:`WalkerDesign` (its ``profile`` and ``armature`` are the defaults of
    the keywords), any :class:`~reduced_model.biped.BipedParams`, or a ready description (then
    ``profile`` defaults to ``no_spin`` and ``armature`` to 0.01 kg m^2).

    ``armature`` (kg m^2) is the rotor inertia added to every joint: it changes the joint block of
    Eq. (6) only, never the locked inertia (see ``docs/mujoco_models.md``), and keeps the light legs
    of the 1 % leg-mass biped integrable. ``torque_limit`` (N m) clips the motors.
    """
    if profile is None:
        profile = design.profile if isinstance(design, WalkerDesign) else "no_spin"
    if armature is None:
        armature = design.armature if isinstance(design, WalkerDesign) else 0.01
    description = design.description() if isinstance(design, BipedParams) else design
    if not armature >= 0:
        raise ValueError(f"armature must be non-negative (kg m^2), got {armature}")
    sim = build_biped(
        description,
        joints="torque",
        profile=profile,
        drive=JointDrive(armature=armature, torque_limit=torque_limit),
        name=name,
    )
    spec = sim.spec
    servos = []
    for j in sim.joints:
        act = spec.add_actuator(name=f"servo_{j}", target=j, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=0.0, kv=0.0)
        servos.append(act.name)
    model = compile_spec(spec, f"walker {sim.name!r}")
    friction = design.friction if isinstance(design, WalkerDesign) else None
    if friction is not None:
        if not friction > 0:
            raise ValueError(f"friction must be > 0, got {friction}")
        model.geom_friction[:, 0] = friction
    sim = dataclasses.replace(
        sim,
        model=model,
        actuators=tuple(sim.actuators) + tuple(servos),
        ctrl0=np.concatenate(
            [np.zeros(len(sim.joints)), [sim.configuration[j] for j in sim.joints]]
        ),
    )

    def act_id(n):
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n)

    acts = WalkerActuators(
        joints=tuple(sim.joints),
        motor=np.array([act_id(f"torque_{j}") for j in sim.joints]),
        servo=np.array([act_id(f"servo_{j}") for j in sim.joints]),
        qpos=np.array([model.jnt_qposadr[sim.joint_id(j)] for j in sim.joints]),
        qvel=np.array([model.jnt_dofadr[sim.joint_id(j)] for j in sim.joints]),
    )
    return sim, acts


def set_servo_gains(model: mujoco.MjModel, servo_ids, kp, kv) -> None:
    """Write position-servo gains ``kp`` (N m/rad) and ``kv`` (N m s/rad) into ``model`` (one value
    or one per servo): force ``= kp (ctrl - q) - kv qdot``."""
    ids = np.asarray(servo_ids, dtype=int)
    kp = np.broadcast_to(np.asarray(kp, dtype=float), ids.shape)
    kv = np.broadcast_to(np.asarray(kv, dtype=float), ids.shape)
    if np.any(kp < 0) or np.any(kv < 0):
        raise ValueError(f"servo gains must be non-negative, got kp={kp}, kv={kv}")
    model.actuator_gainprm[ids, 0] = kp
    model.actuator_biasprm[ids, 1] = -kp
    model.actuator_biasprm[ids, 2] = -kv


def joint_wrench_on_parent(
    sim: SimModel, data: mujoco.MjData, body: str, point_world
) -> np.ndarray:
    """The wrench ``(torque, force)`` that ``body`` (with its subtree) exerts on its parent through
    their joint, in world axes, the torque taken about ``point_world``.

    From MuJoCo's ``cfrc_int`` (after :func:`mujoco.mj_rnePostConstraint`, which this calls): the
    wrench of the parent on the body, about ``subtree_com`` of the tree's root, world axes,
    including the body's weight. Checked in ``tests/test_walking.py`` against a static balance.
    """
    m = sim.model
    b = sim.body_id(body)
    mujoco.mj_rnePostConstraint(m, data)
    w = data.cfrc_int[b]
    o = data.subtree_com[m.body_rootid[b]]
    f = -np.asarray(w[3:], dtype=float)
    tau_o = -np.asarray(w[:3], dtype=float)
    return np.concatenate([tau_o + hat(o - np.asarray(point_world, dtype=float)) @ f, f])
