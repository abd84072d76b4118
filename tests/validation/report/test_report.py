"""The report writer: the first screen (verdicts with their conditions, the definitions, the
declared criteria, the performance table apart from the claims), the safe text renderer, table
headers, the README block against the committed report, the figure style. The verdict rows
themselves are tested in ``test_verdicts.py``."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from tests import verdict_results as vr
from validation.report.html import column_header, index_html
from validation.report.markdown import summary_markdown, verdict_markdown
from validation.report.markup import md_to_html
from validation.report.performance import performance
from validation.report.readme import BEGIN, END, REPO_ROOT, current_block, render_block
from validation.report.section import Section
from validation.report.verdicts import DEFINITIONS, verdicts
from validation.results import Check


def _sections() -> list[Section]:
    """One section per part the verdicts read, each with a passing check."""
    keys = ["robots", "drops_section5", "heel_to_toe", "humanoid_drop", "walking", "g1_walking",
            "section5", "section5_optimum", "bench"]  # fmt: skip
    return [Section(k, k, checks=[Check(f"{k}: ok", 1.0, 2.0)]) for k in keys]


def test_html_first_screen_links_and_escapes(tmp_path):
    secs = _sections()
    secs[0].text = "a <script>alert(1)</script> `tau` and ``dt``\n\n* A: first\n* B: **second**"
    secs[0].tables = [("t", pd.DataFrame({"trail_max_mm": [0.0268123], "name": ["<b>"]}))]
    r = vr.run_like_the_report()
    vs = verdicts(r)
    page = index_html(secs, {"git_revision": "x", "date_utc": "now"}, tmp_path, 1.0, vs,
                      performance(r))  # fmt: skip
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert "<code>tau</code>" in page and "<li>B: <strong>second</strong></li>" in page
    assert 'href="data/robots_0.csv"' in page and "trail max [mm]" in page
    assert ">0.02681<" in page and "&lt;b&gt;" in page
    assert page.index('id="verdicts"') < page.index('id="contents"') < page.index("<summary>Provenance")
    for s in secs:
        assert f'href="#{s.key}"' in page and f'id="{s.key}"' in page
    # under the verdicts: what the statuses mean, the declared criteria, then the timings
    i = page.index('id="verdicts"')
    assert i < page.index('id="definitions"') < page.index('id="criteria"')
    assert page.index('id="criteria"') < page.index('id="performance"') < page.index('id="contents"')
    assert "holds under<br><small>joints welded through the impact</small>" in page
    assert "Speed of the fast path" not in page



def test_html_chapters_fold_tables_and_link_figures(tmp_path):
    """Each section a chapter naming the claims it decides; its tables and checks folded behind
    summaries with the row count and (for data) the CSV link; a failing check's fold open;
    figures linked to their files; the first-screen figure beside the verdicts; both navs."""
    from html.parser import HTMLParser

    from validation.report.html import LAYOUT

    secs = _sections()
    fig = tmp_path / "figures" / "f.png"
    fig.parent.mkdir()
    fig.write_bytes(b"")
    secs[0].tables = [("locked inertia", pd.DataFrame({"x_mm": [1.0, 2.0]}))]
    secs[0].figures = [("a figure", fig)]
    secs[1].checks.append(Check("drops_section5: bad", 3.0, 2.0))
    secs.append(Section("boundaries", "b", figures=[("summary", fig)], first_screen=("summary", fig)))
    r = vr.run_like_the_report()
    page = index_html(secs, {"git_revision": "x", "date_utc": "now"}, tmp_path, 1.0, verdicts(r),
                      performance(r))  # fmt: skip

    class Folds(HTMLParser):
        def __init__(self):
            super().__init__()
            self.stack, self.folds = [], {}

        def handle_starttag(self, tag, attrs):
            a = dict(attrs)
            if tag == "details" and "fold" in (a.get("class") or ""):
                self.folds[a["id"]] = {"open": "open" in a, "summary": ""}
                self.stack.append(a["id"])
            if tag == "a" and self.stack and "csv" in (a.get("class") or ""):
                self.folds[self.stack[-1]]["summary"] += f"[csv {a['href']}]"

        def handle_endtag(self, tag):
            if tag == "summary" and self.stack:
                self.folds[self.stack[-1]]["summary"] += "[end]"
            if tag == "details" and self.stack:
                self.stack.pop()

        def handle_data(self, data):
            if self.stack and "[end]" not in self.folds[self.stack[-1]]["summary"]:
                self.folds[self.stack[-1]]["summary"] += data

    p = Folds()
    p.feed(page)
    data = p.folds["robots-table-0"]
    assert not data["open"] and data["summary"].startswith("locked inertia 2 rows")
    assert data["summary"].endswith("[csv data/robots_0.csv]data/robots_0.csv[end]")  # in it
    checks = p.folds["robots-checks-table"]
    assert not checks["open"] and checks["summary"] == "Checks: 1 of 1 pass 1 rows[end]"
    assert p.folds["drops_section5-checks-table"]["open"]  # a failing check shows unfolded
    assert f"<meta name='report-layout' content='{LAYOUT}'>" in page
    assert '<section id="robots" class="chapter"><details open>' in page
    assert "Decides: Eq. 2: locked inertia <span class='st holds'>holds</span>" in page
    assert '<a class="zoom" href="figures/f.png"' in page
    first = page[page.index('id="first-screen"'):page.index('id="definitions"')]
    assert 'id="verdicts"' in first and 'class="lead"' in first and 'href="figures/f.png"' in first
    assert page.count('<nav class="side" id="contents"') == 1 and page.count('<nav class="top"') == 1


def test_markdown_first_screen(tmp_path):
    r = vr.run_like_the_report()
    vs = verdicts(r)
    prov = {"git_revision": "a" * 40, "git_dirty": False, "date_utc": "now", "platform": "p",
            "cpu_count": 2, "python": "3", "packages": {},
            "sources": {"paths": ["validation"], "sha256": "b" * 64, "files": 3, "dirty": False}}
    md = summary_markdown(_sections(), prov, tmp_path, 1.0, vs, performance(r))
    table = verdict_markdown([v.as_dict() for v in vs])
    assert table in md and DEFINITIONS in md
    assert "| **holds under** joints welded through the impact |" in table
    assert md.index(table) < md.index(DEFINITIONS) < md.index("## Performance (not a claim")
    assert md.index("## Performance") < md.index("## Provenance")
    assert "sha256 `" + "b" * 64 + "` over 3 files" in md
    assert "135 x | >= 10 x | yes | timing" in md


def test_verdict_rows_render_old_and_new_records_alike():
    """A record without the new fields (an older verdicts.json) renders as it did."""
    old = {"claim": "c", "status": "holds", "text": "t", "value": 1.0, "unit": "mm",
           "bound": "<= 2 mm", "anchor": "a"}  # fmt: skip
    assert verdict_markdown([old]) .splitlines()[-1] == "| [c](#a) | **holds** | t | 1 mm (<= 2 mm) |"
    new = {**old, "status": "fails", "invalid": ["x: y"], "conditions": ""}
    assert "| **fails** (invalid data) |" in verdict_markdown([new])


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
    assert vj.exists(), "reports/verdicts.json is committed with the report (make snapshot writes it)"
    block = current_block((REPO_ROOT / "README.md").read_text())
    assert block is not None, f"README.md lacks {BEGIN} ... {END}"
    assert block == render_block(json.loads(vj.read_text())), "run make snapshot"
    summary = (REPO_ROOT / "reports" / "summary.md").read_text()
    for v in json.loads(vj.read_text())["verdicts"]:
        assert v["text"].replace("|", "\\|") in summary


def test_readme_block_of_a_new_report_lists_performance_apart():
    r = vr.run_like_the_report()
    rec = {"wall_s": 1.0, "cpu_count": 2, "n_checks": 3, "n_checks_passed": 3,
           "verdicts": [v.as_dict() for v in verdicts(r)],
           "performance": performance(r).as_dict()}  # fmt: skip
    block = render_block(rec)
    assert block.startswith(BEGIN) and block.endswith(END)
    assert "docs/verdicts.md" in block and "Performance (not a claim of the paper)" in block
    assert block.index("Hypothesis 2") < block.index("Performance")


def test_short_log_axes_get_plain_labels(tmp_path):
    from matplotlib.ticker import FuncFormatter

    from validation.report.figures.style import new_figure, save

    fig, ax = new_figure()
    ax.loglog([0.5, 1, 2, 8], [0.002, 0.01, 0.02, 0.03])
    save(fig, tmp_path / "f.png")
    assert isinstance(ax.xaxis.get_major_formatter(), FuncFormatter)
    assert Path(tmp_path / "f.png").stat().st_size > 0
