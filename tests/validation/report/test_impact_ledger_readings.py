"""The impact energy ledger as the validation side reads it (validation/experiments/measure/impacts.py, the
case kinds,
the report's ledger section; ``testbed walk``'s ledger is checked in
tests/validation/cli/test_walk_command.py): the contact's dissipation and the
actuators' work of a servo-held TALOS drop against the energies of MuJoCo's own recorded states
(an independent computation), planted errors that move each reading (a dropped actuator term
breaks the closure the humanoid drop's check bounds; a wrong window moves the mixed loss a lot
and the contact part little), the locked re-run, and the tables the report and the walk print.

Bounds and why:

* closure against the recorded states: the ledger's terms come from MuJoCo's forces, the check's
  energies from the states ``mj_step`` produced; they differ by the integrator's residual
  (RK4: measured < 1e-3 of the loss on this drop; bound 5e-3 of the loss);
* windows: on the servo-held drops the contact's dissipation changes by at most 10 % between 3
  and 10 ms (measured 6-9 %), the KE + PE drop by at least 2x (measured 2.2-2.6x): bounds 20 %
  and 1.8x.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mujoco_models import energy as mje
from mujoco_models import state as mjs
from mujoco_models.humanoid import build_humanoid
from mujoco_models.joints import JointDrive
from mujoco_models.profiles import get_profile
from reduced_model.robots.catalog import load_robot
from reduced_model.spatial import homogeneous, so3_exp
from validation.experiments.cases import load_validation_case
from validation.experiments.kinds import run_case
from validation.experiments.measure import impacts as imp

CLOSURE_REL = 5e-3  # of the loss: RK4's residual (module docstring)


def _talos_servo():
    rob = load_robot("talos")
    q = rob.posture("half-sitting")
    qmap = {rob.model.names[j]: float(q[rob.model.joints[j].idx_q])
            for j in range(2, rob.model.njoints)}  # fmt: skip
    return build_humanoid("talos", q=qmap, joints="position", profile=get_profile("near_rigid"),
                          drive=JointDrive(kp=3000.0, kv=30.0), impact_locks=True)  # fmt: skip


@pytest.fixture(scope="module")
def servo_drop():
    """TALOS, servo-held, rolled 4 deg onto its right foot and dropped at 0.6 m/s from 1 mm: its
    recording with the ledger and the locked re-run, its first impact and that impact's
    measurement."""
    sim = _talos_servo()
    d = sim.make_data()
    H0, _ = mjs.base_state(sim, d)
    R = so3_exp([np.radians(4.0), 0.0, 0.0]) @ H0[:3, :3]
    H = homogeneous(R, H0[:3, 3])
    mjs.set_state(sim, d, H, np.zeros(6))
    H[2, 3] += -min(mjs.floor_distance(sim, d, f)[0] for f in sim.feet) + 1e-3
    mjs.set_state(sim, d, H, np.concatenate([np.zeros(3), R.T @ np.array([0.0, 0.0, -0.6])]))
    rec = imp.record(sim, d, 0.05, ledger=True, lock=True)
    hit = imp.find_impacts(rec)[0]
    row = imp.measure_impact(rec, *hit).row
    return sim, rec, hit, row


@pytest.fixture(scope="module")
def humanoid_drop():
    return run_case(load_validation_case("humanoid_drop"))


def _state_energy(sim, rec, i) -> float:
    """KE + PE (``qvel^T M qvel / 2`` through MuJoCo's ``mj_mulM``, ``m g z_com`` without
    penetration correction) of recorded sample ``i``."""
    m = sim.model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = rec.qpos[i], rec.qvel[i]
    mujoco.mj_forward(m, d)
    Mv = np.zeros(m.nv)
    mujoco.mj_mulM(m, d, Mv, d.qvel)
    pe = -float(m.body_subtreemass[0]) * float(np.dot(m.opt.gravity, d.subtree_com[0]))
    return 0.5 * float(d.qvel @ Mv) + pe


# --- against MuJoCo's own states ---------------------------------------------------------------


def test_ledger_closes_on_the_recorded_states(servo_drop):
    """Contact, actuators and the rest over each window account for the KE + PE change of the
    states MuJoCo recorded (an independent computation); the servos take a large part of it."""
    sim, rec, (foot, i, _), _row = servo_drop
    led = imp.ledger_of(rec, foot, i)
    assert led is not None and led.t_pre == rec.t[i]
    for w in (*mje.WINDOWS_MS, mje.FORCE_MIN):
        k = led.window_steps(w, foot)
        t = led.totals(k, foot)
        lost = _state_energy(sim, rec, i) - _state_energy(sim, rec, i + k)
        parts = t["contact_dissipated_J"] - t["actuators_J"] - t["other_work_J"]
        assert abs(parts - lost) <= CLOSURE_REL * abs(lost), (w, parts, lost)
    fm = led.totals(led.window_steps(mje.FORCE_MIN, foot), foot)
    assert -fm["actuators_J"] > 0.3 * fm["loss_J"]  # the servos absorb a large share


def test_dropping_the_actuator_term_breaks_the_closure(servo_drop, monkeypatch):
    """The same drop accounted with the actuators' work taken out of every step (a planted
    error at the accountant's public step): the ledger no longer closes on the recorded states,
    by about the servos' work."""
    sim, rec0, (foot, i, _), _ = servo_drop
    real = mje.StepAccountant.step

    def no_actuators(self, inputs, qpos1=None, qvel1=None):
        w = real(self, inputs, qpos1, qvel1)
        w.work_J["actuator"] = 0.0
        return w

    monkeypatch.setattr(mje.StepAccountant, "step", no_actuators)
    d = sim.make_data()
    d.qpos[:], d.qvel[:] = rec0.qpos[0], rec0.qvel[0]
    rec = imp.record(sim, d, 0.05, ledger=True)
    led = imp.ledger_of(rec, foot, i)
    k = led.window_steps(mje.FORCE_MIN, foot)
    t = led.totals(k, foot)
    lost = _state_energy(sim, rec, i) - _state_energy(sim, rec, i + k)
    parts = t["contact_dissipated_J"] - t["actuators_J"] - t["other_work_J"]
    assert abs(parts - lost) > 0.2 * abs(lost)
    assert abs(t["residual_J"]) > 0.2 * abs(t["loss_J"])


