"""The error budget over the paper's five hypotheses: how much of the reduced model's error on the
MuJoCo biped each hypothesis explains (1: instantaneous double stance, 2: joints locked through
the impact, 3: rigid contact, 4: no slip, 5: negligible swing-leg inertia).

The study ``error_budget.toml`` walks every corner of the full 2^5 factorial of the switches of
:mod:`mujoco_models.hypotheses` (case kind ``ablation_walk``, point function
:func:`error_budget`), with seeded repeats (other start rates) at every corner. With ``e(S)`` the
mean error of a metric at the corner where the hypotheses in ``S`` are made true, the error the
realistic walker's model makes, ``e({})``, splits exactly into

    e({}) = sum_i phi_i + e(all)

``phi_i`` the Shapley value of hypothesis i for the error removed, ``v(S) = e({}) - e(S)``:
``phi_i = sum over S not containing i of |S|! (k - 1 - |S|)! / k! (e(S) - e(S + i))``, and
``e(all)`` the residual with every hypothesis true (what is left is the model or our
implementation). The factorial's effect contrasts give the interactions (an effect of a set A of
factors is ``2 / 2^k sum_x e(x) prod_{i in A} (2 x_i - 1)``: a main effect is the change of error
when hypothesis i is made true, averaged over the other factors).

Why hand-written Shapley values and not SALib: the design is the full factorial of binary
factors, where Shapley values and effect contrasts are exact linear functions of the 32 corner
means (a 5 x 32 weight matrix). SALib's Sobol indices need its own Saltelli sample of continuous
inputs, and a variance decomposition answers "which factor makes the error vary", not "how much of
the error each hypothesis costs". Being linear in the corner means, every number is bootstrapped
over repeats at once (each corner's repeats resampled with replacement, stratified by corner,
percentile intervals): cheap and exact.

A corner where every repeat fell has no error to attribute; up to ``impute_max`` such corners
are imputed from the others by least squares on the main effects and two-factor interactions
(:func:`imputation_weights`; the higher-order interactions taken as nil), and each still fails the
check "corners without a walked repeat".

The ``[budget]`` table of the study file states, before the run, the bound of the all-true
residual per metric and each switch's probe margin (:class:`BudgetSpec`); :func:`analyse`
returns the budget with its checks (:class:`ErrorBudget`).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from mujoco_models.hypotheses import HYPOTHESES
from mujoco_models.hypothesis_probes import PROBES
from validation.results import Check

from ..walking.ablation import CORNER_METRICS, ERROR_METRICS
from .points import point

__all__ = [
    "BudgetSpec",
    "ErrorBudget",
    "parse_budget_table",
    "error_budget",
    "shapley_weights",
    "effect_contrasts",
    "corner_matrix",
    "imputation_weights",
    "analyse",
]


@point("error_budget", metrics=CORNER_METRICS, kinds=("ablation_walk",))
def error_budget(case) -> dict:
    """One corner of the hypothesis ablation walked and scored: the reduced model's mean error per
    prediction metric and the switches' probes
    (:func:`validation.experiments.kinds.ablation_walk.corner_metrics`)."""
    from validation.experiments.kinds.ablation_walk import corner_metrics

    return corner_metrics(case.params)


@dataclass(frozen=True)
class BudgetSpec:
    """The ``[budget]`` table: ``residual`` (metric -> the largest all-true mean error allowed),
    ``switches`` (probe -> the largest ratio of its mean with the switch on to off), ``given``
    (probe -> the switches that must be on at the corners where that ratio is taken: a soft
    contact's creep is no slip the friction can remove, so hypothesis 4's probes are judged at
    rigid contact), the bootstrap's ``resamples``, ``level`` and ``seed``; ``impute_max``: how
    many corners whose every repeat fell may be imputed (:func:`imputation_weights`) for the
    attribution (each still fails the check "corners without a walked repeat")."""

    residual: dict
    switches: dict
    given: dict = dataclasses.field(default_factory=dict)
    resamples: int = 2000
    level: float = 0.95
    seed: int = 0
    impute_max: int = 0


def parse_budget_table(tab: dict, src: str) -> BudgetSpec:
    """Read and check a study file's ``[budget]`` table.

    Raises:
        ValueError: an unknown key, metric or probe, a bound that is not a positive number, a
            level outside (0, 1) or fewer than 100 resamples (each message names the field).
    """
    known = {"residual", "switches", "given", "resamples", "level", "seed", "impute_max"}
    extra = sorted(set(tab) - known)
    if extra:
        raise ValueError(f"{src}: unknown field(s) {extra} in [budget]; valid: {sorted(known)}")
    for name, table, valid in (("residual", tab.get("residual", {}), ERROR_METRICS),
                               ("switches", tab.get("switches", {}), PROBES)):  # fmt: skip
        for k, v in table.items():
            if k not in valid:
                raise ValueError(f"{src}: budget.{name}.{k}: unknown; valid: {list(valid)}")
            if not (isinstance(v, int | float) and v > 0):
                raise ValueError(f"{src}: budget.{name}.{k} must be a positive number, got {v!r}")
    for k, v in tab.get("given", {}).items():
        if k not in PROBES:
            raise ValueError(f"{src}: budget.given.{k}: unknown probe; valid: {list(PROBES)}")
        bad = [x for x in v if x not in HYPOTHESES] if isinstance(v, list) else [v]
        if bad:
            raise ValueError(
                f"{src}: budget.given.{k} must list switches of {HYPOTHESES}, got {v!r}"
            )
    missing = [p for p in PROBES if p not in tab.get("switches", {})]
    if "switches" in tab and missing:
        raise ValueError(
            f"{src}: budget.switches needs a margin for every probe; missing {missing}"
        )
    spec = BudgetSpec(
        residual=dict(tab.get("residual", {})),
        switches=dict(tab.get("switches", {})),
        given={k: tuple(v) for k, v in tab.get("given", {}).items()},
        resamples=int(tab.get("resamples", 2000)),
        level=float(tab.get("level", 0.95)),
        seed=int(tab.get("seed", 0)),
        impute_max=int(tab.get("impute_max", 0)),
    )
    if not 0.0 < spec.level < 1.0:
        raise ValueError(f"{src}: budget.level must lie in (0, 1), got {spec.level}")
    if spec.resamples < 100:
        raise ValueError(f"{src}: budget.resamples must be >= 100, got {spec.resamples}")
    return spec


def _corners(k: int) -> list[tuple[int, ...]]:
    return list(itertools.product((0, 1), repeat=k))


def shapley_weights(k: int) -> np.ndarray:
    """``W`` (k, 2^k): ``W @ e`` are the Shapley values of the error removed, ``v(S) = e({}) -
    e(S)``, for corner means ``e`` in binary order (factor 0 the slowest)."""
    idx = {c: j for j, c in enumerate(_corners(k))}
    W = np.zeros((k, 2**k))
    for i in range(k):
        for c in _corners(k):
            if c[i]:
                continue
            s = sum(c)
            w = math.factorial(s) * math.factorial(k - 1 - s) / math.factorial(k)
            with_i = c[:i] + (1,) + c[i + 1 :]
            W[i, idx[c]] += w
            W[i, idx[with_i]] -= w
    return W


def effect_contrasts(k: int, max_order: int = 2) -> tuple[list[tuple[int, ...]], np.ndarray]:
    """The factorial's effects up to ``max_order``: the factor sets and ``C`` (n, 2^k), ``C @ e``
    each set's effect ``2 / 2^k sum_x e(x) prod_{i in A} (2 x_i - 1)``."""
    sets = [a for r in range(1, max_order + 1) for a in itertools.combinations(range(k), r)]
    X = 2 * np.array(_corners(k)) - 1
    C = np.array([np.prod(X[:, list(a)], axis=1) * 2.0 / 2**k for a in sets])
    return sets, C


