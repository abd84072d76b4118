"""Walking a humanoid (Unitree G1, PAL TALOS) in MuJoCo on its ellipsoidal soles: :func:`walk_humanoid` runs
:class:`mujoco_models.humanoid_gait.HumanoidGaitController` and returns a :class:`HumanoidWalkRun`
with one row per step (heel strike to heel strike).

Model: :func:`mujoco_models.humanoid.build_humanoid` at the robot's build posture (:data:`ROBOTS`;
G1: :data:`~mujoco_models.humanoid_gait.G1_STANCE`), position servos on every joint (gains set at
run time by the controller), rotor inertia ``armature`` on every joint, contact profile ``no_spin``
(torsional friction: a sole does not spin about the floor normal) at ``implicitfast``, 1 ms.

Start: standing on both soles, the base given a sideways velocity towards the first stance foot and
a forward velocity (``start_v_lat``, ``start_v_fwd``): the first swing foot unloads as the body
rocks onto the stance sole. A deterministic start; nothing else is random.

Measured for G1 (default parameters, 60 steps, steps 3-60): speed 0.343 m/s, step length 0.138 m,
step width 0.292 m, period 0.402 s (sd 0.003 s; strikes are resolved to the 1 ms timestep), heading
drift under 0.01 deg per step, stance-lock servo torque 12.7 N m RMS (ankle pitch 19, knee 12, hip
yaw 11, ankle roll 3), stance-hip torso torques 18 N m (pitch) and 37 N m (roll) RMS. ~0.35 s of
wall time per simulated second on a loaded 2-core machine. It walks 40 steps also with: step
half-width 0.04 / 0.08 m, lock stiffness x0.5 / x2, torso gains x0.5, swing time 0.3 / 0.4 s,
v_des 0.3 / 0.6 m/s, k_speed 0.1 / 0.3, no push-off, first stance left, a slow start (0.15 m/s
sideways, 0 forward), heading 0.2 rad, armature 0.01, timestep 0.5 ms. It falls with: a fast
start (0.35 / 0.4 m/s), the stance hip roll locked (``torso_roll=False``, 3 steps), no swing-hip
feed-forward at the stance hip (``swing_hip_ff=0``, 6 steps), the lateral gain reversed.

TALOS walks with the same controller through its :class:`WalkingRobot` entry (joint map, build
posture :data:`~mujoco_models.humanoid_gait.TALOS_STANCE`, :data:`TALOS_PARAMS`). Measured (60
steps, steps 3-60): speed 0.413 m/s, step length 0.187 m, width 0.318 m, period 0.452 s (sd
0.9 ms), heading drift -1.7 deg over the run, stance-lock torque 40.9 N m RMS, stance-hip torso
torques 44 (pitch) and 64 N m (roll) RMS. With G1's knee drift rate (0.05 rad/s) it falls after 18
steps: the stance knee stays near straight and the swing leg cannot reach its landing point.

Falls stop the run with ``stop = "fall:<why>"`` (pelvis low, trunk tilted, no heel strike for
``max_step_s``, non-finite state, MuJoCo warning) and its time; they are never hidden.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
import pandas as pd

from .humanoid import build_humanoid
from .humanoid_gait import (
    G1_JOINTS,
    G1_STANCE,
    SIDES,
    TALOS_JOINTS,
    TALOS_STANCE,
    HumanoidGaitController,
    HumanoidGaitParams,
    HumanoidJoints,
    LegIK,
)
from .joints import JointDrive
from .profiles import get_profile

__all__ = [
    "walk_humanoid",
    "HumanoidWalkRun",
    "HumanoidStrike",
    "ROBOTS",
    "WalkingRobot",
    "TALOS_PARAMS",
    "build_walking_humanoid",
    "POST_IMPACT_S",
]

#: The post-impact sample is taken this long after the strike (three contact time constants, as
#: the parametric walker's ``StepRecord.post``).
POST_IMPACT_S = 3e-3


@dataclass
class HumanoidStrike:
    """MuJoCo's state at heel strike ``index`` (the reduced model's inputs, issue 16).

    ``qpos_pre, qvel_pre``: the last state before the new contact appeared (one timestep before
    the controller saw it); ``q``: its joint angles (suffix ``_joint`` dropped, name -> rad), the
    configuration of impact; ``H_w_foot`` (4, 4): the stance foot frame's world pose (the ankle
    roll link) at ``pre``; ``P_world`` (6,): the total momentum at ``pre``, angular about the world
    origin then linear (the paper's order), world axes (``subtree_angmom`` and
    ``subtree_linvel`` of the root). ``qpos_post, qvel_post``: :data:`POST_IMPACT_S` after the
    strike (``None`` if the run stopped first). ``contact_xy``: MuJoCo's contact point of the new
    stance sole when the controller saw the strike; ``trail`` (n, 3): ``t, x, y`` of that sole's
    contact point at every timestep of the step that follows (world)."""

    index: int
    stance: str
    t_strike: float
    q: dict
    H_w_foot: np.ndarray
    P_world: np.ndarray
    qpos_pre: np.ndarray
    qvel_pre: np.ndarray
    contact_xy: np.ndarray
    qpos_post: np.ndarray | None = None
    qvel_post: np.ndarray | None = None
    trail: np.ndarray | None = None


@dataclass(frozen=True)
class WalkingRobot:
    """What the controller needs to know about one robot: its joint map (which joint is which
    leg role; everything else is held), its build posture (joint name -> rad, others 0), its
    default gait parameters and start velocities (m/s, module docstring)."""

    joints: HumanoidJoints
    stance: dict
    params: HumanoidGaitParams = field(default_factory=HumanoidGaitParams)
    start_v_lat: float = 0.25
    start_v_fwd: float = 0.2


#: TALOS (90.3 kg against G1's 33.3 kg): stiffnesses, torso gains and the torque clamp x2.7 (the
#: mass ratio), lengths and times scaled to its legs (hip to sole 0.81 m, hips 0.17 m apart).
TALOS_PARAMS = HumanoidGaitParams(
    swing_time_s=0.42, clearance_m=0.05, step_half_width_m=0.08, min_width_m=0.2,
    step_ahead_max_m=0.27, knee_nominal=0.6, knee_rate=0.3, lock_stiffness=13500.0,
    torso_kp=1600.0, torso_kd=80.0, torque_limit=540.0,
)  # fmt: skip

#: Robots this module can walk.
ROBOTS = {
    "g1": WalkingRobot(G1_JOINTS, G1_STANCE),
    "talos": WalkingRobot(TALOS_JOINTS, TALOS_STANCE, TALOS_PARAMS),
}


@dataclass
class HumanoidWalkRun:
    """A walk: the step table (one row per completed step, units in the column names), the stop
    reason (``"completed"`` or ``"fall:<why>"``) and time, the samples at each heel strike and the
    wall-clock time."""

    robot: str
    params: HumanoidGaitParams
    steps: pd.DataFrame
    stop: str
    t_stop_s: float
    strikes: list[dict] = field(repr=False)
    wall_s: float = 0.0
    final_qpos: np.ndarray = field(default=None, repr=False)
    trace: pd.DataFrame | None = field(default=None, repr=False)
    #: strike index (1, 2, ...) -> :class:`HumanoidStrike`
    strike_states: dict = field(default_factory=dict, repr=False)
    sim: object = field(default=None, repr=False)
    frames: list = field(default_factory=list, repr=False)
    #: the controller's sole-on-floor ankle height (m), the height its swing path comes down to
    h_ankle: float = float("nan")
    #: the sole walked on (``None``: the robot's default, :data:`reduced_model.biped.ROBOT_SOLES`)
    sole: object = None

    @property
    def fell(self) -> bool:
        return self.stop != "completed"

    def summary(self, skip: int = 2) -> dict:
        """Gait numbers over the steps after the first ``skip`` (the start transient)."""
        s = self.steps.iloc[skip:]
        if len(s) == 0:
            return {"steps": 0, "stop": self.stop}
        span = s["t_strike_s"].iloc[-1] + s["period_s"].iloc[-1] - s["t_strike_s"].iloc[0]
        return {
            "steps": int(len(self.steps)),
            "stop": self.stop,
            "speed_m_s": float(s["step_length_m"].sum() / span),
            "step_length_m": float(s["step_length_m"].mean()),
            "step_width_m": float(s["step_width_m"].mean()),
            "period_s": float(s["period_s"].mean()),
            "period_sd_s": float(s["period_s"].std(ddof=1)) if len(s) > 1 else 0.0,
            # stride means (two steps) remove the left/right yaw wobble
            "heading_drift_deg": float(
                s["heading_deg"].iloc[-2:].mean() - s["heading_deg"].iloc[:2].mean()
            ),
            "heading_drift_deg_per_step": float(
                (s["heading_deg"].iloc[-2:].mean() - s["heading_deg"].iloc[:2].mean())
                / max(len(s) - 2, 1)
            ),
            "stance_effort_rms_Nm": float(np.sqrt((s["stance_effort_rms_Nm"] ** 2).mean())),
            "stance_hip_pitch_rms_Nm": float(np.sqrt((s["stance_hip_pitch_rms_Nm"] ** 2).mean())),
            "stance_hip_roll_rms_Nm": float(np.sqrt((s["stance_hip_roll_rms_Nm"] ** 2).mean())),
            **{
                c: float(np.sqrt((s[c] ** 2).mean()))
                for c in s.columns
                if c.startswith("lock_") and c.endswith("_rms_Nm")
            },
        }


def build_walking_humanoid(
    robot: str = "g1", *, armature: float = 0.03, timestep: float = 1e-3, sole=None
):
    """The MuJoCo model walked by :func:`walk_humanoid` (module docstring); ``sole`` (a
    :class:`reduced_model.biped.RobotSole`) replaces the robot's default ellipsoidal sole."""
    if robot not in ROBOTS:
        raise ValueError(f"no walking controller for robot {robot!r}; valid: {sorted(ROBOTS)}")
    prof = get_profile("no_spin", timestep=timestep, integrator="implicitfast")
    return build_humanoid(
        robot,
        q=ROBOTS[robot].stance,
        joints="position",
        profile=prof,
        soles=True,
        drive=JointDrive(kp=100.0, kv=5.0, armature=armature),
        sole=sole,
    )


