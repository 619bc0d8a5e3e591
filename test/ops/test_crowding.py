"""Crowding distance variants (docs/algorithms.md §5.4) against the naive loop, and their NaN behaviour."""
import naive_ops
import numpy as np
import pytest

from bpuav_planner.ops import CROWDING_VARIANTS, UNRANKED, OpsInputError, crowding_distance, nd_sort


@pytest.mark.parametrize('variant', CROWDING_VARIANTS)
def test_matches_naive_loop(variant):
    rng = np.random.default_rng(CROWDING_VARIANTS.index(variant))
    for trial in range(40):
        n, m = int(rng.integers(1, 40)), int(rng.integers(1, 5))
        if trial % 3 == 0:
            F = rng.integers(0, 3, size=(n, m)).astype(float)
        elif trial % 3 == 1:
            F = rng.random((max(1, n // 4), m))[rng.integers(0, max(1, n // 4), size=n)]
        else:
            F = rng.random((n, m))
            F[:, 0] = 0.0 if trial % 2 else 3.0
        front, _ = nd_sort(F, n // 2)
        np.testing.assert_array_equal(crowding_distance(F, front, variant),
                                      naive_ops.crowding_distance(F, front, variant))


@pytest.mark.parametrize('variant', CROWDING_VARIANTS)
def test_any_front_labels_match_naive_loop(variant):
    """Labels outside 1..n (the merge-sort grouping) and inside it (the counting grouping) agree."""
    rng = np.random.default_rng(40 + CROWDING_VARIANTS.index(variant))
    for labels in ([1, 2, 3, UNRANKED], [0, 5, 1000, UNRANKED], [-3, 2, 7, 7]):
        F = rng.random((30, 3))
        F[::4] = F[1::4]
        front = np.asarray(labels, dtype=np.int64)[rng.integers(0, 4, size=30)]
        np.testing.assert_array_equal(crowding_distance(F, front, variant),
                                      naive_ops.crowding_distance(F, front, variant))


def test_constant_objective_per_variant():
    # One front of four rows, objective 1 constant (3.0), objective 2 identically 0.
    F = np.array([[0.0, 3.0, 0.0], [1.0, 3.0, 0.0], [2.0, 3.0, 0.0], [3.0, 3.0, 0.0]])
    front = np.ones(4, dtype=np.int64)
    # Objective 2's extremes (rows 0 and 3) are re-assigned inf after objective 1 made NaN.
    np.testing.assert_array_equal(crowding_distance(F, front, 'nan'), [np.inf, np.nan, np.nan, np.inf])
    np.testing.assert_array_equal(crowding_distance(F, front, 'eps64'), [np.inf, 2 / 3, 2 / 3, np.inf])
    np.testing.assert_array_equal(crowding_distance(F, front, 'zero'), [np.inf, 2 / 3, 2 / 3, np.inf])
    # aima: the constant 3 gives NaN, the identically-zero objective gives 0.
    np.testing.assert_array_equal(crowding_distance(F, front, 'aima'), [np.inf, np.nan, np.nan, np.inf])
    G = F[:, [0, 2]]
    np.testing.assert_array_equal(crowding_distance(G, front, 'aima'), [np.inf, 2 / 3, 2 / 3, np.inf])
    # eps32 (the MPIA repository's MPAIMA): the constant objective's span is 1e-32 and it adds 0.
    np.testing.assert_array_equal(crowding_distance(F, front, 'eps32'), [np.inf, 2 / 3, 2 / 3, np.inf])
    # 1e-32 is not lost against a tiny span, where eps64's 1e-64 is.
    H = np.array([[0.0], [1e-33], [2e-33], [3e-33]])
    assert crowding_distance(H, front, 'eps32')[1] == 2e-33 / ((3e-33 + 1e-64) - 0.0 + 1e-32)
    assert crowding_distance(H, front, 'eps64')[1] == 2e-33 / ((3e-33 + 1e-64) - 0.0 + 1e-64)


def test_small_fronts_and_unranked_rows():
    F = np.array([[0.0, 1.0], [1.0, 0.0], [2.0, 2.0], [5.0, 5.0]])
    front = np.array([1, 1, 2, UNRANKED])
    np.testing.assert_array_equal(crowding_distance(F, front, 'nan'), [np.inf, np.inf, np.inf, 0.0])


def test_rejects_bad_input():
    with pytest.raises(OpsInputError, match='variant'):
        crowding_distance(np.zeros((2, 2)), np.ones(2, dtype=np.int64), 'bogus')
    with pytest.raises(OpsInputError, match='front'):
        crowding_distance(np.zeros((2, 2)), np.ones(3, dtype=np.int64))
    with pytest.raises(OpsInputError, match='F: contains NaN'):
        crowding_distance(np.full((2, 2), np.nan), np.ones(2, dtype=np.int64))
