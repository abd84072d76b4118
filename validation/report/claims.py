"""The claims of the paper the report decides, declared before any run: :data:`CLAIMS`.

Each :class:`Claim` is one row of the report's first screen: what the paper states, the
conditions it is tested under, and its :class:`Criterion` (or criteria): a metric read from the
run's typed results by attribute path (:func:`~validation.report.readings.resolve`), a bound and
its direction, and where the bound comes from: the paper's own number where it states one,
otherwise a bound declared here with its reason. A claim may name a narrower condition under which
it is also decided (:class:`Narrower`: "joints welded through the impact"), or read its metric at
several ordered conditions (``Criterion.narrow``: legs at 1 % and 30 % of the mass) so that it can
hold up to one of them.

Criteria are not regression checks. The two-sided bands of each section's checks catch a broken
computation; some of them guard the data a claim reads (:class:`Guard`), and a failing guard
makes the row fail as invalid data whatever its criterion says. A guard never bounds the
criterion's own metric (a floor on the claim's error would fail a claim for being met too well).

:mod:`.verdicts` decides each row from a run; ``docs/verdicts.md`` lists this table
(:func:`~validation.report.verdicts.claims_markdown`). The statuses are defined in
:data:`~validation.report.verdicts.DEFINITIONS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from . import readings as rd
from .verdict_texts import CONTEXT

__all__ = ["Criterion", "Guard", "Narrower", "Claim", "CLAIMS", "claim", "IMPACT_BOUND_PCT"]


@dataclass(frozen=True)
class Criterion:
    """A metric, its bound and direction: the criterion is met when ``value op bound``."""

    #: what is measured, in words
    metric: str
    #: the attribute path in :class:`~validation.report.run_results.RunResults` it is read from
    reads: str
    op: str
    #: in the displayed unit (``scale`` times the value read)
    bound: float
    unit: str = ""
    scale: float = 1.0
    #: where the bound comes from: ``paper: ...`` or ``declared: <reason>``
    provenance: str = ""
    #: derives the metric from the object at ``reads`` (a float, or one value per condition:
    #: leg share, robot); None: the object is the value
    derive: Callable[[Any], Any] | None = None
    #: the per-condition values are ordered conditions (leg shares): met up to the key ``x``,
    #: the claim holds under ``narrow(x)``
    narrow: Callable[[Any], str] | None = None

    def __post_init__(self):
        if self.op not in ("<=", ">=", ">", "<"):
            raise ValueError(f"criterion {self.metric!r}: op must be <=, >=, < or >, got {self.op}")
        if not (self.provenance.startswith("paper:") or self.provenance.startswith("declared:")):
            raise ValueError(f"criterion {self.metric!r}: provenance must start with 'paper:' or "
                             f"'declared:', got {self.provenance!r}")  # fmt: skip

    def met(self, value: float) -> bool:
        """``value`` (displayed unit) against the bound; nan is never met."""
        if value != value:
            return False
        return {"<=": value <= self.bound, ">=": value >= self.bound,
                "<": value < self.bound, ">": value > self.bound}[self.op]  # fmt: skip

    @property
    def bound_text(self) -> str:
        from .numbers import num

        return f"{self.op} {num(self.bound, self.unit)}"


@dataclass(frozen=True)
class Guard:
    """Regression checks that guard the data a claim reads.

    ``part`` is an attribute path to a part (``"cases.heel_to_toe"``, ``"g1_walking"``); each
    name of ``checks`` is a metric of that case (its checks from the case file's tolerances, and
    ``compared_span_s``) or a field of the part's check record (dotted for a nested record:
    ``reduced.g1_landing_err``). A part the run does not have is skipped (its guard not made)."""

    part: str
    checks: tuple[str, ...]
    #: what the guard protects
    why: str


@dataclass(frozen=True)
class Narrower:
    """A condition narrower than the claim's own under which it is decided as well: met there
    (and not as tested), the row holds under ``condition``."""

    condition: str
    criterion: Criterion


@dataclass(frozen=True)
class Claim:
    key: str
    #: the row's label
    claim: str
    #: what the paper states
    statement: str
    #: what the run tests it on, as simulated
    tested: str
    criteria: tuple[Criterion, ...]
    #: the report section that shows it
    anchor: str
    guards: tuple[Guard, ...] = ()
    narrower: Narrower | None = None
    #: what the row says besides its criteria (numbers of the run; :mod:`.verdict_texts`)
    context: Callable[[Any], str] | None = None


#: The bound on an impact law's relative energy-loss error, shared by the rows that test an
#: impact (Eq. 27 on one body, on a servo-held robot, at a walking biped's heel strike).
IMPACT_BOUND_PCT = 3.0
_IMPACT_WHY = (
    "declared: an impact law that budgets a step's energy loss to within 3 % of it (the paper "
    "states no accuracy; MuJoCo's near-rigid impact lasts ~2 ms and rebounds slightly where "
    "Eq. 27 is instantaneous and plastic). Upper bound only: closer agreement passes"
)


def _pct(share) -> str:
    return f"legs at most {100 * share:g} % of the mass"


CLAIMS: tuple[Claim, ...] = (
    Claim(
        key="eq2",
        claim="Eq. 2: locked inertia",
        statement="The inertia of a robot with its joints frozen is the sum of its bodies' "
        "inertias moved to one frame by the adjoint (Eq. 2), of the form of one rigid body's (Eq. 1)",
        tested="every posture of the example-robot-data robots, against pinocchio's crba and ccrba",
        criteria=(Criterion(
            "worst relative difference of Eq. 2 from pinocchio's crba and ccrba",
            "robots.worst_rel_diff", "<=", 1e-10,
            provenance="declared: Eq. 2 is an identity, so only round-off may separate two "
            "implementations (~1e-15 for ~30 summed 6x6 inertias); 1e-10 leaves five orders for "
            "conditioning",
        ),),
        anchor="robots",
        guards=(Guard("robots", ("postures_compared",),
                      "every posture of the robot catalogue was compared"),),  # fmt: skip
        context=CONTEXT["eq2"],
    ),
    Claim(
        key="impacts",
        claim="Eq. 17 / 27: impacts as momentum projections",
        statement="A rigid, plastic, instantaneous impact on the locked mechanism is the momentum "
        "projection of Eq. 27 (Eq. 17 on the full mass matrix), and so is the energy it removes",
        tested="drops of the Section V body (one rigid body) onto its foot; MuJoCo's near-rigid "
        "contact (profile near_rigid, 1 ms time constant) as the paper's rigid contact",
        criteria=(Criterion(
            "largest relative error of Eq. 27's energy loss against MuJoCo's",
            "cases.drops_section5.metrics.loss_rel_err_eq27_max", "<=", IMPACT_BOUND_PCT, "%",
            100.0, _IMPACT_WHY,
        ),),
        anchor="drops_section5",
        guards=(Guard("cases.drops_section5", ("impacts", "twist_err_rel_max"),
                      "every drop measured; the post-impact twist differs from MuJoCo's (its "
                      "rebound), so Eq. 27 is not compared with itself"),),  # fmt: skip
        context=CONTEXT["impacts"],
    ),
    Claim(
        key="theorem1",
        claim="Theorem 1: rolling without slip on a convex foot",
        statement="A rigid body rolling without slip on a convex foot over a flat floor moves by "
        "Theorem 1 (Eq. 36), its contact point by Eq. 33-34",
        tested="a 22 kg body rolling heel to toe on an ellipsoid foot with free spin; MuJoCo's "
        "near-rigid contact as the paper's rigid, slip-free contact",
        criteria=(Criterion(
            "largest distance between Theorem 1's and MuJoCo's contact trails, relative to the "
            "trail's length", "cases.heel_to_toe.metrics", "<=", 0.1, "%", 100.0,
            "declared: 0.1 % of the distance rolled, well below the tens of mm a designed trail "
            "bends (Section V); the paper states no number", derive=rd.trail_share,
        ),),
        anchor="heel_to_toe",
        guards=(
            Guard("cases.heel_to_toe",
                  ("compared_span_s", "penetration_max_um", "slip_max_mm_s",
                   "reduced_energy_drift_rel"),
                  "the roll ran its whole span; MuJoCo's contact penetrates microns and barely "
                  "slips (the paper's assumptions as simulated, and MuJoCo's own data); the "
                  "reduced model conserves energy"),
            Guard("convergence", ("trail_shrinks_along_a",),
                  "the deviation shrinks as MuJoCo's contact stiffens: it is the soft contact's"),
        ),  # fmt: skip
        context=CONTEXT["theorem1"],
    ),
    Claim(
        key="hyp2",
        claim="Hypothesis 2: joints locked through the impact",
        statement="All internal joints are locked during the impact (hypothesis 2), so that the "
        "impact is the locked inertia's (Eq. 26 = Eq. 27)",
        tested="TALOS dropped onto its right foot with its joints held by position servos, as a "
        "robot holds them; near-rigid contact; MuJoCo's impact energy is the striking foot's "
        "contact dissipation from the energy ledger, from the last state before the contact to "
        "that foot's first normal-force minimum (the servos' work kept out of it)",
        criteria=(Criterion(
            f"largest relative error of Eq. 27's loss against MuJoCo's contact dissipation "
            f"({rd.HYP2_MUJOCO_LOSS}, over the window {rd.HYP2_WINDOW}), servo-held joints",
            "cases.humanoid_drop", "<=", IMPACT_BOUND_PCT, "%", 100.0,
            "declared: the impacts row's bound, so that hypothesis 2 holds where Eq. 27 is as "
            "good on the robot as on one rigid body", derive=rd.hyp2_servo_loss_error,
        ),),
        narrower=Narrower("joints welded through the impact", Criterion(
            "largest relative error of Eq. 27's loss against MuJoCo's contact dissipation (same "
            "window), welded joints",
            "cases.humanoid_drop.metrics.contact_rel_err_eq27_max", "<=", IMPACT_BOUND_PCT, "%",
            100.0, "declared: the impacts row's bound",
        )),
        anchor="humanoid_drop",
        guards=(Guard("cases.humanoid_drop", ("impacts", "eq26_vs_eq27_max",
                                              "ledger_residual_rel_max"),
                      "every drop measured in both joint modes; Eq. 26 equals Eq. 27 on "
                      "MuJoCo's own mass matrix (the projection is computed right); the energy "
                      "ledger closes (its contact part is MuJoCo's)"),),  # fmt: skip
        context=CONTEXT["hyp2"],
    ),
    Claim(
        key="hyp5",
        claim="Hypothesis 5: legs light compared with the body",
        statement="The inertial effect of the swing leg is negligible or compensated (hypothesis "
        "5): through the step the biped is its locked inertia, at heel strike Eq. 27's",
        tested="the parametric biped walking in MuJoCo with its legs at each share of the mass "
        "the walking study runs (servo-held joints), heel strikes predicted one step ahead; "
        "MuJoCo's heel-strike energy is the striking sole's contact dissipation from the energy "
        "ledger, from the last state before the contact to that sole's first normal-force "
        "minimum (the servos' work kept out of it)",
        criteria=(Criterion(
            "Eq. 27's relative error against MuJoCo's heel-strike contact dissipation, at each "
            "leg share (the largest)", "walking.impact_energy", "<=", IMPACT_BOUND_PCT, "%", 100.0,
            "declared: the impacts row's bound: were the legs negligible, a heel strike would "
            "be one rigid body's and Eq. 27 as close as it is there",
            derive=rd.leg_share_miss, narrow=_pct,
        ),),
        anchor="walking",
        guards=(Guard("walking", ("all_leg_shares_walk", "steps_without_fall"),
                      "the biped walked at every leg share, so every share's strikes were "
                      "measured"),),  # fmt: skip
        context=CONTEXT["hyp5"],
    ),
    Claim(
        key="prediction",
        claim="Walking: the reduced model predicts the next step (vs persistence)",
        statement="The reduced model (Theorem 1 between strikes, Eq. 27 at them) predicts the "
        "motion of a locked biped ('the most straight-forward way is to use it as a model to "
        "predict the motion', Section IV-C)",
        tested="the causal one-step predictor (MuJoCo's state at heel strike k only, the "
        "controller's laws on the reduced state) on the biped's steady walk, turn, push and "
        "speed change, every step after the warm-up, six step metrics",
        criteria=(Criterion(
            "median skill against persistence (the previous same-foot step; skill = 1 - "
            "e_model / e_persistence) over the (case, metric) cells; a cell without a "
            "prediction counts as none", "walking.skill", ">", 0.0, "skill", 1.0,
            "declared: skill 0 is persistence's own score; a predictor worth running beats it "
            "in more than half of the cells", derive=rd.causal_skill_median,
        ),),
        anchor="walking",
        guards=(Guard("walking", ("causal_steps_failed", "all_cases_walk"),
                      "every walk walked and every predicted step ran"),),  # fmt: skip
        context=CONTEXT["prediction"],
    ),
    Claim(
        key="humanoid",
        claim="Real humanoids (G1, TALOS) reduced to one rolling body",
        statement="The locked inertia reduces a whole humanoid to one rigid body rolling on its "
        "stance foot and striking by Eq. 27 (the paper's analysis is for 'humanoid robots')",
        tested="Unitree G1 and TALOS walking in MuJoCo on ellipsoidal soles; at each strike the "
        "whole robot locked in its posture (Eq. 2), the causal one-step predictor",
        criteria=(
            Criterion(
                "RMS distance of the predicted contact trail from MuJoCo's, per robot",
                "g1_walking.reduced.side_by_side", "<=", 10.0, "mm",
                provenance="declared: a third of the ~30 mm outward bend a designed trail has "
                "(Fig. 2, Section V), so that the predicted trail still shows its shape",
                derive=rd.humanoid_errors("trail_rms_mm"),
            ),
            Criterion(
                "step-time error of the reduced model, per robot",
                "g1_walking.reduced.side_by_side", "<=", 10.0, "ms",
                provenance="declared: 10 ms moves G1's landing by 3.4 mm at its 0.34 m/s (2.5 % "
                "of its 0.40 s step)", derive=rd.humanoid_errors("step_time_ms"),
            ),
            Criterion(
                "Eq. 29's largest walking-direction error from the predicted rolling axes, per "
                "robot", "g1_walking.reduced.side_by_side", "<=", 2.0, "deg",
                provenance="declared: as for the biped's gait geometry",
                derive=rd.humanoid_errors("eq29_deg"),
            ),
        ),
        anchor="g1_walking",
        guards=(
            Guard("g1_walking", ("steps_without_fall", "speed"),
                  "G1 walked its steps at a walking speed in MuJoCo"),
            Guard("g1_walking", ("reduced.g1_causal_failed_steps", "reduced.g1_landing_err",
                                 "reduced.talos_steps_walked"),
                  "every G1 step was predicted, its landing error did not collapse onto the "
                  "measurement, TALOS walked"),
            Guard("g1_walking", ("talos.talos_causal_failed_steps", "talos.talos_causal_steps",
                                 "talos.talos_landing_err"),
                  "TALOS's steps were predicted and not copied from the measurement"),
        ),  # fmt: skip
        context=CONTEXT["humanoid"],
    ),
    Claim(
        key="gait",
        claim="Eq. 29-31: gait geometry",
        statement="For a symmetric gait the walking direction follows from two consecutive "
        "rolling axes (Eq. 29; Eq. 30 for outward-bending trails), the step length from the "
        "axes' crossings (Eq. 31)",
        tested="the biped's turn (the heading changes by ~20 deg, beyond the symmetric gait Eq. "
        "29 is derived for), the rolling axes of the reduced model's one-step predictions "
        "against MuJoCo's heading",
        criteria=(Criterion(
            "Eq. 29's largest heading error on the turn", "walking.tables", "<=", 2.0, "deg",
            provenance="declared: set before the turn was first run, a tenth of the 20 deg the "
            "turn turns; the paper states no number", derive=rd.turn_eq29_error,
        ),),
        anchor="walking",
        guards=(Guard("walking", ("turn_heading_range", "all_cases_walk", "causal_steps_failed"),
                      "the turn turned by 20 deg or more (else Eq. 29 is untested), every walk "
                      "walked and every predicted step ran"),),  # fmt: skip
        context=CONTEXT["gait"],
    ),
    Claim(
        key="design",
        claim="Section V: foot-shape design (d = 0 at the optimum)",
        statement="A sweep of the foot width 2r_y and initial speed |w_init| and a descent find "
        "where the contact point ends on the target after t_step = 1 s: 2r_y = 0.274 m, "
        "|w_init| = 1.22 rad/s with d = 0, for a body, gamma and beta the paper does not publish",
        tested="our documented body (G1 without its left leg), gamma and beta; MuJoCo started at "
        "the optimum, near-rigid contact without spin",
        criteria=(
            Criterion(
                "MuJoCo started at our optimum: distance of its contact point from the target "
                "after 1 s", "cases.section5_optimum.metrics.d_mujoco_mm", "<=", 1.0, "mm",
                provenance="declared: 0.4 % of the 250 mm the contact point travels; MuJoCo's "
                "soft contact rolls a slightly different foot, so the reduced model's d = 0 "
                "cannot be MuJoCo's",
            ),
            Criterion(
                "d at our optimum, reduced model", "section5.optimum.d_fast_m", "<=", 1e-9, "m",
                provenance="paper: d = 0 (Section V); 1e-9 m is zero to Newton's tolerance",
            ),
        ),
        anchor="section5",
        guards=(
            Guard("section5", ("d_reference", "optimum_inside_sweep"),
                  "the adaptive reference integrator confirms the fast path's d; the optimum is "
                  "inside the sweep box, not on its edge"),
            Guard("cases.section5_optimum",
                  ("penetration_max_um", "slip_max_mm_s", "reduced_energy_drift_rel"),
                  "MuJoCo's contact penetrates microns and barely slips; the reduced model "
                  "conserves energy"),
        ),  # fmt: skip
        context=CONTEXT["design"],
    ),
    Claim(
        key="alip_heavy_legs",
        claim="Arena: ALIP predicts the next CoM velocity better than LIP with heavy legs",
        statement="The angular-momentum LIP (ALIP, Gong & Grizzle) predicts a walker's next CoM "
        "velocity better than the LIP (Kajita et al.) when its legs are heavy: its state, the "
        "angular momentum about the contact, holds the legs' momentum that the CoM velocity "
        "of the LIP leaves out (a claim of the template literature, not of the paper)",
        tested="the arena's stored MuJoCo gait logs (no MuJoCo re-run) of the parametric biped "
        f"with legs at {100 * rd.HEAVY_LEG_SHARE:g} % of its mass or more, each case (steady, "
        "pushed), every seeded repeat; both templates predict from MuJoCo's state at heel "
        "strike k only; error of the CoM velocity just before strike k + 1, mean over the "
        "repeats and its 95 % bootstrap interval",
        criteria=(Criterion(
            "LIP's 95 % interval's low end minus ALIP's high end, next CoM velocity one step "
            "ahead, per heavy-leg case (the smallest; positive: ALIP's error below LIP's with "
            "disjoint intervals)", "arena.leaderboard", ">", 0.0, "mm/s",
            provenance="declared: the claim holds only where the leaderboard separates the "
            "two models beyond the spread of the seeded repeats; overlapping intervals do not "
            "decide it for ALIP", derive=rd.alip_lip_separation,
        ),),
        anchor="arena",
        guards=(Guard("arena", ("logs_fell", "repeats_min"),
                      "every log walked to its last strike and every case has enough seeded "
                      "repeats for an interval over them"),),  # fmt: skip
        context=CONTEXT["alip_heavy_legs"],
    ),
)


def claim(key: str) -> Claim:
    """The claim ``key`` of :data:`CLAIMS`."""
    for c in CLAIMS:
        if c.key == key:
            return c
    raise KeyError(f"no claim {key!r}; claims: {', '.join(c.key for c in CLAIMS)}")
