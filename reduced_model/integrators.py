"""Which DOP853 runs a rolling case (:func:`reduced_model.rolling.simulate_rolling`'s
``integrator`` argument): the compiled one of :mod:`reduced_model.compiled` where it supports the
case, else SciPy's on the numpy formulation of :mod:`reduced_model.rolling`. The default
(:data:`reduced_model.rolling.DEFAULT_INTEGRATOR`) stays in :mod:`reduced_model.rolling`, where
the perturbation tests set it.
"""

from __future__ import annotations

from .body import GRAVITY
from .slope import is_level

__all__ = ["INTEGRATORS", "reference_only", "choose_integrator"]

#: What ``simulate_rolling(integrator=...)`` accepts.
INTEGRATORS = ("auto", "compiled", "scipy")


def reference_only(body, stance, strike_feet, g) -> str | None:
    """Why only SciPy's path can run this case (the compiled kernel assumes a level floor and a
    bounded usable surface), or ``None``."""
    if not is_level(g):
        return "an inclined floor (gravity vector) is not in the compiled kernel"
    for name in (stance, *strike_feet):
        if getattr(body.foot(name), "whole_surface", False):
            return f"foot {name!r} is usable over its whole surface"
    return None


def choose_integrator(
    integrator: str, body, stance, strike_feet, applied_wrench, stop_on_strike, g=GRAVITY
) -> str:
    """``"compiled"`` or ``"scipy"`` for this case: ``"auto"`` is the compiled DOP853 where it
    supports the case (:func:`reduced_model.compiled.supports_adaptive`, a level floor and feet
    with a bounded usable surface), else SciPy's.

    Raises:
        ValueError: for an ``integrator`` not in :data:`INTEGRATORS`, or ``"compiled"`` on a case
            it cannot run (with the reason).
    """
    if integrator not in INTEGRATORS:
        raise ValueError(f"unknown integrator {integrator!r}; expected one of {INTEGRATORS}")
    if integrator == "scipy":
        return "scipy"
    from . import compiled

    why = reference_only(body, stance, strike_feet, g) or compiled.supports_adaptive(
        body, stance, strike_feet, applied_wrench, stop_on_strike
    )
    if integrator == "compiled":
        if why is not None:
            raise ValueError(f"integrator 'compiled' cannot run this case: {why}")
        return "compiled"
    return "compiled" if why is None else "scipy"
