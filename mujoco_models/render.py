"""Offscreen pictures of a model (set ``MUJOCO_GL=egl`` on machines without a display)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from .sim_model import SimModel

__all__ = ["render_image", "save_png"]


def render_image(
    sim: SimModel,
    data: mujoco.MjData | None = None,
    *,
    width: int = 640,
    height: int = 480,
    azimuth: float = 135.0,
    elevation: float = -15.0,
    distance: float | None = None,
) -> np.ndarray:
    """An RGB image ``(height, width, 3)`` of the model at the state in ``data`` (default: the
    model's initial state), looking at the base's centre of mass; visual geom groups 0-2 shown."""
    d = sim.make_data() if data is None else data
    mujoco.mj_forward(sim.model, d)
    extent = float(sim.model.stat.extent)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = d.subtree_com[sim.base_id]
    cam.distance = distance if distance is not None else 1.6 * max(extent, 0.5)
    cam.azimuth = azimuth
    cam.elevation = elevation
    opt = mujoco.MjvOption()
    for g in range(3):
        opt.geomgroup[g] = 1
    # the offscreen buffer must hold the picture
    sim.model.vis.global_.offwidth = max(sim.model.vis.global_.offwidth, width)
    sim.model.vis.global_.offheight = max(sim.model.vis.global_.offheight, height)
    with mujoco.Renderer(sim.model, height, width) as r:
        r.update_scene(d, camera=cam, scene_option=opt)
        return r.render().copy()


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGB image to ``path`` as PNG (creating parent folders)."""
    from PIL import Image

    p = Path(path)
    if p.suffix.lower() != ".png":
        raise ValueError(f"picture path must end in .png, got {str(p)!r}")
    p.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(image, dtype=np.uint8)).save(p)
    return p
