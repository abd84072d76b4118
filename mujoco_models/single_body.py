"""The Section V model in MuJoCo: one rigid body with ellipsoidal feet on a floor plane.

The MuJoCo body frame *is* the :class:`~reduced_model.body.RigidBody`'s frame (its free joint sits
at the body frame's origin), so a reduced-model state ``(H_b0, T_b0_b)`` maps one to one onto the
free joint (:func:`reduced_model.conventions.base_state_to_mujoco`). All mass is in the explicit
inertial (mass, CoM, full inertia from ``J_com``); the foot ellipsoids carry none.

Where the body frame's origin is matters to MuJoCo: the residual slip of its soft contact grows
with the distance from the free joint's origin to the contact point (``docs/mujoco_models.md``).
Choose the RigidBody's frame accordingly (e.g. :meth:`~reduced_model.body.RigidBody.reframed`).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from reduced_model.body import GRAVITY, RigidBody
from reduced_model.inertia import decompose_inertia, equivalent_ellipsoid
from reduced_model.spatial import matrix_to_quat

from .profiles import ContactProfile, apply_profile, get_profile
from .sim_model import SimModel, add_ellipsoid_foot, add_floor, compile_spec, set_inertial

__all__ = ["build_single_body", "BASE_BODY", "FREE_JOINT"]

BASE_BODY = "body"
FREE_JOINT = "base"


def build_single_body(
    body: RigidBody,
    stance: str | None = None,
    *,
    feet: Sequence[str] | None = None,
    profile: str | ContactProfile = "near_rigid",
    name: str | None = None,
    gravity: float | np.ndarray = GRAVITY,
) -> SimModel:
    """MuJoCo model of one rigid body with its ellipsoidal feet.

    ``stance`` names the foot expected to touch first (it must exist); ``feet`` selects the feet
    that get geoms and floor contacts (default: all of the body's feet). Foot geoms are named
    ``{foot}_foot``. The body starts at the reference pose of the spec (origin at the world
    origin); set the state with :func:`mujoco_models.state.set_base_state`. ``gravity`` (m/s^2,
    along -z, or a gravity vector for an inclined floor) is the same ``g`` the reduced model is run
    with (a rolling case's ``run.gravity``, ``run.slope_deg``, ``run.slope_direction_deg``).
    """
    if not isinstance(body, RigidBody):
        raise ValueError(f"build_single_body needs a RigidBody, got {type(body).__name__}")
    prof = get_profile(profile)
    names = list(body.feet) if feet is None else list(feet)
    if stance is not None:
        body.foot(stance)  # clear error listing the body's feet
        if stance not in names:
            names.insert(0, stance)
    if not names:
        raise ValueError(f"body {body.name!r} has no feet to put on the floor")
    for n in names:
        body.foot(n)
    spec = mujoco.MjSpec()
    spec.modelname = name or body.name
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.fusestatic = False
    add_floor(spec)
    b = spec.worldbody.add_body(name=BASE_BODY)
    b.add_freejoint(name=FREE_JOINT)
    set_inertial(b, body)
    geoms = {}
    for n in names:
        geoms[n] = f"{n}_foot"
        add_ellipsoid_foot(b, body.foot(n), geoms[n])
    # Visual only (group 1, no mass, no contact): a marker of the CoM, the uniform ellipsoid with
    # the body's inertia (the Reaction Mass Pendulum of the paper's ref. [19]) at the CoM along the
    # principal axes, and a capsule from the first foot to the CoM.
    com = np.asarray(body.com, dtype=float)
    b.add_geom(
        name="com_marker",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.02, 0, 0],
        pos=com,
        rgba=[0.2, 0.4, 0.9, 1],
        group=1,
    )
    dec = decompose_inertia(body.inertia)
    try:
        axes = equivalent_ellipsoid(dec.mass, dec.principal_moments)
    except ValueError:
        axes = None  # a degenerate (planar) mass distribution has no equivalent ellipsoid
    if axes is not None:
        b.add_geom(
            name="inertia_ellipsoid",
            type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
            size=axes,
            pos=com,
            quat=matrix_to_quat(dec.principal_axes),
            rgba=[0.25, 0.45, 0.8, 0.35],
            group=1,
        )
    foot_c = body.foot(names[0]).center
    if np.linalg.norm(com - foot_c) > 1e-3:
        b.add_geom(
            name="leg_visual",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=[0.02, 0, 0],
            fromto=np.concatenate([foot_c, com]),
            rgba=[0.5, 0.5, 0.55, 1],
            group=1,
        )
    apply_profile(spec, prof, "floor", geoms.values())
    model = compile_spec(spec, f"the single-body model of {body.name!r}", gravity=gravity)
    return SimModel(
        name=spec.modelname,
        spec=spec,
        model=model,
        profile=prof,
        base_body=BASE_BODY,
        free_joint=FREE_JOINT,
        feet=geoms,
        foot_bodies=dict.fromkeys(geoms, BASE_BODY),
        reduced=body,
        description=body,
    )
