"""Section IV on a walking biped: the MuJoCo gait of :mod:`validation.walking_controller` against
the reduced model (Theorem 1 rolling, Eq. 27 impacts, foot switch, push-off as a wrench), the gait
geometry of Section IV-A (Eq. 29-31) and the fidelity study over the legs' share of the mass.

The reduced model of step ``k`` (stance foot ``s``, from heel strike ``k`` to heel strike ``k+1``)
    * **Body.** The biped locked at MuJoCo's configuration of impact ``q_k`` (joint angles just
      before heel strike ``k``), described in the frame of the stance foot segment (the body that
      rolls): ``desc.locked_body(q_k, "{s}_foot")``. Its second foot, the one that ends the step, is
      the swing foot at its landing pose ``q_{k+1}`` relative to the stance foot (the controller puts
      it there; the reduced model has no swing leg).
    * **Impact** (Eq. 27-28). The locked inertia at ``q_k``, the constraint ``A11`` of the new
      contact point (plus the no-spin row), applied to the pre-impact twist (below), in the new
      stance foot frame. Hypothesis 2 says the joints are locked at the impact; MuJoCo's swing leg
      still moves then, and its share of the kinetic energy is reported.
    * **Rolling** (Theorem 1, Eq. 36), without spin about the floor normal (the ``no_spin`` profile:
      the sole has torsional friction), until the landing foot reaches the floor.
    * **Push-off** as an external wrench (Section IV-C: "include ankle actuation ... as part of the
      external wrench W"): a pure torque about the stance ankle's pitch axis equal to the rise of
      MuJoCo's stance-ankle torque since push-off began (:data:`PUSH_OFF_MODELS`).
    * **Swing leg.** ``not compensated``: the paper's hypothesis 5 as written, the swing leg rides
      along, locked at ``q_k``. ``compensated``: the rolling body is the locked *rest* (torso and
      stance leg, the swing leg's mass removed) and it receives, as an applied wrench, the wrench
      the swing leg exerts on the pelvis through the hip, measured in MuJoCo (``cfrc_int``; it
      contains the swing leg's weight and the reaction of its acceleration).

Modes
    * ``one_step``: every step starts from MuJoCo's measured pre-impact state of that step.
    * ``free``: only the first compared step does; afterwards the reduced model's own predicted
      pre-impact state is used (the rolling body's twist carried across the re-locking at
      ``q_{k+1}``, which is where the impact happens).
      The configurations ``q_k`` still come from MuJoCo (the controller's foot placement is not
      part of the reduced model).

MuJoCo's soft impact (for the measured side)
    ``pre``: the last MuJoCo state before the new foot's contact appears; ``post``: 3 ms after it
    (three contact time constants of the ``no_spin`` profile, whose impact settles in ~2 ms).
    A multibody biped has no single twist, so both sides are compared through momenta: the
    pre-impact twist fed to Eq. 27 is the locked twist with MuJoCo's total momentum,
    ``T_- = I^-1 P_-`` (one-step mode), and MuJoCo's post-impact rolling velocity is its momentum
    projected on the rolling twists about the new contact, ``w = (X^T I X)^-1 X^T P_+`` (Eq. 35;
    the light stance foot rings on its ankle servo for ~10 ms, so its own angular velocity is not
    the rolling axis). Energy lost at impact: ``(KE + PE)(pre) - (KE + PE)(post)`` (all of it), and
    the same for the locked-equivalent motion, ``P^T I^-1 P / 2 + m g z``, which is what Eq. 27
    predicts when the joints do not move (hypothesis 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from mujoco_models import state as S
from reduced_model.biped import BipedDescription
from reduced_model.body import RigidBody
from reduced_model.gait import gait_geometry
from reduced_model.hybrid import strike_constraint
from reduced_model.impact import ContactRows, locked_impact
from reduced_model.inertia import locked_inertia
from reduced_model.rolling import (
    StopReason,
    initial_state,
    n_rolling_dofs,
    rolling_terms,
    twist_basis,
)
from reduced_model.spatial import Ad, inverse_pose, quat_to_matrix

from .metrics import discrete_frechet
from .walking_controller import StepRecord, WalkRun

__all__ = [
    "PUSH_OFF_MODELS",
    "COMPENSATION",
    "step_bodies",
    "StepPrediction",
    "predict_steps",
    "predict_variants",
    "Variant",
    "StepTask",
    "integrate_steps",
    "comparison_table",
    "geometry_table",
    "walking_section",
]

#: How the reduced model represents MuJoCo's push-off: ``ankle_torque`` applies the rise of the
#: stance ankle torque to the locked body about the ankle axis with the sign it acts on the foot
#: (plantar flexion; the floor takes the reaction, the paper's reading); ``reaction`` with the sign
#: it acts on the shank; ``none`` leaves it out.
PUSH_OFF_MODELS = ("ankle_torque", "reaction", "none")

#: ``False``: swing leg locked into the body at ``q_k`` (hypothesis 5 as written). ``True``: the
#: locked rest plus the measured wrench of the swing leg on the pelvis.
COMPENSATION = (False, True)


def _other(side: str) -> str:
    return "left" if side == "right" else "right"


# ----------------------------------------------------------------------------------------------
# the reduced model's bodies for one step
# ----------------------------------------------------------------------------------------------


def step_bodies(desc: BipedDescription, q_k, q_next, stance: str) -> tuple[RigidBody, RigidBody]:
    """The two rolling bodies of step ``k``, in the stance foot segment frame.

    ``full``: Eq. (2) over every segment at ``q_k``. ``rest``: Eq. (2) over every segment except the
    swing leg's (thigh, shank, foot). Both carry the stance sole at ``q_k`` and the swing sole at its
    landing pose ``q_next`` (what ends the step)."""
    frame = f"{stance}_foot"
    sw = _other(stance)
    poses = desc.segment_poses(q_k)
    H_j = poses[frame]
    feet_k = desc.locked_body(q_k, frame).feet
    feet_next = desc.locked_body(q_next, frame).feet
    feet = {stance: feet_k[stance], sw: feet_next[sw]}
    bodies = []
    for keep in (lambda name: True, lambda name: not name.startswith(f"{sw}_")):
        segs = [sg for sg in desc.segments() if keep(sg.name)]
        I = locked_inertia(
            [sg.body.inertia for sg in segs], [inverse_pose(poses[sg.name]) @ H_j for sg in segs]
        )
        bodies.append(RigidBody.from_spatial_inertia(I, feet, f"{desc.name}_{stance}_stance"))
    return bodies[0], bodies[1]


def _ankle_pitch_axis_in_foot(q_roll: float) -> np.ndarray:
    """The ankle pitch axis in the foot frame: the foot is ``Ry(pitch) Rx(roll)`` of the shank, so
    the pitch axis (``y`` before the roll) is ``Rx(roll)^T e_y``."""
    c, s = math.cos(q_roll), math.sin(q_roll)
    return np.array([0.0, c, -s])


# ----------------------------------------------------------------------------------------------
# MuJoCo readout at recorded instants
# ----------------------------------------------------------------------------------------------


class _Reader:
    """Sets a scratch MjData to recorded states and reads foot frames in paper conventions."""

    def __init__(self, run: WalkRun):
        self.sim = run.sim
        self.data = mujoco.MjData(run.sim.model)

    def load(self, qpos, qvel):
        self.data.qpos[:], self.data.qvel[:] = qpos, qvel
        mujoco.mj_forward(self.sim.model, self.data)
        return self

    def foot(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """``(H_f0, T_f0_f)`` of the foot segment frame."""
        return (
            S.body_pose(self.sim, self.data, f"{side}_foot"),
            S.body_twist(self.sim, self.data, f"{side}_foot"),
        )


# ----------------------------------------------------------------------------------------------
# predictions
# ----------------------------------------------------------------------------------------------


@dataclass
class StepPrediction:
    """The reduced model's step ``k`` and MuJoCo's measurement of it."""

    index: int
    stance: str
    t_strike: float
    status: str  # the rolling's stop reason ("foot_strike:<foot>" = the step ended normally)
    t_step_pred: float  # s, heel strike k to the predicted heel strike k+1 (nan if none)
    t_step_mj: float
    w_plus_pred: np.ndarray  # world, rad/s, rolling axis after impact k (Eq. 27-28)
    w_plus_mj: np.ndarray
    vcom_plus_pred: np.ndarray
    vcom_plus_mj: np.ndarray
    energy_lost_pred_J: float
    energy_lost_mj_J: float
    energy_lost_mj_locked_J: float  # the same with MuJoCo's momenta on the locked inertia
    relative_ke_share: float  # share of MuJoCo's pre-impact KE not in the locked motion
    trail_pred: np.ndarray  # (n, 3): t, x, y
    trail_mj: np.ndarray
    contact_pred: np.ndarray  # contact point at impact k (floor xy)
    contact_mj: np.ndarray
    y_end: np.ndarray | None  # predicted state at the predicted strike
    push_off_work_pred_J: float = 0.0
    push_off_work_mj_J: float = 0.0

    def errors(self) -> dict:
        t_c = min(self.trail_pred[-1, 0], self.trail_mj[-1, 0])
        tt = self.trail_pred[self.trail_pred[:, 0] <= t_c + 1e-12, 0]
        tm = self.trail_mj[np.isfinite(self.trail_mj[:, 1])]
        if len(tt) >= 2 and len(tm) >= 2:
            xm = np.interp(tt, tm[:, 0], tm[:, 1])
            ym = np.interp(tt, tm[:, 0], tm[:, 2])
            xp = np.interp(tt, self.trail_pred[:, 0], self.trail_pred[:, 1])
            yp = np.interp(tt, self.trail_pred[:, 0], self.trail_pred[:, 2])
            e = np.hypot(xp - xm, yp - ym)
            trail_rms, trail_max = float(np.sqrt(np.mean(e**2))), float(e.max())
            # the discrete Frechet distance is O(n m) in Python: on at most ~80 points per trail
            sp = self.trail_pred[:: max(1, len(self.trail_pred) // 80), 1:]
            sm = tm[:: max(1, len(tm) // 80), 1:]
            frechet = discrete_frechet(sp, sm)
        else:
            trail_rms = trail_max = frechet = float("nan")
        dE = self.energy_lost_pred_J - self.energy_lost_mj_J
        return {
            "trail_rms_mm": 1e3 * trail_rms,
            "trail_max_mm": 1e3 * trail_max,
            "trail_frechet_mm": 1e3 * frechet,
            "trail_length_mj_mm": 1e3 * float(np.sum(np.hypot(*np.diff(tm[:, 1:], axis=0).T)))
            if len(tm) >= 2
            else float("nan"),
            "w_plus_err_rad_s": float(np.linalg.norm(self.w_plus_pred - self.w_plus_mj)),
            "w_plus_rel_err": float(
                np.linalg.norm(self.w_plus_pred - self.w_plus_mj)
                / max(np.linalg.norm(self.w_plus_mj), 1e-12)
            ),
            "vcom_plus_err_m_s": float(np.linalg.norm(self.vcom_plus_pred - self.vcom_plus_mj)),
            "energy_lost_pred_J": self.energy_lost_pred_J,
            "energy_lost_mj_J": self.energy_lost_mj_J,
            "energy_lost_mj_locked_J": self.energy_lost_mj_locked_J,
            "energy_lost_err_J": dE,
            "step_time_pred_s": self.t_step_pred,
            "step_time_mj_s": self.t_step_mj,
            "step_time_err_s": self.t_step_pred - self.t_step_mj,
            "contact_err_mm": 1e3 * float(np.linalg.norm(self.contact_pred - self.contact_mj)),
            "relative_ke_share": self.relative_ke_share,
            "push_off_work_pred_J": self.push_off_work_pred_J,
            "push_off_work_mj_J": self.push_off_work_mj_J,
        }


# ----------------------------------------------------------------------------------------------
# batched fixed-step integration of Theorem 1 with a landing-foot event
# ----------------------------------------------------------------------------------------------


@dataclass
class StepTask:
    """One reduced-model step to integrate: the rolling body (stance foot frame), its initial
    state, the landing foot, and the applied wrench as tables on a uniform time grid from the heel
    strike (``wrench_dt``): ``push`` (n,) the push-off torque about ``axis`` (body frame) and
    ``hip_world`` (n, 6) a wrench in world axes about the body origin (the compensation)."""

    body: RigidBody
    stance: str
    landing: str
    y0: np.ndarray
    t0: float
    push: np.ndarray
    axis: np.ndarray
    hip_world: np.ndarray
    wrench_dt: float


@dataclass
class TaskResult:
    status: str
    t_stop: float  # relative to the task's t0
    y_end: np.ndarray | None
    trail: np.ndarray  # (n, 3): t (absolute), contact x, y
    push_off_work_J: float


def integrate_steps(
    tasks: list[StepTask],
    *,
    spin: str,
    dt: float = 2e-3,
    t_max: float = 1.2,
    max_lean_deg: float = 60.0,
    g: float = 9.81,
) -> list[TaskResult]:
    """Integrate Theorem 1 (Eq. 36, :func:`reduced_model.rolling.rolling_terms`) for a batch of
    steps with classical RK4 at a fixed step ``dt``, each with its own locked inertia and applied
    wrench, until its landing foot reaches the floor (the crossing is refined by secant steps to
    ~1e-9 m), the contact leaves the usable surface, the floor would pull (lift-off), the body
    leans more than ``max_lean_deg`` or ``t_max`` passes. The stance sole must be the same for all
    tasks (it is: every stance foot frame carries the same sole). Checked against the adaptive
    reference :func:`reduced_model.rolling.simulate_rolling` in ``tests/test_walking.py``."""
    if not tasks:
        return []
    from reduced_model import _batch as B
    from reduced_model.rolling import contact_wrench, rolling_rhs

    k = n_rolling_dofs(spin)
    foot = tasks[0].body.foot(tasks[0].stance)
    for t in tasks:
        f = t.body.foot(t.stance)
        if not (
            np.allclose(f.semi_axes, foot.semi_axes)
            and np.allclose(f.center, foot.center)
            and np.allclose(f.R_fb, foot.R_fb)
        ):
            raise ValueError(
                "integrate_steps needs the same stance sole in every task's body frame"
            )
    N = len(tasks)
    I = np.stack([t.body.inertia for t in tasks])
    mass = np.array([t.body.mass for t in tasks])
    com = np.stack([t.body.com for t in tasks])
    land = [t.body.foot(t.landing) for t in tasks]
    a2 = np.stack([lf.semi_axes**2 for lf in land])
    Lc = np.stack([lf.center for lf in land])
    LQ = np.stack([lf.R_fb for lf in land])
    n_w = max(len(t.push) for t in tasks)
    push = np.stack([np.pad(t.push, (0, n_w - len(t.push)), mode="edge") for t in tasks])
    hipw = np.stack(
        [np.pad(t.hip_world, ((0, n_w - len(t.hip_world)), (0, 0)), mode="edge") for t in tasks]
    )
    axis = np.stack([t.axis for t in tasks])
    wdt = tasks[0].wrench_dt
    cos_lean = math.cos(math.radians(max_lean_deg))

    def wrench(tau, idx, R):
        x = min(max(tau / wdt, 0.0), n_w - 1.000001)
        i = int(x)
        a = x - i
        p_t = (1 - a) * push[idx, i] + a * push[idx, i + 1]
        w = (1 - a) * hipw[idx, i] + a * hipw[idx, i + 1]
        Rt = B.transpose(R)
        W = np.empty((len(idx), 6))
        W[:, :3] = p_t[:, None] * axis[idx] + B.matvec(Rt, w[:, :3])
        W[:, 3:] = B.matvec(Rt, w[:, 3:])
        return W, p_t

    def terms(y, tau, idx):
        R = B.quat_to_matrix(y[:, :4])
        W, p_t = wrench(tau, idx, R)
        return rolling_terms(y, I[idx], mass[idx], com[idx], foot, k, g=g, W_applied=W), p_t

    def rk4(y, tau, h, idx, t1=None):
        if t1 is None:
            t1, _ = terms(y, tau, idx)
        k1 = rolling_rhs(t1, y)
        k2 = rolling_rhs(terms(y + 0.5 * h * k1, tau + 0.5 * h, idx)[0], y + 0.5 * h * k1)
        k3 = rolling_rhs(terms(y + 0.5 * h * k2, tau + 0.5 * h, idx)[0], y + 0.5 * h * k2)
        y4 = y + h * k3
        k4 = rolling_rhs(terms(y4, tau + h, idx)[0], y4)
        return y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

    def landing_height(y, idx):
        R = B.quat_to_matrix(y[:, :4])
        ez_b = R[:, 2, :]  # the world z axis in body coordinates
        v = B.matvec(B.transpose(LQ[idx]), ez_b)
        return y[:, 6] + B.dot(ez_b, Lc[idx]) - np.sqrt(B.dot(a2[idx], v * v))

    def checks(y, tau, idx):
        tm, p_t = terms(y, tau, idx)
        fz = B.matvec(tm.R, contact_wrench(tm, I[idx])[:, 3:])[:, 2]
        margin = foot.usable_margin(tm.r_1)
        d = B.matvec(tm.R, com[idx] - tm.r_1)
        lean = d[:, 2] / np.linalg.norm(d, axis=1) - cos_lean
        power = p_t * B.dot(tm.T[:, :3], axis[idx])
        return tm, fz, margin, lean, power

    y = np.stack([np.asarray(t.y0, float) for t in tasks])
    status = np.array(["duration"] * N, dtype=object)
    t_stop = np.full(N, np.nan)
    y_end: list[np.ndarray | None] = [None] * N
    trails: list[list] = [[] for _ in range(N)]
    work = np.zeros(N)
    idx_all = np.arange(N)
    h0 = landing_height(y, idx_all)
    active = []
    for i in range(N):
        if h0[i] < -1e-5:
            status[i] = f"invalid_start:landing foot {-h0[i]:.4f} m below the floor"
            t_stop[i] = 0.0
        else:
            active.append(i)
    active = np.array(active, dtype=int)
    tau = 0.0
    n_steps = int(math.ceil(t_max / dt))
    trail = np.full((n_steps + 2, N, 2), np.nan)
    n_trail = np.zeros(N, dtype=int)
    t_trail = np.full((n_steps + 2, N), np.nan)
    if len(active):
        tm, _, _, _, pw_prev = checks(y[active], tau, active)
        trail[0, active] = (y[active, 4:7] + B.matvec(tm.R, tm.r_1))[:, :2]
        t_trail[0, active] = 0.0
        n_trail[active] = 1
    h_prev = h0.copy()
    for n in range(n_steps):
        if len(active) == 0:
            break
        ya = rk4(y[active], tau, dt, active, t1=tm)
        tau_new = tau + dt
        tm, fz, margin, lean, pw = checks(ya, tau_new, active)
        work[active] += 0.5 * dt * (pw_prev + pw)
        hl = landing_height(ya, active)
        r0 = (ya[:, 4:7] + B.matvec(tm.R, tm.r_1))[:, :2]
        trail[n + 1, active] = r0
        t_trail[n + 1, active] = tau_new
        n_trail[active] = n + 2
        struck = (hl <= 0.0) & (h_prev[active] > 0.0)
        bad = ~np.all(np.isfinite(ya), axis=1)
        stop = struck | (margin < 0) | (fz < 0) | (lean < 0) | bad
        for j in np.flatnonzero(stop):
            i = active[j]
            if struck[j]:
                # secant refinement of the crossing from the state at tau
                lo, hi, hlo, hhi = 0.0, dt, h_prev[i], hl[j]
                a, yi = hi, ya[j : j + 1]
                for _it in range(4):
                    a = lo + (hi - lo) * hlo / (hlo - hhi) if hlo != hhi else hi
                    yi = rk4(y[i : i + 1], tau, a, np.array([i]))
                    ha = float(landing_height(yi, np.array([i]))[0])
                    if abs(ha) < 1e-9:
                        break
                    if ha > 0:
                        lo, hlo = a, ha
                    else:
                        hi, hhi = a, ha
                ya[j] = yi[0]
                status[i], t_stop[i] = f"{StopReason.STRIKE}:{tasks[i].landing}", tau + a
                R_e = quat_to_matrix(yi[0, :4])
                trail[n + 1, i] = (yi[0, 4:7] + R_e @ foot.contact_point(R_e))[:2]
                t_trail[n + 1, i] = tau + a
            elif bad[j]:
                status[i], t_stop[i] = StopReason.NON_FINITE, tau_new
            elif margin[j] < 0:
                status[i], t_stop[i] = StopReason.LEFT_SURFACE, tau_new
            elif fz[j] < 0:
                status[i], t_stop[i] = StopReason.LIFT_OFF, tau_new
            else:
                status[i], t_stop[i] = StopReason.TIP_OVER, tau_new
            y_end[i] = ya[j].copy()
        h_prev[active] = hl
        y[active] = ya
        keep = ~stop
        pw_prev = pw[keep]
        if not np.all(keep):
            tm, _, _, _, pw_prev = checks(ya[keep], tau_new, active[keep])
        active = active[keep]
        tau = tau_new
    for i in active:
        t_stop[i] = tau
        y_end[i] = y[i].copy()
    for i in range(N):
        m = n_trail[i]
        trails[i] = np.column_stack([tasks[i].t0 + t_trail[:m, i], trail[:m, i]])
    return [
        TaskResult(
            str(status[i]),
            float(t_stop[i]),
            y_end[i] if str(status[i]).startswith(StopReason.STRIKE) else None,
            np.asarray(trails[i], float).reshape(-1, 3),
            float(work[i]),
        )
        for i in range(N)
    ]


# ----------------------------------------------------------------------------------------------
# building the tasks from a MuJoCo run
# ----------------------------------------------------------------------------------------------


def _wrench_tables(step: StepRecord, *, compensated: bool, push_off: str, dt: float):
    """The push-off torque and swing-hip wrench of a step on a uniform grid from its heel strike.

    Push-off: the rise of MuJoCo's stance-ankle pitch torque since the sample before push-off
    began (zero outside push-off), signed by ``push_off`` (:data:`PUSH_OFF_MODELS`). Hip: the swing
    hip's wrench on the pelvis (world axes, about the stance foot frame's origin)."""
    smp = step.samples
    t_rel = smp["t_s"].to_numpy() - step.t_strike
    grid = np.arange(0.0, max(t_rel[-1], dt) + dt, dt)
    po = smp["push_off_rad"].to_numpy() > 0.0
    tau = smp["ankle_torque_Nm"].to_numpy()
    dtau = np.zeros_like(tau)
    if po.any():
        i0 = int(np.argmax(po))
        dtau[po] = tau[po] - tau[max(i0 - 1, 0)]
    sign = {"ankle_torque": 1.0, "reaction": -1.0, "none": 0.0}[push_off]
    push = sign * np.interp(grid, t_rel, dtau)
    if compensated:
        cols = [f"W_hip_{n}" for n in ("tx", "ty", "tz", "fx", "fy", "fz")]
        W = smp[cols].to_numpy()
        hip = np.column_stack([np.interp(grid, t_rel, W[:, i]) for i in range(6)])
    else:
        hip = np.zeros((len(grid), 6))
    return push, hip


def _momentum_in_frame(sim, data, H_f0: np.ndarray) -> np.ndarray:
    """MuJoCo's total momentum screw ``(L, p)`` expressed in frame ``f`` (angular about f's origin):
    from ``subtree_angmom`` (about the CoM, world) and ``subtree_linvel``."""
    mujoco.mj_subtreeVel(sim.model, data)
    b = sim.base_id
    p = sim.total_mass * data.subtree_linvel[b]
    L = data.subtree_angmom[b] + np.cross(data.subtree_com[b] - H_f0[:3, 3], p)
    R = H_f0[:3, :3]
    return np.concatenate([R.T @ L, R.T @ p])


@dataclass
class _Pending:
    pred: StepPrediction
    task: StepTask | None


def _impact_and_task(
    run: WalkRun,
    rd: _Reader,
    idx: int,
    *,
    compensated: bool,
    push_off: str,
    carried,
    wrench_dt: float,
) -> _Pending:
    """Eq. 27 at heel strike ``idx`` and the rolling task of the step it starts."""
    desc = run.design.description()
    spin = run.design.spin
    steps = run.completed_steps
    step, prev, nxt = steps[idx], run.steps[idx - 1], run.steps[idx + 1]
    st, old = step.stance, prev.stance
    full, rest = step_bodies(desc, step.q_strike, nxt.q_strike, st)
    body = rest if compensated else full
    rd.load(step.pre.qpos, step.pre.qvel)
    H_new0_mj, _ = rd.foot(st)
    H_old0_mj, _ = rd.foot(old)
    H_old_new = inverse_pose(H_new0_mj) @ H_old0_mj  # old foot frame in the new one, at q_k
    P_mj = _momentum_in_frame(run.sim, rd.data, H_new0_mj)
    ke_pre = float(rd.data.energy[1])
    I_new = full.inertia
    if carried is None:
        H_new0 = H_new0_mj
        # the locked twist with MuJoCo's momentum: T = I^-1 P (Eq. 28 read backwards)
        T_minus = np.linalg.solve(I_new, P_mj)
    else:
        H_old0, T_old = carried
        H_new0 = H_old0 @ inverse_pose(H_old_new)
        T_minus = Ad(H_old_new) @ T_old
    ke_locked = 0.5 * float(np.linalg.solve(I_new, P_mj) @ P_mj)
    R = H_new0[:3, :3]
    r_c = full.foot(st).contact_point(R)
    A = strike_constraint(R, r_c, spin)
    imp = locked_impact(I_new, A, T_minus, contacts=[ContactRows(normal=2, tangential=(0, 1))])
    T_plus = imp.T_plus
    w_plus = R @ T_plus[:3]
    if n_rolling_dofs(spin) == 2:
        w_plus[2] = 0.0
    contact = (H_new0[:3, 3] + R @ r_c)[:2]
    vcom_pred = R @ (T_plus[3:] + np.cross(T_plus[:3], full.com))
    # MuJoCo after the impact: the locked twist with MuJoCo's momentum, at the post instant and
    # at MuJoCo's configuration then (the light stance foot rings on its ankle servo for ~10 ms,
    # so its own angular velocity is not the rolling axis; the momentum is)
    rd.load(step.post.qpos, step.post.qvel)
    H_post, _ = rd.foot(st)
    full_post, _ = step_bodies(desc, S.joint_positions(run.sim, rd.data), nxt.q_strike, st)
    P_post = _momentum_in_frame(run.sim, rd.data, H_post)
    T_post = np.linalg.solve(full_post.inertia, P_post)
    # MuJoCo's rolling velocity: the momentum projected on the rolling twists X(r) w about the new
    # contact (Eq. 35), in the kinetic metric: w = (X^T I X)^-1 X^T P (the momenta conjugate to w)
    R_post = H_post[:3, :3]
    X = twist_basis(R_post, full_post.foot(st).contact_point(R_post), n_rolling_dofs(spin))
    w_mj = np.zeros(3)
    w_mj[: X.shape[1]] = np.linalg.solve(X.T @ full_post.inertia @ X, X.T @ P_post)
    e_mj = (step.pre.kinetic_J + step.pre.potential_J) - (
        step.post.kinetic_J + step.post.potential_J
    )
    g = run.sim.gravity
    e_mj_locked = (
        ke_locked
        + full.mass * g * float((H_new0_mj @ np.append(full.com, 1))[2])
        - 0.5 * float(T_post @ P_post)
        - full_post.mass * g * float((H_post @ np.append(full_post.com, 1))[2])
    )
    push, hip = _wrench_tables(step, compensated=compensated, push_off=push_off, dt=wrench_dt)
    task = None
    status = "not_run"
    try:
        y0 = initial_state(body, st, R, w_plus, spin=spin, contact=contact)
        task = StepTask(
            body,
            st,
            _other(st),
            y0,
            step.t_strike,
            push,
            _ankle_pitch_axis_in_foot(float(step.q_strike[f"{st}_ankle_roll"])),
            hip,
            wrench_dt,
        )
    except ValueError as exc:
        status = f"invalid_start:{exc}"
    smp = step.samples
    pred = StepPrediction(
        index=step.index,
        stance=st,
        t_strike=step.t_strike,
        status=status,
        t_step_pred=float("nan"),
        t_step_mj=float(step.duration),
        w_plus_pred=w_plus,
        w_plus_mj=w_mj,
        vcom_plus_pred=vcom_pred,
        vcom_plus_mj=step.post.vcom.copy(),
        energy_lost_pred_J=float(imp.energy_before - imp.energy_after),
        energy_lost_mj_J=float(e_mj),
        energy_lost_mj_locked_J=float(e_mj_locked),
        relative_ke_share=float(max(ke_pre - ke_locked, 0.0) / max(ke_pre, 1e-12)),
        trail_pred=np.zeros((1, 3)),
        trail_mj=smp[["t_s", "contact_x_m", "contact_y_m"]].to_numpy(),
        contact_pred=contact,
        contact_mj=np.asarray(step.contact_strike[:2], float),
        y_end=None,
        push_off_work_mj_J=float(step.push_off_work_J),
    )
    return _Pending(pred, task)


def _finish(p: _Pending, r: TaskResult | None) -> StepPrediction:
    pred = p.pred
    if r is not None:
        pred.status = r.status
        pred.trail_pred = r.trail
        pred.push_off_work_pred_J = r.push_off_work_J
        if r.y_end is not None:
            pred.t_step_pred = r.t_stop
            pred.y_end = r.y_end
    return pred


@dataclass(frozen=True)
class Variant:
    """One reduced-model variant: mode (``one_step`` / ``free``), swing-leg compensation and the
    push-off model."""

    mode: str = "one_step"
    compensated: bool = False
    push_off: str = "ankle_torque"

    def __post_init__(self):
        if self.mode not in ("one_step", "free"):
            raise ValueError(f"mode must be 'one_step' or 'free', got {self.mode!r}")
        if self.push_off not in PUSH_OFF_MODELS:
            raise ValueError(
                f"unknown push-off model {self.push_off!r}; valid: {list(PUSH_OFF_MODELS)}"
            )

    @property
    def label(self) -> str:
        return (
            f"{self.mode.replace('_', '-')}, "
            f"{'compensated' if self.compensated else 'not compensated'}, "
            f"push-off {self.push_off}"
        )


def predict_variants(
    runs: list[WalkRun],
    variants: list[Variant],
    *,
    first_step: int = 2,
    n_steps: int | None = None,
    dt: float = 2e-3,
    wrench_dt: float = 2e-3,
) -> dict[tuple[int, Variant], list[StepPrediction]]:
    """The reduced model's steps ``first_step ...`` of every run for every variant, integrated in
    batches: all one-step-ahead steps at once, the free-running variants step by step in parallel.
    Returns ``{(run index, variant): [StepPrediction, ...]}``; a free-running prediction ends at
    its first step that does not end with a strike of the landing foot."""
    out: dict[tuple[int, Variant], list[StepPrediction]] = {}
    readers = [_Reader(r) for r in runs]
    spins = {r.design.spin for r in runs}
    if len(spins) != 1:
        raise ValueError(f"all runs must share one spin mode, got {sorted(spins)}")
    spin = spins.pop()
    ranges = {}
    for ri, run in enumerate(runs):
        n = len(run.completed_steps)
        last = n if n_steps is None else min(n, first_step + n_steps)
        if last <= first_step:
            raise ValueError(
                f"run {ri} has {n} completed steps; nothing to predict from step {first_step}"
            )
        ranges[ri] = range(first_step, last)
    # one-step-ahead: one batch
    pend = []
    for ri, run in enumerate(runs):
        for v in variants:
            if v.mode != "one_step":
                continue
            for idx in ranges[ri]:
                pend.append(
                    (
                        (ri, v),
                        _impact_and_task(
                            run,
                            readers[ri],
                            idx,
                            compensated=v.compensated,
                            push_off=v.push_off,
                            carried=None,
                            wrench_dt=wrench_dt,
                        ),
                    )
                )
    tasks = [p.task for _, p in pend if p.task is not None]
    res = iter(integrate_steps(tasks, spin=spin, dt=dt))
    for key, p in pend:
        out.setdefault(key, []).append(_finish(p, next(res) if p.task is not None else None))
    # free-running: step by step, all free variants of all runs in parallel
    free = [(ri, v) for ri in range(len(runs)) for v in variants if v.mode == "free"]
    carried: dict = dict.fromkeys(free)
    alive = set(free)
    for j in range(max((len(ranges[ri]) for ri, _ in free), default=0)):
        pend = []
        for key in free:
            ri, v = key
            if key not in alive or j >= len(ranges[ri]):
                continue
            idx = ranges[ri][j]
            pend.append(
                (
                    key,
                    _impact_and_task(
                        runs[ri],
                        readers[ri],
                        idx,
                        compensated=v.compensated,
                        push_off=v.push_off,
                        carried=carried[key],
                        wrench_dt=wrench_dt,
                    ),
                )
            )
        tasks = [p.task for _, p in pend if p.task is not None]
        res = iter(integrate_steps(tasks, spin=spin, dt=dt))
        for key, p in pend:
            pred = _finish(p, next(res) if p.task is not None else None)
            out.setdefault(key, []).append(pred)
            if pred.y_end is None:
                alive.discard(key)
                continue
            body = p.task.body
            terms = rolling_terms(
                pred.y_end,
                body.inertia,
                body.mass,
                body.com,
                body.foot(pred.stance),
                n_rolling_dofs(spin),
            )
            H = np.eye(4)
            H[:3, :3] = quat_to_matrix(pred.y_end[:4])
            H[:3, 3] = pred.y_end[4:7]
            carried[key] = (H, np.asarray(terms.T, float))
    return out


def predict_steps(
    run: WalkRun,
    *,
    mode: str = "one_step",
    compensated: bool = False,
    push_off: str = "ankle_torque",
    first_step: int = 2,
    n_steps: int | None = None,
) -> list[StepPrediction]:
    """The reduced model's prediction of one run's steps for one variant (module docstring)."""
    v = Variant(mode, compensated, push_off)
    return predict_variants([run], [v], first_step=first_step, n_steps=n_steps)[(0, v)]


def comparison_table(preds: list[StepPrediction]) -> pd.DataFrame:
    rows = []
    for p in preds:
        rows.append(
            {
                "step": p.index,
                "stance": p.stance,
                "t_strike_s": p.t_strike,
                "status": p.status,
                **p.errors(),
            }
        )
    return pd.DataFrame(rows)


def geometry_table(run: WalkRun, preds: list[StepPrediction]) -> pd.DataFrame:
    """Section IV-A per pair of steps: walking directions by Eq. 29 and Eq. 30 from the reduced
    model's rolling axes ``w_k`` (and from MuJoCo's), against MuJoCo's heading (CoM displacement
    over the two steps), the crossings ``p_k``, midpoints (Eq. 31) and step lengths."""
    ks = [p.index for p in preds]
    steps = {s.index: s for s in run.steps}
    heading = []
    for k in ks[:-1]:
        a, b = steps[k].pre.com, steps[k + 2].pre.com if k + 2 in steps else None
        heading.append((b - a)[:2] if b is not None else [np.nan, np.nan])
    heading = np.asarray(heading, float)
    feet = [p.stance for p in preds]
    out = {}
    for tag, W in (("pred", [p.w_plus_pred for p in preds]), ("mj", [p.w_plus_mj for p in preds])):
        C = [p.contact_pred if tag == "pred" else p.contact_mj for p in preds]
        ok = np.all(np.isfinite(heading), axis=1)
        g = gait_geometry(C, W, feet=feet, heading=np.where(ok[:, None], heading, 1.0))
        g.loc[~ok, ["err29_deg", "err30_deg"]] = np.nan
        out[tag] = g
    g = out["pred"].copy()
    for c in (
        "v29_x",
        "v29_y",
        "v30_x",
        "v30_y",
        "heading29_deg",
        "heading30_deg",
        "err29_deg",
        "err30_deg",
        "p_x_m",
        "p_y_m",
        "pbar_x_m",
        "pbar_y_m",
        "step_length_m",
        "lateral_offset_m",
    ):
        if c in out["mj"]:
            g[f"{c}_mjaxes"] = out["mj"][c].to_numpy()
    g["step"] = ks[:-1]
    g["heading_mj_deg"] = np.degrees(np.arctan2(heading[:, 1], heading[:, 0]))
    lengths = []
    for k in ks[:-1]:
        c0, c1 = steps[k].contact_strike, steps[k + 1].contact_strike
        psi = run.params.heading_rad
        lengths.append(math.cos(psi) * (c1 - c0)[0] + math.sin(psi) * (c1 - c0)[1])
    g["step_length_mj_m"] = lengths
    return g


def walking_section(out_dir: Path, *, steps: int = 20, progress=None):
    """The report's walking section (:func:`validation.walking_report.walking_section`)."""
    from .walking_report import walking_section as _section

    return _section(out_dir, steps=steps, progress=progress)
