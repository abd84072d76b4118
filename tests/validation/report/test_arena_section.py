"""The arena's report section: built from the committed gait logs (three of their seeds; no
MuJoCo), its table with intervals and failure counts (a planted failing model counted step by
step from the logs, and ranked behind the models that failed nothing), a perturbed model's row
moved, the verdict row ``alip_heavy_legs`` flipped both ways by planted leaderboards and checked
against the arena's own decision on the measured one, the paper-against-templates comparison on
a planted table, the registration in the report, bad input refused, and the HTML output inert."""

from __future__ import annotations

import dataclasses
import json
import math
from html.parser import HTMLParser

import numpy as np
import pandas as pd
import pytest

from reduced_model.models.registry import get_model, model_names
from tests import verdict_results as vr
from validation.experiments.arena import result as arena_result
from validation.experiments.arena.leaderboard import Claim, decide, step_errors
from validation.experiments.arena.logs import BUNDLED_DIR, read_dataset
from validation.experiments.arena.result import MIN_REPEATS, run_arena
from validation.report.build import section_keys
from validation.report.claims import claim
from validation.report.figures.arena import fig_arena_overview
from validation.report.html import index_html
from validation.report.readings import alip_lip_separation
from validation.report.run_results import RunResults
from validation.report.sections import arena
from validation.report.verdicts import FAILS, HOLDS, NOT_RUN, verdicts
from validation.report.verdicts import decide as decide_row

#: the models scored on every committed log here: the fast ones (the paper's models take
#: seconds a log; the report's part scores them too)
FAST = ("persistence", "previous", "regression", "lip", "alip")


class FailsOddSteps:
    """The causal regression with every odd step reported as not ending at a strike."""

    name = "regression_fails_odd"
    label = "regression, odd steps failed (planted)"

    def predict_steps(self, inputs, indices):
        out = get_model("regression").predict_steps(inputs, indices)
        return [dataclasses.replace(p, status="fell:planted") if p.index % 2 else p for p in out]


#: the committed logs' seeds the module scores (three repeats, the fewest an interval takes:
#: ``MIN_REPEATS``; the report's part scores all of them)
SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """The committed logs of :data:`SEEDS`, every robot and case, with their manifest."""
    import shutil

    out = tmp_path_factory.mktemp("arena_logs")
    man = json.loads((BUNDLED_DIR / "manifest.json").read_text())
    keep = [e for e in man["logs"] if e["seed"] in SEEDS]
    for e in keep:
        shutil.copy(BUNDLED_DIR / e["file"], out / e["file"])
    (out / "manifest.json").write_text(json.dumps({**man, "logs": keep}))
    return out


@pytest.fixture(scope="module")
def logs(folder):
    return read_dataset(folder)


@pytest.fixture(scope="module")
def result(folder):
    lip = get_model("lip")
    models = [get_model(n) for n in FAST]
    models += [lip.replace(name="lip_tall", height_scale=1.5), FailsOddSteps()]
    return run_arena(folder, models)


@pytest.fixture(scope="module")
def built(result, tmp_path_factory):
    return arena.section(result, tmp_path_factory.mktemp("fig"))


def _groups(logs) -> dict:
    """(robot, case, leg share %) -> seeds, from the manifest entries."""
    out: dict = {}
    for lg in logs:
        e = lg.entry
        share = math.nan if e["leg_share"] is None else 100 * e["leg_share"]
        key = (e["robot"], e["case"], None if share != share else round(share, 6))
        out.setdefault(key, set()).add(e["seed"])
    return out


def _key(r) -> tuple:
    pct = r["leg_share_pct"]
    return (r["robot"], r["case"], None if pd.isna(pct) else round(float(pct), 6))


