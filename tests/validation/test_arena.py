"""The arena: the bundled gait logs and their schema, a freshly written log against the MuJoCo run
it came from, the leaderboard's skill against an independent recomputation, a perturbation that
moves LIP's and ALIP's rows, the plug-in loader's refusals, and the docs' example model scored by
the command the docs give."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from reduced_model.models.registry import get_model
from validation.cli import main
from validation.experiments.arena.leaderboard import closed_loop_errors, leaderboard, step_errors
from validation.experiments.arena.logs import (
    BUNDLED_DIR,
    BUNDLED_REPEATS,
    BUNDLED_SPECS,
    COLUMNS,
    SCHEMA_VERSION,
    LogSpec,
    read_dataset,
    walk_log,
)
from validation.experiments.arena.plugin import load_model, load_module

ROOT = Path(__file__).resolve().parents[2]
#: the docs' example plug-in, loaded by path as a user does
EXAMPLE = str(ROOT / "docs" / "examples" / "arena_model.py")
ConstantVelocity = load_module(EXAMPLE).ConstantVelocity


@pytest.fixture(scope="module")
def logs():
    return read_dataset(BUNDLED_DIR)


def test_the_bundled_dataset_is_its_specifications(logs):
    """The committed logs are those of BUNDLED_SPECS: five cases, BUNDLED_REPEATS seeds each."""
    assert sorted(lg.log_id for lg in logs) == sorted(s.log_id for s in BUNDLED_SPECS)
    groups = {}
    for lg in logs:
        e = lg.entry
        groups.setdefault((e["robot"], e["case"], e["leg_share"]), set()).add(e["seed"])
        assert set(COLUMNS) <= set(lg.table.columns)
        assert len(lg.scored_steps) >= 6, lg.log_id
        assert e["stop_reason"] == "steps", lg.log_id  # no log fell
    seeds = set(range(BUNDLED_REPEATS))
    assert groups == {("biped", "steady", 0.1): seeds, ("biped", "steady", 0.3): seeds,
                      ("biped", "push", 0.3): seeds, ("g1", "steady", None): seeds,
                      ("talos", "steady", None): seeds}  # fmt: skip
    # the seeds are different walks: their commanded speeds differ
    v = {lg.entry["gait"]["v_des"] for lg in logs if lg.entry["case"] == "steady"}
    assert len(v) == BUNDLED_REPEATS


def test_a_dataset_of_another_schema_version_is_refused(tmp_path):
    (tmp_path / "manifest.json").write_text(json.dumps({"schema_version": SCHEMA_VERSION + 1}))
    with pytest.raises(ValueError, match="schema_version"):
        read_dataset(tmp_path)
    with pytest.raises(ValueError, match="no manifest.json"):
        read_dataset(tmp_path / "nowhere")


def test_a_written_log_is_the_mujoco_run_read_back():
    """The table against the run's own step records (ImpactSample readouts), not the writer's."""
    from mujoco_models.walkers.run import walk

    spec = LogSpec("steady", 0.3, seed=1, steps=5, warmup=2)
    entry, table = walk_log(spec)
    run = walk(spec.design(), spec.params(), steps=spec.steps)
    assert entry["gait"]["v_des"] != 0.5  # seed 1 changed the command
    t = table.set_index("step")
    for k in (2, 3):
        rec, nxt = run.steps[k], run.steps[k + 1]
        np.testing.assert_allclose(np.asarray(t.loc[k, "com_m"]), rec.pre.com, atol=1e-12)
        v = np.asarray(t.loc[k + 1, "P_world"])[3:] / t.loc[k + 1, "mass_kg"]
        np.testing.assert_allclose(v, nxt.pre.vcom, atol=1e-9)
        np.testing.assert_allclose(np.asarray(t.loc[k, "contact_m"]), rec.contact_strike)
        np.testing.assert_allclose(np.asarray(t.loc[k, "vcom_post_m_s"]), rec.post.vcom)
        assert t.loc[k, "t_end_s"] == pytest.approx(rec.t_end, abs=1e-12)
        lost = rec.pre.kinetic_J + rec.pre.potential_J - rec.post.kinetic_J - rec.post.potential_J
        assert t.loc[k, "energy_lost_J"] == pytest.approx(lost, abs=1e-12)


def test_skill_is_one_minus_the_ratio_to_persistence(logs):
    lg = [x for x in logs if x.entry["case"] == "steady" and x.entry["leg_share"] == 0.3]
    lip, ref = get_model("lip"), get_model("persistence")
    board = leaderboard(lg, [lip], reference=ref)
    row = board[(board.model == "lip") & (board.metric == "vcom_next_mm_s")].iloc[0]
    skills = []
    for x in lg:  # recomputed from the per-step errors, step by step
        a = step_errors(x, lip).set_index("step")["vcom_next_mm_s"]
        b = step_errors(x, ref).set_index("step")["vcom_next_mm_s"]
        both = a.notna() & b.notna()
        skills.append(1 - a[both].mean() / b[both].mean())
    assert row.repeats == BUNDLED_REPEATS
    assert row.skill_vs_persistence == pytest.approx(np.mean(skills), rel=1e-12)
    assert row.skill_ci_low <= row.skill_vs_persistence <= row.skill_ci_high
    assert row.failures == 0


def test_closed_loop_skill_is_against_persistences_own_closed_loop(logs):
    """At every horizon, a closed loop's skill is ``1 - e / e_persistence`` with persistence
    walking on its own from the same strike (recomputed here from the per-step errors);
    persistence's closed loop at horizon 1 is its one-step prediction of the first step."""
    lg = [x for x in logs if x.entry["case"] == "steady" and x.entry["leg_share"] == 0.3]
    lip, ref = get_model("lip"), get_model("persistence")
    board = leaderboard(lg, [lip, ref], reference=ref, horizon=3)
    closed = board[(board["mode"] == "closed-loop") & (board.metric == "landing_mm")]
    assert sorted(closed[closed.model == "lip"].horizon) == [1, 2, 3]
    assert np.allclose(closed[closed.model == "persistence"].skill_vs_persistence, 0.0)
    per_log = [(closed_loop_errors(x, lip, 3).set_index("horizon")["landing_mm"],
                closed_loop_errors(x, ref, 3).set_index("horizon")["landing_mm"])
               for x in lg]  # fmt: skip
    for h in (1, 2, 3):
        row = closed[(closed.model == "lip") & (closed.horizon == h)].iloc[0]
        skills = [1 - a[h] / b[h] for a, b in per_log]
        assert row.skill_vs_persistence == pytest.approx(np.mean(skills), rel=1e-12)
    first = closed_loop_errors(lg[0], ref, 1).iloc[0]
    one = step_errors(lg[0], ref).set_index("step").loc[first.step]
    assert first.landing_mm == pytest.approx(one.landing_mm, abs=1e-9)


