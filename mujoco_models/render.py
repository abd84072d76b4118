"""Offscreen pictures and videos of a model (set ``MUJOCO_GL=egl`` on machines without a display).

One camera set-up, :class:`CameraRenderer` (a free camera looking at a point, visual geom groups
0-2 shown), is used by :func:`render_image` and by every strip or video of a walk;
:func:`write_video` encodes frames as MP4 (the ffmpeg binary of the ``imageio-ffmpeg`` wheel) or as
an animated GIF (Pillow).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import mujoco
import numpy as np

from .sim_model import SimModel

__all__ = ["CameraRenderer", "render_image", "save_png", "write_video"]


class CameraRenderer:
    """One offscreen renderer with a free camera (``azimuth``, ``elevation`` in degrees,
    ``distance`` in m) that looks at a point given per frame. Use it as a context manager (or call
    :meth:`close`): it owns an OpenGL context."""

    def __init__(
        self,
        sim: SimModel,
        width: int,
        height: int,
        *,
        azimuth: float = 100.0,
        elevation: float = -8.0,
        distance: float = 1.7,
    ):
        self.sim = sim
        m = sim.model
        # the offscreen buffer must hold the picture
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, height)
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.cam.azimuth, self.cam.elevation, self.cam.distance = azimuth, elevation, distance
        self.opt = mujoco.MjvOption()
        for g in range(3):
            self.opt.geomgroup[g] = 1
        self._data: mujoco.MjData | None = None
        self.renderer = mujoco.Renderer(m, height, width)

    def render(self, data: mujoco.MjData, lookat) -> np.ndarray:
        """An RGB image ``(height, width, 3)`` of the state in ``data`` (kinematics computed)."""
        self.cam.lookat[:] = lookat
        self.renderer.update_scene(data, camera=self.cam, scene_option=self.opt)
        return self.renderer.render().copy()

    def render_qpos(self, qpos, lookat) -> np.ndarray:
        """An RGB image of the model at the positions ``qpos`` (on a scratch ``MjData``)."""
        if self._data is None:
            self._data = mujoco.MjData(self.sim.model)
        self._data.qpos[:] = qpos
        mujoco.mj_forward(self.sim.model, self._data)
        return self.render(self._data, lookat)

    def close(self) -> None:
        self.renderer.close()

    def __enter__(self) -> CameraRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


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
    dist = distance if distance is not None else 1.6 * max(extent, 0.5)
    with CameraRenderer(
        sim, width, height, azimuth=azimuth, elevation=elevation, distance=dist
    ) as cam:
        return cam.render(d, d.subtree_com[sim.base_id])


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write an RGB image to ``path`` as PNG (creating parent folders)."""
    from PIL import Image

    p = Path(path)
    if p.suffix.lower() != ".png":
        raise ValueError(f"picture path must end in .png, got {str(p)!r}")
    p.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(image, dtype=np.uint8)).save(p)
    return p


def write_video(
    images: Iterable[np.ndarray], path: str | Path, *, fps: int, width: int, height: int
) -> Path:
    """Encode RGB ``images`` (each ``(height, width, 3)``) as an MP4 (H.264 through the ffmpeg
    binary that the ``imageio-ffmpeg`` wheel ships) or, if ``path`` ends in ``.gif``, an animated
    GIF (Pillow); parent folders are created. Raises ``ValueError`` for another suffix."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        from PIL import Image

        ims = [Image.fromarray(im) for im in images]
        ims[0].save(path, save_all=True, append_images=ims[1:], duration=int(1000 / fps), loop=0)
    elif path.suffix.lower() == ".mp4":
        import imageio_ffmpeg

        w = imageio_ffmpeg.write_frames(
            str(path), (width, height), fps=fps, macro_block_size=8, quality=7
        )
        w.send(None)
        for im in images:
            w.send(np.ascontiguousarray(im))
        w.close()
    else:
        raise ValueError(f"video path must end in .mp4 or .gif, got {str(path)!r}")
    return path
