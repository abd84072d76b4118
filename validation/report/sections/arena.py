"""The reduced-model arena's section, built from its typed result
(:class:`validation.experiments.arena.result.ArenaResult`: every registered model scored on the
stored MuJoCo gait logs, no MuJoCo re-run).

It shows one table of the leaderboard (model x robot x case x metric: the one-step error, its
skill against same-foot persistence, both with their 95 % interval over the seeded repeats, and
the failure counts), the best model per robot and metric, the paper's models against the better
point-foot template, and one figure; its text states three measured answers, each computed
here from the leaderboard's rows:

- (a) does ALIP predict the next CoM velocity better than LIP with heavy legs: decided by the
  verdict row ``alip_heavy_legs``'s own criterion (:data:`validation.report.claims.CLAIMS`);
- (b) which model predicts MuJoCo best per robot and metric (:func:`best_table`);
- (c) does the paper's rolling foot beat the point-foot templates (:func:`paper_vs_templates`);
- (d) walking on its own from the first scored strike, how the error grows with the horizon and
  which models keep a skill over persistence's own closed loop (:func:`closed_loop_table`).

Ranking: a model that failed some scored steps of a cell (its error averages only the steps it
struck) ranks behind every model that failed none there, whatever its error; a model that does
not predict a metric is "not predicted", never ranked.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from ...experiments.arena.leaderboard import METRIC_NAMES, METRICS
from ...experiments.arena.result import ArenaResult
from ..claims import claim
from ..figures.arena import OVERVIEW_METRICS, fig_arena_overview, group_label
from ..figures.style import save
from ..numbers import num
from ..run_results import RunResults
from ..section import Section
from ..verdicts import decide

__all__ = [
    "section",
    "leaderboard_table",
    "best_table",
    "best_pivot",
    "paper_vs_templates",
    "closed_loop_table",
    "TEMPLATES",
]

#: the point-foot templates the paper's models are compared with
TEMPLATES = ("lip", "alip")
#: the verdict row the section answers question (a) with
CLAIM_KEY = "alip_heavy_legs"
_GROUP = ["robot", "case", "leg_share"]
_ORDER = [*OVERVIEW_METRICS, *(m for m in METRICS if m not in OVERVIEW_METRICS)]


def _pct(share) -> float:
    """A leg share (of the mass) in %, ``nan`` for a humanoid's own legs."""
    return math.nan if share is None or pd.isna(share) else 100 * float(share)


def _one_step(result: ArenaResult) -> pd.DataFrame:
    b = result.leaderboard
    if not len(b) or "mode" not in b:
        raise ValueError(f"the arena's leaderboard from {result.folder} has no rows")
    return b[b["mode"] == "one-step"].copy()


def leaderboard_table(result: ArenaResult) -> pd.DataFrame:
    """The leaderboard's one-step rows as the report shows them: per model, robot, case, leg
    share (%) and metric the error (mean over the seeded repeats) and its 95 % interval, the
    skill against persistence and its interval, the failed and scored steps, the repeats, and
    whether the model predicts the metric; ordered by metric (the figure's first), then robot,
    case and leg share, then rank (failures last)."""
    b = _one_step(result)
    b["metric_order"] = b["metric"].map({m: i for i, m in enumerate(_ORDER)})
    b["failed_any"] = b["failures"] > 0
    b = b.sort_values(["metric_order", "robot", "case", "leg_share", "predicted", "failed_any",
                       "error"], ascending=[True, True, True, True, False, True, True],
                      na_position="last")  # fmt: skip
    out = pd.DataFrame({
        "model": b["model"], "label": b["label"], "robot": b["robot"], "case": b["case"],
        "leg_share_pct": b["leg_share"].map(_pct), "metric": b["metric"],
        "unit": b["unit"], "predicted": b["predicted"].astype(bool), "error": b["error"],
        "error_ci_low": b["error_ci_low"], "error_ci_high": b["error_ci_high"],
        "skill_vs_persistence": b["skill_vs_persistence"], "skill_ci_low": b["skill_ci_low"],
        "skill_ci_high": b["skill_ci_high"], "failed_steps": b["failures"],
        "scored_steps": b["scored_steps"], "repeats": b["repeats"],
    })  # fmt: skip
    return out.reset_index(drop=True)


