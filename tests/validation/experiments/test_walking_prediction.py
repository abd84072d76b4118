"""The causal one-step predictor, the shared controller laws, baselines and skill, and
perturbation tests showing that every reported prediction metric can move.

One short walk (8 warm-up + 6 compared steps, 30 % legs) is shared by the module (and walked once
with tests/reduced_model/test_models.py's: conftest's ``default_biped_walk``)."""

from __future__ import annotations

import copy
import inspect
import math

import numpy as np
import pytest

from mujoco_models.walkers.biped import WalkerDesign
from mujoco_models.walkers.params import GaitParams
from mujoco_models.walkers.robots import ROBOTS
from mujoco_models.walkers.run import walk
from reduced_model.control import laws as GL
from reduced_model.control.laws import rot_y, rot_z
from reduced_model.gait import gait_geometry
from reduced_model.models.registry import get_model
from reduced_model.walking.causal import predict_causal
from reduced_model.walking.steps import CausalVariant
from validation.experiments.walking.inputs import inputs_from_run
from validation.experiments.walking.skill import (
    BASELINES,
    METRICS,
    baseline,
    measured_steps,
    predicted_local,
    skill_table,
    step_errors,
)

WARMUP, STEPS = 8, 6
NONE = CausalVariant("none", True)


@pytest.fixture(scope="module")
def run(default_biped_walk):
    return default_biped_walk(WARMUP + STEPS)


@pytest.fixture(scope="module")
def compared(run):
    return list(range(WARMUP, len(run.completed_steps)))


def _errors(run, compared, **perturb):
    """The paper's model (push-off none, servo lag: :data:`NONE`), ``perturb``-ed, through the
    protocol, scored by the comparison code."""
    meas = measured_steps(run, range(WARMUP - 2, len(run.completed_steps)))
    model = get_model("paper_no_push_off").replace(**perturb)
    assert model.variant == NONE
    preds = {
        p.index: predicted_local(p, meas[p.index])
        for p in model.predict_steps(inputs_from_run(run), compared)
        if p.status.startswith("foot_strike")
    }
    return step_errors(preds, meas, compared)


# ---- the shared laws -------------------------------------------------------------------------


def test_landing_point_against_hand_computation():
    p = GaitParams(heading_rad=0.3)
    com, v = np.array([1.0, 2.0, 0.8]), np.array([0.4, -0.1, 0.0])
    land, v_fwd = GL.landing_point(p, com, v, 0.3, 0.5, 1.0, 3.5, 0.05)
    c, s = math.cos(0.3), math.sin(0.3)
    vf, vl = c * 0.4 - s * 0.1, -s * 0.4 - c * 0.1
    fwd = min(max(vf * p.swing_time_s / 2 + p.k_speed * (vf - 0.5), -0.05), 0.2)
    lat = p.step_half_width_m + p.k_lateral * vl / 3.5
    assert v_fwd == pytest.approx(vf, abs=1e-12)
    np.testing.assert_allclose(
        land, [1 + c * fwd - s * lat, 2 + s * fwd + c * lat, 0.05], atol=1e-12
    )


def test_landing_point_minimum_width_against_hand_computation():
    """The humanoids' placement: the capture point, but at least ``min_width_m`` beside the
    stance ankle (here the capture point would land 0.08 m beside it: pushed out to 0.15 m)."""
    p = ROBOTS["g1"].params.replace(heading_rad=0.3)
    com, v, foot = np.array([1.0, 2.0, 0.6]), np.array([0.3, 0.4, 0.0]), np.array([1.0, 2.1, 0.05])
    omega0 = float(GL.capture_omega(com[2]))
    assert omega0 == pytest.approx(math.sqrt(9.81 / 0.6), rel=1e-15)
    c, s = math.cos(0.3), math.sin(0.3)
    vf, vl = c * 0.3 + s * 0.4, -s * 0.3 + c * 0.4
    lat_st = -s * (foot[0] - com[0]) + c * (foot[1] - com[1])
    lat = -p.step_half_width_m + p.k_lateral * vl / omega0  # a right swing foot
    assert lat_st - lat < p.min_width_m  # the minimum is active
    lat = lat_st - p.min_width_m
    fwd = min(max(vf * p.swing_time_s / 2 + p.k_speed * (vf - p.v_des), -0.05), 0.2)
    land, v_fwd = GL.landing_point(p, com, v, 0.3, p.v_des, -1.0, omega0, 0.05, foot)
    assert v_fwd == pytest.approx(vf, abs=1e-12)
    np.testing.assert_allclose(
        land, [1 + c * fwd - s * lat, 2 + s * fwd + c * lat, 0.05], atol=1e-12
    )
    with pytest.raises(ValueError, match="foot_st"):
        GL.landing_point(p, com, v, 0.3, p.v_des, -1.0, omega0, 0.05)


