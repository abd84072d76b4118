"""Where each claim breaks: the stored study tables (fresh ones read without running a point,
stale ones run again), the metrics of the boundary studies against planted errors (a planted
error in the model moves the crossing or the error), the typed results and their sentences, the
figures, the report section, and input errors naming the value.

The synthetic study's boundary is known in closed form (``validation.experiments.studies.points.
synthetic_boundary``: 5 ms crossed at leg share 0.2); the physical ones run MuJoCo on small
searches (2 repeats, coarse resolution) or on one walk shared by the module.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.study_files import synthetic_boundary_study
from validation.experiments.studies.boundary import Failure, Status, find_boundary, serial
from validation.experiments.studies.spec import StudyError, load_study

ROOT = Path(__file__).resolve().parents[3]
CASE = ROOT / "validation/experiments/studies/walking_case.toml"
STUDY = synthetic_boundary_study(
    "syn_stored",
    range_=(0.05, 0.45),
    extra='[report]\nclaim = "prediction"\nbound_reason = "a synthetic bound"\n',
)


def _write(tmp_path, text=STUDY, name="syn_stored.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def client():
    """An in-process Dask client (one thread): the runner's code path without worker processes."""
    from distributed import Client

    c = Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0")
    yield c
    c.close()


class Counting:
    """``run_study`` wrapped: counts the points it runs."""

    def __init__(self, fn):
        self.fn, self.calls, self.points = fn, 0, 0

    def __call__(self, *a, **kw):
        self.calls += 1
        r = self.fn(*a, **kw)
        self.points += r.submitted
        return r


# ----------------------------------------------------------------------------------------------
# stored tables: fresh read, stale run
# ----------------------------------------------------------------------------------------------


def test_fresh_table_is_read_without_running_a_point_and_a_stale_one_runs(
    tmp_path, client, monkeypatch
):
    from validation.experiments.studies import runner as runmod
    from validation.experiments.studies.store import load_or_run, read_stored
    from validation.experiments.studies.table import study_metadata

    study = load_study(_write(tmp_path))
    path = tmp_path / "store" / "syn_stored.parquet"
    counting = Counting(runmod.run_study)
    monkeypatch.setattr(runmod, "run_study", counting)
    first = load_or_run(study, path, client=client)
    assert first.source == "ran" and "no stored table" in first.stale_reason
    assert first.evaluated == first.result.evaluations > 0 and counting.points == first.evaluated
    meta = study_metadata(path)
    assert meta["spec_hash"] == study.spec_hash and meta["code_hash"] and meta["git_commit"]
    assert meta["code_files"]["validation/experiments/studies/points.py"] and not first.code_changed
    assert abs(first.result.crossing.x - 0.2) <= study.boundary.xtol  # the synthetic truth
    # fresh: read, nothing run, the table not rewritten, the same result
    before = path.read_bytes()
    again = load_or_run(study, path, client=client)
    assert again.source == "read" and again.evaluated == 0 and counting.calls == 1
    assert again.result.evaluated == 0 and again.result.reused == first.result.evaluations
    assert again.result.crossing == first.result.crossing and path.read_bytes() == before
    assert "read from the stored table" in again.provenance_text
    assert read_stored(study, path).result.crossing == first.result.crossing
    # the bound changed: stale, run again; its points are the same, so every row is reused
    s2 = load_study(_write(tmp_path, STUDY.replace("bound = {max = 5.0}", "bound = {max = 6.0}")))
    assert s2.spec_hash != study.spec_hash
    r2 = load_or_run(s2, path, client=client)
    assert r2.source == "ran" and "spec hash" in r2.stale_reason and r2.evaluated == 0
    assert r2.result.crossing.x > first.result.crossing.x  # a looser bound crosses later
    assert study_metadata(path)["spec_hash"] == s2.spec_hash
    # the range widened: stale, and its new points run
    s3 = load_study(_write(tmp_path, STUDY.replace("range = [0.05, 0.45]", "range = [0.02, 0.45]")))
    r3 = load_or_run(s3, path, client=client)
    assert r3.source == "ran" and r3.evaluated > 0 and counting.calls == 3
    assert load_or_run(s3, path, client=client).source == "read" and counting.calls == 3


