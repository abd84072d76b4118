"""``testbed study STUDY``: run a parameter study on dask.distributed, draw its fidelity maps, or
benchmark the execution (``--bench``).

A study file (``validation/experiments/studies/*.toml``) runs its points on Dask. ``section5_robustness``
(study (d), :mod:`validation.experiments.studies.section5_robustness`) is a module study instead: the design
problem re-solved on the reduced model's fast path (a few seconds), full size by default; it writes
its two tables and figures beside ``--out``.

A study file with a ``[boundary]`` or ``[sensitivity]`` table runs its adaptive search on the same
Dask path (``--resume`` hands the table's rows to the search) and writes its result as JSON beside
the table; ``--check`` validates it and states the search; ``--plot`` draws the boundary from the
table (the search re-run on the stored rows, nothing evaluated).

A study file with a ``[budget]`` table (``error_budget``) also computes the error budget over the
paper's hypotheses from its table (:mod:`validation.experiments.studies.error_budget`): its table
and budget go to ``reports/studies/LABEL.parquet`` / ``.json`` (the label: the name, and the size
if one is given); it exits with 1 if a check fails.

``stability`` is a module study too (:mod:`validation.experiments.stability.study`): both
models' stride maps, their fixed points, Floquet multipliers and push basins, stored at
``reports/studies/stability.parquet`` with its provenance.

A bundled study with a ``[report]`` table is stored (:mod:`validation.experiments.studies.store`): at full
size its table goes to ``reports/studies/NAME.parquet`` with its provenance (commit, spec hash,
code hash), where the report reads it. Without ``--resume`` or ``--overwrite`` such a study runs
only if its stored table is stale (missing, or of another spec: the rows whose point ids are still
the study's are kept); a fresh one is read and its result printed."""

from __future__ import annotations

import json
import sys
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser(
        "study",
        help="run a study file: a case over a grid / sample of parameters, on dask.distributed",
    )
    p.add_argument("study", nargs="?", help="a study file or bundled study name")
    p.add_argument("--size", help="a named size of the study file ([sizes.NAME], e.g. report)")
    p.add_argument("--out", metavar="PATH", help="results table (default results/STUDY.parquet; "
                   "a stored study at full size: reports/studies/STUDY.parquet)")  # fmt: skip
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler's address")
    p.add_argument("--workers", type=int, help="LocalCluster workers, from 1 to 4 per core "
                   "(default: one per core)")  # fmt: skip
    p.add_argument("--resume", action="store_true",
                   help="continue --out (the same study only): skip the points with a result; "
                   "failed points run again")  # fmt: skip
    p.add_argument("--keep-failed", action="store_true",
                   help="with --resume: keep the failed points' rows instead of running them "
                   "again (a walking point that fell is a result either way)")  # fmt: skip
    p.add_argument("--overwrite", action="store_true", help="start again if --out exists")
    p.add_argument("--check", action="store_true", help="validate the study and list its points")
    p.add_argument("--plot", action="store_true",
                   help="draw the fidelity maps of the table (the study runs first if it has none)")
    p.add_argument("--figures", metavar="DIR", help="where --plot writes (default: beside --out)")
    p.add_argument("--bench", action="store_true", help="40-point study on 1 and 2 workers")
    p.add_argument("--json", action="store_true", help="print the outcome as JSON")
    p.set_defaults(func=run)


def _stored(args, study) -> bool:
    """A stored study (its file has ``[report]``) at full size, written to its store."""
    return study.report is not None and args.size is None and not args.out


def _out(args, study) -> Path:
    """``--out``; a stored study at full size: its table in the store
    (:func:`validation.experiments.studies.store.stored_path`); else ``results/<label>.parquet`` (the label
    is a checked name, and the file is resolved inside ``results/``)."""
    from validation.limits import output_file

    if args.out:
        return Path(args.out)
    if _stored(args, study):
        from validation.experiments.studies.store import stored_path

        return stored_path(study)
    if study.budget is not None:
        from validation.experiments.studies.store import STORE_DIR

        return STORE_DIR / f"{study.label}.parquet"
    return output_file("results", f"{study.label}.parquet", "results folder")


