"""Numba kernels of the immune algorithms' variation: distinct index draws and batched DE crossover.

The ops layer's ``de_rand1``/``de_rand2`` take one (CR, F) per call; BPAIMA mixes three
strategies in every generation, so its crossover runs here in one pass with per-row (CR, F),
and the polynomial mutation stays the ops layer's (one call per generation).
"""
from __future__ import annotations

import numpy as np

from bpuav_planner._jit import jit


@jit
def _distinct_kernel(u, n):
    m, k = u.shape
    out = np.empty((m, k), dtype=np.int64)
    used = np.empty(k, dtype=np.int64)
    for i in range(m):
        for j in range(k):
            r = min(int(u[i, j] * (n - j)), n - j - 1)
            # Shift past the used indices in ascending order: a uniform pick among the unused.
            for t in range(j):
                if r >= used[t]:
                    r += 1
            pos = j
            while pos > 0 and used[pos - 1] > r:
                used[pos] = used[pos - 1]
                pos -= 1
            used[pos] = r
            out[i, j] = r
    return out


def distinct_indices(u: np.ndarray, n: int) -> np.ndarray:
    """Rows of k distinct indices in 0..n−1 from uniforms u (m, k): ``randperm(n, k)`` per row (§6.9).

    Index j of a row is the ``floor(u_j·(n − j))``-th unused index; needs ``n >= k``.
    """
    return _distinct_kernel(np.ascontiguousarray(u, dtype=np.float64), int(n))


@jit
def _de_rows_kernel(X, sources, idx, cr, f, pairs, u_site, forced):
    m = sources.shape[0]
    D = X.shape[1]
    Y = np.empty((m, D))
    for i in range(m):
        c = sources[i]
        any_site = False
        for j in range(D):
            if u_site[i, j] < cr[i]:
                any_site = True
                break
        for j in range(D):
            take = u_site[i, j] < cr[i] if any_site else j == forced[i]
            y = X[c, j]
            if take:
                # Same operation order as OperatorDE2: C + (F·(A1−A2) + F·(A3−A4)).
                diff = f[i] * (X[idx[i, 0], j] - X[idx[i, 1], j])
                if pairs[i] == 2:
                    diff = diff + f[i] * (X[idx[i, 2], j] - X[idx[i, 3], j])
                y = y + diff
            Y[i, j] = y
    return Y


def de_rows(X: np.ndarray, sources: np.ndarray, idx: np.ndarray, cr: np.ndarray, f: np.ndarray,
            pairs: np.ndarray, u_site: np.ndarray, forced: np.ndarray) -> np.ndarray:
    """DE clone/1/bin or clone/2/bin crossover of row ``X[sources[i]]`` with its own CR, F (§5.6.3).

    ``idx`` (m, 4) difference-vector rows (the last two used where ``pairs == 2``), ``u_site``
    (m, D) crossover uniforms, ``forced`` (m,) the gene set only when no site is (F5).
    Mutation is not applied here.
    """
    return _de_rows_kernel(np.ascontiguousarray(X), np.ascontiguousarray(sources, dtype=np.int64),
                           np.ascontiguousarray(idx, dtype=np.int64), np.ascontiguousarray(cr, dtype=np.float64),
                           np.ascontiguousarray(f, dtype=np.float64), np.ascontiguousarray(pairs, dtype=np.int64),
                           np.ascontiguousarray(u_site, dtype=np.float64), np.ascontiguousarray(forced, dtype=np.int64))
