"""The walking study for the report (issue 6): the MuJoCo gait, the reduced model's per-step
predictions, the gait geometry of Section IV-A, the fidelity study over the legs' mass share,
figures, a rendered strip and (for ``testbed walk --video``) an MP4.

Everything is computed by :func:`run_study`; :func:`walking_section` turns it into a
:class:`validation.report.section.Section` with tables, figures and checks.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .report.section import Check, Section  # noqa: E402
from .walking import (  # noqa: E402
    StepPrediction,
    Variant,
    comparison_table,
    geometry_table,
    predict_variants,
)
from .walking_controller import GaitParams, WalkerDesign, WalkRun, walk  # noqa: E402

__all__ = [
    "WalkingStudy",
    "run_study",
    "walking_section",
    "render_strip",
    "write_video",
    "gait_summary",
    "FRACTIONS",
]

#: Legs' share of the total mass in the fidelity study (hypothesis 5 violated more and more).
FRACTIONS = (0.01, 0.03, 0.1, 0.2, 0.3)
MAIN_FRACTION = 0.3  # the parametric biped's default share: the walking case of the report

ONE_STEP = Variant("one_step", False, "ankle_torque")
ONE_STEP_COMP = Variant("one_step", True, "ankle_torque")
FREE = Variant("free", False, "ankle_torque")
FREE_COMP = Variant("free", True, "ankle_torque")
PUSH_OFF_VARIANTS = (Variant("one_step", False, "reaction"), Variant("one_step", False, "none"))


@dataclass
class WalkingStudy:
    design: WalkerDesign
    params: GaitParams
    warmup: int
    runs: dict[float, WalkRun]
    predictions: dict[tuple[float, Variant], list[StepPrediction]]
    no_push_off: WalkRun | None = None
    no_push_off_predictions: list[StepPrediction] = field(default_factory=list)
    wall: dict[str, float] = field(default_factory=dict)
    frames: list[tuple[float, np.ndarray, np.ndarray]] = field(default_factory=list)

    @property
    def main(self) -> WalkRun:
        return self.runs[MAIN_FRACTION]

    _tables: dict = field(default_factory=dict, repr=False)

    def table(self, fraction: float, variant: Variant) -> pd.DataFrame:
        key = (fraction, variant)
        if key not in self._tables:
            self._tables[key] = comparison_table(self.predictions[key])
        return self._tables[key]


def run_study(
    *,
    steps: int = 20,
    warmup: int = 10,
    fractions=FRACTIONS,
    fidelity_steps: int = 10,
    design: WalkerDesign | None = None,
    params: GaitParams | None = None,
    control_experiment: bool = True,
    progress: Callable[[str], None] | None = None,
) -> WalkingStudy:
    """Walk the biped at every leg mass share (``warmup + steps`` heel strikes for the main share,
    ``warmup + fidelity_steps`` for the others) and predict the steps after the warm-up with the
    reduced model in every variant. ``control_experiment``: also walk the 1 % biped without
    push-off, to show what limits the reduced model when the legs weigh nothing."""
    say = progress or (lambda msg: None)
    design = design or WalkerDesign()
    params = params or GaitParams()
    if MAIN_FRACTION not in fractions:
        fractions = tuple(sorted(set(fractions) | {MAIN_FRACTION}))
    wall = {}
    t0 = time.perf_counter()
    runs = {}
    frames: list = []

    def grab(sim, data):  # the main run's states every 10 ms, for the rendered strip
        frames.append((float(data.time), data.qpos.copy(), data.subtree_com[1].copy()))

    for f in fractions:
        n = warmup + (steps if f == MAIN_FRACTION else fidelity_steps)
        say(f"MuJoCo: walking {n} steps with legs {100 * f:g} % of the mass")
        main = f == MAIN_FRACTION
        runs[f] = walk(
            design.with_leg_mass_fraction(f),
            params,
            steps=n,
            frame_callback=grab if main else None,
            frame_every_s=0.01 if main else None,
        )
    wall["mujoco_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    fl = list(fractions)
    rl = [runs[f] for f in fl]
    say("reduced model: one-step-ahead and free-running predictions")
    preds = {}
    good = [i for i, r in enumerate(rl) if len(r.completed_steps) > warmup + 1]
    P = predict_variants(
        [rl[i] for i in good], [ONE_STEP, ONE_STEP_COMP, FREE, FREE_COMP], first_step=warmup
    )
    for (j, v), p in P.items():
        preds[(fl[good[j]], v)] = p
    if len(runs[MAIN_FRACTION].completed_steps) > warmup + 1:
        P = predict_variants([runs[MAIN_FRACTION]], list(PUSH_OFF_VARIANTS), first_step=warmup)
        for (_, v), p in P.items():
            preds[(MAIN_FRACTION, v)] = p
    wall["reduced_s"] = time.perf_counter() - t1
    study = WalkingStudy(design, params, warmup, runs, preds, wall=wall, frames=frames)
    if control_experiment:
        t2 = time.perf_counter()
        say("control experiment: 1 % legs, no push-off")
        np_params = params.replace(push_off_angle=0.0, k_push_off=0.0)
        r = walk(
            design.with_leg_mass_fraction(min(fractions)), np_params, steps=warmup + fidelity_steps
        )
        study.no_push_off = r
        if len(r.completed_steps) > warmup + 1:
            study.no_push_off_predictions = predict_variants([r], [ONE_STEP], first_step=warmup)[
                (0, ONE_STEP)
            ]
        wall["control_s"] = time.perf_counter() - t2
    return study


# ----------------------------------------------------------------------------------------------
# tables
# ----------------------------------------------------------------------------------------------


def gait_summary(run: WalkRun, *, warmup: int) -> dict:
    """Step period, length, width, speed, heading and its drift, double support and the energy
    flows per step, over the steps after the warm-up (and the fall status over all)."""
    tab = run.step_table()
    steady = tab[tab["step"] >= warmup]
    psi = run.params.heading_rad
    com0 = run.steps[min(warmup, len(run.steps) - 1)].pre.com
    com1 = run.steps[-1].pre.com
    d = com1 - com0
    heading = math.degrees(math.atan2(d[1], d[0]) - psi)
    lateral = -math.sin(psi) * d[0] + math.cos(psi) * d[1]
    # heading per stride (two steps) and its drift (least-squares slope over the steady strides)
    hs = []
    for k in range(warmup, len(run.steps) - 2):
        dd = run.steps[k + 2].pre.com - run.steps[k].pre.com
        hs.append(math.degrees(math.atan2(dd[1], dd[0]) - psi))
    drift = float(np.polyfit(np.arange(len(hs)), hs, 1)[0]) if len(hs) >= 3 else float("nan")
    out = {
        "leg_mass_fraction": run.design.leg_mass_fraction,
        "stop_reason": run.stop_reason,
        "steps_without_fall": len(run.completed_steps),
        "fell": run.fell,
        "steady_steps": len(steady),
        "period_s": float(steady["period_s"].mean()),
        "period_std_s": float(steady["period_s"].std()),
        "step_length_m": float(steady["step_length_m"].mean()),
        "step_length_std_m": float(steady["step_length_m"].std()),
        "step_width_m": float(steady["step_width_m"].mean()),
        "speed_m_s": float(steady["speed_m_s"].mean()),
        "heading_error_deg": heading,
        "heading_drift_deg_per_stride": drift,
        "lateral_deviation_m": float(lateral),
        "distance_m": float(np.hypot(d[0], d[1])),
        "double_support_ms": float(steady["double_support_ms"].mean()),
        "push_off_work_J": float(steady["push_off_work_J"].mean()),
        "contact_work_J": float(steady["contact_work_J"].mean()),
        "energy_balance_residual_J": float(steady["energy_balance_residual_J"].abs().max()),
        "wall_s": run.wall_s,
        "simulated_s": run.t_end,
    }
    for c in tab.columns:
        if c.startswith("work_"):
            out[c] = float(steady[c].mean())
    return out


_ERR_COLS = [
    "trail_rms_mm",
    "trail_max_mm",
    "trail_frechet_mm",
    "w_plus_rel_err",
    "vcom_plus_err_m_s",
    "energy_lost_pred_J",
    "energy_lost_mj_J",
    "energy_lost_mj_locked_J",
    "energy_lost_err_J",
    "step_time_err_s",
    "contact_err_mm",
    "relative_ke_share",
]


def fidelity_table(study: WalkingStudy) -> pd.DataFrame:
    rows = []
    for f in sorted(study.runs):
        for v in (ONE_STEP, ONE_STEP_COMP, FREE, FREE_COMP):
            if (f, v) not in study.predictions:
                continue
            tab = study.table(f, v)
            ok = tab["status"].str.startswith("foot_strike")
            row = {
                "leg_mass_fraction": f,
                "mode": v.mode,
                "compensated": v.compensated,
                "steps_compared": len(tab),
                "steps_predicted": int(ok.sum()),
            }
            okt = tab[ok]
            for c in _ERR_COLS:
                row[f"{c}_mean"] = float(okt[c].mean()) if len(okt) else float("nan")
            row["step_time_abs_err_ms_mean"] = float(1e3 * okt["step_time_err_s"].abs().mean())
            rows.append(row)
    return pd.DataFrame(rows)


# ----------------------------------------------------------------------------------------------
# figures
# ----------------------------------------------------------------------------------------------


def fig_trails(study: WalkingStudy, path: Path) -> Path:
    run = study.main
    pn = study.predictions[(MAIN_FRACTION, ONE_STEP)]
    pc = study.predictions[(MAIN_FRACTION, ONE_STEP_COMP)]
    pf = study.predictions.get((MAIN_FRACTION, FREE), [])
    geo = geometry_table(run, pn)
    fig, axes = plt.subplots(2, 1, figsize=(11, 8.0), gridspec_kw={"height_ratios": [1.0, 1.0]})
    ax = axes[0]
    traj = run.trajectory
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
        ax.plot(
            p.trail_pred[:, 1],
            p.trail_pred[:, 2],
            color="k",
            lw=0.9,
            ls="--",
            label="reduced, one-step, not compensated" if k == 0 else None,
        )
    for k, p in enumerate(pc):
        ax.plot(
            p.trail_pred[:, 1],
            p.trail_pred[:, 2],
            color="tab:green",
            lw=0.9,
            ls=":",
            label="reduced, one-step, compensated" if k == 0 else None,
        )
    for k, p in enumerate(pf):
        ax.plot(
            p.trail_pred[:, 1],
            p.trail_pred[:, 2],
            color="tab:purple",
            lw=0.8,
            alpha=0.8,
            label="reduced, free-running" if k == 0 else None,
        )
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
        f"Walking biped, legs {100 * MAIN_FRACTION:g} % of the mass: contact trails, "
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
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def fig_step_errors(study: WalkingStudy, path: Path) -> Path:
    tabs = {
        lab: study.table(MAIN_FRACTION, v)
        for lab, v in (
            ("one-step, not compensated", ONE_STEP),
            ("one-step, compensated", ONE_STEP_COMP),
            ("free-running, not compensated", FREE),
            ("free-running, compensated", FREE_COMP),
        )
        if (MAIN_FRACTION, v) in study.predictions
    }
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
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
        f"Per-step errors of the reduced model, legs {100 * MAIN_FRACTION:g} % of the mass",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def fig_fidelity(study: WalkingStudy, path: Path) -> Path:
    ft = fidelity_table(study)
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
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
    if study.no_push_off_predictions:
        tn = comparison_table(study.no_push_off_predictions)
        tn = tn[tn["status"].str.startswith("foot_strike")]
        xf = 100 * min(study.runs)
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
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def fig_headings(geo: pd.DataFrame, path: Path) -> Path:
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.6))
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
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------------------------
# pictures of the gait
# ----------------------------------------------------------------------------------------------


class _FrameRenderer:
    """One offscreen renderer with a side camera that follows the pelvis (MUJOCO_GL=egl)."""

    def __init__(
        self,
        sim,
        width: int,
        height: int,
        azimuth: float = 100.0,
        elevation: float = -8.0,
        distance: float = 1.7,
    ):
        self.sim = sim
        m = sim.model
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, height)
        self.r = mujoco.Renderer(m, height, width)
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.cam.azimuth, self.cam.elevation, self.cam.distance = azimuth, elevation, distance
        self.opt = mujoco.MjvOption()
        for g in range(3):
            self.opt.geomgroup[g] = 1
        self.data = mujoco.MjData(m)

    def frame(self, qpos, lookat) -> np.ndarray:
        self.data.qpos[:] = qpos
        mujoco.mj_forward(self.sim.model, self.data)
        self.cam.lookat[:] = lookat
        self.r.update_scene(self.data, camera=self.cam, scene_option=self.opt)
        return self.r.render().copy()

    def close(self):
        self.r.close()


def render_strip(
    run: WalkRun,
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
    ``first_step`` of ``run``; ``frames`` are ``(t, qpos, com)`` recorded during the run."""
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
    fr = _FrameRenderer(run.sim, width, height)
    imgs = []
    try:
        for t in np.linspace(t0, t1, n_frames):
            i = int(np.argmin(np.abs(ft - t)))
            img = Image.fromarray(fr.frame(frames[i][1], np.array([frames[i][2][0], look_y, 0.5])))
            ImageDraw.Draw(img).text((6, 6), f"t = {frames[i][0] - t0:.2f} s", fill=(255, 255, 255))
            imgs.append(img)
    finally:
        fr.close()
    strip = Image.new("RGB", (width * len(imgs), height), (255, 255, 255))
    for k, im in enumerate(imgs):
        strip.paste(im, (k * width, 0))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    strip.save(path)
    return path


