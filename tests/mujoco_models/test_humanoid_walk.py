"""Unitree G1 (and TALOS) walking in MuJoCo on their ellipsoidal soles: a short walk of the gait
controller of :mod:`mujoco_models.walkers`. The bands are set around the 60-step run of
:func:`mujoco_models.walkers.run.walk` with G1's default parameters (steps 3-60: speed 0.34 m/s,
step length 0.137 m, width 0.29 m, period 0.404 s; see :mod:`mujoco_models.walkers.humanoid`);
the long run itself belongs to the report."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pandas as pd
import pytest

from mujoco_models.walkers.humanoid import LegIK, build_walking_humanoid
from mujoco_models.walkers.params import GaitParams
from mujoco_models.walkers.robots import ROBOTS, TALOS_JOINTS, JointMap
from mujoco_models.walkers.run import walk
from reduced_model.biped import SIDES

STEPS = 6


@pytest.fixture(scope="module")
def g1_sim():
    return build_walking_humanoid("g1")


@pytest.fixture(scope="module")
def short_walk(g1_sim):
    return walk("g1", steps=STEPS, sim=g1_sim)


def test_short_walk_does_not_fall(short_walk):
    assert short_walk.stop_reason == "steps", short_walk.stop_reason
    assert len(short_walk.step_table()) == STEPS


def test_steps_alternate(short_walk):
    feet = list(short_walk.step_table()["stance_foot"])
    assert all(a != b for a, b in zip(feet, feet[1:], strict=False)), feet
    assert set(feet) == set(SIDES)


def test_gait_in_measured_bands(short_walk):
    s = short_walk.summary(skip=2)
    # bands around the long run's values, wide enough for the start transient of a short walk
    assert 0.25 <= s["speed_m_s"] <= 0.45, s
    assert 0.10 <= s["step_length_m"] <= 0.18, s
    assert 0.25 <= s["step_width_m"] <= 0.33, s
    assert 0.37 <= s["period_s"] <= 0.44, s
    assert abs(s["heading_drift_deg"]) < 3.0, s
    # the stance lock holds: locked joints stay within 0.02 rad of their lock angles
    assert short_walk.step_table()["max_lock_error_rad"].max() < 0.02
    assert 5.0 < s["stance_effort_rms_Nm"] < 30.0, s


def test_walk_is_deterministic(g1_sim):
    a = walk("g1", steps=3, sim=g1_sim)
    b = walk("g1", steps=3, sim=g1_sim)
    assert a.stop_reason == b.stop_reason == "steps"
    np.testing.assert_array_equal(a.final_qpos, b.final_qpos)
    assert a.step_table().equals(b.step_table())


def test_wrong_lateral_placement_falls(g1_sim):
    """The fall detector works and the lateral placement law is what balances: reversing its
    capture-point gain makes G1 fall, and the run says so."""
    r = walk("g1", ROBOTS["g1"].params.replace(k_lateral=-1.0), steps=STEPS, sim=g1_sim)
    assert r.fell and r.stop_reason.startswith("fall:"), r.stop_reason
    assert len(r.step_table()) < STEPS


@pytest.fixture(scope="module")
def talos_sim():
    return build_walking_humanoid("talos")


#: IK goals (pelvis frame, m): below each robot's hip, a little ahead and outside.
IK_GOALS = {"g1": (0.08, 0.13, -0.58), "talos": (0.08, 0.11, -0.95)}


@pytest.mark.parametrize("robot", sorted(IK_GOALS))
@pytest.mark.parametrize("side", SIDES)
def test_leg_ik_against_mujoco_kinematics(g1_sim, talos_sim, robot, side):
    """Pinocchio's IK solution, put into MuJoCo's model, places MuJoCo's ankle body at the goal
    (pelvis frame): an independent forward kinematics (the URDF read by MuJoCo), through each
    robot's joint map (TALOS: its joints in another order than the roles)."""
    sim = {"g1": g1_sim, "talos": talos_sim}[robot]
    ik = LegIK(robot, iterations=50)
    sgn = 1.0 if side == "left" else -1.0
    gx, gy, gz = IK_GOALS[robot]
    p_goal = np.array([gx, sgn * gy, gz])
    c, s_ = math.cos(0.1), math.sin(0.1)
    R_goal = np.array([[c, 0.0, s_], [0.0, 1.0, 0.0], [-s_, 0.0, c]])
    names = ROBOTS[robot].joints.leg(side)
    q0 = np.array([ROBOTS[robot].posture.get(n, 0.0) for n in names])
    q_leg = ik.solve(side, p_goal, R_goal, q_leg=q0)
    m = sim.model
    d = mujoco.MjData(m)
    for n, v in zip(names, q_leg, strict=True):
        d.qpos[m.jnt_qposadr[m.joint(n).id]] = v
    mujoco.mj_kinematics(m, d)
    b, f = sim.base_id, sim.body_id(sim.foot_bodies[side])
    R_b = d.xmat[b].reshape(3, 3)
    p = R_b.T @ (d.xpos[f] - d.xpos[b])
    R = R_b.T @ d.xmat[f].reshape(3, 3)
    # IK converged to 1e-9 m; MuJoCo and pinocchio read the same URDF: agreement to ~1e-12
    np.testing.assert_allclose(p, p_goal, atol=1e-7)
    np.testing.assert_allclose(R, R_goal, atol=1e-7)


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="valid"):
        walk("atlas", steps=2)
    with pytest.raises(ValueError, match="steps"):
        walk("g1", steps=0)
    with pytest.raises(ValueError, match="unknown gait parameter"):
        ROBOTS["g1"].params.replace(speed=1.0)
    with pytest.raises(ValueError, match="torso_mode"):
        walk("g1", GaitParams(torso_mode="full"), steps=1)


