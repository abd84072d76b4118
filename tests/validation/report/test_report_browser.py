"""The HTML report in a real headless browser: Debian's ``chromium`` driven by Playwright (no
browser download; ``.ci/run`` installs the package when it is missing).

For the committed ``reports/index.html``, a freshly generated small report and a page written
from a synthetic run (every verdict, a first-screen figure, wide and long tables): every image
and video loads, the console shows no error, every internal link (``#id``) has its target, every
table's CSV link and every other relative link resolves to a file, and no element shown outside a
scrolling box is wider than the viewport. A screenshot of the first screen is saved (the
committed report's to ``build/screenshot_first_screen.png``, untracked: the suite leaves the
checkout clean).

A page of the chapters layout (``<meta name="report-layout">``,
:data:`~validation.report.html.LAYOUT`) is also checked at a tablet's and a phone's viewport
(:data:`VIEWPORTS`): no horizontal overflow at any of them; at 1400 x 900 the verdict table and
the first-screen figure lie within the first screen; at each viewport the navigation is on
screen after scrolling to the bottom; every data and check table is folded, its CSV link visible
in the fold's summary, and opens when the summary is clicked; with every fold open the page
still does not overflow. The fresh reports must have that layout; the committed report is
checked against it once a snapshot has written it (an older page is checked at 1400 x 900 as
before).
"""

from __future__ import annotations

import functools
import http.server
import os
import shutil
import threading
import time
from pathlib import Path

import pytest
from playwright import sync_api  # a test extra, installed by `make test`

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--no-sandbox",
    "--headless",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
VIEWPORT = {"width": 1400, "height": 900}
#: The viewports a page of the chapters layout is checked at: a laptop, a tablet, a phone.
VIEWPORTS = (VIEWPORT, {"width": 800, "height": 1000}, {"width": 390, "height": 844})
REPORTS = Path(__file__).resolve().parents[3] / "reports"

if not CHROMIUM.exists() and os.environ.get("CI"):
    raise RuntimeError(f"{CHROMIUM} is missing: .ci/run and `make test` install Debian's chromium")
pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(), reason="Debian's chromium is not installed (`make test` installs it)"
)


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture
def serve():
    """Serve a folder on 127.0.0.1 (port chosen by the OS); yields a function root -> base URL."""
    servers = []

    def start(root: Path) -> str:
        handler = functools.partial(_QuietHandler, directory=str(root))
        srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=srv.serve_forever, daemon=True).start()
        servers.append(srv)
        return f"http://127.0.0.1:{srv.server_address[1]}/"

    yield start
    for srv in servers:
        srv.shutdown()
        srv.server_close()


_MEDIA_JS = """async () => {
  const imgs = [...document.images];
  await Promise.all(imgs.map(i => i.complete ? null : new Promise(r => {
      i.onload = i.onerror = r; setTimeout(r, 8000); })));
  const vids = [...document.querySelectorAll('video')];
  await Promise.all(vids.map(v => v.readyState >= 2 || v.error ? null : new Promise(r => {
      v.onloadeddata = v.onerror = r; setTimeout(r, 8000); })));
  return {
    images: imgs.length,
    broken_images: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src),
    videos: vids.length,
    broken_videos: vids.filter(v => v.error || v.readyState < 2 || !v.videoWidth).map(v => v.src),
  };
}"""

_LINKS_JS = """() => [...document.querySelectorAll('a[href]')].map(a => ({
    href: a.getAttribute('href'), csv: a.classList.contains('csv')}))"""

_WIDE_JS = """() => {
  // every element shown outside a scrolling box: no wider than the viewport (an element not
  // shown, in a closed fold or display: none, holds nothing shown; a scrolling box's content
  // scrolls inside it)
  const w = window.innerWidth, out = [];
  const visit = e => {
    if (!e.checkVisibility()) return;
    const r = e.getBoundingClientRect();
    if (r.right > w + 1 || r.width > w + 1) out.push(e.tagName + ' ' + r.width);
    const o = getComputedStyle(e).overflowX;
    if (o === 'auto' || o === 'scroll' || o === 'hidden') return;
    for (const c of e.children) visit(c);
  };
  for (const c of document.body.children) visit(c);
  return {scroll_width: document.documentElement.scrollWidth, inner: w, wide: out.slice(0, 10)};
}"""


