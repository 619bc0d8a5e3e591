"""Exact hypervolume and the reference's per-party normalised HV, meanHV and MPHV (docs/algorithms.md §7.2, §7.3).

Minimisation. ``hypervolume`` is exact for 1, 2 and 3 objectives (the reference ``HV.m`` is
exact for m < 4 and Monte Carlo above, which the UAV study never reaches).
"""
import numpy as np
from numpy.typing import ArrayLike

from bpuav_planner._jit import jit
from bpuav_planner.ops.inputs import OpsInputError, PartyColumns, as_matrix, as_party_columns
from bpuav_planner.ops.uniq import lex_argsort_kernel

ZERO_RANGE_RULES = ('zero', 'nan')
"""``'zero'``: recommendation M3 (a zero-range objective normalises to 0); ``'nan'``: MATLAB's 0/0."""


@jit
def _hv2_kernel(S, r0, r1):
    """Staircase area: sort by the first objective (ties by the second), sweep the best second."""
    order = lex_argsort_kernel(S)
    area = 0.0
    best = r1
    for p in range(order.shape[0]):
        x = S[order[p], 0]
        y = S[order[p], 1]
        if x < r0 and y < best:
            area += (r0 - x) * (best - y)
            best = y
    return area


@jit
def _hv3_kernel(S, ref):
    """Slices along the third objective; the 2-D front of each slice is kept sorted by x.

    ``xs``/``ys`` hold the slice's non-dominated (x, y) with x ascending and y descending, and
    ``area`` their staircase area, updated per insertion; O(n^2) overall.
    """
    n = S.shape[0]
    order = np.argsort(S[:, 2], kind='mergesort')
    xs = np.empty(n + 1, dtype=np.float64)
    ys = np.empty(n + 1, dtype=np.float64)
    size = 0
    area = 0.0
    volume = 0.0
    for p in range(n):
        i = order[p]
        x = S[i, 0]
        y = S[i, 1]
        z = S[i, 2]
        if z >= ref[2]:
            break
        # A point outside the box in x or y adds nothing, but its slab still counts below.
        dominated = not (x < ref[0] and y < ref[1])
        for t in range(size):
            if dominated:
                break
            dominated = xs[t] <= x and ys[t] <= y
        if not dominated:
            # Remove the points the new one dominates, then insert it at its x position.
            keep = 0
            for t in range(size):
                if not (x <= xs[t] and y <= ys[t]):
                    xs[keep] = xs[t]
                    ys[keep] = ys[t]
                    keep += 1
            size = keep
            pos = 0
            while pos < size and xs[pos] < x:
                pos += 1
            for t in range(size, pos, -1):
                xs[t] = xs[t - 1]
                ys[t] = ys[t - 1]
            xs[pos] = x
            ys[pos] = y
            size += 1
            area = 0.0
            prev_y = ref[1]
            for t in range(size):
                area += (ref[0] - xs[t]) * (prev_y - ys[t])
                prev_y = ys[t]
        next_z = ref[2]
        if p + 1 < n:
            next_z = min(S[order[p + 1], 2], ref[2])
        volume += area * (next_z - z)
    return volume


def hypervolume(S: ArrayLike, ref_point: ArrayLike) -> float:
    """Exact hypervolume of the rows of ``S`` (n, m), m <= 3, up to ``ref_point`` (docs/algorithms.md §7.2).

    Points not strictly better than the reference point in every objective add nothing.
    """
    X = as_matrix('S', S)
    ref = np.ascontiguousarray(ref_point, dtype=np.float64).reshape(-1)
    m = X.shape[1]
    if ref.shape != (m,):
        raise OpsInputError('ref_point', f'expected {m} coordinates, got {ref.shape[0]}')
    if X.shape[0] == 0:
        return 0.0
    if m == 1:
        return float(max(0.0, ref[0] - X[:, 0].min()))
    if m == 2:
        return float(_hv2_kernel(X, ref[0], ref[1]))
    if m == 3:
        return float(_hv3_kernel(X, ref))
    raise OpsInputError('S', f'exact hypervolume is implemented for 1..3 objectives, got {m}')


