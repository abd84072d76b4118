"""Compiled reduced-model core (issue 15): numba kernels of Theorem 1 behind numpy-shaped calls.

Two integrators, both on the ellipsoid foot of :class:`reduced_model.foot.EllipsoidFoot` (any
centre and orientation in the body frame), any spatial inertia (products of inertia, CoM offset)
and both spin modes:

* :func:`batched_rollout`: the fast path's fixed-step RK4 / DOP853-tableau rollouts, one rollout
  per thread task over every core (``numba.prange``), with the validity flags of
  :func:`reduced_model.fast.batched_rollout_reference` (the numpy formulation they are tested
  against);
* :func:`adaptive_rolling`: the error-controlled DOP853 with dense output and event location that
  :func:`reduced_model.rolling.simulate_rolling` gets from SciPy, for one run (usable surface,
  tip-over, lift-off, friction cone, other-foot strike, non-finite state).

The kernels (``reduced_model/_kernels``) are compiled on first use and cached on disk next to
their sources (``reduced_model/_kernels/__pycache__/numba-<source hash>``; ``NUMBA_CACHE_DIR``
moves it). ``python -m reduced_model.compiled
--warm`` compiles or loads every kernel and prints the cost. This module imports numpy and numba
only (no SciPy, no pandas).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

from . import dop853 as _tab
from .body import GRAVITY, RigidBody
from .foot import EllipsoidFoot
from .rolling import DEFAULT_MAX_LEAN_DEG  # simulate_rolling's default, one source
from .rolling_state import StopReason

__all__ = [
    "pack_model",
    "batched_rollout",
    "rollout_arrays",
    "supports_adaptive",
    "AdaptiveSolution",
    "adaptive_rolling",
    "simulate_rolling",
    "set_threads",
    "warm",
]

_RK4 = (
    np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]]),
    np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
)
_N = _tab.N_STAGES
_RK8 = (np.ascontiguousarray(_tab.A), np.ascontiguousarray(_tab.B))
METHODS = {"rk4": _RK4, "rk8": _RK8}
_SPIN_K = {"free": 3, "no_spin": 2}
#: Smallest batch spread over the cores by default: below it the thread pool's fork-join costs
#: more than it saves (measured: batch 10 took 0.5 ms on one thread, 2.3 ms on two, under load).
PARALLEL_MIN = 64


def _k(spin: str) -> int:
    try:
        return _SPIN_K[spin]
    except KeyError:
        raise ValueError(f"unknown spin mode {spin!r}; expected one of {tuple(_SPIN_K)}") from None


def _kernels():
    """The kernel modules, imported (and numba with them) on first use."""
    from ._kernels import load

    return load()


def pack_model(body: RigidBody, foot: EllipsoidFoot, g: float = GRAVITY) -> np.ndarray:
    """The kernels' parameter vector (layout in :mod:`reduced_model._kernels.rolling`)."""
    par = np.empty(54)
    par[0:36] = np.asarray(body.inertia, dtype=float).ravel()
    par[36] = body.mass
    par[37:40] = body.com
    par[40] = g
    par[41:44] = foot.center
    par[44:53] = np.asarray(foot.R_fb, dtype=float).ravel()
    par[53] = np.cos(np.radians(foot.max_tilt_deg))
    return par


def _check_ellipsoid(foot, what: str = "foot") -> None:
    if not isinstance(foot, EllipsoidFoot):
        raise ValueError(
            f"the compiled core supports EllipsoidFoot only; {what} is {type(foot).__name__}"
        )


def set_threads(n: int | None) -> int:
    """Use ``n`` threads in the batched kernels (``None``: all cores); returns the previous count."""
    import numba

    prev = numba.get_num_threads()
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS if n is None else int(n))
    return prev


# ----------------------------------------------------------------------------------------------
# Fixed-step batched rollouts
# ----------------------------------------------------------------------------------------------