def test_provenance_names_the_files_of_the_code_that_changed_since(tmp_path):
    from validation.experiments.studies.store import changed_files
    from validation.experiments.studies.table import code_files, code_hash

    files = code_files()
    assert (
        "validation/experiments/studies/points.py" in files and "reduced_model/impact.py" in files
    )
    assert not any(f.startswith(("validation/report", "validation/report/figures")) for f in files)
    assert code_hash(files=files) == code_hash()
    assert changed_files({"code_files": files}) == ()
    then = {**files, "reduced_model/impact.py": "0" * 16, "validation/gone.py": "1" * 16}
    assert changed_files({"code_files": then}) == ("reduced_model/impact.py", "validation/gone.py")
    assert changed_files({"code_hash": "x"}) is None
    study = load_study(_write(tmp_path))
    r = _synthetic(study)
    s = dataclasses.replace(_stored(r, study), code_changed_files=("reduced_model/impact.py",))
    assert s.code_changed and "1 file(s) of the code its points run changed since" in (
        s.provenance_text) and "`reduced_model/impact.py`" in s.provenance_text  # fmt: skip


def test_an_interrupted_table_is_stale_and_resumes_where_it_stopped(tmp_path, client):
    from validation.experiments.studies.runner import run_study
    from validation.experiments.studies.store import StaleTable, load_or_run, read_stored

    study = load_study(_write(tmp_path))
    path = tmp_path / "syn_stored.parquet"
    part = run_study(study, path, client=client, progress=False, max_points=25)
    assert part.analysis is None
    with pytest.raises(StaleTable, match="lacks"):
        read_stored(study, path)
    got = load_or_run(study, path, client=client)
    assert got.source == "ran" and "lacks" in got.stale_reason
    assert got.result.reused == 25 and got.evaluated == got.result.evaluations - 25


def test_stored_path_and_read_refuse_what_is_not_stored(tmp_path):
    from validation.experiments.studies.store import StaleTable, read_stored, stored_path

    plain = load_study(_write(tmp_path, STUDY.split("[report]")[0], "plain.toml"))
    with pytest.raises(ValueError, match="'syn_stored' is not stored: its file has no"):
        stored_path(plain)
    grid = load_study("impact_fidelity", "report")
    with pytest.raises(ValueError, match="no \\[boundary\\] or \\[sensitivity\\]"):
        read_stored(grid, tmp_path / "x.parquet")
    with pytest.raises(StaleTable, match="no stored table nothing.parquet"):
        read_stored(load_study(_write(tmp_path)), tmp_path / "nothing.parquet")


@pytest.mark.parametrize(
    "old, new, match",
    [
        ('claim = "prediction"', 'claim = "the walk"', "field 'report.claim' must be a claim's key"),
        ('claim = "prediction"', "", "field 'report.claim'"),
        ('bound_reason = "a synthetic bound"', 'bound_reason = """two\nlines"""',
         "field 'report.bound_reason' must be one line"),
        ('bound_reason = "a synthetic bound"', 'stored = true', "unknown field\\(s\\) \\['report.stored'\\]"),
    ],
)  # fmt: skip
def test_bad_report_table_is_rejected_naming_the_field(tmp_path, old, new, match):
    assert old in STUDY
    with pytest.raises(StudyError, match=match):
        load_study(_write(tmp_path, STUDY.replace(old, new)))


def test_report_table_changes_no_result():
    """``[report]`` is not part of the spec hash: what it says changes no point."""
    from reduced_model.case import load_toml
    from validation.experiments.studies.spec import parse_study

    s = load_study("boundary_impact_friction")
    assert s.report.claim == "impacts" and "3 %" in s.report.bound_reason
    data = load_toml(Path(s.source))
    data["report"] = {"claim": "theorem1", "bound_reason": "another"}
    other = parse_study(data, s.source, base_dir=Path(s.source).parent)
    assert other.spec_hash == s.spec_hash and other.report.claim == "theorem1"