@pytest.mark.parametrize("name", ["lip", "alip"])
def test_a_wrong_pendulum_height_moves_the_templates_rows(logs, name):
    lg = [x for x in logs if x.entry["case"] == "steady" and x.entry["leg_share"] == 0.1]
    model = get_model(name)
    wrong = model.replace(name=f"{name}_tall", height_scale=1.5)
    board = leaderboard(lg, [model, wrong], reference=get_model("persistence"))
    rows = board[board.metric == "vcom_next_mm_s"].set_index("model")
    ok, tall = rows.loc[name], rows.loc[f"{name}_tall"]
    # the perturbed row leaves the measured row's 95 % interval over the repeats
    assert not ok.error_ci_low <= tall.error <= ok.error_ci_high
    assert abs(tall.error - ok.error) > 2 * (ok.error_ci_high - ok.error_ci_low) / 2


class _NoPredict:
    name = "half"
    label = "half a model"


def test_the_plugin_loader_names_what_is_wrong():
    assert isinstance(load_model(EXAMPLE + ":ConstantVelocity"), ConstantVelocity)
    with pytest.raises(ValueError, match="package.module:Class"):
        load_model(EXAMPLE)
    with pytest.raises(ValueError, match="cannot import module 'no_such_pkg'"):
        load_model("no_such_pkg:Model")
    with pytest.raises(ValueError, match="has no 'Nope'.*ConstantVelocity"):
        load_model(EXAMPLE + ":Nope")
    with pytest.raises(ValueError, match=r"lacks: predict_steps\(inputs, indices\)"):
        load_model(f"{__name__}:_NoPredict")