def _check_request(args) -> None:
    """The options, checked before the study file is read or anything runs."""
    from validation.limits import check_workers

    check_workers(args.workers)
    if args.keep_failed and not args.resume:
        raise ValueError("--keep-failed keeps the failed rows of a resumed table: give --resume")
    if args.scheduler is not None and args.workers is not None:
        raise ValueError("--workers sizes a local cluster; an existing --scheduler has its own")


def run(args) -> int:
    from validation.experiments.studies.spec import bundled_studies, load_study

    say = lambda m: print(m, file=sys.stderr)  # noqa: E731
    if args.bench:
        from validation.experiments.studies.runner import bench

        study = load_study(args.study or "impact_fidelity", args.size or "bench")
        say(f"benchmark: {study.label}, {len(study.points)} points")
        res = bench(study, progress=say)
        if "speedup" in res:
            say(f"speedup 2 workers vs 1: {res['speedup']:.2f}x (target >= 1.7x)")
        if args.json:
            print(json.dumps(res, indent=2))
        return 0
    if not args.study:
        raise ValueError(
            "give a STUDY; bundled studies: " + ", ".join([*bundled_studies(), *MODULE_STUDIES])
        )
    _check_request(args)
    if args.study in MODULE_STUDIES:
        return MODULE_STUDIES[args.study](args)
    study = load_study(args.study, args.size)
    out = _out(args, study)
    if not args.check and not args.plot:
        from validation.limits import check_writable_file

        check_writable_file(out, "--out")
    if study.adaptive is not None:
        return _adaptive(args, study, out)
    if args.check:
        print(f"{study.label}: {len(study.points)} points of case {study.case} "
              f"({study.point}); parameters {study.params}")  # fmt: skip
        for p in study.points:
            print(f"  {p.id} point {p.index} repeat {p.repeat} {p.params} {p.perturbed}")
        return 0
    from validation.experiments.studies.table import read_table

    # --plot without a table runs the study first (into the same table), then draws it
    first = args.plot and read_table(out, study).empty
    if first:
        from validation.limits import check_writable_file

        check_writable_file(out, "--out")
        say(f"{out}: no results table yet: the study runs first, then --plot draws it")
    failed_first = 0
    if not args.plot or first:
        from validation.experiments.studies.runner import run_study

        r = run_study(study, out, scheduler=args.scheduler, n_workers=args.workers,
                      resume=args.resume, keep_failed=args.keep_failed,
                      overwrite=args.overwrite)  # fmt: skip
        say(f"{out}: {r.submitted} point(s) run ({r.failed} failed), {r.skipped} already done, "
            f"{r.wall_s:.1f} s on {r.n_workers} worker(s)")  # fmt: skip
        if r.lost:
            lost = r.table[r.table["status"] == "lost"]
            say(f"{r.lost} point(s) lost: {lost['error'].iloc[0]}; --resume runs them again")
        if study.budget is not None and not first:
            return budget_stage(args, study, out, r.table, failed=r.failed)
        if not first:
            if args.json:
                print(r.table.to_json(orient="records"))
            return 1 if r.failed else 0
        failed_first = r.failed
    from validation.experiments.studies.maps import summarize
    from validation.report.figures.studies import plot_study

    table = read_table(out, study)
    if table.empty:
        raise FileNotFoundError(f"no results table {out}: the study wrote no row to draw")
    figs = plot_study(summarize(table, study.params, study.bounds), study,
                      args.figures or out.with_suffix(""))  # fmt: skip
    if study.point == "mujoco_work_precision":
        from validation.experiments.studies.work_precision import fast_path_curve
        from validation.report.figures.studies import work_precision_figure
        from validation.report.figures.style import save

        bound = study.bounds.get("endpoint_err_mm", (None, None))[1]
        d = Path(args.figures or out.with_suffix(""))
        path = save(work_precision_figure(table, fast_path_curve(), bound=bound),
                    d / f"{study.label}_work_precision.png")  # fmt: skip
        figs.insert(0, ("work-precision diagram, MuJoCo and the fast path", path))
    for caption, path in figs:
        print(f"{path}  {caption}")
    return 1 if failed_first else 0  # a failed point of the run before the plot, as without --plot