def corner_matrix(table: pd.DataFrame, metric: str) -> list[np.ndarray]:
    """The values of ``metric`` at each corner (binary order of :data:`HYPOTHESES`), one array
    of its walked repeats per corner (a fall or a failed point has none).

    Raises:
        ValueError: a switch column or ``metric`` missing from ``table``.
    """
    cols = [f"validation.{h}" for h in HYPOTHESES]
    missing = [c for c in [*cols, metric] if c not in table.columns]
    if missing:
        raise ValueError(f"the study table has no column(s) {missing}; columns: {list(table)}")
    ok = table["status"].eq("ok") if "status" in table else pd.Series(True, index=table.index)
    t = table[ok & np.isfinite(table[metric].astype(float))]
    bits = t[cols].astype(bool).astype(int).apply(tuple, axis=1)
    return [t.loc[bits == c, metric].to_numpy(float) for c in _corners(len(HYPOTHESES))]


@dataclass(frozen=True)
class ErrorBudget:
    """The budget of every metric: ``shapley`` (metric, hypothesis, phi, lo, hi, share of the
    realistic walker's error ``e({})``), ``effects`` (metric, factors, effect, lo, hi: main
    effects and two-factor interactions), ``residual`` (metric, e_none, e_all, lo, hi, bound),
    ``switches`` (probe, hypothesis, given, off, on, ratio, margin), ``corners`` (metric, corner, n,
    mean, imputed), the ``checks`` of the testbed (the residual bounds, the switch margins: a
    regression when one fails) and the ``coverage`` of the design (per metric, its corners
    without a walked repeat: a finding of the study when it is not 0, and the study's run fails
    on it so that a fallen corner is never read past)."""

    shapley: pd.DataFrame
    effects: pd.DataFrame
    residual: pd.DataFrame
    switches: pd.DataFrame
    corners: pd.DataFrame
    checks: tuple[Check, ...]
    coverage: tuple[Check, ...] = ()

    @property
    def all_checks(self) -> tuple[Check, ...]:
        """The coverage checks, then the testbed's."""
        return self.coverage + self.checks

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.all_checks)

    def to_json(self) -> dict:
        return {
            "shapley": self.shapley.to_dict(orient="records"),
            "effects": self.effects.to_dict(orient="records"),
            "residual": self.residual.to_dict(orient="records"),
            "switches": self.switches.to_dict(orient="records"),
            "checks": [
                {
                    "name": c.name,
                    "value": c.value,
                    "bound": c.bound,
                    "kind": c.kind,
                    "passed": c.passed,
                }  # fmt: skip
                for c in self.all_checks
            ],
        }


