"""The verdict rows, each decided by its claim's own criterion (:mod:`validation.report.claims`):
every row flipped both ways by perturbing the one value of the typed results its criterion reads,
failed as invalid data by a failing guard check, ``not run`` without its part, loud on a renamed
field; the declared table itself (provenance, a guard never on the criterion's metric, the docs'
copy); timings out of the claims."""

from __future__ import annotations

import dataclasses
import re

import pytest

from tests import verdict_results as vr
from validation.experiments.walking.result_checks import WalkingChecks
from validation.experiments.walking.study_result import ImpactEnergy
from validation.report import readings
from validation.report.claims import CLAIMS
from validation.report.performance import performance
from validation.report.verdicts import FAILS, HOLDS, HOLDS_UNDER, NOT_RUN, verdicts
from validation.results import CaseChecks, CheckSet, Metrics


def _by_key(results) -> dict:
    return {v.key: v for v in verdicts(results)}


def test_rows_on_a_run_like_the_reports():
    v = _by_key(vr.run_like_the_report())
    assert {k: (x.status, x.conditions) for k, x in v.items()} == {
        "eq2": (HOLDS, ""),
        "impacts": (HOLDS, ""),
        "theorem1": (HOLDS, ""),
        "hyp2": (HOLDS_UNDER, "joints welded through the impact"),
        "hyp5": (FAILS, ""),
        "prediction": (FAILS, ""),
        "humanoid": (FAILS, ""),
        "gait": (FAILS, ""),
        "design": (HOLDS, ""),
        "alip_heavy_legs": (FAILS, ""),
    }
    # the key number is the deciding criterion's value, with its bound
    assert v["impacts"].value == pytest.approx(1.7) and v["impacts"].bound == "<= 3 %"
    assert v["theorem1"].value == pytest.approx(100 * 0.027 / 266) and v["theorem1"].unit == "%"
    assert v["hyp2"].value == pytest.approx(2.3)  # held under welded joints: the value there
    assert v["hyp5"].value == pytest.approx(28.0)  # the largest miss, never the best share
    assert v["prediction"].value == pytest.approx(-0.44)  # the median cell, not the best (0.72)
    assert v["humanoid"].value == pytest.approx(18.8) and v["humanoid"].bound == "<= 10 mm"
    assert v["gait"].value == pytest.approx(3.9) and v["gait"].bound == "<= 2 deg"
    assert v["design"].value == pytest.approx(0.0196) and v["design"].anchor == "section5"
    # the texts keep the run's numbers with units, the criterion and how far it is missed
    # the servo-held criterion reads the contact's dissipation (968 %, missed by 965 %); the
    # KE + PE drop's 246 % is stated beside it, and every window
    assert "968 %" in v["hyp2"].text and "missed by 965 %" in v["hyp2"].text
    assert "246 %" in v["hyp2"].text and "3 ms to 5 ms" in v["hyp2"].text
    # hypothesis 5 reads the contact's dissipation (28 %, 24 %), the KE + PE drop beside it
    assert "-28 % with legs at 1 % (1.9 ms), -24 % with legs at 30 %" in v["hyp5"].text
    assert "(the servos' work included; not the criterion) Eq. 27 misses 51 % at 1 %, 58 % at 30 %" in (
        v["hyp5"].text)
    assert "5 of 12 (case, metric) cells" in v["prediction"].text
    assert "G1 10.5 mm, TALOS 18.8 mm" in v["humanoid"].text
    assert "missed by 1.9 deg" in v["gait"].text and "21 deg turn" in v["gait"].text
    assert "266 mm roll" in v["theorem1"].text and "22 robot postures" in v["eq2"].text
    d = v["design"].text
    assert "0.2289 m" in d and "0.274 m" in d and "1.22 rad/s" in d and "d = 0" in d
    assert "fitted, not predicted" in d and "two free parameters" in d
    assert "no solution at 13 (no sign change" in d and "the solver failed at 0" in d
    # the smallest separation of ALIP below LIP over the heavy-leg cases (steady: 234 - 307)
    assert v["alip_heavy_legs"].value == pytest.approx(234.0 - 307.0)
    assert "ALIP 305 mm/s [301, 307]" in v["alip_heavy_legs"].text
    assert all(x.criterion and x.provenance for x in v.values())


