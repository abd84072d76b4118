"""``testbed report``: run every case and study and write the report to a folder.

Output: ``summary.md`` (markdown), ``index.html`` (the same content as a page), ``verdicts.json``
(does the paper hold: :mod:`.verdicts`, computed from this run), ``figures/*.png`` and
``walking.mp4`` and ``data/*.csv`` (every table in full). Both documents open with the verdicts
(each decided by its claim's criterion, :mod:`.claims`), their definitions and the performance
table (timings, not claims); provenance (git revision, a hash of the sources the report ran,
package versions, machine) follows. The main job writes to an untracked folder; the committed
snapshot is the repository's ``reports/``, refreshed on request with the README's results block
(``readme``, :mod:`.readme`).

Each part of the run (:class:`Part`) is computed by the package that owns it and returns a typed
result; its section is built from that result by :mod:`.sections` (imported explicitly here), and
the verdicts read the results (:class:`~validation.report.run_results.RunResults`). The writers live
beside this module: :mod:`.provenance`, :mod:`.markdown` (``summary.md`` and the CSV files),
:mod:`.html` (``index.html``).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from reduced_model.names import did_you_mean

from ..results import CaseFailure, failed_checks
from .html import index_html
from .markdown import markdown_table, summary_markdown, write_tables
from .performance import performance
from .provenance import provenance
from .readme import REPO_ROOT, update_readme
from .run_results import RunResults
from .section import Section, error_section
from .verdicts import verdicts

__all__ = ["Part", "build_report", "provenance", "markdown_table", "write_report", "extra_parts"]

#: The bundled validation cases, in the report's order (others follow, sorted by name).
CASE_ORDER = (
    "section5_optimum",
    "heel_to_toe",
    "drops_section5",
    "locked_biped",
    "rocking_biped",
    "humanoid_drop",
)


@dataclass(frozen=True)
class Part:
    """A part of the report: ``compute(root, say)`` returns its typed result (a field of
    :class:`~validation.report.run_results.RunResults` named ``key``), ``section(result, fig_dir)``
    builds its section from that result."""

    key: str
    compute: Callable[[Path, Callable[[str], None]], object]
    section: Callable[[object, Path], Section]


def extra_parts() -> list[Part]:
    """The parts after the cases and the convergence study, in the report's order."""
    from ..experiments.arena.result import run_report_arena
    from ..experiments.bench import run_report_bench
    from ..experiments.stability.study import read_stored as stored_stability
    from ..experiments.studies import bundled as studies
    from ..experiments.studies.claim_boundaries import where_claims_break
    from ..experiments.studies.stored_budget import stored_budget
    from ..experiments.walking.humanoid_results import run_humanoid_walking
    from ..experiments.walking.study_result import run_walking
    from .sections import arena, bench, boundaries, error_budget, humanoids, stability, walking
    from .sections import studies as study_sections

    def data(root: Path) -> Path:
        return root / "data"

    return [
        Part("walking", lambda root, say: run_walking(progress=say),
             lambda r, fig: walking.section(r, fig)),
        Part("bench", lambda root, say: run_report_bench(progress=say), bench.section),
        Part("study_impact_fidelity",
             lambda root, say: studies.impact_fidelity(data(root), progress=say),
             study_sections.impact_fidelity_section),
        Part("study_work_precision",
             lambda root, say: studies.work_precision(data(root), progress=say),
             study_sections.work_precision_section),
        Part("study_walking_fidelity",
             lambda root, say: studies.walking_fidelity(data(root), progress=say),
             study_sections.walking_fidelity_section),
        Part("study_section5_robustness",
             lambda root, say: studies.section5_robustness(data(root), progress=say),
             study_sections.section5_robustness_section),
        Part("g1_walking", lambda root, say: run_humanoid_walking(progress=say), humanoids.section),
        # every registered model on the stored gait logs: read, never re-walked in MuJoCo
        Part("arena", lambda root, say: run_report_arena(progress=say), arena.section),
        # the stored error-budget study over the five hypotheses: read and analysed, not walked
        Part("error_budget", lambda root, say: stored_budget(progress=say),
             error_budget.section),
        # the stored stability study (both models' return maps): read, never walked here
        Part("stability", lambda root, say: stored_stability(), stability.section),
        # the stored full-size boundary and sensitivity studies: read, re-run only when stale
        Part("boundaries", lambda root, say: where_claims_break(progress=say), boundaries.section),
    ]  # fmt: skip


