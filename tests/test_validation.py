"""Validation harness: every bundled case within its regression bounds, perturbations of the
reduced model caught, bad case files rejected with the field named, CLI and report."""

from __future__ import annotations

import json
import tomllib
from typing import Literal

import numpy as np
import pytest

from reduced_model.case import CaseError
from validation.cases import (
    load_validation_case,
    parse_validation_case,
    resolve_case_path,
    validation_case_paths,
)
from validation.cli import main
from validation.kinds import run_case

CASES = sorted(validation_case_paths())


def test_the_six_case_kinds_are_bundled():
    kinds = {load_validation_case(n).kind for n in CASES}
    assert kinds == {
        "roll",
        "section5_optimum",
        "drops",
        "locked_biped",
        "rocking",
        "humanoid_drop",
    }


@pytest.mark.parametrize("name", CASES)
def test_case_within_regression_bounds(name):
    case = load_validation_case(name)
    assert case.bounds, f"case {name} carries no tolerances"
    sec = run_case(case)
    failed = [(c.name, c.value, c.kind, c.bound) for c in sec.checks if not c.passed]
    assert not failed, failed
    assert len(sec.checks) == len(case.bounds)


def test_harness_is_deterministic():
    case = load_validation_case("drops_section5")
    a = run_case(case).summary["metrics"]
    b = run_case(case).summary["metrics"]
    assert a == b


def test_harness_catches_a_dropped_term_of_C(monkeypatch):
    """Dropping the gyroscopic term ad_{Xw}^T I X of Eq. 36's C makes the reduced trail leave
    MuJoCo's; the heel-to-toe case fails its bounds."""
    import reduced_model.rolling as rolling

    monkeypatch.setattr(rolling, "_ad_matrix", lambda T: np.zeros(T.shape[:-1] + (6, 6)))
    sec = run_case(load_validation_case("heel_to_toe"))
    failed = {c.name.split(": ")[1] for c in sec.checks if not c.passed}
    assert {"trail_max_mm", "orientation_max_mrad"} <= failed, failed


def test_harness_catches_inertia_in_the_wrong_frame(monkeypatch):
    """Using the inertia about the CoM as if it were about the body origin (a frame mistake in
    Eq. 2's change of frame) is caught by the rocking case. (MuJoCo keeps the right inertia: it is
    built from mass, CoM and J_com, not from this property.)"""
    from reduced_model.body import RigidBody
    from reduced_model.inertia import spatial_inertia

    monkeypatch.setattr(
        RigidBody,
        "inertia",
        property(lambda self: spatial_inertia(self.mass, np.zeros(3), self.J_com)),
    )
    sec = run_case(load_validation_case("rocking_biped"))
    failed = {c.name.split(": ")[1] for c in sec.checks if not c.passed}
    assert failed, "the wrong-frame inertia went unnoticed"


def _data(name):
    with resolve_case_path(name).open("rb") as fh:
        return tomllib.load(fh)


@pytest.mark.parametrize(
    "case,edit,match",
    [
        (
            "drops_section5",
            lambda d: d["validation"].pop("kind"),
            "missing field 'validation.kind'",
        ),
        (
            "drops_section5",
            lambda d: d["validation"].update(kind="bounce"),
            "'validation.kind' is 'bounce'; expected one of",
        ),
        (
            "drops_section5",
            lambda d: d["mujoco"].update(profile="stiff"),
            "'mujoco.profile' is 'stiff'; expected one of",
        ),
        (
            "humanoid_drop",
            lambda d: d["validation"].update(robot="asimo"),
            "'validation.robot' is 'asimo'; expected one of",
        ),
        (
            "drops_section5",
            lambda d: d["validation"].update(gap_mm=-1.0),
            "'validation.gap_mm' must be > 0",
        ),
        (
            "drops_section5",
            lambda d: d["validation"].update(down_speed_range=[1.0, 0.2]),
            "'validation.down_speed_range' must be a range",
        ),
        (
            "drops_section5",
            lambda d: d["validation"].update(count=0),
            "'validation.count' must be >= 1",
        ),
        (
            "drops_section5",
            lambda d: d["tolerances"].update(trail_max_mm=1.0),
            "unknown metric 'trail_max_mm' in \\[tolerances\\] for kind 'drops'",
        ),
        ("heel_to_toe", lambda d: d["body"].pop("mass"), "missing field 'body.mass'"),
        (
            "heel_to_toe",
            lambda d: d["feet"]["right"].update(semi_axes=[0.1, -0.1, 0.02]),
            "semi_axes must all be > 0",
        ),
        (
            "rocking_biped",
            lambda d: d["validation"].update(typo=1),
            r"unknown field\(s\) \['typo'\]",
        ),
    ],
)
def test_bad_validation_case_names_the_field(case, edit, match):
    d = _data(case)
    edit(d)
    with pytest.raises(CaseError, match=match):
        parse_validation_case(d, "bad.toml")


