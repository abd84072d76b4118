"""The walking MuJoCo biped, the reduced model of its steps, gait geometry (Eq. 29-31).

One 30-step walk (10 warm-up + 20 compared) is shared by the module; the checks against it use
independent computations where possible: the energy balance from MuJoCo's own forces, the joint
wrench against a static balance, the batched step integrator against the adaptive reference
integrator, the inverse kinematics against the description's forward kinematics.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from mujoco_models.biped import build_biped
from mujoco_models.state import joint_wrench_on_parent
from mujoco_models.walkers.biped import WalkerDesign
from mujoco_models.walkers.params import GaitParams
from mujoco_models.walkers.run import walk
from reduced_model.biped import parametric_biped
from reduced_model.control.laws import leg_ik
from reduced_model.solvers import simulate, simulate_steps
from reduced_model.walking.replay import ReplayLaw, ReplayStrike, Variant, replay_start
from validation.cli import main
from validation.experiments.walking.compare import comparison_table, geometry_table
from validation.experiments.walking.predict import Reader, predict_variants, replay_step

WARMUP, STEPS = 10, 20


@pytest.fixture(scope="module")
def run():
    return walk(WalkerDesign(), GaitParams(), steps=WARMUP + STEPS)


@pytest.fixture(scope="module")
def preds(run):
    variants = [Variant("one_step", False), Variant("one_step", True), Variant("free", False)]
    P = predict_variants([run], variants, first_step=WARMUP)
    return {v: P[(0, v)] for v in variants}


# ---- the MuJoCo gait ---------------------------------------------------------------------------


def test_walks_thirty_steps_without_falling(run):
    assert not run.fell, run.message
    assert run.stop_reason == "steps"
    assert len(run.completed_steps) >= WARMUP + STEPS


def test_step_table_columns_and_values(run):
    tab = run.step_table()
    for c in (
        "period_s",
        "step_length_m",
        "step_width_m",
        "speed_m_s",
        "heading_deg",
        "double_support_ms",
        "push_off_work_J",
        "contact_work_J",
        "work_stance_hip_J",
        "work_swing_knee_J",
        "energy_balance_residual_J",
        "stance_contact_lost_ms",
    ):
        assert c in tab.columns
    steady = tab[tab["step"] >= WARMUP]
    # a regular gait: the period varies by less than 2 %, every step moves forward
    assert steady["period_s"].std() < 0.02 * steady["period_s"].mean()
    assert (steady["step_length_m"] > 0.05).all()
    assert (steady["stance_contact_lost_ms"] == 0).all()
    assert (steady["push_off_work_J"] > 0).all(), "the ankle push-off must inject energy"


def test_energy_balance_closes(run):
    """Over each stance (its impact left out), the change of MuJoCo's energy equals the work of
    the actuators plus the contact forces, integrated by the trapezoid rule on the 0.5 ms steps.
    Measured residual ~0.12 J per stance against ~2 J of gross actuator work (the stiff locking
    servos ring at ~200 Hz, which 0.5 ms samples resolve only roughly); a sign or bookkeeping error
    in any work term would show as ~1 J."""
    tab = run.step_table()
    assert tab["energy_balance_residual_J"].abs().max() < 0.2


def test_heading_and_drift(run):
    from validation.experiments.walking.study import gait_summary

    s = gait_summary(run, warmup=WARMUP)
    assert abs(s.heading_error_deg) < 2.0
    assert abs(s.lateral_deviation_m) < 0.05


def test_walk_is_deterministic():
    a = walk(WalkerDesign(), GaitParams(), steps=5)
    b = walk(WalkerDesign(), GaitParams(), steps=5)
    assert len(a.steps) == len(b.steps)
    for sa, sb in zip(a.steps, b.steps, strict=True):
        assert sa.t_strike == sb.t_strike
        np.testing.assert_array_equal(sa.pre.qpos, sb.pre.qpos)
        np.testing.assert_array_equal(sa.pre.qvel, sb.pre.qvel)


@pytest.mark.parametrize("fraction", [0.01, 0.1])
def test_other_leg_shares_walk(fraction):
    r = walk(WalkerDesign().with_leg_mass_fraction(fraction), GaitParams(), steps=12)
    assert not r.fell, r.message
    assert len(r.completed_steps) >= 12


def test_fall_is_detected_and_reported():
    """Without lateral foot placement the rocking is an unstable inverted pendulum (Kuo 1999)."""
    r = walk(WalkerDesign(), GaitParams(k_lateral=-1.0), steps=20, max_time=6.0)
    assert r.fell
    assert r.stop_reason.startswith("fall:")
    assert "at t =" in r.message or "after" in r.message


# ---- building blocks ---------------------------------------------------------------------------


def test_leg_ik_against_forward_kinematics():
    desc = parametric_biped()
    rng = np.random.default_rng(3)
    for _ in range(20):
        side = rng.choice(["left", "right"])
        sgn = 1.0 if side == "left" else -1.0
        q = {
            f"{side}_hip_roll": rng.uniform(-0.2, 0.2),
            f"{side}_hip_pitch": rng.uniform(-0.5, 0.4),
            f"{side}_knee": rng.uniform(0.1, 1.0),
            f"{side}_ankle_pitch": rng.uniform(-0.4, 0.4),
            f"{side}_ankle_roll": rng.uniform(-0.2, 0.2),
        }
        H = desc.segment_poses(q)
        hip = np.array([0.0, sgn * 0.5 * desc.hip_width, 0.0])
        foot = H[f"{side}_foot"]
        ang = leg_ik(foot[:3, 3] - hip, foot[:3, :3], desc.thigh_length, desc.shank_length)
        q2 = dict(
            zip(
                [
                    f"{side}_{j}"
                    for j in ("hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
                ],
                ang,
                strict=True,
            )
        )
        H2 = desc.segment_poses(q2)[f"{side}_foot"]
        np.testing.assert_allclose(H2, foot, atol=1e-9)


def test_joint_wrench_on_parent_against_static_balance():
    """A welded-in-the-air biped held up at its CoM: the leg's wrench on the pelvis is its weight,
    acting through the leg's CoM (no moment about it)."""
    desc = parametric_biped()
    sim = build_biped(desc, joints="weld")
    d = mujoco.MjData(sim.model)
    d.qpos[:7] = [0, 0, 1.5, 1, 0, 0, 0]
    mujoco.mj_forward(sim.model, d)
    M = sim.total_mass
    d.xfrc_applied[1, 2] = M * 9.81
    d.xfrc_applied[1, 3:] = np.cross(d.subtree_com[1] - d.xipos[1], [0, 0, M * 9.81])
    mujoco.mj_forward(sim.model, d)
    assert np.abs(d.qacc).max() < 1e-8
    th = sim.body_id("left_thigh")
    c = d.subtree_com[th].copy()
    W = joint_wrench_on_parent(sim, d, "left_thigh", c)
    m_leg = sum(sim.model.body_mass[sim.body_id(f"left_{s}")] for s in ("thigh", "shank", "foot"))
    np.testing.assert_allclose(W[3:], [0, 0, -m_leg * 9.81], atol=1e-9)
    np.testing.assert_allclose(W[:3], 0.0, atol=1e-9)