def write_report(
    sections: list[Section], results: RunResults, prov: dict, root: Path, wall_s: float
) -> None:
    """Write ``summary.md``, ``index.html``, ``verdicts.json`` (the verdicts of ``results``),
    ``provenance.json`` and ``data/*.csv`` into ``root``."""
    write_tables(sections, root)
    vs = verdicts(results)
    perf = performance(results)
    n_checks = sum(len(s.checks) for s in sections)
    (root / "verdicts.json").write_text(
        json.dumps(
            {
                "wall_s": round(wall_s, 1),
                "cpu_count": prov.get("cpu_count"),
                "git_revision": prov.get("git_revision"),
                "git_dirty": prov.get("git_dirty"),
                "sources": prov.get("sources"),
                "n_checks": n_checks,
                "n_checks_passed": n_checks - len(failed_checks(sections)),
                "sections": [s.key for s in sections],
                "verdicts": [v.as_dict() for v in vs],
                "performance": perf.as_dict() if perf is not None else None,
            },
            indent=1,
            default=float,
        )
        + "\n"
    )
    (root / "summary.md").write_text(summary_markdown(sections, prov, root, wall_s, vs, perf))
    (root / "index.html").write_text(index_html(sections, prov, root, wall_s, vs, perf))
    (root / "provenance.json").write_text(
        json.dumps(
            {**prov, "wall_s": wall_s, "checks": [c.as_row() for s in sections for c in s.checks]},
            indent=1,
            default=float,
        )
    )


def previous_part_times(out_dir: Path) -> dict[str, float]:
    """Each part's wall time (s) in the last report written to ``out_dir``, else in the committed
    snapshot (``reports/provenance.json``: ``part_wall_s``), in run order; empty if neither has
    them. The progress lines' ETA is read from them."""
    for path in (Path(out_dir) / "provenance.json", REPO_ROOT / "reports" / "provenance.json"):
        try:
            times = json.loads(path.read_text()).get("part_wall_s")
        except (OSError, ValueError):
            continue
        if isinstance(times, dict) and times:
            return {str(k): float(v) for k, v in times.items()}
    return {}


class _Runner:
    """Runs the selected parts one after another, timing and logging each; keeps their typed
    results (by key; the cases by name) and sections. ``expected``: each part's wall time in the
    last run (:func:`previous_part_times`), from which every part's start line states the
    parts left and an ETA."""

    def __init__(self, sections, say, expected: dict[str, float] | None = None):
        self.only, self.say = sections, say
        self.t_all = time.perf_counter()
        self.out: list[Section] = []
        self.results: dict[str, object] = {}
        self.cases: dict = {}
        self.failed: dict[str, str] = {}
        self.part_wall: dict[str, float] = {}
        self.expected = {k: v for k, v in (expected or {}).items()
                         if self.only is None or k in self.only}  # fmt: skip

    def _log(self, msg: str) -> None:
        self.say(f"[{time.perf_counter() - self.t_all:6.1f} s] {msg}")

    def eta_text(self, key: str) -> str:
        """``part 7 of 30, ETA 640 s`` before part ``key`` starts: the parts of the last run not
        yet done this time, with their wall times then (a part the last run did not have is
        counted, its time unknown)."""
        if not self.expected:
            return ""
        left = [k for k in self.expected if k not in self.part_wall and k != key]
        total = len(set(self.expected) | set(self.part_wall) | {key})
        rest = self.expected.get(key, 0.0) + sum(self.expected[k] for k in left)
        unknown = "" if key in self.expected else "; this part's time unknown"
        return (f" (part {len(self.part_wall) + 1} of {total}, ETA {rest:.0f} s from the last "
                f"run's part times{unknown})")  # fmt: skip

    def add(self, key: str, compute: Callable[[], object], section: Callable[[object], Section],
            *, case: bool = False):  # fmt: skip
        """Compute part ``key``'s result and build its section (a part that raises becomes an
        error section and a failure of the run; ``case``: a validation case, whose failure is a
        result of its own); returns the result (None if it raised)."""
        if self.only is not None and key not in self.only:
            return None
        t0 = time.perf_counter()
        self._log(f"{key} ...{self.eta_text(key)}")
        try:
            res = compute()
            sec = section(res)
        except Exception as exc:  # noqa: BLE001 - isolation: recorded in the report, exit 1
            res, err = None, f"{type(exc).__name__}: {exc}"
            sec = error_section(key, key, err)
            self.failed[key] = err
            self._log(f"{key} FAILED: {exc!r}")
        if isinstance(res, CaseFailure):
            self.failed[key] = res.error
        elif res is not None:
            (self.cases if case else self.results)[key] = res
        sec.wall_s = sec.wall_s or (time.perf_counter() - t0)
        self.part_wall[key] = time.perf_counter() - t0
        self.out.append(sec)
        self._log(
            f"{key} done in {time.perf_counter() - t0:.1f} s"
            f" ({sum(c.passed for c in sec.checks)}/{len(sec.checks)} checks pass)"
        )
        return res

    def run_results(self) -> RunResults:
        return RunResults(cases=dict(self.cases), failed=dict(self.failed), **self.results)


