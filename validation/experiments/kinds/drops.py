"""Kind ``drops`` (case 3): the Section V body dropped onto its foot at random orientations and
velocities; per drop, the energy lost measured in MuJoCo against Eq. 27 predicted from MuJoCo's
pre-impact state."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from mujoco_models.single_body import build_single_body

from ...results import CaseResult, metric
from ..measure.roll_compare import DROP_RECORD_S, drop_states, run_drops_ledger
from . import param, register
from ._common import LedgerMetrics, case_checks, case_profile, ledger_metrics, mujoco_work

if TYPE_CHECKING:
    from ..case_record import ValidationCase


@dataclass(frozen=True, kw_only=True)
class DropsParams:
    count: int = param(24, positive=True, doc="number of drops")
    seed: int = param(0, nonnegative=True, doc="seed of the random drop states")
    width_m: float | None = param(
        None, positive=True, maximum=1.0, doc="foot width, m (None: the optimum's)"
    )
    tilt_deg_max: float = param(
        12.0, nonnegative=True, maximum=75.0,
        doc="deg, tilt from upright (at most the foot's usable surface, 75 deg)",
    )  # fmt: skip
    down_speed_range: tuple[float, float] = param(
        (0.2, 1.0), positive=True, increasing=True, maximum=10.0,
        doc="m/s, downward speed of the body origin",
    )  # fmt: skip
    lateral_speed_max: float = param(0.2, nonnegative=True, maximum=10.0, doc="m/s")
    angular_speed_max: float = param(
        1.0, nonnegative=True, maximum=50.0, doc="rad/s, per component"
    )
    gap_mm: float = param(
        1.0, positive=True, maximum=1000.0, doc="mm, initial clearance of the foot"
    )


@dataclass(frozen=True, kw_only=True)
class DropsMetrics(LedgerMetrics):
    impacts: float = metric("count", "drops measured")
    loss_rel_err_eq27_max: float = metric("1", "largest |relative error| of Eq. 27's energy loss")
    loss_rel_err_eq27_mean: float = metric("1", "mean |relative error| of Eq. 27's energy loss")
    loss_rel_err_eq17_max: float = metric("1", "largest |relative error| of Eq. 17's energy loss")
    eq26_vs_eq27_max: float = metric("rad/s, m/s", "largest twist difference of Eq. 26 and 27")
    twist_err_rel_max: float = metric("1", "largest relative post-impact twist error of Eq. 27")


@dataclass(frozen=True, kw_only=True)
class DropsData:
    """The body dropped and MuJoCo's restitution on the standard drop."""

    width_m: float
    restitution: float


def impact_metrics(df: pd.DataFrame, ledger: pd.DataFrame | None = None) -> DropsMetrics:
    """The ``drops`` kind's metrics from a per-impact table of
    :func:`validation.experiments.measure.roll_compare.run_drops_ledger` and its ledger table."""
    return DropsMetrics(
        impacts=float(len(df)),
        loss_rel_err_eq27_max=float(df["rel_err_eq27"].abs().max()),
        loss_rel_err_eq27_mean=float(df["rel_err_eq27"].abs().mean()),
        loss_rel_err_eq17_max=float(df["rel_err_eq17"].abs().max()),
        eq26_vs_eq27_max=float(df["eq26_vs_eq27_twist"].max()),
        twist_err_rel_max=float((df["twist_err_eq27"] / df["twist_norm_after"]).max()),
        **ledger_metrics(df, ledger),
    )


def _profile_restitution(prof) -> float:
    from validation.experiments.measure.calibration import measure_drop

    return float(measure_drop(prof)["drop_restitution"])


def work(case: ValidationCase):
    """``count`` drops recorded for :data:`~validation.experiments.measure.roll_compare.DROP_RECORD_S` each
    (every step
    of one held at a time), and the standard drop measuring the restitution."""
    from validation.experiments.measure.calibration import STANDARD_DROP

    p: DropsParams = case.params
    return mujoco_work(case, p.count, DROP_RECORD_S,
                       f"field 'validation.count' = {p.count} drops of {DROP_RECORD_S:g} s") + \
        mujoco_work(case, 1, STANDARD_DROP["duration_s"], "the standard drop")  # fmt: skip


def case_drop_states(p: DropsParams, body) -> list:
    """The case's ``count`` drop states ``(H, T)`` of ``body`` on its right foot, seeded by
    ``seed``, the foot ``gap_mm`` above the floor
    (:func:`validation.experiments.measure.roll_compare.drop_states`)."""
    rng = np.random.default_rng(p.seed)
    return drop_states(
        rng,
        p.count,
        body,
        "right",
        p.tilt_deg_max,
        p.down_speed_range,
        p.lateral_speed_max,
        p.angular_speed_max,
        1e-3 * p.gap_mm,
    )


@register("drops", params=DropsParams, metrics=DropsMetrics, work=work)
def run(case: ValidationCase, progress=None) -> CaseResult:
    from reduced_model.design.problem import default_setup
    from reduced_model.design.study import solve_optimum

    p: DropsParams = case.params
    setup = default_setup()
    width = p.width_m
    if width is None:
        width = float(solve_optimum(setup)[1].x[0])
    body = setup.rigid_body(width)
    prof = case_profile(case)
    e = _profile_restitution(prof)
    sim = build_single_body(body, "right", profile=prof)
    states = case_drop_states(p, body)
    df, ledger = run_drops_ledger(sim, [(H, T, None) for H, T in states], restitution=e,
                                  run="rigid body")  # fmt: skip
    metrics = impact_metrics(df, ledger)
    return CaseResult(
        name=case.name,
        kind=case.kind,
        title=case.description or case.name,
        description=(
            f"{len(df)} drops of the Section V body (foot width {width:.4f} m) onto its "
            f"foot; MuJoCo profile `{prof.name}` (effective restitution {e:.3f} on the "
            f"standard drop). Predictions from MuJoCo's pre-impact state: Eq. 27 on "
            f"the locked inertia, plastic and with that restitution; for a single body "
            f"Eq. 17 on the full mass matrix coincides with Eq. 27. The energy ledger splits "
            f"each impact, from the last state before the contact, into the contact's work, "
            f"gravity's and the residual (a single body: no other force acts)."
        ),
        profile=prof.name,
        metrics=metrics,
        checks=case_checks(case, metrics),
        tables=(("per-impact energies", df), ("per-impact energy ledger", ledger)),
        impacts=df,
        ledger=ledger,
        data=DropsData(width_m=width, restitution=e),
    )