def imputation_weights(k: int, missing) -> np.ndarray:
    """``A`` (len(missing), 2^k - len(missing)): the means of the ``missing`` corners predicted
    from the others' by least squares on the main effects and two-factor interactions (the
    higher-order interactions taken as nil, as a fractional factorial does), ``A @ e_walked``.

    Raises:
        ValueError: too many corners missing for the model's 1 + k + k (k - 1) / 2 terms.
    """
    X = np.array(_corners(k), float)
    cols = [
        np.ones(2**k),
        *X.T,
        *(X[:, i] * X[:, j] for i, j in itertools.combinations(range(k), 2)),
    ]
    M = np.column_stack(cols)
    keep = [j for j in range(2**k) if j not in set(missing)]
    if len(keep) < M.shape[1] or np.linalg.matrix_rank(M[keep]) < M.shape[1]:
        raise ValueError(f"corners {list(missing)} missing: too few left to impute them")
    return M[list(missing)] @ np.linalg.pinv(M[keep])


def _boot_means(groups: list[np.ndarray], n: int, rng) -> np.ndarray:
    """``(n, corners)`` corner means of ``n`` stratified resamples of the repeats."""
    out = np.empty((n, len(groups)))
    for j, g in enumerate(groups):
        out[:, j] = g[rng.integers(0, len(g), (n, len(g)))].mean(axis=1)
    return out


