"""The arena's protocol models (LIP, ALIP, the baselines) on hand-built strike states: LIP and ALIP
against scipy integrations of their Newtonian equations from the strike state (the momentum
about the contact summed directly as ``L_O - p x m v``), the baselines against gaits on which
they are exact by construction (a period-2 gait for persistence, a mirror-symmetric one for the
previous step, a linear law for the regression), and a planted perturbation (a wrong pendulum
height) that must move each template's prediction."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from reduced_model.body import GRAVITY
from reduced_model.models.baselines import PERSISTENCE, PREVIOUS, REGRESSION, RegressionModel
from reduced_model.models.registry import get_model
from reduced_model.models.templates import ALIP, LIP
from reduced_model.walking.inputs import StrikeState, WalkInputs

#: solve_ivp's DOP853 at rtol 1e-11 over ~0.4 s of an unstable flow: ~1e-9 of the state's size
ODE = dict(method="DOP853", rtol=1e-11, atol=1e-12)
INTEGRATION_TOL = 1e-7
M = 40.0


def _pose(x, y, psi):
    H = np.eye(4)
    c, s = math.cos(psi), math.sin(psi)
    H[:2, :2] = [[c, -s], [s, c]]
    H[:3, 3] = [x, y, 0.05]
    return H


def _strike(k, t, com, v, contact, *, psi=0.0, L_com=(0.0, 0.0, 0.0)):
    com, v, contact = (np.asarray(a, float) for a in (com, v, contact))
    L_O = np.asarray(L_com, float) + np.cross(com, M * v)  # about the world origin
    stance = "left" if k % 2 else "right"
    return StrikeState(
        k, stance, t, {}, _pose(contact[0], contact[1], psi), np.concatenate([L_O, M * v]),
        com_m=com, contact_m=contact, mass_kg=M,
    )  # fmt: skip


def _inputs(strikes):
    return WalkInputs(None, None, None, "no_spin", {s.index: s for s in strikes})


def _two_strikes(L_com=(0.0, 0.0, 0.0)):
    """Strike 0 then strike 1 (0.41 s later): step 1's step time is 0.41 s by the rule."""
    a = _strike(0, 0.0, [0.0, 0.0, 0.8], [0.5, 0.1, 0.0], [0.0, 0.05, 0.0])
    b = _strike(1, 0.41, [0.2, 0.02, 0.78], [0.45, -0.12, -0.05], [0.28, -0.05, 0.0],
                L_com=L_com)  # fmt: skip
    return _inputs([a, b]), b


def test_lip_is_the_integrated_pendulum_from_the_strike():
    inp, s = _two_strikes()
    (p,) = LIP.predict_steps(inp, [1])
    assert p.struck and p.step_time_s == pytest.approx(0.41, abs=1e-12)
    H = s.com_m[2] - s.contact_m[2]
    w2 = GRAVITY / H

    def f(t, y):  # x'' = (g / H) (x - p), both axes
        return [y[2], y[3], w2 * (y[0] - s.contact_m[0]), w2 * (y[1] - s.contact_m[1])]

    v0 = s.P_world[3:] / M
    sol = solve_ivp(f, (0.0, 0.41), [*s.com_m[:2], *v0[:2]], **ODE)
    y = sol.y[:, -1]
    np.testing.assert_allclose(p.com_next_m, [y[0], y[1], s.com_m[2]], atol=INTEGRATION_TOL)
    np.testing.assert_allclose(p.vcom_next_m_s, [y[2], y[3], 0.0], atol=INTEGRATION_TOL)
    np.testing.assert_allclose(p.vcom_post_m_s, [v0[0], v0[1], 0.0], atol=1e-15)
    assert p.landing_xy_m is None and p.energy_lost_J is None and p.w_post_rad_s is None