def _yaw(R: np.ndarray) -> float:
    return math.atan2(R[1, 0], R[0, 0])


def walk_humanoid(
    robot: str = "g1",
    steps: int = 20,
    params: HumanoidGaitParams | None = None,
    *,
    first_stance: str = "right",
    start_v_lat: float | None = None,
    start_v_fwd: float | None = None,
    max_step_s: float = 1.5,
    armature: float = 0.03,
    timestep: float = 1e-3,
    sim=None,
    sole=None,
    record_every: int = 0,
    frames_every: int = 0,
) -> HumanoidWalkRun:
    """Walk ``steps`` steps (heel strikes) from the start state of the module docstring.

    Returns:
        the run; ``run.steps`` has one row per completed step: ``step``, ``t_strike_s``,
        ``stance_foot``, ``step_length_m`` (along the heading, stance foot to the next stance
        foot), ``step_width_m`` (lateral distance of the two), ``period_s``, ``speed_m_s`` (centre
        of mass advance over the step / period), ``heading_deg`` (pelvis yaw at the strike),
        ``stance_effort_rms_Nm`` (RMS over the step and over the joints of the torques of the
        servos locking the stance leg), ``lock_<joint>_rms_Nm`` (the same per locked joint),
        ``stance_hip_pitch_rms_Nm`` / ``stance_hip_roll_rms_Nm`` (RMS of the stance hip's torso
        torques), ``max_lock_error_rad`` (largest deviation of a locked joint from its lock
        angle, push-off and knee drift included in the lock angle).
        With ``record_every`` = k > 0, ``run.trace`` samples the state every k MuJoCo steps; with
        ``frames_every`` = k > 0, ``run.frames`` holds ``(t, qpos, com)`` every k steps (for
        rendering). ``run.strike_states``: one :class:`HumanoidStrike` per heel strike.
        ``params``, ``start_v_lat``, ``start_v_fwd`` default to the robot's (:data:`ROBOTS`).
    Raises:
        ValueError: unknown robot, non-positive ``steps``, bad ``first_stance``.
    """
    import time

    if robot not in ROBOTS:
        raise ValueError(f"no walking controller for robot {robot!r}; valid: {sorted(ROBOTS)}")
    if steps < 1:
        raise ValueError(f"steps must be a positive number of heel strikes, got {steps}")
    if first_stance not in SIDES:
        raise ValueError(f"first_stance must be one of {SIDES}, got {first_stance!r}")
    spec = ROBOTS[robot]
    params = params or spec.params
    start_v_lat = spec.start_v_lat if start_v_lat is None else start_v_lat
    start_v_fwd = spec.start_v_fwd if start_v_fwd is None else start_v_fwd
    wall0 = time.perf_counter()
    if sim is not None and sole is not None:
        raise ValueError("give either sim or sole, not both (the sole is part of the model)")
    sim = sim or build_walking_humanoid(robot, armature=armature, timestep=timestep, sole=sole)
    m = sim.model
    d = sim.make_data()
    ik = LegIK(robot, joints=spec.joints)
    ctl = HumanoidGaitController(sim, params, first_stance, ik)
    va = sim.free_dof_adr
    sgn = -1.0 if first_stance == "right" else 1.0
    ch, sh = math.cos(params.heading_rad), math.sin(params.heading_rad)
    d.qvel[va : va + 3] = [
        ch * start_v_fwd - sh * sgn * start_v_lat,
        sh * start_v_fwd + ch * sgn * start_v_lat,
        0.0,
    ]
    d.ctrl[:] = sim.ctrl0
    mujoco.mj_forward(m, d)
    base = sim.base_id
    foot_body = ctl.foot_body

    def sample(foot: str) -> dict:
        return {
            "t": float(d.time),
            "stance": foot,
            "foot_xy": d.xpos[foot_body[foot]][:2].copy(),
            "com": d.subtree_com[base].copy(),
            "yaw": _yaw(d.xmat[base].reshape(3, 3)),
        }

    strikes = [sample(first_stance)]

    def fresh() -> dict:
        return {"n": 0, "eff2": 0.0, "hip2": 0.0, "roll2": 0.0, "lock_err": 0.0, "j2": 0.0}

    acc = fresh()
    rows: list[dict] = []
    stop, n_strikes = "completed", 0
    cos_tilt = math.cos(0.6)
    locked = ctl.locked_actuators()
    trace: list[dict] = []
    acc_steps = 0
    geom = ctl.foot_geom
    states: dict[int, HumanoidStrike] = {}
    pre = (d.qpos.copy(), d.qvel.copy())
    trail: list[tuple] = []
    post_due: HumanoidStrike | None = None
    frames: list[tuple] = []
    names = [m.joint(int(m.actuator_trnid[i, 0])).name.removesuffix("_joint") for i in range(m.nu)]
    while n_strikes < steps:
        struck = ctl.control(d)
        if struck is not None:
            n_strikes += 1
            strikes.append(sample(struck))
            if n_strikes - 1 in states:
                states[n_strikes - 1].trail = np.array(trail, float).reshape(-1, 3)
            states[n_strikes] = post_due = _strike_state(
                sim, d, pre, n_strikes, struck, names, ctl.qadr, foot_body[struck], geom[struck]
            )
            trail = []
            a, b = strikes[-2], strikes[-1]
            dxy = b["foot_xy"] - a["foot_xy"]
            period = b["t"] - a["t"]
            dc = b["com"][:2] - a["com"][:2]
            rows.append(
                {
                    "step": n_strikes,
                    "t_strike_s": a["t"],
                    "stance_foot": a["stance"],
                    "step_length_m": float(ch * dxy[0] + sh * dxy[1]),
                    "step_width_m": float(abs(-sh * dxy[0] + ch * dxy[1])),
                    "period_s": period,
                    "speed_m_s": float((ch * dc[0] + sh * dc[1]) / period),
                    "heading_deg": math.degrees(a["yaw"]),
                    "stance_effort_rms_Nm": math.sqrt(acc["eff2"] / max(acc["n"], 1)),
                    "stance_hip_pitch_rms_Nm": math.sqrt(acc["hip2"] / max(acc["n"], 1)),
                    "stance_hip_roll_rms_Nm": math.sqrt(acc["roll2"] / max(acc["n"], 1)),
                    "max_lock_error_rad": acc["lock_err"],
                    **{
                        f"lock_{j}_rms_Nm": math.sqrt(v / max(acc["n"], 1))
                        for j, v in zip(ctl.locked, np.atleast_1d(acc["j2"]), strict=True)
                    },
                }
            )
            acc = fresh()
            locked = ctl.locked_actuators()
            if n_strikes >= steps:
                break
        pre = (d.qpos.copy(), d.qvel.copy())
        mujoco.mj_step(m, d)
        c = _contact_xy(d, geom[ctl.stance])
        if c is not None:
            trail.append((float(d.time), c[0], c[1]))
        if post_due is not None and d.time >= post_due.t_strike + POST_IMPACT_S - 1e-9:
            post_due.qpos_post, post_due.qvel_post = d.qpos.copy(), d.qvel.copy()
            post_due = None
        if frames_every and acc_steps % frames_every == 0:
            frames.append((float(d.time), d.qpos.copy(), d.subtree_com[base].copy()))
        if record_every and len(trace) * record_every <= acc_steps:
            trace.append(_trace_row(d, ctl, base))
        acc_steps += 1
        f = d.actuator_force[locked]
        acc["n"] += 1
        acc["eff2"] += float(f @ f) / len(f)
        acc["j2"] = acc["j2"] + f * f
        acc["hip2"] += ctl.hip_torque**2
        acc["roll2"] += ctl.hip_roll_torque**2
        err = np.abs(d.qpos[ctl.qadr[locked]] - d.ctrl[locked])
        acc["lock_err"] = max(acc["lock_err"], float(err.max()))
        why = None
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            why = "non-finite state"
        elif any(w.number for w in d.warning):
            why = "MuJoCo warning"
        elif d.xpos[base][2] < 0.5 * ctl.z_com0:
            why = f"pelvis low ({d.xpos[base][2]:.3f} m)"
        elif d.xmat[base][8] < cos_tilt:
            why = f"trunk tilt {math.degrees(math.acos(min(1.0, d.xmat[base][8]))):.0f} deg"
        elif d.time - ctl.t_strike > max_step_s:
            why = f"no heel strike for {max_step_s} s"
        if why is not None:
            stop = f"fall:{why}"
            break
    return HumanoidWalkRun(
        robot=robot,
        params=params,
        steps=pd.DataFrame(rows),
        stop=stop,
        t_stop_s=float(d.time),
        strikes=strikes,
        wall_s=time.perf_counter() - wall0,
        final_qpos=d.qpos.copy(),
        trace=pd.DataFrame(trace) if record_every else None,
        strike_states=states,
        sim=sim,
        frames=frames,
        h_ankle=ctl.h_ankle,
        sole=sole,
    )


