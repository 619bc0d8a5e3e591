"""Fused selection kernels against their step-by-step twins built from the public ops functions."""
import numpy as np
import pytest

from bpuav_planner.algorithms.fused import MergedSelection, dominant_update, environmental_selection
from bpuav_planner.ops import (crowding_distance, level_sort2, mpnds, mpnds2, mpnds2_from_ranks, nd_sort,
                               party_ranks, unique_rows_first)

PC = ((0, 1), (2, 3))


def descending_nan_first(values):
    """MATLAB sort(..., 'descend'): stable, NaN first."""
    nan = np.isnan(values)
    return np.lexsort((-np.where(nan, 0.0, values), ~nan))


def naive_truncate(F, front, last, n, crowding):
    """§6.1 steps 2-4 with the public crowding_distance."""
    cd = crowding_distance(F, front, crowding)
    keep = front < last
    members = np.flatnonzero(front == last)
    room = n - int(keep.sum())
    if room > 0:
        keep[members[descending_nan_first(cd[members])[:room]]] = True
    return keep, cd


def naive_environmental(F, ranking, n, crowding):
    """§6.1 from the public sorts."""
    front, last = {'nd': lambda: nd_sort(F, n), 'mpnds': lambda: mpnds(F, PC, n),
                   'mpnds2': lambda: mpnds2(F, PC, n)}[ranking]()
    keep, cd = naive_truncate(F, front, last, n, crowding)
    return keep, front, cd


def naive_dominant(F, ranking, n, crowding):
    """§6.5 from the public ops functions, step by step."""
    _, unique = unique_rows_first(F)
    Fu = F[unique]
    n_keep = min(n, unique.size)
    R = party_ranks(Fu, PC)
    front, last = (level_sort2 if ranking == 'levelsort2' else mpnds2_from_ranks)(R, n_keep)
    selected, cd = naive_truncate(Fu, front, last, n_keep, crowding)
    kept = np.flatnonzero(selected)
    order = kept[np.lexsort((-cd[kept], front[kept]))]
    return unique[order], front[order], unique, selected


def populations():
    """Random, tied, small and duplicated/constant-objective populations."""
    rng = np.random.default_rng(11)
    out = [rng.random((209, 4)), rng.integers(0, 4, (209, 4)).astype(float), rng.random((60, 4))]
    F = rng.random((150, 4))
    F[:, 3] = 2.0                    # a constant objective: NaN crowding in 'nan'/'aima'
    F[100:] = F[:50]                 # duplicates
    out.append(F)
    return out


@pytest.mark.parametrize('ranking', ['nd', 'mpnds', 'mpnds2'])
@pytest.mark.parametrize('crowding', ['nan', 'zero', 'eps64'])
def test_environmental_selection_matches_twin(ranking, crowding):
    for F in populations():
        got = environmental_selection(F, PC, ranking, 105, crowding)
        want = naive_environmental(F, ranking, 105, crowding)
        for g, w in zip(got, want):
            np.testing.assert_array_equal(g, w)
        assert got[0].sum() == min(105, F.shape[0])


@pytest.mark.parametrize('ranking', ['nd', 'mpnds', 'mpnds2'])
def test_merged_selection_is_environmental_selection_of_the_stack(ranking):
    rng = np.random.default_rng(12)
    for F in populations():
        n_p = F.shape[0] // 2
        X = rng.random((F.shape[0], 5))
        got = MergedSelection(PC, ranking, 105, 'nan').select(X[:n_p], F[:n_p], X[n_p:], F[n_p:])
        keep, front, cd = environmental_selection(F, PC, ranking, 105, 'nan')
        for g, w in zip(got, (X[keep], F[keep], front[keep], cd[keep])):
            np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize('ranking', ['mpnds2', 'levelsort2'])
@pytest.mark.parametrize('crowding', ['eps64', 'aima', 'zero', 'nan'])
def test_dominant_update_matches_twin(ranking, crowding):
    for F in populations():
        got = dominant_update(F, PC, ranking, 105, crowding)
        want = naive_dominant(F, ranking, 105, crowding)
        for g, w in zip(got, want):
            np.testing.assert_array_equal(g, w)
