"""Immune building blocks: dominant update (§6.5), cloning (§6.6), rp (§6.9), redraw caps (F6)."""
import numpy as np
import pytest

from bpuav_planner.algorithms import settings_for
from bpuav_planner.algorithms.bpaima import Bpaima, stagnating
from bpuav_planner.algorithms.context import Context
from bpuav_planner.algorithms.immune import clone_counts, draw_distinct, draw_partners, replacement_rate
from bpuav_planner.algorithms.survival import dominant_update
from bpuav_planner.benchmarks import mpmop
from bpuav_planner.ops import crowding_distance, mpnds2, unique_rows_first

PC = ((0, 1), (2, 3))
TABLE1 = np.array([[1, 3, 3, 1], [2, 2, 2, 2], [3, 1, 3, 3], [3, 3, 1, 3], [4, 4, 4, 4]], dtype=float)


def _ctx(algorithm='bpnnia', variant='reference', **overrides):
    return Context(mpmop('MPMOP1'), np.random.default_rng(0), settings_for(algorithm, variant, **overrides),
                   105, 1000)


def test_update_deduplicates_by_objectives_and_old_copy_wins():
    """Duplicates by objective row are dropped, the earliest copy kept, survivors by (front, −cd)."""
    F = np.vstack((TABLE1, TABLE1[[1, 4]]))
    idx, front, unique, selected = dominant_update(F, PC, 'mpnds2', 105, 'eps64')
    assert sorted(idx) == [0, 1, 2, 3, 4]
    assert list(front) == sorted(front) and list(front) == [1, 1, 2, 2, 3]
    np.testing.assert_array_equal(F[unique], np.unique(F, axis=0))
    assert selected.all()


def test_update_orders_each_front_by_crowding_descending():
    """§6.5 step 4: within a front the survivors come by crowding distance, largest first."""
    F = np.random.default_rng(5).random((100, 4))
    idx, front, _, _ = dominant_update(F, PC, 'mpnds2', 105, 'zero')
    Fu = F[unique_rows_first(F)[1]]
    cd = dict(zip(map(tuple, Fu), crowding_distance(Fu, mpnds2(Fu, PC)[0], 'zero')))
    got = np.array([cd[tuple(row)] for row in F[idx]])
    fronts_checked = 0
    for f in np.unique(front):
        members = got[front == f]
        assert np.all(members[:-1] >= members[1:]), (f, members)
        fronts_checked += np.unique(members[np.isfinite(members)]).size >= 2
    assert fronts_checked >= 2            # fronts whose order a flipped key would reverse


def test_update_truncates_the_last_front_by_crowding():
    rng = np.random.default_rng(3)
    F = rng.random((60, 4))
    idx, front, _, _ = dominant_update(F, PC, 'mpnds2', 20, 'zero')
    assert idx.size == 20 and len(set(idx)) == 20
    assert np.all(np.diff(front) >= 0)


def test_levelsort2_and_mpnds2_differ_on_the_spec_example():
    F = np.array([[7, 4, 3, 3], [0, 3, 5, 6], [4, 4, 2, 5], [7, 1, 6, 2], [2, 0, 6, 2], [1, 0, 7, 6],
                  [0, 5, 4, 6], [6, 3, 0, 7], [6, 4, 4, 4], [7, 0, 0, 2], [5, 3, 7, 0], [4, 7, 3, 2]], float)
    i2, f2, _, _ = dominant_update(F, PC, 'mpnds2', 12, 'eps64')
    il, fl, _, _ = dominant_update(F, PC, 'levelsort2', 12, 'aima')
    assert dict(zip(i2, f2))[4] == 1 and dict(zip(il, fl))[4] == 2   # §5.7.3 example, row 4


def test_replacement_rate_positional_vs_intended():
    """Positional rp reads the sorted positions; intended rp counts surviving old individuals (A7)."""
    unique = np.array([3, 0, 2, 1])          # lexicographic order of 4 rows; rows 0, 1 are old
    selected = np.array([True, False, True, False])
    assert replacement_rate(unique, selected, 2, 'positional') == 0.5     # positions 0, 1: one kept
    assert replacement_rate(unique, selected, 2, 'intended') == 1.0       # rows 0 and 1 both dropped


def test_replacement_rate_first_front_flags_only_the_old_first_front():
    """MPIA repository's MPAIMA (A16): FLAG = ones(front-1 count) then zeros, read positionally."""
    unique = np.array([3, 0, 2, 1, 4])
    selected = np.array([True, False, False, True, True])
    assert replacement_rate(unique, selected, 4, 'positional') == 0.5          # positions 0..3: two kept
    assert replacement_rate(unique, selected, 4, 'first_front', 2) == 0.5      # positions 0, 1: one kept
    assert replacement_rate(unique, selected, 4, 'first_front', 1) == 0.0      # position 0 kept
    assert replacement_rate(unique, selected, 4, 'first_front', 3) == 1 - 1 / 3