def test_batched_integrator_matches_adaptive_reference(run):
    """The fixed-step RK4 batch (2 ms) against simulate (DOP853, events), on real steps
    with push-off and the measured hip wrench applied. Tolerances: 5 um on the contact trail and
    10 us on the strike time (both integrators' errors are far below)."""
    rd = Reader(run)
    spin = run.walker.design.spin
    for idx in (WARMUP, WARMUP + 1):
        inp, _ = replay_step(run, idx, Variant("one_step", True, "ankle_torque"), reader=rd)
        start = replay_start(ReplayStrike(inp), spin=spin)
        task = start.phase
        (res,) = simulate_steps([task], law=ReplayLaw([start], spin=spin), spin=spin)
        t_grid = np.arange(len(inp.push)) * inp.wrench_dt

        def W(t, y, task=task, t_grid=t_grid, inp=inp):
            from reduced_model.spatial import quat_to_matrix

            tr = t - task.t0
            R = quat_to_matrix(y[:4])
            hw = np.array([np.interp(tr, t_grid, inp.hip_world[:, i]) for i in range(6)])
            out = np.zeros(6)
            out[:3] = np.interp(tr, t_grid, inp.push) * task.push_axis + R.T @ hw[:3]
            out[3:] = R.T @ hw[3:]
            return out

        ref = simulate(
            task.body,
            task.stance,
            task.y0,
            spin=run.walker.design.spin,
            duration=1.2,
            sample_dt=None,
            rtol=1e-11,
            atol=1e-13,
            applied_wrench=W,
            strike_feet=(task.landing,),
            t0=task.t0,
            max_step=2e-3,
        )
        assert ref.stop_reason == res.status == f"foot_strike:{task.landing}"
        assert abs((ref.stop_time - task.t0) - res.t_stop) < 1e-5
        c_ref = ref.table[["contact_floor_x_m", "contact_floor_y_m"]].to_numpy()[-1]
        np.testing.assert_allclose(res.trail[-1, 1:], c_ref, atol=5e-6)


# ---- the reduced model against MuJoCo ----------------------------------------------------------


def test_post_impact_twist_rolls_on_the_new_contact(run):
    """Eq. 27 leaves the new contact point at rest (the constraint rows A11 T+ = 0) and removes
    kinetic energy (projection in the kinetic metric)."""
    spin = run.walker.design.spin
    inp, _ = replay_step(run, WARMUP + 2, Variant("one_step", False, "none"))
    start = replay_start(ReplayStrike(inp), spin=spin)
    assert start.impact.energy_lost_J > 0
    y0 = start.phase.y0
    # the rolling state's twist X(r) w has, by construction, the Eq. 27 angular velocity
    np.testing.assert_allclose(y0[9:11], start.impact.w_plus_world[:2], atol=1e-12)