def _case_names() -> list[str]:
    from ..experiments.cases import validation_case_paths

    paths = validation_case_paths()
    return [n for n in CASE_ORDER if n in paths] + sorted(set(paths) - set(CASE_ORDER))


def _cases(run: _Runner, fig_dir: Path) -> list:
    """Every bundled validation case; their results (failures included)."""
    from ..experiments.cases import run_case_isolated
    from .sections.cases import case_section

    out = []
    for name in _case_names():
        r = run.add(name, lambda n=name: run_case_isolated(n),
                    lambda res: case_section(res, fig_dir), case=True)  # fmt: skip
        if r is not None:
            out.append(r)
    return out


def _add_ledger(run: _Runner, cases: list, fig_dir: Path) -> None:
    """The impact energy ledger section (every case's, the walking study's and G1's impacts that
    ran), placed after the per-impact section (or at the end without one)."""
    from .sections import ledger

    sec = ledger.section(
        [r for r in cases if not isinstance(r, CaseFailure)],
        run.results.get("walking"),
        run.results.get("g1_walking"),
        fig_dir,
    )
    if not len(sec.tables[1][1]):
        return
    keys = [s.key for s in run.out]
    at = keys.index("impacts") + 1 if "impacts" in keys else len(run.out)
    run.out.insert(at, sec)


def _add_videos(run: _Runner, fig_dir: Path) -> None:
    """Film the walks into the walking and G1 sections, when those sections ran."""
    from ..experiments.walking.films import film_biped, film_g1
    from .sections.films import biped_video, g1_video

    for key, film, caption in (("walking", film_biped, biped_video),
                               ("g1_walking", film_g1, g1_video)):  # fmt: skip
        sec = next((s for s in run.out if s.key == key), None)
        if sec is None:
            continue
        t0 = time.perf_counter()
        sec.videos.append(caption(film(fig_dir)))
        run._log(f"{key} video in {time.perf_counter() - t0:.1f} s")


def section_keys() -> list[str]:
    """Every section key ``build_report`` knows, in the report's order (for ``--only``)."""
    return [
        "section5",
        *_case_names(),
        "convergence",
        *(p.key for p in extra_parts()),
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
                + did_you_mean(unknown[0], known)
            )


def build_report(
    out_dir: str | Path, *, progress=None, sections=None, readme: bool = False
) -> dict:
    """Run everything and write the report to ``out_dir``. ``sections`` may restrict to some
    keys. ``readme``: rewrite the README's results block from the new ``verdicts.json`` (the
    committed snapshot, ``testbed report --snapshot``; refused for a partial report)."""
    from ..experiments.convergence import run_convergence
    from ..experiments.models import models_and_profiles
    from ..experiments.robots import locked_inertia_of_robots
    from ..experiments.section5 import run_design_study
    from .sections import convergence, design, models, robots
    from .sections.cases import impacts_section

    check_request(out_dir, sections)
    if readme and sections is not None:
        raise ValueError("the README's results block is rewritten from a full report only")
    say = progress or (lambda m: None)
    root = Path(out_dir)
    run = _Runner(sections, say, previous_part_times(root))
    fig_dir = root / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    prov = provenance()

    run.add("section5", lambda: run_design_study(progress=say),
            lambda r: design.section(r, fig_dir))  # fmt: skip
    cases = _cases(run, fig_dir)
    if cases:
        imp = impacts_section([r for r in cases if not isinstance(r, CaseFailure)])
        if len(imp.tables[0][1]):
            run.out.append(imp)
    run.add("convergence", lambda: run_convergence(progress=say),
            lambda r: convergence.section(r, fig_dir))  # fmt: skip
    for part in extra_parts():
        run.add(part.key, lambda p=part: p.compute(root, say),
                lambda r, p=part: p.section(r, fig_dir))  # fmt: skip
    _add_ledger(run, cases, fig_dir)
    run.add("robots", locked_inertia_of_robots, robots.section)
    run.add("models", models_and_profiles, lambda r: models.section(r, fig_dir))
    _add_videos(run, fig_dir)
    wall = time.perf_counter() - run.t_all
    prov = {**prov, "part_wall_s": {k: round(v, 2) for k, v in run.part_wall.items()}}
    write_report(run.out, run.run_results(), prov, root, wall)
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