_LAYOUT_JS = """() => (document.querySelector('meta[name=report-layout]') || {}).content || null"""

_FIRST_SCREEN_JS = """() => {
  const box = e => { const r = e.getBoundingClientRect();
      return {top: r.top, bottom: r.bottom, left: r.left, right: r.right}; };
  const fig = document.querySelector('#first-screen figure img');
  return {h: innerHeight, w: innerWidth, y: scrollY, verdicts: box(document.getElementById('verdicts')),
          figure: fig ? box(fig) : null};
}"""

_NAV_AT_BOTTOM_JS = """() => {
  window.scrollTo(0, document.documentElement.scrollHeight);
  const shown = [...document.querySelectorAll('nav')].filter(
      n => getComputedStyle(n).display !== 'none' && n.getBoundingClientRect().height > 0);
  return {y: scrollY, h: innerHeight, w: innerWidth, navs: shown.map(n => {
      const r = n.getBoundingClientRect();
      return {cls: n.className, top: r.top, bottom: r.bottom, left: r.left, right: r.right}; })};
}"""

_FOLDS_JS = """() => {
  const folds = [...document.querySelectorAll('details.fold')];
  return {
    tables: document.querySelectorAll('table.tab').length,
    folded: document.querySelectorAll('details.fold:not([open]) table.tab').length,
    in_folds: document.querySelectorAll('details.fold table.tab').length,
    data_folds_without_csv: folds.filter(d => !d.querySelector('h3[id$="-checks"]')
        && !d.querySelector(':scope > summary a.csv')).map(d => d.id),
  };
}"""


def _check_viewport(page, size: dict, *, layout: bool, figure: bool) -> None:
    """At viewport ``size``: no horizontal overflow; for the chapters ``layout``, the first
    screen (at 1400 x 900: the verdicts and, if ``figure``, the first-screen figure inside it)
    and the navigation on screen at the bottom of the page."""
    page.set_viewport_size(size)
    page.evaluate("() => window.scrollTo(0, 0)")
    wide = page.evaluate(_WIDE_JS)
    assert wide["scroll_width"] <= wide["inner"], (size, wide)
    assert not wide["wide"], (size, wide)
    if not layout:
        return
    if size == VIEWPORT:
        first = page.evaluate(_FIRST_SCREEN_JS)
        v, fig = first["verdicts"], first["figure"]
        assert first["y"] == 0 and 0 <= v["top"] and v["bottom"] <= first["h"], first
        assert v["right"] <= first["w"], first
        if figure:
            assert fig is not None, "the first screen shows the summary figure"
            assert 0 <= fig["top"] and fig["bottom"] <= first["h"], first
            assert fig["right"] <= first["w"], first
            beside, under = v["right"] <= fig["left"] + 1, v["bottom"] <= fig["top"] + 1
            assert beside or under, f"the verdicts and the figure overlap: {first}"
    nav = page.evaluate(_NAV_AT_BOTTOM_JS)
    assert nav["y"] > 0, nav  # the page is taller than the viewport: it did scroll
    assert len(nav["navs"]) == 1, nav  # one navigation shown: the sidebar or the top bar
    r = nav["navs"][0]
    assert 0 <= r["top"] < nav["h"] - 20 and r["bottom"] > r["top"] + 20, (size, nav)
    assert 0 <= r["left"] and r["right"] <= nav["w"], (size, nav)