def _adaptive(args, study, out: Path) -> int:
    """A ``[boundary]`` / ``[sensitivity]`` study: ``--check`` states the search, a run prints
    its result, ``--plot`` draws a boundary from the stored rows."""
    from validation.experiments.studies.runner import run_study
    from validation.experiments.studies.table import read_table

    spec = study.adaptive
    say = lambda m: print(m, file=sys.stderr)  # noqa: E731
    if args.check:
        if study.boundary is not None:
            b = study.boundary
            axes = [f"{p} in [{r[0]:g}, {r[1]:g}]" for p, r in zip(b.parameters, b.ranges,
                                                                  strict=True)]  # fmt: skip
            tols = [b.xtol] + ([b.second[2]] if b.second else [])
            print(f"{study.label}: boundary of {b.metric} {b.bound} ({b.criterion} criterion"
                  + (f", probability {b.probability:g}" if b.criterion == "probability" else "")
                  + f") along {' x '.join(axes)} at resolution {tols}, {b.repeats} repeats per "
                  f"point (seed {b.seed}), {100 * b.level:g} % intervals; case {study.case} "
                  f"({study.point})")  # fmt: skip
            if b.failure:
                print("  a repeat fails (a fall) if " + ", ".join(
                    f"{m} {x}" for m, x in b.failure.items()) + " is not met")  # fmt: skip
        else:
            s = study.sensitivity
            print(f"{study.label}: {s.method} indices of {s.metric} over "
                  + ", ".join(f"{p} in [{a:g}, {c:g}]" for p, (a, c) in s.parameters.items())
                  + f", N = {s.n}, seed {s.seed}, failures: {s.failure}; case {study.case}")  # fmt: skip
        print("  ranges checked by the case's schema at their ends; nothing run")
        return 0
    # --plot without a table runs the search first (into the same table), then draws it
    first = False
    if args.plot:
        if study.boundary is None:
            raise ValueError(f"--plot draws a [boundary] study; {study.label} is a [sensitivity] "
                             "study: its indices are in the JSON beside the table")  # fmt: skip
        first = read_table(out).empty
        if first:
            say(f"{out}: no results table yet: the study runs first, then --plot draws it")
    if _stored(args, study) and (args.plot or not (args.resume or args.overwrite)):
        from validation.experiments.studies.store import load_or_run, read_stored

        if args.plot and not first:
            res, apath = read_stored(study, out).result, None
        else:
            got = load_or_run(study, out, n_workers=args.workers, scheduler=args.scheduler,
                              progress=say)  # fmt: skip
            say(f"{study.label}: {got.provenance_text}")
            res, apath = got.result, out.with_suffix(".json")
    else:
        replot = args.plot and not first
        r = run_study(study, out, scheduler=args.scheduler, n_workers=args.workers,
                      resume=args.resume or replot, keep_failed=args.keep_failed or replot,
                      overwrite=args.overwrite and not replot, progress=not replot)  # fmt: skip
        res, apath = r.analysis, r.analysis_path
        if res is None:
            say(f"{out}: the search was interrupted after {r.submitted} point(s); --resume "
                "continues")  # fmt: skip
            return 1
        if not replot:
            say(f"{out}: {r.submitted} point(s) run, {r.skipped} reused from the table, "
                f"{r.wall_s:.1f} s on {r.n_workers} worker(s); result {r.analysis_path}")  # fmt: skip
    if args.plot:
        from validation.report.figures.studies import plot_boundary

        for caption, path in plot_boundary(res, study, args.figures or out.with_suffix("")):
            print(f"{path}  {caption}")
        return 0
    if study.boundary is not None:
        print(f"{study.label}: {res.message}")
        for c in getattr(res, "crossings", ()):
            print(f"  crossing {c.x:.6g}, {100 * res.level:g} % interval [{c.low:.6g}, "
                  f"{c.high:.6g}] ({c.method}); bracket [{c.bracket[0]:.6g}, "
                  f"{c.bracket[1]:.6g}]")  # fmt: skip
        if hasattr(res, "contour"):
            print(f"  {len(res.contour)} contour point(s) at cell size {res.cell}")
        print(f"  extremes {res.extremes}; {res.evaluations} evaluations ({res.reused} reused), "
              f"{res.grid_ratio:.2f}x fewer than a uniform grid at the same resolution")  # fmt: skip
    else:
        print(f"{study.label}: {res.method} indices of {spec.metric} ({res.failure})")
        print(res.indices.to_string(index=False))
    if args.json and apath is not None and apath.exists():
        print(apath.read_text())
    return 0


