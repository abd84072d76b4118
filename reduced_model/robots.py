"""Real humanoids and bipeds from example-robot-data 6.x, loaded with pinocchio as free-floating
models.

example-robot-data 6 ships data only (no Python loader): the robots live under
``site-packages/cmeel.prefix/share/example-robot-data/robots``. This module is the only part of
``reduced_model`` that touches pinocchio; the theory modules stay numpy/scipy only.

Everything returned here is in the paper's conventions (:mod:`reduced_model.conventions`):
6x6 inertias and twists in (angular, linear) order, generalized velocities ``Tbar = (T_b0_b, qdot)``
(Eq. 3) with ``T_b0_b`` the twist of the free-flyer base relative to the world, in the base frame.
Configurations ``q`` stay pinocchio configuration vectors (``q[:7] = (p, quat_xyzw)``).

The locked inertia is computed by Eq. (2) of the paper, summing the bodies' inertias moved with
the adjoint (:func:`locked_inertia_eq2`); pinocchio's ``crba`` and ``ccrba`` are used only to
cross-check it (:func:`crba_locked_inertia`, :func:`ccrba_locked_inertia`,
:func:`crosscheck_locked_inertia`).
"""

from __future__ import annotations

import functools
import importlib.metadata
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from .conventions import SWAP, inertia_from_pinocchio, pinocchio_velocity_map
from .inertia import decompose_inertia, locked_inertia, transform_inertia
from .spatial import homogeneous, inverse_pose

__all__ = [
    "RobotSpec",
    "ROBOTS",
    "robot_spec",
    "robot_names",
    "data_root",
    "urdf_path",
    "srdf_path",
    "package_dirs",
    "Robot",
    "load_robot",
    "read_srdf_postures",
    "SPECIAL_FRAMES",
    "frame_pose",
    "body_inertias",
    "locked_inertia_eq2",
    "torso_and_stance_leg_inertia",
    "crba_locked_inertia",
    "ccrba_locked_inertia",
    "LockedInertiaCheck",
    "crosscheck_locked_inertia",
    "relative_difference",
    "mass_matrix_paper",
    "frame_jacobian_paper",
]


@dataclass(frozen=True)
class RobotSpec:
    """Where a robot's files are, which frames carry its feet and which joints are its knees.

    ``knees`` are the (left, right) knee joint names and ``knee_bend`` the signed angles in rad
    that the ``bent-knees`` posture gives them (the sign that bends the knee the anatomical way,
    within the URDF's joint limits).
    """

    name: str
    urdf: str  # relative to the example-robot-data ``robots`` folder
    srdf: str | None
    left_foot: str
    right_foot: str
    description: str
    knees: tuple[str, str] = ("", "")
    knee_bend: tuple[float, float] = (1.0, 1.0)


