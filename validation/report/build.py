"""``testbed report``: run every case and study and write ``reports/``.

Output: ``reports/summary.md`` (markdown, committed), ``reports/index.html`` (the same content as a
page), ``reports/figures/*.png`` (committed, small) and ``reports/data/*.csv`` (every table in
full; not committed). Provenance (git revision, package versions, machine, parameters) heads both.
"""

from __future__ import annotations

import datetime
import html
import importlib.metadata
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .section import Check, Section, failed_checks

__all__ = ["build_report", "provenance", "markdown_table"]

PACKAGES = (
    "mujoco",
    "pin",
    "example-robot-data",
    "numpy",
    "scipy",
    "pandas",
    "matplotlib",
    "bipedal-testbed",
)


def _git(*args) -> str:
    try:
        return subprocess.run(
            ["git", *args], capture_output=True, text=True, check=True, cwd=Path(__file__).parent
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def provenance() -> dict:
    versions = {}
    for p in PACKAGES:
        try:
            versions[p] = importlib.metadata.version(p)
        except importlib.metadata.PackageNotFoundError:
            versions[p] = "not installed"
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "git_revision": _git("rev-parse", "HEAD"),
        "git_dirty": bool(dirty) if dirty != "unknown" else "unknown",
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M:%S"),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "cpu_count": os.cpu_count(),
        "packages": versions,
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", ""),
    }


def _fmt(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        if v != v:
            return "nan"
        if v == 0:
            return "0"
        a = abs(v)
        return f"{v:.4g}" if 1e-3 <= a < 1e5 else f"{v:.3e}"
    return str(v).replace("|", "/")


def markdown_table(df: pd.DataFrame, max_rows: int = 40) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(str(c) for c in cols) + " |", "|" + "---|" * len(cols)]
    for _, row in df.head(max_rows).iterrows():
        lines.append("| " + " | ".join(_fmt(row[c]) for c in cols) + " |")
    if len(df) > max_rows:
        lines.append(f"\n*{len(df) - max_rows} more rows in the CSV file.*")
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------------
# sections that are not validation cases
# ----------------------------------------------------------------------------------------------


def robots_section() -> Section:
    from reduced_model.inertia import decompose_inertia
    from reduced_model.robots import (
        crosscheck_locked_inertia,
        load_robot,
        locked_inertia_eq2,
        robot_names,
    )

    rows = []
    for name in robot_names():
        rob = load_robot(name)
        for posture in rob.posture_names:
            q = rob.posture(posture)
            dec = decompose_inertia(locked_inertia_eq2(rob, q, "base"))
            chk = crosscheck_locked_inertia(rob, q)
            rows.append(
                {
                    "robot": name,
                    "posture": posture,
                    "mass_kg": dec.mass,
                    "com_base_x_m": dec.com[0],
                    "com_base_y_m": dec.com[1],
                    "com_base_z_m": dec.com[2],
                    "J1_kg_m2": dec.principal_moments[0],
                    "J2_kg_m2": dec.principal_moments[1],
                    "J3_kg_m2": dec.principal_moments[2],
                    "vs_crba_rel": chk.crba,
                    "vs_ccrba_rel": chk.ccrba,
                }
            )
    df = pd.DataFrame(rows)
    sec = Section(
        "robots",
        "Locked inertia of real robots (Eq. 2) against pinocchio",
        text=(
            "Eq. 2 summed over the bodies of each example-robot-data robot, in the base "
            "frame, decomposed into the form of Eq. 1 (principal moments at the CoM), "
            "and its largest relative difference from pinocchio's `crba` block and from "
            "its `ccrba` centroidal inertia moved to the base frame by the adjoint."
        ),
    )
    sec.tables.append(("locked inertia per robot and posture", df))
    worst = float(df[["vs_crba_rel", "vs_ccrba_rel"]].to_numpy().max())
    sec.checks.append(Check("robots: Eq. 2 vs pinocchio, worst relative difference", worst, 1e-10))
    sec.summary = {"worst_rel_diff": worst, "n": len(df)}
    return sec