def test_one_step_predictions(preds):
    tab = comparison_table(preds[Variant("one_step", False)])
    assert len(tab) == STEPS
    assert tab["status"].str.startswith("foot_strike").all()
    for c in (
        "trail_rms_mm",
        "trail_frechet_mm",
        "w_plus_rel_err",
        "vcom_plus_err_m_s",
        "energy_lost_pred_J",
        "energy_lost_mj_J",
        "energy_lost_mj_locked_J",
        "step_time_err_s",
        "relative_ke_share",
    ):
        assert c in tab.columns and tab[c].notna().all()
    # measured on this gait (docs/walking.md): ~2.5 mm, ~0.9 %, ~2 ms; bounds with margin
    assert tab["trail_rms_mm"].mean() < 4.0
    assert tab["w_plus_rel_err"].max() < 0.015
    assert tab["step_time_err_s"].abs().mean() < 0.006
    # Eq. 27 predicts the energy of the locked-equivalent motion (hypothesis 2 fails only through
    # the swing leg's own kinetic energy, which MuJoCo loses too)
    rel = (tab["energy_lost_pred_J"] - tab["energy_lost_mj_locked_J"]).abs() / tab[
        "energy_lost_mj_locked_J"
    ]
    assert rel.mean() < 0.15
    assert (tab["energy_lost_mj_J"] > tab["energy_lost_pred_J"]).all()


def test_compensation_reduces_the_trail_error(preds):
    plain = comparison_table(preds[Variant("one_step", False)])["trail_rms_mm"].mean()
    comp = comparison_table(preds[Variant("one_step", True)])["trail_rms_mm"].mean()
    assert comp < plain


def test_free_running_predicts_several_steps(preds):
    tab = comparison_table(preds[Variant("free", False)])
    assert tab["status"].str.startswith("foot_strike").sum() >= 3


def test_walking_directions_eq29_eq30_against_heading(run, preds):
    geo = geometry_table(run, preds[Variant("one_step", False)])
    for c in (
        "heading29_deg",
        "heading30_deg",
        "heading_mj_deg",
        "err29_deg",
        "err30_deg",
        "p_x_m",
        "pbar_x_m",
        "step_length_m",
        "step_length_mj_m",
        "lateral_offset_m",
    ):
        assert c in geo.columns
    ok = geo["err29_deg"].notna()
    assert ok.sum() >= STEPS - 3
    assert geo.loc[ok, "err29_deg"].abs().max() < 1.0
    assert geo.loc[ok, "err30_deg"].abs().max() < 4.0
    # Eq. 31: the distance between consecutive midpoints is the longitudinal step length
    sl = geo["step_length_m"].dropna()
    assert abs(sl.mean() - geo["step_length_mj_m"].mean()) < 0.01
    # the points p_k alternate sides of the centre line (outward-bending trails, Fig. 2)
    lo = geo["lateral_offset_m"].dropna().to_numpy()
    assert np.all(np.sign(lo[1:]) != np.sign(lo[:-1]))
    assert math.isfinite(geo["pbar_x_m"].dropna().iloc[-1])


# ---- command line ------------------------------------------------------------------------------


def test_cli_walk_rejects_bad_arguments(capsys):
    assert main(["walk", "--leg-share", "1.5"]) == 2
    assert "leg-share" in capsys.readouterr().err


# ---- one description of the walker ------------------------------------------------------------


def test_walker_design_is_the_biped_parameters():
    """The walker is described once: its reduced-model description is parametric_biped's with the
    walker's torso, built from the same record the MuJoCo builder takes."""
    from mujoco_models.walkers.biped import build_walker
    from reduced_model.biped import BipedParams

    d = WalkerDesign(leg_mass_fraction=0.1)
    assert isinstance(d, BipedParams)
    a = d.description()
    b = parametric_biped(
        leg_mass_fraction=0.1,
        torso_size=(0.2, 0.25, 0.2),
        torso_com_height=0.0,
        name="walker_10pct_legs",
    )
    assert a.name == b.name == "walker_10pct_legs"
    np.testing.assert_array_equal(a.locked_inertia({}, "pelvis"), b.locked_inertia({}, "pelvis"))
    np.testing.assert_array_equal(
        parametric_biped(d).locked_inertia({}, "pelvis"), a.locked_inertia({}, "pelvis")
    )
    sim = build_walker(d)
    assert sim.total_mass == pytest.approx(d.total_mass)
    with pytest.raises(ValueError, match="leg mass fraction"):
        d.with_leg_mass_fraction(1.5)
    with pytest.raises(TypeError):
        parametric_biped(no_such_parameter=1.0)
