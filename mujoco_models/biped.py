"""The parametric 3D biped of :class:`reduced_model.biped.BipedDescription` in MuJoCo.

One MuJoCo body per segment (``pelvis``, ``{side}_thigh``, ``{side}_shank``, ``{side}_foot``), each
body frame *being* the segment frame of the description, joints at the segment origins with the
description's names and axes (a body with several joints composes them in order, as the
description's forward kinematics does). All mass is in explicit inertials; the foot ellipsoids
(geoms ``{side}_foot``) and the capsules drawn for the legs carry none. The pelvis has the free
joint ``base``.

Each joint is ``free``, ``weld``, ``equality``, ``position`` or ``torque`` (:mod:`.joints`); a biped
with every joint welded is the exact locked biped of Section III-B / IV-C, whose reduced model is
``description.locked_body(q)``.
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np

from reduced_model.biped import BipedDescription, parametric_biped

from .joints import JointDrive, configure_joints, resolve_joint_modes
from .profiles import ContactProfile, apply_profile, get_profile
from .sim_model import SimModel, add_ellipsoid_foot, add_floor, compile_spec, set_inertial

__all__ = ["build_biped", "FREE_JOINT"]

FREE_JOINT = "base"


def build_biped(
    description: BipedDescription | None = None,
    *,
    q: Mapping[str, float] | None = None,
    joints: str | Mapping[str, str] = "free",
    profile: str | ContactProfile = "near_rigid",
    drive: JointDrive | None = None,
    armature: float = 0.0,
    damping: float = 0.0,
    name: str | None = None,
) -> SimModel:
    """MuJoCo model of a :class:`~reduced_model.biped.BipedDescription` (default: the
    :func:`~reduced_model.biped.parametric_biped` defaults).

    ``q``: joint angles (rad) of the build configuration (welded joints are locked there, the others
    start there). ``joints``: one mode for every joint or a mapping joint -> mode (others ``free``).
    ``armature`` and ``damping`` are added to every non-welded joint (0 keeps the mass matrix equal
    to Eq. (6)). The pelvis starts standing with its lowest foot point on the floor.
    """
    desc = description if description is not None else parametric_biped()
    if not isinstance(desc, BipedDescription):
        raise ValueError(f"build_biped needs a BipedDescription, got {type(desc).__name__}")
    prof = get_profile(profile)
    drive = drive or JointDrive()
    qv = dict(zip(desc.joint_names, desc.joint_vector(q), strict=True))
    modes = resolve_joint_modes(desc.joint_names, joints)
    if armature < 0 or damping < 0:
        raise ValueError(f"armature and damping must be non-negative, got {armature}, {damping}")

    spec = mujoco.MjSpec()
    spec.modelname = name or desc.name
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.fusestatic = False
    add_floor(spec)
    bodies: dict[str, mujoco.MjsBody] = {}
    feet, foot_bodies = {}, {}
    height = -desc.lowest_point_height(qv)
    for seg in desc.segments():
        if seg.parent is None:
            b = spec.worldbody.add_body(name=seg.name, pos=[0.0, 0.0, height])
            b.add_freejoint(name=FREE_JOINT)
            half_height = max(float(seg.body.com[2]), 0.1)
            b.add_geom(
                name="torso_visual",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                group=1,
                size=[0.08, 0.13, half_height],
                pos=[0.0, 0.0, half_height],
                rgba=[0.3, 0.45, 0.7, 1],
            )
        else:
            b = bodies[seg.parent].add_body(name=seg.name, pos=seg.offset)
            for j in seg.joints:
                b.add_joint(
                    name=j.name,
                    type=mujoco.mjtJoint.mjJNT_HINGE,
                    axis=list(j.axis),
                    armature=armature,
                    damping=damping,
                )
            if not seg.body.feet:
                tip = 2.0 * np.asarray(seg.body.com)
                b.add_geom(
                    name=f"{seg.name}_visual",
                    type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                    group=1,
                    fromto=[0, 0, 0, *tip.tolist()],
                    size=[0.03, 0, 0],
                    rgba=[0.5, 0.5, 0.55, 1],
                )
        set_inertial(b, seg.body)
        bodies[seg.name] = b
        for foot_name, foot in seg.body.feet.items():
            feet[foot_name] = f"{foot_name}_foot"
            foot_bodies[foot_name] = seg.name
            add_ellipsoid_foot(b, foot, feet[foot_name])

    actuators, ctrl0 = configure_joints(spec, modes, qv, drive, prof.timestep)
    apply_profile(spec, prof, "floor", feet.values())
    model = compile_spec(spec, f"biped {desc.name!r}")
    kept = tuple(
        model.joint(i).name
        for i in range(model.njnt)
        if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
    )
    return SimModel(
        name=spec.modelname,
        spec=spec,
        model=model,
        profile=prof,
        base_body="pelvis",
        free_joint=FREE_JOINT,
        feet=feet,
        foot_bodies=foot_bodies,
        joints=kept,
        joint_modes=modes,
        configuration=qv,
        actuators=actuators,
        ctrl0=ctrl0,
        reduced=desc.locked_body(qv, "pelvis"),
        description=desc,
    )
