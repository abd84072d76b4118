"""The arena's leaderboard: every model scored on every stored gait log
(:mod:`validation.experiments.arena.logs`), model x robot x case x metric.

Truth is MuJoCo's, read from the log's rows (never from a model): step ``k``'s quantities at
strike ``k + 1`` are row ``k + 1``'s pre-strike CoM, CoM velocity (``P_world`` linear over the
mass), contact point and the momentum about row ``k``'s contact, ``L_p = L_O - p x m v``; its
post-impact quantities and energy are row ``k``'s measurements 3 ms after the strike. Errors are
norms (frame-free), the heading's the wrapped angle difference.

Per log, a model's error of a metric is its mean over the scored steps where it struck and
predicted the metric; its skill is ``1 - e_model / e_persistence`` on the steps both predicted.
Across the seeded repeats of a (robot, case, leg share), the leaderboard gives the mean over
repeats and a 95 % percentile bootstrap interval of that mean (``scipy.stats.bootstrap``, over
the repeats; ``NaN`` with fewer than two). ``failures``: scored steps the model did not end at a
strike (its errors there are missing, never averaged as successes); a metric the model never
predicts is ``predicted = False`` (shown as "not predicted").

Closed-loop models (:class:`~reduced_model.models.protocol.ClosedLoopModel`) also walk on their
own from the first scored strike (``mode`` "closed-loop", ``horizon`` h: the error at the h-th
step); their skill is against the reference's own closed loop at the same step (persistence's:
the last two steps before the start repeated, each placed where the previous one landed), so
both read only what was known at the start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from reduced_model.models.protocol import ClosedLoopModel, ReducedWalkingModel

from .logs import GaitLog

__all__ = [
    "METRICS",
    "METRIC_NAMES",
    "REFERENCE",
    "step_errors",
    "closed_loop_errors",
    "leaderboard",
    "Claim",
    "CLAIMS",
    "decide",
]

#: the model every skill is against
REFERENCE = "persistence"

#: metric -> (StepPrediction field, unit, scale from SI to the unit)
METRICS = {
    "step_time_ms": ("step_time_s", "ms", 1e3),
    "landing_mm": ("landing_xy_m", "mm", 1e3),
    "com_next_mm": ("com_next_m", "mm", 1e3),
    "vcom_next_mm_s": ("vcom_next_m_s", "mm/s", 1e3),
    "L_stance_next_g_m2_s": ("L_stance_next_xy", "g m^2/s", 1e3),
    "heading_mrad": ("heading_rad", "mrad", 1e3),
    "vcom_post_mm_s": ("vcom_post_m_s", "mm/s", 1e3),
    "w_post_mrad_s": ("w_post_rad_s", "mrad/s", 1e3),
    "L_contact_post_g_m2_s": ("L_contact_post", "g m^2/s", 1e3),
    "energy_lost_mJ": ("energy_lost_J", "mJ", 1e3),
}

#: metric -> what it measures, in words (the report's axes and text)
METRIC_NAMES = {
    "step_time_ms": "step time",
    "landing_mm": "landing point of the swing foot",
    "com_next_mm": "CoM position before the next strike",
    "vcom_next_mm_s": "CoM velocity before the next strike",
    "L_stance_next_g_m2_s": "angular momentum about the stance contact before the next strike",
    "heading_mrad": "walking direction over the step",
    "vcom_post_mm_s": "CoM velocity 3 ms after the strike",
    "w_post_mrad_s": "stance shank's angular velocity 3 ms after the strike",
    "L_contact_post_g_m2_s": "angular momentum about the new contact 3 ms after the strike",
    "energy_lost_mJ": "energy lost at the strike",
}


def _truth(log: GaitLog) -> dict[int, dict]:
    """MuJoCo's quantities of every scored step (module docstring), SI, world."""
    t = log.table.set_index("step")
    out = {}
    for k in log.scored_steps:
        a, b = t.loc[k], t.loc[k + 1]
        Pb = np.asarray(b["P_world"], float)
        p = np.asarray(a["contact_m"], float)
        d = np.asarray(b["com_m"], float) - np.asarray(a["com_m"], float)
        out[k] = {
            "step_time_s": float(a["t_end_s"] - a["t_strike_s"]),
            "landing_xy_m": np.asarray(b["contact_m"], float)[:2],
            "com_next_m": np.asarray(b["com_m"], float),
            "vcom_next_m_s": Pb[3:] / float(b["mass_kg"]),
            "L_stance_next_xy": (Pb[:3] - np.cross(p, Pb[3:]))[:2],
            "heading_rad": math.atan2(float(d[1]), float(d[0])),
            "vcom_post_m_s": np.asarray(a["vcom_post_m_s"], float),
            "w_post_rad_s": np.asarray(a["w_post_rad_s"], float),
            "L_contact_post": np.asarray(a["L_contact_post"], float),
            "energy_lost_J": float(a["energy_lost_J"]),
        }
    return out