def test_a_dropped_actuator_term_fails_the_humanoid_drops_ledger_check(monkeypatch):
    real = mje.StepAccountant.step

    def no_actuators(self, inputs, qpos1=None, qvel1=None):
        w = real(self, inputs, qpos1, qvel1)
        w.work_J["actuator"] = 0.0
        return w

    monkeypatch.setattr(mje.StepAccountant, "step", no_actuators)
    res = run_case(load_validation_case("humanoid_drop"))
    assert res.metrics.ledger_residual_rel_max > 0.1
    assert {"ledger_residual_rel_max", "servo_actuator_share_max"} <= _failed(res)
    assert res.metrics.servo_actuator_share_max == 0.0


def _failed(res) -> set[str]:
    return {c.name.split(": ")[1] for c in res.checks if not c.passed}


def _peak(self, group=None):
    """Planted: the window ends at the normal force's peak instead of its first minimum."""
    f = self.normal_force(group)
    k = int(np.argmax(f))
    return k if k >= 1 and f[k] > 0 else None


@pytest.mark.parametrize("name, moved", [
    ("drops_section5", {"contact_rel_err_eq27_max"}),
    ("humanoid_drop", {"contact_rel_err_eq27_max", "contact_rel_err_eq27_servo_max",
                       "contact_rel_err_eq17_servo_max", "contact_rel_err_eq27_locked_max",
                       "servo_actuator_share_max"}),
])  # fmt: skip
def test_a_window_ending_at_the_force_peak_moves_the_contact_metrics(name, moved, monkeypatch):
    """The contact part over the window to the force's peak (the impact half done): every
    contact metric leaves its regression band and the windows say 0.5 ms; the KE + PE readings,
    which do not use the ledger, do not move."""
    base = run_case(load_validation_case(name))
    monkeypatch.setattr(mje.ImpactLedger, "force_min_steps", _peak)
    res = run_case(load_validation_case(name))
    assert moved <= _failed(res), _failed(res)
    assert not _failed(base)
    assert res.metrics.contact_window_max_ms < 1.0 <= base.metrics.contact_window_min_ms
    assert res.metrics.loss_rel_err_eq27_max == base.metrics.loss_rel_err_eq27_max