def test_alip_is_the_integrated_momentum_about_the_contact():
    L_com = (0.3, -0.8, 0.1)
    inp, s = _two_strikes(L_com)
    (p,) = ALIP.predict_steps(inp, [1])
    c, pc = s.com_m, s.contact_m
    v = s.P_world[3:] / M
    L_p = np.asarray(L_com) + np.cross(c - pc, M * v)  # (A1) summed directly
    np.testing.assert_allclose(p.L_contact_post, L_p, atol=1e-12)
    H = c[2] - pc[2]

    def f(t, y):  # x_c' = ell / (m H), ell' = m g x_c; ell = (L_y, -L_x)
        return [y[2] / (M * H), y[3] / (M * H), M * GRAVITY * y[0], M * GRAVITY * y[1]]

    sol = solve_ivp(f, (0.0, 0.41), [*(c - pc)[:2], L_p[1], -L_p[0]], **ODE)
    y = sol.y[:, -1]
    np.testing.assert_allclose(p.com_next_m[:2], pc[:2] + y[:2], atol=INTEGRATION_TOL)
    np.testing.assert_allclose(p.vcom_next_m_s[:2], y[2:] / (M * H), atol=INTEGRATION_TOL)
    np.testing.assert_allclose(p.L_stance_next_xy, [-y[3], y[2]], atol=1e-5)
    assert p.vcom_post_m_s is None  # ALIP's state is the momentum, not the velocity
    # the centroidal momentum moves ALIP and not LIP (LIP drops it)
    inp0, _ = _two_strikes()
    (p0,) = ALIP.predict_steps(inp0, [1])
    assert np.linalg.norm(p0.vcom_next_m_s - p.vcom_next_m_s) > 1e-3
    (q, q0) = (LIP.predict_steps(inp, [1])[0], LIP.predict_steps(inp0, [1])[0])
    np.testing.assert_allclose(q.vcom_next_m_s, q0.vcom_next_m_s, atol=1e-15)


@pytest.mark.parametrize("model", [LIP, ALIP], ids=["lip", "alip"])
def test_a_wrong_pendulum_height_moves_the_template(model):
    inp, _ = _two_strikes()
    (p,) = model.predict_steps(inp, [1])
    (q,) = model.replace(height_scale=1.5).predict_steps(inp, [1])
    assert np.linalg.norm(p.vcom_next_m_s - q.vcom_next_m_s) > 0.02  # m/s
    assert np.linalg.norm(p.com_next_m - q.com_next_m) > 2e-3  # m


def test_templates_refuse_a_strike_without_its_point_state():
    inp, s = _two_strikes()
    bare = StrikeState(2, "right", 0.8, {}, np.eye(4), s.P_world)
    inp = _inputs([*inp.strikes.values(), bare])
    (p,) = LIP.predict_steps(inp, [2])
    assert not p.struck and "no CoM" in p.status and p.vcom_next_m_s is None
    with pytest.raises(ValueError, match="height_scale"):
        LIP.replace(height_scale=0.0)


def _periodic_gait(n, *, period2_only):
    """A straight gait along a heading of 0.3 rad: left and right steps mirror each other about
    the heading, unless ``period2_only`` (then the right steps differ: only period 2 holds)."""
    psi = 0.3
    R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    strikes, t, x = [], 0.0, 0.0
    for k in range(n):
        right = k % 2 == 0
        side = -1.0 if right else 1.0
        extra = 0.03 if (period2_only and right) else 0.0
        dt = 0.4 + extra
        foot = R @ [x, side * 0.1]
        com = R @ [x + 0.05, side * 0.02 + extra]
        v = R @ [0.5 + extra, -side * 0.1]
        strikes.append(_strike(k, t, [*com, 0.8], [*v, -0.02], [*foot, 0.0], psi=psi))
        t += dt
        x += 0.2 + extra
    return _inputs(strikes)


def test_persistence_is_exact_on_a_period_two_gait_and_previous_is_not():
    inp = _periodic_gait(10, period2_only=True)
    ks = list(range(3, 8))
    truth = {k: inp.strikes[k + 1] for k in ks}
    for p in PERSISTENCE.predict_steps(inp, ks):
        s = truth[p.index]
        assert p.struck
        assert p.step_time_s == pytest.approx(s.t_strike - inp.strikes[p.index].t_strike, abs=1e-12)
        np.testing.assert_allclose(p.com_next_m, s.com_m, atol=1e-12)
        np.testing.assert_allclose(p.vcom_next_m_s, s.P_world[3:] / M, atol=1e-12)
        np.testing.assert_allclose(p.landing_xy_m, s.contact_m[:2], atol=1e-12)
    errs = [np.linalg.norm(p.com_next_m - truth[p.index].com_m)
            for p in PREVIOUS.predict_steps(inp, ks)]  # fmt: skip
    assert min(errs) > 1e-2  # the right steps differ by 3 cm


