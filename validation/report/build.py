"""``testbed report``: run every case and study and write ``reports/``.

Output: ``reports/summary.md`` (markdown, committed), ``reports/index.html`` (the same content as a
page), ``reports/verdicts.json`` (does the paper hold: :mod:`.verdicts`, computed from this run),
``reports/figures/*.png`` and ``walking.mp4`` (committed, small) and ``reports/data/*.csv`` (every
table in full). Both documents open with the verdicts; provenance (git revision, package versions,
machine) follows. Written into the repository's own ``reports/``, the run also rewrites the
README's results block from ``verdicts.json`` (:mod:`.readme`).

The writers live beside this module: :mod:`.provenance`, :mod:`.markdown` (``summary.md`` and the
CSV files), :mod:`.html` (``index.html``); the report's own sections in :mod:`.sections`.
"""

from __future__ import annotations

import importlib
import json
import time
from pathlib import Path

from .html import index_html
from .markdown import markdown_table, summary_markdown, write_tables
from .provenance import provenance
from .readme import REPO_ROOT, update_readme
from .section import Section, error_section, failed_checks
from .sections import design_section, impacts_section, models_section, robots_section
from .verdicts import verdicts

__all__ = ["build_report", "provenance", "markdown_table", "write_report", "EXTRA_SECTIONS"]

#: The bundled validation cases, in the report's order (others follow, sorted by name).
CASE_ORDER = (
    "section5_optimum",
    "heel_to_toe",
    "drops_section5",
    "locked_biped",
    "rocking_biped",
    "humanoid_drop",
)

#: Studies from other modules that join the report: (key, module, function(fig_dir, progress)).
EXTRA_SECTIONS: list[tuple[str, str, str]] = [
    ("walking", "validation.walking.section", "walking_section"),
    ("bench", "validation.bench", "bench_section"),
    ("study_impact_fidelity", "validation.studies.section", "impact_fidelity_section"),
    ("study_work_precision", "validation.studies.section", "work_precision_section"),
    ("study_walking_fidelity", "validation.studies.section", "walking_fidelity_section"),
    ("study_section5_robustness", "validation.studies.section", "section5_robustness_section"),
    ("g1_walking", "validation.walking.humanoid_section", "g1_walking_section"),
]


def write_report(sections: list[Section], prov: dict, root: Path, wall_s: float) -> None:
    """Write ``summary.md``, ``index.html``, ``verdicts.json``, ``provenance.json`` and
    ``data/*.csv`` into ``root``."""
    write_tables(sections, root)
    vs = verdicts(sections)
    n_checks = sum(len(s.checks) for s in sections)
    (root / "verdicts.json").write_text(
        json.dumps(
            {
                "wall_s": round(wall_s, 1),
                "cpu_count": prov.get("cpu_count"),
                "git_revision": prov.get("git_revision"),
                "n_checks": n_checks,
                "n_checks_passed": n_checks - len(failed_checks(sections)),
                "sections": [s.key for s in sections],
                "verdicts": [v.as_dict() for v in vs],
            },
            indent=1,
            default=float,
        )
        + "\n"
    )
    (root / "summary.md").write_text(summary_markdown(sections, prov, root, wall_s, vs))
    (root / "index.html").write_text(index_html(sections, prov, root, wall_s, vs))
    (root / "provenance.json").write_text(
        json.dumps(
            {**prov, "wall_s": wall_s, "checks": [c.as_row() for s in sections for c in s.checks]},
            indent=1,
            default=float,
        )
    )


class _Runner:
    """Runs the selected sections one after another, timing and logging each."""

    def __init__(self, sections, say):
        self.only, self.say = sections, say
        self.t_all = time.perf_counter()
        self.out: list[Section] = []

    def add(self, key: str, fn) -> Section | None:
        if self.only is not None and key not in self.only:
            return None
        t0 = time.perf_counter()
        self.say(f"[{time.perf_counter() - self.t_all:6.1f} s] {key} ...")
        try:
            sec = fn()
        except Exception as exc:  # noqa: BLE001 - isolation: recorded in the report, exit 1
            sec = error_section(key, key, exc)
            self.say(f"[{time.perf_counter() - self.t_all:6.1f} s] {key} FAILED: {exc!r}")
        sec.wall_s = sec.wall_s or (time.perf_counter() - t0)
        self.out.append(sec)
        self.say(
            f"[{time.perf_counter() - self.t_all:6.1f} s] {key} done in "
            f"{time.perf_counter() - t0:.1f} s"
            f" ({sum(c.passed for c in sec.checks)}/{len(sec.checks)} checks pass)"
        )
        return sec


