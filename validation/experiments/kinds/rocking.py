"""Kind ``rocking`` (case 5): a welded biped rocking from foot to foot on its two ellipsoidal
feet; MuJoCo against the reduced hybrid simulation (rolling by Theorem 1, impact by Eq. 27, foot
switch) started from the same state, impact by impact."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from mujoco_models import state as mjs
from reduced_model.hybrid.simulate import simulate_hybrid

from ...results import CaseResult, metric
from ..measure import impacts as imp
from . import param, register
from ._common import (
    LedgerMetrics,
    case_checks,
    case_profile,
    ledger_metrics,
    mujoco_work,
    parametric_biped_of,
    reduced_from_pose,
    tilted_start,
)

if TYPE_CHECKING:
    from ..case_record import ValidationCase

STANCE = "right"


@dataclass(frozen=True, kw_only=True)
class RockingParams:
    posture: dict[str, float] = param({}, doc="joint angles, rad (others 0)")
    tilt_rad: float = param(0.04, minimum=-1.0, maximum=1.0, doc="rad, initial tilt about x")
    roll_rate: float = param(
        0.0, minimum=-50.0, maximum=50.0, doc="rad/s, initial roll rate (world x)"
    )
    duration: float = param(6.0, positive=True, doc="s")
    total_mass: float = param(40.0, positive=True, maximum=1e4, doc="kg")
    leg_mass_fraction: float = param(
        0.3, positive=True, maximum=0.49, doc="mass of one leg / total (two legs < 1)"
    )
    foot_semi_axes: tuple[float, float, float] | None = param(
        None, positive=True, maximum=1.0, doc="m (None: the parametric biped's)"
    )


@dataclass(frozen=True, kw_only=True)
class RockingMetrics(LedgerMetrics):
    impacts: float = metric("count", "impacts measured in MuJoCo")
    reduced_impacts: float = metric("count", "impacts of the reduced hybrid run")
    energy_after_rel_err_max: float = metric(
        "1", "largest relative error of the energy dissipated since the start, after an impact"
    )
    loss_rel_err_eq27_max: float = metric("1", "largest |relative error| of Eq. 27's loss")
    impact_time_err_max_ms: float = metric("ms", "largest impact time difference")


@dataclass(frozen=True, kw_only=True, eq=False)
class RockingData:
    """What the rocking figure is drawn from: the impact-by-impact energy table, both initial
    energies, MuJoCo's samples and the reduced model's table."""

    energy: pd.DataFrame
    #: the impact energy ledger of every measured impact (one row per impact and window)
    ledger: pd.DataFrame
    E0_mujoco_J: float
    E0_reduced_J: float
    mujoco: pd.DataFrame
    reduced: pd.DataFrame
    reduced_stop_reason: str


def mujoco_impacts(weld, rec, run: str = "welded") -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every impact after the first 5 ms, measured (one row each), with the total energy just
    after its post window; and their energy ledger (one row per impact and window, ``run`` its
    name; empty for a recording without one)."""
    hits = [h for h in imp.find_impacts(rec) if rec.t[h[1]] > 0.005]
    mj = pd.DataFrame(
        [imp.measure_impact(rec, f, i, j, index=k).row for k, (f, i, j) in enumerate(hits)]
    )
    dd = weld.make_data()
    e_after = []
    for _, _, j in hits:
        rec.restore(dd, j)
        e_after.append(mjs.kinetic_energy(weld, dd) + mjs.potential_energy(weld, dd))
    mj["energy_after_measured_J"] = e_after
    return mj, imp.ledger_rows(rec, hits, run=run, impacts=mj)


