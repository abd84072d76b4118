"""The ``"steps"`` operation of method ``"compiled"``: the walking steps of
:mod:`reduced_model.solvers.numpy_steps` (the same loop, RK4 stages, checks, strike refinement
and results) with Theorem 1 evaluated by a numba kernel
(:func:`reduced_model.solvers._kernels.steps.phase_terms`) instead of the numpy formulation.

The law's callbacks (the applied wrench, where the landing sole is) stay Python: they are the
controller's laws on the reduced state (:mod:`reduced_model.control.swing`), evaluated on numpy
arrays as before. What the kernel replaces is the numpy evaluation of Theorem 1 on a handful of
states, whose cost was its call overhead (about 1 ms a right-hand side against a few
microseconds compiled). The two agree to rounding (``tests/reduced_model/test_compiled_steps.py``).

The kernel assumes what the compiled method's other kernels assume: an ellipsoid stance sole
with a bounded usable surface (the same in every phase's body frame,
:class:`~reduced_model.solvers.base.StepBatch` checks that) and gravity along the floor's
normal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics.result import PhaseResult
from .base import StepBatch
from .kernel_params import pack_model
from .numpy_steps import StepEvaluator, integrate_steps

__all__ = ["integrate_compiled_steps", "why_not"]


def _kernel():
    """The steps kernels (:mod:`reduced_model.solvers._kernels.steps`), numba with them."""
    from ._kernels import load_steps

    return load_steps()


def why_not(batch: StepBatch) -> str | None:
    """Why the kernel cannot evaluate ``batch`` (a sentence), or ``None``."""
    from ..foot import EllipsoidFoot

    foot = batch.phases[0].body.foot(batch.phases[0].stance)
    if not isinstance(foot, EllipsoidFoot) or np.ndim(foot.semi_axes) != 1:
        return f"the stance sole is a {type(foot).__name__}, not a single EllipsoidFoot"
    if foot.whole_surface:
        return "the stance sole is usable over its whole surface"
    if np.ndim(batch.g) != 0:
        return "an inclined floor (gravity vector) is not in the compiled kernel"
    return None


@dataclass(frozen=True)
class _Terms:
    """The kernel's rows, one per phase (:data:`~reduced_model.solvers._kernels.steps.ROWS`),
    and the two views of them the shared loop reads (orientations, contact points on the sole)."""

    out: np.ndarray
    R: np.ndarray
    r_1: np.ndarray


class _CompiledBatch(StepEvaluator):
    """:class:`~reduced_model.solvers.numpy_steps.StepEvaluator` with Theorem 1, the floor's
    force, the contact point and the margin from the kernel."""

    def __init__(self, batch: StepBatch):
        super().__init__(batch)
        self.K = _kernel()
        self.par = np.stack(
            [pack_model(p.body, p.body.foot(p.stance), float(batch.g)) for p in batch.phases]
        )
        self.semi = np.ascontiguousarray(self.foot.semi_axes, dtype=float)
        self.spin = self.k == 3

    def terms(self, y, tau, idx):
        n = len(idx)
        Y = np.zeros((n, 12))
        Y[:, : y.shape[1]] = y
        if self.law.applied_wrench is None:
            W, push = np.zeros((n, 6)), None
        else:
            R = self.K.quat_matrices(Y, np.empty((n, 3, 3)))
            W, push = self.law.applied_wrench(tau, y, R, idx)
            W = np.ascontiguousarray(W, dtype=float)
        K = self.K
        out = K.phase_terms(Y, self.par[idx], self.semi, self.spin, W, np.empty((n, K.ROWS)))
        return _Terms(
            out, out[:, K.ROT : K.ROT + 9].reshape(n, 3, 3), out[:, K.R1 : K.R1 + 3]
        ), push

    def derivative(self, tm, y):
        return tm.out[:, : y.shape[1]]

    def floor_force_z(self, tm, idx):
        return tm.out[:, self.K.FORCE + 2]

    def margin(self, tm):
        return tm.out[:, self.K.MARGIN]

    def body_rate(self, tm):
        return tm.out[:, self.K.WB : self.K.WB + 3]

    def contact_xy(self, y, tm):
        return tm.out[:, self.K.CONTACT : self.K.CONTACT + 2]


def integrate_compiled_steps(batch: StepBatch) -> list[PhaseResult]:
    """:func:`reduced_model.solvers.numpy_steps.integrate_steps` with the kernel's Theorem 1."""
    return integrate_steps(batch, _CompiledBatch)
