"""The MuJoCo stride map on real walks (validation.experiments.stability.walkers): a walker whose
lateral foot placement is weakened (k_lateral 0.5 instead of 1, Kuo's lateral stabiliser cut in
half) loses its push basin, which the default walker has."""

import numpy as np

from mujoco_models.walkers.params import GaitParams
from validation.experiments.stability.floquet import bisect_boundaries
from validation.experiments.stability.walkers import MujocoStrideMap


def _right_push_edge(params):
    M = MujocoStrideMap(params=params, settle_strides=2, survive_steps=4)
    (edge,) = bisect_boundaries(lambda a: M.survives(np.c_[0.0 * a, -a]), 1, 0.4, 0.1)
    return M, edge


def test_weaker_lateral_placement_shrinks_the_basin():
    M, default = _right_push_edge(GaitParams())
    assert default.status != "fell_at_zero" and default.survived > 0.0
    # the map's own fixed point is where the settled walk struck (its residual is the walk's)
    assert np.all(np.isfinite(M.x_star)) and M.fixed_point_residual() < 0.2
    _, weak = _right_push_edge(GaitParams().replace(k_lateral=0.5))
    assert weak.survived < default.survived