ROBOTS: dict[str, RobotSpec] = {
    s.name: s
    for s in (
        RobotSpec(
            "talos",
            "talos_data/robots/talos_reduced.urdf",
            "talos_data/srdf/talos.srdf",
            "left_sole_link",
            "right_sole_link",
            "PAL Robotics TALOS (reduced, 32 joints)",
            ("leg_left_4_joint", "leg_right_4_joint"),
        ),
        RobotSpec(
            "g1",
            "g1_description/urdf/g1_29dof_rev_1_0.urdf",
            None,
            "left_ankle_roll_link",
            "right_ankle_roll_link",
            "Unitree G1, 29 joints",
            ("left_knee_joint", "right_knee_joint"),
        ),
        RobotSpec(
            "icub",
            "icub_description/robots/icub_reduced.urdf",
            "icub_description/srdf/icub.srdf",
            "l_sole",
            "r_sole",
            "IIT iCub (reduced)",
            ("l_knee", "r_knee"),
            (-1.0, -1.0),
        ),
        RobotSpec(
            "romeo",
            "romeo_description/urdf/romeo.urdf",
            "romeo_description/srdf/romeo.srdf",
            "l_sole",
            "r_sole",
            "Aldebaran Romeo",
            ("LKneePitch", "RKneePitch"),
        ),
        RobotSpec(
            "bolt",
            "bolt_description/robots/bolt.urdf",
            "bolt_description/srdf/bolt.srdf",
            "FL_FOOT",
            "FR_FOOT",
            "ODRI Bolt biped",
            ("FL_KFE", "FR_KFE"),
            (-1.0, -1.0),
        ),
        # The URDF limits the left knee to [-2.095, 0.7] rad and the right one to [0, 2.618]
        # although both bend the same way (positive angle moves the foot backwards): 0.7 rad is
        # the largest symmetric bend within both limits.
        RobotSpec(
            "simple_humanoid_classical",
            "simple_humanoid_description/urdf/simple_humanoid_classical.urdf",
            "simple_humanoid_description/srdf/simple_humanoid_classical.srdf",
            "l_ankle",
            "r_ankle",
            "Simple humanoid (classical joint naming)",
            ("LLEG_KNEE", "RLEG_KNEE"),
            (0.7, 0.7),
        ),
        RobotSpec(
            "human",
            "human_description/robots/human.urdf",
            None,
            "left_foot",
            "right_foot",
            "Human body model",
            ("left_knee_Z", "right_knee_Z"),
        ),
        RobotSpec(
            "alexander",
            "alexander_description/urdf/alexander_v1.lowerBodyOnly.urdf",
            "alexander_description/srdf/alexander.srdf",
            "LEFT_FOOT",
            "RIGHT_FOOT",
            "Alexander (lower body only)",
            ("LEFT_KNEE_Y", "RIGHT_KNEE_Y"),
        ),
    )
}


def robot_names() -> list[str]:
    return sorted(ROBOTS)


def robot_spec(name: str) -> RobotSpec:
    try:
        return ROBOTS[name]
    except KeyError:
        raise ValueError(
            f"unknown robot {name!r}; valid robots: {', '.join(robot_names())}"
        ) from None


@functools.cache
def data_root() -> Path:
    """``.../share/example-robot-data`` of the installed example-robot-data distribution."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise RuntimeError(
            "example-robot-data is not installed (pip install 'example-robot-data>=6,<7')"
        ) from None
    for f in dist.files or ():
        if str(f).endswith("share/example-robot-data/package.xml"):
            return Path(f.locate()).parent
    raise RuntimeError(
        "could not locate share/example-robot-data in the example-robot-data distribution"
    )


def urdf_path(name: str) -> Path:
    p = data_root() / "robots" / robot_spec(name).urdf
    if not p.exists():
        raise FileNotFoundError(f"URDF of robot {name!r} not found at {p}")
    return p


def srdf_path(name: str) -> Path | None:
    """The robot's SRDF (reference postures), or ``None`` if it has none."""
    spec = robot_spec(name)
    if spec.srdf is None:
        return None
    p = data_root() / "robots" / spec.srdf
    if not p.exists():
        raise FileNotFoundError(f"SRDF of robot {name!r} not found at {p}")
    return p


def package_dirs() -> list[str]:
    """Search path for ``package://example-robot-data/...`` mesh URIs."""
    return [str(data_root().parent)]


# ----------------------------------------------------------------------------------------------
# Loading
# ----------------------------------------------------------------------------------------------


def _valid(kind: str, name: str, valid: Iterable[str], owner: str | None = None) -> ValueError:
    where = f" of {owner}" if owner else ""
    return ValueError(f"unknown {kind} {name!r}{where}; valid {kind}s{where}: {', '.join(valid)}")


def _posture_key(name: str) -> str:
    """Posture names use hyphens (``half-sitting``); the SRDF's ``half_sitting`` is accepted too."""
    return name.replace("_", "-")


