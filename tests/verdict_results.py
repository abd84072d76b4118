"""A small typed run for the verdict tests (:func:`run_like_the_report`: the numbers of the
committed report's run) and the perturbations the tests apply to it, each replacing one value of
the typed results (a metric, a table cell, a check's value) and nothing else."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pandas as pd

from validation.experiments.arena.result import ArenaChecks, ArenaResult
from validation.experiments.bench import BenchChecks, BenchMethod, BenchResult, BenchTarget
from validation.experiments.convergence import ConvergenceChecks, ConvergenceResult
from validation.experiments.kinds.drops import DropsMetrics
from validation.experiments.kinds.humanoid_drop import HumanoidDropMetrics
from validation.experiments.kinds.locked_biped import LockedBipedMetrics
from validation.experiments.kinds.section5_optimum import Section5OptimumMetrics
from validation.experiments.measure.roll_compare import RollMetrics
from validation.experiments.robots import RobotsChecks, RobotsResult
from validation.experiments.section5 import DesignChecks, DesignOptimum, DesignStudy
from validation.experiments.studies.bundled import RobustnessResult
from validation.experiments.walking.humanoid_results import (
    HumanoidGait,
    HumanoidReduction,
    HumanoidWalkingChecks,
    HumanoidWalkingResult,
    ReducedChecks,
    TalosChecks,
)
from validation.experiments.walking.result_checks import WalkingChecks
from validation.experiments.walking.result_tables import WalkingTables
from validation.experiments.walking.study_result import (
    ImpactEnergy,
    WalkingGeometry,
    WalkingResult,
)
from validation.report.run_results import RunResults
from validation.results import CaseChecks, CaseResult, Check, CheckSet, Metrics, band


def stub(cls, **given):
    """A frozen result of ``cls`` with the fields ``given``, every other field None."""
    return cls(**{f.name: given.get(f.name) for f in dataclasses.fields(cls)})


def checks(cls, **given):
    """A :class:`CheckSet` of ``cls``: the checks ``given``, each other required check passing
    (0 <= 0) under its field's name, the optional ones not made."""
    fill = {
        f.name: Check(f.name, 0.0, 0.0)
        for f in dataclasses.fields(cls)
        if f.default is dataclasses.MISSING
    }
    return cls(**{**fill, **given})


def metrics(cls, **given):
    """A metrics record of ``cls``: the metrics ``given``, the others nan."""
    return cls(**{**{k: float("nan") for k in cls.units()}, **given})


def case(name: str, kind: str, m: Metrics, cs, **kw) -> CaseResult:
    return CaseResult(name=name, kind=kind, title=name, description="",
                      profile=kw.pop("profile", "near_rigid"), metrics=m,
                      checks=CaseChecks(type(m), tuple(cs)), **kw)  # fmt: skip


#: the causal predictor's skill per (case, metric), as measured (a closed-loop row beside: the
#: criterion must not read it)
SKILL = {
    "steady": {"step_time_ms": -1.35, "trail_rms_mm": -22.3, "vcom_post_mm_s": -1.80},
    "turn": {"step_time_ms": -3.07, "trail_rms_mm": -1.30, "vcom_post_mm_s": -0.31},
    "push": {"step_time_ms": 0.69, "trail_rms_mm": -0.57, "vcom_post_mm_s": 0.71},
    "speed_change": {"step_time_ms": 0.72, "trail_rms_mm": 0.46, "vcom_post_mm_s": 0.71},
}


def skill_table(skill=SKILL) -> pd.DataFrame:
    rows = [{"case": c, "predictor": "causal, push-off none, lag", "metric": m,
             "skill_same_foot": k} for c, ms in skill.items() for m, k in ms.items()]
    rows.append({"case": "steady", "predictor": "closed loop", "metric": "step_time_ms",
                 "skill_same_foot": 5.0})
    return pd.DataFrame(rows)  # fmt: skip


def side_by_side(trail=(10.5, 18.8), step_time=(9.0, 5.1), eq29=(1.7, 1.8)) -> pd.DataFrame:
    """G1's and TALOS's reduced-model errors (and the biped's) per metric."""
    rows = [("trail_rms_mm", 2.75, trail), ("step_time_ms", 1.45, step_time),
            ("vcom_post_mm_s", 12.0, (59.4, 116.0)),
            ("Eq. 29 heading error max abs (deg)", 0.1, eq29)]  # fmt: skip
    return pd.DataFrame([{"metric": m, "biped_model": b, "g1_model": g, "talos_model": t}
                         for m, b, (g, t) in rows])  # fmt: skip


