"""The report's walking section (issue 6): runs the walking study (:mod:`validation.walking.study`),
draws its figures (:mod:`validation.figures.walking`) and returns a
:class:`validation.report.section.Section` with tables, checks and text. This module assembles the
section and draws its figures (:func:`_figures`); the pieces are beside it: the tables
(:mod:`.section_tables`), the summary numbers and the checks (:mod:`.section_checks`) and the text
(:mod:`.section_text`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from validation.figures.walking import (
    fig_closed_loop,
    fig_fidelity,
    fig_fidelity_grid,
    fig_headings,
    fig_skill,
    fig_step_errors,
    fig_trails,
    render_strip,
)
from validation.report.section import Section

from .closed_loop import BANDS
from .compare import geometry_table
from .section_checks import _checks, _summary
from .section_tables import _section_tables, _Tables, _tables
from .section_text import _text
from .study import (
    FREE,
    MAIN_FRACTION,
    ONE_STEP,
    ONE_STEP_COMP,
    WalkingStudy,
    control_table,
    gait_summary,
    run_study,
    step_error_tables,
)

__all__ = ["walking_section"]


def walking_section(
    out_dir: Path,
    *,
    steps: int = 20,
    warmup: int = 10,
    progress: Callable[[str], None] | None = None,
    study: WalkingStudy | None = None,
    strip: bool = True,
) -> Section:
    """Run the walking study (or use ``study``) and write its figures into ``out_dir``."""
    t_all = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    study = study or run_study(steps=steps, warmup=warmup, progress=progress)
    say = progress or (lambda msg: None)
    summ = gait_summary(study.main, warmup=study.warmup)
    say("tables and figures")
    tabs = _tables(study)
    figs, t_strip = _figures(study, tabs, out, strip=strip, say=say)
    tabs.per_step.to_csv(out / "walking_steps.csv", index=False)
    tabs.fid.to_csv(out / "walking_fidelity.csv", index=False)
    tabs.geo.to_csv(out / "walking_geometry.csv", index=False)
    tabs.skill.to_csv(out / "walking_skill.csv", index=False)
    summary = _summary(study, tabs, summ, t_strip)
    sec = Section(
        "walking",
        "Walking (Section IV): MuJoCo gait against the reduced model",
        _text(study, tabs, summ, summary, steps=steps, t_strip=t_strip),
        _section_tables(tabs),
        figs,
        summary,
        _checks(study, tabs, summ, summary),
    )
    sec.wall_s = time.perf_counter() - t_all
    summary["wall_s"]["section_s"] = sec.wall_s
    return sec


# ----------------------------------------------------------------------------------------------
# figures
# ----------------------------------------------------------------------------------------------


def _figures(study: WalkingStudy, tabs: _Tables, out: Path, *, strip: bool, say):
    """The section's figures (caption, path) and the time the strip took."""
    run = study.main
    pn = study.predictions[(MAIN_FRACTION, ONE_STEP)]
    figs = [
        (
            "Contact trails: MuJoCo against the reduced model (one-step and free-running); "
            "axis crossings p_k and midpoints (Eq. 31)",
            fig_trails(
                run.trajectory,
                pn,
                study.predictions[(MAIN_FRACTION, ONE_STEP_COMP)],
                study.predictions.get((MAIN_FRACTION, FREE), []),
                geometry_table(run, pn),
                out / "walking_trails.png",
                leg_share=MAIN_FRACTION,
            ),
        ),
        (
            "Per-step errors of the reduced model (input replay, a diagnostic): look at which error grows "
            "with the step and which stays flat",
            fig_step_errors(
                step_error_tables(study), out / "walking_steps.png", leg_share=MAIN_FRACTION
            ),
        ),
        (
            "Fidelity study over the legs' share of the mass: look for what the locked model misses "
            "growing with the legs' mass (hypothesis 5)",
            fig_fidelity(
                tabs.fid,
                out / "walking_fidelity.png",
                control=control_table(study),
                control_share=min(study.runs),
            ),
        ),
        (
            "Walking direction by Eq. 29 and Eq. 30 against the measured heading: on the turn, look for "
            "Eq. 29 lagging the heading while it changes",
            fig_headings(tabs.geo, out / "walking_headings.png"),
        ),
    ]
    if len(tabs.skill):
        figs.append(
            (
                "Skill against the previous same-foot step, per metric and case: bars above 0 are where the "
                "model beats persistence (mostly push and speed change), below where it loses",
                fig_skill(tabs.skill, out / "walking_skill.png"),
            )
        )
    divs = {n: c.divergence for n, c in study.cases.items() if c.divergence is not None}
    if divs:
        figs.append(
            (
                "Closed-loop reduced walker against MuJoCo, per step and case, with the bands: look for the "
                "step at which each error leaves its band (step time and trail after one step)",
                fig_closed_loop(divs, BANDS, out / "walking_closed_loop.png"),
            )
        )
    if len(tabs.grid_skill):
        figs.append(
            (
                "Fidelity grid: skill against the previous same-foot step, per predictor, "
                "metric and grid point",
                fig_fidelity_grid(tabs.grid_skill, out / "walking_fidelity_grid.png"),
            )
        )
    t_strip = time.perf_counter()
    if strip:
        say("rendering a strip of the gait")
        try:
            k0 = min(12, max(len(run.steps) - 3, 0))
            figs.append(
                (
                    f"The gait, legs {100 * MAIN_FRACTION:g} % (side view, two steps from "
                    f"heel strike {k0}, equal time intervals)",
                    render_strip(run, study.frames, out / "walking_strip.png", first_step=k0),
                )
            )
        except Exception as exc:  # no OpenGL: say so, keep the rest of the section
            say(f"strip not rendered: {exc}")
    return figs, time.perf_counter() - t_strip