def _contact_xy(d, geom: int):
    """Mean floor position (xy) of the contacts of sole ``geom`` (``None`` if it has none)."""
    pts = [
        d.contact[i].pos[:2]
        for i in range(d.ncon)
        if (d.contact[i].geom[0] == geom or d.contact[i].geom[1] == geom) and d.contact[i].dist < 0
    ]
    return np.mean(pts, axis=0) if pts else None


def _strike_state(sim, d, pre, index, stance, names, qadr, foot_body, geom) -> HumanoidStrike:
    """The :class:`HumanoidStrike` of a strike seen at ``d``, its ``pre`` state one step before."""
    m = sim.model
    dp = mujoco.MjData(m)
    dp.qpos[:], dp.qvel[:] = pre
    mujoco.mj_forward(m, dp)
    mujoco.mj_subtreeVel(m, dp)
    b = sim.base_id
    p = m.body_subtreemass[b] * dp.subtree_linvel[b]
    L = dp.subtree_angmom[b] + np.cross(dp.subtree_com[b], p)
    H = np.eye(4)
    H[:3, :3], H[:3, 3] = dp.xmat[foot_body].reshape(3, 3), dp.xpos[foot_body]
    c = _contact_xy(d, geom)
    return HumanoidStrike(
        index=index,
        stance=stance,
        t_strike=float(d.time),
        q={n: float(dp.qpos[a]) for n, a in zip(names, qadr, strict=True)},
        H_w_foot=H,
        P_world=np.concatenate([L, p]),
        qpos_pre=pre[0].copy(),
        qvel_pre=pre[1].copy(),
        contact_xy=np.asarray(c if c is not None else H[:2, 3], float),
    )


def _trace_row(d, ctl, base) -> dict:
    R = d.xmat[base].reshape(3, 3)
    c, v = d.subtree_com[base], d.subtree_linvel[base]
    sw = "left" if ctl.stance == "right" else "right"
    return {
        "t_s": float(d.time),
        "stance": ctl.stance,
        "com_x_m": c[0],
        "com_y_m": c[1],
        "com_z_m": c[2],
        "v_x_m_s": v[0],
        "v_y_m_s": v[1],
        "roll_deg": math.degrees(math.atan2(R[2, 1], R[2, 2])),
        "pitch_deg": math.degrees(-math.asin(max(-1.0, min(1.0, R[2, 0])))),
        "yaw_deg": math.degrees(_yaw(R)),
        "swing_ankle_z_m": d.xpos[ctl.foot_body[sw]][2],
        "stance_ankle_y_m": d.xpos[ctl.foot_body[ctl.stance]][1],
        "hip_pitch_torque_Nm": ctl.hip_torque,
        "hip_roll_torque_Nm": ctl.hip_roll_torque,
        "push_off_rad": ctl.push_off,
    }
