"""Naive twins of bpuav_planner.ops / .metrics: plain Python, straight from docs/algorithms.md's wording.

Used only by the tests (and bench/sort_speed.py) to cross-check the numba kernels. Fronts use
the package's UNRANKED for "inf"; operators consume the rng in the documented draw order.
"""
import itertools
import math

import numpy as np

UNRANKED = np.iinfo(np.int64).max


def dominates(a, b) -> bool:
    """a <= b everywhere and a != b (minimisation), docs/algorithms.md §5.3."""
    return all(x <= y for x, y in zip(a, b)) and any(x < y for x, y in zip(a, b))


def nd_sort(F, n_sort=None):
    """Peel non-dominated layers off the remaining rows until min(n_sort, n) rows have one."""
    rows = [tuple(r) for r in np.asarray(F, dtype=float)]
    n = len(rows)
    target = n if n_sort is None or n_sort >= n else math.ceil(n_sort)
    front = [UNRANKED] * n
    remaining = list(range(n))
    done = 0
    last = 0
    while done < target:
        last += 1
        layer = [i for i in remaining if not any(dominates(rows[j], rows[i]) for j in remaining)]
        for i in layer:
            front[i] = last
        done += len(layer)
        remaining = [i for i in remaining if front[i] == UNRANKED]
    return np.array(front, dtype=np.int64), last


def party_ranks(F, party_columns):
    F = np.asarray(F, dtype=float)
    return np.column_stack([nd_sort(F[:, list(c)])[0] for c in party_columns]).astype(np.int64)


def mpnds(F, party_columns, n_sort=None):
    """docs/algorithms.md §5.7.1 as groups: per level L, "worst L, not all equal", then "all equal to L"."""
    R = party_ranks(F, party_columns)
    n = len(R)
    target = n if n_sort is None or n_sort >= n else n_sort
    front = [UNRANKED] * n
    done = 0
    last = 0
    for level in range(1, int(R.max()) + 1):
        for all_equal in (False, True):
            if done >= target:
                break
            group = [i for i in range(n) if R[i].max() == level and (R[i].min() == level) == all_equal]
            if group:
                last += 1
                for i in group:
                    front[i] = last
                done += len(group)
    return np.array(front, dtype=np.int64), last


def unique_rows_first(F):
    """(order, first, inverse) of MATLAB unique(F, 'rows') with Python's stable sort."""
    rows = [tuple(r) for r in np.asarray(F, dtype=float)]
    order = sorted(range(len(rows)), key=lambda i: rows[i])
    uniq = []
    first = []
    for i in order:
        if not uniq or uniq[-1] != rows[i]:
            uniq.append(rows[i])
            first.append(i)
    inverse = [uniq.index(r) for r in rows]
    return np.array(order), np.array(first, dtype=np.int64), np.array(inverse, dtype=np.int64)


def level_sort2(R, n_sort=None):
    """LevelSort2.m exactly as docs/algorithms.md §5.7.3 lists its steps."""
    R = np.asarray(R, dtype=np.int64)
    n, k = R.shape
    target = n if n_sort is None or n_sort >= n else n_sort
    _, first, inverse = unique_rows_first(R)
    U = R[first]
    cnt = [int((inverse == u).sum()) for u in range(len(U))]
    S = np.array([[int((R[:, c] < U[u, c]).sum()) for c in range(k)] for u in range(len(U))])
    best = int(np.argmin(S.sum(axis=1)))

    def level_dominates(a, b):
        if dominates(U[a], U[b]):
            return True
        sa, sb = sorted(S[a]), sorted(S[b])
        return sb[0] != 1 and sa[0] != 1 and all(x < y for x, y in zip(sa, sb))

    layer = [0] * len(U)
    layer[best] = 1
    K = 0
    while sum(c for c, f in zip(cnt, layer) if f) < target:
        K += 1
        for b in range(len(U)):
            if layer[b] == 0 and not any(layer[a] == K and level_dominates(a, b) for a in range(len(U))):
                layer[b] = K
    front = np.array([layer[inverse[i]] or UNRANKED for i in range(n)], dtype=np.int64)
    return front, max(K, 1)


