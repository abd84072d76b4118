"""The report's arena reads its stored leaderboard while the logs, the scoring code and the models
are those it was computed from, and scores again when one of them changed."""

import json
import shutil

import pandas as pd

from reduced_model.models.registry import get_model
from validation.experiments.arena import result as R
from validation.experiments.arena.logs import BUNDLED_DIR

FAST = ("persistence", "previous", "lip", "alip")


def _dataset(tmp_path, seeds=(0, 1, 2)):
    man = json.loads((BUNDLED_DIR / "manifest.json").read_text())
    keep = [e for e in man["logs"] if e["log_id"].startswith("biped_30pct_steady_s")
            and e["seed"] in seeds]  # fmt: skip
    assert len(keep) == len(seeds)
    for e in keep:
        shutil.copy(BUNDLED_DIR / e["file"], tmp_path / e["file"])
    (tmp_path / "manifest.json").write_text(json.dumps({**man, "logs": keep}))
    return tmp_path


def test_the_leaderboard_is_stored_and_read_back_until_its_inputs_change(tmp_path, monkeypatch):
    folder = _dataset(tmp_path)
    models = {n: get_model(n) for n in FAST}
    monkeypatch.setattr(R, "registered_models", lambda: models)
    # one closed-loop step: what is stored and when it is scored again does not depend on it
    monkeypatch.setattr(R, "REPORT_HORIZON", 1)
    calls = []
    real = R.run_arena

    def counted(*a, **kw):
        calls.append(1)
        return real(*a, **kw)

    monkeypatch.setattr(R, "run_arena", counted)
    first = R.run_report_arena(folder)
    assert len(calls) == 1 and (folder / R.STORED_NAME).exists()
    again = R.run_report_arena(folder)
    assert len(calls) == 1  # read back, not scored
    pd.testing.assert_frame_equal(again.leaderboard, first.leaderboard)
    assert again.claims == first.claims and again.logs == first.logs == 3
    # another model set, then other logs: scored again
    monkeypatch.setattr(R, "registered_models", lambda: {n: models[n] for n in FAST[:3]})
    R.run_report_arena(folder)
    assert len(calls) == 2
    (folder / "manifest.json").write_text((folder / "manifest.json").read_text() + "\n")
    R.run_report_arena(folder)
    assert len(calls) == 3
    # the scoring code's hash is part of the key
    monkeypatch.setattr("validation.experiments.studies.table.code_hash", lambda: "edited")
    R.run_report_arena(folder)
    assert len(calls) == 4
    # so is the closed loops' horizon
    monkeypatch.setattr(R, "REPORT_HORIZON", R.REPORT_HORIZON + 1)
    R.run_report_arena(folder)
    assert len(calls) == 5