def test_the_section_builds_from_the_committed_logs(built, result, logs):
    assert built.key == "arena" and "arena" in section_keys()
    board, best, cmp = (t for _, t in built.tables)
    groups = _groups(logs)
    for model in (*FAST, "lip_tall", "regression_fails_odd"):
        rows = board[board["model"] == model]
        assert {_key(r) for _, r in rows.iterrows()} == set(groups), model
        for _, r in rows.iterrows():  # the repeats are the seeds in the manifest
            assert r["repeats"] == len(groups[_key(r)]) >= MIN_REPEATS
    assert best.shape[0] >= 3 and len(cmp) == 0  # no paper model scored in this fixture
    ((cap, path),) = built.figures
    assert path.is_file() and path.stat().st_size > 10_000 and "95 % interval" in cap
    for q in ("**(a)", "**(b)", "**(c)", f"{len(logs)} stored MuJoCo gait logs"):
        assert q in built.text
    assert built.checks and all(c.passed for c in built.checks)
    assert "not predicted" in built.text or board["predicted"].all()


def test_the_table_has_intervals_and_failure_counts(built, logs):
    board = built.tables[0][1]
    for col in (
        "error",
        "error_ci_low",
        "error_ci_high",
        "skill_vs_persistence",
        "skill_ci_low",
        "skill_ci_high",
        "failed_steps",
        "scored_steps",
        "repeats",
    ):
        assert col in board, col  # fmt: skip
    shown = board[board["predicted"] & board["error"].notna()]
    assert len(shown) and shown["error_ci_low"].notna().all()
    assert (shown["error_ci_low"] <= shown["error"] + 1e-9).all()
    assert (shown["error"] <= shown["error_ci_high"] + 1e-9).all()
    sk = shown[shown["skill_vs_persistence"].notna()]
    assert (sk["skill_ci_low"] <= sk["skill_vs_persistence"] + 1e-9).all()
    # the planted failures, counted from the logs: every odd scored step, plus the regression's
    # own failures on the even ones
    reg = get_model("regression")
    expected: dict = {}
    for lg in logs:
        own = step_errors(lg, reg).set_index("step")["failed"]
        n = sum(1 for k in lg.scored_steps if k % 2 or own[k])
        key = _groups([lg]).popitem()[0]
        expected[key] = expected.get(key, 0) + n
    planted = board[(board["model"] == "regression_fails_odd") & (board["metric"] == "landing_mm")]
    assert {_key(r): int(r["failed_steps"]) for _, r in planted.iterrows()} == expected
    assert all(v > 0 for v in expected.values())


def test_a_model_with_failed_steps_is_never_ranked_best(built, result):
    """On its struck steps the planted model is the causal regression, the best model of most
    cells; failing half its steps, it ranks behind every model that failed none."""
    best = arena.best_table(result)
    b = result.leaderboard
    clean = b[(b["failures"] == 0) & b["predicted"]]
    for _, r in best.iterrows():
        if r["best"] == "regression_fails_odd":
            same = clean[(clean["robot"] == r["robot"]) & (clean["case"] == r["case"])
                         & (clean["metric"] == r["metric"])]  # fmt: skip
            assert not len(same), r.to_dict()
    assert "regression_fails_odd" in built.text  # named among the failures


def test_a_wrong_pendulum_height_moves_lips_row(built, logs):
    board = built.tables[0][1]
    v = board[board["metric"] == "vcom_next_mm_s"]
    moved = set()
    for key, g in v.groupby(["robot", "case", "leg_share_pct"], dropna=False):
        ok = g[g["model"] == "lip"].iloc[0]
        tall = g[g["model"] == "lip_tall"].iloc[0]
        if not ok["error_ci_low"] <= tall["error"] <= ok["error_ci_high"]:
            moved.add(key)
    assert len(moved) == len(_groups(logs))  # on every robot and case


def _verdict(board, **kw):
    return decide_row(claim("alip_heavy_legs"), RunResults(arena=vr.arena_result(board, **kw)))


_WINS = {"steady": (120.0, 115.0, 125.0), "push": (150.0, 140.0, 160.0)}


