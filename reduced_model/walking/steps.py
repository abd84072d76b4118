"""The reduced walker's step on the hybrid model (:mod:`reduced_model.hybrid`), started from a
heel-strike state only (a :class:`~reduced_model.walking.inputs.StrikeState`):

* **Body**: the walker locked at the configuration of impact ``q_k`` (Eq. 2) in the stance foot
  frame; the swing leg's mass rides along locked (hypothesis 5).
* **Impact** (Eq. 27-28) at heel strike ``k``: the locked twist with the total momentum just
  before the strike, ``T_- = I^-1 P_-``, the new contact's rows and the no-spin row
  (:func:`start_from_strike`).
* **Rolling** (Theorem 1, no spin) until the landing foot strikes, driven by the controller's laws
  on the reduced state (:func:`make_law`: :class:`reduced_model.control.swing.SwingLaw`, or the
  robot's own): the swing foot where the swing law puts it, the push-off read per
  :class:`CausalVariant`.
* **Switch**: the law's next configuration (:func:`reduced_model.control.switch.next_strike`).

:func:`run_walker` runs it strike to strike (:func:`reduced_model.hybrid.steps.run_steps`) and
records every step as a :class:`CausalStep`; the causal predictor
(:mod:`reduced_model.walking.causal`) and the closed loop (:mod:`reduced_model.walking.closed_loop`)
are its two uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import batch as B
from ..biped import other_side
from ..body import RigidBody
from ..control.swing import SwingLaw, SwingStart
from ..dynamics.stop import StopReason
from ..hybrid.impact import relocked_state, rolling_axis, strike_impact
from ..hybrid.steps import StepRun, StepStart, run_steps
from ..models.protocol import StepPrediction
from ..solvers.base import StancePhase
from ..spatial import inverse_pose
from .inputs import StrikeState, WalkInputs, momentum_in_frame

__all__ = [
    "CausalVariant",
    "CAUSAL_VARIANTS",
    "CausalStep",
    "start_from_strike",
    "make_law",
    "run_walker",
    "com_velocity",
    "ankle_pitch_axis_in_foot",
]


@dataclass(frozen=True)
class CausalVariant:
    """The push-off's reading and whether the swing servos' lag is modelled. Push-off: the law's
    plantar-flexion angle ``theta(t)`` as a torque about the stance ankle's pitch axis:
    ``"servo"`` reads it as the locking servo's torque ``k_lock theta`` (the ankle held by the
    locked body), ``"none"`` leaves it out; a push-off is a change of the body's shape, neither
    reading is the physics, both are stated. Lag: the servos' ramp lag ``2 zeta / omega`` (40 ms
    for the default gains) delays the swing path's time argument."""

    push_off: str = "servo"
    lag: bool = True

    def __post_init__(self):
        if self.push_off not in ("servo", "none"):
            raise ValueError(f"push_off must be 'servo' or 'none', got {self.push_off!r}")

    @property
    def label(self) -> str:
        return f"causal, push-off {self.push_off}, {'lag' if self.lag else 'no lag'}"


CAUSAL_VARIANTS = (CausalVariant("servo", True), CausalVariant("none", True))


@dataclass
class CausalStep:
    """The reduced walker's step ``k`` (from heel strike ``k`` to its predicted heel strike
    ``k + 1``) and what it was started from; :meth:`prediction` is its
    :class:`~reduced_model.models.protocol.StepPrediction`."""

    index: int
    stance: str
    t_strike: float
    status: str
    t_step: float  # s, predicted duration (nan if no strike)
    trail: np.ndarray  # (n, 3): t, x, y
    landing: np.ndarray  # predicted contact point of the landing foot (floor xy), nan if none
    vcom_next: np.ndarray  # predicted CoM velocity just before heel strike k+1
    w_post: np.ndarray  # world angular velocity of the locked body after impact k (Eq. 27)
    vcom_post: np.ndarray  # CoM velocity after impact k
    energy_lost_J: float  # Eq. 27
    y_end: np.ndarray | None
    push_off_work_J: float
    com_strike: np.ndarray | None = None  # CoM at heel strike k (world), the body locked at q_k
    com_next: np.ndarray | None = None  # CoM just before heel strike k+1 (world), None if none
    L_contact_post: np.ndarray | None = None  # angular momentum about the new contact, world

    @property
    def struck(self) -> bool:
        return self.status.startswith(StopReason.STRIKE)

    def prediction(self) -> StepPrediction:
        """The step as the protocol's record (the end-of-step fields ``None`` without a strike)."""
        ok = self.struck
        heading = None
        if ok and self.com_strike is not None:
            d = self.com_next - self.com_strike
            heading = math.atan2(float(d[1]), float(d[0]))
        return StepPrediction(
            index=self.index,
            stance=self.stance,
            t_strike=self.t_strike,
            status=self.status,
            step_time_s=self.t_step if ok else None,
            landing_xy_m=self.landing if ok else None,
            com_next_m=self.com_next if ok else None,
            vcom_next_m_s=self.vcom_next if ok else None,
            vcom_post_m_s=self.vcom_post,
            w_post_rad_s=self.w_post,
            L_contact_post=self.L_contact_post,
            heading_rad=heading,
            energy_lost_J=self.energy_lost_J,
            trail=self.trail if len(self.trail) else None,
        )