def test_cli_validate(capsys):
    assert main(["validate", "drops_section5", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out[0]["case"] == "drops_section5"
    assert all(c["passed"] for c in out[0]["checks"])
    assert main(["validate"]) == 2
    assert "bundled validation cases" in capsys.readouterr().err


def test_report_writes_markdown_html_and_provenance(tmp_path):
    from validation.report.build import build_report

    res = build_report(tmp_path, sections={"robots", "locked_biped"})
    assert res["failed"] == []
    md = (tmp_path / "summary.md").read_text()
    assert "git revision" in md and "mujoco 4." in md
    assert "Locked inertia of real robots" in md and "talos" in md
    assert "![" in md and (tmp_path / "figures" / "locked_biped.png").exists()
    page = (tmp_path / "index.html").read_text()
    assert "<table" in page and "locked_biped.png" in page
    prov = json.loads((tmp_path / "provenance.json").read_text())
    assert prov["packages"]["mujoco"].startswith("4.")


# ----------------------------------------------------------------------------------------------
# the kind registry: one module per kind, the case-file schema derived from its dataclass
# ----------------------------------------------------------------------------------------------

UNIT_SUFFIXES = {
    "_mm": "mm",
    "_mrad": "mrad",
    "_rad_s": "rad/s",
    "_mJ": "mJ",
    "_mm_s": "mm/s",
    "_um": "um",
    "_m": "m",
    "_ms": "ms",
}


def test_every_kind_module_registers_one_kind_with_typed_params_and_units():
    import dataclasses
    import pkgutil

    import validation.kinds as kinds

    modules = {
        f"validation.kinds.{m.name}"
        for m in pkgutil.iter_modules(kinds.__path__)
        if not m.name.startswith("_")
    }
    assert {k.module for k in kinds.KINDS.values()} == modules
    assert len(kinds.KINDS) == len(modules)
    for name, kind in kinds.KINDS.items():
        assert kind.name == name
        assert dataclasses.is_dataclass(kind.params)
        assert kind.params.__dataclass_params__.frozen, name
        assert kind.metrics and all(isinstance(u, str) and u for u in kind.metrics.values())
        for metric, unit in kind.metrics.items():
            # the longest unit suffix of the name is the declared unit
            suffix = max((s for s in UNIT_SUFFIXES if metric.endswith(s)), key=len, default=None)
            if suffix is not None and unit not in ("1", "count"):
                assert UNIT_SUFFIXES[suffix] == unit, (name, metric, unit)


def test_case_params_are_the_kinds_dataclass():
    from validation.kinds import KINDS

    for n in CASES:
        case = load_validation_case(n)
        assert isinstance(case.params, KINDS[case.kind].params)
    rock = load_validation_case("rocking_biped").params
    assert rock.tilt_rad == 0.05 and rock.foot_semi_axes == (0.25, 0.06, 0.03)
    assert load_validation_case("drops_section5").params.width_m is None  # the default


def test_a_new_kind_gets_its_schema_from_its_dataclass(monkeypatch):
    """A kind registered from one dataclass: defaults, types, choices and constraints are read
    from its fields, with the same error wording as the bundled kinds."""
    from dataclasses import dataclass

    import validation.kinds as kinds
    from validation.kinds import param, register

    monkeypatch.setattr(kinds, "KINDS", dict(kinds.KINDS))

    @dataclass(frozen=True, kw_only=True)
    class SpinParams:
        rate: float = param(positive=True)  # required
        mode: Literal["up", "down"] = param("up")
        span: tuple[float, float] = param((0.1, 0.2), positive=True, increasing=True)
        repeat: int = param(3, nonnegative=True)
        verbose: bool = param(False)

    @register("spin_test", params=SpinParams, metrics={"spin_err_mm": "mm"})
    def run(case, fig_dir=None, progress=None):
        raise AssertionError("not run")

    base = {"name": "s", "validation": {"kind": "spin_test", "rate": 2}}
    case = parse_validation_case(base, "s.toml")
    assert case.params == SpinParams(rate=2.0)
    assert isinstance(case.params.rate, float)
    bad = [
        ({"rate": None}, "missing field 'validation.rate'"),
        ({"rate": -1.0}, "'validation.rate' must be > 0"),
        (
            {"mode": "sideways"},
            "'validation.mode' is 'sideways'; expected one of \\['up', 'down'\\]",
        ),
        ({"span": [0.3, 0.2]}, "'validation.span' must be a range"),
        ({"span": [-0.3, 0.2]}, "'validation.span' must be positive"),
        ({"repeat": -1}, "'validation.repeat' must be >= 0"),
        ({"verbose": 1}, "'validation.verbose' must be true or false"),
    ]
    for edit, match in bad:
        v = {**base["validation"], **edit}
        v = {k: x for k, x in v.items() if x is not None}
        with pytest.raises(CaseError, match=match):
            parse_validation_case({"name": "s", "validation": v}, "s.toml")
    with pytest.raises(CaseError, match="known metrics: \\['spin_err_mm'\\]"):
        parse_validation_case({**base, "tolerances": {"trail_max_mm": 1.0}}, "s.toml")


def test_kinds_and_their_figures_do_not_use_pyplot():
    """Figures are drawn on matplotlib.figure.Figure: importing every kind, the convergence study
    and their figure modules leaves pyplot unimported (no global state, no backend switch)."""
    import subprocess
    import sys

    code = (
        "import sys, validation.kinds, validation.convergence, validation.figures.roll, "
        "validation.figures.drops, validation.figures.biped, validation.figures.convergence; "
        "assert 'matplotlib.pyplot' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