def test_joint_map_is_checked_against_the_urdf():
    """A joint map with two roles swapped (TALOS's hip roll given as its hip pitch) is refused:
    the roles' axes are read from the URDF by pinocchio."""
    legs = {s: dict(TALOS_JOINTS.legs[s]) for s in SIDES}
    legs["left"]["hip_pitch"], legs["left"]["hip_roll"] = (
        legs["left"]["hip_roll"], legs["left"]["hip_pitch"],
    )  # fmt: skip
    with pytest.raises(ValueError, match="expected RY"):
        LegIK("talos", joints=JointMap(legs))


TALOS_STEPS = 8


def test_talos_walks_with_the_same_controller(talos_sim):
    """TALOS (90 kg) on the same controller through its joint map: it walks, alternating feet,
    in bands around its 60-step run (steps 3-60: speed 0.413 m/s, step length 0.187 m, width
    0.318 m, period 0.452 s; ``mujoco_models.walkers.humanoid`` docstring), the stance lock
    holding."""
    r = walk("talos", steps=TALOS_STEPS, sim=talos_sim)
    table = r.step_table()
    assert r.stop_reason == "steps" and len(table) == TALOS_STEPS, r.stop_reason
    feet = list(table["stance_foot"])
    assert all(a != b for a, b in zip(feet, feet[1:], strict=False)), feet
    s = r.summary(skip=2)
    assert 0.33 <= s["speed_m_s"] <= 0.50, s
    assert 0.15 <= s["step_length_m"] <= 0.23, s
    assert 0.28 <= s["step_width_m"] <= 0.36, s
    assert 0.42 <= s["period_s"] <= 0.49, s
    # (step 3 still carries the start: 0.039 rad)
    assert table["max_lock_error_rad"].iloc[3:].max() < 0.02
    # the lock carries TALOS's weight: more effort than G1's 12.7 N m RMS
    assert 20.0 < s["stance_effort_rms_Nm"] < 80.0, s


def test_testbed_walk_robot_g1_writes_its_step_table(tmp_path, capsys):
    import json

    from validation.cli import main

    rc = main(
        ["walk", "--robot", "g1", "--steps", "3", "--warmup", "2", "--out", str(tmp_path), "--json"]
    )
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["stop"] == "steps" and out["steps"] == 5
    table = pd.read_csv(tmp_path / "walk_g1_steps.csv")
    assert len(table) == 5 and set(table["stance_foot"]) == {"left", "right"}


