"""The report as one HTML page, ``index.html``, laid out as chapters with navigation that stays
on screen (plain HTML and CSS, ``report.css`` beside this module; no script).

First screen: does the paper hold? (the verdict rows of :mod:`.verdicts`, each claim linked to
the section that decides it, the measured text two lines long and whole on a click) beside the
sections' first-screen figures (the boundaries' summary: where each claim holds and where it
breaks), then the verdicts' definitions, the declared criteria (folded) and the performance
table. Navigation: a fixed sidebar on wide screens, a sticky bar with a folded menu on narrow
ones; both list the first screen's parts, the claims with their verdicts and the sections with
their checks. Then every section as a chapter (``<details open>``): the claims it decides, its
text rendered (:mod:`.markup`), figures at their printed size (two a row on a wide screen), each
linked to its image file, videos, then its tables and checks, each folded behind a summary that
names it, counts its rows and links its CSV file. Tables scroll in their own box (units in the
headers, 4 significant digits); on a phone the verdict table's rows stack. Provenance is folded
away at the end of the first screen. The layout is marked ``<meta name="report-layout">``
(:data:`LAYOUT`), which the browser test reads.

Every string reaches the page through :mod:`.escape`: the page is assembled from
:func:`~.escape.html` templates whose fields are escaped (section titles, captions, table cells
and headers, check names, verdict texts, provenance), section texts and captions are rendered by
:mod:`.markup` (escaped, links only to relative paths and http(s)), and ids and anchors are
:func:`~.escape.slug` of the section keys.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..results import Check, failed_checks
from .claims import CLAIMS
from .escape import Markup, html, join, safe_href, slug
from .markdown import fmt, rel_path, table_csv_path
from .markup import inline, md_to_html
from .numbers import num
from .section import Section
from .verdicts import DEFINITIONS, FAILS, HOLDS, HOLDS_UNDER, Verdict

__all__ = ["CSS", "LAYOUT", "index_html", "column_header", "check_unit"]

#: Rows of a table shown on the page (the CSV file has them all).
MAX_ROWS = 200

#: The page's style (``report.css`` beside this module), inlined into the page.
CSS = (Path(__file__).with_name("report.css")).read_text()

#: The layout's version, in ``<meta name="report-layout">``: the browser test checks what this
#: layout promises (navigation on screen, the first screen, folded tables) when a page has it.
LAYOUT = "chapters-1"

#: Unit suffixes of column names (longest first) and how a header shows them.
_UNITS = (
    ("_kg_m2", "kg m²"),
    ("_rad_s", "rad/s"),
    ("_mm_s", "mm/s"),
    ("_m_s", "m/s"),
    ("_deg_per_stride", "deg/stride"),
    ("_mrad", "mrad"),
    ("_deg", "deg"),
    ("_rad", "rad"),
    ("_mm", "mm"),
    ("_um", "µm"),
    ("_ms", "ms"),
    ("_mJ", "mJ"),
    ("_J", "J"),
    ("_kg", "kg"),
    ("_m", "m"),
    ("_s", "s"),
    ("_rel", "rel."),
)


def _split_unit(name: str) -> tuple[str, str]:
    for suf, unit in _UNITS:
        if name.endswith(suf) and len(name) > len(suf):
            return name[: -len(suf)], unit
        # a unit followed by a statistic: trail_rms_mm_mean -> trail rms mean [mm]
        m = re.fullmatch(rf"(.+){suf}_(mean|max|min|median|std)", name)
        if m:
            return f"{m.group(1)}_{m.group(2)}", unit
    return name, ""


def column_header(name: str) -> str:
    """A column name as a header, its unit in brackets: ``trail_max_mm`` -> ``trail max [mm]``."""
    base, unit = _split_unit(str(name))
    base = base.replace("_", " ")
    return f"{base} [{unit}]" if unit else base


def check_unit(c: Check) -> str:
    """The check's unit, or the unit its metric's name ends in."""
    return c.unit or _split_unit(c.name.split(": ", 1)[-1])[1]


def _is_num(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(
        v, (bool, np.bool_)
    )


def _table(df: pd.DataFrame) -> Markup:
    cols = list(df.columns)
    head = join(html('<th title="{}">{}</th>', str(c), column_header(c)) for c in cols)
    rows = []
    for vals in df.head(MAX_ROWS).itertuples(index=False, name=None):
        cells = join(
            html('<td class="n">{}</td>', fmt(v)) if _is_num(v) else html("<td>{}</td>", fmt(v))
            for v in vals
        )
        rows.append(html("<tr>{}</tr>", cells))
    return html('<div class="tw"><table class="tab"><tr>{}</tr>{}</table></div>', head, join(rows))


def _fold(fold_id: str, title: Markup, meta: Markup, body: Markup, *, open_=False) -> Markup:
    """A detail folded behind a summary that names it (``title``, an ``<h3>``) and says what it
    holds (``meta``: rows, its CSV link), visible without unfolding."""
    return html('<details class="fold" id="{}"{}><summary>{} <span class="meta">{}</span>'
                "</summary>{}</details>", fold_id, Markup(" open") if open_ else "", title, meta,
                body)  # fmt: skip


def _checks(s: Section) -> Markup:
    """The section's checks, folded (open when one fails)."""
    rows = []
    for c in s.checks:
        mark = (
            Markup('<span class="pass">✓ pass</span>')
            if c.passed
            else Markup('<span class="fail">✗ FAIL</span>')
        )
        rows.append(
            html("<tr><td>{}</td><td>{}</td><td class='n'>{}</td><td class='n'>{} {:g}</td>"
                 "<td>{}</td></tr>", mark, c.name, fmt(c.value), c.kind, c.bound, check_unit(c))
        )  # fmt: skip
    n_ok = sum(c.passed for c in s.checks)
    table = html(
        '<div class="tw"><table class="tab"><tr><th></th><th>check</th><th>value</th>'
        "<th>bound</th><th>unit</th></tr>{}</table></div>",
        join(rows),
    )
    title = html('<h3 id="{}-checks">Checks: {} of {} pass</h3>', slug(s.key), n_ok, len(s.checks))
    meta = html("{} rows", len(s.checks))
    return _fold(f"{slug(s.key)}-checks-table", title, meta, table, open_=n_ok < len(s.checks))