def test_previous_is_exact_on_a_mirror_symmetric_gait():
    inp = _periodic_gait(10, period2_only=False)
    for p in PREVIOUS.predict_steps(inp, list(range(2, 8))):
        s = inp.strikes[p.index + 1]
        np.testing.assert_allclose(p.com_next_m, s.com_m, atol=1e-12)
        np.testing.assert_allclose(p.vcom_next_m_s, s.P_world[3:] / M, atol=1e-12)
        np.testing.assert_allclose(p.landing_xy_m, s.contact_m[:2], atol=1e-12)
        L = s.P_world[:3] - np.cross(inp.strikes[p.index].contact_m, s.P_world[3:])
        np.testing.assert_allclose(p.L_stance_next_xy, L[:2], atol=1e-10)
        d = s.com_m - inp.strikes[p.index].com_m
        assert p.heading_rad == pytest.approx(math.atan2(d[1], d[0]), abs=1e-12)


def _turning_gait(n, turn=0.08):
    """A gait turning by ``turn`` rad a step whose right and left steps differ but repeat with
    period 2 in their own step frames (positions, velocities, the momentum about the CoM, step
    times, the next foot's place and yaw): persistence's closed loop is exact on it."""
    strikes, t, o, psi = [], 0.0, np.zeros(2), 0.3
    for k in range(n):
        right = k % 2 == 0
        side, extra = (-1.0, 0.03) if right else (1.0, 0.0)
        R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
        com = o + R @ [0.05, -side * 0.08 + extra]
        v = R @ [0.5 + extra, -side * 0.1]
        L = [*(R @ [0.4 * side, 1.5 + extra]), 0.2]
        strikes.append(_strike(k, t, [*com, 0.8], [*v, -0.02], [*o, 0.0], psi=psi, L_com=L))
        t += 0.4 + extra
        o = o + R @ [0.2 + extra, -side * 0.2]
        psi += turn + (0.02 if right else 0.0)
    return _inputs(strikes)


def _truth(inp, k):
    """Step ``k`` as the strikes observe it (the arena's truth)."""
    a, b = inp.strikes[k], inp.strikes[k + 1]
    d = b.com_m - a.com_m
    return {
        "step_time_s": b.t_strike - a.t_strike, "com_next_m": b.com_m,
        "vcom_next_m_s": b.P_world[3:] / M, "landing_xy_m": b.contact_m[:2],
        "L_stance_next_xy": (b.P_world[:3] - np.cross(a.contact_m, b.P_world[3:]))[:2],
        "heading_rad": math.atan2(d[1], d[0]),
    }  # fmt: skip


def test_persistence_walks_a_turning_period_two_gait_exactly_from_its_start():
    """Closed loop from strike 5: every later step is predicted from steps 3 and 4 only, each
    placed where the previous predicted one landed, and matches the gait; changing every strike
    after the start changes nothing."""
    inp = _turning_gait(14)
    cl = PERSISTENCE.closed_loop(inp, 5, 7)
    assert cl.status == "ok" and [p.index for p in cl.steps] == list(range(5, 12))
    assert [p.stance for p in cl.steps] == [inp.strikes[k].stance for k in range(5, 12)]
    for p in cl.steps:
        want = _truth(inp, p.index)
        assert p.t_strike == pytest.approx(inp.strikes[p.index].t_strike, abs=1e-12)
        assert p.heading_rad == pytest.approx(want.pop("heading_rad"), abs=1e-12)
        assert p.step_time_s == pytest.approx(want.pop("step_time_s"), abs=1e-12)
        for key, v in want.items():
            np.testing.assert_allclose(getattr(p, key), v, atol=1e-10, err_msg=key)
    np.testing.assert_allclose(cl.com_strike[-1], inp.strikes[12].com_m, atol=1e-10)
    # causal: the strikes after the start are never read
    future = {k: s for k, s in inp.strikes.items() if k <= 5}
    future.update({k: _strike(k, 9.0 + k, [5, 5, 0.8], [2, 0, 0], [5, 5, 0]) for k in range(6, 14)})
    again = PERSISTENCE.closed_loop(_inputs(list(future.values())), 5, 7)
    for p, q in zip(cl.steps, again.steps, strict=True):
        np.testing.assert_array_equal(p.com_next_m, q.com_next_m)
    # step k-1 repeated (mirrored) drifts off the turning gait within a few steps
    prev = PREVIOUS.closed_loop(inp, 5, 7)
    assert np.linalg.norm(prev.steps[-1].landing_xy_m - inp.strikes[12].contact_m[:2]) > 0.05


