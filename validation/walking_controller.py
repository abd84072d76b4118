"""A walking gait for the parametric MuJoCo biped (issue 6): the walker's design, the controller,
and the MuJoCo run with everything the reduced-model comparison needs.

The design (:class:`WalkerDesign`) is the one place where the walking biped's parameters live. It
differs from :func:`reduced_model.biped.parametric_biped`'s defaults in one respect: the torso is a
compact block whose centre of mass sits on the hip axis (a "hip mass", as in passive-dynamic
walkers). A walking torso has to turn relative to the stance leg by the angle the leg sweeps in a
step (a locked torso would pitch forward by that angle every step); with the torso's centre of mass
on the hip axis that turning moves no mass, so the locked-inertia model of Section IV-C is violated
only through the torso's own small rotational inertia (0.2 kg m^2, ~1 % of the body's inertia about
the contact) and the study isolates the swing leg (hypothesis 5).

Controller (:class:`GaitController`), a phase machine keyed on foot contacts:

* **Phases.** Stance on one foot; the swing foot's first floor contact after ``min_swing_s`` is the
  heel strike: the legs swap roles at that instant (hypothesis 1: the double stance is a moment).
* **Stance leg locked.** At heel strike the new stance leg's hip roll and yaw, knee and ankle are
  locked at their touch-down angles by stiff position servos (``lock_stiffness``; hypothesis 2 and
  the locked body of Section IV-C), so the torso rocks laterally with the stance leg on the curved
  foot. The knee's lock angle drifts towards ``knee_nominal`` at ``knee_rate`` (8 mrad per step, a
  slow shape change) so that the gait keeps its height.
* **Torso pitch** is held at zero by the stance hip's pitch motor (PD on the torso's world
  orientation, minus the torque the swing hip is exerting: SIMBICON's stance-hip rule, Yin et al.
  2007, restricted to pitch). ``torso_mode="full"`` holds roll and yaw too (the stance hip then
  is not locked).
* **Swing leg.** Position servos (gains: natural frequency ``swing_omega`` on each joint's own
  inertia) track the inverse kinematics of an ankle path in the pelvis frame: from lift-off towards
  the landing point, the leg shortened by ``clearance_m`` at mid-swing, back to its landing length
  (knee at ``knee_nominal``) and then lengthening slowly (``descend_m_s``); the sole level with a
  ``toe_up_rad`` toe-up for the heel strike. Because the target is a leg length, not a height,
  the foot comes down when the body's lateral rocking lowers that side of the pelvis.
* **Foot placement** (the stabiliser). Lateral, as Kuo (1999): the landing point is
  ``step_half_width_m`` beyond the centre of mass plus ``k_lateral`` times the capture-point offset
  ``v_y / omega_0`` (``omega_0 = sqrt(g / leg length)``). Sagittal, as Raibert:
  ``v_x T_swing / 2 + k_speed (v_x - v_des)`` ahead of the centre of mass, clamped to
  ``[step_ahead_min_m, step_ahead_max_m]``.
* **Push-off** (the energy input the paper proposes): from ``push_off_phase`` of the swing time
  until heel strike the stance ankle's lock angle plantar-flexes (toe down) at ``push_off_rate`` up
  to ``push_off_angle + k_push_off (v_des - v_x)`` (clipped to ``[0, push_off_max]``); the stiff
  ankle servo does the work (0.24 J per step measured, ``StepRecord.push_off_work_J``).

The step period is not imposed: the swing time only shapes the swing path; heel strike happens when
the body, rocking laterally on the curved stance foot (roll radius ``b^2/c``) and rolling heel to toe
on it (pitch radius ``a^2/c``), brings the swing foot down.

:func:`walk` runs MuJoCo from a start state, detects falls (stated, never hidden) and records per
step the measured pre- and post-impact states, the work of every joint's actuators and of the
contact, and, every few milliseconds, the stance foot's pose, twist and contact point, the swing
hip's wrench on the pelvis, the stance ankle's torque and push-off angle.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np
import pandas as pd

from mujoco_models import state as S
from mujoco_models.sim_model import SimModel
from mujoco_models.walker import (
    WalkerActuators,
    build_walker,
    joint_wrench_on_parent,
    set_servo_gains,
)
from reduced_model.biped import SIDES, BipedDescription, parametric_biped
from reduced_model.body import GRAVITY
from reduced_model.rolling import initial_state
from reduced_model.spatial import matrix_to_quat, quat_from_axis_angle

__all__ = [
    "WalkerDesign",
    "GaitParams",
    "GaitController",
    "ImpactSample",
    "StepRecord",
    "WalkRun",
    "walk",
    "start_state",
    "LEG_JOINTS",
]

#: Joint suffixes of one leg, in the description's order.
LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")


def _other(side: str) -> str:
    return "left" if side == "right" else "right"


@dataclass(frozen=True)
class WalkerDesign:
    """The walking biped: every physical parameter in one place (module docstring for why the torso
    is a hip mass). Lengths in m, masses in kg, inertias in kg m^2.

    ``foot_semi_axes`` (a, b, c) give the sole's radii of curvature at its lowest point, a^2/c in
    pitch (heel-to-toe rolling) and b^2/c in roll (lateral rocking). ``armature`` is the rotor
    inertia on every joint; ``profile`` the MuJoCo contact profile (``no_spin``: a sole has
    torsional friction, the reduced model then rolls without rotation about the floor normal,
    as in Section V).
    """

    total_mass: float = 40.0
    leg_mass_fraction: float = 0.3
    thigh_length: float = 0.375
    shank_length: float = 0.375
    hip_width: float = 0.2
    foot_semi_axes: tuple[float, float, float] = (0.12, 0.05, 0.03)
    ankle_height: float = 0.05
    foot_forward: float = 0.04
    torso_size: tuple[float, float, float] = (0.2, 0.25, 0.2)
    torso_com_height: float = 0.0
    armature: float = 0.01
    profile: str = "no_spin"

    def description(self) -> BipedDescription:
        return parametric_biped(
            total_mass=self.total_mass,
            leg_mass_fraction=self.leg_mass_fraction,
            thigh_length=self.thigh_length,
            shank_length=self.shank_length,
            hip_width=self.hip_width,
            foot_semi_axes=self.foot_semi_axes,
            ankle_height=self.ankle_height,
            foot_forward=self.foot_forward,
            torso_size=self.torso_size,
            torso_com_height=self.torso_com_height,
            name=f"walker_{100 * self.leg_mass_fraction:g}pct_legs",
        )

    @property
    def spin(self) -> str:
        """The reduced model's spin mode matching the MuJoCo contact profile."""
        from mujoco_models.profiles import get_profile

        return get_profile(self.profile).reduced_spin

    def with_leg_mass_fraction(self, fraction: float) -> WalkerDesign:
        if not 0.0 < fraction < 1.0:
            raise ValueError(f"leg mass fraction must lie strictly between 0 and 1, got {fraction}")
        return dataclasses.replace(self, leg_mass_fraction=float(fraction))


