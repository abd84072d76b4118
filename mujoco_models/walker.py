"""The parametric biped set up for walking: a motor and a run-time-tunable position servo on every
joint, and the readouts the walking study needs (joint wrenches, foot frames).

:func:`mujoco_models.biped.build_biped` gives each joint one mode. A walking controller needs two
things per joint at once: a position servo whose gains change with the gait phase (stiff locking on
the stance leg, softer tracking on the swing leg, off on the stance hip) and a feed-forward torque
(torso attitude through the stance hip, ankle push-off). :func:`build_walker` therefore builds the
biped with a ``torque`` motor on every joint and adds a ``servo_{joint}`` position actuator whose
``kp`` and ``kv`` are written at run time by :func:`set_servo_gains` (MuJoCo evaluates the servo
inside every integrator stage, which keeps stiff gains stable on light legs under RK4).

Readouts follow the paper's conventions (:mod:`reduced_model.conventions`): wrenches are
``(torque, force)``; a wrench "about a point in world axes" is the moment about that point.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from reduced_model.biped import BipedDescription
from reduced_model.spatial import hat

from .biped import build_biped
from .joints import JointDrive
from .profiles import ContactProfile
from .sim_model import SimModel, compile_spec

__all__ = ["build_walker", "WalkerActuators", "set_servo_gains", "joint_wrench_on_parent"]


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
    description: BipedDescription,
    *,
    profile: str | ContactProfile = "no_spin",
    armature: float = 0.01,
    torque_limit: float | None = None,
    name: str | None = None,
) -> tuple[SimModel, WalkerActuators]:
    """The biped of ``description`` with a motor (``torque_{joint}``) and a position servo
    (``servo_{joint}``, gains 0 until :func:`set_servo_gains`) on every joint.

    ``armature`` (kg m^2) is the rotor inertia added to every joint: it changes the joint block of
    Eq. (6) only, never the locked inertia (see ``docs/mujoco_models.md``), and keeps the light legs
    of the 1 % leg-mass biped integrable. ``torque_limit`` (N m) clips the motors.
    """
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