def test_the_controller_and_the_reduced_model_call_the_same_laws(run, compared, monkeypatch):
    """One source for the laws: the MuJoCo controller and the causal predictor's swing law both
    call the functions of :mod:`reduced_model.control.laws` (counted through the module)."""
    calls: dict[str, list[str]] = {}
    for name in ("landing_point", "swing_ankle_goal", "swing_foot_rotation", "push_off_amplitude"):
        f = getattr(GL, name)

        def spy(*a, _f=f, _n=name, **k):
            calls.setdefault(_n, []).append(inspect.currentframe().f_back.f_globals["__name__"])
            return _f(*a, **k)

        monkeypatch.setattr(GL, name, spy)
    walk(WalkerDesign(), GaitParams(), steps=1)
    predict_causal(inputs_from_run(run), compared[:1], NONE)
    for name in ("landing_point", "swing_ankle_goal", "swing_foot_rotation"):
        assert {"mujoco_models.walkers.controller", "reduced_model.control.swing"} <= set(
            calls[name]
        ), (name, set(calls[name]))
    assert "mujoco_models.walkers.controller" in calls["push_off_amplitude"]


def test_foot_rotation_matches_the_controllers_rotation_matrices():
    p = GaitParams()
    for h, a in ((0.0, 0.0), (0.4, 0.5), (-1.0, 1.0)):
        np.testing.assert_allclose(
            GL.swing_foot_rotation(p, h, a), rot_z(h) @ rot_y(-p.toe_up_rad * a), atol=1e-14
        )


def test_push_off_closed_form_against_the_controllers_ramp():
    """The controller integrates the push-off tick by tick; the law's closed form must agree."""
    p = GaitParams()
    dt, th, t_po, phis = 1e-3, 0.0, 0.0, np.arange(0.0, 0.45, 1e-3)
    for phi in phis:
        if th > 0.0 or phi / p.swing_time_s >= p.push_off_phase:
            amp = float(GL.push_off_amplitude(p, 0.3, p.v_des))
            th = min(th + p.push_off_rate * max(phi - t_po, 0.0), amp)
        t_po = phi
        assert float(GL.push_off_angle(p, phi, 0.3, p.v_des)) == pytest.approx(th, abs=dt * 0.11)


def test_commands_turn_and_speed_change():
    p = GaitParams(turn_rate_rad_s=0.1, turn_start_s=2.0, v_des_after=0.8, speed_change_s=5.0)
    assert GL.heading_at(p, 1.0) == 0.0 and GL.heading_at(p, 4.0) == pytest.approx(0.2)
    assert GL.v_des_at(p, 4.9) == 0.5 and GL.v_des_at(p, 5.0) == 0.8


# ---- the causal predictor ---------------------------------------------------------------------


def test_causal_prediction_uses_nothing_after_the_heel_strike(run, compared):
    """Corrupt everything MuJoCo recorded after heel strike k: the prediction must not change."""
    k = compared[0]
    ref = predict_causal(inputs_from_run(run), [k], NONE)[0]
    bad = copy.copy(run)
    bad.steps = [copy.copy(s) for s in run.steps]
    s = bad.steps[k]
    s.samples = s.samples * np.nan
    s.post = None
    s.t_end = None
    for j in range(k + 1, len(bad.steps)):
        bad.steps[j] = copy.copy(bad.steps[k - 1])  # a wrong future
    out = predict_causal(inputs_from_run(bad), [k], NONE)[0]
    assert out.status == ref.status
    assert out.t_step == ref.t_step
    np.testing.assert_array_equal(out.trail, ref.trail)
    np.testing.assert_array_equal(out.landing, ref.landing)


def test_causal_predictor_steps_and_errors(run, compared):
    e = _errors(run, compared)
    assert e["model_ok"].all(), "every compared step must end with a strike of the landing foot"
    # stated from the study (docs/walking.md): step time within 5 ms, trail within 5 mm, landing
    # within 80 mm (the model misses the push-off's energy: ~50 mm short)
    assert e["step_time_ms_model"].mean() < 5.0
    assert e["trail_rms_mm_model"].mean() < 5.0
    assert e["landing_mm_model"].mean() < 80.0