def _ranked(g: pd.DataFrame) -> pd.DataFrame:
    """The predicted rows of one cell with an error, best first (failures last)."""
    g = g[g["predicted"].astype(bool) & g["error"].notna()]
    return g.assign(_f=g["failures"] > 0).sort_values(["_f", "error"]).drop(columns="_f")


def _disjoint_below(a, b) -> bool:
    """``a``'s 95 % interval lies wholly below ``b``'s."""
    return bool(a["error_ci_high"] < b["error_ci_low"])


def _cells(b: pd.DataFrame):
    """``(robot, case, leg share, metric, rows)`` per leaderboard cell, in the table's order."""
    keys = b[[*_GROUP, "metric"]].drop_duplicates()
    keys = keys.assign(o=keys["metric"].map({m: i for i, m in enumerate(_ORDER)}))
    for k in keys.sort_values(["o", *_GROUP]).itertuples():
        g = b[(b["robot"] == k.robot) & (b["case"] == k.case) & (b["metric"] == k.metric)]
        sh = g["leg_share"].astype(float)
        g = g[sh.isna()] if pd.isna(k.leg_share) else g[(sh - float(k.leg_share)).abs() < 1e-12]
        yield k.robot, k.case, k.leg_share, k.metric, g


def best_table(result: ArenaResult) -> pd.DataFrame:
    """Per robot, case, leg share and metric: the best model (lowest one-step error among the
    models that failed no scored step there; if every model failed some, the lowest), its
    error and interval, the runner-up, and whether the best model's interval lies wholly below
    the runner-up's (``separated``)."""
    rows = []
    for robot, case, share, metric, g in _cells(_one_step(result)):
        r = _ranked(g)
        if not len(r):
            continue
        best = r.iloc[0]
        second = r.iloc[1] if len(r) > 1 else None
        rows.append({
            "robot": robot, "case": case, "leg_share_pct": _pct(share),
            "metric": metric, "unit": best["unit"], "best": best["model"],
            "best_label": best["label"], "error": best["error"],
            "error_ci_low": best["error_ci_low"], "error_ci_high": best["error_ci_high"],
            "best_failed_steps": best["failures"],
            "runner_up": second["model"] if second is not None else "",
            "runner_up_error": second["error"] if second is not None else math.nan,
            "separated": bool(second is not None and _disjoint_below(best, second)),
        })  # fmt: skip
    return pd.DataFrame(rows)


def best_pivot(best: pd.DataFrame) -> pd.DataFrame:
    """:func:`best_table` as the report shows it: one row per metric (its unit in the name), one
    column per robot, case and legs, each cell the best model and its error (``=``: not
    separated from the runner-up by the intervals)."""
    if not len(best):
        return pd.DataFrame()
    cell = [f"{r.best} {num(r.error, '', 3)}" + ("" if r.separated else f" (= {r.runner_up})")
            for r in best.itertuples()]  # fmt: skip
    wide = best.assign(where=[_where(r) for r in best.itertuples()], cell=cell)
    out = wide.pivot(index="metric", columns="where", values="cell")
    out = out.reindex([m for m in _ORDER if m in out.index])
    out = out[list(dict.fromkeys(wide["where"]))]
    return out.reset_index().rename(columns={"metric": "metric (unit in its name)"})