def crowding_distance(F, front, variant):
    """The CrowdingDistance.m loop of docs/algorithms.md §5.4, one variant's denominator (or 'zero', F3)."""
    F = np.asarray(F, dtype=float)
    n, m = F.shape
    cd = [0.0] * n
    for f in sorted(set(int(v) for v in front) - {UNRANKED}):
        members = [i for i in range(n) if front[i] == f]
        for c in range(m):
            vals = [F[i, c] for i in members]
            hi, lo = max(vals), min(vals)
            den = {'nan': hi - lo, 'zero': hi - lo, 'eps64': (hi + 1e-64) - lo + 1e-64,
                   'aima': (hi + 1e-64) - lo, 'eps32': (hi + 1e-64) - lo + 1e-32}[variant]
            rank = sorted(range(len(members)), key=lambda t: vals[t])
            cd[members[rank[0]]] = math.inf
            cd[members[rank[-1]]] = math.inf
            for j in range(1, len(members) - 1):
                step = vals[rank[j + 1]] - vals[rank[j - 1]]
                if variant == 'zero' and den == 0:
                    continue
                cd[members[rank[j]]] += step / den if den != 0 else (math.nan if step == 0 else math.inf)
    return np.array(cd)


def tournament_selection(rng, front, cd, n):
    """Rank by (front, -cd) with NaN last inside a front; winners of draws (2j, 2j+1)."""
    def key(i):
        neg = -cd[i]
        return (int(front[i]), math.isnan(neg), 0.0 if math.isnan(neg) else neg)
    order = sorted(range(len(front)), key=key)
    rank = {i: p for p, i in enumerate(order)}
    draws = rng.integers(0, len(front), size=2 * n, dtype=np.int64)
    return np.array([a if rank[a] <= rank[b] else b for a, b in zip(draws[0::2], draws[1::2])])


def _pm_gene(x, lo, up, mu, eta):
    x = min(max(x, lo), up)
    span = up - lo
    if span > 0:
        if mu <= 0.5:
            x += span * ((2 * mu + (1 - 2 * mu) * (1 - (x - lo) / span) ** (eta + 1)) ** (1 / (eta + 1)) - 1)
        else:
            x += span * (1 - (2 * (1 - mu) + 2 * (mu - 0.5) * (1 - (up - x) / span) ** (eta + 1)) ** (1 / (eta + 1)))
    return x


