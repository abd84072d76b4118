"""``testbed walk`` on the parametric biped, end to end: one run of the command serves every test
of the module (a walk, its reduced-model predictions, the locked re-runs of the impact ledger and
the closed loop take ~20 s, so they are run once).

The run: 2 warm-up + 3 compared steps (3 is the fewest the command compares; strike 1, in the
warm-up, has no Eq. 27 prediction; 5 strikes, not a multiple of the progress interval of 2, show a
write between strikes and one at the last), a turn from 0.5 s and a 20 N lateral push at 1.0 s
(both inside the ~2.1 s walked), the torso's CoM 2 cm above the hips, in the printed (not
``--json``) mode so that the progress lines are on stderr; the JSON summary is read from
``walk_summary.json``, which holds what ``--json`` prints. Every write of the step table is
recorded.
"""

from __future__ import annotations

import contextlib
import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import validation.cli.walk as walk_cli
from validation.cli import main
from validation.experiments.walking.skill import METRICS

WARMUP, STEPS = 2, 3
N = WARMUP + STEPS  # heel strikes after the start
#: progress every this many strikes; N is not a multiple, so the last strike's write is its own
PROGRESS_EVERY = 2
TURN_START_S, PUSH_AT_S, PUSH_DURATION_S = 0.5, 1.0, 0.1


@dataclass
class WalkCommand:
    """What one ``testbed walk`` left: exit status, stdout, stderr, its folder, the parsed
    ``walk_summary.json`` and the row counts of every write of ``walk_mujoco_steps.csv``."""

    rc: int
    out: str
    err: str
    folder: Path
    summary: dict
    step_table_writes: list[int]


@pytest.fixture(scope="module")
def walked(tmp_path_factory) -> WalkCommand:
    folder = tmp_path_factory.mktemp("walk")
    writes: list[int] = []
    real_to_csv = pd.DataFrame.to_csv

    def to_csv_spy(self, path, *a, **k):
        if str(path).endswith("walk_mujoco_steps.csv"):
            writes.append(len(self))
        return real_to_csv(self, path, *a, **k)

    argv = [
        "walk", "--steps", str(STEPS), "--warmup", str(WARMUP), "--out", str(folder),
        "--turn-rate", "2", "--turn-start", str(TURN_START_S), "--push", "0", "20", "0",
        "--push-at", str(PUSH_AT_S), "--push-duration", str(PUSH_DURATION_S),
        "--torso-com-height", "0.02",
    ]  # fmt: skip
    out, err = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(walk_cli, "PROGRESS_EVERY", PROGRESS_EVERY)
        mp.setattr(pd.DataFrame, "to_csv", to_csv_spy)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main(argv)
    path = folder / "walk_summary.json"
    summary = json.loads(path.read_text()) if path.exists() else {}
    return WalkCommand(rc, out.getvalue(), err.getvalue(), folder, summary, writes)


def test_walk_completes_with_its_push_and_turn_inside_the_walk(walked):
    assert walked.rc == 0, walked.err
    assert "Traceback" not in walked.err
    # the push (and the turn before it) happen before the walk ends, so the scores below are
    # those of a disturbed walk
    assert walked.summary["simulated_s"] > PUSH_AT_S + PUSH_DURATION_S > TURN_START_S


def test_walk_prints_its_stop_and_writes_the_step_tables(walked):
    assert walked.rc == 0, walked.err
    assert "stopped: steps" in walked.out
    for f in (
        "walk_mujoco_steps.csv",
        "walk_trajectory.csv",
        "walk_reduced_one_step_plain.csv",
        "walk_reduced_one_step_compensated.csv",
        "walk_reduced_free_plain.csv",
        "walk_geometry.csv",
    ):
        assert (walked.folder / f).exists(), f


def test_walk_writes_progress_and_the_step_table_as_it_goes(walked):
    assert walked.rc == 0, walked.err
    at = [k for k in range(1, N + 1) if k % PROGRESS_EVERY == 0 or k == N]
    for k in at:
        assert f".. step {k}/{N}" in walked.err, walked.err
    # written at those heel strikes (that many completed steps) and once more at the end
    assert walked.step_table_writes == [*at, N]
    text = (walked.folder / "walk_summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text


def test_walk_reports_skill_and_the_closed_loop(walked):
    assert walked.rc == 0, walked.err
    rows = walked.summary["prediction_skill"]
    assert {r["metric"] for r in rows} == set(METRICS)
    assert all("skill_same_foot" in r and "skill_previous" in r and "skill_mean" in r for r in rows)
    assert (walked.folder / "walk_skill.csv").exists()
    assert {"closed loop", "causal, push-off none, lag"} <= {r["predictor"] for r in rows}
    cl = walked.summary["closed_loop"]
    assert len(cl["per_step"]) == cl["steps"] and set(cl["bands"]) >= {"step_time_ms"}
    assert (walked.folder / "walk_closed_loop.csv").exists()


def test_walk_summary_carries_the_ledger_per_strike(walked):
    assert walked.rc == 0, walked.err
    led = walked.summary["impact_ledger"]
    # every heel strike after the start; the walk ends at the last, so its ledger is cut short
    # and it is listed apart
    assert [s["step"] for s in led["strikes"]] == list(range(1, N))
    assert led["strikes_cut_short"]["steps"] == [N]
    predicted = set(pd.read_csv(walked.folder / "walk_reduced_one_step_plain.csv")["step"])
    # both kinds of strike below: predicted ones and the warm-up's, not predicted
    assert predicted and {s["step"] for s in led["strikes"]} - predicted
    for s in led["strikes"]:
        assert {"servo", "locked"} <= set(s)
        for run in ("servo", "locked"):
            names = [w["window"] for w in s[run]]
            assert names == ["1 ms", "3 ms", "5 ms", "10 ms", "force_min"]
            for w in s[run]:
                if w["window_ms"] is None:  # only a force minimum the ledger lacks, said so
                    assert w["window"] == "force_min" and "no minimum" in w["note"]
                    continue
                assert 0 < w["window_ms"] <= 15.0
                if w["window"] != "force_min":
                    assert w["window_ms"] == pytest.approx(float(w["window"].split()[0]))
                assert {"loss_J", "contact_dissipated_J", "actuators_J", "other_work_J",
                        "gravity_work_J", "residual_J"} <= set(w)  # fmt: skip
        assert (s.get("energy_lost_eq27_J") is not None) == (s["step"] in predicted)
    # the means after the warm-up, against the strikes' own numbers
    mean = {(m["run"], m["window"]): m for m in led["mean_after_warmup"]}
    c3 = [next(w for w in s["servo"] if w["window"] == "3 ms")["contact_dissipated_J"]
          for s in led["strikes"] if s["step"] >= WARMUP]  # fmt: skip
    assert len(c3) == N - WARMUP
    assert mean[("servo", "3 ms")]["contact_dissipated_J"] == pytest.approx(np.mean(c3))
    assert (walked.folder / "walk_impact_ledger.csv").exists()