def hypervolume_2d(S: ArrayLike, ref_point: ArrayLike = (1.0, 1.0)) -> float:
    """Exact 2-objective hypervolume (staircase sweep of docs/algorithms.md §7.2) up to ``ref_point``."""
    X = as_matrix('S', S)
    if X.shape[1] != 2:
        raise OpsInputError('S', f'expected 2 columns, got {X.shape[1]}')
    return hypervolume(X, ref_point)


def normalised_hv(S: ArrayLike, Ref: ArrayLike, zero_range: str = 'zero') -> float:
    """``HV(S, Ref)`` of ``Metrics/HV.m`` (docs/algorithms.md §7.2) for one objective block.

    ``f_min = min(col-min of S, 0)``, ``f_max = col-max of Ref``, ``S' = (S - f_min) /
    ((f_max - f_min) * 1.1)``, rows with a coordinate > 1 dropped, exact HV to (1, ..., 1);
    an empty S' gives 0. Where ``f_max == f_min``: ``zero_range='zero'`` sets the coordinate to 0
    (recommendation M3, never NaN); ``'nan'`` keeps MATLAB's 0/0 = NaN (x/0 = inf drops the row),
    and a kept NaN coordinate makes the result NaN.
    """
    X = as_matrix('S', S)
    R = as_matrix('Ref', Ref)
    if zero_range not in ZERO_RANGE_RULES:
        raise OpsInputError('zero_range', f'expected one of {ZERO_RANGE_RULES}, got {zero_range!r}')
    if R.shape[1] != X.shape[1]:
        raise OpsInputError('Ref', f'expected {X.shape[1]} columns like S, got {R.shape[1]}')
    if X.shape[0] == 0:
        return 0.0
    if R.shape[0] == 0:
        raise OpsInputError('Ref', 'the reference set is empty')
    f_min = np.minimum(X.min(axis=0), 0.0)
    f_max = R.max(axis=0)
    scale = (f_max - f_min) * 1.1
    with np.errstate(divide='ignore', invalid='ignore'):
        N = (X - f_min) / scale
    if zero_range == 'zero':
        N[:, scale == 0.0] = 0.0
    N = N[~(N > 1.0).any(axis=1)]
    if N.shape[0] == 0:
        return 0.0
    if np.isnan(N).any():
        return float('nan')
    return hypervolume(N, np.ones(N.shape[1]))


def party_hypervolumes(S: ArrayLike, Ref: ArrayLike, party_columns: PartyColumns,
                       zero_range: str = 'zero') -> np.ndarray:
    """(K,) normalised HV of each party's objective block, ``HV(S_k, Ref_k)`` (docs/algorithms.md §7.2, §7.3).

    ``zero_range`` as in :func:`normalised_hv`; the default 'zero' is recommendation M3.
    """
    X = as_matrix('S', S)
    R = as_matrix('Ref', Ref)
    groups = as_party_columns(party_columns, X.shape[1])
    if R.shape[1] != X.shape[1]:
        raise OpsInputError('Ref', f'expected {X.shape[1]} columns like S, got {R.shape[1]}')
    return np.array([normalised_hv(X[:, list(cols)], R[:, list(cols)], zero_range)
                     for cols in groups], dtype=np.float64)


def mean_hv(S: ArrayLike, Ref: ArrayLike, party_columns: PartyColumns,
            zero_range: str = 'zero') -> float:
    """The paper's meanHV: mean over the parties of :func:`party_hypervolumes` (docs/switches.md §9.5 M1)."""
    return mean_of_parties(party_hypervolumes(S, Ref, party_columns, zero_range))


def min_hv(S: ArrayLike, Ref: ArrayLike, party_columns: PartyColumns,
           zero_range: str = 'zero') -> float:
    """The code's ``MPHV``: ``min(1, HV_0, ..., HV_{K-1})``, NaN ignored like MATLAB (docs/algorithms.md §7.3)."""
    return min_of_parties(party_hypervolumes(S, Ref, party_columns, zero_range))


def mean_of_parties(hv: np.ndarray) -> float:
    """meanHV from the parties' HVs already computed (a table scores one set three ways from one ``hv``)."""
    return float(np.mean(hv))


def min_of_parties(hv: np.ndarray) -> float:
    """MPHV from the parties' HVs already computed: ``min(1, hv...)``, NaN ignored."""
    return float(np.nanmin(np.append(hv, 1.0)))