def read_srdf_postures(model: pin.Model, path: Path | str) -> dict[str, np.ndarray]:
    """The ``group_state`` reference postures of an SRDF as pinocchio configuration vectors.

    Each posture starts from ``pin.neutral(model)`` and sets the joints the SRDF names; joints the
    model does not have (e.g. the arms in a lower-body-only URDF) are skipped. The root joint, if
    given, holds ``(x, y, z, qx, qy, qz, qw)`` as pinocchio stores it. Names keep the SRDF spelling.
    """
    root = ET.parse(path).getroot()
    postures: dict[str, np.ndarray] = {}
    for gs in root.iter("group_state"):
        q = pin.neutral(model)
        for j in gs.iter("joint"):
            jname, value = j.get("name"), j.get("value")
            if value is None or not model.existJointName(jname):
                continue
            vals = np.array([float(x) for x in value.split()])
            joint = model.joints[model.getJointId(jname)]
            if vals.size != joint.nq:
                raise ValueError(
                    f"{path}: group_state {gs.get('name')!r} gives joint {jname!r} {vals.size} "
                    f"values but the joint has nq = {joint.nq}"
                )
            q[joint.idx_q : joint.idx_q + joint.nq] = vals
        if model.joints[1].nq == 7:
            q[3:7] /= np.linalg.norm(q[3:7])
        postures[gs.get("name")] = q
    return postures


@dataclass(frozen=True, eq=False)
class Robot:
    """A robot loaded from example-robot-data: its spec, its free-floating pinocchio model and its
    named postures (pinocchio configuration vectors, read-only)."""

    spec: RobotSpec
    model: pin.Model = field(repr=False)
    postures: Mapping[str, np.ndarray] = field(repr=False)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    @property
    def n_joints(self) -> int:
        """Number of internal (shape) velocities ``n``: ``Tbar`` has ``6 + n`` entries."""
        return self.model.nv - 6

    @property
    def mass(self) -> float:
        return float(sum(self.model.inertias[i].mass for i in range(1, self.model.njoints)))

    @property
    def posture_names(self) -> tuple[str, ...]:
        return tuple(self.postures)

    @property
    def foot_frames(self) -> tuple[str, str]:
        return (self.spec.left_foot, self.spec.right_foot)

    def posture_name(self, name: str) -> str:
        """The canonical (hyphenated) name of a posture; ValueError listing the valid ones."""
        key = _posture_key(name)
        if key not in self.postures:
            raise _valid("posture", name, self.postures, self.name)
        return key

    def posture(self, name: str) -> np.ndarray:
        """A writable copy of the named posture (``neutral``, ``bent-knees``, SRDF postures)."""
        return self.postures[self.posture_name(name)].copy()

    def new_data(self) -> pin.Data:
        return self.model.createData()

    def joint_id(self, name: str) -> int:
        if not self.model.existJointName(name):
            raise _valid("joint", name, list(self.model.names)[1:], self.name)
        return int(self.model.getJointId(name))

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            raise _valid("frame", name, [f.name for f in self.model.frames], self.name)
        return int(self.model.getFrameId(name))

    def subtree(self, joint: str | int) -> tuple[int, ...]:
        """Joint ids of ``joint`` and of every joint (hence body) below it in the kinematic tree."""
        jid = self.joint_id(joint) if isinstance(joint, str) else int(joint)
        if not 0 < jid < self.model.njoints:
            raise ValueError(f"joint id must be in 1..{self.model.njoints - 1}, got {jid}")
        return tuple(int(i) for i in self.model.subtrees[jid])

    def leg_root(self, side: str) -> int:
        """Id of a leg's first joint: the child of the free flyer whose subtree holds the foot."""
        foot = {"left": self.spec.left_foot, "right": self.spec.right_foot}.get(side)
        if foot is None:
            raise _valid("leg side", side, ("left", "right"))
        jid = int(self.model.frames[self.frame_id(foot)].parentJoint)
        while int(self.model.parents[jid]) != 1:
            jid = int(self.model.parents[jid])
            if jid <= 1:
                raise ValueError(f"{self.name}: foot frame {foot!r} is not below a leg joint")
        return jid

    def leg_joints(self, side: str) -> tuple[int, ...]:
        """Joint ids of one leg (its root joint and everything below it)."""
        return self.subtree(self.leg_root(side))


def _bent_knees(model: pin.Model, spec: RobotSpec) -> np.ndarray:
    q = pin.neutral(model)
    for jname, angle in zip(spec.knees, spec.knee_bend, strict=True):
        if not model.existJointName(jname):
            raise ValueError(f"{spec.name}: knee joint {jname!r} is not in the model")
        joint = model.joints[model.getJointId(jname)]
        lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
        if joint.nq != 1 or not lo <= angle <= hi:
            raise ValueError(
                f"{spec.name}: knee bend {angle} rad of {jname!r} is outside its limits "
                f"[{lo}, {hi}]"
            )
        q[joint.idx_q] = angle
    return q


