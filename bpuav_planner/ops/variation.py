"""Variation operators: SBX (``GA.m``, ``OperatorGAhalf.m``), polynomial mutation, DE (spec §5.6).

Random numbers come from the ``rng`` argument (``np.random.Generator``) in whole blocks, in the
order each docstring lists (C order within a block); the arithmetic runs in numba kernels. The
unused draws of the reference (the per-pair ``q > proC`` test with ``proC = 1``) are not made.
Bit-matching MATLAB's streams is not a goal (spec §9.3 F7).
"""
from typing import Optional

import numpy as np
from numpy.typing import ArrayLike

from bpuav_planner._jit import jit
from bpuav_planner.ops.inputs import OpsInputError, as_bounds, as_matrix

SBX_FORMS = ('reference', 'standard')
"""SBX exponents for mu > 0.5: ``'reference'`` GA.m's -2/(eta_c+1) (§9.3 F1), ``'standard'`` -1/(eta_c+1)."""


@jit
def _sbx_kernel(P1, P2, mu, s, w, eta_c, upper_exponent, both):
    n, d = P1.shape
    children = np.empty((2 * n if both else n, d), dtype=np.float64)
    for i in range(n):
        for j in range(d):
            if w[i, j] < 0.5:
                beta = 1.0
            else:
                if mu[i, j] <= 0.5:
                    beta = (2.0 * mu[i, j]) ** (1.0 / (eta_c + 1.0))
                else:
                    beta = (2.0 - 2.0 * mu[i, j]) ** (upper_exponent / (eta_c + 1.0))
                if s[i, j] == 1:
                    beta = -beta
            mid = (P1[i, j] + P2[i, j]) / 2.0
            half = beta * (P1[i, j] - P2[i, j]) / 2.0
            children[i, j] = mid + half
            if both:
                children[n + i, j] = mid - half
    return children


@jit
def _pm_kernel(X, lower, upper, site_u, mu, prob, eta_m):
    """Clip to the bounds, then mutate the genes with ``site_u < prob`` (spec §5.6.1)."""
    n, d = X.shape
    Y = np.empty_like(X)
    power = 1.0 / (eta_m + 1.0)
    for i in range(n):
        for j in range(d):
            lo = lower[j]
            span = upper[j] - lo
            x = min(max(X[i, j], lo), upper[j])
            # A fixed variable (span 0) stays put: the formula would divide by zero.
            if site_u[i, j] < prob and span > 0.0:
                u = mu[i, j]
                if u <= 0.5:
                    d1 = (x - lo) / span
                    inner = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1) ** (eta_m + 1.0)
                    x += span * (inner ** power - 1.0)
                else:
                    d2 = (upper[j] - x) / span
                    inner = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2) ** (eta_m + 1.0)
                    x += span * (1.0 - inner ** power)
            Y[i, j] = x
    return Y


@jit
def _de_kernel(C, diff, u, forced, CR):
    """Binomial crossover of ``C + diff`` into C; the forced gene only when no site is set (F5)."""
    n, d = C.shape
    Y = C.copy()
    for i in range(n):
        any_site = False
        for j in range(d):
            if u[i, j] < CR:
                Y[i, j] += diff[i, j]
                any_site = True
        if not any_site:
            Y[i, forced[i]] += diff[i, forced[i]]
    return Y


def _parents(P, lower, upper) -> tuple:
    X = as_matrix('P', P)
    if X.shape[1] == 0:
        raise OpsInputError('P', 'needs at least one decision variable')
    lo, up = as_bounds(lower, upper, X.shape[1])
    return X, lo, up


def _mutate(rng, X, lo, up, eta_m, prob) -> np.ndarray:
    site_u = rng.random(X.shape)
    mu = rng.random(X.shape)
    return _pm_kernel(X, lo, up, site_u, mu, float(prob), float(eta_m))


def _sbx(rng, X, lo, up, eta_c, eta_m, upper_exponent, both) -> np.ndarray:
    n = X.shape[0] // 2
    shape = (n, X.shape[1])
    mu = rng.random(shape)
    s = rng.integers(0, 2, size=shape, dtype=np.int64)
    w = rng.random(shape)
    children = _sbx_kernel(np.ascontiguousarray(X[:n]), np.ascontiguousarray(X[n:2 * n]),
                           mu, s, w, float(eta_c), upper_exponent, both)
    return _mutate(rng, children, lo, up, eta_m, 1.0 / X.shape[1])