def test_previous_walks_a_mirror_symmetric_gait_exactly_and_a_missing_step_stops_it():
    inp = _periodic_gait(10, period2_only=False)
    cl = PREVIOUS.closed_loop(inp, 3, 5)
    assert cl.status == "ok"
    for p in cl.steps:
        np.testing.assert_allclose(p.landing_xy_m, _truth(inp, p.index)["landing_xy_m"],
                                   atol=1e-12)  # fmt: skip
    gap = _inputs([s for k, s in inp.strikes.items() if k != 1])
    stopped = PERSISTENCE.closed_loop(gap, 3, 4)
    assert stopped.failed and "step 1 was not observed" in stopped.status
    assert len(stopped.steps) == 1 and not stopped.steps[0].struck
    with pytest.raises(ValueError, match="step 30 has no recorded heel strike"):
        PERSISTENCE.closed_loop(inp, 30, 2)
    bare = dict(inp.strikes)
    bare[3] = dataclasses.replace(bare[3], com_m=None)
    cut = PERSISTENCE.closed_loop(_inputs(list(bare.values())), 3, 4)
    assert cut.failed and "no CoM, contact point or mass" in cut.status and not cut.com_strike


def test_the_regression_uses_only_earlier_steps_and_learns_a_linear_law():
    rng = np.random.default_rng(3)
    strikes, t = [], 0.0
    for k in range(14):  # the step time is a linear law of the forward speed at the strike
        v = np.array([0.4 + 0.2 * rng.random(), 0.0, 0.0])
        strikes.append(_strike(k, t, [0.0, 0.0, 0.8], v, [0.0, 0.0, 0.0]))
        t += 0.2 + 0.5 * v[0]
    inp = _inputs(strikes)
    model = RegressionModel(ridge=1e-9, min_steps=4)
    few = model.predict_steps(inp, [3])[0]
    assert not few.struck and "completed steps" in few.status
    for p in model.predict_steps(inp, range(6, 13)):
        v = inp.strikes[p.index].P_world[3] / M
        assert p.step_time_s == pytest.approx(0.2 + 0.5 * v, abs=1e-6)
    # causal: changing a future strike does not change the prediction of step 8
    changed = dict(inp.strikes)
    changed[12] = _strike(12, changed[12].t_strike + 1.0, [0, 0, 0.8], [2, 0, 0], [0, 0, 0])
    a = model.predict_steps(inp, [8])[0]
    b = model.predict_steps(WalkInputs(None, None, None, "no_spin", changed), [8])[0]
    assert a.step_time_s == b.step_time_s
    assert REGRESSION.name == "regression"


def test_every_arena_model_is_registered():
    for n in ("lip", "alip", "persistence", "previous", "regression", "same_timing"):
        assert get_model(n).name == n


@pytest.mark.parametrize("model", [LIP, ALIP], ids=["lip", "alip"])
def test_the_templates_closed_loop_transfers_the_support_with_the_state_continuous(model):
    from mujoco_models.walkers.params import GaitParams
    from reduced_model.models.protocol import ClosedLoopModel

    inp, s = _two_strikes((0.3, -0.8, 0.1))
    inp = WalkInputs(None, None, GaitParams(), "no_spin", inp.strikes)
    assert isinstance(model, ClosedLoopModel)
    run = model.closed_loop(inp, 1, 3)
    assert run.status == "ok" and [p.index for p in run.steps] == [1, 2, 3]
    (one,) = model.predict_steps(inp, [1])
    np.testing.assert_allclose(run.steps[0].vcom_next_m_s, one.vcom_next_m_s, atol=1e-15)
    a, b = run.steps[0], run.steps[1]
    # step 2 starts where step 1 ended, on its landing point, at the time it predicted
    assert b.t_strike == pytest.approx(a.t_strike + a.step_time_s, abs=1e-12)
    np.testing.assert_allclose(run.strikes[1].contact_m[:2], a.landing_xy_m, atol=1e-15)
    np.testing.assert_allclose(run.strikes[1].com_m, a.com_next_m, atol=1e-15)
    # and the CoM flows on from there: the pendulum integrated on the new foot
    c0, p1 = a.com_next_m, run.strikes[1].contact_m
    if model is LIP:
        H, v0 = c0[2] - p1[2], a.vcom_next_m_s
    else:  # ALIP: ell unchanged through the transfer (A2 with v_z = 0), v = ell / (m H)
        H = c0[2] - p1[2]
        v0 = np.array([a.L_stance_next_xy[1], -a.L_stance_next_xy[0], 0.0]) / (M * H)
    w2 = GRAVITY / H

    def f(t, y):
        return [y[2], y[3], w2 * (y[0] - p1[0]), w2 * (y[1] - p1[1])]

    sol = solve_ivp(f, (0.0, b.step_time_s), [c0[0], c0[1], v0[0], v0[1]], **ODE)
    np.testing.assert_allclose(b.com_next_m[:2], sol.y[:2, -1], atol=INTEGRATION_TOL)
    np.testing.assert_allclose(b.vcom_next_m_s[:2], sol.y[2:, -1], atol=INTEGRATION_TOL)
    # the stance foot alternates
    assert [p.stance for p in run.steps] == ["left", "right", "left"]
    # without a placement law the closed loop stops after its first step, saying why
    bare = model.closed_loop(WalkInputs(None, None, None, "no_spin", inp.strikes), 1, 3)
    assert bare.failed and "no placement law" in bare.status and len(bare.steps) == 1


