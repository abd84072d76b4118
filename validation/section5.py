"""The Section V design study as a runnable job: sweep, optimisers, reference check, reproduction
study, Fig. 4-style figures and a machine-readable summary."""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from reduced_model import design  # noqa: E402


def run_design_study(
    setup: design.Section5Setup | None = None,
    *,
    reproduce: bool = True,
    out_dir: str | Path | None = None,
    progress=None,
) -> dict:
    """Run the whole study; write figures and tables to ``out_dir`` if given; return a summary."""
    say = progress or (lambda msg: None)
    setup = setup or design.default_setup()
    ev = design.Evaluator(setup)
    t_all = time.perf_counter()
    say(
        f"sweep {setup.grid[0]} x {setup.grid[1]} (fast path, {setup.method}, {setup.n_steps} steps)"
    )
    sw = design.sweep(setup, ev)
    best = sw.best()
    x0 = np.array([best["width_m"], best["speed_rad_s"]])
    newton = design.newton_solve(setup, x0, evaluator=ev)
    t_sweep_opt = time.perf_counter() - t_all
    say(f"Newton: d = {newton.d:.3g} m after {newton.n_rollouts} rollouts")
    sd = design.steepest_descent(setup, x0, evaluator=ev)
    say(f"steepest descent: d = {sd.d:.3g} m after {sd.n_iterations} iterations")
    ref = design.verify_with_reference(setup, newton.x)
    lo = np.array([setup.width_range[0], setup.speed_range[0]])
    hi = np.array([setup.width_range[1], setup.speed_range[1]])
    interior = bool(np.all(newton.x > lo) and np.all(newton.x < hi))
    trail_opt = design._trail(setup, ev, newton.x, n_steps=100)
    summary = {
        "setup": {
            "body_source": setup.body_source,
            "mass_kg": setup.body.mass,
            "com_m": setup.body.com.tolist(),
            "J_com_kg_m2": setup.body.J_com.tolist(),
            "gamma_deg": list(setup.gamma_deg),
            "beta_deg": setup.beta_deg,
            "foot_length_m": setup.foot_length,
            "foot_height_m": setup.foot_height,
            "t_step_s": setup.t_step,
            "target_m": list(setup.target),
            "width_range_m": list(setup.width_range),
            "speed_range_rad_s": list(setup.speed_range),
            "grid": list(setup.grid),
            "integrator": f"{setup.method}, {setup.n_steps} fixed steps",
        },
        "sweep": {
            "n_rollouts": len(sw.table),
            "valid_fraction": float(sw.table["valid"].mean()),
            "best_width_m": float(best["width_m"]),
            "best_speed_rad_s": float(best["speed_rad_s"]),
            "best_d_m": float(best["d_m"]),
            "wall_s": sw.wall_s,
        },
        "newton": newton.as_dict(),
        "steepest_descent": sd.as_dict(),
        "rollouts_after_sweep_newton": newton.n_rollouts,
        "sweep_plus_newton_wall_s": t_sweep_opt,
        "optimum": {
            "width_m": float(newton.x[0]),
            "speed_rad_s": float(newton.x[1]),
            "d_fast_m": newton.d,
            "d_reference_m": ref["d_m"],
            "reference_stop_reason": ref["stop_reason"],
            "reference_energy_drift_rel": ref["energy_drift_rel"],
            "interior": interior,
            "trail_min_y_m": float(trail_opt[:, 1].min()),
            "trail_max_y_m": float(trail_opt[:, 1].max()),
        },
        "paper_optimum": {
            "width_m": design.PAPER_OPTIMUM[0],
            "speed_rad_s": design.PAPER_OPTIMUM[1],
        },
    }
    repro = None
    if reproduce:
        say("reproduction study: searching gamma and beta for the paper's optimum")
        repro = design.reproduce_paper_optimum(
            setup, evaluator=design.Evaluator(setup), pitch_values_deg=np.arange(-30.0, -4.9, 5.0)
        )
        summary["reproduction"] = json.loads(repro.to_json(orient="records"))
        solved = repro[repro["solved"] & repro.get("lands_on_paper_optimum", False)]
        if len(solved):
            # the solution closest to this setup's own gamma and beta
            dist = np.hypot(
                solved["roll_deg"] - setup.gamma_deg[0], solved["pitch_deg"] - setup.gamma_deg[1]
            ) + np.abs(solved["beta_deg"] - setup.beta_deg)
            pick = solved.loc[dist.idxmin()]
            summary["reproduction_pick"] = {
                k: (v.item() if hasattr(v, "item") else v) for k, v in pick.to_dict().items()
            }
    summary["wall_s"] = time.perf_counter() - t_all
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        sw.table.to_csv(out / "section5_sweep.csv", index=False)
        fig_trails(setup, ev, sw, newton, out / "section5_fig4_trails.png")
        fig_map(setup, sw, newton, sd, out / "section5_objective.png")
        if repro is not None and "reproduction_pick" in summary:
            p = summary["reproduction_pick"]
            s2 = replace(setup, gamma_deg=(p["roll_deg"], p["pitch_deg"]), beta_deg=p["beta_deg"])
            ev2 = design.Evaluator(s2)
            sw2, nt2 = design.solve_optimum(s2, ev2)
            fig_trails(
                s2,
                ev2,
                sw2,
                nt2,
                out / "section5_reproduction_trails.png",
                title="gamma, beta found so that the optimum is the paper's",
            )
        (out / "section5_summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return summary


def fig_trails(setup, ev, sw, opt, path, title=None):
    """Fig. 4: contact trails for the whole sweep (dark) and the optimum (light)."""
    nw, ns = setup.grid
    W, S = sw.table["width_m"].to_numpy(), sw.table["speed_rad_s"].to_numpy()
    dense = ev.rollouts(W, S, n_steps=50, setup=setup)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for j in range(dense.trail.shape[1]):
        ok = dense.valid[j]  # neither left the usable surface nor lifted off
        ax.plot(
            dense.trail[:, j, 0],
            dense.trail[:, j, 1],
            color="0.15" if ok else "tab:red",
            lw=0.35,
            alpha=0.6 if ok else 0.4,
        )
    tr = design._trail(setup, ev, opt.x, n_steps=100)
    ax.plot(
        tr[:, 0],
        tr[:, 1],
        color="#7fd3ff",
        lw=3,
        label=f"optimum 2r_y = {opt.x[0]:.4f} m, |w| = {opt.x[1]:.4f} rad/s, d = {opt.d:.1e} m",
    )
    ax.plot(*setup.target, "*", color="tab:green", ms=14, label="r_0,des")
    ax.plot(0, 0, "ko", ms=4)
    ax.set_xlabel("x on the floor [m] (forward)")
    ax.set_ylabel("y on the floor [m] (+ = towards the other foot)")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title(
        title
        or f"Section V sweep: 2r_y in {list(setup.width_range)} m, |w_init| in "
        f"{list(setup.speed_range)} rad/s ({nw} x {ns} trails)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def fig_map(setup, sw, newton, sd, path):
    nw, ns = setup.grid
    d = sw.table["d_m"].to_numpy().reshape(nw, ns)
    valid = sw.table["valid"].to_numpy().reshape(nw, ns)
    W = sw.table["width_m"].to_numpy().reshape(nw, ns)
    S = sw.table["speed_rad_s"].to_numpy().reshape(nw, ns)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    cs = ax.contourf(W, S, np.log10(np.where(valid, d, np.nan)), levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="log10 d [m]")
    ax.plot(
        *sd.path.T, ".-", color="w", ms=3, lw=0.8, label=f"steepest descent ({sd.n_iterations} it.)"
    )
    ax.plot(
        *newton.path.T, "o-", color="tab:red", ms=4, label=f"Newton ({newton.n_iterations} it.)"
    )
    ax.plot(*design.PAPER_OPTIMUM, "x", color="tab:orange", ms=10, mew=2, label="paper's optimum")
    ax.set_xlabel("foot width 2r_y [m]")
    ax.set_ylabel("|w_init| [rad/s]")
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("distance d of the final contact point to r_0,des", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