def rollout_arrays(
    body: RigidBody,
    foot: EllipsoidFoot,
    y0: np.ndarray,
    *,
    spin: str = "no_spin",
    duration: float = 1.0,
    n_steps: int = 100,
    method: str = "rk8",
    g: float = GRAVITY,
    parallel: bool | None = None,
):
    """The compiled fixed-step rollout as arrays: ``(y, trail, left_surface_at, lift_off_at)``.

    ``foot.semi_axes`` may be (3,) or (N, 3) (a :class:`reduced_model.fast.BatchedEllipsoidFoot`).
    ``parallel``: spread the batch over the cores (default: from :data:`PARALLEL_MIN` rollouts).

    Raises:
        ValueError: for an unknown method or spin mode, a wrongly shaped ``y0`` or ``n_steps < 1``.
    """
    k = _k(spin)
    _check_ellipsoid(foot)
    try:
        A, b = METHODS[method]
    except KeyError:
        raise ValueError(f"unknown method {method!r}; expected one of {sorted(METHODS)}") from None
    y0 = np.ascontiguousarray(y0, dtype=float)
    if y0.ndim != 2 or y0.shape[1] != 9 + k:
        raise ValueError(f"y0 must have shape (N, {9 + k}) for spin {spin!r}, got {y0.shape}")
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    N = y0.shape[0]
    semi = np.ascontiguousarray(np.broadcast_to(np.asarray(foot.semi_axes, float), (N, 3)))
    y = np.empty_like(y0)
    trail = np.empty((n_steps + 1, N, 2))
    left = np.empty(N)
    lift = np.empty(N)
    fixed, _ = _kernels()
    kern = fixed.fixed_rollouts if (N >= PARALLEL_MIN if parallel is None else parallel) else None
    kern = kern or fixed.fixed_rollouts_serial
    args = (float(duration), int(n_steps), A, b, y, trail, left, lift)
    kern(y0, semi, pack_model(body, foot, g), k, *args)
    return y, trail, left, lift


def _n_rhs_like_numpy(left, lift, h, n_steps, s) -> int:
    """The number of batched right-hand-side calls the numpy fast path makes for these outcomes
    (each of its calls covers the whole active batch), so that both report the same ``n_rhs``."""
    step_of = lambda t: np.rint(np.nan_to_num(t, nan=-1.0) / h).astype(np.int64)  # noqa: E731
    L, S = step_of(left), step_of(lift)
    # a rollout is active at the start of steps 0 .. until-1
    until = np.where(L >= 0, L, np.where((S >= 0) & (S < n_steps), S + 1, n_steps + 1))
    m = n_steps + 2
    active = len(until) - np.cumsum(np.bincount(until, minlength=m))  # active[j]: until > j
    lifting = np.bincount(np.where(S >= 0, S, m - 1), minlength=m)
    leaving = np.bincount(np.where(L >= 1, L - 1, m - 1), minlength=m)  # left after step j
    n = 0
    for step in range(n_steps):
        if lifting[step]:
            if active[step] == lifting[step]:
                return n
            n += 1
        n += s
        if leaving[step] and active[step] - lifting[step] == leaving[step]:
            return n
    return n + 1


def batched_rollout(
    body: RigidBody,
    foot: EllipsoidFoot,
    y0: np.ndarray,
    *,
    spin: str = "no_spin",
    duration: float = 1.0,
    n_steps: int = 100,
    method: str = "rk8",
    g: float = GRAVITY,
    parallel: bool | None = None,
):
    """:func:`rollout_arrays` as a :class:`reduced_model.fast.BatchResult`."""
    from .fast import BatchResult

    y, trail, left, lift = rollout_arrays(
        body,
        foot,
        y0,
        spin=spin,
        duration=duration,
        n_steps=n_steps,
        method=method,
        g=g,
        parallel=parallel,
    )
    s = len(METHODS[method][1])
    n_rhs = _n_rhs_like_numpy(left, lift, duration / n_steps, n_steps, s)
    return BatchResult(
        t=np.linspace(0.0, duration, n_steps + 1),
        y=y,
        trail=trail,
        left_surface_at=left,
        lift_off_at=lift,
        n_rhs=n_rhs,
    )


