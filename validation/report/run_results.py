"""The typed container of one run's results (:class:`RunResults`): what the verdicts read.

One field per part of the run, named by its section key; ``None`` is a part this run did not
make (``testbed report --only``) or that failed (then ``failed`` holds its error). The cases are
by name (``cases["drops_section5"]``: a :class:`~validation.results.CaseResult` whose metrics and
checks are read by attribute).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..experiments.arena.result import ArenaResult
    from ..experiments.bench import BenchResult
    from ..experiments.convergence import ConvergenceResult
    from ..experiments.models import ModelsResult
    from ..experiments.robots import RobotsResult
    from ..experiments.section5 import DesignStudy
    from ..experiments.stability.study import StoredStability
    from ..experiments.studies.bundled import (
        ImpactFidelityResult,
        RobustnessResult,
        WalkingFidelityResult,
        WorkPrecisionResult,
    )
    from ..experiments.studies.claim_boundaries import ClaimBoundaries
    from ..experiments.studies.stored_budget import StoredBudget
    from ..experiments.walking.humanoid_results import HumanoidWalkingResult
    from ..experiments.walking.study_result import WalkingResult
    from ..results import CaseResult

__all__ = ["RunResults"]


@dataclass(frozen=True, kw_only=True)
class RunResults:
    section5: DesignStudy | None = None
    #: the validation cases that ran, by name
    cases: Mapping[str, CaseResult] = field(default_factory=dict)
    convergence: ConvergenceResult | None = None
    walking: WalkingResult | None = None
    bench: BenchResult | None = None
    study_impact_fidelity: ImpactFidelityResult | None = None
    study_work_precision: WorkPrecisionResult | None = None
    study_walking_fidelity: WalkingFidelityResult | None = None
    study_section5_robustness: RobustnessResult | None = None
    g1_walking: HumanoidWalkingResult | None = None
    #: where each claim breaks: the stored boundary and sensitivity studies
    boundaries: ClaimBoundaries | None = None
    #: the reduced-model arena's leaderboard on the stored MuJoCo gait logs
    arena: ArenaResult | None = None
    #: the error budget over the paper's five hypotheses (the stored error_budget study)
    error_budget: StoredBudget | None = None
    #: both models' stride maps: fixed points, multipliers, push basins (the stored study)
    stability: StoredStability | None = None
    robots: RobotsResult | None = None
    models: ModelsResult | None = None
    #: section key -> error ("Type: text") of a part that raised
    failed: Mapping[str, str] = field(default_factory=dict)
