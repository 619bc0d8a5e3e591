"""SBX (GA.m, OperatorGAhalf.m), polynomial mutation and DE (spec §5.6): naive twin, bounds, determinism."""
import numpy as np
import pytest

import naive_ops
from bpuav_planner.ops import (OpsInputError, de_rand1, de_rand2, polynomial_mutation, sbx_ga,
                               sbx_half)

D = 9
LOWER = np.array([-1.0] * 4 + [0.0] * 4 + [2.0])
UPPER = np.array([3.0] * 4 + [10.0] * 4 + [2.0])  # the last variable is fixed


def _parents(seed, n):
    rng = np.random.default_rng(seed)
    return LOWER + (UPPER - LOWER) * rng.random((n, D))


@pytest.mark.parametrize('n', [1, 2, 7, 105])
def test_sbx_ga_matches_naive_and_shape(n):
    P = _parents(n, n)
    for form, exponent in (('reference', -2.0), ('standard', -1.0)):
        got = sbx_ga(np.random.default_rng(5), P, LOWER, UPPER, form=form)
        expected = naive_ops.sbx(np.random.default_rng(5), P, LOWER, UPPER, exponent=exponent)
        assert got.shape == (2 * (n // 2), D)
        np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize('n', [1, 6, 105])
def test_sbx_half_matches_naive_and_shape(n):
    P = _parents(n + 50, n)
    got = sbx_half(np.random.default_rng(6), P, LOWER, UPPER)
    expected = naive_ops.sbx(np.random.default_rng(6), P, LOWER, UPPER, exponent=-1.0, both=False)
    assert got.shape == (n // 2, D)
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13)


def test_polynomial_mutation_matches_naive():
    X = _parents(1, 40)
    X[0] = UPPER + 5.0  # clipped before mutating
    for prob in (None, 0.5, 1.0):
        got = polynomial_mutation(np.random.default_rng(8), X, LOWER, UPPER, prob=prob)
        expected = naive_ops.polynomial_mutation(np.random.default_rng(8), X, LOWER, UPPER, prob=prob)
        np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13)


def test_de_matches_naive():
    C, A1, A2, A3, A4 = (_parents(s, 30) for s in range(10, 15))
    for CR in (0.0, 0.3, 1.0):
        got = de_rand1(np.random.default_rng(9), C, A1, A2, CR, 0.5, LOWER, UPPER)
        expected = naive_ops.de(np.random.default_rng(9), C, [(A1, A2)], CR, 0.5, LOWER, UPPER)
        np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13)
        got = de_rand2(np.random.default_rng(9), C, A1, A2, A3, A4, CR, 0.5, LOWER, UPPER)
        expected = naive_ops.de(np.random.default_rng(9), C, [(A1, A2), (A3, A4)], CR, 0.5, LOWER, UPPER)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


def test_children_stay_within_bounds_and_fixed_variable_kept():
    rng = np.random.default_rng(12)
    P = _parents(2, 104)
    outputs = [sbx_ga(rng, P, LOWER, UPPER), sbx_ga(rng, P, LOWER, UPPER, form='standard'),
               sbx_half(rng, P, LOWER, UPPER), polynomial_mutation(rng, P, LOWER, UPPER, prob=1.0),
               de_rand1(rng, P, P[::-1], P[1:].tolist() + [P[0]], 0.9, 0.5, LOWER, UPPER),
               de_rand2(rng, P, P, P[::-1], P[::-1], P, 0.9, 0.5, LOWER, UPPER)]
    for Y in outputs:
        assert (Y >= LOWER).all() and (Y <= UPPER).all()
        assert (Y[:, -1] == 2.0).all()


@pytest.mark.parametrize('op', ['sbx_ga', 'sbx_half', 'pm', 'de1', 'de2'])
def test_same_seed_same_children(op):
    P = _parents(3, 21)

    def run(seed):
        rng = np.random.default_rng(seed)
        if op == 'sbx_ga':
            return sbx_ga(rng, P, LOWER, UPPER)
        if op == 'sbx_half':
            return sbx_half(rng, P, LOWER, UPPER)
        if op == 'pm':
            return polynomial_mutation(rng, P, LOWER, UPPER)
        if op == 'de1':
            return de_rand1(rng, P, P[::-1], P, 0.5, 0.5, LOWER, UPPER)
        return de_rand2(rng, P, P[::-1], P, P, P[::-1], 0.5, 0.5, LOWER, UPPER)

    np.testing.assert_array_equal(run(77), run(77))
    assert not np.array_equal(run(77), run(78))


def test_rejects_bad_input():
    rng = np.random.default_rng(0)
    with pytest.raises(OpsInputError, match='form'):
        sbx_ga(rng, _parents(0, 4), LOWER, UPPER, form='bogus')
    with pytest.raises(OpsInputError, match='lower/upper'):
        sbx_half(rng, _parents(0, 4), UPPER, LOWER)
    with pytest.raises(OpsInputError, match='A2'):
        de_rand1(rng, _parents(0, 4), _parents(1, 4), _parents(2, 3), 0.5, 0.5, LOWER, UPPER)
    with pytest.raises(OpsInputError, match='prob'):
        polynomial_mutation(rng, _parents(0, 4), LOWER, UPPER, prob=2.0)
    with pytest.raises(OpsInputError, match='P'):
        sbx_ga(rng, np.zeros(4), LOWER, UPPER)