# --- G1's reduced model --------------------------------------------------------------------------

REDUCED_STEPS = 12


@pytest.fixture(scope="module")
def reduced_walk(g1_sim):
    return walk("g1", steps=REDUCED_STEPS, sim=g1_sim)


def test_strike_state_momentum_against_mass_matrix(reduced_walk, g1_sim):
    """The recorded linear momentum equals m v_com from an independent route: MuJoCo's mass
    matrix row sums over the free joint's linear dofs (``M v`` projected on translations)."""
    h = reduced_walk.steps[5]
    m = g1_sim.model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = h.pre.qpos, h.pre.qvel
    mujoco.mj_forward(m, d)
    Mv = np.zeros(m.nv)
    mujoco.mj_mulM(m, d, Mv, d.qvel)
    a = g1_sim.free_dof_adr
    R = d.xmat[g1_sim.base_id].reshape(3, 3)
    # free joint: linear dofs in world axes -> (M v)[lin] is the total linear momentum
    np.testing.assert_allclose(h.P_world[3:], Mv[a : a + 3], rtol=1e-9, atol=1e-9)
    assert R.shape == (3, 3)


def test_locked_inertia_mass_and_com_match_mujoco(reduced_walk, g1_sim):
    """Eq. 2 on pinocchio's model at the strike posture, in the stance foot frame, has MuJoCo's
    total mass and puts the CoM where MuJoCo's subtree_com is (independent kinematics)."""
    from validation.experiments.walking.humanoid_inputs import inputs_from_humanoid_run

    inp = inputs_from_humanoid_run(reduced_walk)
    s = inp.strike(6)
    body = inp.model.locked_body(s.q, f"{s.stance}_foot")
    m = g1_sim.model
    d = mujoco.MjData(m)
    h = reduced_walk.steps[6]
    d.qpos[:], d.qvel[:] = h.pre.qpos, h.pre.qvel
    mujoco.mj_forward(m, d)
    assert body.mass == pytest.approx(m.body_subtreemass[g1_sim.base_id], rel=1e-9)
    com_w = s.H_w_foot[:3, :3] @ body.com + s.H_w_foot[:3, 3]
    np.testing.assert_allclose(com_w, d.subtree_com[g1_sim.base_id], atol=1e-6)


def test_causal_predictor_and_wrong_inertia(reduced_walk):
    """The shared causal predictor on G1 predicts every step (step time within 40 ms of MuJoCo's),
    and a wrong locked inertia (every body's rotational inertia x3) moves the metrics."""
    from validation.experiments.walking.humanoid_inputs import compare_humanoid, humanoid_model

    a = compare_humanoid(reduced_walk, first=3, closed_first=4, closed_steps=2)
    b = compare_humanoid(
        reduced_walk, first=3, closed_first=4, closed_steps=2,
        model=humanoid_model("g1", inertia_scale=3.0),
    )  # fmt: skip
    ka, kb = a.skill.set_index("metric"), b.skill.set_index("metric")
    assert ka["steps_failed"].max() == 0
    assert 0.0 < ka.loc["step_time_ms", "model"] < 40.0
    moved = (kb["model"] - ka["model"]).abs() / ka["model"]
    # Eq. 27 and the rolling both see the inertia: the post-impact CoM velocity and the trail move
    assert moved["vcom_post_mm_s"] > 0.05, moved
    assert moved["trail_rms_mm"] > 0.05, moved
    assert (b.energy["eq27_J"] - a.energy["eq27_J"]).abs().mean() > 0.01