# ----------------------------------------------------------------------------------------------
# Adaptive DOP853 with events (one run)
# ----------------------------------------------------------------------------------------------

_TAB = tuple(
    np.ascontiguousarray(a, dtype=float)
    for a in (_tab.A_EXTENDED, _tab.C_EXTENDED, _tab.B, _tab.E3, _tab.E5, _tab.D)
)


def supports_adaptive(
    body: RigidBody, stance: str, strike_feet, applied_wrench=None, stop_on_strike: bool = True
) -> str | None:
    """``None`` if :func:`adaptive_rolling` can run this case, else the reason it cannot (then
    :func:`reduced_model.rolling.simulate_rolling` uses SciPy's DOP853)."""
    if applied_wrench is not None:
        return "an applied wrench is a Python callback"
    if strike_feet and not stop_on_strike:
        return "non-terminal strike events"
    for name in (stance, *strike_feet):
        f = body.foot(name)
        if not isinstance(f, EllipsoidFoot) or np.ndim(f.semi_axes) != 1:
            return f"foot {name!r} is a {type(f).__name__}, not a single EllipsoidFoot"
    return None


@dataclass
class AdaptiveSolution:
    """A finished adaptive run, shaped like what ``simulate_rolling`` reads from ``solve_ivp``.

    ``t``: SciPy's ``sol.t`` (start, accepted steps, the event time last at an event); calling the
    object evaluates the dense output at times ``ts`` (``(len(ts), n)``, SciPy's segment choice).
    ``stop_reason`` is ``"duration"``, an event's name (as in ``simulate_rolling``),
    ``"non_finite_state"`` or ``"solver_failure"``; ``y_stop`` the state at ``stop_time``."""

    t: np.ndarray
    stop_reason: str
    stop_time: float
    y_stop: np.ndarray
    message: str
    n_rhs: int
    event_index: int | None
    _segments: tuple

    def __call__(self, ts) -> np.ndarray:
        ts = np.ascontiguousarray(np.atleast_1d(ts), dtype=float)
        out = np.empty((len(ts), len(self.y_stop)))
        if len(self._segments[1]) == 0:
            out[:] = self.y_stop
            return out
        _, adaptive = _kernels()
        adaptive.dense_eval(ts, self.t, *self._segments[1:], out)
        return out


