"""Run-time benchmark of the six optimisers on Case 1 (paper preset), against pymoo's NSGA-II.

One 80,000-evaluation run of every algorithm (paper variant) and one of pymoo's NSGA-II on the
same objective function with the same settings (population 105, SBX eta 20 with probability 1,
PM eta 20 with per-gene probability 1/D; once without duplicate elimination, as our NSGA-II,
and once with pymoo's default elimination), all in this
process after a warm-up run (numba compilation excluded). Prints seconds per run and ratios,
plus the extrapolated wall time of the full experiment (6 cases × 6 algorithms × 30 runs) on
this machine's cores. Goals: BPAIMA <= 0.6 s/run; our NSGA-II >= 8× faster than pymoo's.

    .venv/bin/python bench/run_speed.py [--repeat 3] [--evaluations 80000]
"""
import argparse
import os
import time

import numpy as np

from bpuav_planner.algorithms import ALGORITHMS, LABELS, optimize
from bpuav_planner.model import build_problem, load_preset


def _pymoo_nsga2(problem, evaluations: int, seed: int, dedup: bool) -> float:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.optimize import minimize

    class Wrapped(Problem):
        def __init__(self):
            super().__init__(n_var=problem.n_var, n_obj=problem.n_obj, xl=problem.lower, xu=problem.upper)

        def _evaluate(self, X, out, *args, **kwargs):
            out['F'] = problem.evaluate(X)

    algo = NSGA2(pop_size=105, crossover=SBX(eta=20, prob=1.0),
                 mutation=PM(eta=20, prob_var=1.0 / problem.n_var), eliminate_duplicates=dedup)
    t0 = time.perf_counter()
    minimize(Wrapped(), algo, ('n_eval', evaluations), seed=seed, verbose=False)
    return time.perf_counter() - t0


def main() -> None:
    """Time every algorithm and pymoo's NSGA-II on Case 1 and print the ratios."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--evaluations', type=int, default=80000)
    ap.add_argument('--repeat', type=int, default=3, help='runs per algorithm (the median is reported)')
    args = ap.parse_args()
    problem = build_problem(load_preset('paper'), case=1)
    rows = np.random.default_rng(0).random((args.evaluations, problem.n_var))
    X = problem.lower + (problem.upper - problem.lower) * rows
    problem.evaluate(X[:10])
    t0 = time.perf_counter()
    problem.evaluate(X)
    model = time.perf_counter() - t0
    print(f'model alone: {args.evaluations} evaluations in one batch: {model:.3f} s')
    times = {}
    for a in ALGORITHMS:
        optimize(problem, a, evaluations=2000, seed=1, variant='paper')
        runs = []
        for seed in range(1, args.repeat + 1):
            t0 = time.perf_counter()
            optimize(problem, a, evaluations=args.evaluations, seed=seed, variant='paper', record_history=False)
            runs.append(time.perf_counter() - t0)
        times[a] = float(np.median(runs))
        print(f'{LABELS[a]:10s} {times[a]:.3f} s/run  (runs: {" ".join(f"{r:.3f}" for r in runs)})')
    _pymoo_nsga2(problem, 2000, 0, False)
    for dedup in (False, True):
        pymoo = float(np.median([_pymoo_nsga2(problem, args.evaluations, s, dedup)
                                 for s in range(1, args.repeat + 1)]))
        label = 'pymoo default, duplicates eliminated' if dedup else 'no duplicate elimination, as ours'
        print(f'pymoo NSGA-II ({label}): {pymoo:.3f} s/run; ratio to our NSGA-II {pymoo / times["nsga2"]:.1f}x '
              f'(goal >= 8x)')
    print(f'BPAIMA: {times["bpaima"]:.3f} s/run (goal <= 0.6 s); algorithm overhead beyond the model '
          f'{times["bpaima"] - model:.3f} s')
    cores = os.cpu_count() or 1
    full = 30 * 6 * sum(times.values()) / cores
    print(f'full experiment 6 cases x 6 algorithms x 30 runs on {cores} cores: about {full / 60:.1f} min '
          f'(case 1 timings; goal <= 6 min)')


if __name__ == '__main__':
    main()
