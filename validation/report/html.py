"""The report as one HTML page, ``index.html``: the same content as ``summary.md``."""

from __future__ import annotations

import html
import json
from pathlib import Path

from .markdown import fmt, rel_path
from .section import Section, failed_checks

__all__ = ["CSS", "index_html"]

CSS = (
    "body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em;line-height:1.4}"
    "table.tab{border-collapse:collapse;font-size:12px;margin:.5em 0}"
    "table.tab td,table.tab th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
    "figure{display:inline-block;margin:.5em}img{max-width:100%}"
    "figcaption{font-size:12px;color:#444}"
)


def _section(s: Section, root: Path) -> list[str]:
    out = [f'<section id="{s.key}"><h2>{html.escape(s.title)}</h2><p>{html.escape(s.text)}</p>']
    for cap, path in s.figures:
        rel = rel_path(Path(path), root)
        out.append(
            f'<figure><img src="{rel}" alt="{html.escape(cap)}">'
            f"<figcaption>{html.escape(cap)}</figcaption></figure>"
        )
    for cap, df in s.tables:
        out.append(
            f"<h3>{html.escape(cap)}</h3>"
            + df.head(200).to_html(
                index=False, float_format=lambda v: fmt(v), border=0, classes="tab"
            )
        )
    if s.checks:
        ct = s.checks_table()
        out.append("<h3>checks</h3>" + ct.to_html(index=False, border=0, classes="tab"))
    out.append("</section>")
    return out


def index_html(sections: list[Section], prov: dict, root: Path, wall_s: float) -> str:
    """The text of ``index.html``: a provenance header, then every section."""
    fails = failed_checks(sections)
    n_checks = sum(len(s.checks) for s in sections)
    head = (
        f"<h1>Validation report</h1><p>git {html.escape(prov['git_revision'])}, "
        f"{html.escape(prov['date_utc'])} UTC, run time {wall_s:.1f} s; "
        f"{n_checks - len(fails)} of {n_checks} checks pass.</p>"
        f"<pre>{html.escape(json.dumps(prov, indent=1))}</pre>"
    )
    body = "".join(part for s in sections for part in _section(s, root))
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>Validation report</title>"
        f"<style>{CSS}</style></head><body>{head}{body}</body></html>\n"
    )
