"""Side-by-side runs shared by the case kinds and the convergence study: a roll by the reduced
model (Theorem 1) and by MuJoCo from the same state, and drops measured in MuJoCo against
Eq. 27 / Eq. 17.

Every function returns tables (pandas, units in column names) and metric dicts; none draws.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd

from mujoco_models import state as mjs
from mujoco_models.single_body import build_single_body
from reduced_model.body import RigidBody
from reduced_model.rolling import simulate_rolling
from reduced_model.spatial import homogeneous, quat_to_matrix, so3_exp

from . import impacts as imp
from .metrics import align_in_time, orientation_errors, trail_deviation

__all__ = ["RollComparison", "compare_roll", "drop_states", "run_drops", "impact_metrics"]

#: Columns of the reduced model's table resampled onto MuJoCo's sample times.
ROLL_COLUMNS = [
    "contact_floor_x_m",
    "contact_floor_y_m",
    "com_x_m",
    "com_y_m",
    "com_z_m",
    "w_x_rad_s",
    "w_y_rad_s",
    "w_z_rad_s",
    "q_w",
    "q_x",
    "q_y",
    "q_z",
    "energy_J",
]


class RollComparison(NamedTuple):
    """What :func:`compare_roll` returns (a tuple: ``metrics, errors, reduced, mujoco``)."""

    metrics: dict
    #: per-sample errors: ``t_s``, ``orientation_err_mrad``, ``com_err_mm``, ``angvel_err_rad_s``,
    #: ``trail_err_mm``, ``energy_mujoco_J``, ``energy_reduced_J``
    errors: pd.DataFrame
    #: the reduced model's :data:`ROLL_COLUMNS` at MuJoCo's sample times
    reduced: pd.DataFrame
    #: MuJoCo's sample table (:func:`mujoco_models.state.sample` rows)
    mujoco: pd.DataFrame


# ----------------------------------------------------------------------------------------------
# rolling
# ----------------------------------------------------------------------------------------------


def _mujoco_roll(body, stance, y0, spin, duration, profile, sample_every_s):
    """MuJoCo's roll from the rolling state ``y0``; returns its table and the sampling stride."""
    sim = build_single_body(body, stance, profile=profile)
    d = sim.make_data()
    mjs.set_state_from_rolling(sim, d, y0, stance, spin)
    every = max(1, int(round(sample_every_s / profile.timestep)))
    run = mjs.simulate(sim, d, duration, sample_every=every, require_contact=stance)
    if not run.completed:
        raise RuntimeError(f"MuJoCo roll stopped early: {run.message}")
    return run.table, every


def _reduced_roll(body, stance, y0, spin, duration, sample_dt, rtol):
    """The reduced model's roll (Theorem 1); an early stop is an error."""
    ref = simulate_rolling(
        body,
        stance,
        y0,
        spin=spin,
        duration=duration,
        sample_dt=sample_dt,
        rtol=rtol,
        atol=rtol * 1e-2,
    )
    if ref.stop_reason != "duration":
        raise RuntimeError(f"reduced-model roll stopped early: {ref.message}")
    return ref


def _resample(t: np.ndarray, table: pd.DataFrame) -> pd.DataFrame:
    """The reduced table's :data:`ROLL_COLUMNS` interpolated onto the times ``t``."""
    R_ = align_in_time(t, table["t_s"].to_numpy(), table[ROLL_COLUMNS].to_numpy())
    red = pd.DataFrame(R_, columns=ROLL_COLUMNS)
    red.insert(0, "t_s", t)
    return red


def _rotations(tab: pd.DataFrame) -> np.ndarray:
    return np.stack([quat_to_matrix(q) for q in tab[["q_w", "q_x", "q_y", "q_z"]].to_numpy()])


def _roll_errors(red: pd.DataFrame, mt: pd.DataFrame, stance: str):
    """Per-sample errors of the reduced roll against MuJoCo's, and the trails they come from."""
    t = mt["t_s"].to_numpy()
    trail_m = mt[[f"{stance}_contact_floor_x_m", f"{stance}_contact_floor_y_m"]].to_numpy()
    ok = np.all(np.isfinite(trail_m), axis=1)  # t = 0 may have no active contact yet
    trail_r = red[["contact_floor_x_m", "contact_floor_y_m"]].to_numpy()
    ang = orientation_errors(_rotations(red), _rotations(mt))
    com_e = np.linalg.norm(
        red[["com_x_m", "com_y_m", "com_z_m"]].to_numpy()
        - mt[["com_x_m", "com_y_m", "com_z_m"]].to_numpy(),
        axis=1,
    )
    w_e = np.linalg.norm(
        red[["w_x_rad_s", "w_y_rad_s", "w_z_rad_s"]].to_numpy()
        - mt[["w_x_rad_s", "w_y_rad_s", "w_z_rad_s"]].to_numpy(),
        axis=1,
    )
    trail_e = np.full(len(t), np.nan)
    trail_e[ok] = np.linalg.norm(trail_r[ok] - trail_m[ok], axis=1)
    errors = pd.DataFrame(
        {
            "t_s": t,
            "orientation_err_mrad": 1e3 * ang,
            "com_err_mm": 1e3 * com_e,
            "angvel_err_rad_s": w_e,
            "trail_err_mm": 1e3 * trail_e,
            "energy_mujoco_J": mt["energy_J"].to_numpy(),
            "energy_reduced_J": red["energy_J"].to_numpy(),
        }
    )
    return errors, trail_r[ok], trail_m[ok], (ang, com_e, w_e)


