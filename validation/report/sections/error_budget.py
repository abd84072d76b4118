"""The error budget section: which of the paper's five hypotheses costs the reduced model most,
per prediction metric, on the MuJoCo biped (the stored ``error_budget`` study, read and analysed,
never walked here: :func:`validation.experiments.studies.stored_budget.stored_budget`), the
residual with all five made true against its bound declared in the study file, and whether each
switch did what it says (its probe read from MuJoCo's state)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ...experiments.studies.stored_budget import StoredBudget
from ...results import Check
from ..figures.error_budget import HYPOTHESIS_WORDS, METRIC_WORDS, budget_figure
from ..figures.style import save
from ..section import Section

__all__ = ["section", "budget_text", "regression_checks"]

TITLE = "Error budget: which hypothesis breaks the model (Section IV's five, ablated in MuJoCo)"


def regression_checks(sb: StoredBudget) -> list[Check]:
    """The section's checks: every all-true residual within its declared bound and every switch's
    probe within its declared margin: the budget's ``checks``. (Its ``coverage``, a corner whose
    every repeat fell, is a finding of the study, stated in the text and its table, not a
    regression of the testbed.)"""
    if sb.budget is None:
        return []
    return list(sb.budget.checks)


def budget_text(sb: StoredBudget) -> str:
    """The section's prose, every number read from the budget's tables."""
    if sb.budget is None:
        return (
            "Not run: no fresh stored table of the error_budget study "
            f"({sb.missing}). Run `testbed study error_budget` (96 walks) or "
            "`testbed study error_budget --size two_repeats` (64), then the report."
        )
    b = sb.budget
    sh, res = b.shapley, b.residual.set_index("metric")
    parts = []
    for m in dict.fromkeys(sh["metric"]):
        g = sh[sh["metric"] == m].set_index("hypothesis")
        top = g["phi"].idxmax()
        r = res.loc[m]
        over = np.isfinite(r["bound"]) and r["e_all"] > r["bound"]
        parts.append(
            f"{METRIC_WORDS.get(m, m)}: {r['e_none']:.3g} with every hypothesis false, hypothesis "
            f"{HYPOTHESIS_WORDS[top]} explains {g.loc[top, 'phi']:.3g} "
            f"[{g.loc[top, 'lo']:.3g}, {g.loc[top, 'hi']:.3g}] "
            f"({100 * g.loc[top, 'share']:.0f} %); left with all five true {r['e_all']:.3g} "
            f"[{r['lo']:.3g}, {r['hi']:.3g}]"
            + (f", over its bound {r['bound']:g}" if over else
               f" (bound {r['bound']:g})" if np.isfinite(r["bound"]) else "")  # fmt: skip
        )
    unexplained = [METRIC_WORDS.get(m, m) for m in res.index
                   if res.loc[m, "e_all"] >= res.loc[m, "e_none"]]  # fmt: skip
    fell = b.corners[b.corners["imputed"]] if len(b.corners) else b.corners
    fell_txt = ""
    if len(fell):
        names = sorted({"+".join(f"H{i + 1}" for i, c in enumerate(k) if c == "1") or "none"
                        for k in fell["corner"]})  # fmt: skip
        fell_txt = (
            f" Corners where every repeat fell (imputed for the attribution from the main "
            f"effects and two-factor interactions): {', '.join(names)}."
        )
    sw = b.switches
    bad = sw[~(sw["ratio"] <= sw["margin"])]
    per = round(sb.walks / max(1, len(b.corners["corner"].unique()) if len(b.corners) else 1))
    return (
        f"The full 2^5 factorial of the five hypotheses' switches on the MuJoCo biped "
        f"(size {sb.size}: {sb.walks} walks, stored table `{sb.path.name}` at commit "
        f"{str(sb.meta.get('git_commit', 'unknown'))[:12]}); the reduced model (push-off left "
        "out) predicts every walk's steps from MuJoCo's state at each strike. e(none) = "
        "H1 + ... + H5 + e(all), each H the hypothesis's Shapley value of the error removed, "
        "95 % bootstrap intervals over the repeats"
        + (f" ({per} repeats a corner: the intervals resample {per} values per corner and "
           "understate the uncertainty; read them for the sign)" if per < 10 else "")  # fmt: skip
        + ". " + "; ".join(parts) + ". "
        + (f"Not explained by the five (their all-true residual is at least the realistic "
           f"walker's error): {', '.join(unexplained)}. " if unexplained else "")
        + (f"Every switch moved its probe within its declared margin ({len(sw)} probes)."
           if not len(bad) else
           f"Switches that did not do what they say: {', '.join(bad['probe'])}.")  # fmt: skip
        + fell_txt
    )


def section(sb: StoredBudget, fig_dir: Path | None) -> Section:
    sec = Section("error_budget", TITLE, budget_text(sb), checks=regression_checks(sb))
    if sb.budget is None:
        return sec
    b = sb.budget
    sec.tables += [
        ("Shapley value of each hypothesis per metric (phi, its 95 % interval, share of the "
         "realistic walker's error)", b.shapley),
        ("Residual with all five hypotheses true, against its bound declared in the study file",
         b.residual),
        ("Each switch's probe (MuJoCo's state) with the switch off and on, and its declared "
         "margin on the ratio", b.switches),
        ("Main effects and two-factor interactions (the factorial's contrasts)", b.effects),
        ("The study's own checks (with every corner walked)",
         pd.DataFrame([c.as_row() for c in b.all_checks])),
    ]  # fmt: skip
    if fig_dir is not None and len(b.shapley):
        path = save(budget_figure(b.shapley, b.residual), Path(fig_dir) / "error_budget.png",
                    tight=False)  # fmt: skip
        sec.figures.append(
            ("Share of the reduced model's error each hypothesis explains (Shapley values over "
             "the 2^5 factorial of switches, 95 % bootstrap intervals) and the residual with all "
             "five true; red ticks: the residual's bound declared before the run", path)
        )  # fmt: skip
    return sec