def _check_folds(page) -> None:
    """Every table folded behind a summary (the data tables' with their CSV link); clicking a
    fold's summary (beside its link) opens it and shows its table; with every fold open, no
    table widens the page at any viewport."""
    folds = page.evaluate(_FOLDS_JS)
    assert folds["tables"] > 0 and folds["in_folds"] == folds["tables"], folds
    assert not folds["data_folds_without_csv"], folds
    fold_id = page.evaluate("() => document.querySelector('details.fold:not([open])').id")
    closed = page.locator(f"details#{fold_id}")
    table = closed.locator("table.tab")
    assert not table.evaluate("t => t.checkVisibility()")  # folded: not shown
    summary = closed.locator(":scope > summary")
    summary.scroll_into_view_if_needed()
    summary.click(position={"x": 4, "y": 6})  # on the fold's marker, not on the CSV link
    assert closed.evaluate("d => d.open")
    assert table.evaluate("t => t.checkVisibility()")
    box = table.bounding_box()
    assert box is not None and box["height"] > 0
    page.evaluate("() => document.querySelectorAll('details').forEach(d => { d.open = true; })")
    for size in VIEWPORTS:
        page.set_viewport_size(size)
        wide = page.evaluate(_WIDE_JS)
        assert wide["scroll_width"] <= wide["inner"] and not wide["wide"], (size, "unfolded", wide)


def check_report(
    browser, base: str, root: Path, shot: Path, *, require_layout=False, figure=None
) -> dict:
    """Open ``base + index.html`` and assert what the module says; returns the counts.

    ``require_layout``: the page must have the chapters layout. ``figure``: the first screen
    must show a figure (True), need not (False), or must when the page has one (None).
    """
    page = browser.new_page(viewport=VIEWPORT)
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    failed: list[str] = []
    page.on("requestfailed", lambda r: failed.append(r.url))
    page.on("response", lambda r: failed.append(f"{r.status} {r.url}") if r.status >= 400 else None)
    page.goto(base + "index.html", wait_until="load")
    media = page.evaluate(_MEDIA_JS)
    assert media["images"] > 0
    assert not media["broken_images"], media
    assert not media["broken_videos"], media

    ids = set(page.evaluate("() => [...document.querySelectorAll('[id]')].map(e => e.id)"))
    links = page.evaluate(_LINKS_JS)
    n_csv = 0
    for ln in links:
        href = ln["href"]
        if href.startswith("#"):
            assert href[1:] in ids, f"internal link {href} has no target"
        elif not href.startswith(("http://", "https://", "data:", "mailto:")):
            target = (root / href.split("#")[0]).resolve()
            assert target.is_file(), f"link {href} does not resolve"
            if ln["csv"]:
                n_csv += 1
                resp = page.request.get(base + href)
                assert resp.ok, f"{href}: HTTP {resp.status}"
    n_tables = page.evaluate("() => document.querySelectorAll('table.tab').length")
    n_checks_tables = page.evaluate(
        "() => [...document.querySelectorAll('h3')].filter(h => h.id.endsWith('-checks')).length"
    )
    assert n_csv == n_tables - n_checks_tables, "every data table links to its CSV"

    verdict_rows = page.evaluate("() => document.querySelectorAll('#verdicts tr').length - 1")
    assert verdict_rows >= 7
    layout = page.evaluate(_LAYOUT_JS) is not None
    assert layout or not require_layout, "the page has the chapters layout (report-layout meta)"
    if figure is None:
        figure = page.evaluate("() => !!document.querySelector('#first-screen figure img')")
    page.evaluate("() => window.scrollTo(0, 0)")
    shot.parent.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(shot))
    for size in VIEWPORTS if layout else (VIEWPORT,):
        _check_viewport(page, size, layout=layout, figure=figure)
    if layout:
        page.set_viewport_size(VIEWPORT)
        _check_folds(page)
    assert not errors, errors
    assert not failed, failed
    page.close()
    return {"images": media["images"], "videos": media["videos"], "csv_links": n_csv,
            "layout": layout}  # fmt: skip


def test_committed_report_in_browser(browser, serve, tmp_path):
    assert (REPORTS / "index.html").exists(), "the report is committed (make snapshot writes it)"
    t0 = time.perf_counter()
    shot = tmp_path / "screenshot_first_screen.png"
    res = check_report(browser, serve(REPORTS), REPORTS, shot, require_layout=True, figure=True)
    keep = REPORTS.parent / "build"
    keep.mkdir(exist_ok=True)
    shutil.copy(shot, keep / "screenshot_first_screen.png")
    print(f"committed report: {res}, {time.perf_counter() - t0:.1f} s")