def test_hypothesis_2_readings_bracket_mujoco(reduced_walk):
    """Eq. 27 on the locked inertia is a lower reading, 'every joint locks' an upper one: MuJoCo's
    loss lies between them at every strike (measured: 0.65 / 0.97 / 1.48 J)."""
    from validation.experiments.walking.humanoid_inputs import compare_humanoid

    e = compare_humanoid(reduced_walk, closed_steps=1).energy
    assert len(e) >= 6
    assert (e["eq27_J"] < e["mujoco_all_J"]).all(), e
    assert (e["mujoco_all_J"] < e["all_joints_lock_J"]).all(), e


def test_g1_walk_study_points_reach_the_walk_and_its_reduced_model():
    """The bundled g1_walk study: every point is the case with the study's values, validated by
    the case's schema; the swept speed command and sole width reach both models."""
    from validation.experiments.studies.points import run_point
    from validation.experiments.studies.spec import load_study

    study = load_study("g1_walk", size="report")
    pts = {(p.params["validation.v_des"], tuple(p.params["validation.sole_semi_axes"])): p
           for p in study.points}  # fmt: skip
    assert len(pts) == 4

    def run(key):
        p = pts[key]
        # the fewest heel strikes the kind compares the reduced model on (8 after the start),
        # not the study's 14: the test follows the swept values, not the gait's settling
        data = {**p.data, "validation": {**p.data["validation"], "steps": 9}}
        row = run_point({"id": p.id, "point": study.point, "data": data, "source": "g1_walk"})
        assert row["status"] == "ok", row["error"]
        return row

    slow, fast, wide = (
        run((0.4, (0.1, 0.04, 0.02))),
        run((0.6, (0.1, 0.04, 0.02))),
        run((0.4, (0.1, 0.06, 0.02))),
    )
    for r in (slow, fast, wide):
        assert r["fell"] == 0.0 and np.isfinite(r["landing_mm_model"]) and r["mujoco_all_J"] > 0
    assert fast["speed_m_s"] > slow["speed_m_s"]  # the speed command reaches the walk
    assert wide["eq27_J"] != slow["eq27_J"]  # the sole reaches the reduced model's impact
    assert wide["step_width_m"] != slow["step_width_m"]  # ... and MuJoCo's walk


def test_testbed_walk_robot_talos_walks_and_runs_its_reduced_model(tmp_path, capsys):
    """``testbed walk --robot talos`` walks TALOS and runs its reduced-model comparison as G1's:
    every metric predicted (none failed), the tables written."""
    import json

    from validation.cli import main

    argv = ["walk", "--robot", "talos", "--steps", "5", "--warmup", "2", "--out", str(tmp_path)]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["stop"] == "steps" and out["steps"] == 7
    assert "reduced_model" not in out, out.get("reduced_model")
    skill = {r["metric"]: r for r in out["prediction_skill"]}
    assert {"step_time_ms", "landing_mm", "vcom_post_mm_s"} <= set(skill)
    assert all(r["steps"] >= 3 and r["steps_failed"] == 0 for r in skill.values()), skill
    assert all(np.isfinite(r["model"]) and r["model"] > 0 for r in skill.values()), skill
    assert out["impact_energy_mean_J"]["mujoco_all_J"] > 0
    assert len(pd.read_csv(tmp_path / "walk_talos_steps.csv")) == 7
    assert len(pd.read_csv(tmp_path / "walk_talos_reduced_skill.csv")) == len(skill)


# --- TALOS's reduced model -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def talos_reduced_walk(talos_sim):
    return walk("talos", steps=REDUCED_STEPS, sim=talos_sim)


