"""Compromise rules on hand-computed examples (bpuav_planner.planning.compromise)."""
import numpy as np
import pytest

from bpuav_planner.planning.compromise import RULES, party_regrets, select_compromise

TWO_BY_TWO = ((0, 1), (2, 3))


def test_balanced_alternative_wins_both_rules():
    # Regrets: (0, 1), (1, 0), (0.5, 0.5) -> worst 1, 1, 0.5; distances 1, 1, 0.707.
    F = np.array([[0, 0, 10, 10], [10, 10, 0, 0], [5, 5, 5, 5]], dtype=float)
    assert np.allclose(party_regrets(F, TWO_BY_TWO), [[0, 1], [1, 0], [0.5, 0.5]])
    for rule in RULES:
        assert select_compromise(F, TWO_BY_TWO, rule) == 2


def test_min_max_regret_ties_break_by_sum():
    # Normalised: [0,0,1,1] (0,1); [.5,1,.5,.5] (.75,.5); [1,.5,0,0] (.75,0): worst tie .75 -> sum .75 wins.
    F = np.array([[0, 0, 4, 4], [2, 4, 2, 2], [4, 2, 0, 0]], dtype=float)
    assert select_compromise(F, TWO_BY_TWO, 'min_max_regret') == 2


def test_rules_differ_where_documented():
    # One objective per party; regrets (.6,.6), (.7,0), (0,1), (1,0).
    F = np.array([[6, 6], [7, 0], [0, 10], [10, 0]], dtype=float)
    parties = ((0,), (1,))
    assert select_compromise(F, parties, 'min_max_regret') == 0      # worst .6 < .7
    assert select_compromise(F, parties, 'utopia_distance') == 1     # .7 < .849


def test_full_ties_take_the_smallest_index_and_zero_range_is_zero():
    F = np.array([[3, 1, 2, 2], [3, 1, 2, 2]], dtype=float)
    assert select_compromise(F, TWO_BY_TWO) == 0
    F = np.array([[1, 5], [1, 3]], dtype=float)
    assert np.allclose(party_regrets(F, ((0,), (1,))), [[0, 1], [0, 0]])
    assert select_compromise(F, ((0,), (1,))) == 1


def test_returns_one_of_the_alternatives():
    rng = np.random.default_rng(3)
    for _ in range(50):
        F = rng.uniform(0, 10, size=(int(rng.integers(1, 12)), 4))
        for rule in RULES:
            assert 0 <= select_compromise(F, TWO_BY_TWO, rule) < len(F)


def test_unknown_rule_and_empty_set_are_named():
    with pytest.raises(ValueError, match='compromise_rule'):
        select_compromise(np.ones((2, 4)), TWO_BY_TWO, 'vote')
    with pytest.raises(ValueError, match='objectives'):
        select_compromise(np.ones((0, 4)), TWO_BY_TWO)
