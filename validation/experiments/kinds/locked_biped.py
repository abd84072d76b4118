"""Kind ``locked_biped`` (case 4): a biped with every joint welded (MuJoCo removes the joints:
exact locking) against a single MuJoCo body with the same locked inertia (Eq. 2), and the reduced
hybrid model (rolling, Eq. 27 at the strike), from the same tilted start."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from mujoco_models import state as mjs
from mujoco_models.single_body import build_single_body
from reduced_model.hybrid.simulate import simulate_hybrid
from reduced_model.spatial import quat_to_matrix

from ...results import CaseResult, metric
from ..measure import impacts as imp
from ..measure.metrics import align_in_time, orientation_errors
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
class LockedBipedParams:
    posture: dict[str, float] = param({}, doc="joint angles, rad (others 0)")
    tilt_rad: float = param(0.06, minimum=-1.0, maximum=1.0, doc="rad, initial tilt about x")
    duration: float = param(0.45, positive=True, doc="s")
    total_mass: float = param(40.0, positive=True, maximum=1e4, doc="kg")
    leg_mass_fraction: float = param(
        0.3, positive=True, maximum=0.49, doc="mass of one leg / total (two legs < 1)"
    )


@dataclass(frozen=True, kw_only=True)
class LockedBipedMetrics(LedgerMetrics):
    weld_vs_single_pos_mm: float = metric("mm", "welded biped vs single body, largest distance")
    weld_vs_single_rot_mrad: float = metric("mrad", "welded biped vs single body, rotation")
    impacts: float = metric("count", "impacts of the welded biped")
    reduced_trail_max_mm: float = metric("mm", "reduced vs MuJoCo trail until the strike")
    strike_time_err_ms: float = metric("ms", "reduced vs MuJoCo strike time")
    post_impact_twist_rel_err: float = metric("1", "relative post-impact twist error of Eq. 27")


@dataclass(frozen=True, kw_only=True, eq=False)
class LockedBipedData:
    """The welded biped's samples, its differences from the single body (over the first ``n``
    samples) and the reduced model's table."""

    welded: pd.DataFrame
    n: int
    dpos_m: np.ndarray
    drot_rad: np.ndarray
    reduced: pd.DataFrame


def _weld_vs_single(recs):
    """Both MuJoCo runs' samples (every 2 steps), and their position (m) and orientation (rad)
    differences over the common length ``n``."""
    tw = recs["welded biped"].samples(every=2)
    ts = recs["single body"].samples(every=2)
    n = min(len(tw), len(ts))
    dpos = np.linalg.norm(
        tw[["p_x_m", "p_y_m", "p_z_m"]].to_numpy()[:n]
        - ts[["p_x_m", "p_y_m", "p_z_m"]].to_numpy()[:n],
        axis=1,
    )
    Rw = np.stack([quat_to_matrix(q) for q in tw[["q_w", "q_x", "q_y", "q_z"]].to_numpy()[:n]])
    Rs = np.stack([quat_to_matrix(q) for q in ts[["q_w", "q_x", "q_y", "q_z"]].to_numpy()[:n]])
    return tw, n, dpos, orientation_errors(Rw, Rs)


def _mujoco_impacts(rec):
    """Impacts of the welded biped, without the stance foot's settling at the start."""
    hits = imp.find_impacts(rec)
    hits = [h for h in hits if h[0] != STANCE or rec.t[h[1]] > 0.01]
    return hits, [imp.measure_impact(rec, f, i, j, index=k) for k, (f, i, j) in enumerate(hits)]


