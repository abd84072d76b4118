"""Report section: Unitree G1 walking in MuJoCo on its ellipsoidal soles (issue 16, part 1).

The walk is :func:`mujoco_models.humanoid_walk.walk_humanoid` (controller
:mod:`mujoco_models.humanoid_gait`); this module only turns its step table into a section: the
gait numbers (speed, step length and width, period and its spread, heading drift, the servo effort
that keeps the stance leg locked), a figure and checks. Every number is read from the run; the
bands of the checks are regression bands around the values measured when the controller was
tuned (module docstring of :mod:`mujoco_models.humanoid_walk`), two-sided where a collapse would
mean a broken measurement.

The reduced model of G1's steps (its locked inertia at each heel strike, the causal predictor of
:mod:`validation.walking.causal`) is not part of this section yet.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..figures.style import new_figure, save
from ..report.section import Check, Section

__all__ = ["g1_walking_section", "STEPS"]

#: Steps walked in the report (the acceptance asks for >= 20 without falling).
STEPS = 30


def _figure(steps, path: Path) -> Path:
    fig, axs = new_figure(1, 3, figsize=(12, 3.6))
    k = steps["step"].to_numpy()
    axs[0].plot(k, steps["step_length_m"], "o-", ms=3, label="step length")
    axs[0].plot(k, steps["step_width_m"], "s-", ms=3, label="step width")
    axs[0].set_ylabel("m")
    axs[0].set_title("step length and width", fontsize=9)
    axs[0].legend(fontsize=8)
    axs[1].plot(k, 1e3 * steps["period_s"], "o-", ms=3, color="C2")
    axs[1].set_ylabel("period [ms]")
    axs[1].set_title("step period", fontsize=9)
    axs[2].plot(k, steps["stance_effort_rms_Nm"], "o-", ms=3, color="C3", label="stance lock")
    axs[2].plot(k, steps["stance_hip_roll_rms_Nm"], "^-", ms=3, color="C4", label="hip roll")
    axs[2].plot(k, steps["stance_hip_pitch_rms_Nm"], "v-", ms=3, color="C5", label="hip pitch")
    axs[2].set_ylabel("RMS torque [N m]")
    axs[2].set_title("stance servo effort", fontsize=9)
    axs[2].legend(fontsize=8)
    for ax in axs:
        ax.set_xlabel("step")
        ax.grid(alpha=0.3)
    fig.suptitle(
        "G1 walking in MuJoCo: per-step gait (the first two steps are the start)", fontsize=10
    )
    return save(fig, path)


def g1_walking_section(fig_dir: Path | None, *, steps: int = STEPS, progress=None) -> Section:
    """Walk G1 ``steps`` steps and report its gait."""
    from mujoco_models.humanoid_walk import walk_humanoid

    say = progress or (lambda m: None)
    t0 = time.perf_counter()
    run = walk_humanoid("g1", steps=steps)
    say(f"G1: {len(run.steps)} steps, stop {run.stop} at t = {run.t_stop_s:.2f} s")
    s = run.summary()
    sec = Section(key="g1_walking", title="Unitree G1 walking in MuJoCo on ellipsoidal soles")
    sec.tables.append(("G1 per-step gait (MuJoCo)", run.steps))
    if fig_dir is not None and len(run.steps):
        sec.figures.append(
            (
                "G1's step length, width, period and stance servo effort per step: look for flat "
                "lines after the start (a steady gait) and the lock effort against the hip's",
                _figure(run.steps, Path(fig_dir) / "g1_walking_steps.png"),
            )
        )
    sec.summary = {"robot": "g1", "stop": run.stop, "t_stop_s": run.t_stop_s, "gait": s}
    sec.checks = [
        Check(
            "steps_without_fall", 0.0 if run.fell else float(len(run.steps)), 20.0, ">=", "steps"
        ),
        Check("speed", s.get("speed_m_s", np.nan), 0.2, ">=", "m/s"),
        Check("speed_upper", s.get("speed_m_s", np.nan), 0.6, "<=", "m/s"),
        Check("period_sd", s.get("period_sd_s", np.nan), 0.02, "<=", "s"),
        Check("heading_drift_abs", abs(s.get("heading_drift_deg", np.nan)), 3.0, "<=", "deg"),
        Check("stance_lock_effort_rms", s.get("stance_effort_rms_Nm", np.nan), 1.0, ">=", "N m"),
    ]
    if run.fell:
        verdict = f"G1 fell ({run.stop}) at t = {run.t_stop_s:.2f} s after {len(run.steps)} steps."
    else:
        verdict = (
            f"G1 walks {len(run.steps)} steps without falling at {s['speed_m_s']:.3f} m/s: step "
            f"length {s['step_length_m']:.3f} m, width {s['step_width_m']:.3f} m, period "
            f"{s['period_s']:.3f} s (sd {1e3 * s['period_sd_s']:.1f} ms), heading drift "
            f"{s['heading_drift_deg']:+.2f} deg over the run."
        )
    sec.text = (
        verdict
        + " Controller (`mujoco_models/humanoid_gait.py`): a phase machine keyed on the soles' "
        "contacts; at each heel strike the new stance leg's knee, ankle pitch, ankle roll and hip "
        f"yaw are locked by servos (RMS lock torque {s.get('stance_effort_rms_Nm', np.nan):.1f} N m); "
        "the stance hip's pitch and roll hold the upper body upright (locking the hip roll too "
        "makes G1 fall after 3 steps, so hypothesis 2's 'locked stance leg' holds for G1 only "
        "below the hip); swing-foot placement by the capture point sideways and a Raibert law "
        "forward, joint targets from inverse kinematics on G1's own pinocchio model. The reduced "
        "model of G1's steps is not compared yet."
    )
    sec.wall_s = time.perf_counter() - t0
    return sec
