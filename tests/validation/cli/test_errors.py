"""Bad input gets a clean error: through the command line, every bad input ends with
``testbed CMD: error: ...`` naming the file, field or option, the value and what
was expected, exit status 2 and no traceback; output paths are checked before any computing; runs
over a memory or step budget are refused up front, with the numbers."""

from __future__ import annotations

import tomllib

import pytest

import reduced_model.case as case_mod
from validation.cli import main
from validation.experiments.cases import CASES_DIR

HEEL = CASES_DIR / "heel_to_toe.toml"


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    return repr(float(value)) if isinstance(value, float) else str(value)


def _dump(d: dict, prefix: str = "") -> str:
    """A minimal TOML writer for case tables (nested tables as [a.b])."""
    lines, subs = [], []
    for k, v in d.items():
        if isinstance(v, dict) and not (prefix == "tolerances" or k in ("posture",)):
            subs.append((k, v))
        else:
            lines.append(f"{k} = {_toml(v)}")
    out = "\n".join(lines) + "\n"
    for k, v in subs:
        name = f"{prefix}.{k}" if prefix else k
        out += f"\n[{name}]\n" + _dump(v, name)
    return out


def _heel_file(tmp_path, edit, name="bad.toml"):
    with HEEL.open("rb") as fh:
        d = tomllib.load(fh)
    edit(d)
    p = tmp_path / name
    p.write_text(_dump(d))
    return p


def _cli(argv, capsys) -> tuple[int, str]:
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return rc, err


def _set(table, **kw):
    return lambda d: d[table].update(**kw)


#: (id, edit of heel_to_toe, command, substrings the error must contain)
BAD_CASES = [
    (
        "sample_dt_1e-12",
        _set("run", sample_dt=1e-12),
        "roll",
        ["run.sample_dt = 1e-12", "6e+11 samples", "memory budget"],
    ),
    (
        "duration_1e7",
        _set("run", duration=1e7),
        "roll",
        ["run.duration = 1e+07", "samples", "memory budget"],
    ),
    ("mass_1e300", _set("body", mass=1e300), "roll", ["'body.mass'", "1e+300", "kg"]),
    (
        "quaternion_times_10",
        _set("initial", orientation=[9.9144486, -0.2181488, -1.2371974, -0.3]),
        "roll",
        ["'initial.orientation'", "unit quaternion", "|q| = 9.99"],
    ),
    (
        "foot_quaternion_times_10",
        lambda d: d["feet"]["right"].update(orientation=[10.0, 0.0, 0.0, 0.0]),
        "roll",
        ["'feet.right.orientation'", "unit quaternion"],
    ),
    ("max_lean_200", _set("run", max_lean_deg=200.0), "roll", ["'run.max_lean_deg'", "200"]),
    ("rtol_10", _set("run", rtol=10.0), "roll", ["'run.rtol'", "got 10"]),
    ("gravity_1e6", _set("run", gravity=1e6), "roll", ["'run.gravity'", "1e+06"]),
    (
        "tolerance_min_above_max",
        lambda d: d["tolerances"].update(trail_max_mm={"min": 1.0, "max": 0.5}),
        "validate",
        ["'tolerances.trail_max_mm'", "min = 1 > max = 0.5"],
    ),
    (
        "contact_below_floor",
        _set("initial", contact=[0.0, 0.0, -0.01]),
        "roll",
        ["'initial.contact'", "penetrates"],
    ),
    (
        "position_floating",
        lambda d: (d["initial"].pop("contact"), d["initial"].update(position=[0.0, 0.0, 0.3])),
        "roll",
        ["'initial.position'", "floats above"],
    ),
    (
        "w_z_without_spin",
        _set("run", spin="no_spin"),
        "roll",
        ["'initial.angular_velocity'", "w_z = 0.25"],
    ),
    (
        "friction_violated_at_start",
        _set("run", friction=0.01),
        "roll",
        ["'run.friction'", "friction_cone_exceeded"],
    ),
    (
        "lean_violated_at_start",
        _set("run", max_lean_deg=1.0),
        "roll",
        ["'run.max_lean_deg'", "lean_limit"],
    ),
    (
        "sample_dt_not_whole_steps",
        _set("run", sample_dt=0.00123),
        "validate",
        ["run.sample_dt = 0.00123", "whole number of MuJoCo steps"],
    ),
]


