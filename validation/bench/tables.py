"""The benchmark's targets, its tables and its printed report, from a :func:`run_bench`
summary (:func:`validation.bench.run_bench`)."""

from __future__ import annotations

import pandas as pd

__all__ = ["TARGETS", "targets", "methods_table", "targets_table", "format_bench"]

#: The issue's targets (as ratios / values measured in one run).
TARGETS = {
    "speedup_vs_mujoco_min": 10.0,
    "fast_endpoint_error_max_m": 1e-6,
    "design_loop_wall_max_s": 1.0,
    "newton_rollouts_max": 40,
    "newton_d_max_m": 1e-9,
}


def targets(s: dict) -> list[dict]:
    """The issue's targets against what the run measured (``met`` per target)."""
    T, M = TARGETS, s["methods"]
    rows = []
    fast_err = M["fast"]["error_vs_exact_no_spin"]["max_m"]
    grid = f"{s['grid']['shape'][0]} x {s['grid']['shape'][1]} grid"
    for key, m in M.items():
        if not key.startswith("mujoco_"):
            continue
        tag = "like-for-like" if m["like_for_like"] else "condim 3, free spin"
        rows.append(
            {
                "target": f"fast path >= {T['speedup_vs_mujoco_min']:g}x faster than "
                f"{m['profile']} {m['integrator']} ({tag}), {grid}",
                "value": m["ratio_to_fast"],
                "bound": f">= {T['speedup_vs_mujoco_min']:g}",
                "unit": "x",
                "met": bool(m["ratio_to_fast"] >= T["speedup_vs_mujoco_min"]),
                "kind": "timing",
            }
        )
    rows.append(
        {
            "target": "fast path endpoint error vs exact rolling (max)",
            "value": fast_err,
            "bound": f"<= {T['fast_endpoint_error_max_m']:g}",
            "unit": "m",
            "met": bool(fast_err <= T["fast_endpoint_error_max_m"]),
            "kind": "accuracy",
        }
    )
    d = s["design_loop"]
    rows.append(
        {
            "target": f"{d['grid'][0]} x {d['grid'][1]} sweep + Newton wall time",
            "value": d["total_s"],
            "bound": f"<= {T['design_loop_wall_max_s']:g}",
            "unit": "s",
            "met": bool(d["total_s"] <= T["design_loop_wall_max_s"]),
            "kind": "timing",
        }
    )
    rows.append(
        {
            "target": "rollouts after the sweep to d <= 1e-9 m",
            "value": d["newton_rollouts"],
            "bound": f"<= {T['newton_rollouts_max']}",
            "unit": "rollouts",
            "met": bool(d["converged"] and d["newton_rollouts"] <= T["newton_rollouts_max"]),
            "kind": "count",
        }
    )
    rows.append(
        {
            "target": "d at the Newton optimum",
            "value": d["d_m"],
            "bound": f"<= {T['newton_d_max_m']:g}",
            "unit": "m",
            "met": bool(d["d_m"] <= T["newton_d_max_m"]),
            "kind": "accuracy",
        }
    )
    return rows


def methods_table(s: dict) -> pd.DataFrame:
    """One row per method: wall time, ratio to the fast path, endpoint errors (m)."""
    rows = []
    for key, m in s["methods"].items():
        e = m["error_vs_exact_no_spin"]
        row = {
            "method": key,
            "description": m["label"],
            "rollouts": s["grid"]["points"],
            "wall_s": m["wall_s"],
            "ratio_to_fast": m["ratio_to_fast"],
            "err_no_spin_max_m": e["max_m"],
            "err_no_spin_median_m": e["median_m"],
            "err_points": e["n"],
        }
        ef = m.get("error_vs_exact_free")
        row["err_free_spin_max_m"] = ef["max_m"] if ef else float("nan")
        row["err_free_spin_median_m"] = ef["median_m"] if ef else float("nan")
        row["prepare_s"] = m.get("prepare_s", 0.0) + m.get("compile_s", 0.0)
        row["contact_lost"] = m.get("contact_lost", 0)
        rows.append(row)
    return pd.DataFrame(rows)


def targets_table(s: dict) -> pd.DataFrame:
    """The targets of :func:`targets` as a table."""
    return pd.DataFrame(s["targets"])


