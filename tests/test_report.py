"""The report writer: verdicts computed from sections (and changed by perturbed ones), the safe
text renderer, table headers, the README block against the committed report, the figure style."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from validation.report.html import column_header, index_html
from validation.report.markup import md_to_html
from validation.report.readme import BEGIN, END, REPO_ROOT, current_block, render_block
from validation.report.section import Check, Section
from validation.report.verdicts import FAILS, HOLDS, HOLDS_UNDER, NOT_RUN, verdicts


def _sections() -> list[Section]:
    """One small section per verdict row, every check passing."""
    robots = Section("robots", "robots", summary={"n": 22})
    robots.checks = [Check("robots: Eq. 2 vs pinocchio, worst relative difference", 1.5e-15, 1e-10)]
    drops = Section("drops_section5", "drops", summary={
        "profile": "near_rigid", "metrics": {"impacts": 24, "loss_rel_err_eq27_mean": 0.007}})  # fmt: skip
    drops.checks = [Check("drops_section5: loss_rel_err_eq27_max", 0.017, 0.03)]
    roll = Section("heel_to_toe", "roll", summary={"metrics": {"trail_length_ref_mm": 266.0}})
    roll.checks = [
        Check("heel_to_toe: trail_max_mm", 0.027, 0.005, ">="),
        Check("heel_to_toe: trail_max_mm", 0.027, 0.06),
    ]
    hum = Section("humanoid_drop", "talos")
    hum.tables = [("per-impact energies", pd.DataFrame(
        {"joints": ["weld", "position"], "rel_err_eq27": [0.01, 2.46]}))]  # fmt: skip
    hum.checks = [
        Check("humanoid_drop: loss_rel_err_eq27_max", 0.019, 0.04),
        Check("humanoid_drop: measured_between_fraction", 1.0, 1.0, ">="),
    ]
    energy = [
        {"leg_mass_fraction": 0.01, "eq27_missed_share": 0.51, "every_joint_locks_rel_err": 0.22},
        {"leg_mass_fraction": 0.3, "eq27_missed_share": 0.58, "every_joint_locks_rel_err": 0.06},
    ]
    skill = [
        {"case": c, "predictor": "causal, push-off none, lag", "metric": m, "skill_same_foot": k}
        for c, m, k in (("steady", "step_time_ms", 0.2), ("steady", "trail_rms_mm", 0.1),
                        ("push", "step_time_ms", 0.7), ("push", "trail_rms_mm", -0.6))
    ]  # fmt: skip
    walk = Section("walking", "walking",
                   summary={"impact_energy_hypothesis_2": energy, "skill": skill})  # fmt: skip
    walk.checks = [
        Check("impact_energy_error_ratio_max_to_min_share", 5.4, 4.0, ">="),
        Check("turn_eq29_heading_err_max_abs", 1.5, 8.0, unit="deg"),
        Check("turn_eq29_heading_err_max_abs_floor", 1.5, 1.0, ">=", unit="deg"),
        Check("turn_heading_range", 20.7, 20.0, ">=", unit="deg"),
        Check("step_length_eq31_vs_mujoco", 3e-4, 0.003, unit="m"),
        Check("causal_steps_failed", 0.0, 0.0, unit="steps"),
    ]
    sbs = [{"metric": "trail_rms_mm", "g1_model": 10.5, "biped_model": 2.75},
           {"metric": "Eq. 29 heading error max abs (deg)", "g1_model": 1.7, "biped_model": 0.1}]  # fmt: skip
    g1 = Section("g1_walking", "G1", summary={"reduced": {"side_by_side": sbs}})
    g1.checks = [
        Check("steps_without_fall", 30.0, 20.0, ">=", unit="steps"),
        Check("speed", 0.34, 0.2, ">=", unit="m/s"),
    ]
    s5 = Section("section5", "V", summary={"optimum": {"width_m": 0.2289, "speed_rad_s": 1.309}})
    s5.checks = [Check("section5: Newton d (fast path)", 1.6e-13, 1e-9)]
    s5o = Section("section5_optimum", "V opt")
    s5o.checks = [Check("section5_optimum: d_mujoco_mm", 0.0196, 0.05)]
    err = {"error_vs_exact_no_spin": {"max_m": 3.6e-9}}
    bench = Section("bench", "bench", summary={
        "grid": {"shape": [21, 26], "points": 546},
        "methods": {"fast": {"ratio_to_fast": 1.0, **err},
                    "mujoco_no_spin_implicitfast": {"ratio_to_fast": 33.0, **err}},
        "targets": [{"target": "fast path >= 10x faster than no_spin implicitfast", "bound": ">= 10",
                     "met": True}]})  # fmt: skip
    return [robots, drops, roll, hum, walk, g1, s5, s5o, bench]


def _by_key(secs) -> dict:
    return {v.key: v for v in verdicts(secs)}


def test_every_row_holds_on_passing_sections():
    v = _by_key(_sections())
    assert [x.status for x in v.values()] == [
        HOLDS, HOLDS_UNDER, HOLDS, HOLDS_UNDER, HOLDS_UNDER, HOLDS_UNDER, HOLDS_UNDER, HOLDS, HOLDS,
        HOLDS]  # fmt: skip
    # the numbers come from the sections, with units and bounds
    assert v["theorem1"].value == 0.027 and v["theorem1"].bound == "0.005 to 0.06 mm"
    assert "266 mm" in v["theorem1"].text
    assert v["impacts"].value == pytest.approx(1.7) and v["impacts"].unit == "%"
    assert "246 %" in v["hyp2"].text
    assert v["design"].value == 0.0196 and v["design"].anchor == "section5"
    assert "21 x 26" in v["speed"].text and v["speed"].value == 33.0


@pytest.mark.parametrize(
    "key, section, check, value",
    [
        ("eq2", "robots", 0, 1e-6),  # a failing check
        ("impacts", "drops_section5", 0, 0.05),
        ("theorem1", "heel_to_toe", 1, 0.2),  # above the band
        ("theorem1", "heel_to_toe", 0, 0.001),  # below the band: MuJoCo too close to be true
        ("hyp2", "humanoid_drop", 0, 0.3),
        ("hyp5", "walking", 0, 1.5),
        ("gait", "walking", 1, 9.0),
        ("gait", "walking", 3, 12.0),  # the turn did not turn: Eq. 29 was not tested
        ("prediction", "walking", 5, 2.0),
        ("humanoid", "g1_walking", 0, 5.0),
        ("design", "section5_optimum", 0, 0.5),
    ],
)
def test_a_perturbed_section_changes_its_verdict(key, section, check, value):
    secs = _sections()
    sec = next(s for s in secs if s.key == section)
    c = sec.checks[check]
    sec.checks[check] = replace(c, value=value)
    if key == "theorem1":  # a band: both checks carry the same value
        sec.checks = [replace(x, value=value) for x in sec.checks]
    v = _by_key(secs)[key]
    assert v.status == FAILS
    assert v.text.startswith("fails where") and c.name in v.text
    # rows that do not read the perturbed section keep their verdict
    readers = {"walking": {"hyp5", "gait", "prediction"}, "humanoid_drop": {"hyp2", "impacts"}}
    others = {k: x.status for k, x in _by_key(secs).items() if k not in readers.get(section, {key})}
    assert FAILS not in others.values()


def test_prediction_and_gait_rows_follow_the_numbers():
    """Persistence beating the model in most cells makes the prediction row 'fails'; an Eq. 29
    error above the claim's 2 deg (inside the regression band) makes the gait row 'holds under'."""
    secs = _sections()
    walk = next(s for s in secs if s.key == "walking")
    for r in walk.summary["skill"]:
        r["skill_same_foot"] = -abs(r["skill_same_foot"])
    walk.checks[1] = replace(walk.checks[1], value=3.9)
    v = _by_key(secs)
    assert v["prediction"].status == FAILS and "0 of 4" in v["prediction"].text
    assert v["gait"].status == HOLDS_UNDER and "missing the 2 deg" in v["gait"].text


