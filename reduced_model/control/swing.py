"""The controller's laws on the reduced model's state: :class:`SwingLaw` (the parametric biped's)
and :class:`HumanoidSwingLaw` (G1's and TALOS's), the control law
(:class:`reduced_model.hybrid.law.ControlLaw`) of the reduced walker (:mod:`reduced_model.walking`).

For a batch of steps, each started at a strike (a :class:`reduced_model.hybrid.steps.StepStart`
whose ``data`` is a :class:`SwingStart`), the law evaluates the functions of
:mod:`reduced_model.control.laws` that the MuJoCo controller calls, with the same choices
(``capture_height``, ``min_width_m``, ``swing_frame``), on the reduced body's state:

* **swing foot** (``landing_sole``): massless and perfectly tracked, where the swing law puts it:
  the landing point of the foot-placement law (Kuo / Raibert) on the reduced model's CoM position
  and velocity, the ankle path in the reduced body's pelvis frame, the sole's commanded
  orientation; the servos' ramp lag ``lag_s`` delays the path's time argument. Heel strike: the
  commanded sole reaches the floor after ``min_swing_s`` (the controller's rule);
* **push-off** (``applied_wrench``): the law's plantar-flexion angle ``theta(t)`` (its timing, and
  its amplitude from the reduced model's forward speed) as a torque ``push_gain theta`` about the
  stance ankle's pitch axis;
* **switch**: the next configuration at the foot switch, :func:`reduced_model.control.switch.next_strike`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import batch as B
from . import laws
from .switch import next_strike

__all__ = ["SwingStart", "SwingLaw", "HumanoidSwingLaw"]


@dataclass(frozen=True)
class SwingStart:
    """The swing law's constants of one step, from the configuration of impact: the pelvis pose
    in the body (stance foot) frame, the swing hip centre (pelvis frame), ``sgn`` (+1 a left swing
    foot, -1 a right one), the swing ankle at the strike (pelvis frame, from the hip), and the
    sole's centre and axes in the swing foot frame."""

    H_bp: np.ndarray
    hip: np.ndarray
    sgn: float
    lift: np.ndarray
    c_sole: np.ndarray
    R_sole: np.ndarray


