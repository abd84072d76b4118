"""The walking section's prose reads its numbers from the skill table it is given."""

import numpy as np
import pandas as pd

from validation.report.sections.walking_text import same_timing_text

PRED = "causal, push-off none, lag"


def _skill(model: float, same_timing: float, same_foot: float) -> pd.DataFrame:
    rows = [
        {"case": "push", "predictor": PRED, "metric": "vcom_post_mm_s", "model": model,
         "same_timing": same_timing, "same_foot": same_foot,
         "skill_same_timing": 1 - model / same_timing, "skill_same_foot": 1 - model / same_foot},
        {"case": "push", "predictor": "closed loop", "metric": "vcom_post_mm_s", "model": 1.0,
         "same_timing": 9.0, "same_foot": 9.0, "skill_same_timing": 0.9, "skill_same_foot": 0.9},
    ]  # fmt: skip
    return pd.DataFrame(rows)


def test_same_timing_sentence_states_the_models_and_the_baselines_errors_and_skills():
    text = same_timing_text(_skill(4.0, 8.0, 10.0), PRED)
    assert (
        "push: post-impact CoM velocity 4 against 8 (skill +0.50; against persistence +0.60)"
        in (text)
    )
    assert "+0.90" not in text  # the closed loop's row is another predictor's
    # the model losing to the same-timing baseline while beating persistence reads as such
    text = same_timing_text(_skill(6.0, 4.0, 10.0), PRED)
    assert "(skill -0.50; against persistence +0.40)" in text


def test_same_timing_sentence_is_absent_without_the_baseline():
    sk = _skill(4.0, 8.0, 10.0).drop(columns=["same_timing", "skill_same_timing"])
    assert same_timing_text(sk, PRED) == ""
    sk = _skill(4.0, np.nan, 10.0)
    assert same_timing_text(sk, PRED) == ""


def test_window_sentence_reads_each_declared_window_of_the_table():
    from validation.report.sections.walking_text import window_text

    rows = [
        {"case": "push", "window": w, "predictor": PRED, "metric": "step_time_ms", "steps": n,
         "skill_same_foot": k}
        for w, n, k in (("before the push", 4, -0.5), ("2 s after the push", 3, 0.25),
                        ("from 2 s after", 0, np.nan))
    ]  # fmt: skip
    rows.append({**rows[0], "predictor": "closed loop", "skill_same_foot": 0.99})
    text = window_text(pd.DataFrame(rows), PRED)
    assert (
        "push: before the push -0.50 (4 steps), 2 s after the push +0.25 (3 steps), "
        "from 2 s after no compared step" in text
    )
    assert "+0.99" not in text
    assert window_text(None, PRED) == "" and window_text(pd.DataFrame(rows[:1]), PRED) == ""


def _attribution(own: float, **parts: float) -> pd.DataFrame:
    names = {
        "momentum": "closed loop, momentum from MuJoCo",
        "stance": "closed loop, new stance leg from MuJoCo",
        "swing": "closed loop, new swing leg from MuJoCo",
    }
    rows = [{"state at strike k+1": "closed loop", "step_time_err_ms": own}]
    rows += [{"state at strike k+1": names[k], "step_time_err_ms": v} for k, v in parts.items()]
    return pd.DataFrame(rows)


def test_attribution_sentence_names_the_part_that_removes_the_error():
    from validation.report.sections.walking_text import attribution_text

    text = attribution_text(_attribution(-50.0, momentum=-55.0, stance=-4.0, swing=-50.0), 3)
    assert "closed loop's own state gives -50.0 ms" in text
    assert "the massless, perfectly tracked swing foot" in text and "removes 92%" in text
    # the momentum removing it instead moves the sentence to the momentum
    text = attribution_text(_attribution(-50.0, momentum=-2.0, stance=-45.0, swing=-50.0), 3)
    assert "the locked body's momentum carried through Eq. 27" in text
    assert "massless" not in text.split("The assumption")[-1]
    # no part removing half of the error says so
    text = attribution_text(_attribution(-50.0, momentum=-40.0, stance=-30.0), 3)
    assert "No single part removes half of the error" in text
    assert attribution_text(pd.DataFrame(), 3) == ""


def test_losing_margin_and_closed_loop_wins_read_the_skill_table():
    from validation.report.sections.walking_text import closed_loop_wins_text, losing_margin_text

    rows = [
        {"case": "steady", "predictor": PRED, "metric": "landing_mm", "model": 52.0,
         "same_foot": 1.0, "skill_same_foot": -51.0},
        {"case": "push", "predictor": PRED, "metric": "landing_mm", "model": 10.0,
         "same_foot": 20.0, "skill_same_foot": 0.5},
        {"case": "push", "predictor": "closed loop", "metric": "landing_mm", "model": 10.0,
         "same_foot": 20.0, "skill_same_foot": 0.5},
        {"case": "steady", "predictor": "closed loop", "metric": "landing_mm", "model": 30.0,
         "same_foot": 2.0, "skill_same_foot": -14.0},
    ]  # fmt: skip
    sk = pd.DataFrame(rows)
    text = losing_margin_text(sk, PRED)
    assert "steady: landing point 52 mm against 1 (52.0x)" in text
    assert "push:" not in text  # the model beats persistence there
    assert "wins 1 of 2 (case, metric) cells: push/landing_mm" in closed_loop_wins_text(sk)
    sk.loc[2, "skill_same_foot"] = -0.1
    assert "wins 0 of 2 (case, metric) cells;" in closed_loop_wins_text(sk)
    assert losing_margin_text(sk[sk["case"] == "push"], PRED) == ""