@functools.cache
def load_robot(name: str) -> Robot:
    """Load a robot as a free-floating pinocchio model (``JointModelFreeFlyer`` root), cached.

    Postures: ``neutral`` (``pin.neutral``), ``bent-knees`` (both knees bent by the spec's
    ``knee_bend``), and every SRDF ``group_state`` (``half-sitting`` etc.). Only the kinematic and
    inertial model is built; meshes are not needed for it.
    """
    spec = robot_spec(name)
    model = pin.buildModelFromUrdf(str(urdf_path(name)), pin.JointModelFreeFlyer())
    postures = {"neutral": pin.neutral(model), "bent-knees": _bent_knees(model, spec)}
    srdf = srdf_path(name)
    if srdf is not None:
        for pname, q in read_srdf_postures(model, srdf).items():
            postures.setdefault(_posture_key(pname), q)
    for q in postures.values():
        q.setflags(write=False)
    return Robot(spec, model, MappingProxyType(postures))


def _robot(robot: Robot | str) -> Robot:
    return load_robot(robot) if isinstance(robot, str) else robot


def _config(robot: Robot, q) -> np.ndarray:
    if isinstance(q, str):
        return robot.posture(q)
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.nq,):
        raise ValueError(f"q of {robot.name} must have shape ({robot.nq},), got {q.shape}")
    return q


# ----------------------------------------------------------------------------------------------
# Locked inertia by Eq. (2)
# ----------------------------------------------------------------------------------------------

#: Frame names understood besides the model's own frames.
SPECIAL_FRAMES = ("base", "com", "world")


def _joint_poses(robot: Robot, q: np.ndarray) -> list[np.ndarray]:
    """``H_i0`` (pose of joint/body frame i in the world) for i = 0..njoints-1."""
    data = robot.new_data()
    pin.forwardKinematics(robot.model, data, q)
    return [np.array(data.oMi[i].homogeneous) for i in range(robot.model.njoints)]


@functools.cache
def _body_inertias(name: str) -> tuple[np.ndarray, ...]:
    model = load_robot(name).model
    return tuple(inertia_from_pinocchio(model.inertias[i].matrix()) for i in range(model.njoints))


def body_inertias(robot: Robot | str) -> tuple[np.ndarray, ...]:
    """``I_i^i`` for every joint i (index 0 is the world, zero): the inertia of the bodies rigidly
    attached to joint i, in its frame, (angular, linear) order (pinocchio's ``model.inertias``)."""
    return _body_inertias(_robot(robot).name)


def _com_world(robot: Robot, q: np.ndarray, poses, joints) -> np.ndarray:
    I_world = locked_inertia(
        [body_inertias(robot)[i] for i in joints], [inverse_pose(poses[i]) for i in joints]
    )
    return decompose_inertia(I_world).com


def frame_pose(
    robot: Robot | str, q, frame: str, *, joints: Iterable[int] | None = None
) -> np.ndarray:
    """``H_j0``: pose in the world of the frame named ``frame`` at configuration ``q``.

    ``"base"`` is the free-flyer joint frame (the paper's Psi_1), ``"world"`` the inertial frame,
    ``"com"`` the frame at the centre of mass (of ``joints``, default all bodies) with world-aligned
    axes (pinocchio's ``ccrba`` convention); any other name is a frame of the model.
    """
    robot = _robot(robot)
    q = _config(robot, q)
    poses = _joint_poses(robot, q)
    return _frame_pose(robot, q, frame, poses, _joint_list(robot, joints))


def _joint_list(robot: Robot, joints: Iterable[int] | None) -> list[int]:
    if joints is None:
        return list(range(1, robot.model.njoints))
    out = sorted({int(j) for j in joints})
    if not out:
        raise ValueError("the set of bodies to sum over is empty")
    if out[0] < 1 or out[-1] >= robot.model.njoints:
        raise ValueError(f"joint ids must lie in 1..{robot.model.njoints - 1}, got {out}")
    return out


