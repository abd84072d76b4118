"""The resumable MuJoCo walk (mujoco_models.walkers.resume): a walk resumed from a snapshot
repeats the walk that went on, bit for bit; a velocity change is the rigid motion it says (checked
against MuJoCo's own subtree momenta); the strike section lies at the sole's first contact."""

import mujoco
import numpy as np
import pytest

from mujoco_models.walkers.resume import ResumableWalk, centroidal_state
from mujoco_models.walkers.run import walk


@pytest.fixture(scope="module")
def at_strike():
    w = ResumableWalk()
    assert w.run_to_strike("right") == "right"
    return w, w.snapshot()


def test_resumed_walk_repeats_the_walk_bit_for_bit(at_strike):
    w, snap = at_strike
    w.restore(snap)
    assert w.run_to_strike() == "left"
    q1, t1 = w.data.qpos.copy(), w.data.time
    w.restore(snap)
    w.run_to_strike()
    np.testing.assert_array_equal(w.data.qpos, q1)
    assert w.data.time == t1
    # and the strikes fall where run.walk's do (the same loop, without its records)
    # (the walk starts on the right foot: its first right strike is strike 2)
    run = walk("biped", steps=3, impact_ledger=None)
    assert [s.stance for s in run.steps[1:]] == ["left", "right", "left"]
    assert snap.data.time == pytest.approx(run.steps[2].t_strike, abs=1e-9)
    assert t1 == pytest.approx(run.steps[3].t_strike, abs=1e-9)


def test_velocity_change_is_a_rigid_motion(at_strike):
    w, snap = at_strike
    w.restore(snap)
    mujoco.mj_forward(w.m, w.data)  # after mj_step (RK4) the derived quantities are a stage's
    c0, v0, L0, I0 = centroidal_state(w.sim, w.data)
    qj = w.data.qvel[6:].copy()
    dv, dw = np.array([0.1, -0.05, 0.02]), np.array([0.03, -0.2, 0.1])
    w.add_velocity(dv, dw)
    c1, v1, L1, _ = centroidal_state(w.sim, w.data)
    # MuJoCo's subtree momenta (its own sums) against the rigid motion's (I_c from the bodies):
    # rounding only
    np.testing.assert_allclose(v1 - v0, dv, atol=1e-12)
    np.testing.assert_allclose(L1 - L0, I0 @ dw, atol=1e-10)
    np.testing.assert_array_equal(c1, c0)
    np.testing.assert_array_equal(w.data.qvel[6:], qj)


def test_strike_section_at_the_soles_first_contact(at_strike):
    w, snap = at_strike
    w.restore(snap)
    w.run_to_strike("right")
    s = w.strike_section()
    dt = w.m.opt.timestep
    # within the last two MuJoCo steps before the strike was seen
    assert w.data.time - 2 * dt - 1e-12 <= s.t <= w.data.time + 1e-12
    assert abs(s.yaw) < 0.5 and np.all(np.isfinite(s.w_c))
    with pytest.raises(ValueError, match="finite"):
        w.add_velocity((np.nan, 0, 0))