def budget_stage(args, study, out: Path, table, *, failed: int) -> int:
    """A study with a ``[budget]`` table: the error budget over the paper's hypotheses from its
    table (:func:`validation.experiments.studies.error_budget.analyse`), written as JSON beside
    it and printed; exit status 1 if a check fails (a residual over its bound, a switch that does
    not do what it says, a corner without a walk) or a point failed."""
    from validation.experiments.studies.error_budget import analyse

    b = analyse(table, study.budget)
    path = out.with_suffix(".json")
    path.write_text(json.dumps(b.to_json(), indent=1, default=float))
    print(f"{study.label}: error budget over the hypotheses ({path})")
    if b.shapley.empty:
        print("  no metric has a walk at every corner: no budget (see the failed checks)")
    for m, g in [] if b.shapley.empty else b.shapley.groupby("metric", sort=False):
        r = b.residual.set_index("metric").loc[m]
        parts = ", ".join(f"{x.hypothesis} {x.phi:.3g} [{x.lo:.3g}, {x.hi:.3g}]"
                          for x in g.itertuples())  # fmt: skip
        print(f"  {m}: all false {r.e_none:.3g} = {parts} + residual {r.e_all:.3g} "
              f"[{r.lo:.3g}, {r.hi:.3g}] (bound {r.bound:g})")  # fmt: skip
    print(b.switches.to_string(index=False))
    for c in b.all_checks:
        if not c.passed:
            print(f"  FAILED {c.name}: {c.value:.4g} (bound {c.kind} {c.bound:g})")
    if args.json:
        print(json.dumps(b.to_json(), default=float))
    return 0 if b.passed and not failed else 1