def _frame_pose(robot: Robot, q, frame: str, poses, joints) -> np.ndarray:
    if frame == "world":
        return np.eye(4)
    if frame == "base":
        return poses[1]
    if frame == "com":
        return homogeneous(None, _com_world(robot, q, poses, joints))
    if not robot.model.existFrame(frame):
        valid = [*SPECIAL_FRAMES, *(f.name for f in robot.model.frames)]
        raise _valid("frame", frame, valid, robot.name)
    data = robot.new_data()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array(data.oMf[robot.model.getFrameId(frame)].homogeneous)


def locked_inertia_eq2(
    robot: Robot | str, q, frame: str = "base", *, joints: Iterable[int] | None = None
) -> np.ndarray:
    """Eq. (2) of the paper: ``I_tot^j = sum_i Ad(H_j^i)^T I_i^i Ad(H_j^i)``, in (angular, linear)
    order.

    The sum runs over the bodies attached to ``joints`` (pinocchio joint ids, default: every body,
    i.e. the locked inertia of the whole robot) with ``I_i^i`` = ``model.inertias[i]`` and the joint
    placements ``data.oMi`` from ``pin.forwardKinematics``; ``H_j^i = H_0^i H_j^0`` is the pose of
    the target frame ``j`` in body i (code name ``H_ji``; the indexing of Eq. 6, where
    ``Ad(H_1^i)`` maps twists in the reference frame to body i). ``frame`` is ``"base"`` (Psi_1:
    the top-left block of Eq. 6), ``"com"`` (CoM of the summed bodies, world axes), ``"world"`` or
    any model frame name.
    Computed without ``crba``; see :func:`crosscheck_locked_inertia`.
    """
    robot = _robot(robot)
    q = _config(robot, q)
    poses = _joint_poses(robot, q)
    joints = _joint_list(robot, joints)
    H_j0 = _frame_pose(robot, q, frame, poses, joints)
    inertias = body_inertias(robot)
    return locked_inertia(
        [inertias[i] for i in joints], [inverse_pose(poses[i]) @ H_j0 for i in joints]
    )


def torso_and_stance_leg_inertia(
    robot: Robot | str, q, stance: str = "right", frame: str | None = None
) -> np.ndarray:
    """Eq. (2) summed over every body except the swing leg: the locked "torso plus stance leg" of
    the paper's Section V (Fig. 3), expressed in ``frame`` (default: the stance foot's frame)."""
    robot = _robot(robot)
    swing = {"left": "right", "right": "left"}.get(stance)
    if swing is None:
        raise _valid("stance side", stance, ("left", "right"))
    excluded = set(robot.leg_joints(swing))
    joints = [i for i in range(1, robot.model.njoints) if i not in excluded]
    if frame is None:
        frame = robot.spec.right_foot if stance == "right" else robot.spec.left_foot
    return locked_inertia_eq2(robot, q, frame, joints=joints)


# ----------------------------------------------------------------------------------------------
# Cross-checks against pinocchio
# ----------------------------------------------------------------------------------------------


def _crba_full(robot: Robot, q: np.ndarray) -> np.ndarray:
    """pinocchio's joint-space mass matrix, symmetrised (``crba`` fills the upper triangle only)."""
    M = np.array(pin.crba(robot.model, robot.new_data(), q))
    return np.triu(M) + np.triu(M, 1).T


def crba_locked_inertia(robot: Robot | str, q) -> np.ndarray:
    """pinocchio's ``crba(model, data, q)[:6, :6]`` (base frame) converted to (angular, linear)."""
    robot = _robot(robot)
    return inertia_from_pinocchio(_crba_full(robot, _config(robot, q))[:6, :6])


def ccrba_locked_inertia(robot: Robot | str, q) -> tuple[np.ndarray, np.ndarray]:
    """pinocchio's ``ccrba`` centroidal inertia ``data.Ig`` in (angular, linear) order, and the CoM.

    ``Ig`` is expressed at the centre of mass with world-aligned axes; the CoM is in the world.
    """
    robot = _robot(robot)
    q = _config(robot, q)
    data = robot.new_data()
    pin.ccrba(robot.model, data, q, np.zeros(robot.nv))
    return inertia_from_pinocchio(np.array(data.Ig)), np.array(data.com[0])


