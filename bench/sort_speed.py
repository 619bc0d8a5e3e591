"""Speed of nd_sort against the naive twins, measured in one process (ratios, not absolute claims).

Usage: NUMBA_CACHE_DIR=.numba_cache .venv/bin/python bench/sort_speed.py
Cases: 210 x 4 (NSGA-II's merged population), 10,000 x 2 (sweep path), the same 10,000 points
with a constant third objective (same layers through the general ENS path).
"""
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'test'))
import naive_ops  # noqa: E402

from bpuav_planner.ops import nd_sort  # noqa: E402


def _best_of(fn, repeats):
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> None:
    rng = np.random.default_rng(0)
    F4 = rng.random((210, 4))
    F2 = rng.random((10_000, 2))
    F3 = np.column_stack([F2, np.zeros(len(F2))])
    nd_sort(F4), nd_sort(F2), nd_sort(F3)  # compile / load the cache outside the timings

    t_fast, (front, _) = _best_of(lambda: nd_sort(F4), 200)
    t_naive, (expected, _) = _best_of(lambda: naive_ops.nd_sort(F4), 3)
    assert (front == expected).all()
    print(f'210x4     nd_sort {t_fast * 1e6:9.1f} us   naive twin (pure Python) {t_naive * 1e3:9.1f} ms'
          f'   ratio {t_naive / t_fast:8.0f}x')

    t_two, (front2, _) = _best_of(lambda: nd_sort(F2), 20)
    t_ens, (front3, _) = _best_of(lambda: nd_sort(F3), 5)
    t_matrix, (expected2, _) = _best_of(lambda: naive_ops.nd_sort_matrix(F2), 1)
    assert (front2 == expected2).all() and (front3 == expected2).all()
    print(f'10000x2   nd_sort {t_two * 1e3:9.2f} ms   naive twin (numpy dominance matrix) '
          f'{t_matrix:7.2f} s   ratio {t_matrix / t_two:8.0f}x')
    print(f'10000x2+0 nd_sort via ENS-BS {t_ens * 1e3:9.2f} ms   sweep speed-up {t_ens / t_two:6.1f}x'
          f'   ({front2.max()} layers)')


if __name__ == '__main__':
    main()
