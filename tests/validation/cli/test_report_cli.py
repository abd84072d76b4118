"""Where ``testbed report`` writes: never over tracked files unless asked (``--snapshot``)."""

from argparse import Namespace
from pathlib import Path

import pytest

from validation.cli.report import DEFAULT_OUT, output_dir
from validation.report.readme import REPO_ROOT


def _args(**kw):
    return Namespace(**{"out": None, "only": None, "snapshot": False, **kw})


def test_the_main_job_writes_an_untracked_folder_and_leaves_the_readme():
    assert output_dir(_args()) == (DEFAULT_OUT, False)
    assert DEFAULT_OUT.parts[0] == "build"
    ignored = (REPO_ROOT / ".gitignore").read_text().splitlines()
    assert "/build/" in ignored


def test_a_partial_report_goes_beside_the_full_one():
    assert output_dir(_args(only=["robots"])) == (DEFAULT_OUT / "partial", False)
    assert output_dir(_args(only=["robots"], out="x")) == (Path("x") / "partial", False)
    assert output_dir(_args(out="x")) == (Path("x"), False)


def test_the_snapshot_is_the_committed_reports_and_the_readme_and_only_whole():
    assert output_dir(_args(snapshot=True)) == (REPO_ROOT / "reports", True)
    for bad in (_args(snapshot=True, only=["robots"]), _args(snapshot=True, out="x")):
        with pytest.raises(ValueError, match="--snapshot writes the full report"):
            output_dir(bad)


def test_the_help_lists_the_sections(capsys):
    from validation.cli import main

    with pytest.raises(SystemExit) as e:
        main(["report", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "Sections (for --only): section5" in out and "walking" in out and "--snapshot" in out


def test_each_part_states_the_parts_left_and_an_eta_from_the_last_run(tmp_path):
    """A part's start line gives its place and the ETA from the last run's part times in the
    same folder; the run stores its own part times for the next one. A planted last run (robots
    2 s, models 3 s) gives 'part 1 of 2, ETA 5 s', then 'part 2 of 2, ETA 3 s'."""
    import json

    from validation.report.build import build_report, previous_part_times

    (tmp_path / "provenance.json").write_text(
        json.dumps({"part_wall_s": {"section5": 40.0, "robots": 2.0, "models": 3.0}})
    )
    assert previous_part_times(tmp_path) == {"section5": 40.0, "robots": 2.0, "models": 3.0}
    lines: list[str] = []
    build_report(tmp_path, sections=["robots", "models"], progress=lines.append)
    starts = [ln for ln in lines if "..." in ln]
    assert "robots ... (part 1 of 2, ETA 5 s from the last run's part times)" in starts[0]
    assert "models ... (part 2 of 2, ETA 3 s from the last run's part times)" in starts[1]
    stored = previous_part_times(tmp_path)
    assert list(stored) == ["robots", "models"] and all(v > 0 for v in stored.values())
    # a part the last run did not have is counted, its time unknown
    (tmp_path / "provenance.json").write_text(json.dumps({"part_wall_s": {"robots": 2.0}}))
    lines.clear()
    build_report(tmp_path, sections=["robots", "models"], progress=lines.append)
    starts = [ln for ln in lines if "..." in ln]
    assert "(part 2 of 2, ETA 0 s from the last run's part times; this part's time unknown)" in (
        starts[1])
