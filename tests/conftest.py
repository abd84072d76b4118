"""Test-session settings: offscreen rendering through EGL unless the caller chose another GL
backend (MuJoCo reads MUJOCO_GL when it first creates a rendering context)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
