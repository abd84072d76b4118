"""The return-map numerics (validation.experiments.stability.floquet) on planted maps whose
multipliers and basin edges are known in closed form."""

import numpy as np
import pytest

from validation.experiments.stability.floquet import (
    bisect_boundaries,
    decay_ratio,
    floquet_multipliers,
    spectrum_distance,
)


def _orbit(step, strides):
    """A batch stride map from a one-stride map ``step`` (about the fixed point 0)."""

    def F(dX):
        out = []
        for x in np.asarray(dX, float):
            seq = []
            for _ in range(strides):
                x = step(x)
                seq.append(x)
            out.append(seq)
        return np.array(out)

    return F


def _planted(eigs, seed=0):
    rng = np.random.default_rng(seed)
    V = rng.normal(size=(len(eigs), len(eigs)))
    return V @ np.diag(eigs) @ np.linalg.inv(V)


@pytest.mark.parametrize("strides", [1, 4])
def test_recovers_the_multipliers_of_a_planted_linear_map(strides):
    eigs = np.array([0.9, -0.5, 0.3, 0.05])
    A = _planted(eigs)
    r = floquet_multipliers(_orbit(lambda x: A @ x, strides), 4)
    assert r.converged
    # linear map: central differences are exact up to rounding (tolerance: 1e-8 of the size)
    np.testing.assert_allclose(np.sort(np.abs(r.chosen_multipliers)), np.sort(np.abs(eigs)),
                               atol=1e-6)  # fmt: skip
    assert r.max_modulus == pytest.approx(0.9, abs=1e-6)
    np.testing.assert_allclose(r.D1, A, atol=1e-8)


def test_complex_pair_and_unstable_multiplier_are_found():
    th = 0.7
    A = np.zeros((3, 3))
    A[:2, :2] = 0.8 * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    A[2, 2] = 1.3  # unstable
    r = floquet_multipliers(_orbit(lambda x: A @ x, 3), 3)
    m = r.chosen_multipliers
    assert abs(m[0] - 1.3) < 1e-8
    assert spectrum_distance(m[1:], [0.8 * np.exp(1j * th), 0.8 * np.exp(-1j * th)]) < 1e-8
    assert r.max_modulus > 1.0


def test_strongly_nonlinear_map_needs_a_smaller_perturbation():
    """x' = a x + c x^3: the central difference at eps is a + c eps^2 (exact for a cubic), so the
    check has to walk down the sequence further for a large c."""
    a = 0.6

    def chosen(c):
        r = floquet_multipliers(_orbit(lambda x: a * x + c * x**3, 1), 1, tol=0.02)
        return r.eps_chosen, r.chosen_multipliers[0].real

    eps_mild, m_mild = chosen(1.0)
    eps_strong, m_strong = chosen(20000.0)
    assert eps_strong < eps_mild
    assert m_strong == pytest.approx(a + 20000.0 * eps_strong**2, rel=1e-9)
    assert abs(m_strong - a) < 0.02


def test_hidden_coordinate_seen_by_the_fit_not_by_one_stride():
    """A map with an unperturbed coordinate z (held at its fixed value when x is perturbed) that
    drives x: the one-stride Jacobian dx'/dx misses the coupling, the fit over later strides
    (where z has followed) sees the full map's slow multiplier."""
    # x' = 0.5 x + z, z' = 0.4 x': the strike sets z from the velocity it arrives with
    full = np.array([[0.5, 1.0], [0.2, 0.4]])
    eig_full = np.max(np.abs(np.linalg.eigvals(full)))  # 0.9 (and 0)

    def F(dX):
        out = []
        for x0 in np.asarray(dX, float)[:, 0]:
            s, seq = np.array([x0, 0.0]), []
            for _ in range(5):
                s = full @ s
                seq.append([s[0]])
            out.append(seq)
        return np.array(out)

    r = floquet_multipliers(F, 1)
    assert r.D1[0, 0] == pytest.approx(0.5, abs=1e-8)
    assert r.max_modulus == pytest.approx(eig_full, abs=1e-8)
    assert eig_full == pytest.approx(0.9)  # the one-stride block (0.5) would call it well damped


def test_a_fall_during_the_differences_is_no_convergence():
    F0 = _orbit(lambda x: 0.5 * x, 2)

    def F(dX):
        Y = F0(dX)
        Y[np.abs(dX).max(axis=1) > 5e-3] = np.nan  # every size above 5e-3 falls
        return Y

    r = floquet_multipliers(F, 2, (1e-2, 3e-3, 1e-3))
    assert np.isnan(r.multipliers[0]).all() and not np.isfinite(r.change[1])
    assert r.eps_chosen == 1e-3 and r.converged


def test_bisection_returns_the_planted_edges_to_its_resolution():
    edges = np.array([0.37, 1.234, 0.05, 9.0, 0.0])
    calls = []

    def survives(a):
        calls.append(a.copy())
        return np.where(np.isnan(a), True, a < edges)  # fell at the edge itself

    got = bisect_boundaries(survives, 5, 2.0, 0.01)
    for e, g in zip(edges[:3], got[:3], strict=True):
        assert g.status == "bracketed"
        assert g.survived < e <= g.fell and g.fell - g.survived <= 0.01
    assert got[3].status == "survived_max" and got[3].survived == 2.0
    assert got[4].status == "fell_at_zero"
    # directions that are done are not asked again
    assert all(np.isnan(c[3]) and np.isnan(c[4]) for c in calls[2:])


def test_inputs_are_checked():
    F = _orbit(lambda x: x, 1)
    with pytest.raises(ValueError, match="eps"):
        floquet_multipliers(F, 1, (1e-3,))
    with pytest.raises(ValueError, match="resolution"):
        bisect_boundaries(lambda a: a < 1, 1, 1.0, 2.0)


def test_decay_ratio_of_a_geometric_settling():
    r = 0.8 ** np.arange(12) * 0.3
    assert decay_ratio(r) == pytest.approx(0.8, rel=1e-12)
    assert np.isnan(decay_ratio(r[:3]))
