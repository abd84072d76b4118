"""Reduced walking models behind one protocol (:mod:`reduced_model.models`): the registry, the
paper's model as a protocol model, and a second, test-only model (persistence) plugged in beside
it and scored by the same comparison code (:func:`validation.experiments.walking.gait_cases.score_run`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest

from reduced_model.biped import other_side
from reduced_model.models import registry
from reduced_model.models.protocol import ClosedLoopModel, ReducedWalkingModel, StepPrediction
from reduced_model.models.registry import get_model, model_names, register
from reduced_model.walking.causal import predict_causal
from validation.experiments.walking.gait_cases import score_run
from validation.experiments.walking.inputs import inputs_from_run
from validation.experiments.walking.skill import METRICS, measured_steps

WARMUP, STEPS = 8, 6


@dataclass(frozen=True)
class Persistence:
    """Test-only model: step ``k`` lasts as long as step ``k - 1`` did (both of its strikes are
    known at strike ``k``); it predicts nothing else."""

    name: str = "persistence"
    label: str = "persistence (test)"

    def predict_steps(self, inputs, indices) -> list[StepPrediction]:
        out = []
        for k in indices:
            s, prev = inputs.strike(k), inputs.strikes.get(k - 1)
            out.append(
                StepPrediction(
                    index=k,
                    stance=s.stance,
                    t_strike=s.t_strike,
                    status=f"foot_strike:{other_side(s.stance)}",
                    step_time_s=None if prev is None else s.t_strike - prev.t_strike,
                )
            )
        return out


@pytest.fixture(scope="module")
def run(default_biped_walk):
    return default_biped_walk(WARMUP + STEPS)


def test_the_registry_lists_the_papers_models_and_refuses_what_is_not_one():
    names = model_names()
    assert {"paper", "paper_no_push_off", "paper_no_push_off_no_lag"} <= set(names)
    assert {"lip", "alip", "persistence", "previous", "regression"} <= set(names)
    for n in names:
        m = get_model(n)
        assert isinstance(m, ReducedWalkingModel) and m.name == n
    assert isinstance(get_model("paper"), ClosedLoopModel)
    assert get_model("paper").label == "causal, push-off servo, lag"
    assert get_model("paper_no_push_off").label == "causal, push-off none, lag"
    with pytest.raises(ValueError, match=r"unknown reduced walking model 'no_such_model'; valid: \["):
        get_model("no_such_model")
    with pytest.raises(ValueError, match="not a reduced walking model"):
        register(object())
    with pytest.raises(ValueError, match="registered already"):
        register(Persistence(name="paper"))
    assert not isinstance(Persistence(), ClosedLoopModel)


def test_the_papers_model_is_the_causal_predictor(run):
    """Through the protocol, the paper's model is the causal predictor's steps as records; what it
    cannot predict of a step that did not strike would be ``None``, and it predicts every field
    of the ones that did."""
    inp = inputs_from_run(run)
    ks = list(range(WARMUP, WARMUP + 3))
    model = get_model("paper_no_push_off")
    got = model.predict_steps(inp, ks)
    ref = predict_causal(inp, ks, model.variant)
    for p, c in zip(got, ref, strict=True):
        assert p.struck and p.index == c.index and p.step_time_s == c.t_step
        np.testing.assert_array_equal(p.landing_xy_m, c.landing)
        np.testing.assert_array_equal(p.trail, c.trail)
        for f in ("com_next_m", "vcom_next_m_s", "vcom_post_m_s", "w_post_rad_s", "L_contact_post"):
            assert np.all(np.isfinite(getattr(p, f))), f
        assert p.heading_rad is not None and p.energy_lost_J > 0


def test_a_second_model_is_scored_beside_the_papers(run, monkeypatch):
    """A trivial model plugs in through the protocol (registered by name) and the same comparison
    code scores it beside the paper's: the paper's rows do not move, the new model's step-time
    errors are the hand computation against MuJoCo's strikes, and the quantities it does not
    predict have no steps and no skill (never filled in)."""
    persist = Persistence()
    monkeypatch.setitem(registry.MODELS, persist.name, persist)
    assert get_model("persistence") is persist
    paper = get_model("paper_no_push_off")
    kw = dict(first=WARMUP, name="steady", replay=False, closed_steps=0)
    both = score_run(run, models=(paper, get_model("persistence")), **kw)
    alone = score_run(run, models=(paper,), **kw)
    mine = both.skill[both.skill["predictor"] == paper.label].reset_index(drop=True)
    pd.testing.assert_frame_equal(mine, alone.skill.reset_index(drop=True))
    sk = both.skill[both.skill["predictor"] == persist.label].set_index("metric")
    assert set(sk.index) == set(METRICS)
    assert sk.loc["step_time_ms", "steps"] >= STEPS - 2
    assert np.isfinite(sk.loc["step_time_ms", "model"]) and sk.loc["step_time_ms", "model"] > 0
    for m in set(METRICS) - {"step_time_ms"}:
        assert sk.loc[m, "steps"] == 0 and np.isnan(sk.loc[m, "model"]), m
    meas = measured_steps(run, range(WARMUP, len(run.completed_steps)))
    e = both.errors[persist.label].set_index("step")
    for k in e.index:
        hand = run.steps[k].t_strike - run.steps[k - 1].t_strike - float(meas[k]["T"][0])
        assert e.loc[k, "step_time_ms_model"] == pytest.approx(1e3 * abs(hand), abs=1e-9)
