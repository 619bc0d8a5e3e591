"""The MPUAV1-12 suite and the ``mpuav`` experiment preset (docs/algorithms.md §7.7)."""
import json
import math

import numpy as np
import pytest

from bpuav_planner.algorithms import ALGORITHMS, settings_for
from bpuav_planner.experiment import mpuav, runner, stored
from bpuav_planner.metrics import party_hypervolumes
from bpuav_planner.model import build_problem, generate_city, load_preset


def test_cases_map_to_the_two_maps_and_the_six_objective_sets():
    assert [mpuav.mpuav_case(c) for c in (1, 6, 7, 12)] == [(12, 1), (12, 6), (121314, 1), (121314, 6)]
    for bad in (0, 13, 1.5, True):
        with pytest.raises(ValueError, match='case'):
            mpuav.mpuav_case(bad)
    for c in range(1, 7):
        assert mpuav.mpuav_problem(c).objective_names == mpuav.mpuav_problem(c + 6).objective_names


def test_exp_uav_flight_setting():
    """Goal (45, 45), α 60°, β 45°, v 20, y-genes [−1, 3] (the stored workspaces' bounds): D = 88."""
    for seed in mpuav.MAP_SEEDS:
        s = mpuav.mpuav_scenario(seed)
        assert (s.start, s.goal) == ((0, 0), (44, 44))
        assert math.isclose(s.alpha_max, math.pi / 3) and math.isclose(s.beta_max, math.pi / 4)
        assert s.uav.v == 20.0 and s.max_altitude == 141.0
    p = mpuav.mpuav_problem(1)
    assert p.n_var == 88
    assert set(p.lower[:43]) == {-1.0} and set(p.upper[:43]) == {3.0}


def test_map_seeds():
    """Seed 12 is the authors' map (main_2.m's, docs/model.md §1.10); 121314 is another draw of the generator."""
    m12, m2 = mpuav.mpuav_scenario(12), load_preset('main2')
    np.testing.assert_array_equal(m12.buildings, m2.buildings)
    np.testing.assert_array_equal(m12.population, m2.population)
    other = mpuav.mpuav_scenario(121314)
    assert not np.array_equal(other.buildings, m12.buildings)
    np.testing.assert_array_equal(other.traffic > 0, m12.traffic > 0)     # same roads
    # the flight setting differs from main_2.m's in v, beta_max and the y-genes' lower bound
    assert (m12.start, m12.goal, m12.alpha_max, m12.max_altitude) == (m2.start, m2.goal, m2.alpha_max, m2.max_altitude)
    assert (m2.uav.v, m2.beta_max) == (10.0, math.pi / 6)
    assert build_problem(m2, case=1).n_var == mpuav.mpuav_problem(1).n_var == 88


STORED = np.load(stored.STORED_FILE)


@pytest.mark.parametrize('epoch,seed,case', [('e1', 12, 1), ('e2', 121314, 7)])
def test_maps_and_setting_reproduce_the_stored_workspaces(epoch, seed, case):
    """data_2.m under MATLAB rng(seed) as saved with the stored results, and exp_UAV.m's data struct."""
    assert int(STORED[f'{epoch}_data_seed']) == seed
    s = mpuav.mpuav_scenario(seed)
    np.testing.assert_allclose(s.population, STORED[f'{epoch}_population'], rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.traffic, STORED[f'{epoch}_traffic'], rtol=0, atol=1e-12)
    stored_b = STORED[f'{epoch}_buildings']
    np.testing.assert_array_equal(s.buildings, stored_b[:50, :50])
    footprints = generate_city(seed).footprints
    np.testing.assert_array_equal(footprints[:stored_b.shape[0], :stored_b.shape[1]], stored_b)
    assert not footprints[stored_b.shape[0]:].any() and not footprints[:, stored_b.shape[1]:].any()
    p = mpuav.mpuav_problem(case)
    np.testing.assert_array_equal(p.lower, STORED[f'{epoch}_lb'])
    np.testing.assert_array_equal(p.upper, STORED[f'{epoch}_ub'])
    assert (s.uav.v, s.alpha_max, s.beta_max) == (float(STORED[f'{epoch}_v']), float(STORED[f'{epoch}_alpha']),
                                                  float(STORED[f'{epoch}_beta']))
    assert tuple(int(g) - 1 for g in STORED[f'{epoch}_goal']) == s.goal