def _until_strike_metrics(hy, rec, hits, mj_imp, tw, tau) -> dict:
    """Reduced vs MuJoCo until the first strike: trail, strike time, post-impact twist."""
    ph0 = hy.phases[0].table
    t_strike_red = hy.impacts[0].t if hy.impacts else np.nan
    t_strike_mj = rec.t[hits[0][1]] if hits else np.nan
    tm = tw["t_s"].to_numpy()
    sel = tm <= min(t_strike_red, t_strike_mj) - 2 * tau
    red = align_in_time(
        tm[sel], ph0["t_s"].to_numpy(), ph0[["contact_floor_x_m", "contact_floor_y_m"]].to_numpy()
    )
    mtr = tw[["right_contact_floor_x_m", "right_contact_floor_y_m"]].to_numpy()[sel]
    ok = np.all(np.isfinite(mtr), axis=1)
    out = {
        "reduced_trail_max_mm": 1e3 * float(np.linalg.norm(red[ok] - mtr[ok], axis=1).max()),
        "strike_time_err_ms": 1e3 * abs(t_strike_red - t_strike_mj),
    }
    if hy.impacts and mj_imp:
        T_red = hy.impacts[0].T_plus
        T_mj = mj_imp[0].T_plus_measured
        out["post_impact_twist_rel_err"] = float(
            np.linalg.norm(T_red - T_mj) / np.linalg.norm(T_mj)
        )
    else:
        out["post_impact_twist_rel_err"] = float("nan")
    return out


def work(case: ValidationCase):
    """Two recorded runs (the welded biped and the single body) of ``duration``."""
    p: LockedBipedParams = case.params
    return mujoco_work(case, 2, p.duration, f"field 'validation.duration' = {p.duration:g} s x 2 runs")


@register(
    "locked_biped", params=LockedBipedParams, metrics=LockedBipedMetrics, work=work
)
def run(case: ValidationCase, progress=None) -> CaseResult:
    from mujoco_models.biped import build_biped

    p: LockedBipedParams = case.params
    prof = case_profile(case)
    weld = build_biped(parametric_biped_of(p), q=p.posture, joints="weld", profile=prof)
    body = weld.reduced
    single = build_single_body(body, STANCE, profile=prof)
    H = tilted_start(body, p.tilt_rad, STANCE)
    recs = {}
    for label, sim in (("welded biped", weld), ("single body", single)):
        d = sim.make_data()
        mjs.set_state(sim, d, H, np.zeros(6))
        # the welded biped's impacts with their energy ledger (the single body is the control)
        recs[label] = imp.record(sim, d, p.duration, ledger=label == "welded biped")
    tw, n, dpos, drot = _weld_vs_single(recs)
    # reduced model: roll on the right foot, strike the left (Eq. 27), roll on
    hy = simulate_hybrid(
        body,
        STANCE,
        reduced_from_pose(body, STANCE, H, np.zeros(3)),
        duration=p.duration,
        max_impacts=5,
        sample_dt=2 * prof.timestep,
        rtol=1e-11,
        atol=1e-13,
    )
    rec = recs["welded biped"]
    hits, mj_imp = _mujoco_impacts(rec)
    impacts = pd.DataFrame([m.row for m in mj_imp])
    ledger = imp.ledger_rows(rec, hits, run="welded", impacts=impacts)
    metrics = LockedBipedMetrics(
        weld_vs_single_pos_mm=1e3 * float(dpos.max()),
        weld_vs_single_rot_mrad=1e3 * float(drot.max()),
        impacts=float(len(mj_imp)),
        **_until_strike_metrics(hy, rec, hits, mj_imp, tw, prof.contact_time_constant),
        **ledger_metrics(impacts, ledger),
    )
    return CaseResult(
        name=case.name,
        kind=case.kind,
        title=case.description or case.name,
        description=(
            "A biped with every joint welded (MuJoCo removes the joints: exact locking) "
            "against a single MuJoCo body with the same locked inertia (Eq. 2), and the "
            "reduced hybrid model (rolling, Eq. 27 at the strike), from the same tilted "
            f"start; profile `{prof.name}`. The welded biped's strike is split by the energy "
            "ledger (contact, gravity, residual over 1, 3, 5, 10 ms and to the striking foot's "
            "first normal-force minimum); Eq. 27 is compared with the contact's dissipation "
            "over the latter."
        ),
        profile=prof.name,
        metrics=metrics,
        checks=case_checks(case, metrics),
        tables=(("per-impact energies", impacts), ("per-impact energy ledger", ledger))
        if len(impacts) else (),
        impacts=impacts if len(impacts) else None,
        ledger=ledger if len(ledger) else None,
        data=LockedBipedData(welded=tw, n=n, dpos_m=dpos, drot_rad=drot, reduced=hy.table),
    )
