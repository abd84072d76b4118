"""What the claims read from a run's typed results (:class:`~validation.report.run_results.RunResults`).

:func:`resolve` follows an attribute path (``"cases.drops_section5.metrics.loss_rel_err_eq27_max"``:
attributes, and names in the ``cases`` mapping) and raises :class:`Missing` where the run lacks a
part (``None``, or a case that did not run); a renamed field is an ``AttributeError``, never a
quiet "not run". The functions below derive a criterion's metric from what the path gives (a
ratio of two metrics, a median over a table, one value per leg share or robot); each names the
quantity it computes.

One place here chooses which of MuJoCo's impact energies hypothesis 2's criterion compares Eq. 27
with: :data:`HYP2_MUJOCO_LOSS` (and :data:`HYP2_WINDOW`, the window it is taken over).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

__all__ = [
    "Missing",
    "resolve",
    "HYP2_MUJOCO_LOSS",
    "HYP2_WINDOW",
    "hyp2_window_ms",
    "trail_share",
    "hyp2_servo_loss_error",
    "leg_share_miss",
    "causal_skill_median",
    "causal_cells",
    "humanoid_errors",
    "turn_eq29_error",
    "HEAVY_LEG_SHARE",
    "ARENA_METRIC",
    "arena_cell",
    "alip_lip_separation",
]


class Missing(Exception):
    """A part the claim reads is not in this run (not run, failed, or too short to compare)."""


def _why(results, key: str) -> str:
    err = results.failed.get(key)
    return f"section `{key}` failed: {err}" if err else f"section `{key}` not run"


def resolve(results, path: str):
    """The object at ``path`` in ``results``: each dotted segment an attribute, or a key of a
    mapping (``cases``). A part the run does not have raises :class:`Missing` (saying why: not
    run, or failed with its error); a field that does not exist raises ``AttributeError``."""
    obj, walked = results, []
    for seg in path.split("."):
        if isinstance(obj, Mapping):
            if seg not in obj:
                raise Missing(_why(results, seg))
            obj = obj[seg]
        else:
            obj = getattr(obj, seg)
        walked.append(seg)
        if obj is None:
            key = walked[0]
            raise Missing(_why(results, key) if len(walked) == 1 else f"`{'.'.join(walked)}` is "
                          "not in this run (too short to compare)")  # fmt: skip
    return obj


# ----------------------------------------------------------------------------------------------
# Hypothesis 2: which of MuJoCo's impact energies Eq. 27 is compared with. THE ONE PLACE.
# ----------------------------------------------------------------------------------------------

#: The column of the humanoid drop's per-impact table (``CaseResult.impacts``) with the MuJoCo
#: energy that hypothesis 2's criterion compares Eq. 27's predicted loss with: the striking foot's
#: contact dissipation from the impact energy ledger (:mod:`mujoco_models.energy`: the work of
#: that foot's contact forces, sign taken off, from the last state before the contact over the
#: window :data:`HYP2_WINDOW`). Were the joints locked through the impact, the contact would
#: dissipate what Eq. 27 predicts. Not the drop of ``KE + PE`` over the post window
#: (``energy_lost_measured_J``): with servo-held joints that also holds the servos' work, which is
#: no part of the impact Eq. 27 models.
HYP2_MUJOCO_LOSS = "contact_dissipation_J"
#: The column stating the window of :data:`HYP2_MUJOCO_LOSS` (ms): from the last state before the
#: contact to the first minimum of the striking foot's normal force after its peak.
HYP2_WINDOW = "contact_window_ms"


def hyp2_servo_loss_error(case) -> float:
    """Largest ``|Eq. 27's loss / MuJoCo's loss - 1|`` over the servo-held drops of a
    ``humanoid_drop`` case (MuJoCo's loss: the column :data:`HYP2_MUJOCO_LOSS`)."""
    df = case.impacts
    if df is None or "joints" not in df:
        raise Missing(f"case `{case.name}` has no per-impact table with joint modes")
    for col, name in ((HYP2_MUJOCO_LOSS, "HYP2_MUJOCO_LOSS"), (HYP2_WINDOW, "HYP2_WINDOW")):
        if col not in df:
            raise KeyError(f"hypothesis 2 reads column {col!r} ({name}), not in the per-impact "
                           f"table: {list(df.columns)}")  # fmt: skip
    servo = df[df["joints"] != "weld"]
    if not len(servo):
        raise Missing(f"case `{case.name}` has no servo-held drop")
    mj = servo[HYP2_MUJOCO_LOSS].abs().to_numpy(float)
    eq27 = servo["energy_lost_eq27_J"].to_numpy(float)
    return float(np.max(np.abs(eq27 / mj - 1.0)))


def hyp2_window_ms(case) -> tuple[float, float]:
    """The shortest and longest window (ms) of :data:`HYP2_MUJOCO_LOSS` over a humanoid drop's
    impacts (both joint modes)."""
    df = case.impacts
    if df is None or HYP2_WINDOW not in df:
        raise Missing(f"case `{case.name}` states no window of its contact dissipation")
    w = df[HYP2_WINDOW].to_numpy(float)
    return float(np.nanmin(w)), float(np.nanmax(w))


# ----------------------------------------------------------------------------------------------
# derived metrics
# ----------------------------------------------------------------------------------------------


def trail_share(m) -> float:
    """Theorem 1: the largest distance between the two contact trails over the length of
    MuJoCo's trail (a roll's :class:`~validation.experiments.measure.roll_compare.RollMetrics`)."""
    return float(m.trail_max_mm / m.trail_length_ref_mm)


def leg_share_miss(energy) -> dict[float, float]:
    """Hypothesis 5: ``|Eq. 27's relative error against MuJoCo's heel-strike contact
    dissipation|`` per leg share (the striking sole's, from the impact energy ledger over the
    window to its first normal-force minimum; the servos' work kept out of it) from the walking
    study's :class:`~validation.experiments.walking.study_result.ImpactEnergy` rows; ``nan`` at a
    share whose strikes have no ledger (the verdict then reads invalid data)."""
    if not energy:
        raise Missing("the walking study has no impact-energy rows")
    return {float(e.leg_mass_fraction): abs(float(e.eq27_contact_rel_err)) for e in energy}


def causal_cells(skill: pd.DataFrame) -> pd.DataFrame:
    """The causal one-step predictor's rows of a skill table: one per (case, metric) cell."""
    return skill[skill["predictor"].astype(str).str.startswith("causal")]


def causal_skill_median(skill: pd.DataFrame) -> float:
    """Median skill against persistence (``skill_same_foot``) over the causal predictor's
    (case, metric) cells; a cell without a skill (no step predicted) counts as no skill
    (``-inf``): failures are never left out."""
    cells = causal_cells(skill)
    if not len(cells):
        raise Missing("the walking study has no causal skill table")
    k = cells["skill_same_foot"].astype(float).to_numpy()
    return float(np.median(np.where(np.isfinite(k), k, -np.inf)))


#: The side-by-side table's row of each humanoid criterion.
HUMANOID_ROWS = {
    "trail_rms_mm": "trail_rms_mm",
    "step_time_ms": "step_time_ms",
    "eq29_deg": "Eq. 29 heading error max abs (deg)",
}


def humanoid_errors(quantity: str):
    """A reader of one error of the humanoids' reduced models, per robot (G1, and TALOS when it
    was compared), from the side-by-side table of
    :class:`~validation.experiments.walking.humanoid_results.HumanoidReduction` (``<robot>_model``)."""
    row_name = HUMANOID_ROWS[quantity]

    def read(side_by_side: pd.DataFrame) -> dict[str, float]:
        rows = side_by_side.set_index("metric")
        if row_name not in rows.index:
            raise KeyError(f"side-by-side table has no row {row_name!r}: {list(rows.index)}")
        row = rows.loc[row_name]
        out = {}
        for robot in ("g1", "talos"):
            col = f"{robot}_model"
            if col in row.index and row[col] == row[col]:
                out[robot.upper() if robot == "g1" else "TALOS"] = float(row[col])
        if "G1" not in out:
            raise Missing(f"G1's {quantity} is not in the side-by-side table")
        return out

    read.__name__ = f"humanoid_{quantity}"
    read.__doc__ = f"{quantity} of the reduced model, per robot"
    return read


def turn_eq29_error(tables) -> float:
    """Eq. 29's largest heading error against MuJoCo's on the walking study's turn (deg)."""
    g = tables.turn_geo
    if g is None or not len(g):
        raise Missing("the walking study has no turn")
    return float(g["err29_deg"].abs().max())


# ----------------------------------------------------------------------------------------------
# the arena's leaderboard
# ----------------------------------------------------------------------------------------------

#: The biped's leg share (of its mass) from which the arena's logs count as heavy-legged: the
#: heaviest share of the bundled logs (the humanoids' logs state no share and are not counted).
HEAVY_LEG_SHARE = 0.3
#: The arena metric the ALIP-against-LIP claim reads: the next CoM velocity (mm/s), one step ahead.
ARENA_METRIC = "vcom_next_mm_s"


def arena_cell(
    board: pd.DataFrame, model: str, metric: str, robot: str, case: str, leg_share
) -> pd.Series:
    """The one-step row of ``model`` and ``metric`` on (``robot``, ``case``, ``leg_share``; None:
    a humanoid's own legs) of an arena leaderboard.

    Raises:
        Missing: the leaderboard has no such row.
    """
    rows = board[(board["mode"] == "one-step") & (board["model"] == model)
                 & (board["metric"] == metric) & (board["robot"] == robot)
                 & (board["case"] == case)]  # fmt: skip
    share = rows["leg_share"].astype(float)
    rows = rows[share.isna()] if leg_share is None else rows[np.isclose(share, leg_share)]
    if not len(rows):
        raise Missing(f"the arena has no {model} row of {metric} on {robot} {case} "
                      f"(leg share {leg_share})")  # fmt: skip
    return rows.iloc[0]


def alip_lip_separation(board: pd.DataFrame) -> dict[str, float]:
    """ALIP against LIP on the next CoM velocity one step ahead (:data:`ARENA_METRIC`), per
    heavy-leg log group of the arena's leaderboard (the biped with legs at
    :data:`HEAVY_LEG_SHARE` of its mass or more; one value per case): LIP's 95 % interval's low
    end minus ALIP's high end (mm/s). Positive: ALIP's error is the smaller and the two intervals
    over the seeded repeats are disjoint. ``nan`` where either model failed a scored step (its
    error would average only the steps it struck) or did not predict the metric.

    Raises:
        Missing: the leaderboard has no heavy-leg biped rows.
    """
    one = board[(board["mode"] == "one-step") & (board["robot"] == "biped")
                & (board["metric"] == ARENA_METRIC)]  # fmt: skip
    share = one["leg_share"].astype(float)
    heavy = one[share >= HEAVY_LEG_SHARE - 1e-12]
    groups = sorted({(r.case, float(r.leg_share)) for r in heavy.itertuples()})
    if not groups:
        raise Missing(f"the arena has no biped log with legs at {100 * HEAVY_LEG_SHARE:g} % of "
                      "the mass or more")  # fmt: skip
    out = {}
    for case, sh in groups:
        alip = arena_cell(board, "alip", ARENA_METRIC, "biped", case, sh)
        lip = arena_cell(board, "lip", ARENA_METRIC, "biped", case, sh)
        ok = all(bool(r["predicted"]) and int(r["failures"]) == 0 for r in (alip, lip))
        out[f"{case}, legs {100 * sh:g} %"] = (
            float(lip["error_ci_low"]) - float(alip["error_ci_high"]) if ok else float("nan")
        )
    return out
