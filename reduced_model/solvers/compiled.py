"""Method ``"compiled"``: numba kernels of Theorem 1 (``solvers/_kernels``) behind the solvers'
problems, on the ellipsoid foot of :class:`reduced_model.foot.EllipsoidFoot` (any centre and
orientation in the body frame), any spatial inertia (products of inertia, CoM offset) and both
spin modes:

* fixed step (:meth:`Compiled.rollout`): the batched RK4 / DOP853-tableau rollouts, vectorised
  across rollouts (blocks of :data:`~reduced_model.solvers._kernels.rolling.LANES`), split over
  Python threads from :data:`PARALLEL_MIN` rollouts where cores are idle (:func:`idle_cores`;
  the kernel releases the GIL), with the validity flags of the ``"numpy"`` method
  (:mod:`reduced_model.solvers.numpy_fixed`, the formulation they are tested against);
* walking steps (:meth:`Compiled.steps`): the fixed-step RK4 of the ``"numpy"`` method's steps
  (:mod:`reduced_model.solvers.numpy_steps`) with Theorem 1 and an applied wrench compiled, the
  law's callbacks in Python (:mod:`reduced_model.solvers.compiled_steps`);
* adaptive (:meth:`Compiled.simulate`): the error-controlled DOP853 with dense output and event
  location that the ``"scipy"`` method gets from SciPy (the same steps, events, stop reasons and
  messages, ~100x faster), on a level floor, without an applied wrench, with terminal strikes;
  :func:`adaptive_rolling` is the same run without samples or table, for benchmarks.

Each kernel is compiled on its first call and cached on disk under a key of the kernels' content,
versions and CPU (:mod:`reduced_model.solvers.kernel_cache`: ``~/.cache/bipedal-testbed`` by
default, ``TESTBED_KERNEL_CACHE`` moves it or turns it off). ``python -m reduced_model.solvers
--warm`` compiles or loads every kernel and prints the cost (:func:`warm`). This module imports
numpy only; numba with the first kernel (no SciPy; pandas where a table is built).

One cohesive module (~580 lines): the compiled method's front. The fixed-step rollouts and the
adaptive solution share the packing of the model into the kernels' arrays, the kernel cache, the
thread pool and its split; the kernels themselves are in ``solvers/_kernels``.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np

from ..body import GRAVITY, RigidBody
from ..budgets import rhs_budget_exceeded
from ..dynamics.events import DEFAULT_MAX_LEAN_DEG, event_names
from ..dynamics.result import BatchResult, PhaseResult, RollingResult, rolling_table
from ..dynamics.stop import StopReason, stop_message
from ..foot import EllipsoidFoot
from ..slope import is_level
from . import tableaus
from .base import AdaptiveRun, FixedStepBatch, Method, StepBatch, sample_times
from .kernel_params import pack_model

__all__ = [
    "PARALLEL_MIN",
    "Compiled",
    "pack_model",
    "set_threads",
    "idle_cores",
    "run_fixed",
    "kernel_call",
    "prepare",
    "cached_parts",
    "demo_case",
    "AdaptiveSolution",
    "adaptive_rolling",
    "warm",
]

#: Smallest batch split over threads by default: below it a second thread costs more than it
#: saves even on an idle machine (docs/performance.md: the crossover measured idle and under
#: load). Above it, a batch uses as many threads as there are idle cores (:func:`idle_cores`).
PARALLEL_MIN = 64
#: The adaptive kernel's tableau (flat): extended stages, nodes, weights, error estimators, dense
#: output.
_TAB = tuple(
    np.ascontiguousarray(a, dtype=float).ravel()
    for a in (
        tableaus.A_EXTENDED, tableaus.C_EXTENDED, tableaus.B, tableaus.E3, tableaus.E5, tableaus.D
    )
)  # fmt: skip
#: The fixed-step schemes' tableaus as the kernel takes them (``A`` flat).
_FLAT_SCHEMES = {
    name: (np.ascontiguousarray(A, dtype=float).ravel(), np.ascontiguousarray(b, dtype=float))
    for name, (A, b) in tableaus.SCHEMES.items()
}
#: ``max_rhs`` of a run without a budget: never reached.
_NO_BUDGET = 2**62


#: The kernel parts (:func:`warm`, :func:`prepare`) and their entry kernels (module, function).
PARTS = {
    "fixed": (("fixed", "rollouts"),),
    "adaptive": (("adaptive", "adaptive_run"), ("adaptive", "dense_eval")),
    "steps": (("steps", "phase_terms"), ("steps", "quat_matrices")),
}
#: Background compilations by part (:func:`prepare`) and the kernel modules loaded.
_background: dict = {}
_modules: dict = {}


def _fixed():
    """The fixed-step kernel module, imported (and numba with it) on first use."""
    m = _modules.get("fixed")
    if m is None:
        from ._kernels import load_fixed

        _await("fixed")
        m = _modules["fixed"] = load_fixed()
    return m


def _adaptive():
    """The adaptive kernel module, imported (and numba with it) on first use."""
    m = _modules.get("adaptive")
    if m is None:
        from ._kernels import load_adaptive

        _await("adaptive")
        m = _modules["adaptive"] = load_adaptive()
    return m


def _check_parts(parts) -> tuple[str, ...]:
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        raise ValueError(f"unknown kernel parts {unknown}; expected some of {list(PARTS)}")
    return tuple(parts)


def cached_parts(parts=tuple(PARTS)) -> tuple[str, ...] | None:
    """Which of ``parts`` the on-disk cache holds (every entry kernel has an index there), or
    ``None`` without a writable disk cache."""
    from .kernel_cache import project_kernels

    state = project_kernels()[1]
    if state.path is None or not state.writable:
        return None
    have = {p.name.split("-", 1)[0] for p in state.path.glob("*.nbi")}
    return tuple(
        part for part in _check_parts(parts) if all(f"{m}.{f}" in have for m, f in PARTS[part])
    )


def prepare(parts=tuple(PARTS)) -> tuple[str, ...]:
    """Compile the kernel ``parts`` a command is about to use in parallel: every part the cache
    does not hold yet but the first is compiled into the cache by a background process (one per
    idle core: the cores the 1-minute load average leaves, this process's own aside), while
    this process compiles the first on its first call; a part's first call waits for its
    background process, then loads it from the cache. On a busy machine a second compiler only
    competes for the same core (measured: slower than one after the other), so nothing happens
    then, nor when every part is cached or there is no writable disk cache. Returns the parts
    compiled in the background."""
    import subprocess
    import sys

    have = cached_parts(parts)
    if have is None:
        return ()
    missing = [p for p in _check_parts(parts) if p not in have and p not in _background]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
    spare = max(0, int((os.cpu_count() or 1) - 0.5 - load))  # cores beyond this process's own
    started = tuple(missing[1 : 1 + spare])
    if started:
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
    for part in started:
        cmd = [sys.executable, "-m", "reduced_model.solvers", "--warm", "--parts", part]
        _background[part] = subprocess.Popen(
            cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
    return started


def _await(part: str, timeout: float = 600.0) -> None:
    """Wait for the background compilation of ``part`` (:func:`prepare`), if there is one."""
    proc = _background.pop(part, None)
    if proc is not None:
        import subprocess

        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()  # then this process compiles the part itself


_threads = {"n": os.cpu_count() or 1, "pool": None, "workers": 0}


def set_threads(n: int | None) -> int:
    """Use up to ``n`` threads in the batched rollouts (``None``: one per core); returns the
    previous count.

    Raises:
        ValueError: for ``n < 1``.
    """
    n = (os.cpu_count() or 1) if n is None else int(n)
    if n < 1:
        raise ValueError(f"thread count must be >= 1, got {n}")
    prev = _threads["n"]
    _threads["n"] = n
    return prev


def idle_cores() -> int:
    """Cores the 1-minute load average leaves idle, counting this process's own (at most the
    core count, at least 1). On a machine that others keep busy a second thread only takes a
    larger share of the same cores (measured: no speedup at any batch size up to the full
    sweep), so the default uses one thread there."""
    n = os.cpu_count() or 1
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
    return max(1, min(n, int(n + 1.5 - load)))


def _pool(n: int):
    """A persistent pool of ``n - 1`` worker threads (the calling thread is the n-th)."""
    pool = _threads["pool"]
    if pool is None or _threads["workers"] < n - 1:
        from concurrent.futures import ThreadPoolExecutor

        if pool is not None:
            pool.shutdown(wait=False)
        pool = _threads["pool"] = ThreadPoolExecutor(n - 1, thread_name_prefix="rollouts")
        _threads["workers"] = n - 1
    return pool


def _split(N: int, n_threads: int, block: int) -> list[tuple[int, int]]:
    """Rows ``[lo, hi)`` of ``n_threads`` (at most) chunks of whole ``block`` s of rows (the
    vector width: a rollout's result does not depend on its chunk), in order."""
    blocks = -(-N // block)
    n = max(1, min(n_threads, blocks))
    per, extra = divmod(blocks, n)
    out, lo = [], 0
    for i in range(n):
        hi = min(N, lo + (per + (i < extra)) * block)
        out.append((lo, hi))
        lo = hi
    return out


def _n_rhs_from_counts(counts: np.ndarray, N: int, n_steps: int, s: int) -> int:
    """The number of batched right-hand-side calls the ``"numpy"`` method makes for these
    outcomes (each of its calls covers the whole active batch), so that both report the same
    ``n_rhs``. ``counts``: the kernel's per-step histograms (:func:`.fixed.rollouts`)."""
    until, lifting, leaving = counts.tolist()
    n, active = 0, N
    for step in range(n_steps):
        active -= until[step]  # rollouts still active at the start of this step
        if lifting[step]:
            if active == lifting[step]:
                return n
            n += 1
        n += s
        if leaving[step] and active - lifting[step] == leaving[step]:
            return n
    return n + 1


@dataclass
class AdaptiveSolution:
    """A finished adaptive run, shaped like what the ``"scipy"`` method reads from ``solve_ivp``.

    ``t``: SciPy's ``sol.t`` (start, accepted steps, the event time last at an event); calling the
    object evaluates the dense output at times ``ts`` (``(len(ts), n)``, SciPy's segment choice).
    ``stop_reason`` is a :class:`~reduced_model.dynamics.stop.StopReason` or a strike's reason;
    ``y_stop`` the state at ``stop_time``."""

    t: np.ndarray
    stop_reason: str
    stop_time: float
    y_stop: np.ndarray
    message: str
    n_rhs: int
    event_index: int | None
    segments: tuple

    def __call__(self, ts) -> np.ndarray:
        ts = np.ascontiguousarray(np.atleast_1d(ts), dtype=float)
        out = np.empty((len(ts), len(self.y_stop)))
        if len(self.segments[1]) == 0:
            out[:] = self.y_stop
            return out
        _adaptive().dense_eval(ts, self.t, *self.segments[1:], out.ravel())
        return out


class Compiled(Method):
    """The numba kernels. ``parallel``: split a batch of rollouts over :func:`set_threads`'
    threads (``None``, the default: from :data:`PARALLEL_MIN` rollouts; ``True``: always;
    ``False``: on the calling thread only). ``rhs_budget``: stop an adaptive run with
    :class:`~reduced_model.budgets.RunBudgetExceeded` after that many evaluations of Theorem 1
    (default: no budget)."""

    name = "compiled"
    operations = ("simulate", "rollout", "steps")

    def __init__(self, *, parallel: bool | None = None, rhs_budget: int | None = None):
        self.parallel = parallel
        self.rhs_budget = rhs_budget

    def why_not_simulate(self, run: AdaptiveRun) -> str | None:
        """The kernel assumes a level floor, feet that are single ellipsoids with a bounded usable
        surface, no applied wrench (a Python callback) and terminal strikes."""
        body, feet = run.body, (run.stance, *run.strike_feet)
        if not is_level(run.g):
            return "an inclined floor (gravity vector) is not in the compiled kernel"
        for name in feet:
            if getattr(body.foot(name), "whole_surface", False):
                return f"foot {name!r} is usable over its whole surface"
        if run.applied_wrench is not None:
            return "an applied wrench is a Python callback"
        if run.strike_feet and not run.stop_on_strike:
            return "non-terminal strike events"
        for name in feet:
            f = body.foot(name)
            if not isinstance(f, EllipsoidFoot) or np.ndim(f.semi_axes) != 1:
                return f"foot {name!r} is a {type(f).__name__}, not a single EllipsoidFoot"
        return None

    def why_not_rollout(self, batch: FixedStepBatch) -> str | None:
        if not isinstance(batch.foot, EllipsoidFoot):
            return f"it needs an EllipsoidFoot, got {type(batch.foot).__name__}"
        return None

    def why_not_steps(self, batch: StepBatch) -> str | None:
        """The kernel needs an ellipsoid stance sole with a bounded usable surface and gravity
        along the floor's normal."""
        from .compiled_steps import why_not

        return why_not(batch)

    def steps(self, batch: StepBatch) -> list[PhaseResult]:
        """The walking steps of :mod:`reduced_model.solvers.numpy_steps` with Theorem 1 compiled
        (:mod:`reduced_model.solvers.compiled_steps`)."""
        from .compiled_steps import integrate_compiled_steps

        return integrate_compiled_steps(batch)

    # -- adaptive DOP853 with events (one run) ---------------------------------------------------

    def solve(self, run: AdaptiveRun) -> AdaptiveSolution:
        """The kernel's run of ``run`` (no samples, no table).

        Raises:
            ValueError: if ``y0`` already violates a stop condition.
            RuntimeError: if the state is non-finite before the first accepted step.
            RunBudgetExceeded: after ``rhs_budget`` evaluations.
        """
        body, stance = run.body, run.stance
        foot = body.foot(stance)
        names = event_names(run.friction, run.strike_feet)
        others = np.zeros((len(run.strike_feet), 15))
        for row, n in zip(others, run.strike_feet, strict=True):
            f = body.foot(n)
            row[0:3], row[3:6], row[6:15] = f.semi_axes, f.center, np.asarray(f.R_fb).ravel()
        out = _adaptive().adaptive_run(
            np.ascontiguousarray(run.y0, dtype=float),
            float(run.t0),
            float(run.t_end),
            np.ascontiguousarray(foot.semi_axes, dtype=float),
            pack_model(body, foot, run.g),
            run.k == 3,
            others.ravel(),
            float(np.cos(np.radians(run.max_lean_deg))),
            float(run.friction or 0.0),
            run.friction is not None,
            float(run.strike_tol),
            float(run.rtol),
            float(run.atol),
            float(run.max_step),
            _NO_BUDGET if self.rhs_budget is None else int(self.rhs_budget),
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
        if status == 6:
            raise rhs_budget_exceeded(self.rhs_budget, t_stop, run.duration)
        if status == 0:
            reason = StopReason.DURATION
        elif status == 1:
            idx = int(event)
            reason = names[idx]
        elif status == 2:
            reason = StopReason.NON_FINITE
        else:
            reason = StopReason.SOLVER
        message = stop_message(reason, t_stop, t_bad=t_bad)
        return AdaptiveSolution(
            breaks, reason, float(t_stop), y_stop, message, int(n_rhs), idx, segments
        )

    def simulate(self, run: AdaptiveRun) -> RollingResult:
        """:meth:`solve`, sampled every ``sample_dt`` from the dense output (the solver's steps if
        ``None``), the event state last; see :func:`reduced_model.solvers.simulate`."""
        sol = self.solve(run)
        ts = sample_times(run.t0, sol.stop_time, run.sample_dt, sol.t)
        Y = sol(ts) if len(ts) > 1 else run.y0[None, :]
        if sol.event_index is not None:
            Y[-1] = sol.y_stop
        return RollingResult(
            t=ts,
            y=Y,
            spin=run.spin,
            stance=run.stance,
            stop_reason=sol.stop_reason,
            stop_time=sol.stop_time,
            message=sol.message,
            body=run.body,
            g=run.g,
            table=rolling_table(run.body, run.stance, run.k, ts, Y, run.g),
            n_rhs=sol.n_rhs,
        )

    # -- fixed-step batched rollouts -------------------------------------------------------------

    def threads_for(self, n_rollouts: int) -> int:
        """How many threads :meth:`rollout` uses for a batch of ``n_rollouts``: one below
        :data:`PARALLEL_MIN` or with ``parallel=False``, :func:`set_threads`' count with
        ``parallel=True``, else that count limited to the idle cores (:func:`idle_cores`)."""
        if self.parallel is False or (self.parallel is None and n_rollouts < PARALLEL_MIN):
            return 1
        if self.parallel is None:
            return min(_threads["n"], idle_cores())
        return _threads["n"]

    def rollout(self, batch: FixedStepBatch) -> BatchResult:
        """Integrate ``batch``; see :func:`reduced_model.solvers.rollout`."""
        return run_fixed(batch, self.threads_for(batch.y0.shape[0]))[0]


def _fixed_args(batch: FixedStepBatch, n_chunks: int):
    """The fixed-step kernel's inputs and preallocated outputs for ``batch``."""
    y0 = batch.y0  # a C-contiguous float copy (FixedStepBatch)
    N, n_steps = y0.shape[0], batch.n_steps
    semi = np.asarray(batch.foot.semi_axes, dtype=float)
    if semi.ndim == 1:
        semi = np.repeat(semi[None], N, axis=0)
    elif not (semi.flags.c_contiguous and semi.flags.writeable):
        semi = np.array(semi)  # a read-only array would be another kernel specialisation
    A, b = _FLAT_SCHEMES[batch.scheme]
    par = pack_model(batch.body, batch.foot, batch.g)
    args = (y0.ravel(), semi.ravel(), par, batch.k == 3, float(batch.duration), int(n_steps), A, b)
    y, trail = np.empty_like(y0), np.empty((n_steps + 1, N, 2))
    outs = (y, trail, np.empty(N), np.empty(N))
    counts = np.zeros((n_chunks, 3 * (n_steps + 2) + 1), dtype=np.int64)
    return args, outs, counts


def run_fixed(batch: FixedStepBatch, threads: int = 1) -> tuple[BatchResult, int]:
    """:meth:`Compiled.rollout` of ``batch`` on ``threads`` threads (at most; chunks of whole
    vectors), and the number of evaluations of Theorem 1 the kernel made, lane by lane (padding
    and frozen lanes included: the work done, for the benchmark's flop rate)."""
    fixed = _fixed()
    N, n_steps = batch.y0.shape[0], batch.n_steps
    chunks = _split(N, threads, fixed.VECTOR)
    args, outs, counts = _fixed_args(batch, len(chunks))
    y, trail, left, lift = outs
    flat = (y.ravel(), trail.ravel(), left, lift)
    run = fixed.rollouts
    futures = [
        _pool(len(chunks)).submit(run, *args, lo, hi, *flat, counts[i])
        for i, (lo, hi) in enumerate(chunks[1:], 1)
    ]
    lo, hi = chunks[0]
    run(*args, lo, hi, *flat, counts[0])
    for f in futures:
        f.result()
    total = counts[0] if len(chunks) == 1 else counts.sum(axis=0)
    t = np.arange(n_steps + 1) * (batch.duration / n_steps)  # = np.linspace, bit for bit
    t[-1] = batch.duration
    result = BatchResult(
        t=t,
        y=y,
        trail=trail,
        left_surface_at=left,
        lift_off_at=lift,
        n_rhs=_n_rhs_from_counts(total[:-1].reshape(3, n_steps + 2), N, n_steps, len(args[7])),
    )
    return result, int(total[-1])


def kernel_call(batch: FixedStepBatch):
    """A zero-argument call of the fixed-step kernel alone on ``batch``'s prepared inputs (one
    thread, outputs preallocated): the kernel's share of :func:`run_fixed`, for the benchmark's
    fixed cost of a call."""
    args, outs, counts = _fixed_args(batch, 1)
    y, trail, left, lift = outs
    flat = (y.ravel(), trail.ravel(), left, lift)
    run, N = _fixed().rollouts, batch.y0.shape[0]
    return lambda: run(*args, 0, N, *flat, counts[0])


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
    """The compiled adaptive DOP853 with terminal events from ``y0``, without samples or table:
    :meth:`Compiled.solve` (the events, their names and the stop messages of every adaptive run;
    ``strike_feet`` defaults to every other foot).

    Raises:
        ValueError: for invalid inputs, a case the kernel does not support
            (:meth:`Compiled.why_not_simulate`), or if ``y0`` already violates a stop condition.
        RuntimeError: if the state is non-finite before the first accepted step.
    """
    run = AdaptiveRun(
        body=body, stance=stance, y0=y0, spin=spin, duration=duration, sample_dt=None, rtol=rtol,
        atol=atol, g=g, strike_feet=strike_feet, max_lean_deg=max_lean_deg, friction=friction,
        t0=t0, max_step=max_step, strike_tol=strike_tol,
    )  # fmt: skip
    method = Compiled()
    why = method.why_not_simulate(run)
    if why is not None:
        raise ValueError(f"the compiled adaptive integrator cannot run this case: {why}")
    return method.solve(run)


# ----------------------------------------------------------------------------------------------
# Warm-up
# ----------------------------------------------------------------------------------------------


def demo_case(spin: str = "no_spin"):
    """A small body on an ellipsoid foot and a rolling state (warm-up and tests): ``(body, foot,
    y0)``."""
    J = np.array([[1.6, 0.02, -0.05], [0.02, 1.45, 0.03], [-0.05, 0.03, 0.35]])
    foot = EllipsoidFoot([0.15, 0.12, 0.025], [0.0, 0.0, 0.025], name="r")
    body = RigidBody(22.0, [0.01, 0.05, 0.45], J, {"r": foot})
    R = np.array([[1.0, 0, 0], [0, np.cos(0.2), -np.sin(0.2)], [0, np.sin(0.2), np.cos(0.2)]])
    r1 = foot.contact_point(R)
    q = np.array([np.cos(0.1), np.sin(0.1), 0.0, 0.0])
    w = [0.3, 1.0, 0.0][: 3 if spin == "free" else 2]
    return body, foot, np.concatenate([q, -R @ r1, [0.0, 0.0], w])


def warm(parts=tuple(PARTS), *, parallel: bool = True) -> dict:
    """Compile (first run) or load from the on-disk cache (later runs) the kernels of ``parts``
    (``"fixed"``: the batched rollouts; ``"adaptive"``: the adaptive DOP853 and its dense output;
    ``"steps"``: the walking steps' Theorem 1 with an applied wrench);
    with ``parallel``, missing parts are compiled in parallel (:func:`prepare`). Timings in s.

    Raises:
        ValueError: for an unknown part.
    """
    _check_parts(parts)
    t0 = time.perf_counter()
    import numba  # noqa: F401

    t1 = time.perf_counter()
    out = {"import_numba_s": t1 - t0}
    if parallel:
        prepare(parts)
    body, foot, y = demo_case()
    if "fixed" in parts:
        t = time.perf_counter()
        batch = FixedStepBatch(body=body, foot=foot, y0=np.stack([y, y]), n_steps=2)
        Compiled(parallel=False).rollout(batch)
        out["fixed_step_kernels_s"] = time.perf_counter() - t
    if "adaptive" in parts:
        t = time.perf_counter()
        sol = adaptive_rolling(body, "r", y, spin="no_spin", duration=0.05)
        sol(np.array([0.0, 0.01]))
        out["adaptive_kernels_s"] = time.perf_counter() - t
    if "steps" in parts:
        from ._kernels import load_steps

        t = time.perf_counter()
        K = load_steps()
        Y = np.zeros((1, 12))
        Y[0, : len(y)] = y
        K.quat_matrices(Y, np.empty((1, 3, 3)))
        K.phase_terms(Y, pack_model(body, foot)[None], np.asarray(foot.semi_axes, dtype=float),
                      False, np.zeros((1, 6)), np.empty((1, K.ROWS)))  # fmt: skip
        out["steps_kernels_s"] = time.perf_counter() - t
    out["total_s"] = time.perf_counter() - t0
    return out