# ---- perturbation tests: every metric moves ----------------------------------------------------


def test_every_metric_moves_under_a_wrong_inertia(run, compared):
    e0 = _errors(run, compared)
    e1 = _errors(run, compared, inertia_scale=1.5)
    moved = {
        m: abs(e1[f"{m}_model"].mean() - e0[f"{m}_model"].mean()) / e0[f"{m}_model"].mean()
        for m in METRICS
    }
    print({m: round(v, 3) for m, v in moved.items()})
    for m in ("step_time_ms", "trail_rms_mm", "landing_mm", "vcom_next_mm_s", "vcom_post_mm_s"):
        assert moved[m] > 0.05, f"{m} moved only {100 * moved[m]:.1f} % with the inertia x1.5"
    # the shank's measured rotation is far from the locked body's (ringing): it moves less
    assert moved["w_post_mrad_s"] > 0.005


def test_post_impact_metrics_move_when_eq27_loses_its_no_spin_row(run, compared):
    e0 = _errors(run, compared)
    e1 = _errors(run, compared, spin_row=False)
    for m in ("vcom_post_mm_s", "w_post_mrad_s"):
        assert e1[f"{m}_model"].mean() != pytest.approx(e0[f"{m}_model"].mean(), rel=1e-3), m


# ---- baselines and skill -------------------------------------------------------------------------


def test_skill_scores_on_synthetic_steps():
    """A perfect model has skill 1 against every baseline; a model equal to the same-foot
    baseline has skill 0 against it."""
    rng = np.random.default_rng(0)
    meas = {}
    for k in range(1, 9):
        foot = "right" if k % 2 else "left"
        sg = 1.0 if foot == "right" else -1.0
        t = np.linspace(0, 0.4, 20)
        meas[k] = {
            "stance": foot,
            "T": np.array([0.42 + 0.01 * rng.standard_normal()]),
            "trail": np.column_stack([t, 0.2 * t, sg * 0.01 * t + 1e-3 * rng.standard_normal(20)]),
            "landing": np.array([0.13, sg * 0.2]) + 1e-3 * rng.standard_normal(2),
            "vcom_next": np.array([0.3, sg * 0.25, -0.05]) + 1e-2 * rng.standard_normal(3),
            "vcom_post": np.array([0.3, sg * 0.2, 0.0]) + 1e-2 * rng.standard_normal(3),
            "w_post": np.array([sg * 0.3, 0.4, 0.0]) + 1e-2 * rng.standard_normal(3),
            "vcom_pre": np.array([0.32, sg * 0.22, -0.04]) + 1e-2 * rng.standard_normal(3),
            "w_pre": np.array([sg * 0.1, 0.9, 0.0]) + 1e-2 * rng.standard_normal(3),
        }
    compared = list(range(3, 9))
    perfect = {k: meas[k] for k in compared}
    sk = skill_table(step_errors(perfect, meas, compared), predictor="p", case="c")
    assert np.allclose(sk["skill_same_foot"], 1.0) and np.allclose(sk["skill_mean"], 1.0)
    persist = {k: meas[k - 2] for k in compared}
    sk = skill_table(step_errors(persist, meas, compared), predictor="p", case="c")
    assert np.allclose(sk["skill_same_foot"], 0.0, atol=1e-12)