def models_section(fig_dir: Path) -> Section:
    from mujoco_models.calibration import measure_profiles
    from mujoco_models.catalog import build_named
    from mujoco_models.render import render_image, save_png

    sec = Section(
        "models",
        "MuJoCo models and contact profiles",
        text=(
            "Pictures of the MuJoCo models built from the shared descriptions "
            "(`testbed model NAME --render`), and what each named contact profile "
            "achieves on the standard roll (heel-to-toe, 0.6 s, against the reduced "
            "model) and the standard drop (0.5 m/s, gravity off)."
        ),
    )
    for name, vis in (
        ("section5", "skeleton"),
        ("biped", "skeleton"),
        ("talos", "meshes"),
        ("g1", "meshes"),
    ):
        sim = build_named(name, visuals=vis)
        img = render_image(sim, width=360, height=300, azimuth=150.0)
        path = save_png(img, fig_dir / f"model_{name}.png")
        sec.figures.append((f"MuJoCo model `{name}`", path))
    prof = measure_profiles()
    sec.tables.append(("contact profiles: standard roll and drop", prof))
    sec.summary = {"profiles": prof.to_dict(orient="records")}
    return sec


def design_section(fig_dir: Path, progress=None) -> Section:
    from ..section5 import run_design_study

    s = run_design_study(out_dir=fig_dir, progress=progress)
    st, o = s["setup"], s["optimum"]
    sec = Section(
        "section5",
        "Section V: foot-shape design study",
        text=(
            f"Body: {st['body_source']} ({st['mass_kg']:.2f} kg). Initial orientation "
            f"gamma = Rx({st['gamma_deg'][0]} deg) Ry({st['gamma_deg'][1]} deg), "
            f"direction beta = {st['beta_deg']} deg of the initial angular velocity; "
            f"foot 2r_x = {st['foot_length_m']} m, 2r_z = {st['foot_height_m']} m; "
            f"no rotation about w_z; t_step = {st['t_step_s']} s; target "
            f"r_0,des = {st['target_m']}. The paper does not publish the inertia, gamma "
            "or beta; these are our documented choice (see the README). The optimum "
            f"2r_y = {o['width_m']:.6f} m, |w_init| = {o['speed_rad_s']:.6f} rad/s lies "
            f"{'inside' if o['interior'] else 'outside'} the sweep box; the adaptive "
            f"reference integrator confirms d = {o['d_reference_m']:.2e} m."
        ),
    )
    opt = pd.DataFrame([s["steepest_descent"], s["newton"]])
    sec.tables.append(("optimisers after the sweep (fast path)", opt))
    if "reproduction" in s:
        sec.tables.append(
            (
                "reproduction study: gamma, beta for the paper's optimum "
                "(2r_y = 0.274 m, |w| = 1.22 rad/s)",
                pd.DataFrame(s["reproduction"]),
            )
        )
    for cap, name in (
        ("Fig. 4: contact trails of the sweep and the optimum", "section5_fig4_trails.png"),
        ("Distance d over the sweep, optimiser paths", "section5_objective.png"),
        (
            "Trails with the gamma, beta that put the optimum at the paper's values",
            "section5_reproduction_trails.png",
        ),
    ):
        if (fig_dir / name).exists():
            sec.figures.append((cap, fig_dir / name))
    sec.checks += [
        Check("section5: Newton d (fast path)", o["d_fast_m"], 1e-9, unit="m"),
        Check("section5: d by the reference integrator", o["d_reference_m"], 1e-8, unit="m"),
        Check("section5: steepest descent d", s["steepest_descent"]["d_m"], 1e-6, unit="m"),
        Check("section5: optimum inside the sweep box", float(o["interior"]), 1.0, ">="),
    ]
    sec.summary = s
    (fig_dir / "section5_sweep.csv").unlink(missing_ok=True)
    (fig_dir / "section5_summary.json").unlink(missing_ok=True)
    return sec