def write_video(
    design: WalkerDesign,
    params: GaitParams,
    path: Path,
    *,
    steps: int = 20,
    fps: int = 30,
    width: int = 480,
    height: int = 360,
) -> tuple[Path, WalkRun]:
    """Walk ``steps`` steps and write an MP4 (H.264 through the ffmpeg binary that the
    ``imageio-ffmpeg`` wheel ships) or, if ``path`` ends in ``.gif``, an animated GIF (Pillow)."""
    frames: list[tuple[np.ndarray, np.ndarray]] = []

    def grab(sim, data):
        frames.append((data.qpos.copy(), data.subtree_com[1].copy()))

    run = walk(design, params, steps=steps, frame_callback=grab, frame_every_s=1.0 / fps)
    fr = _FrameRenderer(run.sim, width, height, azimuth=120.0, distance=2.6)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        if path.suffix.lower() == ".gif":
            from PIL import Image

            ims = [Image.fromarray(fr.frame(q, np.array([c[0], c[1], 0.55]))) for q, c in frames]
            ims[0].save(
                path, save_all=True, append_images=ims[1:], duration=int(1000 / fps), loop=0
            )
        elif path.suffix.lower() == ".mp4":
            import imageio_ffmpeg

            w = imageio_ffmpeg.write_frames(
                str(path), (width, height), fps=fps, macro_block_size=8, quality=7
            )
            w.send(None)
            for q, c in frames:
                w.send(np.ascontiguousarray(fr.frame(q, np.array([c[0], c[1], 0.55]))))
            w.close()
        else:
            raise ValueError(f"video path must end in .mp4 or .gif, got {str(path)!r}")
    finally:
        fr.close()
    return path, run