def polynomial_mutation(rng, X, lower, upper, eta_m=20, prob=None):
    """Count m ~ binomial(n·D, prob), pick m genes by Floyd's algorithm, give pick t the μ' u[m + t]."""
    X = np.asarray(X, dtype=float)
    n, d = X.shape
    p = 1 / d if prob is None else prob
    m = int(rng.binomial(n * d, p))
    u = rng.random(2 * m)
    picked = []
    for t in range(m):
        j = n * d - m + t
        r = min(int(u[t] * (j + 1)), j)
        picked.append(j if r in picked else r)
    mu = dict(zip(picked, u[m:]))
    Y = [[min(max(X[i, j], lower[j]), upper[j]) for j in range(d)] for i in range(n)]
    for g, mu_g in mu.items():
        Y[g // d][g % d] = _pm_gene(Y[g // d][g % d], lower[g % d], upper[g % d], mu_g, eta_m)
    return np.array(Y, dtype=float).reshape(n, d)


def sbx(rng, P, lower, upper, eta_c=20, eta_m=20, exponent=-2.0, both=True):
    """GA.m (both children, exponent -2) / OperatorGAhalf.m (child A, exponent -1).

    Gene g of the n·D genes crosses iff bit g % 64 of raw word g // 64 is set; each crossing gene
    then takes the next raw word: μ from its top 53 bits, the sign from its lowest bit.
    """
    P = np.asarray(P, dtype=float)
    n, d = len(P) // 2, P.shape[1]
    words = [int(w) for w in rng.bit_generator.random_raw((n * d + 63) // 64)]
    crossing = [(words[g // 64] >> (g % 64)) & 1 == 1 for g in range(n * d)]
    spread = iter(int(w) for w in rng.bit_generator.random_raw(sum(crossing)))
    A, B = [], []
    for i in range(n):
        ra, rb = [], []
        for j in range(d):
            beta = 1.0
            if crossing[i * d + j]:
                word = next(spread)
                mu = (word >> 11) / 2 ** 53
                if mu <= 0.5:
                    beta = (2 * mu) ** (1 / (eta_c + 1))
                else:
                    beta = (2 - 2 * mu) ** (exponent / (eta_c + 1))
                beta *= (-1) ** (word & 1)
            p1, p2 = P[i, j], P[n + i, j]
            ra.append((p1 + p2) / 2 + beta * (p1 - p2) / 2)
            rb.append((p1 + p2) / 2 - beta * (p1 - p2) / 2)
        A.append(ra)
        B.append(rb)
    children = np.array(A + B if both else A).reshape(-1, d)
    return polynomial_mutation(rng, children, lower, upper, eta_m)


def de(rng, C, diffs, CR, F, lower, upper, eta_m=20):
    """clone/k/bin: diffs is a list of (Aa, Ab) pairs; y[site] += sum F (Aa - Ab)."""
    C = np.asarray(C, dtype=float)
    n, d = C.shape
    u = rng.random((n, d))
    forced = rng.integers(0, d, size=n, dtype=np.int64)
    Y = C.copy()
    for i in range(n):
        site = [j for j in range(d) if u[i, j] < CR] or [int(forced[i])]
        for j in site:
            Y[i, j] += sum(F * (a[i, j] - b[i, j]) for a, b in diffs)
    return polynomial_mutation(rng, Y, lower, upper, eta_m)


def hypervolume(S, ref):
    """Exact HV by counting the cells of the coordinate grid that some point dominates."""
    S = [tuple(p) for p in np.asarray(S, dtype=float) if all(x < r for x, r in zip(p, ref))]
    if not S:
        return 0.0
    m = len(ref)
    axes = [sorted(set(p[c] for p in S) | {ref[c]}) for c in range(m)]
    total = 0.0
    for cell in itertools.product(*[range(len(a) - 1) for a in axes]):
        corner = [axes[c][cell[c]] for c in range(m)]
        if any(all(p[c] <= corner[c] for c in range(m)) for p in S):
            total += math.prod(axes[c][cell[c] + 1] - axes[c][cell[c]] for c in range(m))
    return total


def igd_gd(PF, S, party_columns):
    """docs/algorithms.md §7.4 with explicit double loops."""
    PF = np.asarray(PF, dtype=float)
    S = np.asarray(S, dtype=float)
    dist = np.array([[sum(math.dist(PF[a, list(c)], S[b, list(c)]) for c in party_columns)
                      for b in range(len(S))] for a in range(len(PF))])
    return dist.min(axis=1).mean(), math.sqrt((dist.min(axis=0) ** 2).sum()) / len(S)


def nd_sort_matrix(F):
    """Full layer sort from the (n, n) dominance matrix (numpy, O(n^2) memory): a faster naive twin."""
    F = np.asarray(F, dtype=float)
    le = np.ones((len(F), len(F)), dtype=bool)
    lt = np.zeros((len(F), len(F)), dtype=bool)
    for c in range(F.shape[1]):
        le &= F[:, None, c] <= F[None, :, c]
        lt |= F[:, None, c] < F[None, :, c]
    dom = le & lt  # dom[a, b]: a dominates b
    count = dom.sum(axis=0)
    front = np.full(len(F), UNRANKED, dtype=np.int64)
    layer = 0
    current = np.flatnonzero(count == 0)
    while current.size:
        layer += 1
        front[current] = layer
        count = count - dom[current].sum(axis=0)
        count[front != UNRANKED] = -1
        current = np.flatnonzero(count == 0)
    return front, layer


# Twins of the survival kernels (bpuav_planner/algorithms/survival.py), composed step by step from
# the public ops functions, which the plain twins above check in turn.

def descending_nan_first(values):
    """MATLAB sort(..., 'descend'): stable, NaN first."""
    nan = np.isnan(values)
    return np.lexsort((-np.where(nan, 0.0, values), ~nan))


def truncate(F, front, last, n, crowding):
    """docs/algorithms.md §6.1 steps 2-4 with the public crowding_distance."""
    from bpuav_planner.ops import crowding_distance
    cd = crowding_distance(F, front, crowding)
    keep = front < last
    members = np.flatnonzero(front == last)
    room = n - int(keep.sum())
    if room > 0:
        keep[members[descending_nan_first(cd[members])[:room]]] = True
    return keep, cd


def environmental_selection(F, party_columns, ranking, n, crowding):
    """§6.1 from the public sorts: (keep, front, cd)."""
    from bpuav_planner.ops import mpnds, mpnds2
    from bpuav_planner.ops import nd_sort as public_nd_sort
    front, last = {'nd': lambda: public_nd_sort(F, n), 'mpnds': lambda: mpnds(F, party_columns, n),
                   'mpnds2': lambda: mpnds2(F, party_columns, n)}[ranking]()
    keep, cd = truncate(F, front, last, n, crowding)
    return keep, front, cd


def dominant_update(F, party_columns, ranking, n, crowding):
    """§6.5 from the public ops functions, step by step: (indices, fronts, unique rows, selection)."""
    from bpuav_planner.ops import level_sort2 as public_level_sort2
    from bpuav_planner.ops import mpnds2_from_ranks
    from bpuav_planner.ops import party_ranks as public_party_ranks
    from bpuav_planner.ops import unique_rows_first as public_unique
    _, unique = public_unique(F)
    Fu = F[unique]
    n_keep = min(n, unique.size)
    R = public_party_ranks(Fu, party_columns)
    if ranking == 'mpnds':
        front, last = mpnds(Fu, party_columns, n_keep)
    else:
        front, last = (public_level_sort2 if ranking == 'levelsort2' else mpnds2_from_ranks)(R, n_keep)
    selected, cd = truncate(Fu, front, last, n_keep, crowding)
    kept = np.flatnonzero(selected)
    order = kept[np.lexsort((-cd[kept], front[kept]))]
    return unique[order], front[order], unique, selected


def distinct_indices(u, n):
    """BPAIMA's index draw: per row, the floor(u_j (n − j))-th still unused index."""
    out = []
    for row in u:
        free = list(range(n))
        out.append([free.pop(min(int(x * (n - j)), n - j - 1)) for j, x in enumerate(row)])
    return np.array(out)


def _matlab_min(values):
    """MATLAB's min of a vector: NaN entries skipped, NaN when all are NaN."""
    kept = [v for v in values if not math.isnan(v)]
    return min(kept) if kept else math.nan


def _ratio(a, b):
    return math.nan if b == 0 else a / b


def mpia_active_size(F, ranks, party_columns, rule):
    """MPIA.m ('cover') / MPIA2.m ('party_cover') active-set size with explicit loops (docs/algorithms.md §6.12)."""
    n, M = F.shape
    if any(F[i, j] > 1e7 for i in range(n) for j in range(M)):
        return min(50, n)
    sizes = [min(a, n) for a in (20, 30, 40, 50, 60, 70)]

    def span(rows, j):
        values = [F[i, j] for i in rows]
        return max(values) - min(values)
    ratios = []
    for a in sizes:
        if rule == 'cover':
            ratios.append(_matlab_min([_ratio(span(range(a), j), span(range(n), j)) for j in range(M)]))
            continue
        per_party = []
        for k, cols in enumerate(party_columns):
            best = [i for i in range(n) if ranks[i][k] == min(ranks[t][k] for t in range(n))]
            prefix_best = [i for i in range(a) if ranks[i][k] == min(ranks[t][k] for t in range(a))]
            per_party.append(_matlab_min([_ratio(span(prefix_best, j), span(best, j)) for j in cols]))
        ratios.append(_matlab_min(per_party))
    for a, r in zip(sizes, ratios):
        if r > 0.99:
            return a
    return sizes[-1]


def mpia_assign(sources, front, ranks, u_branch, u_guided, party, u_pick, p_de2, p_guided=0.6):
    """MPIA.m's per-clone branch loop, clone by clone, with the pre-drawn uniforms: (operator, partner)."""
    ops, partners, guided = [], [], set()
    for i, s in enumerate(sources):
        if u_branch[i] < p_de2:
            ops.append(0)
            partners.append(-1)
            continue
        op, partner = 1, -1
        if u_guided[i] < p_guided and front[s] > 1 and s not in guided:
            r1 = [j for j in range(len(front)) if ranks[j][party[i]] == 1 and front[j] <= front[s]]
            if r1:
                partner = r1[min(int(u_pick[i] * len(r1)), len(r1) - 1)]
                guided.add(s)
                op = 2
        ops.append(op)
        partners.append(partner)
    return np.array(ops), np.array(partners)


def mpia_vary(rng, X, front, ranks, sources, n_active, p_de2, lower, upper, n_parties):
    """One MPIA variation in the documented draw order, from the naive operators (§6.12)."""
    m, d = len(sources), X.shape[1]
    u_branch, u_guided = rng.random(m), rng.random(m)
    party = rng.integers(0, n_parties, size=m)
    u_pick = rng.random(m)
    ops, partners = mpia_assign(sources, front, ranks, u_branch, u_guided, party, u_pick, p_de2)
    out = np.empty((m, d))
    de_rows = [i for i in range(m) if ops[i] != 2]
    if de_rows:
        idx = distinct_indices(rng.random((len(de_rows), 4)), n_active)
        u = rng.random((len(de_rows), d))
        forced = rng.integers(0, d, size=len(de_rows))
        Y = np.empty((len(de_rows), d))
        for t, i in enumerate(de_rows):
            two = ops[i] == 0
            cr = 0.9 if two else 0.5
            site = [j for j in range(d) if u[t, j] < cr]
            if not site and not two:
                site = [int(forced[t])]
            Y[t] = X[sources[i]]
            for j in site:
                diff = 0.5 * (X[idx[t][0], j] - X[idx[t][1], j])
                if two:
                    diff = diff + 0.5 * (X[idx[t][2], j] - X[idx[t][3], j])
                Y[t, j] += diff
        out[de_rows] = polynomial_mutation(rng, Y, lower, upper)
    ga = [i for i in range(m) if ops[i] == 2]
    if ga:
        P = np.vstack([X[[sources[i] for i in ga]], X[[partners[i] for i in ga]]])
        out[ga] = sbx(rng, P, lower, upper, exponent=-1.0, both=False)
    return out
