"""The ``"steps"`` operation of method ``"numpy"``: a batch of walking steps, each a locked body
rolling on its stance sole (Theorem 1) under gravity and a law's applied wrench until its landing
foot reaches the floor, integrated together with classical RK4 at a fixed step
(:func:`integrate_steps`).

Each step is a :class:`~reduced_model.solvers.base.StancePhase` with its own locked inertia; the
law (:class:`~reduced_model.solvers.base.PhaseLaw`) supplies the applied wrench (a push-off, a
measured hip wrench) and, if it moves the swing foot, where the landing sole is. The pieces: the
batch's stacked bodies and the law's wrench (:class:`StepEvaluator`), the RK4 step
(:meth:`StepEvaluator.rk4`, the classical tableau written out: the order of its operations is
that of the reference numbers), the landing-foot event (:meth:`StepEvaluator.landing_height`)
and the other stop checks (:meth:`StepEvaluator.checks`), the secant refinement of a strike
(:func:`_refine_strike`) and the loop (:func:`integrate_steps`). The compiled method runs the
same loop with its own evaluator of Theorem 1 (:mod:`reduced_model.solvers.compiled_steps`).
Checked against the adaptive reference :func:`reduced_model.solvers.simulate` in
``tests/validation/experiments/test_walking.py``.
"""

from __future__ import annotations

import math

import numpy as np

from .. import batch as B
from ..dynamics.result import PhaseResult
from ..dynamics.rolling import contact_wrench, rolling_rhs, rolling_terms
from ..dynamics.stop import StopReason, strike_reason
from ..spatial import quat_to_matrix
from .base import StepBatch

__all__ = ["StepEvaluator", "integrate_steps"]

#: How far below the floor a landing foot fixed in the body may start (m): a strike is its
#: downward crossing, so a start below it is invalid.
START_TOL_M = 1e-5


class StepEvaluator:
    """The phases' bodies and landing soles stacked for vectorised evaluation, and their law;
    every method takes the states ``y`` of the phases ``idx``."""

    def __init__(self, batch: StepBatch):
        phases = batch.phases
        self.law = batch.law
        self.k = batch.k
        self.g = batch.g
        self.foot = phases[0].body.foot(phases[0].stance)  # the same in every phase (checked)
        self.I = np.stack([p.body.inertia for p in phases])
        self.mass = np.array([p.body.mass for p in phases])
        self.com = np.stack([p.body.com for p in phases])
        land = [p.body.foot(p.landing) for p in phases]
        self.a2 = np.stack([lf.semi_axes**2 for lf in land])
        self.Lc = np.stack([lf.center for lf in land])
        self.LQ = np.stack([lf.R_fb for lf in land])
        self.axis = np.stack([p.push_axis for p in phases])
        self.cos_lean = math.cos(math.radians(batch.max_lean_deg))

    def terms(self, y, tau, idx):
        """Theorem 1's terms at ``y`` with the law's applied wrench, and the push-off torque."""
        if self.law.applied_wrench is None:
            W, push = None, None
        else:
            W, push = self.law.applied_wrench(tau, y, B.quat_to_matrix(y[:, :4]), idx)
        tm = rolling_terms(
            y, self.I[idx], self.mass[idx], self.com[idx], self.foot, self.k, g=self.g, W_applied=W
        )
        return tm, push

    def derivative(self, tm, y):
        """The state derivative at ``y`` from its terms."""
        return rolling_rhs(tm, y)

    def floor_force_z(self, tm, idx):
        """The floor's normal force on the body (world z, N) from the terms."""
        return B.matvec(tm.R, contact_wrench(tm, self.I[idx])[:, 3:])[:, 2]

    def margin(self, tm):
        """The contact's margin on the usable surface of the stance sole."""
        return self.foot.usable_margin(tm.r_1)

    def body_rate(self, tm):
        """The body's angular velocity (body frame)."""
        return tm.T[:, :3]

    def contact_xy(self, y, tm):
        """The contact point on the floor (x, y)."""
        return (y[:, 4:7] + B.matvec(tm.R, tm.r_1))[:, :2]

    def rk4(self, y, tau, h, idx, t1=None):
        """One classical RK4 step of length ``h`` (``t1``: the terms at ``y``, if known)."""
        if t1 is None:
            t1, _ = self.terms(y, tau, idx)
        f = self.derivative
        k1 = f(t1, y)
        y2 = y + 0.5 * h * k1
        k2 = f(self.terms(y2, tau + 0.5 * h, idx)[0], y2)
        y3 = y + 0.5 * h * k2
        k3 = f(self.terms(y3, tau + 0.5 * h, idx)[0], y3)
        y4 = y + h * k3
        k4 = f(self.terms(y4, tau + h, idx)[0], y4)
        return y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

    def landing_height(self, y, idx, tau: float = 0.0):
        """Height of the landing sole's lowest point above the floor (the sole fixed in the body,
        or where the law puts it at ``tau``)."""
        R = B.quat_to_matrix(y[:, :4])
        ez_b = R[:, 2, :]  # the world z axis in body coordinates
        if self.law.landing_sole is None:
            Lc, LQ = self.Lc[idx], self.LQ[idx]
        else:
            Lc, LQ = self.law.landing_sole(tau, y, idx)
        v = B.matvec(B.transpose(LQ), ez_b)
        return y[:, 6] + B.dot(ez_b, Lc) - np.sqrt(B.dot(self.a2[idx], v * v))

    def checks(self, y, tau, idx):
        """The terms, the floor's normal force, the contact's margin on the usable surface, the
        lean margin and the push-off power."""
        tm, push = self.terms(y, tau, idx)
        d = B.matvec(tm.R, self.com[idx] - tm.r_1)
        lean = d[:, 2] / np.linalg.norm(d, axis=1) - self.cos_lean
        if push is None:
            power = np.zeros(len(idx))
        else:
            power = push * B.dot(self.body_rate(tm), self.axis[idx])
        return tm, self.floor_force_z(tm, idx), self.margin(tm), lean, power