def analyse(table: pd.DataFrame, spec: BudgetSpec, metrics=None) -> ErrorBudget:
    """The error budget of the study table ``table`` (module docstring) for ``metrics`` (default
    every :data:`ERROR_METRICS`), with ``spec``'s bootstrap and checks."""
    k = len(HYPOTHESES)
    W = shapley_weights(k)
    sets, C = effect_contrasts(k)
    names = [f"H{i + 1}" for i in range(k)]
    a = (1.0 - spec.level) / 2.0
    rng = np.random.default_rng(spec.seed)
    shap, eff, res, corners, checks, coverage = [], [], [], [], [], []
    for m in list(metrics or ERROR_METRICS):
        groups = corner_matrix(table, m)
        empty = [j for j, g in enumerate(groups) if len(g) == 0]
        coverage.append(Check(f"{m}: corners without a walked repeat", float(len(empty)), 0.0,
                              "<="))  # fmt: skip
        if len(empty) > spec.impute_max:
            continue
        walked = [j for j in range(2**k) if j not in empty]
        e = np.full(2**k, np.nan)
        e[walked] = [groups[j].mean() for j in walked]
        B = np.full((spec.resamples, 2**k), np.nan)
        B[:, walked] = _boot_means([groups[j] for j in walked], spec.resamples, rng)
        if empty:
            A = imputation_weights(k, empty)
            e[empty] = A @ e[walked]
            B[:, empty] = B[:, walked] @ A.T
        for j, (c, g) in enumerate(zip(_corners(k), groups, strict=True)):
            corners.append({"metric": m, "corner": "".join(map(str, c)), "n": len(g),
                            "mean": e[j], "imputed": j in empty})  # fmt: skip
        phi, phi_b = W @ e, B @ W.T
        lo, hi = np.quantile(phi_b, [a, 1 - a], axis=0)
        for i in range(k):
            shap.append({"metric": m, "hypothesis": names[i], "switch": HYPOTHESES[i],
                         "phi": phi[i], "lo": lo[i], "hi": hi[i],
                         "share": phi[i] / e[0] if e[0] else np.nan})  # fmt: skip
        ef, ef_b = C @ e, B @ C.T
        elo, ehi = np.quantile(ef_b, [a, 1 - a], axis=0)
        for j, s in enumerate(sets):
            eff.append({"metric": m, "factors": "x".join(names[i] for i in s), "effect": ef[j],
                        "lo": elo[j], "hi": ehi[j]})  # fmt: skip
        rlo, rhi = np.quantile(B[:, -1], [a, 1 - a])
        bound = spec.residual.get(m)
        res.append({"metric": m, "e_none": e[0], "e_all": e[-1], "lo": rlo, "hi": rhi,
                    "residual_share": e[-1] / e[0] if e[0] else np.nan,
                    "bound": np.nan if bound is None else bound})  # fmt: skip
        if bound is not None:
            checks.append(Check(f"{m}: all-true residual", float(e[-1]), float(bound), "<="))
    sw = switch_table(table, spec)
    for r in sw.itertuples():
        checks.append(Check(f"{r.probe}: switch H{r.hypothesis} on / off", float(r.ratio),
                            float(r.margin), "<="))  # fmt: skip
    return ErrorBudget(pd.DataFrame(shap), pd.DataFrame(eff), pd.DataFrame(res), sw,
                       pd.DataFrame(corners), tuple(checks), tuple(coverage))  # fmt: skip


def switch_table(table: pd.DataFrame, spec: BudgetSpec) -> pd.DataFrame:
    """Each probe's mean over the walked repeats (a walk that fell is left out) and corners with
    its switch off and on (of the corners where the switches ``spec.given`` names are on), their
    ratio and the margin the ratio must stay within (the probes of :data:`PROBES`)."""
    rows = []
    for p, margin in spec.switches.items():
        h = PROBES[p][1]
        col = f"validation.{HYPOTHESES[h - 1]}"
        t = table[table["status"].eq("ok")] if "status" in table else table
        if "walked" in t:  # a walk that fell measures its fall, not the switch
            t = t[t["walked"] == 1.0]
        for g in spec.given.get(p, ()):
            t = t[t[f"validation.{g}"].astype(bool)]
        on = t.loc[t[col].astype(bool), p].astype(float).mean()
        off = t.loc[~t[col].astype(bool), p].astype(float).mean()
        rows.append({"probe": p, "hypothesis": h, "given": "+".join(spec.given.get(p, ())),
                     "off": off, "on": on,
                     "ratio": on / off if off else np.nan, "margin": margin})  # fmt: skip
    return pd.DataFrame(rows)