def paper_vs_templates(result: ArenaResult) -> pd.DataFrame:
    """Per paper model (every model named ``paper...``), robot, case, leg share and metric that
    it and a point-foot template (:data:`TEMPLATES`) both predict: its error against the better
    template's there (the lower error of those that failed no step), their ratio
    (``template_over_paper``) and ``outcome``: ``better`` (the paper model's 95 % interval wholly
    below the template's), ``worse`` (wholly above), ``overlap``, or ``failed`` (the paper model
    failed scored steps there: its error is no comparison)."""
    b = _one_step(result)
    papers = [m for m in dict.fromkeys(b["model"]) if str(m).startswith("paper")]
    rows = []
    for robot, case, share, metric, g in _cells(b):
        t = _ranked(g[g["model"].isin(TEMPLATES)])
        if not len(t):
            continue
        tb = t.iloc[0]
        for p in papers:
            pr = g[(g["model"] == p) & g["predicted"].astype(bool) & g["error"].notna()]
            if not len(pr):
                continue
            pr = pr.iloc[0]
            if pr["failures"] > 0:
                outcome = "failed"
            elif _disjoint_below(pr, tb):
                outcome = "better"
            elif _disjoint_below(tb, pr):
                outcome = "worse"
            else:
                outcome = "overlap"
            rows.append({
                "model": p, "label": pr["label"], "robot": robot, "case": case,
                "leg_share_pct": _pct(share), "metric": metric, "unit": pr["unit"],
                "error": pr["error"], "template": tb["model"], "template_error": tb["error"],
                "template_over_paper": tb["error"] / pr["error"] if pr["error"] > 0 else math.nan,
                "failed_steps": pr["failures"], "outcome": outcome,
            })  # fmt: skip
    return pd.DataFrame(rows)


def closed_loop_table(result: ArenaResult, metrics=OVERVIEW_METRICS) -> pd.DataFrame:
    """The closed loops (every model that walks on its own from the first scored strike) per
    robot, case, leg share, metric and model: one column per horizon ``h`` (the h-th step), each
    the error (mean over the seeded repeats) and, in brackets, the skill against persistence's
    own closed loop; ``failed``: the failed (or not reached) of scored steps over every horizon.
    Empty without closed-loop rows."""
    b = result.leaderboard
    c = b[(b["mode"] == "closed-loop") & b["metric"].isin(metrics)] if "mode" in b else b
    if not len(c):
        return pd.DataFrame()
    c = c.assign(where=[_where(r) for r in c.assign(leg_share_pct=c["leg_share"].map(_pct))
                        .itertuples()])  # fmt: skip
    rows = []
    for (where, metric, model), g in c.groupby(["where", "metric", "model"], sort=False):
        row = {"where": where, "metric": metric, "model": model}
        for r in g.sort_values("horizon").itertuples():
            sk = "" if pd.isna(r.skill_vs_persistence) else f" [{r.skill_vs_persistence:+.2f}]"
            row[f"h={int(r.horizon)}"] = f"{num(r.error, '', 3)}{sk}"
        row["failed"] = f"{int(g['failures'].sum())} of {int(g['scored_steps'].sum())}"
        rows.append(row)
    out = pd.DataFrame(rows)
    out["_o"] = out["metric"].map({m: i for i, m in enumerate(_ORDER)})
    return out.sort_values(["_o", "where"], kind="stable").drop(columns="_o").reset_index(drop=True)


# ----------------------------------------------------------------------------------------------
# the answers, in words
# ----------------------------------------------------------------------------------------------


def _ci(row, unit: str) -> str:
    return (f"{num(row['error'], unit, 3)} [{num(row['error_ci_low'], '', 3)}, "
            f"{num(row['error_ci_high'], '', 3)}]")  # fmt: skip


def _answer_a(result: ArenaResult) -> str:
    """Question (a): the verdict row's own decision (criterion and guards) on this result."""
    cl = claim(CLAIM_KEY)
    v = decide(cl, RunResults(arena=result))
    return (
        f"**(a) {cl.claim}: {v.status}** (verdict row `{CLAIM_KEY}`, its criterion declared in "
        f"`validation/report/claims.py`). {v.text[0].upper()}{v.text[1:]}."
    )


