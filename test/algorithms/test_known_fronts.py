"""Known-front suite (spec §8): every algorithm reaches the common Pareto front of MPMOP problems.

Budget: D = 10, 2000·D evaluations for 2-party and 3000·D for 3-party problems (the budgets of
the reference's stored MPMOP runs, §8.4), population 105, common set = MPSELECT. Thresholds are
about 2-10× the worst IGD measured over seeds 1..5 for any of the five multiparty algorithms in
either variant, and above the §8.4 means (MPMOP1 2.5e-5, MPMOP3 0.025-0.031, MPMOP4 0.048-0.057,
MPMOP6 0.020, MPMOP7 5e-6, MPMOP11 0.018-0.020). Measured worst cases (5 seeds): MPMOP1 1.1e-4,
MPMOP3 0.081, MPMOP4 0.073, MPMOP6 0.030, MPMOP7 7.5e-5, MPMOP11 0.023; NSGA-II is 0.07-12.
"""
from functools import lru_cache

import numpy as np
import pytest

from bpuav_planner.algorithms import ALGORITHMS, VARIANTS, optimize
from bpuav_planner.benchmarks import mpmop
from bpuav_planner.metrics import igd_gd

THRESHOLDS = {'MPMOP1': 1e-3, 'MPMOP3': 0.15, 'MPMOP4': 0.15, 'MPMOP6': 0.06, 'MPMOP7': 1e-3, 'MPMOP11': 0.05}
MULTIPARTY = [a for a in ALGORITHMS if a != 'nsga2']


@lru_cache(maxsize=None)
def _front(name):
    p = mpmop(name)
    return p, p.common_front()[1]


@lru_cache(maxsize=None)
def igd(name, algorithm, variant, seed):
    """IGD of one run's common set against the analytic common front (cached)."""
    p, pf = _front(name)
    budget = (2000 if len(p.party_columns) == 2 else 3000) * p.n_var
    res = optimize(p, algorithm, evaluations=budget, seed=seed, variant=variant, record_history=False)
    return igd_gd(pf, res.F[res.common], p.party_columns)[0]


@pytest.mark.parametrize('name', sorted(THRESHOLDS))
@pytest.mark.parametrize('variant', VARIANTS)
@pytest.mark.parametrize('algorithm', MULTIPARTY)
def test_common_front_igd_below_threshold(name, algorithm, variant):
    assert igd(name, algorithm, variant, 1) < THRESHOLDS[name]


@pytest.mark.parametrize('name', ['MPMOP1', 'MPMOP6', 'MPMOP11'])
@pytest.mark.parametrize('variant', VARIANTS)
def test_biparty_algorithms_beat_nsga2_on_the_common_front(name, variant):
    """Mean IGD over seeds 1..3: every multiparty algorithm at least 5× better than NSGA-II."""
    nsga = np.mean([igd(name, 'nsga2', variant, s) for s in (1, 2, 3)])
    for algorithm in MULTIPARTY:
        assert 5 * np.mean([igd(name, algorithm, variant, s) for s in (1, 2, 3)]) < nsga, algorithm
