"""The field's point-foot template models as reduced walking models of the protocol: LIP (Kajita
et al., IROS 2001; :mod:`reduced_model.templates.lip`) and ALIP (Gong and Grizzle, 2020 / ICRA
2021; :mod:`reduced_model.templates.alip`), registered as ``"lip"`` and ``"alip"``.

Both predict step ``k`` from strike ``k``'s state only (``StrikeState.com_m``, ``contact_m``,
``mass_kg``, ``P_world``; the durations of the steps before it): the point foot is the new stance
contact ``p``, the pendulum height ``H = c_z - p_z`` at the strike (times ``height_scale``, the
perturbation of the tests), the step time from a causal rule of
:mod:`reduced_model.templates.timing` (default: the previous step's duration; the first step the
controller's nominal ``swing_time_s``).

* LIP: the CoM velocity is continuous through the strike (``vcom_post = (v_x, v_y, 0)``), then
  (L2) for the step time: ``com_next``, ``vcom_next`` (``v_z = 0``, the height constant); the
  momenta are the point mass's, ``L_p = m (c - p) x v`` (A1 with ``L_com = 0``).
* ALIP: the state ``(x_c, ell)`` about ``p`` from the whole pre-strike momentum, (A1)-(A3):
  ``L_p = L_O - p x m v`` (``L_com`` included), unchanged through the impact (A2), so
  ``L_contact_post`` is that ``L_p``; (A5) for the step time gives ``x_c`` and ``ell`` at the next
  strike (A6): ``com_next = p + x_c``, ``vcom_next = ell / (m H)`` (A4's approximation) and
  ``L_stance_next_xy = (-ell_y, ell_x)`` (A3 inverted). Its post-impact CoM velocity is not
  predicted (ALIP's state is the momentum, not the velocity).

Both: the landing point is the controller's placement law
(:func:`reduced_model.control.laws.landing_point`) on the predicted pre-strike CoM state, at the
commanded heading and speed of the predicted strike time, plus the sole's offset from the ankle
measured at strike ``k`` (rotated by the change of heading); the heading is that of the predicted
CoM displacement. Not predicted: the post-impact angular velocity, the energy lost at the strike,
the contact trail (a point foot has none).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..control import laws
from ..templates import alip, lip
from ..templates.timing import StepTimeRule, step_time
from ..walking.inputs import StrikeState, WalkInputs
from .observed import has_point_state, other_foot, previous_durations, struck_status
from .protocol import ClosedLoopPrediction, StepPrediction
from .registry import register

__all__ = ["TemplateModel", "LIP", "ALIP"]

_KINDS = ("lip", "alip")


def _rotz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class TemplateModel:
    """LIP or ALIP (``kind``) as a :class:`~reduced_model.models.protocol.ClosedLoopModel`
    (module docstring). ``step_time_rule``: a :class:`StepTimeRule`; ``height_scale``: the
    pendulum height's factor (1: the measured one)."""

    name: str
    kind: str
    step_time_rule: str = StepTimeRule.PREVIOUS_STEP_DURATION
    height_scale: float = 1.0

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"unknown template kind {self.kind!r}; valid: {list(_KINDS)}")
        if not (math.isfinite(self.height_scale) and self.height_scale > 0):
            raise ValueError(f"height_scale must be positive, got {self.height_scale!r}")
        StepTimeRule(self.step_time_rule)

    @property
    def label(self) -> str:
        return {"lip": "LIP (Kajita)", "alip": "ALIP (Gong & Grizzle)"}[self.kind]

    def replace(self, **changes) -> TemplateModel:
        return dataclasses.replace(self, **changes)

    def predict_steps(self, inputs: WalkInputs, indices) -> list[StepPrediction]:
        """Each step of ``indices`` from its own strike state (module docstring)."""
        return [self._step(inputs, k) for k in indices]

    def closed_loop(self, inputs: WalkInputs, first: int, n_steps: int) -> ClosedLoopPrediction:
        """The template walking on its own from strike ``first`` (reading only the strikes up to
        it): each step is :meth:`predict_steps`'s on the template's own previous strike, the
        support transferred to its predicted landing point with the CoM state continuous (LIP's
        (L6); ALIP's (A7): ``ell`` unchanged, ``v_z = 0``), the new foot's yaw the commanded
        heading at the strike, its sole offset from the ankle that of strike ``first``
        (mirrored for the other foot); the step time by the model's rule on its own steps."""
        strikes = {j: s for j, s in inputs.strikes.items() if j <= first}
        if first not in strikes:
            raise ValueError(f"step {first} has no recorded heel strike (steps {sorted(strikes)})")
        steps, com, states, status = [], [strikes[first].com_m], [], "ok"
        for k in range(first, first + n_steps):
            s = strikes[k]
            p = self._step(dataclasses.replace(inputs, strikes=strikes), k)
            steps.append(p)
            states.append(s)
            if not p.struck or p.landing_xy_m is None:
                status = f"step {k}: {p.status if not p.struck else 'no placement law'}"
                break
            com.append(p.com_next_m)
            strikes[k + 1] = self._next_strike(s, p, inputs, strikes[first])
        return ClosedLoopPrediction(
            first=first, n_steps=n_steps, steps=tuple(steps), status=status,
            com_strike=tuple(com), strikes=tuple(states),
        )  # fmt: skip

    def _next_strike(self, s: StrikeState, p: StepPrediction, inputs, s0) -> StrikeState:
        """The template's strike ``k + 1`` after its step ``p`` (:meth:`closed_loop`)."""
        t = p.t_strike + p.step_time_s
        psi = laws.heading_at(inputs.params, t)
        R0 = np.asarray(s0.H_w_foot)[:3, :3]
        off = _rotz(-math.atan2(R0[1, 0], R0[0, 0])) @ (
            np.asarray(s0.contact_m)[:2] - np.asarray(s0.H_w_foot)[:2, 3]
        )
        stance = other_foot(s.stance)
        if stance != s0.stance:
            off = off * np.array([1.0, -1.0])
        contact = np.array([p.landing_xy_m[0], p.landing_xy_m[1], s0.contact_m[2]])
        H = np.eye(4)
        H[:2, :2] = _rotz(psi)
        H[:2, 3] = contact[:2] - _rotz(psi) @ off
        H[2, 3] = s0.H_w_foot[2, 3]
        m = float(s.mass_kg)
        mv = m * np.asarray(p.vcom_next_m_s, float)
        if self.kind == "alip":  # (A2) with v_z = 0: the horizontal ell is the same about p_new
            L_p = np.array([p.L_stance_next_xy[0], p.L_stance_next_xy[1], 0.0])
        else:
            L_p = np.cross(p.com_next_m - contact, mv)
        P = np.concatenate([L_p + np.cross(contact, mv), mv])
        return StrikeState(
            s.index + 1, stance, t, {}, H, P,
            com_m=np.asarray(p.com_next_m, float), contact_m=contact, mass_kg=m,
        )  # fmt: skip

    def _fail(self, s: StrikeState | None, k: int, why: str) -> StepPrediction:
        return StepPrediction(
            index=k,
            stance=s.stance if s else "?",
            t_strike=s.t_strike if s else math.nan,
            status=f"invalid_start:{why}",
        )

    def _step(self, inputs: WalkInputs, k: int) -> StepPrediction:
        s = inputs.strikes.get(k)
        if s is None:
            return self._fail(None, k, "no recorded strike")
        if not has_point_state(s):
            return self._fail(s, k, "the strike has no CoM, contact point or mass")
        nominal = getattr(inputs.params, "swing_time_s", None)
        try:
            T = step_time(
                self.step_time_rule,
                nominal_swing_time_s=nominal,
                previous_step_durations_s=previous_durations(inputs, k),
            )
        except ValueError as e:
            return self._fail(s, k, str(e))
        m = float(s.mass_kg)
        c, p = np.asarray(s.com_m, float), np.asarray(s.contact_m, float)
        P = np.asarray(s.P_world, float)
        v = P[3:] / m
        H = self.height_scale * (c[2] - p[2])
        if H <= 0:
            return self._fail(s, k, f"the CoM is not above the contact (H = {H:.3g} m)")
        zc = c[2]
        if self.kind == "lip":
            w = lip.omega(H)
            x_T, v_T = lip.propagate(c[:2], v[:2], p[:2], T, omega=w)
            com_next = np.array([x_T[0], x_T[1], zc])
            vcom_next = np.array([v_T[0], v_T[1], 0.0])
            vcom_post = np.array([v[0], v[1], 0.0])
            L_post = alip.angular_momentum_about(p, c, vcom_post, mass=m)
            L_next = alip.angular_momentum_about(p, com_next, vcom_next, mass=m)[:2]
        else:
            L_post = P[:3] - np.cross(p, P[3:])  # (A1)-(A2): about p, unchanged by the impact
            ell = alip.planar_momentum(L_post)
            x_c, ell_T = alip.propagate(c[:2] - p[:2], ell, T, mass=m, height=H)
            com_next = np.array([p[0] + x_c[0], p[1] + x_c[1], zc])
            vcom_next = np.array([ell_T[0], ell_T[1], 0.0]) / (m * H)
            vcom_post = None
            L_next = np.array([-ell_T[1], ell_T[0]])
        land = self._landing(inputs, s, com_next, vcom_next, s.t_strike + T)
        d = com_next - c
        return StepPrediction(
            index=k,
            stance=s.stance,
            t_strike=s.t_strike,
            status=struck_status(s.stance),
            step_time_s=float(T),
            landing_xy_m=land,
            com_next_m=com_next,
            vcom_next_m_s=vcom_next,
            vcom_post_m_s=vcom_post,
            L_contact_post=L_post,
            L_stance_next_xy=L_next,
            heading_rad=math.atan2(float(d[1]), float(d[0])),
        )

    def _landing(self, inputs, s: StrikeState, com, vcom, t_next) -> np.ndarray | None:
        """The controller's placement law on the predicted pre-strike state (module docstring),
        ``None`` for laws' parameters that are not the gait controller's."""
        p = inputs.params
        need = ("swing_time_s", "k_speed", "step_half_width_m", "k_lateral", "capture_height")
        if p is None or not all(hasattr(p, a) for a in need):
            return None
        leg = getattr(inputs.model, "leg_length", None)
        if p.capture_height == "leg" and leg is not None:
            omega0 = laws.capture_omega(leg)
        else:
            omega0 = laws.capture_omega(com[2])
        swing = "left" if s.stance == "right" else "right"
        sgn = 1.0 if swing == "left" else -1.0
        heading = laws.heading_at(p, t_next)
        ankle_st = np.asarray(s.H_w_foot)[:3, 3]
        land, _ = laws.landing_point(
            p, com, vcom, heading, laws.v_des_at(p, t_next), sgn, omega0, 0.0, ankle_st
        )
        R = np.asarray(s.H_w_foot)[:3, :3]
        psi = math.atan2(R[1, 0], R[0, 0])
        offset = np.asarray(s.contact_m)[:2] - ankle_st[:2]
        return np.asarray(land)[:2] + _rotz(heading - psi) @ offset


#: LIP (Kajita et al. 2001), the previous step's duration as its step time.
LIP = register(TemplateModel("lip", "lip"))
#: ALIP (Gong & Grizzle 2020/2021), the previous step's duration as its step time.
ALIP = register(TemplateModel("alip", "alip"))