def _img_width(path: Path) -> int | None:
    """The figure's printed width in CSS px (96 per inch), from the PNG's pixel size and dpi, so
    that every figure's text shows at the size it was drawn at."""
    try:
        from PIL import Image

        with Image.open(path) as im:
            dpi = im.info.get("dpi", (96, 96))[0] or 96
            return int(round(im.width * 96.0 / float(dpi)))
    except (OSError, ImportError, ValueError):
        return None


def _src(path, root: Path) -> str:
    """A media file's link: relative to the report folder; one that is not a relative path or
    http(s) (:func:`~.escape.safe_href`) is dropped."""
    return safe_href(rel_path(Path(path), root)) or ""


def _figure(cap: str, path, root: Path, cls: str = "", more: str = "") -> Markup:
    """A figure at its printed size (shrunk to the page's width), linked to its image file:
    clicking it opens the full-size image."""
    w = _img_width(Path(path))
    width = html(' width="{}"', w) if w else ""
    src = _src(path, root)
    img = html('<img src="{}"{} alt="{}">', src, width, cap)
    if src:
        img = html('<a class="zoom" href="{}" title="the figure at full size">{}</a>', src, img)
    return html("<figure{}>{}<figcaption>{}{}</figcaption></figure>",
                html(' class="{}"', cls) if cls else "", img, inline(cap), more)  # fmt: skip


def _media(s: Section, root: Path) -> Markup:
    out = [_figure(cap, path, root) for cap, path in s.figures]
    for cap, path in s.videos:
        rel = _src(path, root)
        tag = (
            html('<img src="{}" alt="{}">', rel, cap)
            if str(path).endswith(".gif")
            else html('<video src="{}" controls muted loop playsinline preload="auto"></video>', rel)
        )
        out.append(html("<figure>{}<figcaption>{}</figcaption></figure>", tag, inline(cap)))
    return html('<div class="gallery">{}</div>', join(out)) if out else Markup("")


def _first_screen_figures(sections: list[Section], root: Path) -> Markup:
    """The sections' first-screen figures, each linked to its image and to its section."""
    return join(
        _figure(s.first_screen[0], s.first_screen[1], root, "lead",
                html(' (<a href="#{}">section</a>; click the figure to enlarge)', slug(s.key)))
        for s in sections if s.first_screen is not None
    )  # fmt: skip


def _checks_mark(s: Section) -> Markup:
    n_ok = sum(c.passed for c in s.checks)
    if not s.checks:
        return Markup("")
    cls = "pass" if n_ok == len(s.checks) else "fail"
    return html("<span class='{}'>{}/{}</span>", cls, n_ok, len(s.checks))


