"""Table 2: meanHV (paper) and minHV (the code's MPHV) per case and algorithm (docs/algorithms.md §7.3, §7.5).

``sumHV``, the parties' HVs added, is what exp_UAV.m's ``MEANHV`` reports and the stored MPUAV
tables hold (§7.8).

For every (case, seed) the reference set is the union of all algorithms' common-Pareto sets
of that seed and case (test.m; M8: always all compared algorithms). Scores are averaged over
the runs actually made (M4) and reported as mean ± standard deviation (M5).
"""
from __future__ import annotations

from collections import defaultdict

import numpy as np

from bpuav_planner.algorithms import ALGORITHMS, LABELS
from bpuav_planner.metrics import mean_of_parties, min_of_parties, party_hypervolumes

INFEASIBLE = 1e15
"""Objective values above this come from the ``cv·1e32`` penalty (docs/model.md §4.2)."""


def scores(records: list, feasible_only: bool = False) -> dict:
    """{(case, algorithm): {'meanHV': [...], 'minHV': [...], 'sumHV': [...]}} over the seeds with a complete run set.

    A (case, seed) group counts only when every algorithm present in the records for that case
    has a run; ``'infeasible_refs'`` counts the groups whose union holds a penalised solution
    (which flattens every HV of that group, docs/switches.md M2). ``feasible_only`` drops penalised solutions
    from every set and from the union first (a run without a feasible solution then scores 0).
    """
    groups = defaultdict(dict)
    for r in records:
        groups[(r['scenario'], r['case'], r['variant'], r['evaluations'], r['seed'])][r['algorithm']] = r
    algorithms_of_case = defaultdict(set)
    for (_, case, _, _, _), runs in groups.items():
        algorithms_of_case[case] |= set(runs)
    out = defaultdict(lambda: {'meanHV': [], 'minHV': [], 'sumHV': []})
    infeasible = defaultdict(int)
    for (_, case, _, _, _), runs in sorted(groups.items()):
        if set(runs) != algorithms_of_case[case]:
            continue
        sets = {a: _matrix(r) for a, r in runs.items()}
        ref = np.vstack(list(sets.values()))
        pc = next(iter(runs.values()))['party_columns']
        if (ref > INFEASIBLE).any():
            infeasible[case] += 1
        if feasible_only:
            sets = {a: S[(S <= INFEASIBLE).all(axis=1)] for a, S in sets.items()}
            ref = np.vstack(list(sets.values()))
            if ref.shape[0] == 0:
                continue
        for a, S in sets.items():
            hv = party_hypervolumes(S, ref, pc)
            out[(case, a)]['meanHV'].append(mean_of_parties(hv))
            out[(case, a)]['minHV'].append(min_of_parties(hv))
            out[(case, a)]['sumHV'].append(float(hv.sum()))
    result = dict(out)
    result['infeasible_refs'] = dict(infeasible)
    return result


def _matrix(record: dict) -> np.ndarray:
    F = np.asarray(record['common_F'], dtype=np.float64)
    return F.reshape(-1, sum(len(c) for c in record['party_columns']))


def markdown(score: dict, metric: str = 'meanHV', digits: int = 4) -> str:
    """Markdown table, cases as rows, algorithms as columns, mean ± std, the best mean in bold."""
    cases = sorted({c for key in score if isinstance(key, tuple) for c in key[:1]})
    algorithms = [a for a in ALGORITHMS if any((c, a) in score for c in cases)]
    lines = ['| case | ' + ' | '.join(LABELS[a] for a in algorithms) + ' |',
             '|---|' + '---|' * len(algorithms)]
    for c in cases:
        means = {a: float(np.mean(score[(c, a)][metric])) for a in algorithms if (c, a) in score}
        best = max(means.values())
        cells = []
        for a in algorithms:
            if a not in means:
                cells.append('')
                continue
            values = score[(c, a)][metric]
            std = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
            text = f'{means[a]:.{digits}f} ± {std:.{digits}f}'
            cells.append(f'**{text}**' if means[a] == best else text)
        runs = len(score[(c, algorithms[0])][metric])
        lines.append(f'| {c} ({runs} runs) | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def report(records: list) -> str:
    """meanHV and minHV tables as one Markdown text; with penalised solutions present, also feasible-only."""
    score = scores(records)
    text = ['### meanHV (paper metric: mean over the parties)', '', markdown(score, 'meanHV'), '',
            '### minHV (the code\'s MPHV: min over the parties)', '', markdown(score, 'minHV')]
    bad = score['infeasible_refs']
    if bad:
        feasible = scores(records, feasible_only=True)
        text += ['', 'Warning: a penalised (infeasible) solution is in the reference union of '
                 + ', '.join(f'seed groups of case {c}: {n}' for c, n in sorted(bad.items()))
                 + '; one such value (~1e30) flattens every HV of its group (docs/switches.md M2). The same '
                 'runs with penalised solutions removed from every set and from the union:', '',
                 '### meanHV, feasible solutions only', '', markdown(feasible, 'meanHV'), '',
                 '### minHV, feasible solutions only', '', markdown(feasible, 'minHV')]
    return '\n'.join(text) + '\n'