def adaptive_rolling(
    body: RigidBody,
    stance: str,
    y0: np.ndarray,
    *,
    spin: str = "free",
    duration: float = 1.0,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    g: float = GRAVITY,
    strike_feet: tuple[str, ...] | None = None,
    max_lean_deg: float = DEFAULT_MAX_LEAN_DEG,
    friction: float | None = None,
    t0: float = 0.0,
    max_step: float = np.inf,
    strike_tol: float = 1e-9,
) -> AdaptiveSolution:
    """Integrate Theorem 1 from ``y0`` with the compiled adaptive DOP853 and terminal events.

    The events and their names are those of :func:`reduced_model.rolling.simulate_rolling`
    (``left_usable_surface``, ``tip_over``, ``lift_off``, ``friction_cone_exceeded`` if
    ``friction``, ``foot_strike:<foot>`` for every foot in ``strike_feet``, default every other
    foot); the stop messages are the same too.

    Raises:
        ValueError: if the case is not supported (see :func:`supports_adaptive`), for a wrongly
            shaped ``y0``, or if ``y0`` already violates a stop condition.
        RuntimeError: if the state is non-finite before the first accepted step.
    """
    k = _k(spin)
    y0 = np.ascontiguousarray(y0, dtype=float)
    if y0.shape != (9 + k,):
        raise ValueError(f"state must have length {9 + k} for spin mode {spin!r}, got {y0.shape}")
    if strike_feet is None:
        strike_feet = tuple(n for n in body.feet if n != stance)
    why = supports_adaptive(body, stance, strike_feet)
    if why is not None:
        raise ValueError(f"the compiled adaptive integrator cannot run this case: {why}")
    foot = body.foot(stance)
    names = [StopReason.LEFT_SURFACE, StopReason.LEAN_LIMIT, StopReason.LIFT_OFF]
    names += ["friction_cone_exceeded"] if friction is not None else []
    names += [f"foot_strike:{n}" for n in strike_feet]
    others = np.zeros((len(strike_feet), 15))
    for row, n in zip(others, strike_feet, strict=True):
        f = body.foot(n)
        row[0:3], row[3:6], row[6:15] = f.semi_axes, f.center, np.asarray(f.R_fb).ravel()
    _, adaptive = _kernels()
    out = adaptive.adaptive_run(
        y0,
        float(t0),
        float(t0 + duration),
        np.ascontiguousarray(foot.semi_axes, dtype=float),
        pack_model(body, foot, g),
        k,
        others,
        float(np.cos(np.radians(max_lean_deg))),
        float(friction or 0.0),
        friction is not None,
        float(strike_tol),
        float(rtol),
        float(atol),
        float(max_step),
        *_TAB,
        256,
    )
    status, event, t_stop, y_stop, t_bad, n_rhs, breaks = out[:7]
    segments = (breaks, *out[7:])
    idx = None
    if status == 4:
        raise ValueError(
            f"initial state already violates the condition '{names[event]}' (value {t_bad:.3g})"
        )
    if status == 5:
        raise RuntimeError(
            f"rolling state became non-finite at t = {t_bad} s, before the first accepted step"
        )
    if status == 0:
        reason, message = "duration", "reached the requested duration"
    elif status == 1:
        idx = int(event)
        reason = names[idx]
        message = f"event '{reason}' at t = {t_stop:.6f} s"
    elif status == 2:
        reason = "non_finite_state"
        message = (
            f"the state became non-finite at t = {t_bad:.6f} s; trajectory kept up to the "
            f"last accepted step, t = {t_stop:.6f} s"
        )
    else:
        reason, message = (
            "solver_failure",
            "Required step size is less than spacing between numbers.",
        )
    return AdaptiveSolution(
        breaks, reason, float(t_stop), y_stop, message, int(n_rhs), idx, segments
    )


