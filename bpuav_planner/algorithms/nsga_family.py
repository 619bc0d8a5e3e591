"""NSGA-II (OptAll), OptMPNDS and OptMPNDS2: one loop, three sorts (spec §6.1-6.4).

Per generation the draws come in this order: the tournament (``tournament_selection``), then
``sbx_ga`` (its SBX and PM draws); no other random numbers are used.
"""
from __future__ import annotations

import numpy as np

from bpuav_planner.algorithms.context import Context
from bpuav_planner.algorithms.fused import environmental_selection
from bpuav_planner.ops import sbx_ga, tournament_selection


class NsgaFamily:
    """Generational GA with environmental selection by ``settings.ranking`` (§6.2 loop)."""

    def __init__(self, ctx: Context) -> None:
        self.ctx = ctx

    def start(self, X: np.ndarray, F: np.ndarray) -> None:
        """Initial selection of the evaluated initial population (truncates a larger warm start)."""
        self._select(X, F)

    def step(self) -> None:
        """One generation: tournament, GA.m SBX + PM (2·floor(N/2) children), select parents ++ children."""
        ctx, s = self.ctx, self.ctx.settings
        pool = tournament_selection(ctx.rng, self.front, self.cd, ctx.pop_size)
        children = sbx_ga(ctx.rng, self.X[pool], ctx.lower, ctx.upper, s.eta_c, s.eta_m, s.sbx_form)
        Xc, Fc = ctx.evaluate(children)
        self._select(np.vstack((self.X, Xc)), np.vstack((self.F, Fc)))

    def _select(self, X: np.ndarray, F: np.ndarray) -> None:
        """§6.1: sort with nSort = N, keep lower fronts, fill the last by crowding; original order kept."""
        ctx = self.ctx
        keep, front, cd = environmental_selection(F, ctx.party_columns, ctx.settings.ranking, ctx.pop_size,
                                                  ctx.settings.crowding)
        self.X, self.F, self.front, self.cd = X[keep], F[keep], front[keep], cd[keep]