def impacts_section(case_sections: list[Section]) -> Section:
    """Every impact of the drop, rocking and humanoid cases in one table."""
    frames = []
    for s in case_sections:
        for cap, df in s.tables:
            if cap.startswith("per-impact energies") and "energy_lost_measured_J" in df:
                cols = [
                    c
                    for c in (
                        "impact",
                        "joints",
                        "foot",
                        "kinetic_before_J",
                        "energy_lost_measured_J",
                        "energy_lost_eq27_J",
                        "energy_lost_eq17_J",
                        "rel_err_eq27",
                        "rel_err_eq17",
                        "energy_lost_eq27_e_J",
                        "rel_err_eq27_e",
                        "friction_ratio",
                        "admissible",
                    )
                    if c in df
                ]
                f = df[cols].copy()
                f.insert(0, "case", s.key)
                frames.append(f)
    df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    sec = Section(
        "impacts",
        "Per-impact energy: measured in MuJoCo, Eq. 27 and Eq. 17",
        text=(
            "Energy lost at every impact of the drop, rocking and humanoid cases, "
            "measured in MuJoCo (drop of kinetic + penetration-corrected potential "
            "energy between the pre-impact step and 4 contact time constants after the "
            "onset) and predicted from MuJoCo's own pre-impact state by Eq. 27 (locked "
            "inertia) and Eq. 17 (full mass matrix, joints free through the impact). "
            "`rel_err` = (predicted - measured) / measured. `eq27_e`: Eq. 27 with the "
            "profile's effective restitution on the normal row."
        ),
    )
    sec.tables.append(("all impacts", df))
    if len(df):
        sec.summary = {"n": len(df)}
    return sec


# ----------------------------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------------------------


def _rel(path: Path, root: Path) -> str:
    return os.path.relpath(path, root).replace(os.sep, "/")


def _write(sections: list[Section], prov: dict, root: Path, wall_s: float) -> None:
    data_dir = root / "data"
    data_dir.mkdir(parents=True, exist_ok=True)
    fails = failed_checks(sections)
    n_checks = sum(len(s.checks) for s in sections)
    md = [
        "# Validation report: reduced locked-inertia rolling-foot model vs MuJoCo",
        "",
        "Generated by `make report` (`testbed report`). Do not edit by hand.",
        "",
        "## Provenance",
        "",
        f"- git revision `{prov['git_revision']}`"
        + (" (with uncommitted changes)" if prov["git_dirty"] is True else ""),
        f"- generated {prov['date_utc']} UTC on `{prov['platform']}`, {prov['cpu_count']} CPUs, "
        f"Python {prov['python']}; run time {wall_s:.1f} s",
        "- packages: " + ", ".join(f"{k} {v}" for k, v in prov["packages"].items()),
        "",
        "## Regression checks",
        "",
        f"{n_checks - len(fails)} of {n_checks} checks pass."
        + (
            " Failing: "
            + "; ".join(f"{c.name} = {c.value:.4g} (bound {c.kind} {c.bound:g})" for _, c in fails)
            if fails
            else ""
        ),
        "",
        "| section | time [s] | checks | passed |",
        "|---|---|---|---|",
    ]
    for s in sections:
        md.append(
            f"| [{s.title}](#{s.key}) | {s.wall_s:.1f} | {len(s.checks)} | "
            f"{sum(c.passed for c in s.checks)} |"
        )
    md.append("")
    body_html = []
    for s in sections:
        md += [f'<a id="{s.key}"></a>', "", f"## {s.title}", "", s.text, ""]
        body_html.append(
            f'<section id="{s.key}"><h2>{html.escape(s.title)}</h2><p>{html.escape(s.text)}</p>'
        )
        for cap, path in s.figures:
            rel = _rel(Path(path), root)
            md += [f"![{cap}]({rel})", f"*{cap}*", ""]
            body_html.append(
                f'<figure><img src="{rel}" alt="{html.escape(cap)}">'
                f"<figcaption>{html.escape(cap)}</figcaption></figure>"
            )
        for i, (cap, df) in enumerate(s.tables):
            csv = data_dir / f"{s.key}_{i}.csv"
            df.to_csv(csv, index=False)
            md += [f"**{cap}** ([csv]({_rel(csv, root)}))", "", markdown_table(df), ""]
            body_html.append(
                f"<h3>{html.escape(cap)}</h3>"
                + df.head(200).to_html(
                    index=False, float_format=lambda v: _fmt(v), border=0, classes="tab"
                )
            )
        if s.checks:
            ct = s.checks_table()
            md += ["**checks**", "", markdown_table(ct), ""]
            body_html.append("<h3>checks</h3>" + ct.to_html(index=False, border=0, classes="tab"))
        body_html.append("</section>")
    (root / "summary.md").write_text("\n".join(md) + "\n")
    css = (
        "body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em;line-height:1.4}"
        "table.tab{border-collapse:collapse;font-size:12px;margin:.5em 0}"
        "table.tab td,table.tab th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
        "figure{display:inline-block;margin:.5em}img{max-width:100%}"
        "figcaption{font-size:12px;color:#444}"
    )
    head = (
        f"<h1>Validation report</h1><p>git {html.escape(prov['git_revision'])}, "
        f"{html.escape(prov['date_utc'])} UTC, run time {wall_s:.1f} s; "
        f"{n_checks - len(fails)} of {n_checks} checks pass.</p>"
        f"<pre>{html.escape(json.dumps(prov, indent=1))}</pre>"
    )
    (root / "index.html").write_text(
        f"<!doctype html><html><head><meta charset='utf-8'><title>Validation report</title>"
        f"<style>{css}</style></head><body>{head}{''.join(body_html)}</body></html>\n"
    )
    (root / "provenance.json").write_text(
        json.dumps(
            {**prov, "wall_s": wall_s, "checks": [c.as_row() for s in sections for c in s.checks]},
            indent=1,
            default=float,
        )
    )