def simulate_rolling(
    body: RigidBody,
    stance: str,
    y0: np.ndarray,
    *,
    spin: str = "free",
    duration: float = 1.0,
    sample_dt: float | None = 0.01,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    g: float = GRAVITY,
    strike_feet: tuple[str, ...] | None = None,
    stop_on_strike: bool = True,
    max_lean_deg: float = DEFAULT_MAX_LEAN_DEG,
    friction: float | None = None,
    t0: float = 0.0,
    max_step: float = np.inf,
    strike_tol: float = 1e-9,
):
    """:func:`reduced_model.rolling.simulate_rolling` (same arguments but ``applied_wrench``, same
    :class:`~reduced_model.rolling_state.RollingResult`) on :func:`adaptive_rolling`: samples every
    ``sample_dt`` from the dense output (the solver's steps if ``None``), the event state last.

    Raises:
        ValueError: for invalid inputs, an unsupported case or an initial state that already
            violates a stop condition.
        RuntimeError: if the state is non-finite before the first accepted step.
    """
    from .rolling import contact_wrench, rolling_terms
    from .rolling_state import RollingResult, StopReason, state_table

    k = _k(spin)
    if not np.isfinite(duration) or duration <= 0:
        raise ValueError(f"duration must be a positive number of seconds, got {duration}")
    if sample_dt is not None and not sample_dt > 0:
        raise ValueError(f"sample_dt must be positive, got {sample_dt}")
    if friction is not None and not friction > 0:
        raise ValueError(f"friction coefficient must be positive, got {friction}")
    if strike_feet is None:
        strike_feet = tuple(n for n in body.feet if n != stance)
    why = supports_adaptive(body, stance, strike_feet, None, stop_on_strike)
    if why is not None:
        raise ValueError(f"the compiled adaptive integrator cannot run this case: {why}")
    sol = adaptive_rolling(
        body, stance, y0, spin=spin, duration=duration, rtol=rtol, atol=atol, g=g,
        strike_feet=strike_feet, max_lean_deg=max_lean_deg, friction=friction, t0=t0,
        max_step=max_step, strike_tol=strike_tol,
    )  # fmt: skip
    if sample_dt is None:
        ts = sol.t
    else:
        n = int(np.floor((sol.stop_time - t0) / sample_dt + 1e-9))
        ts = t0 + sample_dt * np.arange(n + 1)
        if ts[-1] < sol.stop_time - 1e-12:
            ts = np.append(ts, sol.stop_time)
    Y = sol(ts) if len(ts) > 1 else np.asarray(y0, dtype=float)[None, :]
    if sol.event_index is not None:
        Y[-1] = sol.y_stop
    I = body.inertia
    terms = rolling_terms(Y, I, body.mass, body.com, body.foot(stance), k, g=g)
    W_c = contact_wrench(terms, I)
    table = state_table(body, ts, Y, R=terms.R, r_1=terms.r_1, T=terms.T, W_c=W_c, g=g)
    reason = sol.stop_reason
    reason = StopReason(reason) if reason in StopReason._value2member_map_ else reason
    return RollingResult(
        t=ts,
        y=Y,
        spin=spin,
        stance=stance,
        stop_reason=reason,
        stop_time=sol.stop_time,
        message=sol.message,
        body=body,
        g=g,
        table=table,
        n_rhs=sol.n_rhs,
    )


# ----------------------------------------------------------------------------------------------
# Warm-up
# ----------------------------------------------------------------------------------------------


def _demo_case(spin: str = "no_spin"):
    J = np.array([[1.6, 0.02, -0.05], [0.02, 1.45, 0.03], [-0.05, 0.03, 0.35]])
    foot = EllipsoidFoot([0.15, 0.12, 0.025], [0.0, 0.0, 0.025], name="r")
    body = RigidBody(22.0, [0.01, 0.05, 0.45], J, {"r": foot})
    R = np.array([[1.0, 0, 0], [0, np.cos(0.2), -np.sin(0.2)], [0, np.sin(0.2), np.cos(0.2)]])
    r1 = foot.contact_point(R)
    q = np.array([np.cos(0.1), np.sin(0.1), 0.0, 0.0])
    w = [0.3, 1.0, 0.0][: _k(spin)]
    return body, foot, np.concatenate([q, -R @ r1, [0.0, 0.0], w])


def warm() -> dict:
    """Compile (first run) or load from the on-disk cache (later runs) every kernel; timings in s."""
    t0 = time.perf_counter()
    import numba  # noqa: F401

    t1 = time.perf_counter()
    _kernels()
    t2 = time.perf_counter()
    body, foot, y = _demo_case()
    rollout_arrays(body, foot, np.stack([y, y]), n_steps=2, parallel=True)
    rollout_arrays(body, foot, y[None], n_steps=2, parallel=False)
    t3 = time.perf_counter()
    sol = adaptive_rolling(body, "r", y, spin="no_spin", duration=0.05)
    sol(np.array([0.0, 0.01]))
    t4 = time.perf_counter()
    return {
        "import_numba_s": t1 - t0,
        "import_kernels_s": t2 - t1,
        "fixed_step_kernels_s": t3 - t2,
        "adaptive_kernels_s": t4 - t3,
        "total_s": t4 - t0,
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        prog="python -m reduced_model.compiled", description="The compiled reduced-model core."
    )
    ap.add_argument("--warm", action="store_true", help="compile or load every cached kernel")
    args = ap.parse_args(argv)
    if args.warm:
        for key, v in warm().items():
            print(f"{key:>22}: {v:.3f}")


if __name__ == "__main__":
    main()