def _with_post(s: StrikeState, v_post, L_post) -> StrikeState:
    import dataclasses

    return dataclasses.replace(s, vcom_post_m_s=np.asarray(v_post, float),
                               L_contact_post=np.asarray(L_post, float))  # fmt: skip


def test_same_timing_adds_the_same_foots_last_jump_turned_into_the_new_frame():
    """Strike 2's pre-impact state plus strike 0's impact jump, turned by the feet's yaw
    difference: on a gait whose jump is the same in each step's frame it is exact; it reads
    strike 0's post-impact measurement and never strike 2's own; a strike 0 without one is an
    invalid start."""
    from reduced_model.models.baselines import SAME_TIMING

    turn = 0.3
    a = _strike(0, 0.0, [0.0, 0.0, 0.8], [0.5, 0.1, 0.0], [0.0, 0.05, 0.0])
    b = _strike(1, 0.4, [0.2, 0.0, 0.8], [0.5, -0.1, 0.0], [0.25, -0.05, 0.0])
    c = _strike(2, 0.8, [0.4, 0.05, 0.79], [0.45, 0.2, -0.02], [0.5, 0.06, 0.0], psi=turn)
    jump_v, jump_L = np.array([-0.1, 0.02, 0.05]), np.array([0.4, -1.5, 0.2])

    def rot(v):  # step 0's frame (yaw 0) into step 2's (yaw `turn`): xy turned, z kept
        cz, sz = math.cos(turn), math.sin(turn)
        return np.array([cz * v[0] - sz * v[1], sz * v[0] + cz * v[1], v[2]])

    def pre(s):
        P = s.P_world
        return P[3:] / M, P[:3] - np.cross(s.contact_m, P[3:])

    va, La = pre(a)
    a = _with_post(a, va + jump_v, La + jump_L)
    (p,) = SAME_TIMING.predict_steps(_inputs([a, b, c]), [2])
    vc, Lc = pre(c)
    assert p.struck and p.step_time_s is None and p.landing_xy_m is None
    np.testing.assert_allclose(p.vcom_post_m_s, vc + rot(jump_v), atol=1e-14)
    np.testing.assert_allclose(p.L_contact_post, Lc + rot(jump_L), atol=1e-13)
    # strike 2's own post-impact measurement is the answer, never an input
    (q,) = SAME_TIMING.predict_steps(_inputs([a, b, _with_post(c, [9.0] * 3, [9.0] * 3)]), [2])
    np.testing.assert_array_equal(q.vcom_post_m_s, p.vcom_post_m_s)
    # a planted jump of twice the size moves the prediction by the jump
    a2 = _with_post(a, va + 2 * jump_v, La + 2 * jump_L)
    (r,) = SAME_TIMING.predict_steps(_inputs([a2, b, c]), [2])
    np.testing.assert_allclose(r.vcom_post_m_s - p.vcom_post_m_s, rot(jump_v), atol=1e-14)
    a0 = _strike(0, 0.0, [0.0, 0.0, 0.8], [0.5, 0.1, 0.0], [0.0, 0.05, 0.0])
    (f,) = SAME_TIMING.predict_steps(_inputs([a0, b, c]), [2])
    assert f.status == "invalid_start:strike 0 has no post-impact measurement"
    assert f.vcom_post_m_s is None