@pytest.mark.parametrize(
    "edit,command,expect", [b[1:] for b in BAD_CASES], ids=[b[0] for b in BAD_CASES]
)
def test_bad_case_input_is_a_clean_error(tmp_path, capsys, edit, command, expect):
    path = _heel_file(tmp_path, edit)
    rc, err = _cli([command, path], capsys)
    assert rc == 2, err
    assert err.startswith(f"testbed {command}: error: "), err
    assert str(path) in err, err
    for s in expect:
        assert s in err, (s, err)


def test_the_toml_writer_round_trips(tmp_path):
    path = _heel_file(tmp_path, lambda d: None)
    with HEEL.open("rb") as fh:
        assert tomllib.loads(path.read_text()) == tomllib.load(fh)


@pytest.mark.parametrize("method", ["auto", "compiled"])
def test_near_flat_foot_stops_on_its_step_budget(tmp_path, capsys, monkeypatch, method):
    """A foot semi-axis of 1e-7 m: DOP853's step collapses; the run stops on the right-hand-side
    budget with the reason (the default budget, 2e5 evaluations, takes ~40 s: lowered here),
    counted by SciPy's path's callback or by the compiled kernel (``run.method``)."""
    monkeypatch.setattr(case_mod, "RHS_BUDGET", 3000)
    path = _heel_file(
        tmp_path,
        lambda d: (
            d["feet"]["right"].update(semi_axes=[0.15, 0.137, 1e-7], center=[0, 0, 1e-7]),
            d["run"].update(method=method),
        ),
    )
    rc, err = _cli(["roll", path], capsys)
    assert rc == 2
    assert "rhs_budget" in err and "3000 evaluations" in err and "TESTBED_RHS_BUDGET" in err


def test_roll_on_a_directory(tmp_path, capsys):
    rc, err = _cli(["roll", tmp_path], capsys)
    assert rc == 2 and str(tmp_path) in err and "is a directory" in err


def test_non_utf8_file_is_named(tmp_path, capsys):
    p = tmp_path / "latin1.toml"
    p.write_bytes('name = "h\xe9el"\n'.encode("latin-1"))
    rc, err = _cli(["roll", p], capsys)
    assert rc == 2 and str(p) in err and "not UTF-8" in err


def test_roll_of_a_non_rolling_case(capsys):
    rc, err = _cli(["roll", "locked_biped"], capsys)
    assert rc == 2
    assert "not a rolling case" in err and "'locked_biped'" in err and "heel_to_toe" in err
    assert "missing field" not in err


def _never_run(*a, **kw):
    raise AssertionError("computing started before the output path was checked")


@pytest.mark.parametrize("where", ["existing_file", "under_a_file", "not_permitted"])
@pytest.mark.parametrize("command", ["roll", "validate"])
def test_output_paths_are_checked_before_computing(tmp_path, capsys, monkeypatch, where, command):
    import validation.experiments.kinds as kinds

    monkeypatch.setattr(case_mod, "simulate", _never_run)
    monkeypatch.setattr(kinds, "run_case", _never_run)
    f = tmp_path / "a_file"
    f.write_text("x")
    out = {"existing_file": f, "under_a_file": f / "sub", "not_permitted": "/sys/testbed_out"}[
        where
    ]
    option = "--out" if command == "roll" else "--figures"
    rc, err = _cli([command, "heel_to_toe", option, out], capsys)
    assert rc == 2, err
    assert f"{option} '{out}'" in err, err
    assert "expected a" in err


def test_debug_env_reraises(tmp_path, monkeypatch):
    monkeypatch.setenv("TESTBED_DEBUG", "1")
    with pytest.raises(ValueError, match="is a directory"):
        main(["roll", str(tmp_path)])