@dataclass(frozen=True)
class GaitParams:
    """Controller parameters (module docstring). Gains of the swing servos are natural frequencies
    (rad/s) and damping ratios applied to each joint's own inertia (the diagonal of MuJoCo's mass
    matrix at the neutral posture, armature included), so the same parameters fit every leg mass
    share; the locking servos are stiffnesses (N m/rad) because they hold the body's weight."""

    v_des: float = 0.5  # m/s, forward speed the push-off and the foot placement regulate
    heading_rad: float = 0.0
    swing_time_s: float = 0.38
    reach_fraction: float = 0.7  # share of the swing time in which the ankle reaches its target
    clearance_m: float = 0.05
    toe_up_rad: float = 0.08
    descend_m_s: float = 0.1
    min_swing_s: float = 0.15
    step_half_width_m: float = 0.05
    k_lateral: float = 1.0
    k_speed: float = 0.2
    step_ahead_min_m: float = -0.05  # the landing point is clamped to this band ahead of the CoM
    step_ahead_max_m: float = 0.2
    knee_nominal: float = 0.2
    knee_rate: float = 0.02  # rad/s
    swing_omega: float = 50.0
    swing_zeta: float = 1.0
    lock_stiffness: float = 20000.0
    lock_zeta: float = 1.0
    torso_kp: float = 1500.0
    torso_kd: float = 60.0
    push_off_phase: float = 0.6  # push-off starts after this share of the swing time
    push_off_clearance_m: float | None = None  # and (if given) once the swing ankle is this close
    push_off_angle: float = 0.005  # rad of plantar flexion at v = v_des
    k_push_off: float = 0.01  # rad per m/s of speed deficit
    push_off_max: float = 0.2  # rad
    push_off_rate: float = 0.1  # rad/s
    torque_limit: float = 300.0
    swing_frame: str = "pelvis"  # leg length in the pelvis frame, or ankle height in the world
    torso_mode: str = "pitch"  # "pitch": stance hip roll/yaw locked; "full": SIMBICON stance hip

    def replace(self, **changes) -> GaitParams:
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise ValueError(
                f"unknown gait parameter(s) {unknown}; valid: "
                f"{[f.name for f in dataclasses.fields(self)]}"
            )
        return dataclasses.replace(self, **changes)