def _section(s: Section, root: Path, vs: list[Verdict] = ()) -> Markup:
    """The section as a chapter, open, that folds under its title: the claims it decides, its
    text and figures, then its tables and checks, each folded behind a summary with its CSV."""
    key = slug(s.key)
    mark = _checks_mark(s)
    checks = html(" <span class='meta'>checks {}</span>", mark) if mark else ""
    out = [html('<section id="{}" class="chapter"><details open><summary><h2>{}</h2>{}</summary>',
                key, s.title, checks)]  # fmt: skip
    decides = [v for v in vs if v.anchor and slug(v.anchor) == key]
    if decides:
        out.append(html('<p class="decides">Decides: {} (<a href="#verdicts">verdicts</a>)</p>',
                        join((html("{} <span class='st {}'>{}</span>", v.claim,
                                   _STATUS_CLASS.get(v.status, "notrun"), v.status)
                              for v in decides), "; ")))  # fmt: skip
    out.append(md_to_html(s.text))
    out.append(_media(s, root))
    for i, (cap, df) in enumerate(s.tables):
        csv = _src(table_csv_path(root, s, i), root)
        more = f" (first {MAX_ROWS} of {len(df)} rows)" if len(df) > MAX_ROWS else ""
        meta = html('{} rows{} · <a class="csv" href="{}">{}</a>', len(df), more, csv, csv)
        out.append(_fold(f"{key}-table-{i}", html("<h3>{}</h3>", inline(cap)), meta, _table(df)))
    if s.checks:
        out.append(_checks(s))
    out.append(Markup("</details></section>"))
    return join(out, "\n")


_STATUS_CLASS = {HOLDS: "holds", HOLDS_UNDER: "under", FAILS: "fails"}


def _verdict_table(vs: list[Verdict]) -> Markup:
    """One row per claim, the claim linked to the section that decides it; the measured text
    shows two lines and opens whole on a click."""
    rows = []
    for v in vs:
        cls = _STATUS_CLASS.get(v.status, "notrun")
        key = (
            html("{}<br><small>bound {}</small>", num(v.value, v.unit, 2), v.bound)
            if v.value is not None
            else "–"
        )
        claim = html('<a href="#{}">{}</a>', slug(v.anchor), v.claim) if v.anchor else v.claim
        status = html("{}", v.status)
        if v.conditions:
            status += html("<br><small>{}</small>", v.conditions)
        if v.invalid:
            status += Markup("<br><small>invalid data</small>")
        rows.append(
            html("<tr><td class='c'>{}</td><td class='st {}'>{}</td><td class='key'>{}</td>"
                 "<td><details class='why'><summary>{}</summary></details></td></tr>",
                 claim, cls, status, key, inline(v.text))
        )  # fmt: skip
    return html(
        '<table class="verdicts" id="verdicts"><caption>Each claim links to the section that '
        "decides it; click a row's text to read all of it.</caption><tr class='head'>"
        "<th>claim of the paper</th><th>verdict</th><th>key number</th><th>what this run "
        "measured (MuJoCo as ground truth)</th></tr>{}</table>",
        join(rows),
    )


def _claims_table() -> Markup:
    """The declared criteria (:data:`~validation.report.claims.CLAIMS`), folded."""
    rows = []
    for cl in CLAIMS:
        for i, c in enumerate(cl.criteria):
            first = i == 0
            under = ""
            if first and cl.narrower is not None:
                under = f"{cl.narrower.condition}: {cl.narrower.criterion.bound_text}"
            elif first and c.narrow is not None:
                under = "up to the leg share where it is met"
            guards = "; ".join(f"{g.part}: {', '.join(g.checks)}" for g in cl.guards)
            cells = (
                cl.claim if first else "", cl.statement if first else "",
                cl.tested if first else "", f"{c.metric} (`{c.reads}`"
                + (f" -> `{c.derive.__name__}`)" if c.derive is not None else ")"),
                c.bound_text, c.provenance, under, guards if first else "",
            )  # fmt: skip
            rows.append(html("<tr>{}</tr>", join(html("<td>{}</td>", inline(x)) for x in cells)))
    head = join(html("<th>{}</th>", h) for h in (
        "claim", "the paper states", "tested on", "criterion (read from)", "bound",
        "provenance of the bound", "holds under", "guards"))  # fmt: skip
    return html(
        "<details><summary>How each row is decided (criteria declared before the run)</summary>"
        '<div class="tw"><table class="claims" id="criteria"><tr>{}</tr>{}</table></div>'
        "</details>",
        head, join(rows),
    )


