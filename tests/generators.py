"""Random inputs shared by the tests: hypothesis strategies for vectors and poses, and random
physical bodies (box-like mass distributions, randomly rotated)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from reduced_model.spatial import homogeneous, so3_exp

_f = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
vec3 = arrays(np.float64, 3, elements=_f)
vec6 = arrays(np.float64, 6, elements=_f)
# Rotation vectors up to |w| = 2 * sqrt(3) ~ 3.46 > pi: exercises the wrap-around of the log.
poses = st.tuples(vec3, vec3).map(lambda rp: homogeneous(so3_exp(rp[0]), rp[1]))
#: Quaternions away from zero (not normalised).
quats = arrays(np.float64, 4, elements=_f).filter(lambda q: np.linalg.norm(q) > 1e-3)


def box_moments(mass: float, dims) -> np.ndarray:
    """Principal moments of a uniform box with edge lengths ``dims``: physical by construction."""
    a, b, c = dims
    return mass / 12 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])


def random_box_body(rng, mass_range=(0.2, 50.0), dims_range=(0.05, 1.0), com_scale=0.5):
    """``(mass, com, J_com)`` of a random box-like body with random axes and centre of mass."""
    mass = rng.uniform(*mass_range)
    dims = rng.uniform(*dims_range, 3)
    Q = so3_exp(rng.normal(size=3))
    return mass, rng.normal(size=3) * com_scale, Q @ np.diag(box_moments(mass, dims)) @ Q.T