# ----------------------------------------------------------------------------------------------
# the bundled stored studies and their committed tables
# ----------------------------------------------------------------------------------------------


def test_bundled_stored_studies_declare_their_claim_and_bound():
    from validation.experiments.studies.boundary import MIN_STUDY_REPEATS
    from validation.experiments.studies.store import stored_studies
    from validation.report.claims import CLAIMS

    keys = {c.key for c in CLAIMS}
    names = stored_studies()
    boundary_claims = set()
    for n in names:
        s = load_study(n)
        assert s.report.claim in keys, (n, s.report.claim)
        if s.boundary is not None:
            assert s.boundary.repeats >= MIN_STUDY_REPEATS and s.report.bound_reason
            boundary_claims.add(s.report.claim)
    assert len(boundary_claims) >= 5, boundary_claims
    assert any(load_study(n).sensitivity is not None for n in names)


def test_committed_tables_are_fresh_and_state_five_crossings_with_intervals():
    """What ``testbed report`` reads: every bundled stored study's committed table is that of its
    study file (nothing re-runs), and at least five claims get a crossing with an interval."""
    from validation.experiments.studies.claim_boundaries import claim_boundary, claim_contour
    from validation.experiments.studies.store import read_stored, stored_studies

    crossed = set()
    for n in stored_studies():
        got = read_stored(load_study(n))  # StaleTable if the study file changed since it ran
        assert got.evaluated == 0
        if got.study.boundary is not None and got.study.boundary.second is not None:
            c = claim_contour(got)
            assert c.checks.passed, [x for x in c.checks if not x.passed]
            assert len(c.contour) > 0 or c.status is not Status.CROSSING
        elif got.study.boundary is not None:
            b = claim_boundary(got)
            assert b.checks.passed, [c for c in b.checks if not c.passed]
            for c in b.crossings:
                assert b.range[0] <= c.low <= c.x <= c.high <= b.range[1]
                crossed.add(b.claim)
    assert len(crossed) >= 5, crossed


# ----------------------------------------------------------------------------------------------
# planted errors in the model move the crossing (Eq. 27, Theorem 1) or the error (walking)
# ----------------------------------------------------------------------------------------------


def _search(study, f, **kw):
    """A small search of ``study``'s boundary (2 repeats) with point function ``f``."""
    from validation.experiments.cases import parse_validation_case

    b = study.boundary

    def point(x, seed):
        p = study.point_at({b.parameter: x}, seed)
        out = f(parse_validation_case(p.data, study.case))
        return b.outcome({"status": "ok", **out})

    return find_boundary(serial(point), *b.range, bound=b.bound, criterion=b.criterion,
                         repeats=2, name=b.parameter, **kw)  # fmt: skip


def test_a_planted_error_in_eq27_moves_the_friction_crossing(tmp_path, monkeypatch):
    """Eq. 27 on an inertia 2 % too large predicts a 2 % larger loss at every drop: the claim
    breaks up to a higher friction (measured 0.105 -> 0.139 on these 4 drops); 5 % too large:
    it breaks on the whole range."""
    import validation.experiments.measure.impacts as imp
    from validation.experiments.studies.points import drops_fidelity

    src = (ROOT / "validation/experiments/studies/boundary_impact_friction.toml").read_text()
    text = src.replace('"validation.count" = 12', '"validation.count" = 4').replace(
        "range = [0.02, 0.3]", "range = [0.04, 0.2]")  # fmt: skip
    study = load_study(_write(tmp_path, text, "imp.toml"))
    clean = _search(study, drops_fidelity, xtol=0.01, initial=3)
    assert clean.status is Status.CROSSING, clean.message
    orig = imp.impact
    monkeypatch.setattr(imp, "impact", lambda M, A, T, **kw: orig(1.02 * M, A, T, **kw))
    high = _search(study, drops_fidelity, xtol=0.01, initial=3)
    assert high.status is Status.CROSSING and high.crossing.x > clean.crossing.x + 0.02
    monkeypatch.setattr(imp, "impact", lambda M, A, T, **kw: orig(1.05 * M, A, T, **kw))
    worse = _search(study, drops_fidelity, xtol=0.01, initial=3)
    assert worse.status is Status.BREAKS_EVERYWHERE, worse.message