def humanoid_impacts(servo_eq27_over=10.68, servo_mixed_over=3.46) -> pd.DataFrame:
    """The humanoid drop's per-impact table as the ledger measured it: welded joints, Eq. 27
    within 2.3 % of the contact's dissipation (and 1.9 % of the KE + PE drop); servo-held, Eq. 27
    over the contact's dissipation by the factor ``servo_eq27_over`` and over the KE + PE drop
    (which also holds the servos' work) by ``servo_mixed_over``; every window 3-5 ms."""
    rows = [{"joints": "weld", "contact_dissipation_J": e, "energy_lost_measured_J": e * 1.004,
             "energy_lost_eq27_J": e * 1.023, "contact_window_ms": 3.0}
            for e in (6.9, 17.2)]  # fmt: skip
    for c in (0.68, 2.0):
        eq27 = c * servo_eq27_over
        rows.append({"joints": "position", "contact_dissipation_J": c,
                     "energy_lost_measured_J": eq27 / servo_mixed_over, "energy_lost_eq27_J": eq27,
                     "contact_window_ms": 5.0})  # fmt: skip
    df = pd.DataFrame(rows)
    df["rel_err_eq27"] = df["energy_lost_eq27_J"] / df["energy_lost_measured_J"] - 1
    df["rel_err_eq27_contact"] = df["energy_lost_eq27_J"] / df["contact_dissipation_J"] - 1
    return df


def turn_geo(err29_max=3.9, heading_span=20.7) -> pd.DataFrame:
    return pd.DataFrame({"err29_deg": [0.5, -err29_max, 1.0],
                         "heading_mj_deg": [0.0, heading_span / 2, heading_span]})  # fmt: skip


#: ALIP's and LIP's next-CoM-velocity errors on the heavy-leg biped logs, (mean, 95 % interval)
#: in mm/s, as the three-seed arena measured them (steady; pushed)
ARENA_ALIP = {"steady": (305.0, 301.0, 307.0), "push": (323.0, 319.0, 325.0)}
ARENA_LIP = {"steady": (237.0, 234.0, 239.0), "push": (271.0, 268.0, 272.0)}


def arena_board(alip=None, lip=None, *, alip_failures: int = 0) -> pd.DataFrame:
    """A planted arena leaderboard: ALIP's and LIP's one-step next-CoM-velocity rows on the
    biped with legs at 30 % (steady and pushed; ``alip`` / ``lip``: ``{case: (error, ci_low,
    ci_high)}``, default as measured), and beside them rows the ALIP claim must not read: light
    legs (10 %) and a closed loop, where ALIP is far better than LIP."""
    alip, lip = {**ARENA_ALIP, **(alip or {})}, {**ARENA_LIP, **(lip or {})}
    rows = []

    def row(model, case, share, err, mode="one-step", failures=0):
        e, lo, hi = err
        rows.append({"model": model, "label": model.upper(), "robot": "biped", "case": case,
                     "leg_share": share, "metric": "vcom_next_mm_s", "unit": "mm/s",
                     "horizon": 1, "mode": mode, "predicted": True, "scored_steps": 30,
                     "failures": failures, "repeats": 3, "steps": 30 - failures, "error": e,
                     "error_ci_low": lo, "error_ci_high": hi, "skill_vs_persistence": math.nan,
                     "skill_ci_low": math.nan, "skill_ci_high": math.nan})  # fmt: skip

    for case in ("steady", "push"):
        row("alip", case, 0.3, alip[case], failures=alip_failures)
        row("lip", case, 0.3, lip[case])
    row("alip", "steady", 0.1, (10.0, 9.0, 11.0))
    row("lip", "steady", 0.1, (238.0, 235.0, 240.0))
    row("alip", "steady", 0.3, (10.0, 9.0, 11.0), mode="closed-loop")
    return pd.DataFrame(rows)


def arena_result(board=None, *, logs_fell: float = 0.0, repeats: float = 3.0) -> ArenaResult:
    """An :class:`ArenaResult` of ``board`` (default :func:`arena_board`) with its checks."""
    checks = ArenaChecks(
        logs_fell=Check("arena: logs that stopped before their last strike", logs_fell, 0.0),
        repeats_min=Check("arena: fewest seeded repeats of a (robot, case, leg share)", repeats,
                          3.0, ">="),
    )  # fmt: skip
    return ArenaResult(arena_board() if board is None else board, (), 15, Path("reports/arena"),
                       checks=checks)  # fmt: skip