# ----------------------------------------------------------------------------------------------
# the report section
# ----------------------------------------------------------------------------------------------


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
    run = study.main
    say = progress or (lambda msg: None)
    summ = gait_summary(run, warmup=study.warmup)
    say("tables and figures")
    tn = study.table(MAIN_FRACTION, ONE_STEP)
    tc = study.table(MAIN_FRACTION, ONE_STEP_COMP)
    per_step = tn[
        [
            "step",
            "stance",
            "status",
            "step_time_mj_s",
            "step_time_pred_s",
            "step_time_err_s",
            "trail_rms_mm",
            "trail_max_mm",
            "trail_frechet_mm",
            "trail_length_mj_mm",
            "contact_err_mm",
            "w_plus_err_rad_s",
            "w_plus_rel_err",
            "vcom_plus_err_m_s",
            "energy_lost_mj_J",
            "energy_lost_mj_locked_J",
            "energy_lost_pred_J",
            "energy_lost_err_J",
            "relative_ke_share",
            "push_off_work_mj_J",
            "push_off_work_pred_J",
        ]
    ].copy()
    per_step["trail_rms_comp_mm"] = tc["trail_rms_mm"].to_numpy()
    per_step["step_time_err_comp_s"] = tc["step_time_err_s"].to_numpy()
    geo = geometry_table(run, study.predictions[(MAIN_FRACTION, ONE_STEP)])
    geo_cols = [
        "step",
        "foot",
        "heading_mj_deg",
        "heading29_deg",
        "heading30_deg",
        "err29_deg",
        "err30_deg",
        "err29_deg_mjaxes",
        "err30_deg_mjaxes",
        "p_x_m",
        "p_y_m",
        "pbar_x_m",
        "pbar_y_m",
        "step_length_m",
        "step_length_mj_m",
        "lateral_offset_m",
    ]
    geo = geo[[c for c in geo_cols if c in geo.columns]]
    fid = fidelity_table(study)
    po_rows = []
    for lab, v in (
        ("ankle_torque (paper: torque on the foot)", ONE_STEP),
        ("reaction (torque on the shank)", PUSH_OFF_VARIANTS[0]),
        ("none", PUSH_OFF_VARIANTS[1]),
    ):
        if (MAIN_FRACTION, v) not in study.predictions:
            continue
        t = study.table(MAIN_FRACTION, v)
        po_rows.append(
            {
                "push-off model": lab,
                "trail_rms_mm": t["trail_rms_mm"].mean(),
                "step_time_err_ms": 1e3 * t["step_time_err_s"].mean(),
                "push_off_work_pred_J": t["push_off_work_pred_J"].mean(),
                "push_off_work_mj_J": t["push_off_work_mj_J"].mean(),
            }
        )
    po = pd.DataFrame(po_rows)
    summaries = pd.DataFrame(
        [gait_summary(r, warmup=study.warmup) for _, r in sorted(study.runs.items())]
    )
    figs = [
        (
            "Contact trails: MuJoCo against the reduced model (one-step and free-running); "
            "axis crossings p_k and midpoints (Eq. 31)",
            fig_trails(study, out / "walking_trails.png"),
        ),
        ("Per-step errors of the reduced model", fig_step_errors(study, out / "walking_steps.png")),
        (
            "Fidelity study over the legs' share of the mass",
            fig_fidelity(study, out / "walking_fidelity.png"),
        ),
        (
            "Walking direction by Eq. 29 and Eq. 30 against the measured heading",
            fig_headings(geo, out / "walking_headings.png"),
        ),
    ]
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
    t_strip = time.perf_counter() - t_strip
    per_step.to_csv(out / "walking_steps.csv", index=False)
    fid.to_csv(out / "walking_fidelity.csv", index=False)
    geo.to_csv(out / "walking_geometry.csv", index=False)

    steady_geo = geo[geo["step"] >= study.warmup]
    fs = fid[(fid["mode"] == "one_step")]
    nc = fs[~fs["compensated"]].set_index("leg_mass_fraction")
    cp = fs[fs["compensated"]].set_index("leg_mass_fraction")
    fmin, fmax = min(study.runs), max(study.runs)
    e_ratio = float(nc.loc[fmax, "energy_lost_err_J_mean"] / nc.loc[fmin, "energy_lost_err_J_mean"])
    free_nc = fid[(fid["mode"] == "free") & (~fid["compensated"])].set_index("leg_mass_fraction")
    summary = {
        "gait": summ,
        "gait_by_leg_share": summaries.to_dict(orient="records"),
        "per_step_mean": per_step.drop(columns=["stance", "status"]).mean().to_dict(),
        "geometry": {
            "err29_max_abs_deg": float(steady_geo["err29_deg"].abs().max()),
            "err30_max_abs_deg": float(steady_geo["err30_deg"].abs().max()),
            "err29_mean_deg": float(steady_geo["err29_deg"].mean()),
            "err30_mean_deg": float(steady_geo["err30_deg"].mean()),
            "step_length_eq31_m": float(steady_geo["step_length_m"].mean()),
            "step_length_mj_m": float(steady_geo["step_length_mj_m"].mean()),
        },
        "fidelity": fid.to_dict(orient="records"),
        "push_off_models": po.to_dict(orient="records"),
        "wall_s": {**study.wall, "strip_s": t_strip},
    }
    if study.no_push_off_predictions:
        tcn = comparison_table(study.no_push_off_predictions)
        summary["control_no_push_off"] = {
            "leg_mass_fraction": fmin,
            "stop_reason": study.no_push_off.stop_reason,
            "trail_rms_mm": float(tcn["trail_rms_mm"].mean()),
            "step_time_err_ms": float(1e3 * tcn["step_time_err_s"].mean()),
            "gait": gait_summary(study.no_push_off, warmup=study.warmup),
        }
    checks = [
        Check("steps_without_fall", summ["steps_without_fall"], 20, ">=", "steps"),
        Check("walk_completed_without_fall", 0.0 if run.fell else 1.0, 1.0, ">=", ""),
        Check(
            "all_leg_shares_walk",
            float(
                all(
                    not r.fell and len(r.completed_steps) >= study.warmup + 10
                    for r in study.runs.values()
                )
            ),
            1.0,
            ">=",
            "",
        ),
        Check("heading_error_abs", abs(summ["heading_error_deg"]), 1.0, "<=", "deg"),
        Check(
            "eq29_heading_err_max_abs", summary["geometry"]["err29_max_abs_deg"], 0.5, "<=", "deg"
        ),
        Check(
            "eq30_heading_err_max_abs", summary["geometry"]["err30_max_abs_deg"], 4.0, "<=", "deg"
        ),
        Check(
            "step_length_eq31_vs_mujoco",
            abs(
                summary["geometry"]["step_length_eq31_m"] - summary["geometry"]["step_length_mj_m"]
            ),
            0.01,
            "<=",
            "m",
        ),
        Check("one_step_trail_rms_mean", float(tn["trail_rms_mm"].mean()), 4.0, "<=", "mm"),
        Check(
            "one_step_post_impact_axis_rel_err_max",
            float(tn["w_plus_rel_err"].max()),
            0.015,
            "<=",
            "",
        ),
        Check(
            "one_step_step_time_abs_err_mean",
            float(1e3 * tn["step_time_err_s"].abs().mean()),
            6.0,
            "<=",
            "ms",
        ),
        Check(
            "compensation_helps_at_max_share",
            float(nc.loc[fmax, "trail_rms_mm_mean"] - cp.loc[fmax, "trail_rms_mm_mean"]),
            0.0,
            ">=",
            "mm",
        ),
        Check("impact_energy_error_ratio_max_to_min_share", e_ratio, 4.0, ">=", ""),
        Check(
            "free_running_steps_predicted_at_max_share",
            float(free_nc.loc[fmax, "steps_predicted"]) if fmax in free_nc.index else 0.0,
            2.0,
            ">=",
            "steps",
        ),
    ]
    w = study.wall
    a_, b_, c_ = run.design.foot_semi_axes
    g = summary["geometry"]
    n_free = int(free_nc.loc[fmax, "steps_predicted"]) if fmax in free_nc.index else 0
    shares = ", ".join(f"{100 * f:g} %" for f in sorted(study.runs))
    ctrl = summary.get("control_no_push_off")
    ctrl_txt = (
        f" Without push-off (control run, {100 * fmin:g} % legs) the one-step trail error "
        f"drops to {ctrl['trail_rms_mm']:.2f} mm and the step-time error to "
        f"{ctrl['step_time_err_ms']:+.1f} ms: at small leg shares what is left is the "
        "push-off, a change of the body's shape that a torque on a rigid body can only "
        "stand in for."
        if ctrl
        else ""
    )
    text = (
        f"A full MuJoCo multibody biped ({run.design.total_mass:g} kg, legs 0.8 m, ellipsoidal "
        f"soles {list(run.design.foot_semi_axes)} m: roll radius b^2/c = {b_ * b_ / c_:.3f} m, "
        f"pitch radius a^2/c = {a_ * a_ / c_:.2f} m; contact profile `{run.design.profile}`) walks "
        "on flat ground with the controller of `validation/walking_controller.py` (phase machine "
        "on foot contacts, stance leg locked by stiff servos, torso pitch held by the stance hip, "
        "Kuo/Raibert foot placement, ankle push-off; see `docs/walking.md`). "
        f"With the legs {100 * MAIN_FRACTION:g} % of the mass it walked "
        f"{summ['steps_without_fall']} steps (stop: {summ['stop_reason']}). After "
        f"{study.warmup} warm-up steps: step period {summ['period_s']:.3f} s "
        f"(sd {1e3 * summ['period_std_s']:.1f} ms), step length {summ['step_length_m']:.3f} m, "
        f"step width {summ['step_width_m']:.3f} m, speed {summ['speed_m_s']:.3f} m/s, heading "
        f"{summ['heading_error_deg']:+.2f} deg off the commanded one (drift "
        f"{summ['heading_drift_deg_per_stride']:+.3f} deg per stride, lateral deviation "
        f"{1e3 * summ['lateral_deviation_m']:+.1f} mm over {summ['distance_m']:.2f} m). "
        f"Every leg share of the fidelity study ({shares}) walks with the same controller "
        "parameters (the swing gains scale with each joint's inertia).\n\n"
        "The reduced model of each step (one-step-ahead: from MuJoCo's pre-impact state; Eq. 27 on "
        "the locked inertia at the configuration of impact, Theorem 1 rolling without spin, "
        "push-off as an external torque about the ankle axis) predicts the contact trail within "
        f"{tn['trail_rms_mm'].mean():.2f} mm RMS (mean over the steps; "
        f"{tc['trail_rms_mm'].mean():.2f} mm with the swing leg compensated by its measured hip "
        f"wrench), the post-impact rolling axis within {100 * tn['w_plus_rel_err'].mean():.2f} % "
        f"and the step time within {1e3 * tn['step_time_err_s'].abs().mean():.1f} ms. Eq. 27 "
        "gets the energy lost by the locked-equivalent motion "
        f"({tn['energy_lost_pred_J'].mean():.3f} J against "
        f"{tn['energy_lost_mj_locked_J'].mean():.3f} J) but MuJoCo loses "
        f"{tn['energy_lost_mj_J'].mean():.3f} J: the rest is the swing leg's own kinetic energy "
        f"({100 * tn['relative_ke_share'].mean():.0f} % of the total before the strike; hypotheses "
        f"2 and 5). That error grows {e_ratio:.1f}x from {100 * fmin:g} % to {100 * fmax:g} % "
        f"legs.{ctrl_txt} Free-running from one measured state, the reduced model keeps stepping "
        f"for {n_free} of the {steps} steps at {100 * fmax:g} % legs, with its errors growing "
        "step by step (the lateral rocking is unstable without the controller's foot "
        "placement).\n\n"
        f"Walking directions (steps after the warm-up): Eq. 29 from the reduced rolling axes is "
        f"within {g['err29_max_abs_deg']:.2f} deg of MuJoCo's heading (the CoM's displacement over "
        f"two steps), Eq. 30 within {g['err30_max_abs_deg']:.2f} deg (Eq. 30 also needs the two "
        "steps' pitch rates to be equal, which the gait reaches only slowly after its start). The "
        f"step length from the midpoints of Eq. 31 is {g['step_length_eq31_m']:.4f} m against "
        f"{g['step_length_mj_m']:.4f} m measured.\n\n"
        f"Runtime: MuJoCo walks {w.get('mujoco_s', 0):.1f} s, reduced predictions "
        f"{w.get('reduced_s', 0):.1f} s, control experiment {w.get('control_s', 0):.1f} s, strip "
        f"{t_strip:.1f} s."
    )
    tables = [
        ("Gait at every leg share (steps after the warm-up)", summaries),
        (
            f"Per-step comparison, legs {100 * MAIN_FRACTION:g} %, one-step-ahead (not compensated; "
            "two compensated columns)",
            per_step,
        ),
        ("Gait geometry (Section IV-A) per pair of steps", geo),
        ("Fidelity study: mean errors per leg share and variant", fid),
        ("Push-off as an external wrench: three readings", po),
    ]
    sec = Section(
        "walking",
        "Walking (Section IV): MuJoCo gait against the reduced model",
        text,
        tables,
        figs,
        summary,
        checks,
    )
    sec.wall_s = time.perf_counter() - t_all
    summary["wall_s"]["section_s"] = sec.wall_s
    return sec