def test_the_other_foots_contact_read_as_the_striking_one_fails(humanoid_drop, monkeypatch):
    """Planted: the contact groups of the two soles swapped in the recorder (the striking foot's
    dissipation read from the other sole, which has not landed): the contact metrics fail, the
    contact part reads nothing, and its window is the named 10 ms fallback."""
    real = imp.ImpactRecorder

    class Swapped(real):
        def __init__(self, model, *, contact_groups=None, **kw):
            (a, ga), (b, gb) = contact_groups.items()
            super().__init__(model, contact_groups={a: gb, b: ga}, **kw)

    monkeypatch.setattr(imp, "ImpactRecorder", Swapped)
    res = run_case(load_validation_case("humanoid_drop"))
    assert {"contact_rel_err_eq27_max", "contact_rel_err_eq27_servo_max",
            "contact_rel_err_eq17_servo_max"} <= _failed(res)  # fmt: skip
    assert abs(res.metrics.contact_dissipation_welded_mean_J) < 1e-3 * abs(
        humanoid_drop.metrics.contact_dissipation_welded_mean_J
    )
    assert set(res.impacts["contact_window"]) == {"10 ms"}


def test_half_the_locks_move_the_locked_reading_only(humanoid_drop, monkeypatch):
    """Planted: only every other joint locked in the re-run: its contact part leaves Eq. 27
    (the check fails) while the servo-held and welded readings stay as they were."""
    real = imp.joint_lock_ids
    monkeypatch.setattr(imp, "joint_lock_ids", lambda m: real(m)[::2])
    res = run_case(load_validation_case("humanoid_drop"))
    assert _failed(res) == {"contact_rel_err_eq27_locked_max"}
    m, m0 = res.metrics, humanoid_drop.metrics
    assert m.contact_rel_err_eq27_servo_max == m0.contact_rel_err_eq27_servo_max
    assert m.contact_rel_err_eq27_max == m0.contact_rel_err_eq27_max


def test_measurement_states_the_window_beside_the_contact_part(servo_drop):
    _, rec, (foot, i, _), row = servo_drop
    led = imp.ledger_of(rec, foot, i)
    k = led.force_min_steps(foot)
    assert row["contact_window"] == mje.FORCE_MIN
    assert row["contact_window_ms"] == pytest.approx(1e3 * k * led.h)
    # the force minimum: the striking foot's normal force stops falling there after its peak
    f = led.normal_force(foot)
    assert f[k + 1] >= f[k] and np.argmax(f) < k
    # Eq. 27 is far above the contact part with servo-held joints; Eq. 17 (joints free) near it
    assert row["energy_lost_eq27_J"] > 3 * row["contact_dissipation_J"]
    assert abs(row["rel_err_eq17_contact"]) < 0.1


# --- windows -----------------------------------------------------------------------------------


def test_a_wrong_window_moves_the_mixed_loss_not_the_contact_part(humanoid_drop):
    led = humanoid_drop.ledger
    servo = led[(led["run"] == "servo") & led["window"].isin(["3 ms", "5 ms", "10 ms"])]
    for _, g in servo.groupby("impact"):
        c, mixed = g["contact_dissipated_J"], g["loss_J"]
        assert c.max() / c.min() < 1.2, g[["window", "contact_dissipated_J"]]
        assert mixed.max() / mixed.min() > 1.8, g[["window", "loss_J"]]