def _error(field: str, pred, meas) -> float:
    if field == "heading_rad":
        return abs(math.remainder(float(pred) - float(meas), math.tau))
    return float(np.linalg.norm(np.asarray(pred, float) - np.asarray(meas, float)))


def _rows(log: GaitLog, model, preds, truth, prefix="", horizon=None) -> list[dict]:
    rows = []
    for h, p in enumerate(preds, start=1):
        meas = truth.get(p.index)
        if meas is None:
            continue
        row = {
            "log_id": log.log_id,
            "robot": log.entry["robot"],
            "case": log.entry["case"],
            "leg_share": log.entry["leg_share"],
            "seed": log.entry["seed"],
            "model": model.name,
            "label": model.label,
            "step": p.index,
            "status": p.status,
            "failed": not p.struck,
        }
        if horizon is not None:
            row["horizon"] = h
        for metric, (field, _unit, scale) in METRICS.items():
            v = getattr(p, field)
            ok = p.struck and v is not None
            row[f"{prefix}{metric}"] = scale * _error(field, v, meas[field]) if ok else math.nan
            row[f"{prefix}{metric}:predicted"] = v is not None
        rows.append(row)
    return rows


def step_errors(log: GaitLog, model: ReducedWalkingModel) -> pd.DataFrame:
    """One row per scored step of ``log``: ``model``'s causal one-step errors per metric (``NaN``
    where it failed or does not predict), its status, and ``<metric>:predicted``."""
    truth = _truth(log)
    preds = model.predict_steps(log.cached_inputs(), list(truth))
    return pd.DataFrame(_rows(log, model, preds, truth))


def closed_loop_errors(log: GaitLog, model: ClosedLoopModel, n_steps: int) -> pd.DataFrame:
    """``model``'s closed loop from the first scored strike for ``n_steps`` steps: one row per
    step it predicted, ``horizon`` 1, 2, ...; steps it did not reach are failed rows."""
    truth = _truth(log)
    ks = sorted(truth)[:n_steps]
    if not ks:
        return pd.DataFrame()
    run = model.closed_loop(log.cached_inputs(), ks[0], len(ks))
    rows = _rows(log, model, list(run.steps), truth, horizon=True)
    for i, r in enumerate(rows, start=1):
        r["horizon"] = i
    reached = {r["step"] for r in rows}
    for h, k in enumerate(ks, start=1):
        if k not in reached:
            rows.append({
                "log_id": log.log_id, "robot": log.entry["robot"], "case": log.entry["case"],
                "leg_share": log.entry["leg_share"], "seed": log.entry["seed"],
                "model": model.name, "label": model.label, "step": k, "horizon": h,
                "status": f"not reached: {run.status}", "failed": True,
                **{m: math.nan for m in METRICS},
                **{f"{m}:predicted": True for m in METRICS},
            })  # fmt: skip
    return pd.DataFrame(rows)