def test_sample_budget_message_has_the_numbers():
    with pytest.raises(ValueError, match=r"1e\+09 samples would take ~3.81e\+03 GiB"):
        case_mod.check_sample_budget(1e9, "a run")
    case_mod.check_sample_budget(1000, "a run")  # within budget


# ---- design and walk inputs -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("gamma", "expect"),
    [
        (("nan", "nan"), "--gamma must be two finite angles"),
        (("inf", "0"), "--gamma must be two finite angles"),
        (("80", "0"), "--gamma 80 0 tilts the body 80.0 deg"),
        (("0", "-85"), "--gamma 0 -85 tilts the body 85.0 deg"),
    ],
)
def test_design_gamma_is_checked_before_computing(tmp_path, capsys, monkeypatch, gamma, expect):
    import validation.experiments.section5 as s5

    monkeypatch.setattr(s5, "run_design_study", _never_run)
    rc, err = _cli(["design", "--gamma", *gamma, "--out", tmp_path], capsys)
    assert rc == 2, err
    assert expect in err, err


def test_design_upright_start_is_a_clean_error(tmp_path, capsys):
    # gamma 0 0: an upright body at Section V's speeds rolls off the foot everywhere in the sweep.
    rc, err = _cli(
        ["design", "--gamma", "0", "0", "--grid", "3", "3", "--no-reproduce", "--out", tmp_path],
        capsys,
    )
    assert rc == 2, err
    assert "no grid point stays on the usable foot surface" in err, err


@pytest.mark.parametrize(
    ("argv", "expect"),
    [
        (["--steps", "100000000"], "--warmup + --steps must be <= 2000 steps"),
        (["--steps", "1", "--warmup", "1"], "--steps must be >= 3"),
        (["--steps", "5", "--warmup", "0"], "--warmup must be >= 1, got 0"),
    ],
)
def test_walk_steps_are_bounded(tmp_path, capsys, monkeypatch, argv, expect):
    import mujoco_models.walkers.run as mw

    monkeypatch.setattr(mw, "walk", _never_run)
    rc, err = _cli(["walk", *argv, "--out", tmp_path], capsys)
    assert rc == 2, err
    assert expect in err, err


def test_walk_that_falls_early_says_when_and_why_and_writes_what_it_has(tmp_path, capsys):
    import json

    # A 3 kN shove at 0.3 s topples the walker before its first completed step.
    rc = main(
        ["walk", "--steps", "4", "--warmup", "1", "--push", "3000", "0", "0", "--push-at", "0.3"]
        + ["--out", str(tmp_path), "--json"]
    )
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    assert rc == 1, out.err
    summ = json.loads(out.out)
    assert summ["fell"] is True
    assert summ["stop_reason"].startswith("fall:")
    assert 0.3 < summ["t_stop_s"] < 2.0
    assert "not compared" in summ["reduced_model"]["status"]
    assert json.loads((tmp_path / "walk_summary.json").read_text()) == summ
    traj = (tmp_path / "walk_trajectory.csv").read_text().splitlines()
    assert traj[0].startswith("t_s,") and len(traj) > 100
    assert (tmp_path / "walk_mujoco_steps.csv").exists()


@pytest.mark.parametrize(
    "argv",
    [["validate", "nosuch", "--json"], ["walk", "--speed", "nan", "--json"],
     ["arena", "--model", "nosuch.module:Nope", "--json"]],
)  # fmt: skip
def test_under_json_an_error_is_json_on_stdout_as_well(argv, capsys):
    """With ``--json`` the refusal is also a JSON object on stdout (the error, the command, the
    exit status), so a reader of the JSON sees it; stderr keeps the one-line message."""
    import json as _json

    assert main(argv) == 2
    cap = capsys.readouterr()
    rec = _json.loads(cap.out)
    assert rec["command"] == argv[0] and rec["exit_status"] == 2 and rec["error"]
    assert f"testbed {argv[0]}: error: " in cap.err and "Traceback" not in cap.err