def _cases(run: _Runner, fig_dir: Path) -> list[Section]:
    """Every bundled validation case, then the per-impact section gathered from them."""
    from ..cases import validation_case_paths
    from ..kinds import run_case_isolated

    paths = validation_case_paths()
    case_secs = []
    for name in list(CASE_ORDER) + sorted(set(paths) - set(CASE_ORDER)):
        if name in paths:
            s = run.add(name, lambda n=name: run_case_isolated(n, fig_dir=fig_dir))
            if s is not None:
                case_secs.append(s)
    return case_secs


def _add_video(run: _Runner, fig_dir: Path) -> None:
    """Film the walks (:mod:`.video`) into the walking and G1 sections, when those sections ran."""
    from .video import g1_walking_video, walking_video

    for key, film in (("walking", walking_video), ("g1_walking", g1_walking_video)):
        sec = next((s for s in run.out if s.key == key), None)
        if sec is None:
            continue
        t0 = time.perf_counter()
        sec.videos.append(film(fig_dir))
        run.say(
            f"[{time.perf_counter() - run.t_all:6.1f} s] {key} video in "
            f"{time.perf_counter() - t0:.1f} s"
        )


def section_keys() -> list[str]:
    """Every section key ``build_report`` knows, in the report's order (for ``--only``)."""
    from ..cases import validation_case_paths

    paths = validation_case_paths()
    cases = [n for n in CASE_ORDER if n in paths] + sorted(set(paths) - set(CASE_ORDER))
    return [
        "section5",
        *cases,
        "convergence",
        *(k for k, _, _ in EXTRA_SECTIONS),
        "robots",
        "models",
    ]


def check_request(out_dir: str | Path, sections=None) -> None:
    """Refuse, before anything runs, an output folder that cannot be one and unknown sections."""
    root = Path(out_dir)
    if root.exists() and not root.is_dir():
        raise ValueError(f"--out {str(root)!r} is an existing file; expected a folder")
    if sections is not None:
        known = section_keys()
        unknown = sorted(set(sections) - set(known))
        if unknown:
            raise ValueError(
                f"unknown report section(s) {unknown}; known sections: {', '.join(known)}"
            )


def build_report(
    out_dir: str | Path = "reports", *, progress=None, sections=None, readme: bool | None = None
) -> dict:
    """Run everything and write the report. ``sections`` may restrict to some keys. ``readme``:
    rewrite the README's results block from the new ``verdicts.json`` (default: when ``out_dir``
    is the repository's own ``reports/`` and every section ran)."""
    from ..convergence import convergence_section

    check_request(out_dir, sections)
    say = progress or (lambda m: None)
    run = _Runner(sections, say)
    root = Path(out_dir)
    fig_dir = root / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    prov = provenance()

    run.add("section5", lambda: design_section(fig_dir, progress=say))
    case_secs = _cases(run, fig_dir)
    imp = impacts_section(case_secs) if case_secs else None
    if imp is not None and len(imp.tables[0][1]):
        run.out.append(imp)
    run.add("convergence", lambda: convergence_section(fig_dir, progress=say))
    for key, mod, fn in EXTRA_SECTIONS:
        run.add(
            key,
            lambda m=mod, f=fn: getattr(importlib.import_module(m), f)(fig_dir, progress=say),
        )
    run.add("robots", robots_section)
    run.add("models", lambda: models_section(fig_dir))
    _add_video(run, fig_dir)
    wall = time.perf_counter() - run.t_all
    write_report(run.out, prov, root, wall)
    if readme is None:
        readme = sections is None and root.resolve() == (REPO_ROOT / "reports").resolve()
    if readme and (REPO_ROOT / "README.md").exists():
        if update_readme(REPO_ROOT / "README.md", root / "verdicts.json"):
            say("README.md: results block rewritten from verdicts.json")
    fails = failed_checks(run.out)
    say(
        f"[{wall:6.1f} s] wrote {root / 'summary.md'} and {root / 'index.html'}; "
        f"{len(fails)} failing checks"
    )
    return {
        "wall_s": wall,
        "sections": [s.key for s in run.out],
        "failed": [{"section": k, **c.as_row()} for k, c in fails],
    }
