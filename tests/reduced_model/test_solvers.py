"""The solvers' front door (:mod:`reduced_model.solvers`): one registry of methods, each saying
which operations it has and why it cannot run a case; ``"auto"`` picks the compiled method where
it supports the case and the reference otherwise; the kernel's evaluation budget stops a run
without changing one that stays within it."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from reduced_model.body import RigidBody
from reduced_model.budgets import RunBudgetExceeded
from reduced_model.dynamics.state import batched_initial_states, initial_state
from reduced_model.dynamics.stop import StopReason
from reduced_model.foot import BatchedEllipsoidFoot, EllipsoidFoot
from reduced_model.slope import gravity_vector
from reduced_model.solvers import (
    METHODS,
    method_names,
    resolve,
    rollout,
    simulate,
    simulate_steps,
)
from reduced_model.solvers.base import AdaptiveRun, FixedStepBatch, Method, StepBatch
from reduced_model.solvers.compiled import Compiled
from reduced_model.spatial import quat_from_axis_angle

J = np.array([[1.6, 0.02, -0.05], [0.02, 1.45, 0.03], [-0.05, 0.03, 0.35]])


def _body(**foot):
    f = EllipsoidFoot([0.15, 0.12, 0.025], [0.0, 0.0, 0.025], name="r", **foot)
    return RigidBody(22.0, [0.01, 0.05, 0.45], J, {"r": f})


def _start(body, spin="free"):
    w = [0.3, 1.0, 0.1 if spin == "free" else 0.0]
    q = quat_from_axis_angle([-0.6, -0.8, 0.1], 0.2)
    return initial_state(body, "r", q, w, spin=spin, contact=[0.0, 0.0])


def test_the_registry_says_what_each_method_does():
    assert list(METHODS) == ["scipy", "numpy", "compiled"]
    assert {n: m.operations for n, m in METHODS.items()} == {
        "scipy": ("simulate",),
        "numpy": ("rollout", "steps"),
        "compiled": ("simulate", "rollout", "steps"),
    }
    assert all(isinstance(m, Method) and m.name == n for n, m in METHODS.items())
    assert method_names() == ("auto", "scipy", "numpy", "compiled")
    assert method_names("simulate") == ("auto", "scipy", "compiled")
    assert method_names("rollout") == ("auto", "numpy", "compiled")
    assert method_names("steps") == ("auto", "numpy", "compiled")


def test_a_method_without_an_operation_says_so():
    body = _body()
    with pytest.raises(ValueError, match="method 'numpy' cannot run this case: .* no adaptive"):
        simulate(body, "r", _start(body), method="numpy")
    foot = body.foot("r")
    y0 = batched_initial_states(body, foot, [1, 0, 0, 0], [[0.1, 0.2, 0.0]])
    with pytest.raises(ValueError, match="method 'scipy' cannot run this case: .* fixed-step"):
        rollout(body, foot, y0, method="scipy")
    with pytest.raises(ValueError, match=r"unknown method 'rk4'; expected one of \['auto', "):
        simulate(body, "r", _start(body), method="rk4")


def test_auto_is_the_compiled_method_where_it_supports_the_case():
    body = _body()
    run = AdaptiveRun(body=body, stance="r", y0=_start(body))
    assert resolve("auto", run) is METHODS["compiled"]
    unsupported = {
        "an applied wrench": dict(applied_wrench=lambda t, y: np.zeros(6)),
        "an inclined floor": dict(g=gravity_vector(9.81, 3.0, 0.0)),
    }
    for reason, kw in unsupported.items():
        other = dataclasses.replace(run, **kw)
        assert resolve("auto", other) is METHODS["scipy"]
        assert reason in METHODS["compiled"].why_not_simulate(other)
        with pytest.raises(ValueError, match=f"method 'compiled' cannot run this case: {reason}"):
            resolve("compiled", other)
    whole = _body(max_tilt_deg=180.0)
    run = AdaptiveRun(body=whole, stance="r", y0=_start(whole))
    assert "usable over its whole surface" in METHODS["compiled"].why_not_simulate(run)
    assert resolve("auto", run) is METHODS["scipy"]
    foot = BatchedEllipsoidFoot([[0.15, 0.12, 0.025]], [0.0, 0.0, 0.025])
    y0 = batched_initial_states(body, foot, [1, 0, 0, 0], [[0.1, 0.2, 0.0]])
    assert resolve("auto", FixedStepBatch(body=body, foot=foot, y0=y0)) is METHODS["compiled"]


def test_a_method_object_is_accepted_and_auto_runs_what_it_names():
    body = _body()
    y0 = _start(body)
    a = simulate(body, "r", y0, duration=0.3)
    b = simulate(body, "r", y0, duration=0.3, method=Compiled())
    c = simulate(body, "r", y0, duration=0.3, method="compiled")
    for r in (b, c):
        np.testing.assert_array_equal(a.y, r.y)
        assert a.table.equals(r.table) and a.n_rhs == r.n_rhs
    assert a.stop_reason == StopReason.DURATION


def test_the_front_door_and_the_problems_have_the_same_defaults():
    """``simulate`` / ``rollout`` / ``simulate_steps`` and the records they build
    (:class:`AdaptiveRun`, :class:`FixedStepBatch`, :class:`StepBatch`) state their defaults
    twice; they must agree."""
    for fn, record in ((simulate, AdaptiveRun), (rollout, FixedStepBatch),
                       (simulate_steps, StepBatch)):  # fmt: skip
        params = inspect.signature(fn).parameters
        fields = {f.name: f.default for f in dataclasses.fields(record)}
        for name, p in params.items():
            if name == "method":
                assert p.default == "auto"
                continue
            if p.default is inspect.Parameter.empty:
                assert fields[name] is dataclasses.MISSING, name
            else:
                assert fields[name] == p.default, name
        assert set(params) - {"method"} == set(fields)


def test_the_kernel_budget_stops_a_run_and_leaves_one_within_it_alone():
    body = _body()
    y0 = _start(body)
    free = simulate(body, "r", y0, duration=0.5, method="compiled")
    within = simulate(body, "r", y0, duration=0.5, method=Compiled(rhs_budget=free.n_rhs + 1))
    np.testing.assert_array_equal(free.y, within.y)
    assert free.table.equals(within.table) and free.n_rhs == within.n_rhs
    with pytest.raises(RunBudgetExceeded, match="rhs_budget.*100 evaluations of Theorem 1"):
        simulate(body, "r", y0, duration=0.5, method=Compiled(rhs_budget=100))


def test_the_steps_operation_says_what_it_cannot_run():
    """``simulate_steps``: a method without the operation says so; phases whose stance soles
    differ cannot share a batch; no phase is no result."""
    from reduced_model.hybrid.law import FixedFeet
    from reduced_model.solvers.base import StancePhase

    foot = EllipsoidFoot([0.15, 0.12, 0.025], [0.0, 0.0, 0.025])
    other = EllipsoidFoot([0.15, 0.12, 0.025], [0.0, 0.3, 0.025])
    body = RigidBody(22.0, [0.01, 0.05, 0.45], np.diag([1.0, 1.2, 0.4]), {"r": foot, "l": other})
    y0 = initial_state(body, "r", [1, 0, 0, 0], [0.1, 0.2, 0.0], spin="no_spin", contact=[0, 0])
    ph = StancePhase(body, "r", "l", y0, 0.0, np.array([0.0, 1.0, 0.0]))
    with pytest.raises(ValueError, match="method 'scipy' cannot run this case: .* landing-foot"):
        simulate_steps([ph], law=FixedFeet(), method="scipy")
    # an ellipsoid sole on a level floor runs compiled; a gravity vector (a slope) on numpy
    assert resolve("auto", StepBatch(phases=(ph,), law=FixedFeet())) is METHODS["compiled"]
    sloped = StepBatch(phases=(ph,), law=FixedFeet(), g=np.array([0.5, 0.0, -9.79]))
    assert resolve("auto", sloped) is METHODS["numpy"]
    with pytest.raises(ValueError, match="'compiled' cannot run this case: an inclined floor"):
        simulate_steps([ph], law=FixedFeet(), method="compiled", g=np.array([0.5, 0.0, -9.79]))
    whole = EllipsoidFoot([0.15, 0.12, 0.025], [0.0, 0.0, 0.025], max_tilt_deg=180.0)
    round_body = RigidBody(22.0, [0.01, 0.05, 0.45], np.diag([1.0, 1.2, 0.4]),
                           {"r": whole, "l": other})  # fmt: skip
    ph3 = StancePhase(round_body, "r", "l", y0, 0.0, ph.push_axis)
    assert resolve("auto", StepBatch(phases=(ph3,), law=FixedFeet())) is METHODS["numpy"]
    moved = RigidBody(22.0, [0.01, 0.05, 0.45], np.diag([1.0, 1.2, 0.4]),
                      {"r": other, "l": foot})  # fmt: skip
    ph2 = StancePhase(moved, "r", "l", y0, 0.0, ph.push_axis)
    with pytest.raises(ValueError, match="same stance sole"):
        simulate_steps([ph, ph2], law=FixedFeet())
    assert simulate_steps([], law=FixedFeet()) == []
    with pytest.raises(ValueError, match="dt and t_max must be positive"):
        simulate_steps([ph], law=FixedFeet(), dt=0.0)