def test_a_planted_trail_error_in_theorem1_moves_the_rolling_crossing(tmp_path, monkeypatch):
    """The reduced model's trail shifted by 0.3 mm (0.11 % of the 266 mm roll) leaves the 0.1 %
    bound at every friction; unshifted, the claim holds above the friction the roll needs."""
    import reduced_model.case as rc
    from validation.experiments.studies.claim_points import rolling_fidelity

    study = load_study("boundary_rolling_friction")
    clean = _search(study, rolling_fidelity, xtol=0.04, initial=3, probability=0.5)
    assert clean.status is Status.CROSSING and 0.04 < clean.crossing.x < 0.15, clean.message
    orig = rc.budgeted_rolling

    def shifted(*a, **kw):
        r = orig(*a, **kw)
        t = r.table.copy()
        t["contact_floor_x_m"] += 3e-4
        return dataclasses.replace(r, table=t)

    monkeypatch.setattr(rc, "budgeted_rolling", shifted)
    planted = _search(study, rolling_fidelity, xtol=0.04, initial=3, probability=0.5)
    assert planted.status is Status.BREAKS_EVERYWHERE, planted.message
    assert planted.table["value"].min() > 0.1


@pytest.fixture(scope="module")
def walk_point():
    """One walk of the step-time study's case (legs 10 % of the mass, repeat 0), shared."""
    from validation.experiments.cases import parse_validation_case
    from validation.experiments.studies.claim_points import walk_case

    s = load_study("boundary_step_time_legs")
    case = parse_validation_case(s.point_at({"validation.leg_share": 0.1}, 0).data, s.case)
    return case, walk_case(case)


def test_walking_prediction_measures_the_causal_predictor_and_a_planted_delay(
    walk_point, monkeypatch
):
    import reduced_model.models.paper as paper
    from validation.experiments.studies import claim_points as cp

    case, run = walk_point
    monkeypatch.setattr(cp, "walk_case", lambda c: run)
    clean = cp.walking_prediction(case)
    assert (
        clean["walked"] == 1.0 and clean["causal_steps"] >= 3 and clean["causal_steps_failed"] == 0
    )
    assert 0.01 < clean["step_time_ms_causal"] < 10.0 and 0.5 < clean["landing_mm_causal"] < 100
    orig = paper.predict_causal

    def late(*a, **kw):
        return [dataclasses.replace(p, t_step=p.t_step + 0.03) for p in orig(*a, **kw)]

    # the scored model's own predictor, 30 ms late at every step
    monkeypatch.setattr(paper, "predict_causal", late)
    planted = cp.walking_prediction(case)
    # 30 ms late at every step: the mean error is at least 30 ms less the clean one's
    assert planted["step_time_ms_causal"] > 30.0 - clean["step_time_ms_causal"]
    assert planted["step_time_ms_causal"] > clean["step_time_ms_causal"] + 20.0


def test_walking_geometry_measures_eq29_and_a_planted_axis_rotation(walk_point, monkeypatch):
    import validation.experiments.walking.predict as wp
    from reduced_model.spatial import so3_exp
    from validation.experiments.studies import claim_points as cp

    case, run = walk_point
    monkeypatch.setattr(cp, "walk_case", lambda c: run)
    clean = cp.walking_geometry(case)
    assert clean["walked"] == 1.0 and clean["step_pairs"] >= 2
    assert 0.01 < clean["eq29_heading_err_max_deg"] < 2.0  # a straight walk: Eq. 29 holds
    orig = wp.predict_variants
    R = so3_exp(np.array([0.0, 0.0, np.radians(5.0)]))

    def turned(*a, **kw):
        out = orig(*a, **kw)
        return {k: [dataclasses.replace(p, w_plus_pred=R @ p.w_plus_pred) for p in v]
                for k, v in out.items()}  # fmt: skip

    monkeypatch.setattr(wp, "predict_variants", turned)
    planted = cp.walking_geometry(case)
    # both rolling axes turned by 5 deg: Eq. 29's direction turns by 5 deg
    assert planted["eq29_heading_err_max_deg"] > clean["eq29_heading_err_max_deg"] + 3.0