def _gait(r, err):
    walking = r.walking
    return vr.with_part(r, "walking", tables=dataclasses.replace(
        walking.tables, turn_geo=vr.turn_geo(err29_max=err)))  # fmt: skip


def _skills(r, k):
    skill = {c: dict.fromkeys(ms, k) for c, ms in vr.SKILL.items()}
    return vr.with_part(r, "walking", skill=vr.skill_table(skill))


def _misses(r, light, heavy):
    """Eq. 27 off MuJoCo's heel-strike contact dissipation by ``light`` and ``heavy``."""
    energy = tuple(dataclasses.replace(e, eq27_contact_rel_err=m)
                   for e, m in zip(r.walking.impact_energy, (light, heavy), strict=True))  # fmt: skip
    return vr.with_part(r, "walking", impact_energy=energy)


def _humanoid(r, **errors):
    red = dataclasses.replace(r.g1_walking.reduced, side_by_side=vr.side_by_side(**errors))
    return vr.with_part(r, "g1_walking", reduced=red)


def _servo(r, over, welded=0.023):
    """Eq. 27 over the servo-held contact dissipation by ``over``, ``welded`` its welded error."""
    r = vr.with_part(r, "humanoid_drop", impacts=vr.humanoid_impacts(over))
    return vr.with_metric(r, "humanoid_drop", contact_rel_err_eq27_max=welded)


def _arena(r, **kw):
    return vr.with_part(r, "arena", leaderboard=vr.arena_board(**kw))


#: ALIP's heavy-leg errors well below LIP's, intervals disjoint
_ALIP_WINS = {"steady": (120.0, 115.0, 125.0), "push": (150.0, 140.0, 160.0)}

#: (row, perturbation, status it gives): every row made to hold and made to fail
FLIPS = [
    ("eq2", lambda r: vr.with_part(r, "robots", worst_rel_diff=1e-6), FAILS),
    ("eq2", lambda r: vr.with_part(r, "robots", worst_rel_diff=1e-15), HOLDS),
    ("impacts", lambda r: vr.with_metric(r, "drops_section5", loss_rel_err_eq27_max=0.05), FAILS),
    # no lower edge: agreement within 0.1 % holds, though the case's regression band fails
    ("impacts", lambda r: vr.with_case_check(vr.with_metric(
        r, "drops_section5", loss_rel_err_eq27_max=0.001), "drops_section5",
        "loss_rel_err_eq27_max", 0.001), HOLDS),  # fmt: skip
    ("theorem1", lambda r: vr.with_metric(r, "heel_to_toe", trail_max_mm=0.5), FAILS),
    ("theorem1", lambda r: vr.with_metric(r, "heel_to_toe", trail_max_mm=0.001), HOLDS),
    ("hyp2", lambda r: _servo(r, 1.015), HOLDS),  # servo-held joints within 1.5 %
    ("hyp2", lambda r: _servo(r, 10.68, welded=0.05), FAILS),  # not even welded
    ("hyp5", lambda r: _misses(r, 0.015, 0.015), HOLDS),  # Eq. 27 misses 1.5 %
    ("hyp5", lambda r: _misses(r, 0.95, 0.95), FAILS),  # misses 95 %, growing or not
    ("hyp5", lambda r: _misses(r, 0.01, 0.58), HOLDS_UNDER),  # met with light legs only
    ("prediction", lambda r: _skills(r, 0.3), HOLDS),
    ("prediction", lambda r: _skills(r, -0.3), FAILS),
    ("humanoid", lambda r: _humanoid(r, trail=(5.0, 8.0)), HOLDS),
    ("humanoid", lambda r: _humanoid(r, trail=(1e4, 8.0)), FAILS),  # a 10 m trail
    ("humanoid", lambda r: _humanoid(r, trail=(5.0, 8.0), step_time=(1000.0, 5.0)), FAILS),
    ("humanoid", lambda r: _humanoid(r, trail=(5.0, 8.0), eq29=(90.0, 1.8)), FAILS),
    ("gait", lambda r: _gait(r, 1.5), HOLDS),
    ("gait", lambda r: _gait(r, 0.5), HOLDS),  # no floor on the criterion's own metric
    ("gait", lambda r: _gait(r, 3.9), FAILS),
    ("gait", lambda r: _gait(r, 7.9), FAILS),
    ("design", lambda r: vr.with_metric(r, "section5_optimum", d_mujoco_mm=2.0), FAILS),
    ("design", lambda r: vr.with_part(r, "section5", optimum=dataclasses.replace(
        r.section5.optimum, d_fast_m=1e-6)), FAILS),  # fmt: skip
    ("design", lambda r: vr.with_metric(r, "section5_optimum", d_mujoco_mm=0.5), HOLDS),
    ("alip_heavy_legs", lambda r: _arena(r, alip=_ALIP_WINS), HOLDS),
    # ALIP below LIP on its mean, but the intervals overlap: not decided for ALIP
    (
        "alip_heavy_legs",
        lambda r: _arena(r, alip={**_ALIP_WINS, "push": (265.0, 255.0, 275.0)}),
        FAILS,
    ),
]