def test_clone_counts_round_as_matlab():
    """``round`` (A16) takes halves up, as MATLAB does; numpy's round would take 2.5 to 2."""
    F = np.array([[0, 3, 0, 3], [1, 2, 1, 2], [2, 1, 2, 1], [3, 0, 3, 0]], dtype=float)
    one = np.ones(4, dtype=np.int64)
    ctx = _ctx('bpaima', clone_rounding='round', clone_convergence=False)
    np.testing.assert_array_equal(clone_counts(F, one, 100, ctx), [33, 17, 17, 33])
    np.testing.assert_array_equal(clone_counts(F[:2], one[:2], 5, ctx), [3, 3])
    np.testing.assert_array_equal(clone_counts(F[:2], one[:2], 5, _ctx('bpaima')), [2, 2])


def test_clone_counts_ceil_floor_and_convergence_bonus():
    rng = np.random.default_rng(0)
    F = rng.random((50, 4))
    front = np.sort(rng.integers(1, 4, 50))
    ceil = clone_counts(F, front, 105, _ctx('bpnnia'))
    assert 105 <= ceil.sum() <= 155 and (ceil >= 0).all()
    floor = clone_counts(F, front, 105, _ctx('bpaima'))
    assert 56 <= floor.sum() <= 105
    paper = clone_counts(F, front, 105, _ctx('bpaima', 'paper'))
    assert 105 <= paper.sum() <= 155
    # The convergence bonus gives front-1 sources more clones on average than the last front.
    assert paper[front == 1].mean() > paper[front == front.max()].mean()


def test_an_infinite_crowding_counts_twice_the_largest_finite_one():
    """§6.6: four sources on a line, one front: crowding (inf, 8/3, 8/3, inf) → weights
    (16/3, 8/3, 8/3, 16/3), so floor(100·w/Σw) = (33, 16, 16, 33)."""
    F = np.array([[0, 3, 0, 3], [1, 2, 1, 2], [2, 1, 2, 1], [3, 0, 3, 0]], dtype=float)
    counts = clone_counts(F, np.ones(4, dtype=np.int64), 100, _ctx('bpaima'))
    np.testing.assert_array_equal(counts, [33, 16, 16, 33])
    # Every distance infinite: all weigh 1.
    np.testing.assert_array_equal(clone_counts(F[:2], np.ones(2, dtype=np.int64), 100, _ctx('bpaima')), [50, 50])


def test_stagnation_rule_window_and_threshold():
    """§6.9: a generation stagnates when the mean of the last five rates (fewer at first) is below 0.1."""
    assert stagnating([0.09])
    assert not stagnating([0.45, 0.0, 0.0, 0.0])               # the 0.45 is inside the window of five
    assert stagnating([0.6, 0.05, 0.05, 0.05, 0.05, 0.05])     # the 0.6 has left it
    assert not stagnating([0.15] * 5)
    assert not stagnating([0.1] * 5)                            # strictly below


def test_stagnation_window_of_the_mpia_repository():
    """Its MPAIMA averages the last two rates (A16): the 0.45 three back no longer counts."""
    assert not stagnating([0.45, 0.0, 0.0])
    assert stagnating([0.45, 0.0, 0.0], 2)
    assert not stagnating([0.0, 0.45, 0.0], 2)


@pytest.mark.parametrize('window', [5, 2])
def test_bpaima_stage_counts_consecutive_stagnating_generations(window):
    ctx = Context(mpmop('MPMOP1'), np.random.default_rng(2),
                  settings_for('bpaima', 'reference', stagnation_window=window), 105, 10 ** 6)
    algo = Bpaima(ctx)
    algo.start(*ctx.evaluate(ctx.lower + (ctx.upper - ctx.lower) * ctx.rng.random((105, ctx.lower.size))))
    stage = 1 if algo.rp_history[0] < 0.1 else 0
    assert algo.stage == stage
    for _ in range(12):
        algo.step()
        stage = stage + 1 if np.mean(algo.rp_history[-window:]) < 0.1 else 0
        assert algo.stage == stage