def test_walking_kind_turn_rate_reaches_the_gait_and_is_range_checked():
    from reduced_model.case import CaseError, load_toml
    from validation.experiments.cases import parse_validation_case

    data = load_toml(CASE)
    data["validation"]["turn_rate_rad_s"] = 0.1
    p = parse_validation_case(data, "t").params
    g = p.gait()
    assert g.turn_rate_rad_s == 0.1 and g.turn_start_s == 0.0 and g.v_des == p.v_des
    data["validation"]["turn_rate_rad_s"] = 2.5
    with pytest.raises(CaseError, match="validation.turn_rate_rad_s"):
        parse_validation_case(data, "t")


@pytest.mark.parametrize(
    "value, match", [(-0.1, "must be > 0, got -0.1"), (7.0, "must be in \\(0, 5\\] .*got 7")]
)
def test_mujoco_friction_is_checked_naming_the_field(value, match):
    from reduced_model.case import CaseError, load_toml
    from validation.experiments.cases import parse_validation_case

    data = load_toml(ROOT / "validation/experiments/cases/drops_section5.toml")
    data["mujoco"]["friction"] = value
    with pytest.raises(CaseError, match=f"field 'mujoco.friction' {match}"):
        parse_validation_case(data, "t")


def test_mujoco_friction_sets_only_the_sliding_coefficient():
    from mujoco_models.profiles import get_profile
    from reduced_model.case import load_toml
    from validation.experiments.cases import parse_validation_case

    data = load_toml(ROOT / "validation/experiments/cases/section5_optimum.toml")
    data["mujoco"]["friction"] = 0.4
    case = parse_validation_case(data, "t")
    prof = get_profile(case.profile, **case.profile_overrides)
    assert prof.friction == (0.4, 0.1, 0.0001) and prof.condim == 4  # no_spin's torsion kept


# ----------------------------------------------------------------------------------------------
# typed results, checks, sentences, figures, the section
# ----------------------------------------------------------------------------------------------


def _stored(result, study):
    from validation.experiments.studies.store import StoredStudy

    return StoredStudy(study=study, result=result, table=result.table, path=Path("x.parquet"),
                       source="read", meta={"git_commit": "abc", "spec_hash": "123"},
                       evaluated=0)  # fmt: skip


def _synthetic(study, offset=0.0, fall=0.35):
    def f(x, seed):
        if x > fall:
            return Failure("walked = 0 leaves its failure bound walked >= 1")
        e = np.random.default_rng([seed, 5]).normal(0, 0.5)
        return max(5.0 + 30 * (x - 0.2) + offset + e, 0.1)

    b = study.boundary
    return find_boundary(serial(f), *b.range, bound=b.bound, xtol=b.xtol, repeats=10,
                         name=b.parameter)  # fmt: skip


def test_claim_boundary_states_where_the_claim_holds_with_its_interval(tmp_path):
    from validation.experiments.studies.claim_boundaries import claim_boundary
    from validation.report.sections.boundaries import crossing_sentence

    study = load_study(_write(tmp_path))
    b = claim_boundary(_stored(_synthetic(study), study))
    assert b.status is Status.CROSSING and b.claim == "prediction"
    c = b.crossing
    assert abs(c.x - 0.2) <= b.xtol and c.low <= c.x <= c.high and c.breaks_above
    assert b.holds == ((0.05, c.x),) and b.grid_ratio == b.grid_evaluations / b.evaluations > 1
    assert b.checks.passed and len(b.failures) == 1 and b.failures["repeats"].iloc[0] > 0
    s = crossing_sentence(b)
    assert s.startswith("Error exceeds 5 ms for the legs' share of the total mass above **")
    assert f"**{100 * c.x:.3g} %** (95 % interval {100 * c.low:.3g} % to" in s
    # breaks everywhere, holds everywhere: said as such, with the extreme error
    worse = claim_boundary(_stored(_synthetic(study, offset=50.0), study))
    assert worse.status is Status.BREAKS_EVERYWHERE and worse.holds == ()
    assert "breaks on the whole range" in crossing_sentence(worse)
    better = claim_boundary(_stored(_synthetic(study, offset=-50.0, fall=1.0), study))
    assert better.status is Status.HOLDS_EVERYWHERE and better.holds == ((0.05, 0.45),)
    assert "holds on the whole range" in crossing_sentence(better)