@pytest.mark.parametrize("key, perturb, status", FLIPS)
def test_a_row_follows_its_criterion(key, perturb, status):
    base = vr.run_like_the_report()
    v = _by_key(perturb(base))
    assert v[key].status == status, v[key].text
    if status == FAILS:
        assert v[key].text.startswith("fails:") and "missed by" in v[key].text
    if status == HOLDS_UNDER:
        assert v[key].conditions == "legs at most 1 % of the mass" and v[key].value == 1.0
    # the perturbation reaches no other row
    others = {k: x.status for k, x in v.items() if k != key}
    assert others == {k: x.status for k, x in _by_key(base).items() if k != key}


def test_every_row_flips_both_ways():
    both = {k for k, _, s in FLIPS if s in (HOLDS, HOLDS_UNDER)} & {k for k, _, s in FLIPS
                                                                  if s == FAILS}  # fmt: skip
    assert both == {c.key for c in CLAIMS}


def _holding(key):
    """The report's run with row ``key`` made to hold."""
    r = vr.run_like_the_report()
    return {"hyp2": lambda: _servo(r, 1.015), "hyp5": lambda: _misses(r, 0.015, 0.015),
            "prediction": lambda: _skills(r, 0.3),
            "humanoid": lambda: _humanoid(r, trail=(5.0, 8.0)),
            "gait": lambda: _gait(r, 1.5),
            "alip_heavy_legs": lambda: _arena(r, alip=_ALIP_WINS)}.get(key, lambda: r)()  # fmt: skip


#: (row, a guard check broken: (kind, part, name, value), the check's name)
BROKEN = [
    ("eq2", ("check", "robots", "postures_compared", 3.0), "robots: postures compared"),
    ("impacts", ("case", "drops_section5", "twist_err_rel_max", 0.0),
     "drops_section5: twist_err_rel_max"),
    ("theorem1", ("case", "heel_to_toe", "penetration_max_um", 50.0),
     "heel_to_toe: penetration_max_um"),
    ("theorem1", ("check", "convergence", "trail_shrinks_along_a", 1.3), "convergence: trail"),
    ("hyp2", ("case", "humanoid_drop", "eq26_vs_eq27_max", 1e-3),
     "humanoid_drop: eq26_vs_eq27_max"),
    ("hyp5", ("check", "walking", "all_leg_shares_walk", 0.0), "all_leg_shares_walk"),
    ("prediction", ("check", "walking", "causal_steps_failed", 2.0), "causal_steps_failed"),
    ("humanoid", ("check", "g1_walking", "steps_without_fall", 5.0), "steps_without_fall"),
    ("humanoid", ("check", "g1_walking", "reduced.g1_landing_err", 1.0), "g1_landing_err"),
    ("gait", ("check", "walking", "turn_heading_range", 12.0), "turn_heading_range"),
    ("design", ("check", "section5", "d_reference", 1e-3), "section5: d by the reference"),
    ("design", ("case", "section5_optimum", "penetration_max_um", 40.0),
     "section5_optimum: penetration_max_um"),
    ("alip_heavy_legs", ("check", "arena", "logs_fell", 1.0), "arena: logs that stopped"),
    ("alip_heavy_legs", ("check", "arena", "repeats_min", 2.0), "arena: fewest seeded repeats"),
]  # fmt: skip