def run_like_the_report() -> RunResults:
    """One typed result per part the verdicts read, with the numbers of the report's run."""
    robots = RobotsResult(
        table=pd.DataFrame({"robot": ["talos"] * 22}), worst_rel_diff=1.5e-15,
        checks=RobotsChecks(
            Check("robots: Eq. 2 vs pinocchio, worst relative difference", 1.5e-15, 1e-10),
            Check("robots: postures compared", 22.0, 20.0, ">=", "count")),
    )  # fmt: skip
    drops = case("drops_section5", "drops",
                 metrics(DropsMetrics, impacts=24.0, loss_rel_err_eq27_max=0.017,
                         loss_rel_err_eq27_mean=0.0068, twist_err_rel_max=0.2),
                 [*band("drops_section5: impacts", 24.0, 24, 24),
                  *band("drops_section5: loss_rel_err_eq27_max", 0.017, 0.004, 0.03),
                  *band("drops_section5: twist_err_rel_max", 0.2, 0.05, 0.3)])  # fmt: skip
    roll = case("heel_to_toe", "roll",
                metrics(RollMetrics, trail_max_mm=0.027, trail_length_ref_mm=266.0,
                        penetration_max_um=1.6, slip_max_mm_s=0.14,
                        reduced_energy_drift_rel=7e-13),
                [*band("heel_to_toe: trail_max_mm", 0.027, 0.005, 0.06),
                 *band("heel_to_toe: penetration_max_um", 1.6, 0.5, 5.0),
                 *band("heel_to_toe: slip_max_mm_s", 0.14, 0.04, 0.35),
                 Check("heel_to_toe: reduced_energy_drift_rel", 7e-13, 1e-9)])  # fmt: skip
    conv = ConvergenceResult(table=pd.DataFrame(), checks=checks(
        ConvergenceChecks, trail_shrinks_along_a=Check(
            "convergence: trail error shrinks along A (finest/coarsest)", 0.12, 0.5)))  # fmt: skip
    hum = case("humanoid_drop", "humanoid_drop",
               metrics(HumanoidDropMetrics, impacts=4.0, loss_rel_err_eq27_max=0.019,
                       measured_between_fraction=1.0, eq26_vs_eq27_max=1e-14,
                       contact_rel_err_eq27_max=0.023, contact_rel_err_eq27_servo_max=9.68,
                       contact_rel_err_eq17_servo_max=0.04, contact_rel_err_eq27_locked_max=0.073,
                       servo_actuator_share_max=0.76, ledger_residual_rel_max=0.0013),
               [*band("humanoid_drop: impacts", 4.0, 4, 4),
                *band("humanoid_drop: loss_rel_err_eq27_max", 0.019, 0.003, 0.04),
                Check("humanoid_drop: eq26_vs_eq27_max", 1e-14, 1e-10),
                Check("humanoid_drop: measured_between_fraction", 1.0, 1.0, ">="),
                Check("humanoid_drop: ledger_residual_rel_max", 0.0013, 0.01)],
               impacts=humanoid_impacts())  # fmt: skip
    lb = case("locked_biped", "locked_biped",
              metrics(LockedBipedMetrics, weld_vs_single_pos_mm=3.2e-12), [])
    energy = tuple(stub(ImpactEnergy, leg_mass_fraction=f, eq27_missed_share=m,
                        every_joint_locks_rel_err=e, eq27_contact_rel_err=c,
                        mujoco_contact_window_ms=w)
                   for f, m, e, c, w in ((0.01, 0.51, 0.22, -0.28, 1.9),
                                         (0.3, 0.58, 0.059, -0.24, 6.0)))  # fmt: skip
    walking = stub(
        WalkingResult, impact_energy=energy, skill=skill_table(),
        tables=stub(WalkingTables, turn_geo=turn_geo()),
        geometry=stub(WalkingGeometry, err29_max_abs_deg=0.3),
        checks=checks(
            WalkingChecks,
            turn_heading_range=Check("turn_heading_range", 20.7, 20.0, ">=", "deg"),
            causal_steps_failed=Check("causal_steps_failed", 0.0, 0.0, unit="steps"),
            all_cases_walk=Check("all_cases_walk", 1.0, 1.0, ">="),
            all_leg_shares_walk=Check("all_leg_shares_walk", 1.0, 1.0, ">="),
            steps_without_fall=Check("steps_without_fall", 30.0, 20.0, ">=", "steps"),
            step_length_eq31_vs_mujoco=Check("step_length_eq31_vs_mujoco", 3.2e-4, 0.003,
                                             unit="m")),
    )  # fmt: skip
    g1 = stub(
        HumanoidWalkingResult, steps_walked=30, gait=stub(HumanoidGait, speed_m_s=0.34),
        reduced=stub(HumanoidReduction, side_by_side=side_by_side(), talos=object(),
                     talos_steps=14, talos_stop="steps"),
        checks=checks(
            HumanoidWalkingChecks,
            steps_without_fall=Check("steps_without_fall", 30.0, 20.0, ">=", "steps"),
            speed=Check("speed", 0.34, 0.2, ">=", "m/s"),
            reduced=checks(ReducedChecks), talos=checks(TalosChecks)),
    )  # fmt: skip
    s5 = stub(DesignStudy, paper_optimum=(0.274, 1.22),
              optimum=stub(DesignOptimum, width_m=0.2289, speed_rad_s=1.309, d_fast_m=1.6e-13,
                           d_reference_m=7.9e-11),
              checks=checks(DesignChecks,
                            d_reference=Check("section5: d by the reference integrator", 7.9e-11,
                                              1e-8, unit="m")))  # fmt: skip
    s5o = case("section5_optimum", "section5_optimum",
               metrics(Section5OptimumMetrics, d_mujoco_mm=0.0196, penetration_max_um=1.6,
                       slip_max_mm_s=0.14, reduced_energy_drift_rel=3e-12),
               [*band("section5_optimum: d_mujoco_mm", 0.0196, 0.004, 0.05),
                *band("section5_optimum: penetration_max_um", 1.6, 0.4, 4.0)])  # fmt: skip
    rob = stub(RobustnessResult, family_pitches=21, family_converged=8, family_no_solution=13,
               family_solver_failed=0, family_converged_pitch_range_deg=(-28.5, -18.0),
               family_no_solution_residual_min_m=(0.0085, 0.0104, 0.125))  # fmt: skip
    method = lambda k, r: BenchMethod(key=k, label=k, wall_s=r, ratio_to_fast=r,  # noqa: E731
                                      err_no_spin_max_m=3.6e-9)  # fmt: skip
    bench = stub(
        BenchResult, grid_shape=(5, 6), grid_points=30,
        methods={"fast": method("fast", 1.0),
                 "mujoco_no_spin_implicitfast": method("mujoco_no_spin_implicitfast", 135.0)},
        targets=(BenchTarget(target="fast path >= 10x faster than no_spin implicitfast",
                             value=135.0, bound=">= 10", unit="x", met=True, kind="timing"),
                 BenchTarget(target="at equal accuracy", value=81.4, bound=">= 100", unit="x",
                             met=False, kind="timing")),
        checks=checks(BenchChecks),
    )  # fmt: skip
    return RunResults(
        robots=robots, cases={c.name: c for c in (drops, roll, hum, lb, s5o)}, convergence=conv,
        walking=walking, g1_walking=g1, section5=s5, study_section5_robustness=rob, bench=bench,
        arena=arena_result(),
    )  # fmt: skip