def _where(r) -> str:
    """A table row's robot, case and legs in words (``leg_share_pct``: None for a humanoid)."""
    get = r.get if isinstance(r, pd.Series) else lambda k: getattr(r, k)
    pct = get("leg_share_pct")
    return group_label(get("robot"), get("case"), None if pd.isna(pct) else pct / 100)


def _answer_b(best: pd.DataFrame) -> str:
    if not len(best):
        return "**(b) Best model per robot and metric:** no model predicted any metric."
    parts = []
    for _key, g in best.groupby(["robot", "case", "leg_share_pct"], dropna=False, sort=False):
        counts = g["best"].value_counts()
        wins = ", ".join(f"{m} on {n}" for m, n in counts.items())
        unresolved = int((~g["separated"]).sum())
        parts.append(f"{_where(g.iloc[0])}, best of {len(g)} metrics: {wins}"
                     + (f" ({unresolved} not separated from the runner-up by the intervals)"
                        if unresolved else ""))  # fmt: skip
    vc = best[best["metric"] == "vcom_next_mm_s"]
    vtext = "; ".join(f"{_where(r)} {r.best} {num(r.error, r.unit, 3)}"
                      for r in vc.itertuples())  # fmt: skip
    return ("**(b) Best model per robot and metric** (lowest one-step error among the models "
            "that failed no scored step; table below): " + "; ".join(parts) + "."
            + (f" On the next CoM velocity: {vtext}." if vtext else ""))  # fmt: skip


def _answer_c(cmp: pd.DataFrame) -> str:
    if not len(cmp):
        return (
            "**(c) The paper's rolling foot against the point-foot templates:** no cell "
            "where both predict."
        )
    parts = []
    for label, g in cmp.groupby("model", sort=False):
        n = g["outcome"].value_counts()
        s = (
            f"{label}: better in {n.get('better', 0)} of {len(g)} (robot, case, metric) "
            f"cells, worse in {n.get('worse', 0)}, overlapping in {n.get('overlap', 0)}"
            + (f", failed steps in {n['failed']}" if n.get("failed", 0) else "")
        )
        for metric in ("vcom_next_mm_s", "landing_mm"):
            r = g.loc[g["metric"] == metric, "template_over_paper"].dropna()
            if len(r):
                s += (
                    f"; the better template's error over the paper model's on the "
                    f"{METRIC_NAMES[metric]}: {num(r.min(), '', 2)} to {num(r.max(), '', 2)}"
                )
        parts.append(s)
    return ("**(c) The paper's rolling foot against the point-foot templates** (each paper "
            "model against the better of LIP and ALIP in every cell both predict; better / worse: "
            "disjoint 95 % intervals): " + "; ".join(parts) + ".")  # fmt: skip


def _answer_d(result: ArenaResult) -> str:
    """Question (d): at the last horizon, which models keep a skill over persistence's closed
    loop (interval wholly above 0) and which fail steps, counted over the cells."""
    b = result.leaderboard
    c = b[(b["mode"] == "closed-loop")] if "mode" in b else b
    if not len(c):
        return ("**(d) Walking on its own:** not measured (the leaderboard has no closed-loop "
                "rows).")  # fmt: skip
    H = int(c["horizon"].max())
    last = c[(c["horizon"] == H) & (c["model"] != result.reference)]
    parts = []
    for model, g in last.groupby("model", sort=False):
        cells = len(g)
        above = int((g["skill_ci_low"] > 0).sum())
        below = int((g["skill_ci_high"] < 0).sum())
        failed = int((g["failures"] > 0).sum())
        parts.append(f"{model} keeps a skill in {above} of {cells} (robot, case, metric) cells, "
                     f"loses to it in {below}" + (f", fails steps in {failed}" if failed else ""))
    return (f"**(d) Walking on its own** (each closed-loop model from the first scored strike, "
            f"reading nothing after it, up to {H} steps; skill against persistence walking on "
            f"its own from the same strike, table below): at step {H}, " + "; ".join(parts)
            + ".")  # fmt: skip