def test_same_timing_baseline_is_the_pre_impact_value_plus_the_last_same_foot_jump():
    """For the quantities just after impact ``k`` the same-timing baseline is MuJoCo's value just
    before strike ``k`` plus the jump at strike ``k - 2`` (hand-computed here); on steps whose
    impact jump is the same at every strike it is exact while persistence misses by the pre-impact
    state's change; for the other quantities it is the same foot's persistence."""
    rng = np.random.default_rng(1)
    jump = {"vcom_post": np.array([-0.05, 0.02, 0.03]), "w_post": np.array([0.2, -1.1, 0.05])}
    meas = {}
    for k in range(1, 9):
        foot = "right" if k % 2 else "left"
        pre = {"vcom_post": rng.normal(0.3, 0.05, 3), "w_post": rng.normal(0.0, 0.5, 3)}
        meas[k] = {
            "stance": foot,
            "T": np.array([0.42 + 0.01 * k]),
            "trail": np.column_stack([np.linspace(0, 0.4, 5), np.zeros(5), np.zeros(5)]),
            "landing": np.array([0.13, 0.01 * k]),
            "vcom_next": np.array([0.3, 0.01 * k, 0.0]),
            "vcom_post": pre["vcom_post"] + jump["vcom_post"],
            "w_post": pre["w_post"] + jump["w_post"],
            "vcom_pre": pre["vcom_post"],
            "w_pre": pre["w_post"],
        }
    compared = list(range(3, 9))
    for key in ("vcom_post", "w_post"):
        pre_key = key.replace("post", "pre")
        for k in compared:
            hand = meas[k][pre_key] + meas[k - 2][key] - meas[k - 2][pre_key]
            assert np.allclose(baseline(meas, k, key, "same_timing", compared), hand, atol=1e-15)
    err = step_errors({}, meas, compared)
    assert np.allclose(err["vcom_post_mm_s_same_timing"], 0.0, atol=1e-9)
    assert np.allclose(err["w_post_mrad_s_same_timing"], 0.0, atol=1e-9)
    assert (err["vcom_post_mm_s_same_foot"] > 1.0).all()  # the pre-impact state changes
    for name in ("step_time_ms", "landing_mm", "vcom_next_mm_s", "trail_rms_mm"):
        assert np.array_equal(err[f"{name}_same_timing"], err[f"{name}_same_foot"], equal_nan=True)
    persist = {k: meas[k - 2] for k in compared}
    sk = skill_table(step_errors(persist, meas, compared), predictor="p", case="c")
    row = sk.set_index("metric").loc["vcom_post_mm_s"]
    assert set(BASELINES) <= set(sk.columns) and row["same_timing"] < 1e-9 < 1.0 < row["same_foot"]


def test_eq31_step_length_moves_with_the_axes(run, compared):
    """Is Eq. 31's step length an identity of the contacts? No: rotating every rolling axis by a
    random 5 deg about the vertical moves it by more than 3 mm (12 mm measured), so the report's
    3 mm check of Eq. 31 against the measured step length can fail."""
    ks = list(range(WARMUP, len(run.completed_steps)))
    C = [run.steps[k].contact_strike[:2] for k in ks]
    W = [np.array([(-1) ** k * 0.3, 0.4, 0.0]) for k in ks]
    g0 = gait_geometry(C, W, feet=[run.steps[k].stance for k in ks])
    rng = np.random.default_rng(1)
    W2 = []
    for w in W:
        a = math.radians(5.0) * rng.standard_normal()
        W2.append(rot_z(a) @ w)
    g1 = gait_geometry(C, W2, feet=[run.steps[k].stance for k in ks])
    d = (g1["step_length_m"] - g0["step_length_m"]).abs().max()
    assert d > 3e-3, f"Eq. 31 step length moved only {1e3 * d:.2f} mm"


# ---- the closed-loop reduced walker -------------------------------------------------------------


def test_closed_loop_runs_n_steps_on_the_steady_gait(run):
    from reduced_model.walking.closed_loop import closed_loop
    from validation.experiments.walking.closed_loop import divergence_table

    inp = inputs_from_run(run)
    cl = closed_loop(inp, WARMUP, 4)
    assert cl.status == "ok", cl.status
    assert len(cl.steps) == 4 and [p.index for p in cl.steps] == list(range(WARMUP, WARMUP + 4))
    # the first step is the causal predictor's step (same start, same laws; RK4 4 ms vs 2 ms)
    ref = predict_causal(inp, [WARMUP], NONE)[0]
    assert cl.steps[0].t_step == pytest.approx(ref.t_step, abs=2e-4)
    # each later step starts from the model's own state: its strike times are its own sums
    t = [p.t_strike for p in cl.steps]
    np.testing.assert_allclose(np.diff(t), [p.t_step for p in cl.steps[:-1]], atol=1e-12)
    # feet alternate; the new stance sole was placed within the stated gap
    assert [p.stance for p in cl.steps] == [run.steps[k].stance for k in range(WARMUP, WARMUP + 4)]
    assert max(abs(g) for g in cl.sole_gap_m) < 1e-3
    d = divergence_table(cl.prediction(), run)
    assert len(d) == 4 and d["status"].str.startswith("foot_strike").all()
    # the protocol's closed loop is the same run
    assert d.equals(
        divergence_table(get_model("paper_no_push_off").closed_loop(inp, WARMUP, 4), run)
    )