def test_the_verdict_flips_both_ways_with_planted_tables():
    measured = _verdict(vr.arena_board())  # ALIP above LIP, as in the three-seed arena
    assert measured.status == FAILS and measured.value == pytest.approx(234.0 - 307.0)
    wins = _verdict(vr.arena_board(alip=_WINS))
    assert wins.status == HOLDS and wins.value == pytest.approx(268.0 - 160.0)
    # back to failing: one heavy case's intervals overlap (ALIP's mean still below LIP's)
    overlap = _verdict(vr.arena_board(alip={**_WINS, "push": (265.0, 255.0, 275.0)}))
    assert overlap.status == FAILS and overlap.value == pytest.approx(268.0 - 275.0)
    assert "missed by 7 mm/s" in overlap.text
    # ALIP failing steps: its error averages only the steps it struck, so no verdict for it
    failed = _verdict(vr.arena_board(alip=_WINS, alip_failures=2))
    assert failed.status == FAILS and "invalid data" in failed.text
    assert "ALIP failed 2 of 30 steps" in failed.text
    # the light legs and the closed loop, where the planted ALIP wins, are not read
    only = vr.arena_board()
    assert only[only["leg_share"] == 0.1].set_index("model")["error"]["alip"] < 20
    # a failing guard: a log that fell
    fell = _verdict(vr.arena_board(alip=_WINS), logs_fell=1.0)
    assert fell.status == FAILS and fell.text.startswith("fails (invalid data):")
    assert decide_row(claim("alip_heavy_legs"), RunResults()).status == NOT_RUN


def test_the_sections_answer_is_the_verdict_rows(tmp_path):
    for board, word in ((vr.arena_board(), "fails"), (vr.arena_board(alip=_WINS), "holds")):
        res = vr.arena_result(board)
        sec = arena.section(res, None)
        assert f"with heavy legs: {word}**" in sec.text
        assert decide_row(claim("alip_heavy_legs"), RunResults(arena=res)).status == word


def test_the_measured_verdict_agrees_with_the_arenas_own_decision(result):
    """On the committed logs the report's criterion (intervals disjoint in ALIP's favour, per
    heavy-leg case) and the arena's own claim decision (:func:`decide`) say the same."""
    sep = alip_lip_separation(result.leaderboard)
    assert sep and all(math.isfinite(v) for v in sep.values())
    for where, s in sep.items():
        case = where.split(",")[0]
        d = decide(result.leaderboard, Claim("", "alip", "lip", "vcom_next_mm_s", "biped", case,
                                             0.3))  # fmt: skip
        assert (s > 0) == (d["verdict"] == "holds"), (where, s, d)
        if s <= 0:  # when not holding, the reason is in the numbers: above, or overlapping
            assert d["verdict"] in ("fails", "undecided")


def _cell(model, robot, case, share, metric, err, failures=0):
    e, lo, hi = err
    return {"model": model, "label": model, "robot": robot, "case": case, "leg_share": share,
            "metric": metric, "unit": "mm", "horizon": 1, "mode": "one-step", "predicted": True,
            "scored_steps": 30, "failures": failures, "repeats": 3, "steps": 30, "error": e,
            "error_ci_low": lo, "error_ci_high": hi, "skill_vs_persistence": math.nan,
            "skill_ci_low": math.nan, "skill_ci_high": math.nan}  # fmt: skip


def _closed(model, h, err, skill, failures=0, metric="landing_mm"):
    row = _cell(model, "biped", "steady", 0.3, metric, err, failures)
    sk, slo, shi = skill
    row.update(mode="closed-loop", horizon=h, skill_vs_persistence=sk, skill_ci_low=slo,
               skill_ci_high=shi, scored_steps=3)  # fmt: skip
    return row


