"""Binary tournament selection, ``TournamentSelection(2, N, FrontNo, -CrowdDis)`` (spec §5.5)."""
import numpy as np
from numpy.typing import ArrayLike

from bpuav_planner._jit import jit
from bpuav_planner.ops.inputs import OpsInputError
from bpuav_planner.ops.uniq import _lex_argsort


@jit
def _tournament_kernel(front, cd, draws):
    n_pop = front.shape[0]
    keys = np.empty((n_pop, 2), dtype=np.float64)
    for i in range(n_pop):
        keys[i, 0] = front[i]  # UNRANKED becomes ~9.2e18: still after every real front
        keys[i, 1] = -cd[i]
    order = _lex_argsort(keys)  # stable, NaN last, like sortrows
    rank = np.empty(n_pop, dtype=np.int64)
    for p in range(n_pop):
        rank[order[p]] = p
    n = draws.shape[0] // 2
    winners = np.empty(n, dtype=np.int64)
    for j in range(n):
        a = draws[2 * j]
        b = draws[2 * j + 1]
        # MATLAB's min keeps the first candidate on a tie (only possible when a == b).
        winners[j] = a if rank[a] <= rank[b] else b
    return winners


def tournament_selection(rng: np.random.Generator, front: ArrayLike, cd: ArrayLike,
                         n: int) -> np.ndarray:
    """``n`` winners (int64 indices) of binary tournaments on (front asc, -cd asc) (spec §5.5).

    Individuals are ranked by front, then by larger crowding distance, stably (NaN crowding
    ranks last within its front). Draws: one ``rng.integers(0, len(front), 2 * n)`` block;
    tournament j pits draws 2j and 2j+1 (with replacement) and the smaller rank wins.
    """
    fr = np.ascontiguousarray(front, dtype=np.int64)
    c = np.ascontiguousarray(cd, dtype=np.float64)
    if fr.ndim != 1 or c.shape != fr.shape:
        raise OpsInputError('front/cd', f'expected equal 1-D shapes, got {fr.shape} and {c.shape}')
    if int(n) < 0:
        raise OpsInputError('n', f'must be >= 0, got {n}')
    if fr.shape[0] == 0:
        if int(n) == 0:
            return np.empty(0, dtype=np.int64)
        raise OpsInputError('front', 'cannot select from an empty population')
    draws = rng.integers(0, fr.shape[0], size=2 * int(n), dtype=np.int64)
    return _tournament_kernel(fr, c, draws)