def test_closed_loop_divergence_moves_with_a_wrong_inertia(run):
    from validation.experiments.walking.closed_loop import divergence_table

    inp, model = inputs_from_run(run), get_model("paper_no_push_off")
    d0 = divergence_table(model.closed_loop(inp, WARMUP, 4), run)
    d1 = divergence_table(model.replace(inertia_scale=3.0).closed_loop(inp, WARMUP, 4), run)
    moved = {m: abs(d1[m].mean() - d0[m].mean()) / d0[m].mean() for m in ("step_time_ms",
             "trail_rms_mm", "landing_mm", "vcom_post_mm_s")}  # fmt: skip
    print({m: round(v, 3) for m, v in moved.items()})
    # measured: x1.5 moves these by 5-25 %, x3 by 35-90 %; the closed loop's step time is set by
    # the landing leg's geometry and moves least
    for m in ("trail_rms_mm", "landing_mm", "vcom_post_mm_s"):
        assert moved[m] > 0.1, f"{m} moved only {100 * moved[m]:.1f} % with the inertia x3"


def test_a_landing_target_out_of_the_legs_reach_is_an_outcome_with_its_distance(run, monkeypatch):
    """The leg's angles reach the swing ankle the laws command to within the stated tolerance on
    the steady gait (measured: 0.13-0.24 mm), and the foot-switch records the miss; with the
    tolerance below it, the target is out of reach: the run stops with that reason, the target's
    distance from the hip and the miss, not an invalid start."""
    from reduced_model.control import switch as SW

    infos = []
    orig = SW.next_strike

    def spy(*a, **kw):
        r = orig(*a, **kw)
        infos.append(r.info)
        return r

    monkeypatch.setattr("reduced_model.control.swing.next_strike", spy)
    inp = inputs_from_run(run)
    cl = get_model("paper_no_push_off").closed_loop(inp, WARMUP, 3)
    assert not cl.failed, cl.status
    miss = [i["ankle_miss_m"] for i in infos]
    assert len(miss) == 2 and all(1e-7 < m < SW.MAX_ANKLE_MISS_M / 5 for m in miss), miss
    monkeypatch.setattr(SW, "MAX_ANKLE_MISS_M", 1e-7)
    cl = get_model("paper_no_push_off").closed_loop(inp, WARMUP, 3)
    assert cl.failed and cl.status.startswith(f"step {WARMUP + 1}: out_of_reach:"), cl.status
    reach_mm = float(cl.status.split("target is ")[1].split(" mm")[0])
    assert 0.5 * 1e3 * inp.model.leg_length < reach_mm < 1.2 * 1e3 * inp.model.leg_length


def test_closed_loop_failure_is_a_row_with_its_reason(run, monkeypatch):
    """A foot switch whose sole gap exceeds the stated limit is an invalid start: the run
    records why and at which step, and the unreached steps are rows, not dropped. (The walker is
    robust: inertia x0.02 ... x30 does not make it fail, so the limit is tightened to 1 nm.)"""
    from reduced_model.control import switch as SW
    from validation.experiments.walking import closed_loop as CL

    monkeypatch.setattr(SW, "MAX_SOLE_GAP_M", 1e-9)
    cl = get_model("paper_no_push_off").closed_loop(inputs_from_run(run), WARMUP, 4)
    assert cl.failed and "invalid_start:landing sole" in cl.status
    assert cl.status.startswith(f"step {WARMUP + 1}:")
    d = CL.divergence_table(cl, run)
    assert len(d) == 4 and (d["status"] == "not_reached").sum() == 3
    ex = CL.band_exits(d, cl)
    assert all(v["first_step_out"] == WARMUP + 1 for v in ex.values())


def test_inputs_protocol_and_the_momentum_frame():
    """The biped's description satisfies the predictor's WalkerModel protocol; the momentum's
    change of frame against a hand computation."""
    from reduced_model.walking.inputs import WalkerModel, momentum_in_frame, momentum_to_world

    assert isinstance(WalkerDesign().description(), WalkerModel)
    rng = np.random.default_rng(3)
    P = rng.standard_normal(6)
    a = 0.7
    H = np.eye(4)
    H[:3, :3] = rot_z(a)
    H[:3, 3] = [1.0, -2.0, 0.5]
    L_f = P[:3] - np.cross(H[:3, 3], P[3:])
    np.testing.assert_allclose(
        momentum_in_frame(P, H), np.concatenate([rot_z(-a) @ L_f, rot_z(-a) @ P[3:]]), atol=1e-12
    )
    np.testing.assert_allclose(momentum_to_world(momentum_in_frame(P, H), H), P, atol=1e-12)