# ----------------------------------------------------------------------------------------------
# small closed-form kinematics
# ----------------------------------------------------------------------------------------------


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def leg_ik(p_hip_ankle, R_pelvis_foot, l1: float, l2: float) -> tuple[float, ...]:
    """Joint angles (hip roll, hip pitch, knee, ankle pitch, ankle roll; hip yaw 0) that put the
    ankle at ``p_hip_ankle`` (pelvis frame, from the hip joint centre) with the foot orientation
    ``R_pelvis_foot``, for the joint order of :mod:`reduced_model.biped`
    (``Rx(roll) Ry(pitch)``, knee ``Ry``, ankle ``Ry(pitch) Rx(roll)``). An out-of-reach ankle is
    placed on the straight leg pointing at it."""
    p = np.asarray(p_hip_ankle, dtype=float)
    r = min(float(np.linalg.norm(p)), l1 + l2 - 1e-6)
    ck = (r * r - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    knee = math.acos(max(-1.0, min(1.0, ck)))
    roll = math.atan2(p[1], -p[2])
    uz = -math.hypot(p[1], p[2])
    ang_u = math.atan2(p[0], -uz)
    ang_v = math.atan2(-l2 * math.sin(knee), l1 + l2 * math.cos(knee))
    pitch = ang_v - ang_u
    Q = _rx(roll).T @ R_pelvis_foot
    a_roll = math.atan2(-Q[1, 2], Q[1, 1])
    beta = math.atan2(-Q[2, 0], Q[0, 0])
    return roll, pitch, knee, beta - pitch - knee, a_roll


def _smooth(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


# ----------------------------------------------------------------------------------------------
# controller
# ----------------------------------------------------------------------------------------------


class GaitController:
    """The phase machine and control law of the module docstring. Call :meth:`control` once per
    MuJoCo step (after ``mj_forward``); it writes ``data.ctrl`` and returns the touch-down foot when
    a heel strike happened at this instant, else ``None``."""

    def __init__(
        self,
        sim: SimModel,
        acts: WalkerActuators,
        desc: BipedDescription,
        params: GaitParams,
        stance: str,
    ):
        if stance not in SIDES:
            raise ValueError(f"stance foot must be one of {SIDES}, got {stance!r}")
        self.sim, self.acts, self.desc, self.p = sim, acts, desc, params
        m = sim.model
        self.m = m
        self.dt = float(m.opt.timestep)
        self.base = sim.base_id
        self.l1, self.l2 = desc.thigh_length, desc.shank_length
        self.h_ankle = desc.leg_length - self.l1 - self.l2
        self.idx = {j: acts.index(j) for j in acts.joints}
        self.side_idx = {side: {j: self.idx[f"{side}_{j}"] for j in LEG_JOINTS} for side in SIDES}
        d0 = sim.make_data()
        M = S.mass_matrix(sim, d0)
        self.J = np.array([M[v, v] for v in acts.qvel])
        self.foot_geom = {s: sim.foot_geom(s) for s in SIDES}
        self.foot_body = {s: sim.body_id(f"{s}_foot") for s in SIDES}
        self.floor_geom = sim.geom_id(sim.floor)
        self.upper_mass = desc.pelvis.mass + (desc.total_mass - desc.pelvis.mass) / 2.0
        self.omega0 = math.sqrt(GRAVITY / max(desc.leg_length, 0.3))
        self.R_heading = _rz(params.heading_rad)
        k = params.knee_nominal
        self.L_land = math.sqrt(self.l1**2 + self.l2**2 + 2 * self.l1 * self.l2 * math.cos(k))
        if params.swing_frame not in ("pelvis", "world"):
            raise ValueError(f"swing_frame must be 'pelvis' or 'world', got {params.swing_frame!r}")
        if params.torso_mode not in ("pitch", "full"):
            raise ValueError(f"torso_mode must be 'pitch' or 'full', got {params.torso_mode!r}")
        #: stance-leg joints locked by stiff servos at their touch-down angles
        self.locked = ("knee", "ankle_pitch", "ankle_roll") + (
            ("hip_yaw", "hip_roll") if params.torso_mode == "pitch" else ()
        )
        self.stance = stance
        self.t_strike = 0.0
        self.n_strikes = 0
        self.push_off = 0.0  # current push-off plantar flexion of the stance ankle (rad)
        self._t_law = 0.0
        self._t_po = 0.0
        self._start_phase(None)

    # --- helpers -------------------------------------------------------------------------------

    def _jidx(self, side: str, joint: str) -> int:
        return self.side_idx[side][joint]

    def _start_phase(self, data):
        st, sw = self.stance, _other(self.stance)
        self.lift = None
        self.hold = None
        if data is not None:
            q = data.qpos[self.acts.qpos]
            self.hold = {j: float(q[self._jidx(st, j)]) for j in self.locked}
        p = self.p
        kp = np.zeros(len(self.acts.joints))
        kv = np.zeros(len(self.acts.joints))
        for j in LEG_JOINTS:
            i = self._jidx(sw, j)
            kp[i] = self.J[i] * p.swing_omega**2
            kv[i] = 2.0 * p.swing_zeta * self.J[i] * p.swing_omega
        for j in self.locked:
            i = self._jidx(st, j)
            kp[i] = p.lock_stiffness
            # critical damping of the joint's own inertia, kept inside RK4's stability region
            kv[i] = min(
                2.0 * p.lock_zeta * math.sqrt(p.lock_stiffness * self.J[i]),
                0.5 * self.J[i] / self.dt,
            )
        self.kp, self.kv = kp, kv
        set_servo_gains(self.m, self.acts.servo, kp, kv)
        self.push_off = 0.0

    def _hip_axes(self, q, side: str) -> np.ndarray:
        """Columns: hip yaw, roll and pitch axes in the pelvis frame."""
        y = q[self._jidx(side, "hip_yaw")]
        r = q[self._jidx(side, "hip_roll")]
        cy, sy, cr, sr = math.cos(y), math.sin(y), math.cos(r), math.sin(r)
        return np.array([[0.0, cy, -sy * cr], [0.0, sy, cy * cr], [1.0, 0.0, sr]])

    def foot_touching(self, data, side: str) -> bool:
        g = self.foot_geom[side]
        for i in range(data.ncon):
            c = data.contact[i]
            if (c.geom[0] == g or c.geom[1] == g) and c.dist < 0:
                return True
        return False

    # --- the control law -----------------------------------------------------------------------

    def control(self, data, *, update: bool = True) -> str | None:
        """Detect a heel strike (every call) and, if ``update`` or at a strike, recompute the
        controls (targets and torques are held in between: MuJoCo's servos act continuously)."""
        p = self.p
        t = float(data.time)
        struck = None
        sw = _other(self.stance)
        if t - self.t_strike >= p.min_swing_s and self.foot_touching(data, sw):
            struck = sw
            self.stance, self.t_strike = sw, t
            self.n_strikes += 1
            self._start_phase(data)
        if update or struck is not None:
            self._law(data, t)
        return struck

    def _law(self, data, t: float) -> None:
        p, acts = self.p, self.acts
        st, sw = self.stance, _other(self.stance)
        sgn = 1.0 if sw == "left" else -1.0
        phi = t - self.t_strike
        q = data.qpos[acts.qpos]
        R = data.xmat[self.base].reshape(3, 3)
        w_world = R @ data.qvel[3:6]
        pel = data.xpos[self.base]
        com = data.subtree_com[self.base]
        mujoco.mj_subtreeVel(self.m, data)
        vcom = data.subtree_linvel[self.base]
        ctrl = data.ctrl
        target = q.copy()
        tau = np.zeros(len(acts.joints))

        # ---- swing foot: placement law, Cartesian ankle path, inverse kinematics
        ch, sh = math.cos(p.heading_rad), math.sin(p.heading_rad)
        v_fwd = ch * vcom[0] + sh * vcom[1]
        v_lat = -sh * vcom[0] + ch * vcom[1]
        fwd = v_fwd * p.swing_time_s / 2.0 + p.k_speed * (v_fwd - p.v_des)
        fwd = min(max(fwd, p.step_ahead_min_m), p.step_ahead_max_m)
        lat = sgn * p.step_half_width_m + p.k_lateral * v_lat / self.omega0
        land = np.array([com[0] + ch * fwd - sh * lat, com[1] + sh * fwd + ch * lat, self.h_ankle])
        hip = pel + R @ np.array([0.0, sgn * 0.5 * self.desc.hip_width, 0.0])
        if self.lift is None:  # ankle at lift-off, pelvis frame from the hip
            self.lift = R.T @ (data.xpos[self.foot_body[sw]] - hip)
        s = phi / p.swing_time_s
        a = _smooth(s / p.reach_fraction)
        p_land = R.T @ (land - hip)
        xy = self.lift[:2] + (p_land[:2] - self.lift[:2]) * a
        if p.swing_frame == "pelvis":
            # leg length in the pelvis frame: the foot comes down when the body rocks onto it
            L0 = float(np.linalg.norm(self.lift))
            L = (
                L0
                + (self.L_land - L0) * a
                - p.clearance_m * math.sin(math.pi * min(s, 1.0)) ** 2
                + p.descend_m_s * max(phi - p.swing_time_s, 0.0)
            )
            z = -math.sqrt(max(L * L - xy[0] ** 2 - xy[1] ** 2, 0.01))
            goal_p = np.array([xy[0], xy[1], z])
        else:
            z0 = (R @ self.lift + hip)[2]
            z = (
                self.h_ankle
                + (z0 - self.h_ankle) * (1.0 - a)
                + p.clearance_m * math.sin(math.pi * min(s, 1.0)) ** 2
                - p.descend_m_s * max(phi - p.swing_time_s, 0.0)
            )
            gw = R @ np.array([xy[0], xy[1], 0.0]) + hip
            goal_p = R.T @ (np.array([gw[0], gw[1], z]) - hip)
        R_foot = _rz(p.heading_rad) @ _ry(-p.toe_up_rad * a)
        angles = leg_ik(goal_p, R.T @ R_foot, self.l1, self.l2)
        for j, v in zip(
            ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll"), angles, strict=True
        ):
            target[self._jidx(sw, j)] = v
        yaw_torso = math.atan2(R[1, 0], R[0, 0])
        target[self._jidx(sw, "hip_yaw")] = p.heading_rad - yaw_torso

        # ---- stance leg locked; knee lock drifts to its nominal angle
        h = self.hold
        if h is None:
            self.hold = h = {j: float(q[self._jidx(st, j)]) for j in self.locked}
        step = p.knee_rate * max(t - self._t_law, 0.0)
        self._t_law = t
        h["knee"] += max(-step, min(step, p.knee_nominal - h["knee"]))
        for j, v in h.items():
            target[self._jidx(st, j)] = v

        # ---- push-off: the stance ankle's lock angle plantar-flexes (toe down) at a set rate
        i_ap = self._jidx(st, "ankle_pitch")
        clearance = data.xpos[self.foot_body[sw]][2] - self.h_ankle
        near = p.push_off_clearance_m is None or clearance < p.push_off_clearance_m
        if self.push_off > 0.0 or (s >= p.push_off_phase and near):
            amp = min(max(p.push_off_angle + p.k_push_off * (p.v_des - v_fwd), 0.0), p.push_off_max)
            self.push_off = min(self.push_off + p.push_off_rate * max(t - self._t_po, 0.0), amp)
            target[i_ap] += self.push_off
        self._t_po = t
        # ---- torso through the stance hip (servo gains 0 on the joints it drives)
        # attitude error: vee of the skew part of R R_d^T (= sin(angle) axis, world frame)
        Re = R @ self.R_heading.T
        e = 0.5 * np.array([Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1]])
        tau_t_world = -p.torso_kp * e - p.torso_kd * w_world
        # torque the swing hip exerts on its thigh (servo + motor), pelvis frame
        i_sw = [self._jidx(sw, j) for j in ("hip_yaw", "hip_roll", "hip_pitch")]
        i_st = [self._jidx(st, j) for j in ("hip_yaw", "hip_roll", "hip_pitch")]
        f_sw = np.array(
            [self.kp[i] * (target[i] - q[i]) - self.kv[i] * data.qvel[acts.qvel[i]] for i in i_sw]
        )
        A_st = self._hip_axes(q, st)
        if p.torso_mode == "full":
            # SIMBICON: all three stance-hip torques; plus the moment of the weight carried at the
            # stance hip about the torso's centre of mass (on the hip axis)
            hip_st = np.array([0.0, -sgn * 0.5 * self.desc.hip_width, 0.0])
            g_b = self.upper_mass * GRAVITY * R[2]  # (0, 0, m g) in the pelvis frame
            tau_t = R.T @ tau_t_world - np.array(
                [
                    hip_st[1] * g_b[2] - hip_st[2] * g_b[1],
                    hip_st[2] * g_b[0] - hip_st[0] * g_b[2],
                    hip_st[0] * g_b[1] - hip_st[1] * g_b[0],
                ]
            )
            tsw = self._hip_axes(q, sw) @ f_sw
            tst = np.linalg.solve(A_st, -tau_t - tsw)
            for i, v in zip(i_st, tst, strict=True):
                tau[i] = v
                target[i] = q[i]
        else:
            # pitch only, about the stance hip's pitch axis; the swing hip's pitch torque is
            # cancelled (the two pitch axes are parallel at zero hip roll)
            i = i_st[2]
            tau[i] = -float((R @ A_st[:, 2]) @ tau_t_world) - f_sw[2]
            target[i] = q[i]

        np.clip(tau, -p.torque_limit, p.torque_limit, out=tau)
        ctrl[acts.motor] = tau
        ctrl[acts.servo] = target


# ----------------------------------------------------------------------------------------------
# runs and records
# ----------------------------------------------------------------------------------------------


@dataclass
class ImpactSample:
    """MuJoCo's state at one instant around a heel strike (full ``qpos``/``qvel`` and readouts)."""

    t: float
    qpos: np.ndarray
    qvel: np.ndarray
    kinetic_J: float
    potential_J: float
    com: np.ndarray
    vcom: np.ndarray


@dataclass
class StepRecord:
    """Step ``k``: stance on ``stance`` from heel strike ``k`` (at ``t_strike``) to the next one.

    ``pre`` is the last MuJoCo state before the strike's contact appeared, ``post`` the state
    ``post_window_s`` after it (MuJoCo's impact is soft; the window is two to three contact time
    constants). ``q_strike`` are the joint angles at ``pre`` (the configuration of impact).
    ``samples`` is a table of the stance phase (see :func:`walk`).
    """

    index: int
    stance: str
    t_strike: float
    pre: ImpactSample
    post: ImpactSample | None = None
    q_strike: dict = field(default_factory=dict)
    contact_strike: np.ndarray | None = None
    t_end: float | None = None
    double_support_s: float | None = None
    samples: pd.DataFrame | None = None
    push_off_work_J: float = 0.0
    joint_work: np.ndarray = field(default_factory=lambda: np.zeros(12))  # J, per joint
    contact_work_J: float = 0.0

    @property
    def duration(self) -> float | None:
        return None if self.t_end is None else self.t_end - self.t_strike


@dataclass
class WalkRun:
    """A MuJoCo walking run: the model, the per-step records and why it stopped."""

    design: WalkerDesign
    params: GaitParams
    sim: SimModel
    acts: WalkerActuators
    steps: list[StepRecord]
    stop_reason: str
    message: str
    t_end: float
    trajectory: pd.DataFrame
    wall_s: float

    @property
    def fell(self) -> bool:
        return self.stop_reason.startswith("fall")

    @property
    def completed_steps(self) -> list[StepRecord]:
        """Steps that ended with the next heel strike."""
        return [s for s in self.steps if s.t_end is not None]

    @staticmethod
    def _stance_balance(s: StepRecord, skip_s: float = 0.005) -> float:
        """Energy balance over the stance phase without its impact (from ``skip_s`` after the heel
        strike to the last sample): change of MuJoCo's energy minus the work of the actuators and
        of the contact forces. Across the impact itself the trapezoid rule on 0.5 ms samples
        cannot resolve the contact power, so it is left out."""
        smp = s.samples
        if smp is None or len(smp) < 3:
            return float("nan")
        sel = smp[smp["t_s"] >= s.t_strike + skip_s]
        if len(sel) < 2:
            return float("nan")
        a, b = sel.iloc[0], sel.iloc[-1]
        return float(
            (b["energy_raw_J"] - a["energy_raw_J"])
            - (b["work_actuators_J"] - a["work_actuators_J"])
            - (b["work_contact_J"] - a["work_contact_J"])
        )

    def _work_groups(self, s: StepRecord) -> dict:
        out = {}
        for role, side in (("stance", s.stance), ("swing", _other(s.stance))):
            for grp, joints in (
                ("hip", ("hip_yaw", "hip_roll", "hip_pitch")),
                ("knee", ("knee",)),
                ("ankle", ("ankle_pitch", "ankle_roll")),
            ):
                out[f"work_{role}_{grp}_J"] = float(
                    sum(s.joint_work[self.acts.index(f"{side}_{j}")] for j in joints)
                )
        return out

    def step_table(self) -> pd.DataFrame:
        """Per-step measurements: period, length, width, heading, speed, energies."""
        rows = []
        for s in self.completed_steps:
            nxt = self.steps[s.index + 1]
            c0, c1 = s.contact_strike, nxt.contact_strike
            d = c1 - c0
            psi = self.params.heading_rad
            rows.append(
                {
                    "step": s.index,
                    "stance": s.stance,
                    "t_strike_s": s.t_strike,
                    "period_s": s.duration,
                    "step_length_m": math.cos(psi) * d[0] + math.sin(psi) * d[1],
                    "step_width_m": abs(-math.sin(psi) * d[0] + math.cos(psi) * d[1]),
                    "contact_x_m": c0[0],
                    "contact_y_m": c0[1],
                    "speed_m_s": float(np.hypot(*(nxt.pre.com - s.pre.com)[:2])) / s.duration,
                    "heading_deg": float(np.degrees(np.arctan2(*(nxt.pre.com - s.pre.com)[1::-1]))),
                    "double_support_ms": np.nan
                    if s.double_support_s is None
                    else 1e3 * s.double_support_s,
                    "stance_contact_lost_ms": 1e3
                    * float(
                        np.isnan(s.samples["contact_x_m"]).sum()
                        * (s.samples["t_s"].diff().median())
                    ),
                    "push_off_work_J": s.push_off_work_J,
                    **self._work_groups(s),
                    "contact_work_J": s.contact_work_J,
                    "energy_balance_residual_J": self._stance_balance(s),
                    "energy_pre_J": s.pre.kinetic_J + s.pre.potential_J,
                    "kinetic_pre_J": s.pre.kinetic_J,
                }
            )
        return pd.DataFrame(rows)


def _impact_sample(sim: SimModel, data) -> ImpactSample:
    mujoco.mj_subtreeVel(sim.model, data)
    return ImpactSample(
        t=float(data.time),
        qpos=data.qpos.copy(),
        qvel=data.qvel.copy(),
        kinetic_J=float(data.energy[1]),
        potential_J=S.potential_energy(sim, data, correct_penetration=True),
        com=data.subtree_com[sim.base_id].copy(),
        vcom=data.subtree_linvel[sim.base_id].copy(),
    )


def start_state(
    sim: SimModel,
    data,
    desc: BipedDescription,
    *,
    stance: str = "right",
    lateral_rate: float = 0.3,
    forward_rate: float = 0.44,
) -> None:
    """Put the walker just after a heel strike of its ``stance`` foot, close to the gait's own
    heel-strike posture (stance leg 0.12 rad forward, knees at 0.2 rad, sole 0.02 rad toe-up; the
    trailing leg behind with its foot lifted), rolling without slip on the stance foot with world
    angular velocity ``(+-lateral_rate, forward_rate, 0)`` rad/s: the lateral part rocks the body
    towards the stance foot (the sign is mirrored for the left foot)."""
    q0 = dict.fromkeys(desc.joint_names, 0.0)
    q0[f"{stance}_hip_pitch"] = -0.12
    q0[f"{stance}_knee"] = 0.2
    q0[f"{stance}_ankle_pitch"] = -0.1
    sw = _other(stance)
    q0[f"{sw}_hip_pitch"] = 0.05
    q0[f"{sw}_knee"] = 0.35
    q0[f"{sw}_ankle_pitch"] = -0.25
    body = desc.locked_body(q0, "pelvis")
    spin = sim.profile.reduced_spin
    w = np.array([lateral_rate if stance == "right" else -lateral_rate, forward_rate, 0.0])
    sgn = -1.0 if stance == "right" else 1.0  # the stance side's y sign
    y0 = initial_state(
        body,
        stance,
        quat_from_axis_angle([1.0, 0.0, 0.0], 0.0),
        w,
        spin=spin,
        contact=[0.0, sgn * 0.5 * desc.hip_width],
    )
    y0[6] -= 1e-6  # pressed 1 um into the floor, so that the contact exists from the start
    S.set_state_from_rolling(
        sim, data, y0, stance, spin, body=body, q={n: q0[n] for n in sim.joints}
    )


def walk(
    design: WalkerDesign | None = None,
    params: GaitParams | None = None,
    *,
    steps: int = 20,
    max_time: float | None = None,
    stance: str = "right",
    lateral_rate: float = 0.3,
    forward_rate: float = 0.44,
    sample_every: int = 4,
    control_every: int = 2,
    post_window_s: float = 0.003,
    frame_callback: Callable[[SimModel, mujoco.MjData], None] | None = None,
    frame_every_s: float | None = None,
) -> WalkRun:
    """Walk ``steps`` steps (heel strikes after the start) in MuJoCo, or until a fall.

    A fall (stop reason ``fall:<why>``) is: pelvis below 60 % of the leg length, torso tilted more
    than 0.6 rad, a step longer than 1.5 s, a non-finite state or a MuJoCo warning. ``samples`` of
    every step are taken every ``sample_every`` MuJoCo steps: time, the stance foot's pose
    (position, quaternion) and twist ``T_f0_f`` (paper convention, foot frame), its contact point
    on the floor and normal force, the CoM, the swing hip's wrench on the pelvis about the stance
    foot frame's origin (world axes) and the push-off torque.
    """
    design = design or WalkerDesign()
    params = params or GaitParams()
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    t_wall = time.perf_counter()
    desc = design.description()
    sim, acts = build_walker(desc, profile=design.profile, armature=design.armature)
    m = sim.model
    data = mujoco.MjData(m)
    start_state(
        sim, data, desc, stance=stance, lateral_rate=lateral_rate, forward_rate=forward_rate
    )
    ctl = GaitController(sim, acts, desc, params, stance)
    dt = float(m.opt.timestep)
    max_time = max_time if max_time is not None else 1.0 + 1.5 * steps
    n_max = int(round(max_time / dt))
    foot_body = {s: sim.body_id(f"{s}_foot") for s in SIDES}
    thigh_body = {s: f"{s}_thigh" for s in SIDES}
    mujoco.mj_forward(m, data)
    step0 = StepRecord(0, stance, 0.0, _impact_sample(sim, data))
    step0.contact_strike = S.foot_contact(sim, data, stance).point_floor.copy()
    step0.q_strike = S.joint_positions(sim, data)
    recs: list[StepRecord] = [step0]
    rows: list[dict] = []
    traj: list[tuple] = []
    prev_q, prev_v, prev_t = data.qpos.copy(), data.qvel.copy(), float(data.time)
    pending_post: StepRecord | None = None
    reason, message = "max_time", f"reached {max_time:.2f} s before {steps} steps"
    warn0 = np.array([w.number for w in data.warning])
    nominal_h = desc.leg_length
    next_frame = 0.0
    po_work = 0.0
    for k in range(n_max):
        struck = ctl.control(data, update=k % control_every == 0)
        if struck is not None:
            cur = recs[-1]
            cur.t_end = float(data.time)
            cur.samples = pd.DataFrame(rows)
            cur.push_off_work_J = po_work
            rows, po_work = [], 0.0
            # the pre-impact state: the last MuJoCo state before the new contact appeared
            d_pre = mujoco.MjData(m)
            d_pre.qpos[:], d_pre.qvel[:], d_pre.time = prev_q, prev_v, prev_t
            mujoco.mj_forward(m, d_pre)
            rec = StepRecord(len(recs), struck, float(data.time), _impact_sample(sim, d_pre))
            rec.q_strike = S.joint_positions(sim, d_pre)
            rec.contact_strike = S.foot_contact(sim, data, struck).point_floor.copy()
            recs.append(rec)
            pending_post = rec
            if len(recs) > steps:
                reason, message = "steps", f"walked {steps} steps"
                break
        if pending_post is not None and data.time >= pending_post.t_strike + post_window_s - 1e-12:
            pending_post.post = _impact_sample(sim, data)
            pending_post = None
        cur = recs[-1]
        if cur.index > 0 and cur.double_support_s is None and data.time > cur.t_strike:
            if not ctl.foot_touching(data, _other(cur.stance)):
                cur.double_support_s = float(data.time) - cur.t_strike
        if k % sample_every == 0:
            st = ctl.stance
            fb = foot_body[st]
            H = S.body_pose(sim, data, f"{st}_foot")
            T = S.body_twist(sim, data, f"{st}_foot")
            c = S.foot_contact(sim, data, st)
            W = joint_wrench_on_parent(sim, data, thigh_body[_other(st)], data.xpos[fb])
            row = {
                "t_s": float(data.time),
                "foot_x_m": H[0, 3],
                "foot_y_m": H[1, 3],
                "foot_z_m": H[2, 3],
            }
            row.update(
                dict(
                    zip(
                        ("foot_qw", "foot_qx", "foot_qy", "foot_qz"),
                        matrix_to_quat(H[:3, :3]),
                        strict=True,
                    )
                )
            )
            row.update(
                {f"T_{n}": v for n, v in zip(("wx", "wy", "wz", "vx", "vy", "vz"), T, strict=True)}
            )
            row["contact_x_m"] = np.nan if c is None else c.point_floor[0]
            row["contact_y_m"] = np.nan if c is None else c.point_floor[1]
            row["normal_force_N"] = 0.0 if c is None else c.normal_force
            row.update(
                {
                    f"W_hip_{n}": v
                    for n, v in zip(("tx", "ty", "tz", "fx", "fy", "fz"), W, strict=True)
                }
            )
            i_ap = acts.index(f"{st}_ankle_pitch")
            row["push_off_rad"] = ctl.push_off
            row["ankle_torque_Nm"] = float(
                data.actuator_force[acts.servo[i_ap]] + data.actuator_force[acts.motor[i_ap]]
            )
            row["kinetic_J"] = float(data.energy[1])
            row["energy_raw_J"] = float(data.energy[0] + data.energy[1])
            row["work_actuators_J"] = float(np.sum(recs[-1].joint_work))
            row["work_contact_J"] = recs[-1].contact_work_J
            row.update(
                {f"com_{a}_m": data.subtree_com[sim.base_id][i] for i, a in enumerate("xyz")}
            )
            rows.append(row)
            traj.append(
                (float(data.time), *data.xpos[sim.base_id], *data.subtree_com[sim.base_id], st)
            )
        if frame_callback is not None and frame_every_s is not None and data.time >= next_frame:
            frame_callback(sim, data)
            next_frame += frame_every_s
        prev_q[:], prev_v[:], prev_t = data.qpos, data.qvel, float(data.time)
        # work bookkeeping (trapezoid over the step with this step's controls): per actuated joint
        # and of the constraint (contact) forces; forces with the new controls need mj_forward
        mujoco.mj_forward(m, data)
        p0 = (data.actuator_force[acts.motor] + data.actuator_force[acts.servo]) * data.qvel[
            acts.qvel
        ]
        c0 = float(data.qfrc_constraint @ data.qvel)
        pushing = ctl.push_off > 0.0
        mujoco.mj_step(m, data)
        mujoco.mj_forward(m, data)
        p1 = (data.actuator_force[acts.motor] + data.actuator_force[acts.servo]) * data.qvel[
            acts.qvel
        ]
        dw = 0.5 * dt * (p0 + p1)
        cur = recs[-1]
        cur.joint_work += dw
        cur.contact_work_J += 0.5 * dt * (c0 + float(data.qfrc_constraint @ data.qvel))
        if pushing:
            po_work += float(dw[acts.index(f"{ctl.stance}_ankle_pitch")])
        if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            reason, message = "fall:non_finite_state", f"non-finite state at t = {data.time:.4f} s"
            break
        warn = warn0 if k % 100 else np.array([w.number for w in data.warning])
        if np.any(warn > warn0):
            name = mujoco.mjtWarning(int(np.argmax(warn > warn0))).name
            reason, message = (
                f"fall:mujoco_warning:{name}",
                f"MuJoCo warning {name} at t = {data.time:.4f} s",
            )
            break
        z = data.xpos[sim.base_id][2]
        Rb = data.xmat[sim.base_id].reshape(3, 3)
        tilt = math.acos(max(-1.0, min(1.0, Rb[2, 2])))
        if z < 0.6 * nominal_h:
            reason, message = (
                "fall:pelvis_low",
                (f"pelvis at {z:.3f} m (below 60 % of the leg length) at t = {data.time:.3f} s"),
            )
            break
        if tilt > 0.6:
            reason, message = (
                "fall:torso_tilt",
                f"torso tilted {tilt:.2f} rad at t = {data.time:.3f} s",
            )
            break
        if data.time - ctl.t_strike > 1.5:
            reason, message = (
                "fall:no_heel_strike",
                (f"no heel strike for 1.5 s after t = {ctl.t_strike:.3f} s"),
            )
            break
    if recs[-1].samples is None:
        recs[-1].samples = pd.DataFrame(rows)
    trajectory = pd.DataFrame(
        traj,
        columns=[
            "t_s",
            "pelvis_x_m",
            "pelvis_y_m",
            "pelvis_z_m",
            "com_x_m",
            "com_y_m",
            "com_z_m",
            "stance",
        ],
    )
    return WalkRun(
        design,
        params,
        sim,
        acts,
        recs,
        reason,
        message,
        float(data.time),
        trajectory,
        time.perf_counter() - t_wall,
    )