def energy_table(mj: pd.DataFrame, red: pd.DataFrame):
    """Impact by impact, MuJoCo against the reduced model; and the initial energies
    ``(E0_mj, E0_red)`` the dissipated energy is counted from."""
    n = min(len(red), len(mj))
    # The reduced energy lives on a rigid floor; MuJoCo's potential is penetration-corrected.
    E0_mj = mj["potential_before_J"].iloc[0] + mj["kinetic_before_J"].iloc[0] if len(mj) else np.nan
    E0_red = red["kinetic_before_J"].iloc[0] + red["potential_J"].iloc[0] if len(red) else np.nan
    table = pd.DataFrame(
        {
            "impact": np.arange(n),
            "foot": mj["foot"].to_numpy()[:n],
            "t_measured_s": mj["t_pre_s"].to_numpy()[:n],
            "t_reduced_s": red["t_s"].to_numpy()[:n],
            "energy_lost_measured_J": mj["energy_lost_measured_J"].to_numpy()[:n],
            "energy_lost_eq27_J": mj["energy_lost_eq27_J"].to_numpy()[:n],
            "energy_lost_reduced_J": red["energy_lost_J"].to_numpy()[:n],
            "energy_after_measured_J": mj["energy_after_measured_J"].to_numpy()[:n],
            "energy_after_reduced_J": red["energy_after_J"].to_numpy()[:n],
        }
    )
    table["rel_err_eq27"] = mj["rel_err_eq27"].to_numpy()[:n]
    if "contact_dissipation_J" in mj:
        table["contact_dissipation_J"] = mj["contact_dissipation_J"].to_numpy()[:n]
        table["contact_window_ms"] = mj["contact_window_ms"].to_numpy()[:n]
        table["rel_err_eq27_contact"] = mj["rel_err_eq27_contact"].to_numpy()[:n]
    # The two floors differ (rigid vs soft), so compare the energy dissipated since the start.
    dissipated_mj = E0_mj - table["energy_after_measured_J"]
    table["dissipated_rel_err"] = (
        (E0_red - table["energy_after_reduced_J"]) - dissipated_mj
    ) / dissipated_mj
    return table, E0_mj, E0_red


def impact_errors(table: pd.DataFrame, mj: pd.DataFrame, n_red: int, ledger=None) -> dict:
    """The metrics of :class:`RockingMetrics` from the energy table of :func:`energy_table`,
    MuJoCo's per-impact table (every measured impact: Eq. 27 from MuJoCo's own pre-impact state
    against the contact's dissipation) and the impacts' ledger table."""
    n = len(table)
    return {
        **ledger_metrics(mj, ledger),
        "impacts": float(len(mj)),
        "reduced_impacts": float(n_red),
        "energy_after_rel_err_max": float(table["dissipated_rel_err"].abs().max()) if n else np.nan,
        "loss_rel_err_eq27_max": float(table["rel_err_eq27"].abs().max()) if n else np.nan,
        "impact_time_err_max_ms": 1e3
        * float((table["t_reduced_s"] - table["t_measured_s"]).abs().max())
        if n
        else np.nan,
    }


def work(case: ValidationCase):
    """One recorded run of ``duration``."""
    p: RockingParams = case.params
    return mujoco_work(case, 1, p.duration, f"field 'validation.duration' = {p.duration:g} s")


@register("rocking", params=RockingParams, metrics=RockingMetrics, work=work)
def run(case: ValidationCase, progress=None) -> CaseResult:
    from mujoco_models.biped import build_biped

    p: RockingParams = case.params
    prof = case_profile(case)
    weld = build_biped(parametric_biped_of(p), q=p.posture, joints="weld", profile=prof)
    body = weld.reduced
    H = tilted_start(body, p.tilt_rad, STANCE)
    w0 = np.array([p.roll_rate, 0.0, 0.0])
    d = weld.make_data()
    mjs.set_state(weld, d, H, np.concatenate([H[:3, :3].T @ w0, np.zeros(3)]))
    rec = imp.record(weld, d, p.duration, ledger=True)
    mj, ledger = mujoco_impacts(weld, rec)
    hy = simulate_hybrid(
        body,
        STANCE,
        reduced_from_pose(body, STANCE, H, w0),
        duration=p.duration,
        max_impacts=200,
        sample_dt=0.002,
        rtol=1e-11,
        atol=1e-13,
    )
    red = hy.impact_table()
    table, E0_mj, E0_red = energy_table(mj, red)
    metrics = RockingMetrics(**impact_errors(table, mj, len(red), ledger))
    return CaseResult(
        name=case.name,
        kind=case.kind,
        title=case.description or case.name,
        description=(
            "A welded biped rocking from foot to foot on its two ellipsoidal feet. "
            "MuJoCo against the reduced hybrid simulation (rolling by Theorem 1, impact by "
            "Eq. 27, foot switch) started from the same state. 'dissipated' is the energy "
            "lost since the start, after each impact; the energy ledger splits each impact into "
            "the contact's work, gravity's and the residual."
        ),
        profile=prof.name,
        metrics=metrics,
        checks=case_checks(case, metrics),
        tables=(
            ("energy across impacts", table),
            ("per-impact energies (MuJoCo pre-impact state)", mj),
            ("per-impact energy ledger", ledger),
        ),
        impacts=mj,
        ledger=ledger,
        data=RockingData(
            energy=table,
            ledger=ledger,
            E0_mujoco_J=E0_mj,
            E0_reduced_J=E0_red,
            mujoco=rec.samples(every=20),
            reduced=hy.table,
            reduced_stop_reason=str(hy.stop_reason),
        ),
    )