class SwingLaw:
    """The controller's swing, push-off and switch laws on the reduced state, for a batch of steps
    (module docstring). The parametric biped's; a robot with other hip and ankle conventions
    overrides :meth:`__init__` only (:class:`HumanoidSwingLaw`).

    ``params``: the controller's parameters (the walkers' ``GaitParams``); ``desc``: the
    :class:`reduced_model.walking.inputs.WalkerModel`; ``legs``: its
    :class:`~reduced_model.walking.inputs.LegKinematics` (for the switch); ``starts``: the steps'
    :class:`~reduced_model.hybrid.steps.StepStart`."""

    def __init__(self, params, desc, legs, starts, *, lag_s: float, push_gain: float):
        self.p = params
        self.desc, self.legs, self.starts = desc, legs, list(starts)
        self.min_swing_s = params.min_swing_s
        self.lag_s = lag_s
        self.push_gain = push_gain
        self.omega0 = laws.capture_omega(desc.leg_length)
        self.h_ankle = desc.leg_length - desc.thigh_length - desc.shank_length
        l1, l2, k = desc.thigh_length, desc.shank_length, params.knee_nominal
        self.L_land = math.sqrt(l1 * l1 + l2 * l2 + 2 * l1 * l2 * math.cos(k))
        self.reach = l1 + l2 - 1e-6
        self._stack_starts(
            self.starts,
            np.stack([s.data.hip for s in self.starts]),
            np.stack([s.data.lift for s in self.starts]),
        )

    def _stack_starts(self, starts, hip: np.ndarray, lift: np.ndarray) -> None:
        """The steps' start data as batch arrays (``hip``, ``lift``: the law's own swing-hip and
        swing-ankle conventions, one row per step)."""
        self.R_bp = np.stack([s.data.H_bp[:3, :3] for s in starts])
        self.p_bp = np.stack([s.data.H_bp[:3, 3] for s in starts])
        self.hip = hip
        self.sgn = np.array([s.data.sgn for s in starts])
        self.lift = lift
        self.c_sole = np.stack([s.data.c_sole for s in starts])
        self.R_sole = np.stack([s.data.R_sole for s in starts])
        self.com = np.stack([s.phase.body.com for s in starts])
        self.t0 = np.array([s.phase.t0 for s in starts])
        self.axis = np.stack([s.phase.push_axis for s in starts])

    def _commands(self, tau, idx):
        """The heading and speed commands at the steps' times (the laws' schedules)."""
        t = self.t0[idx] + tau
        return laws.heading_at(self.p, t), laws.v_des_at(self.p, t)

    def _state(self, tau, y, idx, R=None):
        """Body and pelvis pose, swing hip, CoM position and velocity (world) of the reduced
        states ``y`` of steps ``idx``, the CoM velocity from rolling without slip; then the
        commands (:meth:`_commands`). ``R``: the states' body orientations, if known."""
        if R is None:
            R = B.quat_to_matrix(y[:, :4])
        pos = y[:, 4:7]
        R_pel = B.matmul(R, self.R_bp[idx])
        p_pel = pos + B.matvec(R, self.p_bp[idx])
        hip = p_pel + B.matvec(R_pel, self.hip[idx])
        com = pos + B.matvec(R, self.com[idx])
        k = y.shape[1] - 9
        w = np.zeros((len(idx), 3))
        w[:, :k] = y[:, 9:]
        r0 = np.zeros((len(idx), 3))
        r0[:, :2] = y[:, 7:9]
        vcom = B.cross(w, com - r0)
        return (R, pos, R_pel, hip, com, vcom, *self._commands(tau, idx))

    def swing_pose(self, tau, y, idx):
        """The commanded swing foot in the world: body rotation and position, pelvis rotation,
        swing hip, ankle (the foot frame's origin), foot rotation, heading, forward and
        commanded speed."""
        p = self.p
        R, pos, R_pel, hip, com, vcom, heading, v_des = self._state(tau, y, idx)
        omega0 = self.omega0 if p.capture_height == "leg" else laws.capture_omega(com[:, 2])
        # the stance foot frame is the rolling body's frame: its origin is the stance ankle
        land, v_fwd = laws.landing_point(
            p, com, vcom, heading, v_des, self.sgn[idx], omega0, self.h_ankle, pos
        )
        p_land = B.matvec(B.transpose(R_pel), land - hip)
        phi = np.full(len(idx), max(tau - self.lag_s, 0.0))
        if p.swing_frame == "pelvis":
            goal, a, _ = laws.swing_ankle_goal(
                p, phi, self.lift[idx], p_land, self.L_land, self.reach
            )
            ankle = hip + B.matvec(R_pel, goal)
        else:
            ankle, a = laws.swing_ankle_world(
                p, phi, self.lift[idx], p_land, R_pel, hip, self.h_ankle
            )
        R_f = laws.swing_foot_rotation(p, heading, a)
        return R, pos, R_pel, hip, ankle, R_f, heading, v_fwd, v_des

    def swing_world(self, tau, y, idx):
        """The commanded swing sole in the world: centre, axes, and the forward speed."""
        R, pos, _, _, ankle, R_f, _, v_fwd, v_des = self.swing_pose(tau, y, idx)
        centre = ankle + B.matvec(R_f, self.c_sole[idx])
        return R, pos, centre, B.matmul(R_f, self.R_sole[idx]), v_fwd, v_des

    def landing_sole(self, tau, y, idx):
        """The commanded swing sole in the body frame: its centre and axes."""
        R, pos, centre, R_s, _, _ = self.swing_world(tau, y, idx)
        Rt = B.transpose(R)
        return B.matvec(Rt, centre - pos), B.matmul(Rt, R_s)

    def landing_point(self, j: int, t_stop: float, y_end) -> np.ndarray:
        """Where step ``j``'s landing foot touches the floor (xy) when the law puts its sole
        there at the strike: the ellipsoid's support point in the direction of the floor."""
        _, _, centre, R_s, _, _ = self.swing_world(t_stop, y_end[None], np.array([j]))
        ph = self.starts[j].phase
        a2 = np.asarray(ph.body.foot(ph.landing).semi_axes, float) ** 2
        v = R_s[0].T @ np.array([0.0, 0.0, -1.0])
        u = a2 * v / math.sqrt(float(a2 @ (v * v)))
        return (centre[0] + R_s[0] @ u)[:2]

    def push_torque(self, tau, y, idx, R=None):
        """The push-off torque (N m) about the stance ankle's pitch axis: ``push_gain`` times the
        law's plantar flexion (:func:`reduced_model.control.laws.push_off_angle`). ``R``: the
        states' body orientations, if known."""
        if self.push_gain == 0.0:
            return np.zeros(len(idx))
        R, pos, R_pel, hip, com, vcom, heading, v_des = self._state(tau, y, idx, R)
        ch, sh = np.cos(heading), np.sin(heading)
        v_fwd = ch * vcom[:, 0] + sh * vcom[:, 1]
        return self.push_gain * laws.push_off_angle(self.p, tau, v_fwd, v_des)

    def applied_wrench(self, tau, y, R, idx):
        """The push-off as a pure torque about each step's stance ankle pitch axis."""
        push = self.push_torque(tau, y, idx, R)
        W = np.zeros((len(idx), 6))
        W[:, :3] = push[:, None] * self.axis[idx]
        return W, push

    def switch(self, j: int, t_stop: float, y_end):
        """The next strike after step ``j`` (:func:`reduced_model.control.switch.next_strike`)."""
        return next_strike(self, j, t_stop, y_end)


class HumanoidSwingLaw(SwingLaw):
    """The controller's laws on the reduced state of a humanoid
    (:class:`reduced_model.robots.humanoid.HumanoidModel`): :class:`SwingLaw`'s from the
    controller's hip points (``desc.hip_points()``, the leg's first joint), with the robot's
    sole-on-floor ankle height (``desc.h_ankle``), ``omega_0 = sqrt(g / z_com)`` of the reduced
    CoM and the minimum width beside the reduced stance ankle.

    Raises:
        ValueError: parameters other than the humanoid controller's (``swing_frame`` "world",
            ``capture_height`` "com").
    """

    def __init__(self, params, desc, legs, starts, *, lag_s: float, push_gain: float):
        self.p = params
        self.desc, self.legs, self.starts = desc, legs, list(starts)
        self.min_swing_s = params.min_swing_s
        self.lag_s = lag_s
        self.push_gain = push_gain
        self.h_ankle = desc.h_ankle
        hip = desc.hip_points()
        sw = ["left" if s.data.sgn > 0 else "right" for s in self.starts]
        # the start's lift is from (0, +-w/2, 0); the controller's is from the hip joint
        if params.swing_frame != "world" or params.capture_height != "com":
            raise ValueError(
                "the humanoids' reduced swing law follows their controller: swing_frame 'world' "
                f"and capture_height 'com', got {params.swing_frame!r}, {params.capture_height!r}"
            )
        self._stack_starts(
            self.starts,
            np.stack([hip[w] for w in sw]),
            np.stack(
                [s.data.lift + s.data.hip - hip[w] for s, w in zip(self.starts, sw, strict=True)]
            ),
        )