def _refine_strike(bt: StepEvaluator, i: int, y_i, tau: float, dt: float, h_lo, h_hi, y_hi):
    """Secant refinement (4 iterations, to ~1e-9 m) of phase ``i``'s landing-foot floor crossing
    inside the step from ``tau`` (state ``y_i`` (1, n), height ``h_lo > 0``) to ``tau + dt``
    (state ``y_hi``, height ``h_hi <= 0``). Returns the time into the step and the state there."""
    idx = np.array([i])
    lo, hi, hlo, hhi = 0.0, dt, h_lo, h_hi
    a, yi = hi, y_hi
    for _it in range(4):
        a = lo + (hi - lo) * hlo / (hlo - hhi) if hlo != hhi else hi
        yi = bt.rk4(y_i, tau, a, idx)
        ha = float(bt.landing_height(yi, idx, tau + a)[0])
        if abs(ha) < 1e-9:
            break
        if ha > 0:
            lo, hlo = a, ha
        else:
            hi, hhi = a, ha
    return a, yi


def _stop_reason(non_finite: bool, margin: float, fz: float) -> StopReason:
    """Why a step stopped without a strike, in the order the checks are read."""
    if non_finite:
        return StopReason.NON_FINITE
    if margin < 0:
        return StopReason.LEFT_SURFACE
    if fz < 0:
        return StopReason.LIFT_OFF
    return StopReason.LEAN_LIMIT


