"""Crowding distance per front, with the repository's three denominators plus recommendation F3.

docs/algorithms.md §5.4. For every finite front and every objective m (in order 0..M-1): sort the front's
members by objective m, stable; the first and last get ``inf`` (an assignment, so it overwrites an
earlier NaN); every interior member adds ``(F[next, m] - F[prev, m]) / den_m``. Rows with front
``UNRANKED`` keep 0. The variants differ only in ``den_m``:

* ``'nan'``   (OptAll, OptMPNDS, OptMPNDS2): ``max - min``; a constant objective gives 0/0 = NaN;
* ``'eps64'`` (MPNNIA, MPHEIA): ``(max + 1e-64) - min + 1e-64``; a constant objective gives 0;
* ``'aima'``  (MPAIMA): ``(max + 1e-64) - min``; NaN unless the objective is identically 0;
* ``'zero'``  (recommendation F3): ``max - min``, and a zero-range objective adds 0;
* ``'eps32'`` (the MPIA repository's MPAIMA): ``(max + 1e-64) - min + 1e-32``; a constant objective gives 0.
"""
import numpy as np
from numpy.typing import ArrayLike

from bpuav_planner._jit import jit
from bpuav_planner.ops.inputs import OpsInputError, as_matrix
from bpuav_planner.ops.sorting import UNRANKED

CROWDING_VARIANTS = ('nan', 'eps64', 'aima', 'zero', 'eps32')
"""Accepted ``variant`` names of :func:`crowding_distance`, in the kernel's code order."""


@jit
def _denominator(f_max, f_min, variant):
    if variant == 1:
        return (f_max + 1e-64) - f_min + 1e-64
    if variant == 2:
        return (f_max + 1e-64) - f_min
    if variant == 4:
        return (f_max + 1e-64) - f_min + 1e-32
    return f_max - f_min


@jit
def _by_front(front, unranked):
    """Row indices grouped by front ascending, index order within a front (a stable argsort).

    Fronts from the sorts lie in 1..n (or are UNRANKED, which sorts last): a counting sort then;
    any other labelling falls back to a merge sort.
    """
    n = front.shape[0]
    lowest = 0
    highest = 0
    for i in range(n):
        if front[i] != unranked:
            lowest = min(lowest, front[i])
            highest = max(highest, front[i])
    if lowest < 0 or highest > n:
        return np.argsort(front, kind='mergesort')
    start = np.zeros(highest + 2, dtype=np.int64)
    for i in range(n):
        start[highest + 1 if front[i] == unranked else front[i]] += 1
    total = 0
    for f in range(highest + 2):
        count = start[f]
        start[f] = total
        total += count
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        f = highest + 1 if front[i] == unranked else front[i]
        order[start[f]] = i
        start[f] += 1
    return order


@jit(error_model='numpy')  # 0/0 must give NaN (the reference's behaviour), not raise
def crowding_kernel(F, front, variant, unranked):
    n, n_obj = F.shape
    cd = np.zeros(n, dtype=np.float64)
    by_front = _by_front(front, unranked)
    start = 0
    while start < n:
        f = front[by_front[start]]
        stop = start
        while stop < n and front[by_front[stop]] == f:
            stop += 1
        if f != unranked:
            members = by_front[start:stop]  # ascending index order: the stable sorts' tie order
            size = stop - start
            values = np.empty(size, dtype=np.float64)
            for m in range(n_obj):
                for t in range(size):
                    values[t] = F[members[t], m]
                rank = np.argsort(values, kind='mergesort')
                den = _denominator(values.max(), values.min(), variant)
                cd[members[rank[0]]] = np.inf
                cd[members[rank[size - 1]]] = np.inf
                skip_zero_range = variant == 3 and den == 0.0
                for j in range(1, size - 1):
                    if not skip_zero_range:
                        cd[members[rank[j]]] += (values[rank[j + 1]] - values[rank[j - 1]]) / den
        start = stop
    return cd


def crowding_distance(F: ArrayLike, front: ArrayLike, variant: str = 'zero') -> np.ndarray:
    """Crowding distance (n,) of every row of ``F`` (n, M) within its front (docs/algorithms.md §5.4).

    ``front`` (n,) int64 from the sorts (``UNRANKED`` rows get 0). ``variant`` is one of
    ``'nan'``, ``'eps64'``, ``'aima'``, ``'zero'``, ``'eps32'`` (module docstring). Fronts of one or two
    members get ``inf`` for all.
    """
    M = as_matrix('F', F)
    fr = np.ascontiguousarray(front, dtype=np.int64)
    if fr.shape != (M.shape[0],):
        raise OpsInputError('front', f'expected shape ({M.shape[0]},), got {fr.shape}')
    if variant not in CROWDING_VARIANTS:
        raise OpsInputError('variant', f'expected one of {CROWDING_VARIANTS}, got {variant!r}')
    return crowding_kernel(M, fr, CROWDING_VARIANTS.index(variant), UNRANKED)
