"""The compiled kernels' parameter vector of a body on its ellipsoid foot (:func:`pack_model`;
the layout is :mod:`reduced_model.solvers._kernels.rolling`'s): numpy only, shared by the
compiled method's fronts (:mod:`reduced_model.solvers.compiled`,
:mod:`reduced_model.solvers.compiled_steps`)."""

from __future__ import annotations

import math

import numpy as np

from ..body import GRAVITY, RigidBody
from ..foot import EllipsoidFoot

__all__ = ["pack_model"]


def pack_model(body: RigidBody, foot: EllipsoidFoot, g: float = GRAVITY) -> np.ndarray:
    """The kernels' parameter vector (layout in :mod:`reduced_model.solvers._kernels.rolling`)."""
    par = np.empty(27)
    par[0:9] = body.inertia[:3, :3].ravel()
    par[9] = body.mass
    par[10:13] = body.com
    par[13] = g
    par[14:17] = foot.center
    par[17:26] = foot.R_fb.ravel()
    par[26] = math.cos(math.radians(foot.max_tilt_deg))
    return par
