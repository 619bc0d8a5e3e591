"""One plan: run an optimiser on a problem and turn its common-Pareto set into alternatives.

The alternatives are the feasible members of ``Result.common`` (MPSELECT, spec §7.1) with
duplicate objective vectors removed (first occurrence kept, index order otherwise), their
decoded 3-D tracks (spec §2) and their *unpenalised* objective vectors (spec §3, §9.2 C1).
The compromise is chosen by :func:`bpuav_planner.planning.compromise.select_compromise`.
"""
import dataclasses
import time
from dataclasses import dataclass
from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from bpuav_planner.algorithms import optimize
from bpuav_planner.model import Problem
from bpuav_planner.planning.compromise import select_compromise
from bpuav_planner.planning.request import PlannerSettings


class PlanError(ValueError):
    """The optimiser ran but no feasible common-Pareto path came out of the budget."""


@dataclass(frozen=True)
class Plan:
    """Alternatives of one plan in the model frame, and how they were obtained."""

    tracks: Tuple[np.ndarray, ...]
    objectives: np.ndarray
    labels: Tuple[str, ...]
    party_columns: Tuple[Tuple[int, ...], ...]
    compromise: int
    algorithm: str
    evaluations: int
    elapsed_s: float
    cancelled: bool
    population: np.ndarray


def objective_labels(problem: Problem) -> Tuple[str, ...]:
    """``party:objective`` for every objective column of ``problem``."""
    owner = {c: problem.party_names[k] for k, cols in enumerate(problem.party_columns) for c in cols}
    return tuple(f'{owner[c]}:{name}' for c, name in enumerate(problem.objective_names))


def _first_unique_rows(F: np.ndarray) -> np.ndarray:
    _, first = np.unique(F, axis=0, return_index=True)
    return np.sort(first)


def solve(problem: Problem, settings: PlannerSettings, should_stop: Optional[Callable[[], bool]] = None,
          initial_population: Optional[np.ndarray] = None) -> Plan:
    """Optimise ``problem`` with the settings' algorithm and budget; :class:`PlanError` if nothing is feasible.

    ``initial_population`` is used only when its width equals ``problem.n_var`` (warm start).
    A cancelled run returns ``cancelled=True`` and whatever alternatives it had.
    """
    if initial_population is not None and np.shape(initial_population)[1:] != (problem.n_var,):
        initial_population = None
    t0 = time.perf_counter()
    res = optimize(problem, settings.algorithm, evaluations=int(settings.evaluations),
                   pop_size=int(settings.population), seed=int(settings.seed), variant=settings.variant,
                   initial_population=initial_population, should_stop=should_stop, record_history=False)
    elapsed = time.perf_counter() - t0
    common = np.asarray(res.common, dtype=np.int64)
    ev = problem.evaluate_full(res.X[common])
    feasible = np.flatnonzero(ev.feasible)
    if len(feasible) == 0 and not res.cancelled:
        raise PlanError(f'no feasible path after {res.evaluations} evaluations '
                        f'(least total violation {float(np.min(ev.cv)):.4g}); raise evaluations or relax limits')
    keep = feasible[_first_unique_rows(ev.objectives[feasible])]
    objectives = np.asarray(ev.objectives[keep], dtype=np.float64)
    tracks = tuple(np.asarray(problem.decode(res.X[common[k]]).xyz, dtype=np.float64) for k in keep)
    party_columns = tuple(tuple(int(c) for c in cols) for cols in problem.party_columns)
    compromise = select_compromise(objectives, party_columns, settings.compromise_rule) if len(keep) else -1
    return Plan(tracks, objectives, objective_labels(problem), party_columns, compromise, settings.algorithm,
                int(res.evaluations), elapsed, bool(res.cancelled), np.asarray(res.X))


def reselect(plan: Plan, rule: str) -> Plan:
    """``plan`` with the compromise chosen again under another rule (no re-optimisation)."""
    return dataclasses.replace(plan, compromise=select_compromise(plan.objectives, plan.party_columns, rule))


def track_table(xyz: np.ndarray) -> str:
    """One ``x y z`` line per waypoint (metres), as the demo and ``planner --once`` print a path."""
    return '\n'.join(f'  {p[0]:9.1f} {p[1]:9.1f} {p[2]:7.1f}' for p in np.asarray(xyz))


def alternatives_table(objectives: np.ndarray, labels: Sequence[str], compromise: int) -> str:
    """A text table of the alternatives (index, ``*`` on the compromise, one column per objective)."""
    head = '  #  ' + ''.join(f'{lab:>22}' for lab in labels)
    rows = [f'{"*" if i == compromise else " "}{i:2d}  ' + ''.join(f'{v:22.6g}' for v in row)
            for i, row in enumerate(np.asarray(objectives))]
    return '\n'.join([head] + rows)