def compare_roll(
    body: RigidBody,
    stance: str,
    y0,
    *,
    spin: str,
    duration: float,
    profile,
    rtol: float = 1e-11,
    sample_every_s: float = 1e-3,
) -> RollComparison:
    """Reduced model (Theorem 1) and MuJoCo from the same rolling state.

    Returns:
        ``(metrics, errors, reduced, mujoco)`` (:class:`RollComparison`): the roll metrics of the
        ``roll`` kind plus ``trail_length_ref_mm``, the per-sample error table, the reduced table
        at MuJoCo's sample times and MuJoCo's table.
    Raises:
        RuntimeError: if either run stops before ``duration``.
    """
    mt, every = _mujoco_roll(body, stance, y0, spin, duration, profile, sample_every_s)
    ref = _reduced_roll(body, stance, y0, spin, duration, every * profile.timestep, rtol)
    red = _resample(mt["t_s"].to_numpy(), ref.table)
    errors, trail_r, trail_m, (ang, com_e, w_e) = _roll_errors(red, mt, stance)
    E = mt["energy_J"].to_numpy()
    metrics = {
        **trail_deviation(trail_r, trail_m),
        "orientation_max_mrad": 1e3 * float(ang.max()),
        "com_max_mm": 1e3 * float(com_e.max()),
        "angvel_max_rad_s": float(w_e.max()),
        "energy_drift_mujoco_mJ": 1e3 * float(np.abs(E - E[0]).max()),
        "slip_max_mm_s": 1e3 * float(np.nanmax(mt[f"{stance}_slip_speed_m_s"].to_numpy())),
        "penetration_max_um": 1e6 * float(np.nanmax(mt[f"{stance}_penetration_m"].to_numpy())),
        "reduced_energy_drift_rel": ref.summary()["energy_drift_rel"],
    }
    return RollComparison(metrics, errors, red, mt)


# ----------------------------------------------------------------------------------------------
# drops
# ----------------------------------------------------------------------------------------------


def drop_states(rng, n, body, foot, tilt_deg_max, down, lat_max, ang_max, gap):
    """``n`` random drop states ``(H, T)`` of ``body`` with ``foot`` ``gap`` m above the floor:
    tilt up to ``tilt_deg_max`` about a mostly horizontal axis, downward speed in ``down`` (m/s),
    lateral speed up to ``lat_max`` (m/s), angular velocity up to ``ang_max`` per component
    (rad/s, world frame). ``T`` is the body twist (angular, linear) in body axes."""
    out = []
    for _ in range(n):
        axis = rng.normal(size=3)
        axis[2] *= 0.3
        R = so3_exp(axis / np.linalg.norm(axis) * np.radians(rng.uniform(0, tilt_deg_max)))
        H = homogeneous(R, np.zeros(3))
        H[2, 3] = -float(body.foot(foot).lowest_height(H)) + gap
        v = np.array([*rng.uniform(-lat_max, lat_max, 2), -rng.uniform(*down)])
        w = rng.uniform(-ang_max, ang_max, 3)
        out.append((H, np.concatenate([R.T @ w, R.T @ v])))
    return out


def run_drops(sim, states, *, restitution, feet=None, settle_taus=5.0) -> pd.DataFrame:
    """Drop each state ``(H, T, q)``; record until the first impact's post window has passed and
    measure that impact (:func:`validation.impacts.measure_impact`): one row per drop."""
    tau = sim.profile.contact_time_constant
    rows = []
    for k, (H, T, q) in enumerate(states):
        d = sim.make_data()
        mjs.set_state(sim, d, H, T, q)
        first = {}

        def stop(t, data, first=first):
            if data.ncon and "t" not in first:
                first["t"] = t
            if "t" in first and t > first["t"] + settle_taus * tau:
                return "after_impact"
            return None

        rec = imp.record(sim, d, 0.2, stop=stop)
        hits = imp.find_impacts(rec, feet=feet)
        if not hits:
            raise RuntimeError(f"drop {k}: no impact within 0.2 s ({rec.stop_reason})")
        foot, i, j = hits[0]
        r = imp.measure_impact(rec, foot, i, j, restitution=restitution, index=k).row
        rows.append(r)
    return pd.DataFrame(rows)


def impact_metrics(df: pd.DataFrame) -> dict:
    """The ``drops`` kind's metrics from a per-impact table of :func:`run_drops`."""
    return {
        "impacts": float(len(df)),
        "loss_rel_err_eq27_max": float(df["rel_err_eq27"].abs().max()),
        "loss_rel_err_eq27_mean": float(df["rel_err_eq27"].abs().mean()),
        "loss_rel_err_eq17_max": float(df["rel_err_eq17"].abs().max()),
        "eq26_vs_eq27_max": float(df["eq26_vs_eq27_twist"].max()),
        "twist_err_rel_max": float((df["twist_err_eq27"] / df["twist_norm_after"]).max()),
    }