def _section5_robustness(args) -> int:
    """Study (d) at ``--size`` (``full`` by default, or ``report``): two parquet tables and the
    figures, next to ``--out`` (default ``results/section5_robustness[-SIZE].parquet``)."""
    from validation.experiments.studies.section5_robustness import SIZES, run_sizes
    from validation.report.figures.studies import reproduction_figure, robustness_figure
    from validation.report.figures.style import save

    size = args.size or "full"
    if size not in SIZES:
        raise ValueError(f"section5_robustness has sizes {', '.join(SIZES)}; got {size!r}")
    label = "section5_robustness" + ("" if size == "full" else f"-{size}")
    out = Path(args.out) if args.out else Path("results") / f"{label}.parquet"
    if args.check:
        cfg = SIZES[size]
        var = {k: v for k, v in cfg.items() if k != "pitches_deg"}
        pitches = cfg["pitches_deg"]
        print(f"{label}: the optimum re-found with one input perturbed at a time: "
              + ", ".join(f"{k} at {list(map(float, v))}" for k, v in var.items())
              + f" ({sum(len(v) for v in var.values())} optima); the reproduction family at "
              f"{len(pitches)} pitches from {min(pitches):g} to {max(pitches):g} deg; tables "
              f"{out} and its _reproduction twin; nothing run")  # fmt: skip
        return 0
    if out.exists() and not args.overwrite:
        raise FileExistsError(f"{out} exists: give --overwrite to run the study again")
    from validation.experiments.cases import check_output_dir
    from validation.limits import check_writable_file

    check_writable_file(out, "--out")
    check_output_dir(args.figures or out.with_suffix(""), "--figures")
    rob, fam = run_sizes(size)
    out.parent.mkdir(parents=True, exist_ok=True)
    fam_path = out.with_name(out.stem + "_reproduction.parquet")
    rob.to_parquet(out, index=False)
    fam.to_parquet(fam_path, index=False)
    d = Path(args.figures or out.with_suffix(""))
    figs = [save(robustness_figure(rob), d / "section5_robustness.png"),
            save(reproduction_figure(fam), d / "section5_reproduction_family.png")]  # fmt: skip
    conv = fam[fam["status"] == "converged"]
    print(f"{out}: {len(rob)} optima ({int((rob['status'] != 'ok').sum())} without one)")
    print(f"{fam_path}: {len(conv)} of {len(fam)} pitches converged"
          + (f" ({conv['pitch_deg'].min():g} to {conv['pitch_deg'].max():g} deg)" if len(conv)
             else "")
          + f", {int((fam['status'] == 'no_solution').sum())} without a solution (no sign change"
          f" of the residual), {int((fam['status'] == 'solver_failed').sum())} solver failures")  # fmt: skip
    for p in figs:
        print(p)
    if args.json:
        print(json.dumps({"robustness": rob.to_dict("records"),
                          "family": fam.to_dict("records")}, default=str))  # fmt: skip
    return 0


def _stability(args) -> int:
    """Both models' stride maps (:mod:`validation.experiments.stability.study`): fixed points,
    Floquet multipliers and push basins, stored at ``reports/studies/stability.parquet`` (or
    ``--out``) with their provenance; a fresh stored table is read and printed, not run again
    (``--overwrite`` runs it again)."""
    from datetime import UTC, datetime

    from validation.experiments.stability.study import (
        STORED_PATH,
        StabilitySettings,
        read_stored,
        run_stability,
        write_stored,
    )
    from validation.limits import check_writable_file

    if args.size is not None:
        raise ValueError(f"stability has one size (its StabilitySettings); got --size {args.size}")
    out = Path(args.out) if args.out else STORED_PATH
    got = read_stored(out)
    if args.check:
        print(f"stability: {StabilitySettings()}; stored table {out}: "
              + ("fresh" if got.table is not None else got.missing) + "; nothing run")  # fmt: skip
        return 0
    check_writable_file(out, "--out")
    say = lambda m: print(m, file=sys.stderr)  # noqa: E731
    if got.table is None or args.overwrite:
        started = datetime.now(UTC).isoformat(timespec="seconds")
        write_stored(run_stability(StabilitySettings(), progress=say), out, started=started)
        got = read_stored(out)
    else:
        say(f"{out}: stored at commit {got.meta.get('git_commit')}, read (--overwrite runs it)")
    import numpy as np

    t = got.table
    for m in ("mujoco", "reduced"):
        mu = got.rows(m, "multiplier")
        mod = np.hypot(mu["value"], mu["im"]).to_numpy()
        fp = got.rows(m, "fixed_point").set_index("name")["value"]
        b = got.rows(m, "basin")
        print(f"{m}: ||P(x*) - x*|| {fp['residual']:.3g}, max |multiplier| {mod.max():.3f}, "
              "pushes survived (m/s) " + ", ".join(f"{r.name} {r.lo:.2f}"
                                                   for r in b.itertuples()))  # fmt: skip
    if args.json:
        print(t.to_json(orient="records"))
    return 0


#: studies that are a module, not a study file: name -> runner(args)
MODULE_STUDIES = {"section5_robustness": _section5_robustness, "stability": _stability}