@pytest.mark.parametrize("key, broken, name", BROKEN)
def test_a_failing_guard_makes_its_row_fail_as_invalid_data(key, broken, name):
    r = _holding(key)
    assert _by_key(r)[key].status in (HOLDS, HOLDS_UNDER)
    kind, part, check, value = broken
    if kind == "case":
        r = vr.with_case_check(r, part, check, value)
    else:
        r = vr.with_check(r, part, check, value)
    v = _by_key(r)[key]
    assert v.status == FAILS and v.text.startswith("fails (invalid data):"), v.text
    assert any(name in x for x in v.invalid) and name in v.text


def test_every_row_has_a_guard_tested():
    assert {k for k, _, _ in BROKEN} == {c.key for c in CLAIMS}


def test_a_nan_criterion_is_invalid_data():
    r = vr.with_metric(vr.run_like_the_report(), "drops_section5",
                       loss_rel_err_eq27_max=float("nan"))  # fmt: skip
    v = _by_key(r)["impacts"]
    assert v.status == FAILS and "nan (not measured)" in v.text and v.invalid


def test_missing_parts_are_not_run_and_say_why():
    r = dataclasses.replace(vr.run_like_the_report(), walking=None, robots=None)
    v = _by_key(r)
    assert v["hyp5"].status == v["gait"].status == v["eq2"].status == NOT_RUN
    assert v["hyp5"].text == "not run: section `walking` not run"
    assert v["hyp5"].anchor == "" and v["hyp5"].value is None
    assert v["theorem1"].status == HOLDS  # reads no missing part
    failed = dataclasses.replace(r, failed={"walking": "RuntimeError: fell"})
    assert "section `walking` failed: RuntimeError: fell" in _by_key(failed)["gait"].text
    # a part that is there but too short to compare
    short = vr.with_part(vr.run_like_the_report(), "g1_walking", reduced=None)
    assert _by_key(short)["humanoid"].status == NOT_RUN
    # ... unless a guard says the data is broken
    fell = vr.with_check(short, "g1_walking", "steps_without_fall", 3.0)
    assert _by_key(fell)["humanoid"].status == FAILS


def test_the_bench_is_no_verdict():
    r = vr.run_like_the_report()
    assert "speed" not in _by_key(r)
    bench = r.bench
    slow = tuple(dataclasses.replace(t, met=False, value=1.0) for t in bench.targets)
    r2 = dataclasses.replace(r, bench=dataclasses.replace(bench, targets=slow))
    assert [x.status for x in verdicts(r2)] == [x.status for x in verdicts(r)]
    perf = performance(r2)
    assert len(perf.rows) == 2 and not any(x.met for x in perf.rows)
    assert "135x faster" in performance(r).text and "not claims of the paper" in perf.text
    assert performance(dataclasses.replace(r, bench=None)) is None


def _contact(r, factor):
    """The humanoid drop's servo-held contact dissipation times ``factor``, nothing else."""
    df = r.cases["humanoid_drop"].impacts.copy()
    servo = df["joints"] != "weld"
    df.loc[servo, "contact_dissipation_J"] *= factor
    return vr.with_part(r, "humanoid_drop", impacts=df)


def test_hypothesis_2_reads_the_contact_part():
    """Moving only the servo-held contact dissipation flips the row both ways (held under welded
    joints <-> holds); moving only the KE + PE drop changes nothing."""
    r = vr.run_like_the_report()
    assert _by_key(r)["hyp2"].status == HOLDS_UNDER
    near = _contact(r, 10.68 / 1.01)  # Eq. 27 within 1 % of the contact's dissipation
    assert _by_key(near)["hyp2"].status == HOLDS
    assert _by_key(_contact(near, 1.1))["hyp2"].status == HOLDS_UNDER  # 8 % off: back
    df = near.cases["humanoid_drop"].impacts.copy()
    df["energy_lost_measured_J"] *= 5.0  # the mixed loss far off: no effect
    assert _by_key(vr.with_part(near, "humanoid_drop", impacts=df))["hyp2"].status == HOLDS
    # the welded contact dissipation decides the narrower condition
    assert _by_key(vr.with_metric(r, "humanoid_drop",
                                  contact_rel_err_eq27_max=0.05))["hyp2"].status == FAILS


