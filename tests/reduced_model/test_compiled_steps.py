"""The compiled walking steps (:mod:`reduced_model.solvers.compiled_steps`) against the numpy
formulation they replace (:mod:`reduced_model.solvers.numpy_steps`): the same strikes, states,
trails and push-off work to rounding, with an applied wrench that has a torque and a force, with
the controller's moving landing sole, in both spin modes; and the applied wrench reaches the
kernel (dropping it moves the result)."""

from __future__ import annotations

import numpy as np
import pytest

from reduced_model.biped import parametric_biped
from reduced_model.body import RigidBody
from reduced_model.dynamics.state import initial_state
from reduced_model.foot import EllipsoidFoot
from reduced_model.solvers import simulate_steps
from reduced_model.solvers.base import StancePhase
from reduced_model.walking.inputs import BipedLegs, StrikeState, WalkInputs, momentum_to_world
from reduced_model.walking.steps import CAUSAL_VARIANTS, run_walker

#: States and times of the two formulations agree to rounding: a step of ~200 RK4 steps of
#: O(1) states, a strike refined by secant steps to ~1e-9 m.
TOL = 1e-11


class _Pushed:
    """A law with an applied wrench of all six components (a torque and a force, varying with
    the state and the time) and the body's own landing foot; its push-off torque is the torque
    about the body's y axis."""

    min_swing_s = 0.0
    landing_sole = None

    def __init__(self, scale: float = 1.0):
        self.scale = scale

    def applied_wrench(self, tau, y, R, idx):
        W = np.empty((len(idx), 6))  # body frame: torque (N m), then force (N)
        W[:, 0] = -0.8 + 0.5 * y[:, 10]
        W[:, 1] = 3.0 + 2.0 * y[:, 9]
        W[:, 2] = 0.6 * R[:, 1, 0]
        W[:, 3] = 15.0 * R[:, 0, 2] - 4.0
        W[:, 4] = 6.0 * tau
        W[:, 5] = -20.0 + 10.0 * R[:, 2, 2]
        W *= self.scale
        return W, W[:, 1]


def _phases(spin: str):
    foot = EllipsoidFoot([0.15, 0.12, 0.025], [0.0, 0.0, 0.025])
    land = EllipsoidFoot([0.15, 0.12, 0.025], [0.25, 0.0, 0.06])
    J = np.array([[1.6, 0.02, -0.05], [0.02, 1.45, 0.03], [-0.05, 0.03, 0.35]])
    out = []
    for i, (m, w) in enumerate([(22.0, [0.3, 1.0, 0.2]), (30.0, [-0.2, 1.4, -0.1])]):
        body = RigidBody(
            m, [0.01, 0.05 - 0.02 * i, 0.45], J * (1 + 0.3 * i), {"r": foot, "l": land}
        )
        if spin == "no_spin":
            w = [w[0], w[1], 0.0]
        y0 = initial_state(body, "r", [1, 0, 0, 0], w, spin=spin, contact=[0.1 * i, 0.0])
        out.append(StancePhase(body, "r", "l", y0, 0.5 * i, np.array([0.0, 1.0, 0.0])))
    return out


def _same(a, b):
    assert a.status == b.status
    assert a.t_stop == pytest.approx(b.t_stop, abs=TOL)
    assert (a.y_end is None) == (b.y_end is None)
    if a.y_end is not None:
        np.testing.assert_allclose(a.y_end, b.y_end, rtol=0, atol=TOL)
    assert a.trail.shape == b.trail.shape
    np.testing.assert_allclose(a.trail, b.trail, rtol=0, atol=TOL)
    assert a.push_off_work_J == pytest.approx(b.push_off_work_J, abs=TOL)