def test_the_fallback_window_is_named(servo_drop, monkeypatch):
    """Without a force minimum in the ledger (planted: none found) the contact part is read
    over 10 ms and says so; the number moves little (the contact is over by then)."""
    _, rec, (foot, i, _), row = servo_drop
    monkeypatch.setattr(mje.ImpactLedger, "force_min_steps", lambda self, group=None: None)
    c = imp.contact_dissipation(imp.ledger_of(rec, foot, i), foot)
    assert c["contact_window"] == "10 ms" and c["contact_window_ms"] == pytest.approx(10.0)
    assert c["contact_dissipation_J"] == pytest.approx(row["contact_dissipation_J"], rel=0.1)
    assert c["contact_dissipation_J"] != row["contact_dissipation_J"]


# --- the run with every joint locked from the strike -------------------------------------------


def test_the_locked_rerun_is_eq27s_impact(servo_drop):
    """Locked from the strike (TALOS falls with its joints nearly still), the contact dissipates
    nearly what Eq. 27 predicts (measured 5-7 %; the locks' own compliance takes the rest), the
    joints move less than 1 mrad, and the servo-held impact's contact part is a fraction of it."""
    _, rec, (foot, i, _), row = servo_drop
    lk = imp.locked_of(rec, foot, i)
    assert lk is not None and lk.check.equality_rows_on == lk.check.joints > 10
    assert lk.check.excursion_rad < 1e-3 and lk.check.equality_rows_off == 0
    assert abs(row["rel_err_eq27_locked_contact"]) < 0.12
    assert row["locked_contact_dissipation_J"] > 3 * row["contact_dissipation_J"]
    with pytest.raises(ValueError, match="ledger=True"):
        imp.record(rec.sim, rec.sim.make_data(), 0.001, lock=True)


def test_lock_needs_the_models_locks():
    from mujoco_models.single_body import build_single_body
    from reduced_model.design.problem import default_setup

    sim = build_single_body(default_setup().rigid_body(0.1), "right")
    with pytest.raises(ValueError, match="no joint locks"):
        imp.record(sim, sim.make_data(), 0.001, ledger=True, lock=True)


# --- the tables the report and the walk print ---------------------------------------------------


def test_ledger_section_states_every_window(humanoid_drop, tmp_path):
    """The report's ledger section: per source, run and window the means of the case's ledger
    rows (checked against the per-impact table, another path), each row with its window's
    length, the locked run beside the servo-held one, and the gap split."""
    from validation.report.sections import ledger as ledger_section

    sec = ledger_section.section([humanoid_drop], None, None, tmp_path)
    gaps, summary = sec.tables[0][1], sec.tables[1][1]
    assert set(summary["run"]) == {"welded", "servo", "locked"}
    assert summary["window_ms"].notna().all()
    assert set(summary["window"]) == {"1 ms", "3 ms", "5 ms", "10 ms", "force_min"}
    imps = humanoid_drop.impacts
    servo_imps = imps[imps["joints"] == "position"]
    fm = summary[(summary["run"] == "servo") & (summary["window"] == "force_min")].iloc[0]
    assert fm["window_ms"] == pytest.approx(servo_imps["contact_window_ms"].mean())
    assert fm["contact_dissipated_J"] == pytest.approx(servo_imps["contact_dissipation_J"].mean())
    g = gaps.set_index("source").loc["humanoid_drop (position)"]
    assert g["reported_loss_J"] == pytest.approx(servo_imps["energy_lost_measured_J"].mean())
    assert g["energy_lost_eq27_J"] == pytest.approx(servo_imps["energy_lost_eq27_J"].mean())
    assert g["locked_contact_dissipated_J"] == pytest.approx(
        servo_imps["locked_contact_dissipation_J"].mean()
    )
    # with servo-held joints the KE + PE reading holds more than the contact: the reported gap
    # is smaller than the gap against the contact
    assert g["gap_contact_J"] > g["gap_reported_J"] > 0
    assert "ms" in sec.text and sec.figures and sec.figures[0][1].exists()


# --- the walking study's ledger ------------------------------------------------------------------


