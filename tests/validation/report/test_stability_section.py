"""The stability section's text follows the stored numbers: planted results (linear maps with known
multipliers, basin edges set by hand) written as the study's stored table, read back and
described; flipping a multiplier across the unit circle or a basin edge flips the words."""

import numpy as np
import pytest

from validation.experiments.stability.floquet import BasinEdge, floquet_multipliers
from validation.experiments.stability.study import (
    ModelStability,
    StabilityResult,
    StabilitySettings,
    read_stored,
    write_stored,
)
from validation.report.sections.stability import model_numbers, section, stability_text


def _model(lead: float, edges: dict, settle=(0.01, 0.001)) -> ModelStability:
    A = np.diag([lead, 0.3, 0.2, 0.1, 0.05, 0.01])

    def F(dX):
        out = []
        for x in np.asarray(dX, float):
            seq = []
            for _ in range(3):
                x = A @ x
                seq.append(x)
            out.append(seq)
        return np.array(out)

    fl = floquet_multipliers(F, 6)
    basin = {d: BasinEdge(v, v + 0.02, "bracketed", 8) for d, v in edges.items()}
    return ModelStability(np.zeros(6), list(settle), 1e-3, 0.85, 60.0, fl, basin, 1.0)


EDGES = {"forward": 0.6, "backward": 0.4, "left": 0.3, "right": 0.5}


def _stored(tmp_path, mujoco_lead, reduced_lead, reduced_edges=EDGES):
    r = StabilityResult(
        StabilitySettings(),
        {"mujoco": _model(mujoco_lead, EDGES), "reduced": _model(reduced_lead, reduced_edges)},
    )
    path = write_stored(r, tmp_path / "stability.parquet")
    return read_stored(path)


def test_numbers_read_back_from_the_stored_table(tmp_path):
    st = _stored(tmp_path, 0.7, 0.5)
    n = model_numbers(st, "mujoco")
    assert n["moduli"].max() == pytest.approx(0.7, abs=1e-6)
    assert n["basin"]["left"][0] == pytest.approx(0.3)
    assert n["converged"] and n["residual"] == pytest.approx(1e-3)
    assert st.meta["settings"] == StabilitySettings().as_dict()


def test_text_flips_with_the_multipliers(tmp_path):
    agree = stability_text(_stored(tmp_path, 0.7, 0.5))
    assert "Both stride maps are stable" in agree and "faster" in agree
    disagree = stability_text(_stored(tmp_path, 0.7, 1.2))
    assert "The two disagree" in disagree and "reduced walker's unstable" in disagree
    assert "slower" in disagree
    both_unstable = stability_text(_stored(tmp_path, 1.3, 1.2))
    assert "Both stride maps are unstable" in both_unstable


def test_text_flips_with_the_basins(tmp_path):
    small = {d: v / 2 for d, v in EDGES.items()}
    pessimistic = stability_text(_stored(tmp_path, 0.7, 0.5, small))
    assert "more pessimistic" in pessimistic and "(the same)" in pessimistic
    moved = dict(EDGES, left=0.9, right=0.1)
    txt = stability_text(_stored(tmp_path, 0.7, 0.5, moved))
    assert "misplaces the robot's weak side" in txt
    assert "right 0.10" in txt


def test_stale_or_missing_table_is_stated_not_run(tmp_path):
    assert "Not run" in stability_text(read_stored(tmp_path / "none.parquet"))
    path = write_stored(StabilityResult(StabilitySettings(survive_steps=3),
                                        {"mujoco": _model(0.7, EDGES),
                                         "reduced": _model(0.5, EDGES)}),
                        tmp_path / "stability.parquet")  # fmt: skip
    st = read_stored(path)
    assert st.table is None and "other settings" in st.missing
    assert "Not run" in stability_text(st)


def test_section_draws_its_figure(tmp_path):
    sec = section(_stored(tmp_path, 0.7, 0.5), tmp_path)
    assert sec.key == "stability" and (tmp_path / "stability.png").is_file()
    assert len(sec.tables) == 4


def test_cli_reads_a_fresh_stored_table_without_running(tmp_path, capsys, monkeypatch):
    from validation.cli import main
    from validation.experiments.stability import study

    st = _stored(tmp_path, 0.7, 1.2)

    def never(*a, **k):
        raise AssertionError("a fresh stored table must not be run again")

    monkeypatch.setattr(study, "run_stability", never)
    assert main(["study", "stability", "--out", str(st.path)]) == 0
    out = capsys.readouterr().out
    assert "mujoco:" in out and "max |multiplier| 0.700" in out
    assert "reduced:" in out and "max |multiplier| 1.200" in out and "left 0.30" in out
    assert main(["study", "stability", "--check", "--out", str(st.path)]) == 0
    assert "fresh; nothing run" in capsys.readouterr().out


def test_a_settling_slower_than_the_multipliers_is_said(tmp_path):
    slow = list(0.1 * 0.95 ** np.arange(12))
    fast = list(0.1 * 0.6 ** np.arange(12))
    wander = list(0.01 * 1.2 ** np.arange(12))
    r = StabilityResult(StabilitySettings(), {"mujoco": _model(0.7, EDGES, wander),
                                              "reduced": _model(0.5, EDGES)})  # fmt: skip
    txt = stability_text(read_stored(write_stored(r, tmp_path / "stability.parquet")))
    assert "settling residuals of the MuJoCo biped do not decay" in txt
    assert "decays slower than the largest multiplier" not in txt
    for settle, said in ((slow, True), (fast, False)):
        r = StabilityResult(StabilitySettings(), {"mujoco": _model(0.7, EDGES, settle),
                                                  "reduced": _model(0.5, EDGES)})  # fmt: skip
        txt = stability_text(read_stored(write_stored(r, tmp_path / "stability.parquet")))
        assert ("decays slower than the largest multiplier for the MuJoCo biped" in txt) is said
        assert "settling decay per stride 0.95" in txt or not said


def test_an_unconverged_check_is_said_with_its_sizes(tmp_path):
    def noisy(dX):
        rng = np.random.default_rng(1)
        return 0.5 * np.asarray(dX)[:, None, :] + rng.normal(scale=1e-3, size=(len(dX), 1, 6))

    m = _model(0.7, EDGES)
    bad = ModelStability(m.x_star, m.settle_residual, m.fixed_point_residual, m.stride_s,
                         m.mass_kg, floquet_multipliers(noisy, 6), m.basin, 1.0)  # fmt: skip
    assert not bad.floquet.converged
    r = StabilityResult(StabilitySettings(), {"mujoco": bad, "reduced": _model(0.5, EDGES)})
    txt = stability_text(read_stored(write_stored(r, tmp_path / "stability.parquet")))
    assert "did not converge" in txt and "max |λ| per size 0.01:" in txt
    assert "Stability by multipliers is not decided" in txt
    assert "The two disagree" not in txt and "Both stride maps" not in txt