def test_error_floor_check_fails_when_the_error_collapses(tmp_path):
    """An error of zero on the holding side is a comparison of the model with itself."""
    from validation.experiments.studies.claim_boundaries import claim_boundary

    study = load_study(_write(tmp_path))

    def f(x, seed):
        return 0.0 if x < 0.2 else 10.0 + np.random.default_rng([seed]).normal(0, 0.1)

    r = find_boundary(serial(f), *study.boundary.range, bound={"max": 5.0}, xtol=0.05,
                      repeats=10, name="validation.leg_share")  # fmt: skip
    b = claim_boundary(_stored(r, study))
    assert not b.checks.error_floor.passed and b.checks.resolved.passed


def test_figures_name_their_axes_and_colour_bar(tmp_path):
    from validation.experiments.studies.claim_boundaries import claim_boundary
    from validation.report.figures.boundaries import boundary_map, holds_summary_figure
    from validation.report.figures.style import save

    study = load_study(_write(tmp_path))
    b = claim_boundary(_stored(_synthetic(study), study))
    fig = boundary_map(b, study)
    labels = [a.get_xlabel() for a in fig.axes] + [a.get_ylabel() for a in fig.axes]
    assert "the legs' share of the total mass [%]" in labels
    assert any(lab.startswith("error [ms]") or lab == "error [ms]" for lab in labels)  # colour bar
    assert save(fig, tmp_path / "m.png").stat().st_size > 20_000
    fig = holds_summary_figure([("Walking", b, study)])
    title = fig.axes[0].get_title(loc="left")
    assert title.startswith("Walking: holds below") and "% (95 % interval" in title
    assert save(fig, tmp_path / "s.png").stat().st_size > 10_000


def test_section_states_each_crossing_and_the_grid_ratio(tmp_path):
    from validation.experiments.studies.claim_boundaries import ClaimBoundaries, claim_boundary
    from validation.report.sections.boundaries import section

    study = load_study(_write(tmp_path))
    b = claim_boundary(_stored(_synthetic(study), study))
    res = ClaimBoundaries(boundaries=(b,), sensitivities=(), errors={"broken": "ValueError: x"},
                          wall_s=0.0)  # fmt: skip
    sec = section(res, tmp_path / "fig")
    assert sec.key == "boundaries" and sec.first_screen == sec.figures[0]
    assert "Walking: the reduced model predicts the next step" in sec.text
    assert f"{b.grid_ratio:.1f}x fewer" in sec.text and "a synthetic bound" in sec.text
    assert "`broken` could not be read or run" in sec.text
    assert "bound" in sec.figures[1][0] and "<= 5 ms" in sec.figures[1][0]
    table = sec.tables[0][1]
    assert table.loc[0, "crossing"] == pytest.approx(100 * b.crossing.x)
    assert table.loc[0, "grid_over_search"] == pytest.approx(b.grid_ratio)
    assert [c for c in sec.checks if not c.passed][0].name == "boundaries: study broken ran"


