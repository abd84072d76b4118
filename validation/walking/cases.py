"""Walking cases for the prediction study (issue 11): the steady gait and non-steady ones (a turn,
a lateral push, a speed change), each a MuJoCo walk, scored for the causal predictor and the
input-replay diagnostic against the naive baselines (:mod:`validation.walking.skill`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from mujoco_models.gait_controller import GaitParams
from mujoco_models.walk import Push, WalkRun, walk
from mujoco_models.walker import WalkerDesign

from .causal import CAUSAL_VARIANTS, CausalVariant, predict_causal
from .predict import Variant, predict_variants
from .skill import measured_steps, predicted_local, skill_table, step_errors

__all__ = ["WalkCase", "CASES", "CaseResult", "run_case", "score_run"]


@dataclass(frozen=True)
class WalkCase:
    """One walking case: the gait command (``params`` changes) and an optional push."""

    name: str
    gait: dict = field(default_factory=dict)
    push: Push | None = None

    def params(self, base: GaitParams | None = None) -> GaitParams:
        return (base or GaitParams()).replace(**self.gait)


CASES = {
    "steady": WalkCase("steady"),
    "turn": WalkCase("turn", {"turn_rate_rad_s": 0.045, "turn_start_s": 3.0}),
    "push": WalkCase("push", push=Push((0.0, 60.0, 0.0), 6.0, 0.1)),
    "speed_change": WalkCase("speed_change", {"v_des_after": 0.8, "speed_change_s": 5.0}),
}


@dataclass
class CaseResult:
    name: str
    run: WalkRun
    errors: dict[str, pd.DataFrame]  # per predictor label: per-step errors
    skill: pd.DataFrame  # all predictors, all metrics
    replay: list = field(default_factory=list)  # the input-replay StepPredictions


class _Replay:
    """The input-replay diagnostic (:mod:`validation.walking.predict`, one-step mode) in the shape
    the skill tables read: no landing point or next-strike velocity (it takes them from MuJoCo)."""

    def __init__(self, p):
        self.t_strike, self.t_step, self.trail = p.t_strike, p.t_step_pred, p.trail_pred
        self.landing = np.full(2, np.nan)
        self.vcom_next = np.full(3, np.nan)
        self.vcom_post, self.w_post = p.vcom_plus_pred, p.w_plus_pred
        self.ok = p.status.startswith("foot_strike")


def score_run(
    run: WalkRun,
    *,
    first: int,
    name: str,
    variants: tuple[CausalVariant, ...] = CAUSAL_VARIANTS,
    replay: bool = True,
) -> CaseResult:
    """Causal predictions (every variant) and, if ``replay``, the input-replay diagnostic of the
    steps ``first ...`` of ``run``, scored against the baselines."""
    last = len(run.completed_steps)
    compared = [k for k in range(first, last) if run.steps[k].post is not None]
    meas = measured_steps(run, range(max(first - 2, 1), last))
    errors, tabs, P = {}, [], []
    for v in variants:
        preds = {}
        for p in predict_causal(run, compared, v):
            if p.status.startswith("foot_strike") and p.index in meas:
                preds[p.index] = predicted_local(p, meas[p.index])
        e = step_errors(preds, meas, compared)
        errors[v.label] = e
        tabs.append(skill_table(e, predictor=v.label, case=name))
    if replay and len(compared) >= 1:
        v = Variant("one_step", False, "ankle_torque")
        P = predict_variants([run], [v], first_step=first)[(0, v)]
        preds = {}
        for p in P:
            r = _Replay(p)
            if r.ok and p.index in meas:
                loc = predicted_local(r, meas[p.index])
                loc["landing"] = np.full(2, np.nan)
                loc["vcom_next"] = np.full(3, np.nan)
                preds[p.index] = loc
        e = step_errors(preds, meas, compared)
        lab = "input replay (diagnostic)"
        errors[lab] = e
        tabs.append(skill_table(e, predictor=lab, case=name))
    return CaseResult(name, run, errors, pd.concat(tabs, ignore_index=True), P)


def run_case(
    case: WalkCase,
    *,
    design: WalkerDesign | None = None,
    params: GaitParams | None = None,
    warmup: int = 10,
    steps: int = 16,
    **kw,
) -> CaseResult:
    """Walk ``case`` (``warmup + steps`` heel strikes) and score it (:func:`score_run`)."""
    run = walk(design or WalkerDesign(), case.params(params), steps=warmup + steps, push=case.push)
    return score_run(run, first=warmup, name=case.name, **kw)
