"""What a reduced walking model needs from a walk, robot-agnostic: :class:`WalkInputs`.

A walk (any robot's, any simulator's) hands the reduced model a :class:`WalkInputs`:

* ``model`` (:class:`WalkerModel`): the body description. The predictor needs the locked
  inertia at a strike posture with both soles in the stance foot's frame (Eq. 2,
  ``locked_body(q, f"{side}_foot")``), the segment poses in the pelvis frame
  (``segment_poses(q)``: keys ``"{side}_foot"``, the foot frame's origin is the ankle), and the
  lengths the laws use (``hip_width``, ``leg_length``, ``thigh_length``, ``shank_length``).
  :class:`reduced_model.biped.BipedDescription` and
  :class:`reduced_model.robots.humanoid.HumanoidModel` are ones.
* ``legs`` (:class:`LegKinematics`), for the closed loop only: which joint re-uprights the torso
  and which drifts (the stance hip pitch, the knee), and the swing leg's inverse kinematics
  (``leg_angles``). :class:`BipedLegs` is the parametric biped's (closed form,
  :func:`reduced_model.control.laws.leg_ik`); a humanoid's is its controller's IK
  (:class:`validation.experiments.walking.humanoid_inputs.HumanoidLegs`).
* ``params``: the controller laws' parameters (:class:`mujoco_models.walkers.params.GaitParams`,
  read by :mod:`reduced_model.control.laws`).
* ``spin``: the reduced model's spin mode (``"no_spin"`` for a sole with torsional friction).
* ``laws`` (optional): the class of the controller's laws on the reduced state, constructed as
  ``laws(params, model, legs, starts, lag_s=..., push_gain=...)``
  (:class:`reduced_model.control.swing.SwingLaw`'s signature and methods); ``None`` is the
  parametric biped's (:class:`~reduced_model.control.swing.SwingLaw` itself). The predictor is
  shared; the laws are a parameter (the humanoids':
  :class:`reduced_model.control.swing.HumanoidSwingLaw`).
* ``strikes``: one :class:`StrikeState` per heel strike: the stance foot, the time, the joint
  angles at the configuration of impact, the stance foot's world pose and the total momentum just
  before the strike. Nothing after the strike.

The adapters from MuJoCo walks are in :mod:`validation.experiments.walking`: the parametric biped's
:func:`validation.experiments.walking.inputs.inputs_from_run`, a humanoid's
:func:`validation.experiments.walking.humanoid_inputs.inputs_from_humanoid_run` (a :class:`WalkerModel` over
its pinocchio model, its leg IK as :class:`LegKinematics`, its own laws, its heel-strike states).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..body import RigidBody
from ..control.laws import leg_ik

__all__ = [
    "StrikeState",
    "WalkerModel",
    "LegKinematics",
    "BipedLegs",
    "WalkInputs",
    "momentum_in_frame",
    "momentum_to_world",
]


@dataclass(frozen=True)
class StrikeState:
    """The state of a walk just before heel strike ``index`` of foot ``stance``.

    ``q``: joint angles (name -> rad) at the configuration of impact; ``H_w_foot`` (4, 4): the
    stance foot frame's world pose; ``P_world`` (6,): the total momentum, angular about the world
    origin then linear (the paper's order), world axes.

    Optional, for the point-foot templates and the baselines (:mod:`reduced_model.models`;
    ``None`` when the walk did not record them): ``com_m`` (3,), the CoM (world, m);
    ``contact_m`` (3,), the new stance sole's contact point on the floor when the strike is seen
    (world, m); ``mass_kg``, the total mass (kg).

    Optional, measured just after this strike's impact (3 ms after the new contact), for the
    same-timing baseline: ``vcom_post_m_s`` (3,), the CoM velocity (world, m/s);
    ``L_contact_post`` (3,), the angular momentum about ``contact_m`` (kg m^2/s). They are known
    from shortly after the strike on: a model predicting step ``k`` may read them at strikes
    ``j < k`` only."""

    index: int
    stance: str
    t_strike: float
    q: dict
    H_w_foot: np.ndarray
    P_world: np.ndarray
    com_m: np.ndarray | None = None
    contact_m: np.ndarray | None = None
    mass_kg: float | None = None
    vcom_post_m_s: np.ndarray | None = None
    L_contact_post: np.ndarray | None = None

    def __post_init__(self):
        if self.stance not in ("left", "right"):
            raise ValueError(f"stance must be 'left' or 'right', got {self.stance!r}")
        if np.shape(self.H_w_foot) != (4, 4) or np.shape(self.P_world) != (6,):
            raise ValueError(
                f"H_w_foot must be (4, 4) and P_world (6,), got {np.shape(self.H_w_foot)} and "
                f"{np.shape(self.P_world)}"
            )
        for name, unit in (("com_m", "m"), ("contact_m", "m"), ("vcom_post_m_s", "m/s"),
                           ("L_contact_post", "kg m^2/s")):  # fmt: skip
            v = getattr(self, name)
            if v is not None and (np.shape(v) != (3,) or not np.all(np.isfinite(v))):
                raise ValueError(f"{name} must be a finite (3,) vector ({unit}), got {v!r}")
        if self.mass_kg is not None and not (np.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise ValueError(f"mass_kg must be a positive finite mass (kg), got {self.mass_kg!r}")


@runtime_checkable
class WalkerModel(Protocol):
    """The body description the reduced model needs (module docstring)."""

    hip_width: float
    leg_length: float
    thigh_length: float
    shank_length: float

    def locked_body(self, q=None, frame: str = "pelvis") -> RigidBody: ...

    def segment_poses(self, q=None) -> dict[str, np.ndarray]: ...


class LegKinematics(Protocol):
    """The leg's kinematics the closed loop needs to build the next configuration."""

    def pitch_joint(self, side: str) -> str:
        """The stance-side joint through which the controller holds the torso's pitch."""
        ...

    def knee_joint(self, side: str) -> str: ...

    def leg_angles(self, side: str, p_hip_ankle, R_pelvis_foot, hip_yaw: float) -> dict:
        """Joint angles of leg ``side`` that put its ankle at ``p_hip_ankle`` (pelvis frame, from
        the hip) with the foot orientation ``R_pelvis_foot``."""
        ...


@dataclass(frozen=True)
class BipedLegs:
    """:class:`LegKinematics` of the parametric biped (:func:`leg_ik`, hip yaw separate, as the
    controller commands it)."""

    thigh_length: float
    shank_length: float

    def pitch_joint(self, side: str) -> str:
        return f"{side}_hip_pitch"

    def knee_joint(self, side: str) -> str:
        return f"{side}_knee"

    def leg_angles(self, side: str, p_hip_ankle, R_pelvis_foot, hip_yaw: float) -> dict:
        a = leg_ik(p_hip_ankle, R_pelvis_foot, self.thigh_length, self.shank_length)
        names = ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
        out = {f"{side}_{n}": float(v) for n, v in zip(names, a, strict=True)}
        out[f"{side}_hip_yaw"] = float(hip_yaw)
        return out


@dataclass(frozen=True)
class WalkInputs:
    """Everything the causal predictor and the closed-loop walker read from a walk."""

    model: WalkerModel
    legs: LegKinematics
    params: object  # GaitParams (the laws' parameters)
    spin: str
    strikes: dict  # index -> StrikeState
    laws: object = None  # the laws' class (module docstring); None: the parametric biped's

    def strike(self, index: int) -> StrikeState:
        try:
            return self.strikes[index]
        except KeyError:
            raise ValueError(
                f"step {index} has no recorded heel strike (steps {sorted(self.strikes)})"
            ) from None


def momentum_in_frame(P_world: np.ndarray, H_w_f: np.ndarray) -> np.ndarray:
    """The momentum ``(L_O, p)`` (angular about the world origin, world axes) expressed in frame
    ``f``: ``(R^T (L_O - o_f x p), R^T p)``."""
    L, p = P_world[:3], P_world[3:]
    R, o = H_w_f[:3, :3], H_w_f[:3, 3]
    return np.concatenate([R.T @ (L - np.cross(o, p)), R.T @ p])


def momentum_to_world(P_f: np.ndarray, H_w_f: np.ndarray) -> np.ndarray:
    """The inverse of :func:`momentum_in_frame`: the momentum ``P_f`` expressed in frame ``f``
    (angular about its origin) back in the world, angular about the world origin."""
    R, o = H_w_f[:3, :3], H_w_f[:3, 3]
    p = R @ P_f[3:]
    return np.concatenate([R @ P_f[:3] + np.cross(o, p), p])
