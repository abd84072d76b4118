"""The report sections of the bundled studies: each study at its ``report`` size, run on a
LocalCluster, its table summarised and drawn as fidelity maps."""

from __future__ import annotations

from pathlib import Path

from ..report.section import Section
from .maps import summarize
from .run import run_study
from .spec import load_study

__all__ = ["impact_fidelity_section", "study_section"]


def study_section(name: str, fig_dir: str | Path, *, size: str = "report", progress=None,
                  text: str = "") -> Section:  # fmt: skip
    """Run study ``name`` at ``size`` (results in ``fig_dir/../data/``) and draw its maps."""
    from ..figures.studies import plot_study

    study = load_study(name, size)
    fig_dir = Path(fig_dir)
    out = fig_dir.parent / "data" / f"study_{study.label}.parquet"
    r = run_study(study, out, overwrite=True, progress=progress is not None)
    summ = summarize(r.table, study.params, study.bounds)
    sec = Section(f"study_{study.name}", f"Study: {study.description or study.name}", text=text)
    sec.figures += plot_study(summ, study, fig_dir)
    wide = summ.pivot_table(index=study.params, columns="metric", values="mean").reset_index()
    sec.tables += [("fidelity map (mean over repeats)", wide)]
    failed = r.table[r.table["status"] != "ok"]
    if len(failed):
        sec.tables.append(("failed points", failed[["point_id", *study.params, "error"]]))
    sec.summary = {
        "study": study.label,
        "points": len(study.points),
        "failed": int(len(failed)),
        "wall_s": r.wall_s,
        "workers": r.n_workers,
        "breaking_combinations": {
            m: int(g["breaks"].sum()) for m, g in summ.groupby("metric") if g["bound"].notna().any()
        },
    }
    return sec


def impact_fidelity_section(fig_dir, progress=None) -> Section:
    """Study (a): impact fidelity vs contact time constant x damping ratio."""
    return study_section(
        "impact_fidelity",
        fig_dir,
        progress=progress,
        text=(
            "Every drop of the drops case predicted by Eq. 27 from MuJoCo's pre-impact state and "
            "compared with MuJoCo's post-impact state, over MuJoCo's contact time constant "
            "(solref[0]) and damping ratio (solref[1]); repeats draw other drops (the case's "
            "generator seed). Angular [rad/s] and linear [m/s] post-impact velocity errors are "
            "separate maps. Hatched cells leave the stated bound or failed."
        ),
    )