def _interval(x: np.ndarray) -> tuple[float, float]:
    x = x[np.isfinite(x)]
    if len(x) < 2 or np.ptp(x) == 0:
        v = float(x[0]) if len(x) and np.ptp(x) == 0 else math.nan
        return (v, v) if len(x) >= 2 else (math.nan, math.nan)
    r = stats.bootstrap(
        (x,), np.mean, confidence_level=0.95, n_resamples=2000, method="percentile",
        random_state=np.random.default_rng(0),
    )  # fmt: skip
    return float(r.confidence_interval.low), float(r.confidence_interval.high)


def _summarise(errors: pd.DataFrame, ref: pd.DataFrame | None, metric: str) -> dict:
    """One leaderboard cell group: per-log means, skills, then across repeats."""
    per_log, skills = [], []
    for log_id, e in errors.groupby("log_id"):
        per_log.append(e[metric].mean())
        if ref is not None:
            r = ref[ref["log_id"] == log_id].set_index("step")[metric]
            m = e.set_index("step")[metric]
            both = m.notna() & r.reindex(m.index).notna()
            er = float(r.reindex(m.index)[both].mean()) if both.any() else math.nan
            skills.append(1.0 - float(m[both].mean()) / er if er > 0 else math.nan)
    per_log, skills = np.asarray(per_log, float), np.asarray(skills, float)
    lo, hi = _interval(per_log)
    slo, shi = _interval(skills) if len(skills) else (math.nan, math.nan)
    return {
        "repeats": int(errors["log_id"].nunique()),
        "steps": int(errors[metric].notna().sum()),
        "error": float(np.nanmean(per_log)) if np.isfinite(per_log).any() else math.nan,
        "error_ci_low": lo,
        "error_ci_high": hi,
        "skill_vs_persistence": (
            float(np.nanmean(skills)) if np.isfinite(skills).any() else math.nan
        ),
        "skill_ci_low": slo,
        "skill_ci_high": shi,
    }


def leaderboard(
    logs: list[GaitLog],
    models: list[ReducedWalkingModel],
    *,
    reference: ReducedWalkingModel,
    horizon: int = 0,
    progress=None,
) -> pd.DataFrame:
    """The leaderboard (module docstring): one row per model, robot, case, leg share and metric
    (and ``horizon`` step of a closed loop, when ``horizon > 0``)."""
    say = progress or (lambda msg: None)
    groups = ["robot", "case", "leg_share"]
    one, closed = [], []
    ref = pd.concat([step_errors(lg, reference) for lg in logs], ignore_index=True)
    walks = horizon > 0 and isinstance(reference, ClosedLoopModel)

    def closed_errors(model):
        return pd.concat([closed_loop_errors(lg, model, horizon) for lg in logs], ignore_index=True)

    ref_closed = closed_errors(reference) if walks else None
    for model in models:
        say(f"scoring {model.name}")
        e = ref if model.name == reference.name else pd.concat(
            [step_errors(lg, model) for lg in logs], ignore_index=True
        )  # fmt: skip
        one.append(e)
        if horizon > 0 and isinstance(model, ClosedLoopModel):
            same = walks and model.name == reference.name
            closed.append(ref_closed if same else closed_errors(model))
    rows = []
    for e in one:
        for key, g in e.groupby(["model", "label", *groups], dropna=False):
            r_g = _in_group(ref, dict(zip(groups, key[2:], strict=True)))
            n_steps = len(g)
            for metric, (_f, unit, _s) in METRICS.items():
                predicted = bool(g[f"{metric}:predicted"].any())
                row = dict(zip(["model", "label", *groups], key, strict=True))
                row.update(metric=metric, unit=unit, horizon=1, mode="one-step",
                           predicted=predicted, scored_steps=n_steps,
                           failures=int(g["failed"].sum()))  # fmt: skip
                row.update(_summarise(g, r_g if predicted else None, metric))
                rows.append(row)
    for e in closed:
        for key, g in e.groupby(["model", "label", *groups, "horizon"], dropna=False):
            r_g = None
            if ref_closed is not None:
                r_g = _in_group(ref_closed, dict(zip([*groups, "horizon"], key[2:], strict=True)))
            for metric, (_f, unit, _s) in METRICS.items():
                if not g[f"{metric}:predicted"].any():
                    continue
                row = dict(zip(["model", "label", *groups, "horizon"], key, strict=True))
                row.update(metric=metric, unit=unit, mode="closed-loop", predicted=True,
                           scored_steps=len(g), failures=int(g["failed"].sum()))  # fmt: skip
                row.update(_summarise(g, r_g, metric))
                rows.append(row)
    return pd.DataFrame(rows)


