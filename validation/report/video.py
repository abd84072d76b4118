"""The walking video of the report: a few seconds of the MuJoCo biped's walk, small (320 x 240,
10 fps, H.264 MP4 through the ``imageio-ffmpeg`` wheel), filmed by
:func:`mujoco_models.walk.walk_video` with the camera following the CoM. An extra step of the
report builder (the walking section itself stays a table-and-figure section); ~9 s."""

from __future__ import annotations

from pathlib import Path

__all__ = ["walking_video"]


def walking_video(fig_dir: Path, *, steps: int = 12, fps: int = 10) -> tuple[str, Path]:
    """Film ``steps`` steps of the walker at the walking section's main leg share; returns
    (caption, path of ``walking.mp4``)."""
    from mujoco_models.gait_controller import GaitParams
    from mujoco_models.walk import walk_video
    from mujoco_models.walker import WalkerDesign

    from ..walking.study import MAIN_FRACTION

    design = WalkerDesign().with_leg_mass_fraction(MAIN_FRACTION)
    path, run = walk_video(
        design, GaitParams(), Path(fig_dir) / "walking.mp4", steps=steps, fps=fps,
        width=320, height=240,
    )  # fmt: skip
    t = float(run.trajectory["t_s"].iloc[-1]) if len(run.trajectory) else float("nan")
    stop = getattr(run.stop_reason, "value", run.stop_reason)
    cap = (
        f"The MuJoCo biped walking (legs {100 * MAIN_FRACTION:g} % of the mass, {steps} steps from "
        f"the start, {t:.1f} s of simulated time at real speed; stop: {stop}). Watch the "
        "stance foot roll heel to toe on its ellipsoidal sole while the body moves as one piece: "
        "the reduced model's picture of a step."
    )
    return cap, path