def sbx_ga(rng: np.random.Generator, P: ArrayLike, lower: ArrayLike, upper: ArrayLike,
           eta_c: float = 20, eta_m: float = 20, form: str = 'reference') -> np.ndarray:
    """``GA.m`` (spec §5.6.1): SBX on pairs (P[i], P[n + i]), n = floor(N/2), then mutation.

    Returns 2n children ``[children A of all pairs; children B of all pairs]``; with N odd the
    last row of P is unused. ``form='reference'`` uses GA.m's -2/(eta_c+1) exponent for
    mu > 0.5, ``'standard'`` the textbook -1/(eta_c+1) (§9.3 F1). Draws: mu (n, D),
    s = integers(0, 2) (n, D), w (n, D), then the mutation's site_u (2n, D), mu' (2n, D).
    """
    if form not in SBX_FORMS:
        raise OpsInputError('form', f'expected one of {SBX_FORMS}, got {form!r}')
    X, lo, up = _parents(P, lower, upper)
    return _sbx(rng, X, lo, up, eta_c, eta_m, -2.0 if form == 'reference' else -1.0, True)


def sbx_half(rng: np.random.Generator, P: ArrayLike, lower: ArrayLike, upper: ArrayLike,
             eta_c: float = 20, eta_m: float = 20) -> np.ndarray:
    """``OperatorGAhalf.m`` (spec §5.6.2): standard SBX, only child A of each pair, then mutation.

    Pairs (P[i], P[n + i]), n = floor(N/2); returns n children. Draws: mu (n, D),
    s = integers(0, 2) (n, D), w (n, D), then the mutation's site_u (n, D), mu' (n, D).
    """
    X, lo, up = _parents(P, lower, upper)
    return _sbx(rng, X, lo, up, eta_c, eta_m, -1.0, False)


def polynomial_mutation(rng: np.random.Generator, X: ArrayLike, lower: ArrayLike,
                        upper: ArrayLike, eta_m: float = 20,
                        prob: Optional[float] = None) -> np.ndarray:
    """Polynomial mutation of every row of X (spec §5.6.1): clip, then mutate with ``prob``.

    ``prob`` is the per-gene probability, default 1/D (``proM / D`` with proM = 1). Draws:
    site_u (n, D), then mu' (n, D). Genes whose bounds coincide stay at the bound.
    """
    M, lo, up = _parents(X, lower, upper)
    p = 1.0 / M.shape[1] if prob is None else float(prob)
    if not 0.0 <= p <= 1.0:
        raise OpsInputError('prob', f'must lie in [0, 1], got {prob!r}')
    return _mutate(rng, M, lo, up, eta_m, p)


def _de(rng, C, diff, CR, lo, up, eta_m) -> np.ndarray:
    u = rng.random(C.shape)
    forced = rng.integers(0, C.shape[1], size=C.shape[0], dtype=np.int64)
    Y = _de_kernel(C, diff, u, forced, float(CR))
    return _mutate(rng, Y, lo, up, eta_m, 1.0 / C.shape[1])


def _de_inputs(C, others, lower, upper) -> tuple:
    base, lo, up = _parents(C, lower, upper)
    vectors = []
    for name, A in others:
        V = as_matrix(name, A)
        if V.shape != base.shape:
            raise OpsInputError(name, f'expected shape {base.shape} like C, got {V.shape}')
        vectors.append(V)
    return base, vectors, lo, up


def de_rand1(rng: np.random.Generator, C: ArrayLike, A1: ArrayLike, A2: ArrayLike, CR: float,
             F: float, lower: ArrayLike, upper: ArrayLike, eta_m: float = 20) -> np.ndarray:
    """DE "clone/1/bin" of ``OperatorDE.m`` (spec §5.6.3), one independent target per row.

    ``y = C; y[site] += F (A1 - A2)[site]`` with ``site = u < CR`` and, only for a row where no
    site is set, the gene ``forced`` (§9.3 F5); then polynomial mutation. All arrays (n, D).
    Draws: u (n, D), forced = integers(0, D) (n,) (drawn for every row, used where needed),
    then the mutation's site_u (n, D), mu' (n, D).
    """
    base, (V1, V2), lo, up = _de_inputs(C, (('A1', A1), ('A2', A2)), lower, upper)
    return _de(rng, base, float(F) * (V1 - V2), CR, lo, up, eta_m)


def de_rand2(rng: np.random.Generator, C: ArrayLike, A1: ArrayLike, A2: ArrayLike, A3: ArrayLike,
             A4: ArrayLike, CR: float, F: float, lower: ArrayLike, upper: ArrayLike,
             eta_m: float = 20) -> np.ndarray:
    """DE "clone/2/bin" of ``OperatorDE2.m`` (spec §5.6.3): ``y[site] += F(A1-A2) + F(A3-A4)``.

    Same draws and forced-gene rule as :func:`de_rand1`.
    """
    base, (V1, V2, V3, V4), lo, up = _de_inputs(
        C, (('A1', A1), ('A2', A2), ('A3', A3), ('A4', A4)), lower, upper)
    return _de(rng, base, float(F) * (V1 - V2) + float(F) * (V3 - V4), CR, lo, up, eta_m)