def test_fresh_small_report_in_browser(browser, serve, tmp_path):
    from validation.report.build import build_report

    t0 = time.perf_counter()
    build_report(tmp_path, sections={"heel_to_toe", "robots", "models"}, readme=False)
    t1 = time.perf_counter()
    res = check_report(browser, serve(tmp_path), tmp_path, tmp_path / "first_screen.png",
                       require_layout=True)  # fmt: skip
    print(
        f"small report: built in {t1 - t0:.1f} s, checked in {time.perf_counter() - t1:.1f} s: {res}"
    )


def _synthetic_report(root: Path) -> None:
    """A page written by the report's writer from the typed run the verdict tests use (every
    verdict row, with its texts and numbers), a section per part a verdict links to, each with
    a wide and a long table and its checks, and a first-screen figure of the summary figure's
    size (946 x 709 px at 110 dpi)."""
    import numpy as np
    import pandas as pd
    from matplotlib.figure import Figure

    from tests import verdict_results as vr
    from validation.report.build import write_report
    from validation.report.performance import performance
    from validation.report.section import Section
    from validation.report.verdicts import verdicts
    from validation.results import Check

    results = vr.run_like_the_report()
    perf = performance(results)
    keys = sorted({v.anchor for v in verdicts(results) if v.anchor} | {perf.anchor})
    fig_dir = root / "figures"
    fig_dir.mkdir(parents=True)
    paths = []
    for name in ("summary", "detail"):
        fig = Figure(figsize=(946 / 110, 709 / 110), dpi=110)
        ax = fig.add_subplot()
        ax.barh(range(5), [3, 4, 2, 5, 1], color="tab:green")
        ax.set_title(f"{name}: where each claim holds")
        paths.append(fig_dir / f"{name}.png")
        fig.savefig(paths[-1], dpi=110)
    rng = np.random.default_rng(0)
    wide = pd.DataFrame(rng.normal(size=(12, 30)), columns=[f"quantity_{i}_mm" for i in range(30)])
    long = pd.DataFrame({"case": [f"case_{i}" for i in range(260)], "err_mm": rng.normal(size=260)})
    text = f"A path longer than a phone: `validation/experiments/{'x' * 60}.py`. " + "Words. " * 40
    sections = [
        Section(k, f"Section {k}: a title long enough to wrap in the contents", text=text,
                tables=[("wide table", wide), ("long table", long)],
                figures=[("the detail figure", paths[1]), ("again", paths[1])],
                checks=[Check(f"{k}: ok", 1.0, 2.0), Check(f"{k}: also ok", 0.5, 1.0)])
        for k in keys
    ]  # fmt: skip
    sections.append(Section("boundaries", "Where each claim breaks", text=text,
                            figures=[("summary", paths[0])], first_screen=("summary", paths[0]),
                            checks=[Check("boundaries: ok", 1.0, 2.0)]))  # fmt: skip
    prov = {"git_revision": "a" * 40, "git_dirty": False, "date_utc": "now", "platform": "p",
            "cpu_count": 2, "python": "3", "packages": {},
            "sources": {"paths": ["validation"], "sha256": "b" * 64, "files": 3, "dirty": False}}  # fmt: skip
    write_report(sections, results, prov, root, 1.0)


def test_synthetic_report_layout_in_browser(browser, serve, tmp_path):
    """The chapters layout on every verdict row and a first-screen figure, at the three
    viewports (no simulation: the page is written from the verdict tests' typed run)."""
    t0 = time.perf_counter()
    _synthetic_report(tmp_path)
    t1 = time.perf_counter()
    res = check_report(browser, serve(tmp_path), tmp_path, tmp_path / "first_screen.png",
                       require_layout=True, figure=True)  # fmt: skip
    print(f"synthetic report: written in {t1 - t0:.1f} s, checked in "
          f"{time.perf_counter() - t1:.1f} s: {res}")  # fmt: skip