@pytest.mark.parametrize("spin", ["free", "no_spin"])
def test_an_applied_wrench_of_torque_and_force_gives_the_numpy_steps(spin):
    phases = _phases(spin)
    kw = dict(law=_Pushed(), spin=spin, dt=2e-3, t_max=0.6)
    num = simulate_steps(phases, method="numpy", **kw)
    comp = simulate_steps(phases, method="compiled", **kw)
    for a, b in zip(num, comp, strict=True):
        _same(a, b)
    # the runs are not trivial: they roll, and at least one ends at its landing foot's strike
    assert all(len(r.trail) > 20 for r in comp)
    assert any(r.status == "foot_strike:l" for r in comp), [r.status for r in comp]
    assert all(abs(r.push_off_work_J) > 1e-3 for r in comp)
    # the wrench reaches the kernel: without it (or halved) every strike moves and the state
    # at it differs
    for scale in (0.0, 0.5):
        other = simulate_steps(phases, method="compiled", **{**kw, "law": _Pushed(scale)})
        for o, c in zip(other, comp, strict=True):
            assert abs(o.t_stop - c.t_stop) > 1e-4
            assert np.abs(o.y_end - c.y_end).max() > 1e-3


def _strikes(desc):
    """Hand-built heel strikes of the parametric biped at its default posture, one per stance
    foot, rolling forward."""
    q = {j: 0.0 for j in desc.joint_names}
    out = []
    for i, stance in enumerate(("right", "left")):
        body = desc.locked_body({}, f"{stance}_foot")
        H = np.eye(4)
        H[:2, 3] = [0.3 + 0.1 * i, -0.1 if stance == "right" else 0.1]
        H[2, 3] = -float(body.foot(stance).lowest_height(np.eye(4)))
        T = np.array([0.1, 0.8, 0.05, 0.4, 0.05, -0.3])
        P = momentum_to_world(body.inertia @ T, H)
        out.append(StrikeState(3 + i, stance, 1.2 + 0.4 * i, dict(q), H, P))
    return out


@pytest.mark.parametrize("variant", CAUSAL_VARIANTS, ids=lambda v: v.push_off)
@pytest.mark.parametrize("spin", ["free", "no_spin"])
def test_the_reduced_walker_takes_the_same_steps_on_both(variant, spin):
    """The controller's swing law (a landing sole it moves, the push-off torque) over two steps
    from each strike, on the numpy and the compiled formulation."""
    from mujoco_models.walkers.params import GaitParams

    desc = parametric_biped()
    strikes = _strikes(desc)
    inp = WalkInputs(desc, BipedLegs(desc.thigh_length, desc.shank_length), GaitParams(), spin,
                     {s.index: s for s in strikes})  # fmt: skip
    runs = {m: run_walker(inp, strikes, 2, variant, dt=4e-3, method=m)
            for m in ("numpy", "compiled")}  # fmt: skip
    n_steps = 0
    for ra, rb in zip(runs["numpy"], runs["compiled"], strict=True):
        assert len(ra) == len(rb)
        for a, b in zip(ra, rb, strict=True):
            ca, cb = a.record, b.record
            assert ca.status == cb.status
            if not ca.struck:
                continue
            n_steps += 1
            assert ca.t_step == pytest.approx(cb.t_step, abs=TOL)
            np.testing.assert_allclose(ca.y_end, cb.y_end, rtol=0, atol=TOL)
            np.testing.assert_allclose(ca.landing, cb.landing, rtol=0, atol=TOL)
            np.testing.assert_allclose(ca.trail, cb.trail, rtol=0, atol=TOL)
            assert ca.push_off_work_J == pytest.approx(cb.push_off_work_J, abs=TOL)
    assert n_steps >= 2


def test_the_harness_bench_times_both_formulations_on_the_same_steps():
    """``python -m validation.experiments.bench.harness``'s table 4, at its smallest: both
    formulations take the same steps (to rounding) and each has a CPU time."""
    from validation.experiments.bench.harness import walking_steps

    row = walking_steps(n_strikes=2, n_steps=1, repeats=1).iloc[0]
    assert row.steps >= 1
    assert row.numpy_cpu_s > 0 and row.compiled_cpu_s > 0
    assert row.speedup_cpu == pytest.approx(row.numpy_cpu_s / row.compiled_cpu_s, rel=1e-12)
    assert row.max_step_time_diff_s < TOL and row.max_end_state_diff < TOL