def ankle_pitch_axis_in_foot(q_roll: float) -> np.ndarray:
    """The ankle pitch axis in the foot frame: the foot is ``Ry(pitch) Rx(roll)`` of the shank, so
    the pitch axis (``y`` before the roll) is ``Rx(roll)^T e_y``."""
    c, s = math.cos(q_roll), math.sin(q_roll)
    return np.array([0.0, c, -s])


def _scaled_inertia(body: RigidBody, scale: float) -> RigidBody:
    """``body`` with its rotational inertia about the CoM scaled by ``scale`` (a wrong inertia)."""
    I = body.inertia.copy()
    c = body.com
    Ch = np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])
    Ic = I[:3, :3] + body.mass * Ch @ Ch
    I[:3, :3] = scale * Ic - body.mass * Ch @ Ch
    return RigidBody.from_spatial_inertia(I, body.feet, body.name)


def start_from_strike(
    inp: WalkInputs, strike: StrikeState, *, inertia_scale: float = 1.0, spin_row: bool = True
) -> StepStart:
    """The start of a step from its heel-strike state only (:class:`StrikeState`: the
    configuration of impact, the stance foot's pose, the total momentum before the strike):
    Eq. 27 on the locked inertia at ``q`` in the stance foot frame (``T_- = I^-1 P_-``,
    :func:`reduced_model.hybrid.impact.strike_impact`), the rolling phase after it, and the swing
    law's constants (:class:`~reduced_model.control.swing.SwingStart`). ``inertia_scale`` scales
    the locked rotational inertia about the CoM and ``spin_row=False`` drops the no-spin row of
    Eq. 27: the perturbations of the tests. A post-impact state the rolling model refuses is a
    start without a phase (``failure``: ``"invalid_start:<why>"``)."""
    desc, spin = inp.model, inp.spin
    st, sw = strike.stance, other_side(strike.stance)
    q = strike.q
    body = desc.locked_body(q, f"{st}_foot")
    if inertia_scale != 1.0:
        body = _scaled_inertia(body, inertia_scale)
    H0 = np.asarray(strike.H_w_foot, float)
    P = momentum_in_frame(np.asarray(strike.P_world, float), H0)
    R = H0[:3, :3]
    rec = strike_impact(
        body, R, H0[:3, 3], np.linalg.solve(body.inertia, P), st, from_foot=sw, spin=spin,
        spin_row=spin_row, index=strike.index, t=strike.t_strike,
    )  # fmt: skip
    poses = desc.segment_poses(q)
    sgn = 1.0 if sw == "left" else -1.0
    hip = np.array([0.0, sgn * 0.5 * desc.hip_width, 0.0])
    sole = desc.locked_body(q, f"{sw}_foot").foot(sw)
    data = SwingStart(
        H_bp=inverse_pose(poses[f"{st}_foot"]),
        hip=hip,
        sgn=sgn,
        lift=poses[f"{sw}_foot"][:3, 3] - hip,
        c_sole=np.asarray(sole.center, float),
        R_sole=np.asarray(sole.R_fb, float),
    )
    try:
        # the old stance foot may touch the floor at the strike: only the stance foot is checked
        y0 = relocked_state(body, st, R, rec, spin=spin, other_feet=False)
    except ValueError as exc:
        return StepStart(strike, rec, None, f"invalid_start:{exc}", data)
    roll = float(q.get(f"{st}_ankle_roll", 0.0))
    phase = StancePhase(body, st, sw, y0, strike.t_strike, ankle_pitch_axis_in_foot(roll))
    return StepStart(strike, rec, phase, None, data)