def test_first_screen_shows_the_summary_figure(tmp_path):
    from validation.report.html import index_html
    from validation.report.markdown import summary_markdown
    from validation.report.section import Section

    png = tmp_path / "figures" / "s.png"
    png.parent.mkdir()
    png.write_bytes(b"\x89PNG\r\n\x1a\n")
    sec = Section("boundaries", "Where each claim breaks", first_screen=("holds here", png))
    prov = {"git_revision": "x", "git_dirty": False, "date_utc": "now", "platform": "p",
            "cpu_count": 2, "python": "3", "packages": {}}  # fmt: skip
    md = summary_markdown([sec], prov, tmp_path, 1.0, vs=[], perf=None)
    page = index_html([sec], prov, tmp_path, 1.0, [])
    assert 'src="figures/s.png"' in page and 'href="#boundaries"' in page
    assert md.count("figures/s.png") == 0  # no verdicts, no first screen in summary.md
    from validation.report.run_results import RunResults
    from validation.report.verdicts import verdicts

    md = summary_markdown([sec], prov, tmp_path, 1.0, vs=verdicts(RunResults()), perf=None)
    head = md.split("## Provenance")[0]
    assert "![holds here](figures/s.png)" in head and "(#boundaries)" in head


def test_sensitivity_result_and_its_figure(tmp_path):
    from validation.experiments.studies.claim_boundaries import claim_sensitivity
    from validation.experiments.studies.sensitivity import sobol
    from validation.report.figures.boundaries import sensitivity_figure
    from validation.report.figures.style import save

    study = load_study("sensitivity_impact")

    def f(x, seed):
        mu, w, tau, zeta = x
        return 0.02 + 0.3 * max(0.1 - mu, 0) + 0.001 * w + 0.5 * tau

    r = sobol(serial(f), dict(study.sensitivity.parameters), n=64)
    cs = claim_sensitivity(_stored(r, study))
    assert cs.claim == "impacts" and cs.checks.passed
    lead = cs.indices.sort_values("ST").iloc[-1]["parameter"]
    assert lead == "mujoco.friction"
    fig = sensitivity_figure(cs, study)
    assert any("friction" in t.get_text() for t in fig.axes[0].get_yticklabels())
    assert save(fig, tmp_path / "x.png").stat().st_size > 10_000


def test_sobol_intervals_are_the_same_at_every_analysis_of_seed_0():
    """SALib seeds its Sobol bootstrap only with a truthy seed; the analysis of seed 0 must not
    draw other intervals each time the report recomputes it."""
    from validation.experiments.studies.sensitivity import sobol

    def f(x, seed):
        return x[0] + 0.3 * x[1] ** 2 + 0.1 * x[0] * x[2]

    pars = {"a": (0.0, 1.0), "b": (0.0, 1.0), "c": (0.0, 1.0)}
    one, two = (sobol(serial(f), pars, n=32, seed=0) for _ in range(2))
    pd.testing.assert_frame_equal(one.indices, two.indices)


# ----------------------------------------------------------------------------------------------
# two-parameter studies: the contour as the report states it
# ----------------------------------------------------------------------------------------------

STUDY_2D = synthetic_boundary_study(
    "syn_contour",
    range_=(0.05, 0.45),
    extra='second = {parameter = "validation.torso_com_height_m", range = [0.0, 0.1], '
    'xtol = 0.02}\n[report]\nclaim = "prediction"\nbound_reason = "a synthetic bound"\n',
)


def _contour(study, offset=0.0):
    """The synthetic error ``5 + 30 (leg share + torso height - 0.2) + offset`` (ms) over both
    parameters: the 5 ms contour is the line ``leg share = 0.2 - torso height``."""
    from validation.experiments.studies.boundary import find_contour

    def f(xy, seed):
        x, y = xy
        e = np.random.default_rng([seed, 5]).normal(0, 0.5)
        return max(5.0 + 30 * (x + y - 0.2) + offset + e, 0.1)

    b = study.boundary
    return find_contour(serial(f), (b.range, b.second[1]), bound=b.bound, tol=(b.xtol, b.second[2]),
                        repeats=10, names=(b.parameter, b.second[0]))  # fmt: skip