def _in_group(errors: pd.DataFrame, values: dict) -> pd.DataFrame:
    """The rows of ``errors`` whose columns hold ``values`` (a missing value matches a missing
    one: a humanoid's leg share)."""
    for col, val in values.items():
        errors = errors[errors[col] == val if pd.notna(val) else errors[col].isna()]
    return errors


@dataclass(frozen=True)
class Claim:
    """A claim the leaderboard tests, stated before it is read: ``better`` predicts ``metric``
    with a smaller error than ``worse`` on (``robot``, ``case``, ``leg_share``; ``None`` for a
    humanoid's own legs)."""

    statement: str
    better: str
    worse: str
    metric: str
    robot: str
    case: str
    leg_share: float | None


#: The arena's claims.
CLAIMS = (
    Claim("ALIP predicts the next CoM velocity better than LIP when legs are heavy",
          "alip", "lip", "vcom_next_mm_s", "biped", "steady", 0.3),
    Claim("The paper's rolling foot predicts the next CoM velocity better than the point-foot "
          "LIP", "paper_no_push_off", "lip", "vcom_next_mm_s", "biped", "steady", 0.3),
    Claim("The paper's rolling foot predicts the landing point better than the point-foot LIP "
          "after a push", "paper_no_push_off", "lip", "landing_mm", "biped", "push", 0.3),
    Claim("The paper's model predicts the step time after a push better than same-foot "
          "persistence", "paper_no_push_off", "persistence", "step_time_ms", "biped", "push",
          0.3),
)  # fmt: skip


def decide(board: pd.DataFrame, claim: Claim) -> dict:
    """The claim's verdict from the one-step rows of ``board``: ``"holds"`` when ``better``'s
    error is below ``worse``'s and their 95 % intervals are disjoint, ``"fails"`` when it is
    above with disjoint intervals, ``"undecided"`` when the intervals overlap, ``"not measured"``
    when either row is missing or not predicted."""
    rows = board[(board["mode"] == "one-step") & (board["metric"] == claim.metric)
                 & (board["robot"] == claim.robot) & (board["case"] == claim.case)]  # fmt: skip
    if claim.leg_share is None:
        rows = rows[rows["leg_share"].isna()]
    else:
        rows = rows[np.isclose(rows["leg_share"].astype(float), claim.leg_share)]
    by = {r["model"]: r for _, r in rows.iterrows() if r["predicted"]}
    out = {"statement": claim.statement, "metric": claim.metric, "case": claim.case,
           "robot": claim.robot, "leg_share": claim.leg_share}  # fmt: skip
    if claim.better not in by or claim.worse not in by:
        return {**out, "verdict": "not measured"}
    a, b = by[claim.better], by[claim.worse]
    out.update(better=claim.better, better_error=a["error"], worse=claim.worse,
               worse_error=b["error"])  # fmt: skip
    if a["error_ci_high"] < b["error_ci_low"]:
        return {**out, "verdict": "holds"}
    if a["error_ci_low"] > b["error_ci_high"]:
        return {**out, "verdict": "fails"}
    return {**out, "verdict": "undecided"}