@pytest.mark.parametrize('epoch', ['e1', 'e2'])
def test_what_the_stored_tables_hold(epoch):
    """mean_sum = party 1 + party 2 of mean_both; score1..3 are the last case's runs; std with ddof 1."""
    mean_sum, mean_both = STORED[f'{epoch}_mean_sum'], STORED[f'{epoch}_mean_both']
    np.testing.assert_allclose(mean_both[0::2] + mean_both[1::2], mean_sum, rtol=0, atol=1e-15)
    s1, s2, s3 = STORED[f'{epoch}_score1'], STORED[f'{epoch}_score2'], STORED[f'{epoch}_score3']
    np.testing.assert_array_equal(s1 + s2, s3)
    np.testing.assert_allclose(s3.mean(axis=0), mean_sum[-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(s3.std(axis=0, ddof=1), STORED[f'{epoch}_std_sum'][-1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(s1.mean(axis=0), mean_both[-2], rtol=0, atol=1e-15)
    assert list(mean_sum.argmax(axis=1)) == [6] * 6          # MPIA has the best mean in every case


def test_sum_hv_is_the_sum_of_the_party_hvs_against_the_ideal_point():
    rng = np.random.default_rng(2)
    ideal = mpuav.ideal_point(3)
    S = ideal * rng.uniform(0.3, 1.2, (40, 4))
    want = party_hypervolumes(S, ideal[None, :], ((0, 1), (2, 3))).sum()
    assert mpuav.sum_hv(S, 3) == want == mpuav.sum_hv(S, 9)
    assert 0.0 < want < 2.0
    assert mpuav.sum_hv(np.empty((0, 4)), 1) == 0.0
    assert mpuav.HV_IDEAL_POINTS.shape == (6, 4) and mpuav.NONIDEAL_VALUES.shape == (6, 4)


def test_preset_cases_budget_and_overrides():
    p = runner.make_preset('mpuav')
    assert p.cases == tuple(range(1, 13)) and p.evaluations == 100000 and len(p.seeds) == 30
    assert p.variant == 'reference' and 'mpia' in p.algorithms
    assert runner.make_preset('mpuav', cases=[12]).cases == (12,)
    with pytest.raises(runner.ExperimentError, match='cases'):
        runner.make_preset('mpuav', cases=[13])
    with pytest.raises(runner.ExperimentError, match='cases'):
        runner.make_preset('paper', cases=[7])
    tasks = runner.tasks(runner.make_preset('mpuav', cases=[1], runs=1))
    assert [t.get('overrides') for t in tasks] == [mpuav.REPOSITORY_SETTINGS.get(a) for a in ALGORITHMS]
    assert [t['algorithm'] for t in tasks if 'overrides' in t] == ['bpnnia', 'bpheia', 'bpaima', 'mpia']
    assert tasks[-1]['overrides'] == {'activation': 'party_cover', 'retry_cap': 0}
    assert tasks[3]['overrides'] == {'n_active': 20, 'n_clone_sources': 20, 'retry_cap': 0}
    # Every override is a valid setting of its algorithm.
    for t in tasks:
        settings_for(t['algorithm'], 'reference', **t.get('overrides', {}))
    assert all('overrides' not in t for t in runner.tasks(runner.make_preset('paper', cases=[1], runs=1)))


def test_a_small_mpuav_experiment_runs_mpia_as_mpia2(tmp_path, monkeypatch):
    seen = []
    original = runner.optimize

    def spy(problem, algorithm, **kwargs):
        seen.append((algorithm, problem.n_var, kwargs.get('activation')))
        return original(problem, algorithm, **kwargs)
    monkeypatch.setattr(runner, 'optimize', spy)
    preset = runner.make_preset('mpuav', cases=[7], algorithms=['mpia', 'bpnnia'], runs=1, evaluations=400)
    path = runner.run_experiment(tmp_path, preset, workers=1, progress=False)
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert sorted(seen) == [('bpnnia', 88, None), ('mpia', 88, 'party_cover')]
    assert {(r['case'], r['scenario']) for r in records} == {(7, 'mpuav')}
    assert [r['overrides'] for r in records if r['algorithm'] == 'mpia'] == [mpuav.REPOSITORY_SETTINGS['mpia']]
