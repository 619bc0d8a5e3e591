"""HV per party, MPHV and the 3-objective HV against the reference code's golden values (1e-12)."""
import pathlib

import numpy as np
import pytest

from bpuav_planner.metrics import min_hv, normalised_hv, party_hypervolumes
from bpuav_planner.ops import mpselect

DATA = np.load(pathlib.Path(__file__).resolve().parents[1] / 'data' / 'sorting_metrics.npz')
PARTIES = ((0, 1), (2, 3))
POPULATIONS = range(DATA['objs'].shape[0])


def _sets(i):
    """Pop sets and ref sets in the npz's order (the golden 'self' reference is the population)."""
    F = DATA['objs'][i]
    selected = F[mpselect(F, PARTIES)]
    refs = [F, DATA['objs'].reshape(-1, 4), F[:20], selected]
    return [F, selected], refs


@pytest.mark.parametrize('i', POPULATIONS)
def test_party_hv_and_mphv_reference_semantics(i):
    pops, refs = _sets(i)
    for a, S in enumerate(pops):
        for b, Ref in enumerate(refs):
            expected = DATA['hv'][i, a, b]
            hv = party_hypervolumes(S, Ref, PARTIES, zero_range='nan')
            np.testing.assert_allclose(hv, expected[:2], rtol=0, atol=1e-12)
            np.testing.assert_allclose(min_hv(S, Ref, PARTIES, zero_range='nan'), expected[2],
                                       rtol=0, atol=1e-12)


@pytest.mark.parametrize('i', POPULATIONS)
def test_three_objective_hv(i):
    F = DATA['objs'][i][:, :3]
    assert abs(normalised_hv(F, F, zero_range='nan') - DATA['hv_3obj'][i]) <= 1e-12


def test_recommended_rule_replaces_the_golden_nans():
    # Population 8's MPSELECT set is one row with negative objectives: zero range for both
    # parties' reference. MATLAB gives NaN (and MPHV = min(1, NaN, NaN) = 1); M3 gives numbers.
    pops, refs = _sets(8)
    assert np.isnan(DATA['hv'][8, 1, 3, :2]).all() and DATA['hv'][8, 1, 3, 2] == 1.0
    hv = party_hypervolumes(pops[1], refs[3], PARTIES)
    assert np.isfinite(hv).all()
    # Where the golden value is finite the two rules agree.
    for a, S in enumerate(pops):
        for b, Ref in enumerate(refs):
            expected = DATA['hv'][8, a, b][:2]
            finite = np.isfinite(expected)
            np.testing.assert_allclose(party_hypervolumes(S, Ref, PARTIES)[finite], expected[finite],
                                       rtol=0, atol=1e-12)