def make_law(inp: WalkInputs, starts: list[StepStart], variant: CausalVariant) -> SwingLaw:
    """The controller's laws on the reduced state of the steps ``starts``: ``inp.laws`` (a class
    with :class:`~reduced_model.control.swing.SwingLaw`'s signature), the parametric biped's
    :class:`~reduced_model.control.swing.SwingLaw` by default."""
    p = inp.params
    law = SwingLaw if inp.laws is None else inp.laws
    return law(
        p,
        inp.model,
        inp.legs,
        starts,
        lag_s=2.0 * p.swing_zeta / p.swing_omega if variant.lag else 0.0,
        push_gain=p.lock_stiffness if variant.push_off == "servo" else 0.0,
    )


def com_velocity(y: np.ndarray, com_b: np.ndarray) -> np.ndarray:
    """The CoM velocity (world) of a body rolling without slip in state ``y``, CoM ``com_b`` in
    the body frame."""
    R = B.quat_to_matrix(y[None, :4])[0]
    c = y[4:7] + R @ com_b
    w = np.zeros(3)
    w[: len(y) - 9] = y[9:]
    return np.cross(w, c - np.array([y[7], y[8], 0.0]))


def _com_of(y: np.ndarray, com_b: np.ndarray) -> np.ndarray:
    Rb = B.quat_to_matrix(y[None, :4])[0]
    return y[4:7] + Rb @ com_b


def _momentum_about_contact(body: RigidBody, H: np.ndarray, rec) -> np.ndarray:
    """The angular momentum (world) about the new contact point just after the impact ``rec`` of
    ``body``, whose frame is at ``H``: ``R h + (o - c) x R p`` with ``(h, p) = I T_+``."""
    m = body.inertia @ rec.T_plus
    R, o = H[:3, :3], H[:3, 3]
    c = np.array([*rec.contact_floor_m, 0.0])
    return R @ m[:3] + np.cross(o - c, R @ m[3:])


def _record(spin):
    """``finish`` of :func:`run_walker`: a step as a :class:`CausalStep`."""

    def finish(start: StepStart, r, law, j) -> CausalStep:
        s, rec, ph = start.strike, start.impact, start.phase
        body = ph.body if ph is not None else None
        H = np.asarray(s.H_w_foot, float)
        com0 = None if body is None else H[:3, :3] @ body.com + H[:3, 3]
        ok = r is not None and r.y_end is not None
        return CausalStep(
            index=s.index,
            stance=s.stance,
            t_strike=s.t_strike,
            status=r.status if r is not None else start.failure,
            t_step=r.t_stop if ok else float("nan"),
            trail=r.trail if r is not None else np.zeros((0, 3)),
            landing=law.landing_point(j, r.t_stop, r.y_end) if ok else np.full(2, np.nan),
            vcom_next=com_velocity(r.y_end, body.com) if ok else np.full(3, np.nan),
            w_post=rolling_axis(rec, spin),
            vcom_post=rec.vcom_plus_world,
            energy_lost_J=rec.energy_lost_J,
            y_end=r.y_end if r is not None else None,
            push_off_work_J=r.push_off_work_J if r is not None else 0.0,
            com_strike=com0,
            com_next=_com_of(r.y_end, body.com) if ok else None,
            L_contact_post=None if body is None else _momentum_about_contact(body, H, rec),
        )

    return finish


def run_walker(
    inp: WalkInputs,
    strikes: list[StrikeState],
    n_steps: int,
    variant: CausalVariant,
    *,
    dt: float,
    method: str = "auto",
    **perturb,
) -> list[list[StepRun]]:
    """``n_steps`` steps of the reduced walker from each of ``strikes``
    (:func:`reduced_model.hybrid.steps.run_steps`): begun by :func:`start_from_strike`
    (``perturb``: its perturbations, at every step), driven by :func:`make_law`, recorded as
    :class:`CausalStep` (each :class:`~reduced_model.hybrid.steps.StepRun`'s ``record``),
    integrated by ``method`` (:func:`reduced_model.solvers.simulate_steps`)."""
    return run_steps(
        list(strikes),
        n_steps,
        begin=lambda s: start_from_strike(inp, s, **perturb),
        make_law=lambda starts: make_law(inp, starts, variant),
        finish=_record(inp.spin),
        spin=inp.spin,
        dt=dt,
        method=method,
    )
