"""The naive baselines as reduced walking models of the protocol, each predicting step ``k`` from
the steps completed by strike ``k`` only (:func:`reduced_model.models.observed.observed_step`):

* ``"persistence"`` (same foot): step ``k - 2``'s quantities, in its own step frame, put in step
  ``k``'s frame. The skill of every model in the arena is against this one; its closed loop
  (:meth:`PersistenceModel.closed_loop`: the last two steps before the start repeated, each
  placed where the previous one landed) is the reference of the closed loops.
* ``"previous"``: step ``k - 1``'s, mirrored to the other foot (``y -> -y``; of a horizontal
  angular momentum ``L_x -> -L_x``).
* ``"regression"``: a causal ridge regression, fitted at every ``k`` on the steps ``j < k``
  completed by then, of each quantity of step ``j`` (in its frame, mirrored to the left foot) on
  the state at strike ``j`` (CoM relative to the contact and CoM velocity, in that frame,
  mirrored), ``beta = (X^T X + lambda I)^-1 X^T Y`` with an unpenalised intercept; fewer than
  ``min_steps`` completed steps: not predicted.

* ``"same_timing"``: knows what the paper's model knows at strike ``k``, MuJoCo's state just
  before the impact, and adds the same foot's last measured impact jump: for the CoM velocity
  and the angular momentum about the new contact just after impact ``k``,
  ``x_post(k) = x_pre(k) + (x_post(k - 2) - x_pre(k - 2))``, the jump turned from step
  ``k - 2``'s frame into step ``k``'s (the pre-impact momentum about the contact is
  ``L_O - c x p`` from ``P_world``). It predicts those two quantities only (the others end at
  strike ``k + 1``, where it would be persistence).

A step without the steps it needs has status ``invalid_start:<why>`` and no prediction. The
persistence baselines and the regression predict the quantities the strike states observe (step
time, landing point, CoM and its velocity at the next strike, the momentum about the stance
contact then, heading); the others (post-impact velocities and momentum, energy, trail) are not
predicted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..walking.inputs import WalkInputs
from .observed import (
    VECTOR_QUANTITIES,
    has_point_state,
    observed_step,
    other_foot,
    step_frame,
    struck_status,
    to_local,
    turned,
)
from .observed import to_world as _to_world_q
from .protocol import ClosedLoopPrediction, StepPrediction
from .registry import register

__all__ = [
    "PersistenceModel",
    "RegressionModel",
    "SameTimingModel",
    "PERSISTENCE",
    "PREVIOUS",
    "REGRESSION",
    "SAME_TIMING",
]


def _mirror(key: str, v: np.ndarray) -> np.ndarray:
    v = np.array(v, float, copy=True)
    for i in VECTOR_QUANTITIES[key][1]:
        v[i] = -v[i]
    return v


def _local_step(inputs: WalkInputs, j: int) -> dict | None:
    """Step ``j`` observed, in its own frame, as if its stance were the left foot; ``turn_rad``:
    the next step frame's yaw relative to this one's."""
    obs = observed_step(inputs, j)
    if obs is None:
        return None
    s = inputs.strikes[j]
    fr = step_frame(s)
    flip = s.stance == "right"
    out = {"step_time_s": obs["step_time_s"]}
    dh = math.remainder(obs["heading_rad"] - fr[1], math.tau)
    out["heading_rad"] = -dh if flip else dh
    turn = math.remainder(step_frame(inputs.strikes[j + 1])[1] - fr[1], math.tau)
    out["turn_rad"] = -turn if flip else turn
    for key in VECTOR_QUANTITIES:
        v = to_local(fr, key, obs[key])
        out[key] = _mirror(key, v) if flip else v
    return out


def _prediction(inputs: WalkInputs, k: int, local: dict) -> StepPrediction:
    """A step-``k`` prediction from quantities in a left-stance step frame (:func:`_local_step`)."""
    s = inputs.strikes[k]
    return _prediction_in(step_frame(s), s.stance, k, s.t_strike, local)


def _prediction_in(fr, stance: str, k: int, t_strike: float, local: dict) -> StepPrediction:
    """Step ``k`` of stance foot ``stance`` from strike time ``t_strike`` in step frame ``fr``,
    from quantities in a left-stance step frame (:func:`_local_step`)."""
    flip = stance == "right"
    world = {}
    for key in VECTOR_QUANTITIES:
        v = _mirror(key, local[key]) if flip else np.asarray(local[key], float)
        world[key] = _to_world_q(fr, key, v)
    h = -local["heading_rad"] if flip else local["heading_rad"]
    return StepPrediction(
        index=k,
        stance=stance,
        t_strike=t_strike,
        status=struck_status(stance),
        step_time_s=float(local["step_time_s"]),
        landing_xy_m=world["landing_xy_m"],
        com_next_m=world["com_next_m"],
        vcom_next_m_s=world["vcom_next_m_s"],
        L_stance_next_xy=world["L_stance_next_xy"],
        heading_rad=math.remainder(fr[1] + h, math.tau),
    )


def _fail(inputs: WalkInputs, k: int, why: str) -> StepPrediction:
    s = inputs.strikes.get(k)
    return StepPrediction(
        index=k,
        stance=s.stance if s else "?",
        t_strike=s.t_strike if s else math.nan,
        status=f"invalid_start:{why}",
    )


@dataclass(frozen=True)
class PersistenceModel:
    """Step ``k - lag``'s quantities as step ``k``'s (module docstring): ``lag`` 2 is the same
    foot's persistence, 1 the previous step's (mirrored)."""

    name: str
    lag: int

    @property
    def label(self) -> str:
        return "persistence (same foot)" if self.lag == 2 else f"step k-{self.lag}"

    def predict_steps(self, inputs: WalkInputs, indices) -> list[StepPrediction]:
        out = []
        for k in indices:
            s = inputs.strikes.get(k)
            prev = _local_step(inputs, k - self.lag)
            if s is None or not has_point_state(s) or prev is None:
                out.append(_fail(inputs, k, f"step {k - self.lag} was not observed"))
            else:
                out.append(_prediction(inputs, k, prev))
        return out

    def closed_loop(self, inputs: WalkInputs, first: int, n_steps: int) -> ClosedLoopPrediction:
        """The baseline walking on its own from strike ``first``, reading only the steps
        completed by then: step ``first + i`` repeats step ``first - lag + (i mod lag)`` in its
        own frame (mirrored for the other foot), each step frame placed at the previous step's
        predicted landing point and turned by the repeated step's own turn; the strike times are
        the sums of the predicted step times. The multi-step reference of the arena's closed
        loops, as :meth:`predict_steps` is the one-step one."""
        s0 = inputs.strikes.get(first)
        if s0 is None:
            raise ValueError(f"step {first} has no recorded heel strike")
        if not has_point_state(s0):
            why = "the strike has no CoM, contact point or mass"
            return ClosedLoopPrediction(
                first=first, n_steps=n_steps, status=f"step {first}: {why}",
                steps=(_fail(inputs, first, why),),
            )  # fmt: skip
        steps, com, status = [], [np.asarray(s0.com_m, float)], "ok"
        fr, stance, t = step_frame(s0), s0.stance, s0.t_strike
        for i in range(n_steps):
            k, j = first + i, first - self.lag + i % self.lag
            local = _local_step(inputs, j)
            if local is None:
                steps.append(StepPrediction(index=k, stance=stance, t_strike=t,
                                            status=f"invalid_start:step {j} was not observed"))
                status = f"step {k}: step {j} was not observed"
                break
            p = _prediction_in(fr, stance, k, t, local)
            steps.append(p)
            com.append(p.com_next_m)
            turn = -local["turn_rad"] if stance == "right" else local["turn_rad"]
            fr = (np.asarray(p.landing_xy_m, float), math.remainder(fr[1] + turn, math.tau))
            stance, t = other_foot(stance), t + p.step_time_s
        return ClosedLoopPrediction(
            first=first, n_steps=n_steps, steps=tuple(steps), status=status,
            com_strike=tuple(com),
        )  # fmt: skip


#: the features of a strike for the regression: CoM - contact (3) and CoM velocity (3), local
def _features(inputs: WalkInputs, j: int) -> np.ndarray:
    s = inputs.strikes[j]
    origin, psi = step_frame(s)
    c, sn = math.cos(psi), math.sin(psi)
    R = np.array([[c, sn, 0.0], [-sn, c, 0.0], [0.0, 0.0, 1.0]])  # world -> local
    r = R @ (np.asarray(s.com_m) - np.asarray(s.contact_m))
    v = R @ (np.asarray(s.P_world)[3:] / s.mass_kg)
    if s.stance == "right":
        r[1], v[1] = -r[1], -v[1]
    return np.concatenate([r, v])


_TARGETS = ("step_time_s", "heading_rad", *VECTOR_QUANTITIES)


@dataclass(frozen=True)
class RegressionModel:
    """The causal ridge regression (module docstring); ``ridge`` ``lambda`` on standardised
    features, ``min_steps`` the fewest completed steps it fits on."""

    name: str = "regression"
    ridge: float = 1e-2
    min_steps: int = 4

    @property
    def label(self) -> str:
        return "causal regression"

    def predict_steps(self, inputs: WalkInputs, indices) -> list[StepPrediction]:
        out = []
        for k in indices:
            s = inputs.strikes.get(k)
            if s is None or not has_point_state(s):
                out.append(_fail(inputs, k, "the strike has no CoM, contact point or mass"))
                continue
            done = [j for j in sorted(inputs.strikes) if j + 1 <= k]
            rows = [(j, _local_step(inputs, j)) for j in done]
            rows = [(j, y) for j, y in rows if y is not None]
            if len(rows) < self.min_steps:
                out.append(_fail(inputs, k, f"{len(rows)} completed steps (< {self.min_steps})"))
                continue
            X = np.stack([_features(inputs, j) for j, _ in rows])
            Y = np.stack([np.concatenate([np.atleast_1d(y[t]) for t in _TARGETS]) for _, y in rows])
            mu, sd = X.mean(0), X.std(0)
            sd[sd == 0] = 1.0
            Xs = np.column_stack([np.ones(len(X)), (X - mu) / sd])
            reg = self.ridge * np.eye(Xs.shape[1])
            reg[0, 0] = 0.0
            beta = np.linalg.solve(Xs.T @ Xs + reg, Xs.T @ Y)
            x = np.concatenate([[1.0], (_features(inputs, k) - mu) / sd])
            yk, local, i = x @ beta, {}, 0
            for t in _TARGETS:
                n = VECTOR_QUANTITIES[t][0] if t in VECTOR_QUANTITIES else 1
                local[t] = yk[i : i + n] if n > 1 else float(yk[i])
                i += n
            out.append(_prediction(inputs, k, local))
        return out


def _pre_impact(s) -> tuple[np.ndarray, np.ndarray]:
    """The CoM velocity and the angular momentum about the contact point just before strike
    ``s`` (from its ``P_world``: angular about the world origin, then linear)."""
    P = np.asarray(s.P_world, float)
    c = np.asarray(s.contact_m, float)
    return P[3:] / s.mass_kg, P[:3] - np.cross(c, P[3:])


@dataclass(frozen=True)
class SameTimingModel:
    """The pre-impact state at strike ``k`` plus the same foot's last impact jump (module
    docstring): the post-impact CoM velocity and angular momentum about the new contact."""

    name: str = "same_timing"

    @property
    def label(self) -> str:
        return "same timing (pre-impact state + last same-foot jump)"

    def predict_steps(self, inputs: WalkInputs, indices) -> list[StepPrediction]:
        out = []
        for k in indices:
            s, b = inputs.strikes.get(k), inputs.strikes.get(k - 2)
            if s is None or not has_point_state(s):
                out.append(_fail(inputs, k, "the strike has no CoM, contact point or mass"))
                continue
            if b is None or not has_point_state(b) or b.vcom_post_m_s is None or (
                    b.L_contact_post is None):  # fmt: skip
                out.append(_fail(inputs, k, f"strike {k - 2} has no post-impact measurement"))
                continue
            v_pre, L_pre = _pre_impact(s)
            vb, Lb = _pre_impact(b)
            fk, fb = step_frame(s), step_frame(b)
            out.append(StepPrediction(
                index=k, stance=s.stance, t_strike=s.t_strike,
                status=struck_status(s.stance),
                vcom_post_m_s=v_pre + turned(np.asarray(b.vcom_post_m_s) - vb, fb, fk),
                L_contact_post=L_pre + turned(np.asarray(b.L_contact_post) - Lb, fb, fk),
            ))  # fmt: skip
        return out


#: Persistence of the same foot (step ``k - 2``): the arena's reference for skill.
PERSISTENCE = register(PersistenceModel("persistence", 2))
#: The previous step (``k - 1``), mirrored.
PREVIOUS = register(PersistenceModel("previous", 1))
#: The causal ridge regression on earlier steps.
REGRESSION = register(RegressionModel())
#: The pre-impact state plus the same foot's last impact jump (post-impact quantities only).
SAME_TIMING = register(SameTimingModel())