def test_claim_contour_states_the_crossing_at_both_ends_of_the_second_parameter(tmp_path):
    """The line leg share = 0.2 - torso height: at torso height 0 the claim breaks above leg
    share ~0.2, at 0.1 above ~0.1; breaking and holding everywhere are said as such; the
    checks pass, and a band collapsed to a point fails its check."""
    from validation.experiments.studies.claim_boundaries import claim_contour
    from validation.report.sections.boundaries import contour_sentence

    study = load_study(_write(tmp_path, STUDY_2D, "syn_contour.toml"))
    c = claim_contour(_stored(_contour(study), study))
    assert c.status is Status.CROSSING and c.checks.passed, [x for x in c.checks if not x.passed]
    k = c.crossings_along_first()
    heights = k["validation.torso_com_height_m"]
    assert heights.max() - heights.min() >= 0.05  # the contour spans the second parameter
    for y in (heights.min(), heights.max()):
        row = k[k["validation.torso_com_height_m"] == y].iloc[0]
        assert abs(row["validation.leg_share"] - (0.2 - y)) <= c.tol[0]
        assert c.breaks_below_first(float(y)) is False  # the error grows with the leg share
    s = contour_sentence(c)
    lo = k["validation.torso_com_height_m"].min()
    first = k[k["validation.torso_com_height_m"] == lo].iloc[0]
    assert (f"for the legs' share of the total mass above **{100 * first['validation.leg_share']:.3g} %**"
            in s), s  # fmt: skip
    assert f"The contour crosses {len(c.contour)} cell edges" in s
    worse = claim_contour(_stored(_contour(study, offset=50.0), study))
    assert worse.status is Status.BREAKS_EVERYWHERE and "breaks over the whole of" in (
        contour_sentence(worse))
    better = claim_contour(_stored(_contour(study, offset=-50.0), study))
    assert better.status is Status.HOLDS_EVERYWHERE and "holds over the whole of" in (
        contour_sentence(better))
    flat = dataclasses.replace(c.result, contour=c.contour.assign(**{
        "validation.leg_share_low": c.contour["validation.leg_share"],
        "validation.leg_share_high": c.contour["validation.leg_share"],
        "validation.torso_com_height_m_low": c.contour["validation.torso_com_height_m"],
        "validation.torso_com_height_m_high": c.contour["validation.torso_com_height_m"]}))  # fmt: skip
    assert not claim_contour(_stored(flat, study)).checks.interval_not_collapsed.passed
    with pytest.raises(ValueError, match="a two-parameter"):
        claim_contour(_stored(_synthetic(load_study(_write(tmp_path))), study))


def test_section_shows_a_contour_with_its_map_and_table(tmp_path):
    from validation.experiments.studies.claim_boundaries import (
        ClaimBoundaries,
        claim_boundary,
        claim_contour,
    )
    from validation.report.sections.boundaries import section

    one = load_study(_write(tmp_path))
    two = load_study(_write(tmp_path, STUDY_2D, "syn_contour.toml"))
    b = claim_boundary(_stored(_synthetic(one), one))
    c = claim_contour(_stored(_contour(two), two))
    res = ClaimBoundaries(boundaries=(b,), sensitivities=(), errors={}, wall_s=0.0,
                          contours=(c,))  # fmt: skip
    sec = section(res, tmp_path / "fig")
    assert "over two parameters** (`syn_contour`)" in sec.text
    assert "Over the 2 boundary studies" in sec.text
    assert res.evaluations == b.evaluations + c.evaluations
    cap, path = next(f for f in sec.figures if "syn_contour" in str(f[1]))
    assert path.stat().st_size > 20_000 and "the contour where it crosses the bound" in cap
    from validation.report.figures.boundaries import contour_map

    fig = contour_map(c, two)
    fig_labels = [a.get_xlabel() for a in fig.axes] + [a.get_ylabel() for a in fig.axes]
    assert "the legs' share of the total mass [%]" in fig_labels
    assert any(lab.startswith("error") and "[ms]" in lab for lab in fig_labels)  # colour bar
    name, table = next(t for t in sec.tables if t[0].startswith("contour of syn_contour"))
    assert len(table) == len(c.contour)
    assert {x.name for x in c.checks} <= {x.name for x in sec.checks}
