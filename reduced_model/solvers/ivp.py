"""The front door of the integrators: :func:`simulate` (one adaptive run with events),
:func:`rollout` (a batch of fixed-step rollouts) and :func:`simulate_steps` (a batch of walking
steps, each until its landing foot strikes), all taking ``method=`` from :data:`METHODS`.

``method`` is a name of :data:`METHODS` (``"scipy"``, ``"numpy"``, ``"compiled"``), ``"auto"``
(the compiled method where it supports the case, else the reference: ``"scipy"`` for
:func:`simulate`, ``"numpy"`` for :func:`rollout` and :func:`simulate_steps`), or a
:class:`~reduced_model.solvers.base.Method` object (e.g. ``Compiled(parallel=False)``). A method
that cannot run a case says why (:func:`resolve`). The fixed-step scheme of :func:`rollout` is its
own argument, ``scheme``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..body import GRAVITY, RigidBody
from ..dynamics.events import DEFAULT_MAX_LEAN_DEG
from ..dynamics.result import BatchResult, PhaseResult, RollingResult
from ..dynamics.state import SpinMode
from ..foot import EllipsoidFoot
from .base import AdaptiveRun, FixedStepBatch, Method, PhaseLaw, StancePhase, StepBatch
from .compiled import Compiled
from .numpy_fixed import NumpyFixedStep
from .scipy_dop853 import ScipyDOP853

__all__ = [
    "METHODS",
    "REFERENCE",
    "method_names",
    "resolve",
    "simulate",
    "rollout",
    "simulate_steps",
]

#: The integration methods by name.
METHODS: dict[str, Method] = {m.name: m for m in (ScipyDOP853(), NumpyFixedStep(), Compiled())}
#: What ``"auto"`` runs for each operation where the compiled method does not support the case.
REFERENCE = {"simulate": "scipy", "rollout": "numpy", "steps": "numpy"}
#: The operation each problem is for.
_OPERATION = {AdaptiveRun: "simulate", FixedStepBatch: "rollout", StepBatch: "steps"}


def method_names(operation: str | None = None) -> tuple[str, ...]:
    """What ``method=`` accepts as a name (for ``operation``: the methods that have it)."""
    names = [n for n, m in METHODS.items() if operation is None or operation in m.operations]
    return ("auto", *names)


def resolve(method: str | Method, problem: AdaptiveRun | FixedStepBatch | StepBatch) -> Method:
    """The method that runs ``problem``: ``method`` itself if it can, the compiled one or the
    reference for ``"auto"``.

    Raises:
        ValueError: for a name not in :func:`method_names` (listing them), or a method that cannot
            run this case (with its reason).
    """
    operation = _OPERATION[type(problem)]

    def why_not(m: Method) -> str | None:
        return getattr(m, f"why_not_{operation}")(problem)

    if method == "auto":
        compiled = METHODS["compiled"]
        if why_not(compiled) is None:
            return compiled
        return METHODS[REFERENCE[operation]]
    if isinstance(method, Method):
        m = method
    elif method in METHODS:
        m = METHODS[method]
    else:
        raise ValueError(f"unknown method {method!r}; expected one of {list(method_names())}")
    why = why_not(m)
    if why is not None:
        raise ValueError(f"method {m.name!r} cannot run this case: {why}")
    return m


def simulate(
    body: RigidBody,
    stance: str,
    y0: np.ndarray,
    *,
    method: str | Method = "auto",
    spin: SpinMode = "free",
    duration: float = 1.0,
    sample_dt: float | None = 0.01,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    g: float | np.ndarray = GRAVITY,
    applied_wrench: Callable[[float, np.ndarray], np.ndarray] | None = None,
    strike_feet: tuple[str, ...] | None = None,
    stop_on_strike: bool = True,
    max_lean_deg: float = DEFAULT_MAX_LEAN_DEG,
    friction: float | None = None,
    t0: float = 0.0,
    max_step: float = np.inf,
    strike_tol: float = 1e-9,
) -> RollingResult:
    """Integrate Theorem 1 (Eq. 36) from state ``y0`` (see
    :func:`reduced_model.dynamics.state.initial_state`) with an adaptive DOP853 and stop events.

    The run stops with a stated reason when the model's assumptions end: the contact leaves the
    foot's usable surface, the line from the contact to the CoM leans more than ``max_lean_deg``
    from the vertical (``lean_limit``: a geometric limit, not a stability test; the default, 90
    deg, is reached only when the CoM comes down to the floor's height), the normal contact force
    would become negative (lift-off), the tangential force would leave the friction cone of
    coefficient ``friction`` (if given), another foot in ``strike_feet`` (default: every other
    foot of the body) reaches the floor (terminal if ``stop_on_strike``), the state turns
    non-finite, or ``duration`` is reached. Samples every ``sample_dt`` from ``t0`` (the solver's
    steps if ``None``), the stop state last.

    ``applied_wrench(t, y)``: optional extra wrench on the body, body frame, about the body origin,
    (torque, force), e.g. ankle actuation (Section IV-C).

    ``g``: gravity's magnitude (m/s^2, along the floor's ``-z``), or a gravity vector in the floor
    frame for an inclined floor (:func:`reduced_model.slope.gravity_vector`).

    ``method``: ``"scipy"`` (SciPy's ``solve_ivp(method="DOP853")`` on the numpy formulation: any
    case), ``"compiled"`` (the numba transcription: the same steps, events and stop reasons ~100x
    faster; a level floor, single-ellipsoid feet with a bounded usable surface, no applied wrench,
    terminal strikes), ``"auto"`` (default: the compiled one where it supports the case, else
    SciPy's), or a :class:`~reduced_model.solvers.base.Method`.

    Raises:
        ValueError: for an invalid input or method, a method that cannot run the case, or an
            initial state that already violates a stop condition.
        RuntimeError: if the state is non-finite before the first accepted step.
    """
    run = AdaptiveRun(
        body=body, stance=stance, y0=y0, spin=spin, duration=duration, sample_dt=sample_dt,
        rtol=rtol, atol=atol, g=g, applied_wrench=applied_wrench, strike_feet=strike_feet,
        stop_on_strike=stop_on_strike, max_lean_deg=max_lean_deg, friction=friction, t0=t0,
        max_step=max_step, strike_tol=strike_tol,
    )  # fmt: skip
    return resolve(method, run).simulate(run)


def rollout(
    body: RigidBody,
    foot: EllipsoidFoot,
    y0: np.ndarray,
    *,
    method: str | Method = "auto",
    scheme: str = "rk8",
    spin: SpinMode = "no_spin",
    duration: float = 1.0,
    n_steps: int = 100,
    g: float = GRAVITY,
) -> BatchResult:
    """Integrate Theorem 1 for every row of ``y0`` with ``n_steps`` fixed steps of an explicit
    Runge-Kutta ``scheme`` (``"rk4"``, or ``"rk8"``: the 12-stage DOP853 tableau), without error
    control: a rollout that leaves the usable surface or lifts off is frozen and flagged at that
    step (:class:`~reduced_model.dynamics.result.BatchResult`).

    ``body`` supplies the (shared) inertia; ``foot`` may be a
    :class:`~reduced_model.foot.BatchedEllipsoidFoot` (semi-axes per rollout). ``method``:
    ``"compiled"`` (the numba kernel over every core; ellipsoid feet), ``"numpy"`` (the readable
    formulation it is tested against; any foot), ``"auto"`` (default: the compiled one for an
    :class:`~reduced_model.foot.EllipsoidFoot`, else numpy), or a
    :class:`~reduced_model.solvers.base.Method`.

    Raises:
        ValueError: for an unknown method or scheme, a method that cannot run the case, a ``y0``
            of the wrong shape or ``n_steps < 1``.
    """
    batch = FixedStepBatch(
        body=body, foot=foot, y0=y0, spin=spin, duration=duration, n_steps=n_steps,
        scheme=scheme, g=g,
    )  # fmt: skip
    return resolve(method, batch).rollout(batch)


def simulate_steps(
    phases: list[StancePhase],
    *,
    law: PhaseLaw,
    method: str | Method = "auto",
    spin: SpinMode = "no_spin",
    dt: float = 2e-3,
    t_max: float = 1.2,
    max_lean_deg: float = 60.0,
    g: float = GRAVITY,
) -> list[PhaseResult]:
    """Integrate Theorem 1 for a batch of walking steps (:class:`StancePhase`: each a locked body
    rolling on its stance sole from its post-impact state) with classical RK4 at the fixed step
    ``dt``, all together, each until its landing foot reaches the floor (the crossing refined to
    ~1e-9 m), the contact leaves the usable surface, the floor would pull (lift-off), the body
    leans more than ``max_lean_deg`` or ``t_max`` passes
    (:class:`~reduced_model.dynamics.result.PhaseResult` says which).

    ``law`` (:class:`~reduced_model.solvers.base.PhaseLaw`) drives them: its applied wrench (a
    push-off, a measured wrench), where it puts the landing sole (``None``: the body's own landing
    foot) and the minimum swing time. The stance sole must be the same in every phase's body
    frame. ``method``: ``"compiled"`` (the same integration with Theorem 1 compiled,
    :mod:`reduced_model.solvers.compiled_steps`: an ellipsoid stance sole on a level floor;
    ``"auto"`` picks it there), ``"numpy"`` (:mod:`reduced_model.solvers.numpy_steps`, any sole
    and floor; ``"auto"`` picks it elsewhere), or a :class:`~reduced_model.solvers.base.Method`
    with the ``"steps"`` operation.

    Raises:
        ValueError: for an unknown method or spin mode, a method without the operation, a
            non-positive ``dt`` or ``t_max``, or stance soles that differ between phases.
    """
    if not phases:
        return []
    batch = StepBatch(
        phases=tuple(phases), law=law, spin=spin, dt=dt, t_max=t_max,
        max_lean_deg=max_lean_deg, g=g,
    )  # fmt: skip
    return resolve(method, batch).steps(batch)