@pytest.fixture(scope="module")
def short_study():
    """A walking study of one short walk (legs 30 %, 3 warm-up + 5 steps), one step ahead."""
    from mujoco_models.walkers.biped import WalkerDesign
    from mujoco_models.walkers.params import GaitParams
    from mujoco_models.walkers.run import walk
    from validation.experiments.walking.predict import predict_variants
    from validation.experiments.walking.study import ONE_STEP, WalkingStudy

    design, params = WalkerDesign().with_leg_mass_fraction(0.3), GaitParams()
    run = walk(design, params, steps=8)
    preds = predict_variants([run], [ONE_STEP], first_step=3)
    return WalkingStudy(design=design, params=params, warmup=3, runs={0.3: run},
                        predictions={(0.3, ONE_STEP): preds[(0, ONE_STEP)]})  # fmt: skip


def test_the_walking_studys_ledger_and_hypothesis_2_table(short_study):
    """The study's ledger: the strikes after the warm-up whose ledger the walk did not cut
    short, Eq. 27 from the one-step predictions beside them; the per-share table's contact part
    is the mean of the walk's own strike ledgers (read here from the run's records), and at
    30 % legs the servos absorb a large part of the KE + PE drop that was reported."""
    from validation.experiments.walking.result_tables import (
        impact_ledger_table,
        leg_share_energy_table,
    )
    from validation.experiments.walking.study import ONE_STEP, fidelity_table

    led = impact_ledger_table(short_study)
    run = short_study.runs[0.3]
    strikes = sorted(set(led["step"]))
    assert strikes and min(strikes) >= 3 and max(strikes) < len(run.steps) - 1
    cmp = short_study.table(0.3, ONE_STEP).set_index("step")
    assert set(strikes) <= set(cmp.index)
    for k in strikes:
        got = led.loc[led["step"] == k, "energy_lost_eq27_J"].iloc[0]
        assert got == pytest.approx(cmp.loc[k, "energy_lost_pred_J"])
    e = leg_share_energy_table(fidelity_table(short_study), led).iloc[0]
    fm = [s.impact.totals(s.impact.window_steps(mje.FORCE_MIN, s.stance), s.stance)
          for s in run.steps if s.index in strikes]  # fmt: skip
    assert e["mujoco_contact_J"] == pytest.approx(np.mean([t["contact_dissipated_J"] for t in fm]))
    assert e["mujoco_actuators_J"] == pytest.approx(np.mean([t["actuators_J"] for t in fm]))
    assert e["mujoco_contact_J"] < 0.8 * e["mujoco_all_J"]
    assert -e["mujoco_actuators_J"] > 0.2 * e["mujoco_all_J"]
    assert e["eq27_contact_rel_err"] == pytest.approx(
        e["eq27_locked_mechanism_J"] / e["mujoco_contact_J"] - 1.0
    )


def test_ledger_section_reads_the_walks(short_study, humanoid_drop):
    """With a walking study the section has one source per leg share, its servo-held and locked
    runs, and the reported reading is the ledger's own 3 ms KE + PE drop (the walking study's)."""
    from types import SimpleNamespace

    from validation.experiments.walking.result_tables import impact_ledger_table
    from validation.report.sections import ledger as ledger_section

    walking = SimpleNamespace(tables=SimpleNamespace(impact_ledger=impact_ledger_table(short_study)))
    sec = ledger_section.section([humanoid_drop], walking, None, None)
    gaps = sec.tables[0][1].set_index("source")
    g = gaps.loc["biped walk, legs 30 %"]
    led = walking.tables.impact_ledger
    three = led[(led["run"] == "servo") & (led["window"] == "3 ms")]
    assert g["reported_loss_J"] == pytest.approx(three["loss_J"].mean())
    assert "3 ms" in g["reported_as"]
    # the KE + PE reading holds the servos' work: Eq. 27 is further from it than from the contact
    assert abs(g["gap_reported_J"]) > abs(g["gap_contact_J"])
    summary = sec.tables[1][1]
    assert {"servo", "locked"} <= set(summary.loc[summary["source"] == "biped walk, legs 30 %",
                                                  "run"])  # fmt: skip