def test_talos_locked_inertia_mass_and_com_match_mujoco(talos_reduced_walk, talos_sim):
    """TALOS's model through its joint map (``leg_{side}_{1..6}``): Eq. 2 at the strike posture in
    the stance sole frame has MuJoCo's mass and CoM (the strike's joint angles reach pinocchio:
    at the build posture the CoM would be off), at every recorded strike."""
    from validation.experiments.walking.humanoid_inputs import inputs_from_humanoid_run

    inp = inputs_from_humanoid_run(talos_reduced_walk)
    m = talos_sim.model
    d = mujoco.MjData(m)
    assert len(inp.strikes) >= 8
    moved = 0.0
    for k in sorted(inp.strikes)[2:]:
        s = inp.strike(k)
        body = inp.model.locked_body(s.q, f"{s.stance}_foot")
        h = talos_reduced_walk.steps[k]
        d.qpos[:], d.qvel[:] = h.pre.qpos, h.pre.qvel
        mujoco.mj_forward(m, d)
        assert body.mass == pytest.approx(m.body_subtreemass[talos_sim.base_id], rel=1e-9)
        assert body.mass > 80.0  # TALOS, not G1 (33 kg)
        com_w = s.H_w_foot[:3, :3] @ body.com + s.H_w_foot[:3, 3]
        np.testing.assert_allclose(com_w, d.subtree_com[talos_sim.base_id], atol=1e-6)
        build = inp.model.locked_body({}, f"{s.stance}_foot")
        moved = max(moved, float(np.linalg.norm(build.com - body.com)))
    assert moved > 1e-3  # the strike postures are not the build posture


def test_talos_leg_kinematics_use_its_joint_map(talos_reduced_walk):
    """The reduced model's legs name TALOS's joints (hip pitch ``leg_*_3``, knee ``leg_*_4``) and
    its IK reproduces a strike's stance-foot pose from that strike's own leg angles."""
    from validation.experiments.walking.humanoid_inputs import inputs_from_humanoid_run

    inp = inputs_from_humanoid_run(talos_reduced_walk)
    legs, model = inp.legs, inp.model
    assert legs.pitch_joint("left") == "leg_left_3" and legs.knee_joint("right") == "leg_right_4"
    s = inp.strike(6)
    poses = model.segment_poses(s.q)
    sgn = 1.0 if s.stance == "left" else -1.0
    H = poses[f"{s.stance}_foot"]
    p = H[:3, 3] - np.array([0.0, sgn * 0.5 * model.hip_width, 0.0])
    a = legs.leg_angles(s.stance, p, H[:3, :3], 0.0)
    assert set(a) == {f"leg_{s.stance}_{i}" for i in range(1, 7)}
    H2 = model.segment_poses({**s.q, **a})[f"{s.stance}_foot"]
    np.testing.assert_allclose(H2, H, atol=1e-5)


def test_talos_causal_predictor_and_wrong_inertia(talos_reduced_walk):
    """The shared causal predictor on TALOS predicts every step (step time within 40 ms of
    MuJoCo's, not 0: no copy of the measurement), and a wrong locked inertia (x3) moves it."""
    from validation.experiments.walking.humanoid_inputs import compare_humanoid, humanoid_model

    a = compare_humanoid(talos_reduced_walk, first=3, closed_first=4, closed_steps=2)
    b = compare_humanoid(
        talos_reduced_walk, first=3, closed_first=4, closed_steps=2,
        model=humanoid_model("talos", inertia_scale=3.0),
    )  # fmt: skip
    ka, kb = a.skill.set_index("metric"), b.skill.set_index("metric")
    assert ka["steps_failed"].max() == 0 and ka["steps"].min() >= 6, ka
    assert 0.5 < ka.loc["step_time_ms", "model"] < 40.0
    assert 5.0 < ka.loc["landing_mm", "model"] < 250.0
    moved = (kb["model"] - ka["model"]).abs() / ka["model"]
    # TALOS (measured: landing 8 %, CoM velocity before k+1 11 %, trail 3 %, after impact 3 %):
    # the rolling sees the inertia through the landing and the next step's velocity
    assert moved["landing_mm"] > 0.04, moved
    assert moved["vcom_next_mm_s"] > 0.05, moved
    assert moved["trail_rms_mm"] > 0.01, moved
    assert (b.energy["eq27_J"] - a.energy["eq27_J"]).abs().mean() > 0.01
    assert len(a.geometry) >= 5


def test_humanoid_model_refuses_a_robot_without_a_joint_map():
    from validation.experiments.walking.humanoid_inputs import humanoid_model

    with pytest.raises(ValueError, match="no joint map for robot 'icub'"):
        humanoid_model("icub")
