"""Pieces shared by the kind runners: the case's contact profile, its regression checks, the
early-stop check of a roll, and the locked-biped starts (``locked_biped`` and ``rocking``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mujoco_models.profiles import get_profile
from reduced_model.body import RigidBody
from reduced_model.dynamics.state import initial_state
from reduced_model.spatial import homogeneous, so3_exp

from ...results import CaseChecks, Check, Metrics, metric

if TYPE_CHECKING:
    from ..case_record import ValidationCase
    from ..measure.roll_compare import RollSpan

__all__ = [
    "LEDGER_RESIDUAL_DOC",
    "CONTACT_EQ27_DOC",
    "LEDGER_METRICS",
    "LedgerMetrics",
    "ledger_residual_rel_max",
    "ledger_metrics",
    "case_profile",
    "mujoco_work",
    "case_checks",
    "span_check",
    "parametric_biped_of",
    "tilted_start",
    "reduced_from_pose",
]


#: What ``ledger_residual_rel_max`` measures (every kind with impacts has it).
LEDGER_RESIDUAL_DOC = (
    "largest |residual| of the impact energy ledger over the impact's loss, any window "
    "(what the integrator does not conserve; 0 for an exact ledger)"
)
#: What ``contact_rel_err_eq27_max`` measures (every kind with impacts has it).
CONTACT_EQ27_DOC = (
    "largest |relative error| of Eq. 27's loss against the striking foot's contact "
    "dissipation (energy ledger, window to that foot's first normal-force minimum: "
    "contact_window_min_ms to contact_window_max_ms)"
)
#: The metrics :func:`ledger_metrics` gives, with their units and meanings (``metric`` fields).
LEDGER_METRICS = {
    "contact_dissipation_mean_J": (
        "J", "mean over the impacts of the striking foot's contact dissipation (energy ledger, "
        "window to that foot's first normal-force minimum)",
    ),
    "contact_rel_err_eq27_max": ("1", CONTACT_EQ27_DOC),
    "contact_window_min_ms": ("ms", "shortest window of the contact dissipation compared"),
    "contact_window_max_ms": ("ms", "longest window of the contact dissipation compared"),
    "ledger_residual_rel_max": ("1", LEDGER_RESIDUAL_DOC),
}


@dataclass(frozen=True, kw_only=True)
class LedgerMetrics(Metrics):
    """The base of a kind's metrics whose impacts have an energy ledger: the fields of
    :data:`LEDGER_METRICS` (filled by :func:`ledger_metrics`), before the kind's own."""

    contact_dissipation_mean_J: float = metric(*LEDGER_METRICS["contact_dissipation_mean_J"])
    contact_rel_err_eq27_max: float = metric(*LEDGER_METRICS["contact_rel_err_eq27_max"])
    contact_window_min_ms: float = metric(*LEDGER_METRICS["contact_window_min_ms"])
    contact_window_max_ms: float = metric(*LEDGER_METRICS["contact_window_max_ms"])
    ledger_residual_rel_max: float = metric(*LEDGER_METRICS["ledger_residual_rel_max"])


def ledger_residual_rel_max(ledger) -> float:
    """The largest ``|residual_J| / |loss_J|`` of a ledger table (``nan`` without one)."""
    if ledger is None or not len(ledger) or "residual_J" not in ledger:
        return float("nan")
    ok = ledger["loss_J"].abs() > 0
    return float((ledger.loc[ok, "residual_J"].abs() / ledger.loc[ok, "loss_J"].abs()).max())