def test_hypothesis_2_reads_the_energy_named_in_one_place(monkeypatch):
    """The servo-held criterion compares Eq. 27 with the column ``HYP2_MUJOCO_LOSS``, over the
    window ``HYP2_WINDOW``: pointed back at the KE + PE drop, where Eq. 27 is nearer (246 %), the
    row reads that; a column the table lacks is 'not run' naming the setting."""
    r = vr.run_like_the_report()
    assert readings.HYP2_MUJOCO_LOSS == "contact_dissipation_J"
    assert _by_key(r)["hyp2"].status == HOLDS_UNDER
    mixed = _by_key(vr.with_part(r, "humanoid_drop", impacts=vr.humanoid_impacts(10.68, 1.01)))
    assert mixed["hyp2"].status == HOLDS_UNDER  # the KE + PE drop is not read
    monkeypatch.setattr(readings, "HYP2_MUJOCO_LOSS", "energy_lost_measured_J")
    r2 = vr.with_part(r, "humanoid_drop", impacts=vr.humanoid_impacts(10.68, 1.01))
    assert _by_key(r2)["hyp2"].status == HOLDS
    monkeypatch.setattr(readings, "HYP2_MUJOCO_LOSS", "no_such_column")
    v = _by_key(r)["hyp2"]
    assert v.status == NOT_RUN and "HYP2_MUJOCO_LOSS" in v.text
    monkeypatch.setattr(readings, "HYP2_MUJOCO_LOSS", "contact_dissipation_J")
    df = r.cases["humanoid_drop"].impacts.drop(columns=[readings.HYP2_WINDOW])
    v = _by_key(vr.with_part(r, "humanoid_drop", impacts=df))["hyp2"]
    assert v.status == NOT_RUN and "HYP2_WINDOW" in v.text


def _renamed(cls, old: str, new: str):
    """``cls`` with its field ``old`` renamed ``new`` (what a rename in the code would leave)."""
    fields = [(new if f.name == old else f.name, f.type, f) for f in dataclasses.fields(cls)]
    fields = [(n, t, dataclasses.field(metadata=f.metadata)) for n, t, f in fields]
    base = Metrics if issubclass(cls, Metrics) else CheckSet
    return dataclasses.make_dataclass(cls.__name__, fields, bases=(base,), frozen=True,
                                      kw_only=True)  # fmt: skip


def test_a_renamed_metric_fails_loudly():
    """A metric renamed in the kind's record is an error of the verdicts, not a quiet 'not run':
    the criterion reads it by attribute."""
    r = vr.run_like_the_report()
    drops = r.cases["drops_section5"]
    old = "loss_rel_err_eq27_max"
    M = _renamed(type(drops.metrics), old, old + "_renamed")
    values = {(old + "_renamed" if k == old else k): v for k, v in drops.metrics.as_dict().items()}
    new = dataclasses.replace(drops, metrics=M(**values), checks=CaseChecks(M, ()))
    with pytest.raises(AttributeError, match=old):
        verdicts(dataclasses.replace(r, cases={**r.cases, "drops_section5": new}))


def test_a_renamed_guard_check_fails_loudly():
    r = vr.run_like_the_report()
    walk = r.walking
    C = _renamed(WalkingChecks, "turn_heading_range", "turn_heading_span")
    values = {f.name: getattr(walk.checks, f.name) for f in dataclasses.fields(WalkingChecks)}
    values["turn_heading_span"] = values.pop("turn_heading_range")
    with pytest.raises(AttributeError, match="turn_heading_range"):
        verdicts(vr.with_part(r, "walking", checks=C(**values)))