# ----------------------------------------------------------------------------------------------
# perturbations: one value of the typed results replaced
# ----------------------------------------------------------------------------------------------


def with_part(results: RunResults, part: str, **fields) -> RunResults:
    """``results`` with fields of part ``part`` (a field of RunResults, or a case's name)
    replaced."""
    if part in results.cases:
        new = dataclasses.replace(results.cases[part], **fields)
        return dataclasses.replace(results, cases={**results.cases, part: new})
    return dataclasses.replace(results, **{part: dataclasses.replace(getattr(results, part),
                                                                     **fields)})  # fmt: skip


def with_metric(results: RunResults, case_name: str, **values) -> RunResults:
    """Case ``case_name``'s metrics at ``values`` (its checks untouched)."""
    m = dataclasses.replace(results.cases[case_name].metrics, **values)
    return with_part(results, case_name, metrics=m)


def with_case_check(results: RunResults, case_name: str, metric: str, value: float):
    """Case ``case_name``'s check(s) of ``metric`` at ``value`` (its metric untouched)."""
    res = results.cases[case_name]
    items = tuple(dataclasses.replace(c, value=value) if c.name.endswith(": " + metric) else c
                  for c in res.checks)  # fmt: skip
    return with_part(results, case_name, checks=CaseChecks(res.checks.metrics, items))


def with_check(results: RunResults, part: str, path: str, value: float) -> RunResults:
    """The check at ``path`` (dotted: ``reduced.g1_landing_err``) of part ``part``'s check
    record at ``value``."""
    def replace(cs: CheckSet, segs):
        old = getattr(cs, segs[0])
        new = (dataclasses.replace(old, value=value) if len(segs) == 1
               else replace(old, segs[1:]))  # fmt: skip
        return dataclasses.replace(cs, **{segs[0]: new})

    res = getattr(results, part)
    return with_part(results, part, checks=replace(res.checks, path.split(".")))