def ledger_metrics(impacts, ledger) -> dict:
    """The metrics of :data:`LEDGER_METRICS` from a per-impact table (the columns
    :func:`validation.experiments.measure.impacts.measure_impact` adds with a ledger:
    ``rel_err_eq27_contact``,
    ``contact_window_ms``) and its ledger table; ``nan`` where there is none."""
    nan = float("nan")
    has = impacts is not None and len(impacts) and "rel_err_eq27_contact" in impacts
    if not has:
        return dict.fromkeys(LEDGER_METRICS, nan)
    return {
        "contact_dissipation_mean_J": float(impacts["contact_dissipation_J"].mean()),
        "contact_rel_err_eq27_max": float(impacts["rel_err_eq27_contact"].abs().max()),
        "contact_window_min_ms": float(impacts["contact_window_ms"].min()),
        "contact_window_max_ms": float(impacts["contact_window_ms"].max()),
        "ledger_residual_rel_max": ledger_residual_rel_max(ledger),
    }


def case_profile(case: ValidationCase):
    """The case's MuJoCo contact profile with its ``[mujoco]`` overrides."""
    return get_profile(case.profile, **case.profile_overrides)


def mujoco_work(case: ValidationCase, runs: float, duration_s: float, field: str, *,
                samples: float | None = None, timestep: float | None = None):
    """The work of ``runs`` MuJoCo runs of ``duration_s`` each at the case's timestep (or
    ``timestep``): ``runs x duration_s / timestep`` steps, and ``samples`` held at once (default:
    one run recorded at every step). ``field`` says which case fields set it."""
    from ...limits import Work

    dt = case_profile(case).timestep if timestep is None else float(timestep)
    steps = duration_s / dt
    if timestep is None and "timestep" in case.profile_overrides:
        at = f"field 'mujoco.timestep' = {dt:g} s"
    else:
        at = f"the timestep {dt:g} s of profile {case.profile!r}"
    return Work(runs * steps, steps if samples is None else samples, f"{field} at {at}")


def case_checks(
    case: ValidationCase, metrics: Metrics, extra: tuple[Check, ...] = ()
) -> CaseChecks:
    """One check per bound of the case's ``[tolerances]`` (then ``extra``).

    Raises:
        RuntimeError: if a bound names a metric the runner did not compute.
    """
    out = []
    for b in case.bounds:
        if not hasattr(metrics, b.metric):
            raise RuntimeError(f"case {case.name!r}: metric {b.metric!r} was not computed")
        v = float(getattr(metrics, b.metric))
        out.append(Check(f"{case.name}: {b.metric}", v, b.bound, b.kind))
    return CaseChecks(type(metrics), tuple(out) + tuple(extra))


def span_check(case, span: RollSpan | None) -> tuple[Check, ...]:
    """A failing check recording a roll that stopped before its duration (value: the compared
    span, s); none for a complete roll."""
    if span is None or span.complete:
        return ()
    return (Check(f"{case.name}: compared_span_s", span.compared_s, span.duration_s, ">=", "s"),)


def parametric_biped_of(p):
    """The parametric biped of a locked-biped kind's parameters (``total_mass``,
    ``leg_mass_fraction`` and, if the kind has it and it is set, ``foot_semi_axes``)."""
    from reduced_model.biped import parametric_biped

    kw = dict(total_mass=p.total_mass, leg_mass_fraction=p.leg_mass_fraction)
    semi = getattr(p, "foot_semi_axes", None)
    if semi is not None:
        kw["foot_semi_axes"] = tuple(semi)
    return parametric_biped(**kw)


def tilted_start(body: RigidBody, tilt: float, stance: str):
    """Pose tilted by ``tilt`` about x, the stance foot on the floor (1 um pressed in, so that
    MuJoCo's contact exists at t = 0 in every model)."""
    H = homogeneous(so3_exp(np.array([tilt, 0.0, 0.0])), np.zeros(3))
    H[2, 3] = -float(body.foot(stance).lowest_height(H)) - 1e-6
    return H


def reduced_from_pose(body, stance, H, w_world, spin="free"):
    """The reduced model's rolling state at pose ``H`` (moved onto the rigid floor) with angular
    velocity ``w_world``."""
    R = H[:3, :3]
    r1 = body.foot(stance).contact_point(R)
    p = H[:3, 3].copy()
    p[2] = -(R[2] @ r1)  # exactly on the rigid floor
    return initial_state(body, stance, R, w_world, spin=spin, position=p)