def relative_difference(A, B) -> float:
    """``max |A - B| / max |B|``: the relative difference used by every cross-check here."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    return float(np.abs(A - B).max() / np.abs(B).max())


@dataclass(frozen=True)
class LockedInertiaCheck:
    """Eq. (2) against pinocchio, each as ``max |difference| / max |pinocchio's|``.

    ``crba``: Eq. 2 in the base frame vs ``crba(q)[:6, :6]``. ``ccrba``: Eq. 2 in the base frame vs
    ``ccrba``'s ``Ig`` moved to the base frame with the adjoint. ``ccrba_at_com``: Eq. 2 at the CoM
    (world axes) vs ``Ig`` itself. ``com``: |CoM of Eq. 2 - pinocchio's CoM| in m.
    """

    crba: float
    ccrba: float
    ccrba_at_com: float
    com: float

    @property
    def worst(self) -> float:
        return max(self.crba, self.ccrba, self.ccrba_at_com)


def crosscheck_locked_inertia(robot: Robot | str, q) -> LockedInertiaCheck:
    """Compare :func:`locked_inertia_eq2` with pinocchio's ``crba`` block and ``ccrba`` inertia."""
    robot = _robot(robot)
    q = _config(robot, q)
    I_base = locked_inertia_eq2(robot, q, "base")
    I_com = locked_inertia_eq2(robot, q, "com")
    I_world = locked_inertia_eq2(robot, q, "world")
    Ig, com = ccrba_locked_inertia(robot, q)
    H_b0 = frame_pose(robot, q, "base")
    # Pose of the base frame in the centroidal frame (at the CoM, world axes).
    H_bc = homogeneous(H_b0[:3, :3], H_b0[:3, 3] - com)
    Ig_base = transform_inertia(Ig, H_bc)
    return LockedInertiaCheck(
        crba=relative_difference(I_base, crba_locked_inertia(robot, q)),
        ccrba=relative_difference(I_base, Ig_base),
        ccrba_at_com=relative_difference(I_com, Ig),
        com=float(np.linalg.norm(decompose_inertia(I_world).com - com)),
    )


# ----------------------------------------------------------------------------------------------
# Full mass matrix and Jacobians in the paper's generalized velocity ordering
# ----------------------------------------------------------------------------------------------


def mass_matrix_paper(robot: Robot | str, q) -> np.ndarray:
    """``M(q)`` of Eq. (6) for ``Tbar = (T_b0_b, qdot)`` (Eq. 3): pinocchio's ``crba`` matrix
    converted with ``M_paper = K^T M_pin K``,
    ``K`` = :func:`~reduced_model.conventions.pinocchio_velocity_map`.

    Its top-left 6x6 block is the locked inertia in the base frame.
    """
    robot = _robot(robot)
    K = pinocchio_velocity_map(robot.n_joints)
    return K.T @ _crba_full(robot, _config(robot, q)) @ K


_REFERENCE_FRAMES = {
    "local": pin.ReferenceFrame.LOCAL,
    "local_world_aligned": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    "world": pin.ReferenceFrame.WORLD,
}


def frame_jacobian_paper(robot: Robot | str, q, frame: str, reference: str = "local") -> np.ndarray:
    """6 x (6 + n) Jacobian with ``T_f = J Tbar``: the twist of model frame ``frame`` relative to
    the world, in (angular, linear) order, from the paper's generalized velocity ``Tbar``.

    ``reference`` picks where the twist is expressed, as pinocchio's ``ReferenceFrame``: ``local``
    (the frame itself), ``local_world_aligned`` (at the frame origin, world axes) or ``world``.
    Rows 3:6 are the linear velocity of the frame origin: the ``A`` of Eq. (10) for a point contact.
    """
    robot = _robot(robot)
    q = _config(robot, q)
    if reference not in _REFERENCE_FRAMES:
        raise _valid("reference frame", reference, _REFERENCE_FRAMES)
    fid = robot.frame_id(frame)
    data = robot.new_data()
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    J = np.array(pin.getFrameJacobian(robot.model, data, fid, _REFERENCE_FRAMES[reference]))
    return SWAP @ J @ pinocchio_velocity_map(robot.n_joints)
