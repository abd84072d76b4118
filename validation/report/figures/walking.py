"""Figures of the walking study, drawn from its tables and recorded data (no computation here):
contact trails, per-step errors, the fidelity study, walking directions, and a rendered strip of
the gait. Built on :mod:`validation.report.figures.style` (``matplotlib.figure.Figure``, no pyplot)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.colors import TwoSlopeNorm

from mujoco_models.render import CameraRenderer
from validation.experiments.walking.compare import ReplayComparison

from .style import new_figure, save

__all__ = [
    "fig_trails",
    "fig_step_errors",
    "fig_fidelity",
    "fig_headings",
    "fig_skill",
    "fig_closed_loop",
    "fig_fidelity_grid",
    "render_strip",
]

#: Resolution of the walking figures (as before the figures moved here).
DPI = 120


def fig_trails(
    trajectory: pd.DataFrame,
    plain: list[ReplayComparison],
    compensated: list[ReplayComparison],
    free: list[ReplayComparison],
    geo: pd.DataFrame,
    path: Path,
    *,
    leg_share: float,
) -> Path:
    """Contact trails of MuJoCo (``trajectory``: the run's CoM) and of the reduced model
    (one-step ``plain`` and ``compensated``, ``free``-running), with the axis crossings and
    midpoints of ``geo`` (:func:`validation.experiments.walking.compare.geometry_table`); below, one step's
    trail against time."""
    pn, pc, pf = plain, compensated, free
    fig, axes = new_figure(2, 1, figsize=(11, 8.0), gridspec_kw={"height_ratios": [1.0, 1.0]})
    ax = axes[0]
    traj = trajectory
    ax.plot(traj["com_x_m"], traj["com_y_m"], color="0.6", lw=1, label="MuJoCo centre of mass")
    for k, p in enumerate(pn):
        col = "tab:blue" if p.stance == "right" else "tab:red"
        m = p.trail_mj
        ax.plot(
            m[:, 1],
            m[:, 2],
            color=col,
            lw=2.2,
            alpha=0.6,
            label="MuJoCo contact trail" if k == 0 else None,
        )
    # the reduced model's trails: one line style per prediction mode, one legend entry each
    for preds, label, style in (
        (pn, "reduced, one-step, not compensated", dict(color="k", lw=0.9, ls="--")),
        (pc, "reduced, one-step, compensated", dict(color="tab:green", lw=0.9, ls=":")),
        (pf, "reduced, free-running", dict(color="tab:purple", lw=0.8, alpha=0.8)),
    ):
        for k, p in enumerate(preds):
            ax.plot(p.trail_pred[:, 1], p.trail_pred[:, 2], label=label if k == 0 else None,
                    **style)  # fmt: skip
    ax.plot(geo["p_x_m"], geo["p_y_m"], "x", color="tab:orange", ms=5, label="p_k (axis crossings)")
    ax.plot(
        geo["pbar_x_m"], geo["pbar_y_m"], "o", color="tab:orange", ms=3, label="pbar_k (Eq. 31)"
    )
    x0 = pn[0].trail_mj[0, 1] - 0.1
    x1 = pn[min(7, len(pn) - 1)].trail_mj[-1, 1] + 0.1
    ax.set_xlim(x0, x1)
    ax.set_ylim(-0.2, 0.2)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.2))
    ax.set_title(
        f"Walking biped, legs {100 * leg_share:g} % of the mass: contact trails, "
        f"MuJoCo against the reduced model (first 8 compared steps; y stretched)",
        fontsize=9,
    )
    ax = axes[1]
    p = pn[len(pn) // 2]
    for q, lab, st in ((p, "not compensated", "--"), (pc[len(pc) // 2], "compensated", ":")):
        t0 = q.t_strike
        ax.plot(
            1e3 * (q.trail_mj[:, 0] - t0),
            1e3 * (q.trail_mj[:, 1] - q.trail_mj[0, 1]),
            color="tab:blue",
            lw=2,
            alpha=0.5,
            label="MuJoCo x" if st == "--" else None,
        )
        ax.plot(
            1e3 * (q.trail_mj[:, 0] - t0),
            1e3 * (q.trail_mj[:, 2] - q.trail_mj[0, 2]),
            color="tab:red",
            lw=2,
            alpha=0.5,
            label="MuJoCo y" if st == "--" else None,
        )
        ax.plot(
            1e3 * (q.trail_pred[:, 0] - t0),
            1e3 * (q.trail_pred[:, 1] - q.trail_mj[0, 1]),
            color="k",
            ls=st,
            lw=1,
            label=f"reduced x ({lab})",
        )
        ax.plot(
            1e3 * (q.trail_pred[:, 0] - t0),
            1e3 * (q.trail_pred[:, 2] - q.trail_mj[0, 2]),
            color="0.4",
            ls=st,
            lw=1,
            label=f"reduced y ({lab})",
        )
    ax.set_xlabel(f"time since heel strike {p.index} [ms]")
    ax.set_ylabel("contact point - its start [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    ax.set_title(f"one step ({p.stance} foot): heel-to-toe contact trail against time", fontsize=9)
    return save(fig, path, dpi=DPI)


def fig_step_errors(tabs: dict[str, pd.DataFrame], path: Path, *, leg_share: float) -> Path:
    """Per-step errors of the reduced model, one comparison table per variant label
    (:func:`validation.experiments.walking.study.step_error_tables`)."""
    fig, axes = new_figure(2, 2, figsize=(11, 6.5), sharex=True)
    styles = {
        "one-step, not compensated": ("k", "o-"),
        "one-step, compensated": ("tab:green", "s-"),
        "free-running, not compensated": ("tab:purple", "^-"),
        "free-running, compensated": ("tab:pink", "v-"),
    }
    for lab, tab in tabs.items():
        c, m = styles[lab]
        axes[0, 0].plot(tab["step"], tab["trail_rms_mm"], m, color=c, ms=3, lw=1, label=lab)
        axes[0, 1].plot(tab["step"], 100 * tab["w_plus_rel_err"], m, color=c, ms=3, lw=1)
        axes[1, 0].plot(tab["step"], 1e3 * tab["step_time_err_s"], m, color=c, ms=3, lw=1)
    t = tabs["one-step, not compensated"]
    axes[1, 1].plot(
        t["step"],
        t["energy_lost_mj_J"],
        "o-",
        color="tab:red",
        ms=3,
        lw=1,
        label="MuJoCo, all kinetic energy (pre to post)",
    )
    axes[1, 1].plot(
        t["step"],
        t["energy_lost_mj_locked_J"],
        "s-",
        color="tab:orange",
        ms=3,
        lw=1,
        label="MuJoCo, locked-equivalent (momenta on the locked inertia)",
    )
    axes[1, 1].plot(
        t["step"], t["energy_lost_pred_J"], "k^--", ms=3, lw=1, label="Eq. 27 on the locked inertia"
    )
    axes[0, 0].set_ylabel("contact trail RMS error [mm]")
    axes[0, 1].set_ylabel("post-impact rolling axis error [%]")
    axes[1, 0].set_ylabel("step time error, reduced - MuJoCo [ms]")
    axes[1, 1].set_ylabel("energy lost at heel strike [J]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("step")
    axes[0, 0].legend(fontsize=7)
    axes[1, 1].legend(fontsize=7)
    axes[0, 0].set_yscale("log")
    fig.suptitle(
        f"Per-step errors of the reduced model, legs {100 * leg_share:g} % of the mass",
        fontsize=10,
    )
    return save(fig, path, dpi=DPI)


def fig_fidelity(
    ft: pd.DataFrame,
    path: Path,
    *,
    control: pd.DataFrame | None = None,
    control_share: float | None = None,
) -> Path:
    """The fidelity study (:func:`validation.experiments.walking.study.fidelity_table`) over the legs' share,
    with the control run without push-off (its comparison table, at ``control_share``)."""
    fig, axes = new_figure(2, 2, figsize=(11, 6.5), sharex=True)
    for comp, c, m in ((False, "k", "o-"), (True, "tab:green", "s-")):
        t = ft[(ft["mode"] == "one_step") & (ft["compensated"] == comp)]
        lab = "compensated" if comp else "not compensated"
        x = 100 * t["leg_mass_fraction"]
        axes[0, 0].plot(x, t["trail_rms_mm_mean"], m, color=c, label=lab)
        axes[0, 1].plot(x, t["step_time_abs_err_ms_mean"], m, color=c, label=lab)
        axes[1, 0].plot(x, 100 * t["w_plus_rel_err_mean"], m, color=c, label=lab)
        axes[1, 1].plot(
            x, -t["energy_lost_err_J_mean"], m, color=c, label=f"MuJoCo - Eq. 27 ({lab})"
        )
    t = ft[(ft["mode"] == "one_step") & (~ft["compensated"])]
    x = 100 * t["leg_mass_fraction"]
    axes[1, 1].plot(
        x,
        t["energy_lost_mj_J_mean"] - t["energy_lost_mj_locked_J_mean"],
        "d--",
        color="tab:red",
        label="MuJoCo: all - locked-equivalent",
    )
    if control is not None:
        tn = control[control["status"].str.startswith("foot_strike")]
        xf = 100 * control_share
        axes[0, 0].plot(
            [xf],
            [tn["trail_rms_mm"].mean()],
            "*",
            color="tab:blue",
            ms=10,
            label="no push-off (control)",
        )
        axes[0, 1].plot(
            [xf],
            [1e3 * tn["step_time_err_s"].abs().mean()],
            "*",
            color="tab:blue",
            ms=10,
            label="no push-off (control)",
        )
    axes[0, 0].set_ylabel("contact trail RMS error [mm]")
    axes[0, 1].set_ylabel("|step time error| [ms]")
    axes[1, 0].set_ylabel("post-impact rolling axis error [%]")
    axes[1, 1].set_ylabel("energy lost at impact, error [J]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.set_xscale("log")
    for ax in axes[1]:
        ax.set_xlabel("legs' share of the total mass [%]")
    axes[0, 0].legend(fontsize=7)
    axes[1, 1].legend(fontsize=7)
    fig.suptitle(
        "Fidelity study: reduced model (one-step-ahead) against MuJoCo as hypothesis 5 "
        "is violated more and more",
        fontsize=10,
    )
    return save(fig, path, dpi=DPI)


def fig_headings(geo: pd.DataFrame, path: Path) -> Path:
    """Walking directions by Eq. 29 and Eq. 30 against MuJoCo's heading, from ``geo``."""
    fig, ax = new_figure(1, 2, figsize=(11, 3.6))
    ax[0].plot(
        geo["step"],
        geo["heading_mj_deg"],
        "o-",
        color="tab:red",
        ms=3,
        label="MuJoCo (CoM over two steps)",
    )
    ax[0].plot(geo["step"], geo["heading29_deg"], "k^--", ms=3, label="Eq. 29")
    ax[0].plot(geo["step"], geo["heading30_deg"], "s:", color="tab:blue", ms=3, label="Eq. 30")
    ax[0].set_ylabel("walking direction [deg]")
    ax[1].plot(geo["step"], geo["err29_deg"], "k^--", ms=3, label="Eq. 29 - MuJoCo")
    ax[1].plot(geo["step"], geo["err30_deg"], "s:", color="tab:blue", ms=3, label="Eq. 30 - MuJoCo")
    ax[1].set_ylabel("angle error [deg]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
        a.set_xlabel("step k (pair k, k+1)")
    fig.suptitle(
        "Walking direction from consecutive rolling axes (Section IV-A) against the "
        "measured heading",
        fontsize=10,
    )
    return save(fig, path, dpi=DPI)


def render_strip(
    run,
    frames,
    path: Path,
    *,
    first_step: int = 12,
    n_frames: int = 8,
    steps: int = 2,
    width: int = 240,
    height: int = 300,
) -> Path:
    """A strip of ``n_frames`` side-view pictures spread over ``steps`` steps from heel strike
    ``first_step`` of ``run`` (a :class:`mujoco_models.walkers.record.WalkRun`); ``frames`` are ``(t, qpos,
    com)`` recorded during the run."""
    from PIL import Image, ImageDraw

    if len(run.steps) <= first_step + steps:
        raise ValueError(
            f"the run has {len(run.steps)} heel strikes; the strip needs {first_step + steps + 1}"
        )
    t0 = run.steps[first_step].t_strike
    t1 = run.steps[first_step + steps].t_strike
    ft = np.array([f[0] for f in frames])
    if not len(ft) or ft[0] > t0 or ft[-1] < t1:
        raise ValueError("the recorded frames do not cover the strip's steps")
    look_y = float(np.mean([f[2][1] for f in frames if t0 <= f[0] <= t1]))
    imgs = []
    with CameraRenderer(run.sim, width, height) as cam:
        for t in np.linspace(t0, t1, n_frames):
            i = int(np.argmin(np.abs(ft - t)))
            look = np.array([frames[i][2][0], look_y, 0.5])
            img = Image.fromarray(cam.render_qpos(frames[i][1], look))
            ImageDraw.Draw(img).text((6, 6), f"t = {frames[i][0] - t0:.2f} s", fill=(255, 255, 255))
            imgs.append(img)
    strip = Image.new("RGB", (width * len(imgs), height), (255, 255, 255))
    for k, im in enumerate(imgs):
        strip.paste(im, (k * width, 0))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    strip.save(path)
    return path


def fig_skill(skill: pd.DataFrame, path: Path) -> Path:
    """Skill ``1 - e_model / e_baseline`` against the previous same-foot step, per metric and case
    (:func:`validation.experiments.walking.skill.skill_table` rows), one panel per predictor."""
    preds = list(dict.fromkeys(skill["predictor"]))
    fig, axes = new_figure(1, len(preds), figsize=(4.2 * len(preds), 4.2), sharey=True)
    axes = np.atleast_1d(axes)
    cases = list(dict.fromkeys(skill["case"]))
    metrics = list(dict.fromkeys(skill["metric"]))
    wdt = 0.8 / max(len(cases), 1)
    for ax, pr in zip(axes, preds, strict=True):
        for j, c in enumerate(cases):
            t = skill[(skill["predictor"] == pr) & (skill["case"] == c)].set_index("metric")
            vals = [
                float(np.clip(t.loc[m, "skill_same_foot"], -3, 1)) if m in t.index else np.nan
                for m in metrics
            ]
            ax.bar(np.arange(len(metrics)) + j * wdt, vals, wdt, label=c)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xticks(np.arange(len(metrics)) + 0.4 - wdt / 2)
        ax.set_xticklabels(metrics, rotation=45, ha="right", fontsize=7)
        ax.set_title(pr, fontsize=8)
        ax.grid(alpha=0.3, axis="y")
    axes[0].set_ylabel("skill vs previous same-foot step (clipped at -3)")
    axes[0].legend(fontsize=7)
    fig.suptitle("Above 0: the model beats persistence; below 0: persistence wins", fontsize=10)
    return save(fig, path, dpi=DPI)


def fig_closed_loop(divs: dict[str, pd.DataFrame], bands: dict, path: Path) -> Path:
    """The closed-loop walker's per-step errors against MuJoCo (one line per case, from
    :func:`validation.experiments.walking.closed_loop.divergence_table`), one panel per banded metric with its
    band (``bands``: metric -> (band, unit, reason))."""
    names = list(bands)
    fig, axes = new_figure(2, (len(names) + 1) // 2, figsize=(12, 6.0), sharex=True)
    for ax, m in zip(np.ravel(axes), names, strict=False):
        band, unit, _ = bands[m]
        for case, d in divs.items():
            ax.plot(d["steps_from_start"], d[m], marker="o", ms=3, lw=1.2, label=case)
            bad = ~d["status"].str.startswith("foot_strike")
            if bad.any():
                ax.axvline(d.loc[bad, "steps_from_start"].iloc[0], color="k", ls=":", lw=0.8)
        ax.axhline(band, color="tab:red", ls="--", lw=1.0, label="band")
        ax.set_title(f"{m} ({unit})", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in np.ravel(axes)[len(names) - (len(names) + 1) // 2 :]:
        ax.set_xlabel("steps from the start")
    np.ravel(axes)[0].legend(fontsize=7)
    fig.suptitle("Closed-loop reduced walker against MuJoCo, step by step (dotted: run failed)")
    return save(fig, path, dpi=DPI)


def fig_fidelity_grid(skill: pd.DataFrame, path: Path, *, baseline: str = "same_foot") -> Path:
    """Heatmaps of skill against ``baseline`` over the fidelity grid
    (:func:`validation.experiments.walking.fidelity.run_fidelity_grid`): rows predictors, columns metrics;
    in each panel leg share (y) against (sole roll radius, torso CoM height) (x). Clipped at -3."""
    preds = list(dict.fromkeys(skill["predictor"]))
    metrics = list(dict.fromkeys(skill["metric"]))
    fig, axes = new_figure(
        len(preds), len(metrics), figsize=(2.3 * len(metrics), 2.4 * len(preds) + 0.8),
        squeeze=False,
    )  # fmt: skip
    shares = sorted(skill["leg_share"].unique())
    combos = sorted({(r, h) for r, h in zip(skill["sole_roll_radius_m"],
                                            skill["torso_com_height_m"], strict=True)})  # fmt: skip
    im = None
    norm = TwoSlopeNorm(vmin=-3.0, vcenter=0.0, vmax=1.0)  # white = persistence's skill
    for i, pr in enumerate(preds):
        for j, m in enumerate(metrics):
            ax = axes[i, j]
            t = skill[(skill["predictor"] == pr) & (skill["metric"] == m)]
            Z = np.full((len(shares), len(combos)), np.nan)
            for r in t.itertuples():
                Z[shares.index(r.leg_share), combos.index((r.sole_roll_radius_m,
                                                           r.torso_com_height_m))] = getattr(
                    r, f"skill_{baseline}")  # fmt: skip
            im = ax.imshow(np.clip(Z, -3, 1), norm=norm, cmap="RdBu", aspect="auto")
            for (a, b), v in np.ndenumerate(Z):
                if np.isfinite(v):
                    ax.text(b, a, f"{v:.2f}", ha="center", va="center", fontsize=6)
            ax.set_yticks(range(len(shares)))
            ax.set_yticklabels([f"{100 * s:g}%" for s in shares] if j == 0 else [], fontsize=6)
            ax.set_xticks(range(len(combos)))
            ax.set_xticklabels([f"{r:.2f}/{h:g}" for r, h in combos], fontsize=5, rotation=45)
            if i == 0:
                ax.set_title(m, fontsize=7)
            if j == 0:
                ax.set_ylabel(pr, fontsize=7)
    fig.suptitle(
        f"Skill vs {baseline} (blue: model better); x: sole roll radius b^2/c (m) / torso CoM "
        "height (m), y: legs' share",
        fontsize=9,
    )
    if im is not None:
        fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.6)
    return save(fig, path, dpi=DPI, tight=False)
