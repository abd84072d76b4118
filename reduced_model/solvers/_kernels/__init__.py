"""Compiled (numba) kernels of the rolling model, private to :mod:`reduced_model.solvers`: the
``"compiled"`` method of :mod:`reduced_model.solvers.compiled` calls them.

``rolling``: Theorem 1 (Eq. 36) and the contact wrench (Eq. 37), for one state and for a block
of states vectorised across rollouts. ``fixed``: the batched fixed-step rollout (RK4 / DOP853
tableau). ``adaptive``: error-controlled DOP853 with dense output and event location (Brent's
method). ``steps``: Theorem 1 with an applied wrench for a batch of walking steps. ``jit``:
the compiler options (the on-disk compile cache, keyed on this directory's content, is
:mod:`reduced_model.solvers.kernel_cache`). The tableaus are
:mod:`reduced_model.solvers.tableaus`' (passed to the kernels as arrays).

Importing this package imports neither numba nor the kernels; :func:`load_fixed`,
:func:`load_adaptive` and :func:`load_steps` import one kernel module each (and numba with it),
and a kernel is compiled, or loaded from the cache, on its first call: a command compiles only
what it runs.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["TREE", "load_fixed", "load_adaptive", "load_steps"]

#: The directory of the kernel sources (the tree whose content keys the cache).
TREE = Path(__file__).resolve().parent


def load_fixed():
    """The fixed-step rollout kernels (:mod:`.fixed`)."""
    from . import fixed as module

    return module


def load_adaptive():
    """The adaptive DOP853 kernels (:mod:`.adaptive`)."""
    from . import adaptive as module

    return module


def load_steps():
    """The walking steps' Theorem 1 with an applied wrench (:mod:`.steps`)."""
    from . import steps as module

    return module