def _format_head(s: dict) -> list[str]:
    """Grid, machine and the exact references."""
    g, mc = s["grid"], s["machine"]
    out = [
        f"testbed bench{' --quick' if s['quick'] else ''}: Section V sweep, "
        f"{g['shape'][0]} x {g['shape'][1]} = {g['points']} rollouts of "
        f"{s['setup']['t_step_s']:g} s (stride {tuple(g['stride'])} of the {g['full'][0]} x "
        f"{g['full'][1]} grid), one process",
        f"machine: {mc['cpus']} CPUs, {mc['processor']}, Python {mc['python']}, numpy "
        f"{mc['numpy']}, MuJoCo {mc['mujoco']} ({mc['mujoco_threads']} rollout thread(s)); "
        f"load average {mc['load_average_1_5_15min']} at start, {s['load_average_at_end']} at end",
    ]
    for spin, e in s["exact"].items():
        out.append(
            f"exact rolling ({spin}): simulate_rolling rtol {e['rtol']:g} atol "
            f"{e['atol']:g}, {e['wall_s']:.1f} s; stop reasons {e['stop_reasons']}"
        )
    c = s["exact_self_check"]
    out.append(
        f"  (its own convergence: against rtol {c['rtol']:g} atol {c['atol']:g} the "
        f"endpoints differ by {c['max_m']:.1e} m on {c['n']} points)"
    )
    return out


def _format_free_spin(m: dict, weight_N: float) -> str:
    """A MuJoCo method's second line: against free-spin rolling, contact losses."""
    f = m["error_vs_exact_free"]
    near = ""
    if m["contact_lost_where_exact_valid"]:
        near = (
            f", whose exact min normal force is <= "
            f"{m['exact_min_normal_force_where_lost_N']:.3g} N of a weight "
            f"{weight_N:.0f} N"
        )
    return (
        f"{'':>6}vs exact free-spin rolling: max {f['max_m']:.1e} med "
        f"{f['median_m']:.1e} (n {f['n']}); compile + initial states "
        f"{m['compile_s'] + m['prepare_s']:.2f} s; contact lost "
        f"{m['contact_lost']} (where exact no-spin rolling reaches t_step: "
        f"{m['contact_lost_where_exact_valid']}{near}); MuJoCo contact pos "
        f"vs geometric "
        f"endpoint {m['contact_vs_geometric_endpoint_max_m']:.1e} m"
    )


def _format_methods(s: dict) -> list[str]:
    """The table of methods: wall time, ratio to the fast path, endpoint errors."""
    hdr = (
        f"{'method':<64} {'wall s':>8} {'x fast':>7}  {'endpoint error vs exact [m]':<34} {'n':>4}"
    )
    out = [hdr, "-" * len(hdr)]
    for m in s["methods"].values():
        e = m["error_vs_exact_no_spin"]
        err = f"no-spin max {e['max_m']:.1e} med {e['median_m']:.1e}"
        tag = ""
        if "like_for_like" in m:
            tag = "  like-for-like" if m["like_for_like"] else "  (free spin: not the V case)"
        out.append(
            f"{m['label']:<64} {m['wall_s']:8.3f} {m['ratio_to_fast']:7.1f}  {err:<34}"
            f" {e['n']:>4}{tag}"
        )
        if "error_vs_exact_free" in m:
            out.append(_format_free_spin(m, s["setup"]["weight_N"]))
    return out


def _format_tail(s: dict) -> list[str]:
    """The fast path's repeats, the design loop and the targets."""
    f, g, d = s["methods"]["fast"], s["grid"], s["design_loop"]
    out = [
        f"fast path: repeats {[round(w, 3) for w in f['wall_s_all']]} s, deterministic "
        f"{f['deterministic']}; flags {f['valid']} valid / {g['points']} "
        f"({f['validity_mismatches']} disagree with exact rolling's stop reasons)",
        f"design loop ({d['grid'][0]} x {d['grid'][1]}): sweep {d['sweep_s']:.3f} s "
        f"({d['sweep_rollouts']} rollouts, {d['sweep_valid']} valid) + Newton "
        f"{d['newton_s']:.3f} s ({d['newton_rollouts']} rollouts in {d['newton_batches']} "
        f"batched calls, {d['newton_iterations']} iterations, d = {d['d_m']:.2e} m) = "
        f"{d['total_s']:.3f} s (repeats {[round(t, 3) for t in d['total_s_all']]}); "
        f"setup (loading the robot) {s['setup']['setup_s']:.2f} s, not included",
        "",
        "targets:",
    ]
    for t in s["targets"]:
        v = t["value"]
        vs = f"{v:.3g}" if isinstance(v, float) else str(v)
        out.append(
            f"  [{'met' if t['met'] else 'MISSED'}] {t['target']}: {vs} {t['unit']} ({t['bound']})"
        )
    out.append(f"benchmark wall time {s['wall_s']:.1f} s")
    return out


def format_bench(s: dict) -> str:
    """The benchmark's printed report."""
    return "\n".join([*_format_head(s), "", *_format_methods(s), "", *_format_tail(s)])