def test_missed_speed_target_and_missing_sections():
    secs = _sections()
    bench = secs[-1]
    bench.summary["targets"][0]["met"] = False
    assert _by_key(secs)["speed"].status == FAILS
    v = _by_key([s for s in secs if s.key not in ("walking", "robots")])
    assert v["hyp5"].status == v["gait"].status == v["eq2"].status == NOT_RUN
    assert v["hyp5"].anchor == "" and v["hyp5"].value is None
    assert v["theorem1"].status == HOLDS


def test_html_first_screen_links_and_escapes(tmp_path):
    secs = _sections()
    secs[0].text = "a <script>alert(1)</script> `tau` and ``dt``\n\n* A: first\n* B: **second**"
    secs[0].tables = [("t", pd.DataFrame({"trail_max_mm": [0.0268123], "name": ["<b>"]}))]
    page = index_html(secs, {"git_revision": "x", "date_utc": "now"}, tmp_path, 1.0)
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert "<code>tau</code>" in page and "<li>B: <strong>second</strong></li>" in page
    assert 'href="data/robots_0.csv"' in page and "trail max [mm]" in page
    assert ">0.02681<" in page and "&lt;b&gt;" in page
    assert page.index('id="verdicts"') < page.index('id="contents"') < page.index("<details>")
    for s in secs:
        assert f'href="#{s.key}"' in page and f'id="{s.key}"' in page


def test_markup():
    assert md_to_html("x < y & `a<b`") == "<p>x &lt; y &amp; <code>a&lt;b</code></p>"
    assert md_to_html("```\n<pre> x\n```") == "<pre>&lt;pre&gt; x</pre>"
    assert "<em>" not in md_to_html("2 * 3 * 4")
    long = " ".join(f"Sentence {i} has five words." for i in range(60))
    assert md_to_html(long).count("<p>") > 2


def test_column_headers():
    assert column_header("trail_max_mm") == "trail max [mm]"
    assert column_header("trail_rms_mm_mean") == "trail rms mean [mm]"
    assert column_header("angvel_max_rad_s") == "angvel max [rad/s]"
    assert column_header("J1_kg_m2") == "J1 [kg m²]"
    assert column_header("robot") == "robot"


def test_readme_block_matches_committed_report():
    vj = REPO_ROOT / "reports" / "verdicts.json"
    assert vj.exists(), "reports/verdicts.json is committed with the report (make report writes it)"
    block = current_block((REPO_ROOT / "README.md").read_text())
    assert block is not None, f"README.md lacks {BEGIN} ... {END}"
    assert block == render_block(json.loads(vj.read_text())), "run make report"
    summary = (REPO_ROOT / "reports" / "summary.md").read_text()
    for v in json.loads(vj.read_text())["verdicts"]:
        assert v["text"].replace("|", "\\|") in summary


def test_short_log_axes_get_plain_labels(tmp_path):
    from matplotlib.ticker import FuncFormatter

    from validation.figures.style import new_figure, save

    fig, ax = new_figure()
    ax.loglog([0.5, 1, 2, 8], [0.002, 0.01, 0.02, 0.03])
    save(fig, tmp_path / "f.png")
    assert isinstance(ax.xaxis.get_major_formatter(), FuncFormatter)
    assert Path(tmp_path / "f.png").stat().st_size > 0