def _performance_table(perf) -> Markup:
    if perf is None:
        return Markup("")
    rows = join(
        html("<tr><td>{}</td><td class='n'>{}</td><td>{} {}</td><td>{}</td><td>{}</td></tr>",
             r.target, num(r.value, r.unit, 3), r.bound, r.unit,
             Markup("<span class=pass>yes</span>" if r.met else "<span class=fail>no</span>"),
             r.kind)
        for r in perf.rows
    )  # fmt: skip
    return html(
        '<h2 id="performance">Performance (not a claim of the paper)</h2><p>{} '
        '(<a href="#{}">benchmark</a>)</p><div class="tw"><table class="claims"><tr>'
        "<th>target</th><th>measured</th><th>bound</th><th>met</th><th>kind</th></tr>"
        "{}</table></div>",
        inline(perf.text), slug(perf.anchor), rows,
    )


def _nav_lists(sections: list[Section], vs: list[Verdict], perf) -> Markup:
    """The contents: the first screen's parts, the claims (each to the section that decides it,
    with its verdict) and the sections (with their checks)."""
    top = [("verdicts", "Verdicts"), ("definitions", "Definitions"), ("criteria", "Criteria")]
    top += [("performance", "Performance")] if perf is not None else []
    top += [("provenance", "Provenance")]
    claims = join(
        html("<li><span class='st {}'>{}</span> <a href='#{}' title='{}'>{}</a></li>",
             _STATUS_CLASS.get(v.status, "notrun"), v.status, slug(v.anchor), v.claim, v.claim)
        for v in vs if v.anchor
    )  # fmt: skip
    secs = join(html('<li>{} <a href="#{}" title="{}">{}</a></li>', _checks_mark(s), slug(s.key),
                     s.title, s.title) for s in sections)  # fmt: skip
    return html(
        "<ol>{}</ol><p class='navh'>Claims</p><ol>{}</ol><p class='navh'>Sections</p><ol>{}</ol>",
        join(html('<li><a href="#{}">{}</a></li>', k, t) for k, t in top), claims, secs,
    )  # fmt: skip


def _nav(sections: list[Section], vs: list[Verdict], perf) -> tuple[Markup, Markup]:
    """The navigation that stays on screen: a fixed sidebar (wide screens, ``id="contents"``)
    and a sticky bar with a folded menu (narrow screens); the CSS shows one of them."""
    lists = _nav_lists(sections, vs, perf)
    side = html('<nav class="side" id="contents" aria-label="contents"><p class="navh">'
                '<a href="#top">Does the paper hold?</a></p>{}</nav>', lists)  # fmt: skip
    top = html('<nav class="top" aria-label="contents"><details><summary>Contents</summary>'
               "<div>{}</div></details></nav>", lists)  # fmt: skip
    return side, top


def index_html(
    sections: list[Section], prov: dict, root: Path, wall_s: float, vs: list[Verdict], perf=None
) -> str:
    """The text of ``index.html``: the first screen (the verdicts beside the sections'
    first-screen figures), the verdicts' definitions and criteria, the performance table
    (``perf``), provenance (folded), then every section as a chapter; the navigation stays on
    screen (:func:`_nav`)."""
    fails = failed_checks(sections)
    n_checks = sum(len(s.checks) for s in sections)
    dirty = " (with uncommitted changes)" if prov.get("git_dirty") is True else ""
    figs = _first_screen_figures(sections, root)
    side, top = _nav(sections, vs, perf)
    head = html(
        "<header id='top'><h1>Does the paper hold? Reduced locked-inertia rolling-foot model vs "
        "MuJoCo</h1><p class='meta'>{} of {} regression checks pass · report run time {:.1f} s · "
        "git {}{} · {} UTC · "
        '<a href="summary.md">summary.md</a> · <a href="provenance.json">provenance.json</a></p>'
        "</header>"
        '<div class="first{}" id="first-screen"><div>{}</div>{}</div>'
        "{}{}{}{}<details id='provenance'><summary>Provenance (git, packages, machine)</summary>"
        "<pre>{}</pre></details>",
        n_checks - len(fails), n_checks, wall_s, str(prov.get("git_revision", ""))[:12], dirty,
        str(prov.get("date_utc", "")), " with-fig" if figs else "", _verdict_table(vs),
        html("<div>{}</div>", figs) if figs else "",
        html('<div id="definitions">{}</div>', md_to_html(DEFINITIONS)), _claims_table(),
        _performance_table(perf), side, json.dumps(prov, indent=1, default=str),
    )  # fmt: skip
    body = join((_section(s, root, vs) for s in sections), "\n")
    return str(
        html(
            "<!doctype html><html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            "<meta name='report-layout' content='{}'>"
            "<title>Validation report</title><link rel='icon' href='data:,'>"
            "<style>{}</style></head><body>{}<div class='page'>{}\n{}</div></body></html>\n",
            LAYOUT, Markup(CSS), top, head, body,
        )  # fmt: skip
    )
