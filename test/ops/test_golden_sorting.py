"""Sorting and selection against the reference code's golden outputs (test/data/sorting_metrics.npz)."""
import pathlib

import numpy as np
import pytest

from bpuav_planner.ops import mpnds, mpnds2, mpnds2_from_ranks, mpselect, nd_sort, party_ranks

DATA = np.load(pathlib.Path(__file__).resolve().parents[1] / 'data' / 'sorting_metrics.npz')
PARTIES = ((0, 1), (2, 3))
POPULATIONS = range(DATA['objs'].shape[0])


def _check(result, key, i):
    front, last = result
    np.testing.assert_array_equal(front, DATA[key][i])
    assert last == DATA[key + '_maxfno'][i]


@pytest.mark.parametrize('i', POPULATIONS)
def test_per_party_fronts_full_and_partial(i):
    F = DATA['objs'][i]
    _check(nd_sort(F[:, :2]), 'ndsort_dm1', i)
    _check(nd_sort(F[:, 2:]), 'ndsort_dm2', i)
    _check(nd_sort(F[:, :2], 20), 'ndsort_dm1_n20', i)
    _check(nd_sort(F), 'ndsort_all4', i)
    np.testing.assert_array_equal(party_ranks(F, PARTIES),
                                  np.column_stack([DATA['ndsort_dm1'][i], DATA['ndsort_dm2'][i]]))


@pytest.mark.parametrize('i', POPULATIONS)
def test_mpnds2_ranks(i):
    F = DATA['objs'][i]
    _check(mpnds2(F, PARTIES), 'mpnds2_rank', i)
    _check(mpnds2(F, PARTIES, 30), 'mpnds2_rank_n30', i)
    _check(mpnds2_from_ranks(party_ranks(F, PARTIES), 30), 'mpnds2_rank_n30', i)


@pytest.mark.parametrize('i', POPULATIONS)
def test_mpnds_fronts(i):
    F = DATA['objs'][i]
    _check(mpnds(F, PARTIES, 60), 'mpnds_n60', i)
    _check(mpnds(F, PARTIES, 30), 'mpnds_n30', i)


@pytest.mark.parametrize('i', POPULATIONS)
@pytest.mark.parametrize('n_sort', [60, 30])
def test_mpselect_selection(i, n_sort):
    F = DATA['objs'][i]
    np.testing.assert_array_equal(mpselect(F, PARTIES, n_sort),
                                  np.flatnonzero(DATA[f'mpselect_n{n_sort}_selected'][i]))
    np.testing.assert_array_equal(mpnds2(F, PARTIES, n_sort)[0], DATA[f'mpselect_n{n_sort}_frontno'][i])
    np.testing.assert_array_equal(mpselect(F, PARTIES), mpselect(F, PARTIES, n_sort))