def test_the_cli_refuses_a_bad_plugin_without_a_traceback(capsys):
    assert main(["arena", "--models", "persistence", "--model", f"{__name__}:_NoPredict"]) == 2
    err = capsys.readouterr().err
    assert "lacks: predict_steps" in err and "Traceback" not in err


def test_the_docs_example_is_the_example_module():
    doc = (ROOT / "docs" / "arena.md").read_text()
    code = re.search(r"```python\n(.*?)```", doc, re.S).group(1)
    assert code == (ROOT / "docs" / "examples" / "arena_model.py").read_text()
    assert "testbed arena --model docs/examples/arena_model.py:ConstantVelocity" in doc


def test_the_docs_command_puts_the_example_in_the_leaderboard(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)  # the docs' command is run from the checkout's root
    argv = ["arena", "--json", "--models", "persistence", "--model",
            "docs/examples/arena_model.py:ConstantVelocity"]  # fmt: skip
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    rows = [r for r in out["leaderboard"] if r["model"] == "constant_velocity"]
    assert out["logs"] == len(BUNDLED_SPECS) and rows
    by = {(r["robot"], r["case"], r["leg_share"], r["metric"]): r for r in rows}
    assert not by[("biped", "steady", 0.3, "landing_mm")]["predicted"]
    assert by[("biped", "steady", 0.3, "landing_mm")]["error"] is None
    for key in (("biped", "steady", 0.3), ("g1", "steady", None), ("talos", "steady", None)):
        r = by[(*key, "vcom_next_mm_s")]
        assert r["predicted"] and r["error"] > 0 and r["repeats"] == BUNDLED_REPEATS


def _board_row(model, err, lo, hi, predicted=True):
    return {"mode": "one-step", "metric": "vcom_next_mm_s", "robot": "biped", "case": "steady",
            "leg_share": 0.3, "model": model, "predicted": predicted, "error": err,
            "error_ci_low": lo, "error_ci_high": hi}  # fmt: skip


@pytest.mark.parametrize(
    ("a", "b", "verdict"),
    [
        ((1.0, 0.9, 1.1), (2.0, 1.8, 2.2), "holds"),
        ((2.0, 1.8, 2.2), (1.0, 0.9, 1.1), "fails"),
        ((1.0, 0.5, 1.9), (2.0, 1.8, 2.2), "undecided"),
    ],
)
def test_a_claim_is_decided_from_disjoint_intervals(a, b, verdict):
    import pandas as pd

    from validation.experiments.arena.leaderboard import Claim, decide

    claim = Claim("x beats y", "x", "y", "vcom_next_mm_s", "biped", "steady", 0.3)
    board = pd.DataFrame([_board_row("x", *a), _board_row("y", *b)])
    assert decide(board, claim)["verdict"] == verdict
    board = pd.DataFrame([_board_row("x", *a, predicted=False), _board_row("y", *b)])
    assert decide(board, claim)["verdict"] == "not measured"


def test_the_figure_has_a_panel_per_case_and_a_bar_per_predicting_model(logs):
    from validation.experiments.arena.result import run_arena
    from validation.report.figures.arena import fig_leaderboard

    models = [get_model("lip"), get_model("persistence"), ConstantVelocity()]
    res = run_arena(BUNDLED_DIR, models)
    assert res.logs == len(logs) and len(res.claims) >= 1
    fig = fig_leaderboard(res, "landing_mm")
    axes = fig.get_axes()
    assert len(axes) == 5  # biped steady 10 %, 30 %, pushed; G1 and TALOS steady
    for ax in axes:
        assert len(ax.patches) == 2  # the example does not predict the landing point
        assert "not predicted: constant velocity" in " ".join(t.get_text() for t in ax.texts)
    with pytest.raises(ValueError, match="unknown arena metric 'nope'"):
        fig_leaderboard(res, "nope")
    with pytest.raises(ValueError, match="horizon must be >= 0"):
        run_arena(BUNDLED_DIR, models, horizon=-1)
