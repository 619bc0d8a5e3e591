"""Exact hypervolume vs moocore, pymoo and the naive grid count; normalisation rules (docs/algorithms.md §7.2-7.3)."""
import moocore
import naive_ops
import numpy as np
import pytest
from pymoo.indicators.hv import HV as PymooHV

from bpuav_planner.metrics import (
    hypervolume,
    hypervolume_2d,
    mean_hv,
    mean_of_parties,
    min_hv,
    min_of_parties,
    normalised_hv,
    party_hypervolumes,
)
from bpuav_planner.ops import OpsInputError


def _sets(rng, m):
    """Random point sets, some with ties, duplicates and points outside the reference box."""
    for trial in range(25):
        n = int(rng.integers(1, 60))
        if trial % 3 == 0:
            S = rng.integers(0, 5, size=(n, m)) / 4.0
        else:
            S = rng.random((n, m)) * 1.2
        if trial % 4 == 0:
            S = S[rng.integers(0, n, size=n)]
        yield S


@pytest.mark.parametrize('m', [2, 3])
def test_matches_moocore_and_pymoo(m):
    rng = np.random.default_rng(m)
    ref = np.ones(m)
    for S in _sets(rng, m):
        inside = S[(S < ref).all(axis=1)]
        expected = moocore.hypervolume(inside, ref=ref) if len(inside) else 0.0
        assert hypervolume(S, ref) == pytest.approx(expected, abs=1e-12)
        if len(inside):
            assert hypervolume(S, ref) == pytest.approx(PymooHV(ref_point=ref)(inside), abs=1e-12)


@pytest.mark.parametrize('m', [1, 2, 3])
def test_matches_naive_grid_count(m):
    rng = np.random.default_rng(10 + m)
    ref = np.full(m, 1.1)
    for S in _sets(rng, m):
        S = S[:12]
        assert hypervolume(S, ref) == pytest.approx(naive_ops.hypervolume(S, ref), abs=1e-12)


def test_hypervolume_2d_staircase():
    S = np.array([[0.2, 0.6], [0.5, 0.3], [0.5, 0.3], [0.6, 0.9], [1.2, 0.0]])
    # (0.8 * 0.4) + (0.5 * 0.3) = 0.47; the point at x = 1.2 lies outside.
    assert hypervolume_2d(S) == pytest.approx(0.47, abs=1e-15)
    # With x_ref = 2: 1.8 * 0.4 + 1.5 * 0.3 + 0.8 * 0.3.
    assert hypervolume_2d(S, (2.0, 1.0)) == pytest.approx(1.41, abs=1e-15)


def test_normalisation_rules():
    S = np.array([[1.0, 2.0], [2.0, 1.0]])
    Ref = np.array([[2.0, 2.0]])
    # f_min = 0, f_max = 2 -> S' = S / 2.2; HV of {(1/2.2, 2/2.2), (2/2.2, 1/2.2)} to (1, 1).
    a, b = 1 / 2.2, 2 / 2.2
    expected = (1 - a) * (1 - b) + (1 - b) * (b - a)
    assert normalised_hv(S, Ref) == pytest.approx(expected, abs=1e-15)
    # Rows beyond f_max * 1.1 are dropped; nothing left -> 0.
    assert normalised_hv(S * 10, Ref) == 0.0
    assert normalised_hv(np.empty((0, 2)), Ref) == 0.0
    # Negative objectives move f_min below 0.
    assert normalised_hv(S - 3.0, Ref) > 0


def test_zero_range_m3_and_matlab():
    S = np.array([[0.0, 0.0], [0.5, 0.0]])
    Ref = np.array([[1.0, 0.0]])  # second objective identically 0
    assert np.isnan(normalised_hv(S, Ref, zero_range='nan'))
    # M3: the zero-range coordinate becomes 0, so the point (0, 0) covers the whole unit box.
    assert normalised_hv(S, Ref) == 1.0
    F = np.column_stack([S, S])
    hv_nan = party_hypervolumes(F, np.column_stack([Ref, Ref]), ((0, 1), (2, 3)), zero_range='nan')
    assert np.isnan(hv_nan).all()
    assert min_hv(F, np.column_stack([Ref, Ref]), ((0, 1), (2, 3)), zero_range='nan') == 1.0
    hv = party_hypervolumes(F, np.column_stack([Ref, Ref]), ((0, 1), (2, 3)))
    assert np.isfinite(hv).all()
    assert mean_hv(F, np.column_stack([Ref, Ref]), ((0, 1), (2, 3))) == pytest.approx(hv.mean())


def test_mean_and_min_over_parties():
    rng = np.random.default_rng(4)
    S, Ref = rng.random((30, 4)), rng.random((50, 4))
    hv = party_hypervolumes(S, Ref, ((0, 1), (2, 3)))
    assert mean_hv(S, Ref, ((0, 1), (2, 3))) == pytest.approx(hv.mean(), abs=1e-15)
    assert min_hv(S, Ref, ((0, 1), (2, 3))) == min(1.0, hv.min())
    # the table's path: both scores from the one hv array, equal to the functions that recompute it
    assert mean_of_parties(hv) == mean_hv(S, Ref, ((0, 1), (2, 3)))
    assert min_of_parties(hv) == min_hv(S, Ref, ((0, 1), (2, 3)))
    assert min_of_parties(np.array([np.nan, 0.25])) == 0.25 and min_of_parties(np.array([np.nan, np.nan])) == 1.0


def test_rejects_bad_input():
    with pytest.raises(OpsInputError, match='ref_point'):
        hypervolume(np.zeros((2, 2)), [1.0])
    with pytest.raises(OpsInputError, match='S'):
        hypervolume(np.zeros((2, 4)), np.ones(4))
    with pytest.raises(OpsInputError, match='zero_range'):
        normalised_hv(np.zeros((2, 2)), np.ones((2, 2)), zero_range='bogus')
    with pytest.raises(OpsInputError, match='party_columns'):
        party_hypervolumes(np.zeros((2, 2)), np.ones((2, 2)), ((0, 5),))


def test_three_objective_large_set_matches_moocore():
    rng = np.random.default_rng(99)
    for S in (rng.random((400, 3)), np.round(rng.random((400, 3)) * 6) / 6):
        # Points on the simplex-ish surface keep most of them non-dominated.
        S = np.vstack([S, rng.dirichlet(np.ones(3), size=300)])
        inside = S[(S < 1).all(axis=1)]
        assert hypervolume(S, np.ones(3)) == pytest.approx(moocore.hypervolume(inside, ref=np.ones(3)),
                                                           abs=1e-12)