def build_report(out_dir: str | Path = "reports", *, progress=None, sections=None) -> dict:
    """Run everything and write the report. ``sections`` may restrict to some keys."""
    from ..cases import load_validation_case, validation_case_paths
    from ..convergence import convergence_section
    from ..harness import run_case

    t_all = time.perf_counter()
    say = progress or (lambda m: None)
    root = Path(out_dir)
    fig_dir = root / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    prov = provenance()
    out: list[Section] = []

    def add(key, fn):
        if sections is not None and key not in sections:
            return None
        t0 = time.perf_counter()
        say(f"[{time.perf_counter() - t_all:6.1f} s] {key} ...")
        sec = fn()
        sec.wall_s = sec.wall_s or (time.perf_counter() - t0)
        out.append(sec)
        say(
            f"[{time.perf_counter() - t_all:6.1f} s] {key} done in {time.perf_counter() - t0:.1f} s"
            f" ({sum(c.passed for c in sec.checks)}/{len(sec.checks)} checks pass)"
        )
        return sec

    add("section5", lambda: design_section(fig_dir, progress=say))
    case_secs = []
    order = [
        "section5_optimum",
        "heel_to_toe",
        "drops_section5",
        "locked_biped",
        "rocking_biped",
        "humanoid_drop",
    ]
    paths = validation_case_paths()
    for name in order + sorted(set(paths) - set(order)):
        if name in paths:
            s = add(name, lambda n=name: run_case(load_validation_case(n), fig_dir=fig_dir))
            if s is not None:
                case_secs.append(s)
    if case_secs:
        out.append(impacts_section(case_secs))
    add("convergence", lambda: convergence_section(fig_dir, progress=say))
    for key, mod, fn in EXTRA_SECTIONS:
        add(key, lambda m=mod, f=fn: getattr(__import__(m, fromlist=[f]), f)(fig_dir, progress=say))
    add("robots", robots_section)
    add("models", lambda: models_section(fig_dir))
    wall = time.perf_counter() - t_all
    _write(out, prov, root, wall)
    fails = failed_checks(out)
    say(
        f"[{wall:6.1f} s] wrote {root / 'summary.md'} and {root / 'index.html'}; "
        f"{len(fails)} failing checks"
    )
    return {
        "wall_s": wall,
        "sections": [s.key for s in out],
        "failed": [{"section": k, **c.as_row()} for k, c in fails],
    }


#: Studies from other modules that join the report: (key, module, function(fig_dir, progress)).
EXTRA_SECTIONS: list[tuple[str, str, str]] = [
    ("walking", "validation.walking_report", "walking_section"),
    ("bench", "validation.bench", "bench_section"),
]