def test_walking_on_its_own_is_read_at_the_last_horizon_on_a_planted_table():
    """(d): the table has a column per horizon with the error and the skill; the text counts,
    at the last horizon, the cells where a model's skill interval lies above 0, below it, and
    its failed steps; moving the planted interval across 0 flips the count both ways."""
    def board(lo, hi):
        rows = [_cell("lip", "biped", "steady", 0.3, "landing_mm", (5.0, 4.0, 6.0))]
        for h in (1, 2, 3):
            rows.append(_closed("persistence", h, (10.0 * h, 9.0 * h, 11.0 * h), (0, 0, 0)))
            rows.append(_closed("lip", h, (4.0 * h, 3.0 * h, 5.0 * h), (0.5, lo, hi)))
            rows.append(_closed("paper", h, (20.0, 19.0, 21.0), (-1.0, -1.5, -0.5),
                                failures=1 if h == 3 else 0))  # fmt: skip
        return vr.arena_result(pd.DataFrame(rows))

    above = board(0.3, 0.7)
    tab = arena.closed_loop_table(above).set_index("model")
    assert list(tab.columns) == ["where", "metric", "h=1", "h=2", "h=3", "failed"]
    assert tab.loc["lip", "h=3"] == "12 [+0.50]" and tab.loc["paper", "failed"] == "1 of 9"
    text = arena.section(above, None).text
    assert "up to 3 steps" in text and "at step 3, lip keeps a skill in 1 of 1" in text
    assert "lip keeps a skill in 1 of 1 (robot, case, metric) cells, loses to it in 0" in text
    assert ("paper keeps a skill in 0 of 1 (robot, case, metric) cells, loses to it in 1, "
            "fails steps in 1") in text
    overlap = arena.section(board(-0.2, 0.7), None).text
    assert "lip keeps a skill in 0 of 1 (robot, case, metric) cells, loses to it in 0" in overlap
    below = arena.section(board(-0.9, -0.1), None).text
    assert "lip keeps a skill in 0 of 1 (robot, case, metric) cells, loses to it in 1" in below
    one_step = vr.arena_result(pd.DataFrame([_cell("lip", "g1", "steady", None, "landing_mm",
                                                   (5.0, 4.0, 6.0))]))  # fmt: skip
    assert "**(d) Walking on its own:** not measured" in arena.section(one_step, None).text
    assert not len(arena.closed_loop_table(one_step))


def test_the_paper_against_the_better_template_on_a_planted_table():
    rows = []
    plan = {  # metric -> (paper, lip, alip)
        "landing_mm": ((10.0, 9.0, 11.0), (50.0, 48.0, 52.0), (80.0, 78.0, 82.0)),  # better
        "com_next_mm": ((30.0, 28.0, 32.0), (20.0, 19.0, 21.0), (25.0, 24.0, 26.0)),  # worse
        "vcom_next_mm_s": ((100.0, 90.0, 110.0), (300.0, 290.0, 310.0), (105.0, 95.0, 115.0)),
    }
    for metric, (p, lip, alip) in plan.items():
        rows += [_cell("paper_no_push_off", "g1", "steady", None, metric, p),
                 _cell("lip", "g1", "steady", None, metric, lip),
                 _cell("alip", "g1", "steady", None, metric, alip)]  # fmt: skip
    rows.append(_cell("paper", "g1", "steady", None, "landing_mm", (1.0, 0.5, 1.5), failures=4))
    res = vr.arena_result(pd.DataFrame(rows))
    cmp = arena.paper_vs_templates(res).set_index(["model", "metric"])
    assert cmp.loc[("paper_no_push_off", "landing_mm"), "outcome"] == "better"
    assert cmp.loc[("paper_no_push_off", "landing_mm"), "template"] == "lip"
    assert cmp.loc[("paper_no_push_off", "landing_mm"), "template_over_paper"] == 5.0
    assert cmp.loc[("paper_no_push_off", "com_next_mm"), "outcome"] == "worse"
    # against the better template (ALIP here), whose interval overlaps the paper model's
    assert cmp.loc[("paper_no_push_off", "vcom_next_mm_s"), "template"] == "alip"
    assert cmp.loc[("paper_no_push_off", "vcom_next_mm_s"), "outcome"] == "overlap"
    assert cmp.loc[("paper", "landing_mm"), "outcome"] == "failed"  # no win for a failing model
    best = arena.best_table(res).set_index("metric")
    assert best.loc["landing_mm", "best"] == "paper_no_push_off"  # not the failing 'paper'
    assert best.loc["vcom_next_mm_s", "separated"] == np.False_
    text = arena.section(res, None).text
    assert "paper_no_push_off: better in 1 of 3" in text and "worse in 1" in text


