"""Transitional: the case runner moved to :mod:`validation.kinds` (one module per case kind) and
the shared comparisons to :mod:`validation.compare`. Remove once nothing imports this module
(``validation/report/build.py``'s ``run_case`` import, and ``validation/studies/points.py``, which
looks up ``_drop_states`` here: now :func:`validation.compare.drop_states`)."""

from .compare import compare_roll
from .compare import drop_states as _drop_states
from .kinds import run_case

__all__ = ["run_case", "compare_roll", "_drop_states"]