def test_bpaima_first_front_flags_and_no_forced_gene(monkeypatch):
    """With the MPIA repository's MPAIMA switches (A16) rp flags the old first front (all rows at
    the start) and clone/k/bin gets no forced gene; the reference forces one per clone."""
    from bpuav_planner.algorithms import bpaima
    flagged, forced = [], []
    original_rate, original_de = bpaima.replacement_rate, bpaima.de_rows
    monkeypatch.setattr(bpaima, 'replacement_rate',
                        lambda u, s, n, mode, k: flagged.append((mode, n, k)) or original_rate(u, s, n, mode, k))
    monkeypatch.setattr(bpaima, 'de_rows', lambda *a: forced.append(a[-1].copy()) or original_de(*a))
    for overrides in ({}, {'replacement_rate': 'first_front', 'de_forced_gene': False}):
        ctx = Context(mpmop('MPMOP1'), np.random.default_rng(3), settings_for('bpaima', 'reference', **overrides),
                      105, 10 ** 6)
        algo = Bpaima(ctx)
        algo.start(*ctx.evaluate(ctx.lower + (ctx.upper - ctx.lower) * ctx.rng.random((105, ctx.lower.size))))
        firsts = []
        for _ in range(4):
            firsts.append(int(np.count_nonzero(algo.front == 1)))
            algo.step()
        mode = overrides.get('replacement_rate', 'positional')
        assert flagged[-5:] == [(mode, 105, 105)] + [(mode, 105, k) for k in firsts]
        assert all(((f >= 0) & (f < ctx.lower.size)).all() for f in forced[-4:]) == ('de_forced_gene' not in overrides)
        assert all((f == -1).all() for f in forced[-4:]) == ('de_forced_gene' in overrides)


def test_clone_counts_positional_bug_differs_from_true_fronts():
    rng = np.random.default_rng(1)
    F = rng.random((30, 4))
    front = np.repeat([1, 2, 3], 10)
    positional = clone_counts(F, front, 105, _ctx('bpnnia'))
    true_front = clone_counts(F, front, 105, _ctx('bpnnia', clone_crowding='true_front'))
    assert not np.array_equal(positional, true_front)


def test_clone_counts_survive_all_zero_weights():
    F = np.zeros((5, 4))
    counts = clone_counts(F, np.ones(5, dtype=np.int64), 105, _ctx('bpnnia'))
    assert counts.sum() >= 105


def test_all_infeasible_population_is_a_chain_cloned_by_rank():
    """Penalised rows are (c, c, c, c) (docs/model.md §4.2): MPNDS2 gives a chain of one-member fronts, every
    crowding distance is inf (→ 1), so the paper's clone weight 1 + p_i is a linear ranking of the
    nA = 20 best (10, 10, 9, 9, ..., 1, 1), while the code's nA = 50 clones every source 3 times."""
    c = np.random.default_rng(2).permutation(210) * 1e30 + 1e30
    idx, front, _, _ = dominant_update(np.repeat(c[:, None], 4, axis=1), PC, 'mpnds2', 105, 'zero')
    F = np.repeat(c[idx, None], 4, axis=1)
    np.testing.assert_array_equal(front, np.arange(1, 106))
    np.testing.assert_array_equal(np.sort(c)[:105], F[:, 0])
    paper = clone_counts(F[:20], front[:20], 105, _ctx('bpnnia', 'paper'))
    np.testing.assert_array_equal(paper, np.repeat(np.arange(10, 0, -1), 2))
    np.testing.assert_array_equal(clone_counts(F[:50], front[:50], 105, _ctx('bpnnia')), np.full(50, 3))


def test_partner_redraw_is_capped_and_avoids_equal_objectives():
    rng = np.random.default_rng(0)
    Fa = rng.random((5, 4))
    part = draw_partners(rng, Fa[[0, 1, 2] * 20], Fa, 1000)
    assert not (part == np.array([0, 1, 2] * 20)).any()
    same = np.zeros((3, 4))
    assert draw_partners(rng, same[:1], same, 7).shape == (1,)       # terminates although always equal


def test_draw_distinct_redraws_pairs_with_equal_objectives():
    """The first two actives of a row must differ in objectives (redrawn, F6): 0 and 1 are twins."""
    rng = np.random.default_rng(4)
    Fa = rng.random((4, 4))
    Fa[1] = Fa[0]
    idx = draw_distinct(rng, Fa, 2000, 2, 1000)
    assert not (Fa[idx[:, 0]] == Fa[idx[:, 1]]).all(axis=1).any()


def test_draw_distinct_rows_are_distinct_and_uniform():
    rng = np.random.default_rng(0)
    idx = draw_distinct(rng, rng.random((8, 4)), 20000, 4, 1000)
    assert all(len(set(r)) == 4 for r in idx[:2000])
    counts = np.bincount(idx.ravel(), minlength=8) / idx.size
    np.testing.assert_allclose(counts, 1 / 8, atol=0.01)
    for j in range(4):
        np.testing.assert_allclose(np.bincount(idx[:, j], minlength=8) / 20000, 1 / 8, atol=0.015)
    tiny = draw_distinct(rng, rng.random((2, 4)), 10, 4, 5)
    assert tiny.shape == (10, 4) and tiny.max() <= 1