def test_the_report_scores_every_registered_model(monkeypatch, tmp_path):
    """Without a fresh stored leaderboard, the report's arena scores every registered model on
    the folder's logs (the scoring patched at its seam; the folder a copy of the manifest)."""
    import shutil
    from types import SimpleNamespace

    seen = {}

    def fake(folder, models, **kw):
        seen["folder"], seen["models"] = folder, [m.name for m in models]
        seen["horizon"] = kw.get("horizon")
        return SimpleNamespace(leaderboard=pd.DataFrame({"model": ["m"]}))

    shutil.copy(BUNDLED_DIR / "manifest.json", tmp_path / "manifest.json")
    monkeypatch.setattr(arena_result, "read_dataset", lambda folder: [])
    monkeypatch.setattr(arena_result, "run_arena", fake)
    assert arena_result.run_report_arena(tmp_path).leaderboard["model"].tolist() == ["m"]
    assert seen["models"] == model_names() and seen["folder"] == tmp_path
    assert seen["horizon"] == arena_result.REPORT_HORIZON > 1


def test_bad_input_is_refused_naming_the_value(result):
    with pytest.raises(ValueError, match="at least one model"):
        run_arena(BUNDLED_DIR, [])
    with pytest.raises(ValueError, match=r"unknown arena metric.*'nope'.*valid: .*landing_mm"):
        fig_arena_overview(result, ("nope",))
    empty = dataclasses.replace(result, leaderboard=pd.DataFrame())
    with pytest.raises(ValueError, match="has no rows"):
        arena.section(empty, None)


class _Page(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags, self.text = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)


HOSTILE = '<script>window.__pwned=1</script><img src=x onerror="window.__pwned=2">'


def test_html_output_escapes_text(tmp_path):
    board = vr.arena_board()
    board.loc[board["model"] == "alip", "label"] = HOSTILE
    # hostile labels reach the section's text (the models listed) and its tables
    board.loc[board["model"] == "lip", "label"] = "LIP" + HOSTILE
    res = vr.arena_result(board)
    sec = arena.section(res, tmp_path / "figures")
    vs = verdicts(RunResults(arena=res), claims=(claim("alip_heavy_legs"),))
    assert HOSTILE in sec.text
    page = index_html([sec], {"git_revision": "x", "date_utc": "x", "git_dirty": False},
                      tmp_path, 1.0, vs)  # fmt: skip
    p = _Page()
    p.feed(page)
    assert not [t for t, _ in p.tags if t in ("script", "svg", "iframe")]
    assert not [(t, a) for t, a in p.tags if any(k.startswith("on") for k in a)]
    assert not [a for t, a in p.tags if t == "img" and a.get("src") == "x"]
    assert HOSTILE in "".join(p.text)  # the label is on the page, as text
    json.dumps(sec.text)  # plain text


def test_build_report_runs_the_arena_part(tmp_path, monkeypatch):
    """``testbed report --only arena``: the part's computation patched at its public seam (a
    planted result), the section, its figure, its CSV tables and the verdict row written."""
    monkeypatch.setattr(arena_result, "run_report_arena",
                        lambda progress=None: vr.arena_result(vr.arena_board(alip=_WINS)))  # fmt: skip
    from validation.report.build import build_report

    out = build_report(tmp_path, sections={"arena"}, readme=False)
    assert out["sections"] == ["arena"] and not out["failed"]
    rec = json.loads((tmp_path / "verdicts.json").read_text())
    row = {v["key"]: v for v in rec["verdicts"]}["alip_heavy_legs"]
    assert row["status"] == HOLDS and row["anchor"] == "arena"
    assert (tmp_path / "figures" / "arena_leaderboard.png").is_file()
    assert "Reduced-model arena" in (tmp_path / "summary.md").read_text()
    assert sorted(p.name for p in (tmp_path / "data").glob("arena*.csv"))