def test_the_declared_table():
    keys = [c.key for c in CLAIMS]
    assert len(set(keys)) == len(keys)
    r = vr.run_like_the_report()
    for cl in CLAIMS:
        assert cl.statement and cl.tested and cl.criteria and cl.anchor
        for c in cl.criteria:
            assert re.match(r"(paper|declared): \w", c.provenance), c.provenance
            readings.resolve(r, c.reads)  # every path exists in the typed results
        for g in cl.guards:
            assert g.why
            # a guard never bounds the criterion's own metric (a floor on the claim's error
            # would fail it for being met too well)
            for c in cl.criteria:
                leaf = c.reads.rsplit(".", 1)[-1]
                assert leaf not in g.checks, (cl.key, leaf)
    # the paper's own numbers where it states them
    design = next(c for c in CLAIMS if c.key == "design")
    assert any(c.provenance.startswith("paper: d = 0") for c in design.criteria)
    # every impact row shares one bound, upper only
    impacts = [c for cl in CLAIMS if cl.key in ("impacts", "hyp2", "hyp5") for c in cl.criteria]
    assert {(c.op, c.bound) for c in impacts} == {("<=", 3.0)}


def test_docs_list_the_declared_table():
    from validation.report.readme import REPO_ROOT
    from validation.report.verdicts import claims_doc_block

    doc = (REPO_ROOT / "docs" / "verdicts.md").read_text()
    assert claims_doc_block() in doc, "rewrite it: python -m validation.report.verdicts"


def test_verdicts_are_deterministic_and_json_ready():
    import json

    a = [v.as_dict() for v in verdicts(vr.run_like_the_report())]
    b = [v.as_dict() for v in verdicts(vr.run_like_the_report())]
    assert json.dumps(a, default=float) == json.dumps(b, default=float)
    assert all(set(x) >= {"status", "conditions", "criterion", "provenance", "invalid"} for x in a)


def test_leg_share_values_are_read_per_share():
    e = (dataclasses.replace(vr.stub(ImpactEnergy, leg_mass_fraction=0.3), eq27_contact_rel_err=-0.2,
                             eq27_missed_share=0.9),)  # fmt: skip
    assert readings.leg_share_miss(e) == {0.3: 0.2}  # the contact's reading, not the mixed one


def test_a_strict_bound_is_not_met_at_the_bound_and_a_wide_one_is():
    """``<`` and ``>`` exclude the bound itself, ``<=`` and ``>=`` include it; nan meets none."""
    from validation.report.claims import Criterion

    def met(op, value):
        return Criterion("m", "x", op, 1.0, provenance="declared: a test").met(value)

    assert not met("<", 1.0) and met("<", 0.999) and met("<=", 1.0) and not met("<=", 1.001)
    assert not met(">", 1.0) and met(">", 1.001) and met(">=", 1.0) and not met(">=", 0.999)
    assert not any(met(op, float("nan")) for op in ("<", "<=", ">", ">="))


def test_a_row_missed_at_the_first_condition_is_not_held_under_a_later_one():
    """Ordered conditions are met from the first on: legs at 1 % missing the bound (95 %) fail
    the row, even though legs at 30 % meet it (1 %): there is no 'up to 30 %' to hold under."""
    v = _by_key(_misses(vr.run_like_the_report(), 0.95, 0.01))["hyp5"]
    assert v.status == FAILS and not v.conditions, v.text


def test_a_nan_at_one_condition_makes_the_row_invalid_data():
    """A leg share whose miss was not measured (nan) makes the row's worst value nan, however
    well the other share does: broken data never passes."""
    v = _by_key(_misses(vr.run_like_the_report(), 0.01, float("nan")))["hyp5"]
    assert v.status == FAILS and v.text.startswith("fails (invalid data):"), v.text
    assert v.invalid


def test_a_lower_bound_missed_says_by_how_much_as_a_positive_gap():
    """The prediction row's criterion is skill > 0: a median skill of -0.3 misses it by 0.3."""
    v = _by_key(_skills(vr.run_like_the_report(), -0.3))["prediction"]
    assert "missed by 0.3 skill" in v.text, v.text


def test_the_hyp5_text_reads_the_lightest_legs_from_the_lightest_share():
    """The lightest legs' miss decides whether 'most of the miss is not the legs' mass': with
    legs at 1 % missing 1 % (and at 30 % missing 58 %) it is the legs; with 51 % at 1 %, not.
    Every-joint-locking errors are listed lightest first."""
    r = vr.run_like_the_report()
    light_ok = _by_key(_misses(r, 0.01, 0.58))["hyp5"].text
    assert "already at the lightest legs" not in light_ok, light_ok
    assert "within 22 % at 1 %, 5.9 % at 30 %" in light_ok
    assert "already at the lightest legs" in _by_key(r)["hyp5"].text