def integrate_steps(batch: StepBatch, evaluator=StepEvaluator) -> list[PhaseResult]:
    """Integrate Theorem 1 (Eq. 36, :func:`reduced_model.dynamics.rolling.rolling_terms`) for
    every phase of ``batch`` with classical RK4 at the fixed step ``batch.dt``, each with its own
    locked inertia and the law's applied wrench, until its landing foot reaches the floor (the
    crossing is refined by secant steps to ~1e-9 m), the contact leaves the usable surface, the
    floor would pull (lift-off), the body leans more than ``max_lean_deg`` or ``t_max`` passes.
    A landing sole that the law moves may start on the floor and strikes only after
    ``law.min_swing_s``; one fixed in the body must start above the floor (to
    :data:`START_TOL_M`) and strikes when it crosses it. ``evaluator``: the class that evaluates
    Theorem 1 and the checks for the batch (this module's numpy one, or the compiled method's,
    :mod:`reduced_model.solvers.compiled_steps`)."""
    phases, dt, t_max = batch.phases, batch.dt, batch.t_max
    bt = evaluator(batch)
    moving = batch.law.landing_sole is not None
    min_swing = batch.law.min_swing_s if moving else 0.0
    foot = bt.foot
    N = len(phases)
    y = np.stack([np.asarray(p.y0, float) for p in phases])
    status = np.array([StopReason.DURATION.value] * N, dtype=object)
    t_stop = np.full(N, np.nan)
    y_end: list[np.ndarray | None] = [None] * N
    work = np.zeros(N)
    h0 = bt.landing_height(y, np.arange(N), 0.0)
    active = []
    for i in range(N):
        if not moving and h0[i] < -START_TOL_M:
            status[i] = f"invalid_start:landing foot {-h0[i]:.4f} m below the floor"
            t_stop[i] = 0.0
        else:
            active.append(i)
    active = np.array(active, dtype=int)
    tau = 0.0
    n_steps = int(math.ceil(t_max / dt))
    trail = np.full((n_steps + 2, N, 2), np.nan)
    n_trail = np.zeros(N, dtype=int)
    t_trail = np.full((n_steps + 2, N), np.nan)
    if len(active):
        tm, _, _, _, pw_prev = bt.checks(y[active], tau, active)
        trail[0, active] = bt.contact_xy(y[active], tm)
        t_trail[0, active] = 0.0
        n_trail[active] = 1
    h_prev = h0.copy()
    for n in range(n_steps):
        if len(active) == 0:
            break
        ya = bt.rk4(y[active], tau, dt, active, t1=tm)
        tau_new = tau + dt
        tm, fz, margin, lean, pw = bt.checks(ya, tau_new, active)
        work[active] += 0.5 * dt * (pw_prev + pw)
        hl = bt.landing_height(ya, active, tau_new)
        trail[n + 1, active] = bt.contact_xy(ya, tm)
        t_trail[n + 1, active] = tau_new
        n_trail[active] = n + 2
        if moving:  # a contact after the minimum swing time (the controller's heel-strike rule)
            struck = (hl <= 0.0) & (tau_new >= min_swing)
        else:
            struck = (hl <= 0.0) & (h_prev[active] > 0.0)
        bad = ~np.all(np.isfinite(ya), axis=1)
        stop = struck | (margin < 0) | (fz < 0) | (lean < 0) | bad
        for j in np.flatnonzero(stop):
            i = active[j]
            if struck[j] and h_prev[i] <= 0.0:
                a, yi = dt, ya[j : j + 1]  # already on the floor when the swing may end
                status[i], t_stop[i] = strike_reason(phases[i].landing), tau + a
            elif struck[j]:
                a, yi = _refine_strike(
                    bt, i, y[i : i + 1], tau, dt, h_prev[i], hl[j], ya[j : j + 1]
                )
                ya[j] = yi[0]
                status[i], t_stop[i] = strike_reason(phases[i].landing), tau + a
                R_e = quat_to_matrix(yi[0, :4])
                trail[n + 1, i] = (yi[0, 4:7] + R_e @ foot.contact_point(R_e))[:2]
                t_trail[n + 1, i] = tau + a
            else:
                status[i], t_stop[i] = _stop_reason(bad[j], margin[j], fz[j]), tau_new
            y_end[i] = ya[j].copy()
        h_prev[active] = hl
        y[active] = ya
        keep = ~stop
        pw_prev = pw[keep]
        if not np.all(keep):
            tm, _, _, _, pw_prev = bt.checks(ya[keep], tau_new, active[keep])
        active = active[keep]
        tau = tau_new
    for i in active:
        t_stop[i] = tau
        y_end[i] = y[i].copy()
    return [
        PhaseResult(
            str(status[i]),
            float(t_stop[i]),
            y_end[i] if str(status[i]).startswith(StopReason.STRIKE) else None,
            np.asarray(
                np.column_stack([phases[i].t0 + t_trail[: n_trail[i], i], trail[: n_trail[i], i]]),
                float,
            ).reshape(-1, 3),
            float(work[i]),
        )
        for i in range(N)
    ]
