"""The error budget's arithmetic (:mod:`validation.experiments.studies.error_budget`) against
independent computations: Shapley values against their definition over every ordering of the
factors, effect contrasts against a known linear model, the budget of a synthetic study table
against the function that made it; and the study file's checks."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
import pytest

from mujoco_models.hypotheses import HYPOTHESES
from mujoco_models.hypothesis_probes import PROBES
from validation.experiments.studies.error_budget import (
    BudgetSpec,
    analyse,
    effect_contrasts,
    imputation_weights,
    parse_budget_table,
    shapley_weights,
)


def _shapley_by_permutations(e: dict, k: int) -> np.ndarray:
    """The definition: the mean over all k! orderings of each factor's marginal error removed
    when it is made true after the factors before it."""
    phi = np.zeros(k)
    for order in itertools.permutations(range(k)):
        x = [0] * k
        for i in order:
            before = e[tuple(x)]
            x[i] = 1
            phi[i] += before - e[tuple(x)]
    return phi / math.factorial(k)


@pytest.mark.parametrize("k", [2, 3, 5])
def test_shapley_weights_match_the_permutation_definition(k):
    rng = np.random.default_rng(k)
    corners = list(itertools.product((0, 1), repeat=k))
    values = rng.normal(10.0, 3.0, len(corners))
    phi = shapley_weights(k) @ values
    ref = _shapley_by_permutations(dict(zip(corners, values, strict=True)), k)
    np.testing.assert_allclose(phi, ref, rtol=1e-12, atol=1e-12)  # float sums in another order
    assert phi.sum() == pytest.approx(values[0] - values[-1], abs=1e-12)  # efficiency


def test_effect_contrasts_recover_a_known_model():
    """``e = 3 + 2 x0 - x2 + 0.5 x1 x3``: main effects 2, 0, -1, 0, 0 and the (1, 3) interaction
    0.5 / 2 (an interaction contrast is half the product term's coefficient), every other 0."""
    k = 5
    X = np.array(list(itertools.product((0, 1), repeat=k)))
    e = 3 + 2 * X[:, 0] - X[:, 2] + 0.5 * X[:, 1] * X[:, 3]
    sets, C = effect_contrasts(k)
    eff = dict(zip(sets, C @ e, strict=True))
    expect = {(0,): 2.0, (2,): -1.0, (1,): 0.25, (3,): 0.25, (1, 3): 0.25}
    for s, v in eff.items():
        assert v == pytest.approx(expect.get(s, 0.0), abs=1e-12), s


def _synthetic_table(rng, *, drop_corner=None, repeats=4):
    """A study table whose step-time error is ``1 + 4 (1 - x5) + 2 (1 - x1) + noise`` ms and whose
    probes follow their switches (the double stance 20 ms off, 0 on; the others a tenth on)."""
    rows = []
    for bits in itertools.product((0, 1), repeat=5):
        if bits == drop_corner:
            continue
        for r in range(repeats):
            row = {f"validation.{h}": bool(b) for h, b in zip(HYPOTHESES, bits, strict=True)}
            row.update(repeat=r, status="ok")
            row["step_time_ms"] = 1 + 4 * (1 - bits[4]) + 2 * (1 - bits[0]) + rng.normal(0, 0.1)
            for p, (_u, h) in PROBES.items():
                row[p] = (0.0 if p == "double_stance_ms" else 0.1) if bits[h - 1] else 20.0
            rows.append(row)
    return pd.DataFrame(rows)


def test_the_budget_of_a_synthetic_study_is_the_function_that_made_it():
    spec = BudgetSpec(residual={"step_time_ms": 1.5}, switches=dict.fromkeys(PROBES, 0.2),
                      resamples=500)  # fmt: skip
    b = analyse(_synthetic_table(np.random.default_rng(0)), spec, metrics=["step_time_ms"])
    phi = b.shapley.set_index("hypothesis")
    assert phi.loc["H5", "phi"] == pytest.approx(4.0, abs=0.1)
    assert phi.loc["H1", "phi"] == pytest.approx(2.0, abs=0.1)
    for h in ("H2", "H3", "H4"):
        assert abs(phi.loc[h, "phi"]) < 0.1
    # the intervals' half-widths against the standard error of W @ (corner means of 4 repeats,
    # noise sd 0.1): 1.96 * 0.1 * sqrt(sum W^2 / 4), within the bootstrap's small-sample spread
    W = shapley_weights(5)
    for i, h in enumerate(("H1", "H2", "H3", "H4", "H5")):
        se = 0.1 * math.sqrt((W[i] ** 2).sum() / 4)
        half = 0.5 * (phi.loc[h, "hi"] - phi.loc[h, "lo"])
        assert 0.5 <= half / (1.96 * se) <= 1.5, (h, half, se)
    res = b.residual.iloc[0]
    assert res["e_all"] == pytest.approx(1.0, abs=0.1)
    assert res["e_none"] == pytest.approx(7.0, abs=0.1)
    assert b.passed, [c for c in b.checks if not c.passed]


def test_the_budget_fails_its_checks_when_it_should():
    """A residual above its bound, a switch that does not move its probe and a corner without a
    walk each fail a check."""
    rng = np.random.default_rng(1)
    t = _synthetic_table(rng, drop_corner=(0, 1, 0, 1, 0))
    t.loc[t["validation.locked_impact"], "impact_joint_change_mrad"] = 20.0  # switch 2 does nothing
    spec = BudgetSpec(residual={"step_time_ms": 0.5}, switches=dict.fromkeys(PROBES, 0.2),
                      resamples=200)  # fmt: skip
    b = analyse(t, spec, metrics=["step_time_ms"])
    failed = {c.name for c in b.all_checks if not c.passed}
    assert "step_time_ms: corners without a walked repeat" in failed
    assert "impact_joint_change_mrad: switch H2 on / off" in failed
    # the fallen corner is the design's coverage, the switch a check of the testbed
    assert {c.name for c in b.coverage} == {"step_time_ms: corners without a walked repeat"}
    assert "step_time_ms: corners without a walked repeat" not in {c.name for c in b.checks}
    assert not b.passed
    # a walk that fell is left out of the switch check: its probe measured the fall
    fell = t.iloc[[0]].assign(walked=0.0, impact_joint_change_mrad=1e3, step_time_ms=np.nan)
    fell.loc[:, "validation.locked_impact"] = True
    t2 = pd.concat([t.assign(walked=1.0), fell], ignore_index=True)
    t2.loc[t2["validation.locked_impact"], "impact_joint_change_mrad"] = 1.0  # now it works
    sw = analyse(t2, spec, metrics=["step_time_ms"]).switches.set_index("probe")
    assert sw.loc["impact_joint_change_mrad", "on"] == pytest.approx(1.0)
    spec_ok = BudgetSpec(residual={"step_time_ms": 0.5}, switches={}, resamples=200)
    full = analyse(_synthetic_table(rng), spec_ok, metrics=["step_time_ms"])
    assert {c.name for c in full.checks if not c.passed} == {"step_time_ms: all-true residual"}


def test_a_fallen_corner_is_imputed_exactly_for_a_two_factor_model():
    """A synthetic error with main effects and a two-factor interaction, one corner dropped: its
    imputed mean is the function's value there, the Shapley values are those of the full design,
    and the check of the corners without a walk still fails."""
    k = 5
    X = np.array(list(itertools.product((0, 1), repeat=k)), float)
    e = 7 - 4 * X[:, 4] - 2 * X[:, 0] + 1.5 * X[:, 1] * X[:, 3]
    A = imputation_weights(k, [11])
    np.testing.assert_allclose(A @ np.delete(e, 11), e[11:12], atol=1e-12)
    t = _synthetic_table(np.random.default_rng(3), drop_corner=(0, 1, 0, 1, 1))
    spec = BudgetSpec(residual={}, switches={}, resamples=200, impute_max=1)
    b = analyse(t, spec, metrics=["step_time_ms"])
    phi = b.shapley.set_index("hypothesis")["phi"]
    assert phi["H5"] == pytest.approx(4.0, abs=0.1) and phi["H1"] == pytest.approx(2.0, abs=0.1)
    assert b.corners["imputed"].sum() == 1
    assert not b.passed


def test_budget_table_errors_name_the_field():
    with pytest.raises(ValueError, match=r"budget.residual.step_time: unknown"):
        parse_budget_table({"residual": {"step_time": 5.0}}, "x.toml")
    with pytest.raises(ValueError, match=r"budget.switches.double_stance_ms must be a positive"):
        parse_budget_table({"switches": dict(dict.fromkeys(PROBES, 0.2), double_stance_ms=-1)},
                           "x.toml")  # fmt: skip
    with pytest.raises(ValueError, match=r"needs a margin for every probe"):
        parse_budget_table({"switches": {"double_stance_ms": 0.1}}, "x.toml")
    with pytest.raises(ValueError, match=r"budget.given.slip_mean_mm_s must list switches"):
        parse_budget_table({"given": {"slip_mean_mm_s": ["rigid"]}}, "x.toml")


def test_the_bundled_study_is_the_full_factorial_with_its_bounds_stated():
    from validation.experiments.studies.spec import load_study
    from validation.experiments.walking.ablation import ERROR_METRICS

    s = load_study("error_budget")
    corners = {tuple(p.params[f"validation.{h}"] for h in HYPOTHESES) for p in s.points}
    assert len(corners) == 32 and s.repeat[0] >= 3 and len(s.points) == 32 * s.repeat[0]
    assert set(s.budget.residual) == set(ERROR_METRICS)
    assert set(s.budget.switches) == set(PROBES)


def test_the_study_command_writes_the_budget_and_fails_on_a_missed_bound(tmp_path, capsys):
    """``testbed study error_budget``'s last stage on a synthetic table of every metric: the budget
    goes to JSON beside the table; every residual within its bound exits 0, one over it exits 1."""
    import argparse
    import json

    from validation.cli.study import budget_stage
    from validation.experiments.studies.spec import load_study
    from validation.experiments.walking.ablation import ERROR_METRICS

    study = load_study("error_budget")
    t = _synthetic_table(np.random.default_rng(2))
    base = t["step_time_ms"].copy()  # ~1 at the all-true corner
    for m, bound in study.budget.residual.items():  # all-true residual at half the bound
        t[m] = 0.5 * bound * base
    out = tmp_path / "error_budget.parquet"
    args = argparse.Namespace(json=False)
    assert budget_stage(args, study, out, t, failed=0) == 0
    saved = json.loads(out.with_suffix(".json").read_text())
    assert {r["metric"] for r in saved["residual"]} == set(ERROR_METRICS)
    t["heading_deg"] *= 4.0  # the all-true heading error now twice its bound
    assert budget_stage(args, study, out, t, failed=0) == 1
    assert "FAILED heading_deg: all-true residual" in capsys.readouterr().out