def _failures_text(b: pd.DataFrame) -> str:
    f = b[b["failures"] > 0].drop_duplicates(["model", *_GROUP])
    if not len(f):
        return "No model failed a scored step (every prediction ended at a strike)."
    items = [f"{r.model} {int(r.failures)} of {int(r.scored_steps)} on "
             f"{group_label(r.robot, r.case, None if pd.isna(r.leg_share) else r.leg_share)}"
             for r in f.itertuples()]  # fmt: skip
    return (
        "Failed scored steps (a prediction that did not end at a strike; its errors there "
        "are missing, and the model ranks behind every model that failed none in that "
        "cell): " + "; ".join(items) + "."
    )


def section(result: ArenaResult, fig_dir: Path | str | None = None) -> Section:
    """The arena's section from its result; the figure is drawn into ``fig_dir`` (None: no
    figure)."""
    b = _one_step(result)
    board, best, cmp = leaderboard_table(result), best_table(result), paper_vs_templates(result)
    repeats = sorted({int(x) for x in b["repeats"]})
    models = [
        f"`{m}` ({lab})" for m, lab in dict.fromkeys(zip(b["model"], b["label"], strict=True))
    ]
    text = "\n\n".join([
        (f"Every registered reduced model ({', '.join(models)}) scored on the {result.logs} "
         f"stored MuJoCo gait logs of `{Path(result.folder).name}/` (no MuJoCo re-run; "
         f"`testbed arena`, `docs/arena.md`): for each scored step the model sees MuJoCo's "
         "state at heel strike k only and predicts the step to strike k + 1. Per log the error "
         "is the mean over the scored steps, then the mean over the seeded repeats "
         f"({' or '.join(map(str, repeats))} per robot and case) with its 95 % percentile "
         f"bootstrap interval; skill = 1 - error / error of {result.reference} (same foot, "
         "previous step) with its interval. Failed steps are counted beside every error, never "
         "folded into it; a metric a model does not predict is marked not predicted."),
        _answer_a(result),
        _answer_b(best),
        _answer_c(cmp),
        _answer_d(result),
        _failures_text(b),
    ])  # fmt: skip
    sec = Section("arena", "Reduced-model arena: every registered model on the stored MuJoCo "
                  "gait logs", text=text)  # fmt: skip
    sec.tables = [
        ("The leaderboard: one-step error per model, robot, case, leg share and metric, mean "
         "over the seeded repeats with its 95 % interval, skill against persistence with its "
         "interval, failed of scored steps (unit: the row's)", board),
        ("(b) The best model per robot, case and metric: its one-step error, mean over the "
         "seeded repeats (models with failed steps ranked last; '= model': its interval not "
         "wholly below that runner-up's)", best_pivot(best)),
        ("(c) The paper's models against the better point-foot template (LIP, ALIP), per cell "
         "both predict; template_over_paper: the template's error over the paper model's", cmp),
    ]  # fmt: skip
    closed = closed_loop_table(result)
    if len(closed):
        sec.tables.append((
            "(d) Walking on its own from the first scored strike: the error at the h-th step, "
            "mean over the seeded repeats, and in brackets the skill against persistence "
            "walking on its own from the same strike (unit: the metric's)", closed))  # fmt: skip
    sec.checks = list(result.checks)
    if fig_dir is not None:
        from ...limits import output_file

        Path(fig_dir).mkdir(parents=True, exist_ok=True)
        metrics = [m for m in OVERVIEW_METRICS if m in set(b["metric"])]
        fig = fig_arena_overview(result, metrics)
        path = save(fig, output_file(fig_dir, "arena_leaderboard.png", "figure folder"))
        sec.figures.append(
            (
                "The arena: each model's one-step error of the next CoM velocity, the landing point "
                "and the step time on every robot and case (log scale; bars: 95 % interval over the "
                "seeded repeats; hollow: the model failed some scored steps there)",
                path,
            )
        )
    return sec
