"""The paper's figures from one seed per case and algorithm (matplotlib, Agg backend).

Fig. 2 fatality-risk maps at 30/60/90/120 m, Fig. 3 the best compromise path over the building
map, Fig. 4 every algorithm's common-Pareto solutions, Fig. 5 meanHV convergence, Figs. 6-7
NSGA-II's and BPAIMA's final populations in each party's objective plane. The runs are repeated
here with their per-generation history (the results file keeps only final sets).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bpuav_planner.algorithms import LABELS, optimize  # noqa: E402
from bpuav_planner.experiment.runner import Preset, case_problem  # noqa: E402
from bpuav_planner.metrics import mean_hv  # noqa: E402

RISK_ALTITUDES = (30.0, 60.0, 90.0, 120.0)


def figure_runs(preset: Preset, seed: int | None = None) -> tuple:
    """({case: problem}, {(case, algorithm): Result with history}) for one seed (default the first)."""
    seed = preset.seeds[0] if seed is None else seed
    problems = {c: case_problem(preset.scenario, c) for c in preset.cases}
    runs = {(c, a): optimize(problems[c], a, evaluations=preset.evaluations, pop_size=preset.pop_size,
                             seed=seed, variant=preset.variant)
            for c in preset.cases for a in preset.algorithms}
    return problems, runs


def plot_convergence(problems: dict, runs: dict, path: Path) -> Path:
    """Fig. 5: meanHV of each generation's common set against the union of the final common sets."""
    cases = sorted({c for c, _ in runs})
    fig, axes = _grid(len(cases))
    for ax, case in zip(axes, cases):
        algs = [a for c, a in runs if c == case]
        ref = np.vstack([runs[(case, a)].F[runs[(case, a)].common] for a in algs])
        pc = problems[case].party_columns
        for a in algs:
            hist = runs[(case, a)].history
            ax.plot([h.evaluations for h in hist], [mean_hv(h.common_F, ref, pc) for h in hist],
                    label=LABELS[a], lw=1)
        ax.set_title(f'Case {case}')
        ax.set_xlabel('evaluations')
        ax.set_ylabel('meanHV')
    axes[0].legend(fontsize=7)
    return _save(fig, path)


def plot_final_populations(problems: dict, runs: dict, case: int, path: Path) -> Path:
    """Figs. 6-7: final populations of NSGA-II and BPAIMA per party plane, common set highlighted."""
    algs = [a for a in ('nsga2', 'bpaima') if (case, a) in runs]
    fig, axes = plt.subplots(len(algs), 2, figsize=(9, 4 * len(algs)), squeeze=False, layout='constrained')
    for row, a in zip(axes, algs):
        res = runs[(case, a)]
        names = problems[case].objective_names
        for k, (ax, cols) in enumerate(zip(row, problems[case].party_columns)):
            c0, c1 = cols[0], cols[1]
            feasible = _feasible(res)
            ax.scatter(res.F[feasible, c0], res.F[feasible, c1], s=10, c='0.6', label='population')
            common = res.common[feasible[res.common]]
            ax.scatter(res.F[common, c0], res.F[common, c1], s=14, c='tab:red', label='common Pareto')
            ax.set_title(f'{LABELS[a]}, case {case}, party {k + 1}')
            ax.set_xlabel(names[c0])
            ax.set_ylabel(names[c1])
        row[0].legend(fontsize=7)
    return _save(fig, path)


def plot_common_sets(problems: dict, runs: dict, path: Path) -> Path:
    """Fig. 4: every algorithm's feasible common-Pareto solutions, per case and party plane."""
    cases = sorted({c for c, _ in runs})
    fig, axes = plt.subplots(len(cases), 2, figsize=(9, 3.6 * len(cases)), squeeze=False, layout='constrained')
    for row, case in zip(axes, cases):
        names = problems[case].objective_names
        for a in [a for c, a in runs if c == case]:
            res = runs[(case, a)]
            idx = res.common[_feasible(res)[res.common]]
            for k, (ax, cols) in enumerate(zip(row, problems[case].party_columns)):
                ax.scatter(res.F[idx, cols[0]], res.F[idx, cols[1]], s=9, label=LABELS[a])
                ax.set_title(f'Case {case}, party {k + 1}')
                ax.set_xlabel(names[cols[0]])
                ax.set_ylabel(names[cols[1]])
    axes[0][0].legend(fontsize=7)
    return _save(fig, path)


def best_compromise(res) -> int:
    """Index into res.X of the feasible common solution with the least sum of min-max normalised objectives."""
    idx = res.common[_feasible(res)[res.common]]
    if idx.size == 0:
        idx = res.common
    F = res.F[idx]
    span = F.max(axis=0) - F.min(axis=0)
    norm = np.where(span > 0, (F - F.min(axis=0)) / np.where(span > 0, span, 1.0), 0.0)
    return int(idx[np.argmin(norm.sum(axis=1))])


def plot_best_path(scenario, problem, res, path: Path, title: str = '') -> Path:
    """Fig. 3: buildings, roads (traffic), UHPs and the best compromise path of ``res``."""
    traj = problem.decode(res.X[best_compromise(res)])
    fig, ax = plt.subplots(figsize=(7, 6), layout='constrained')
    cell = scenario.cell_size
    extent = (-cell / 2, (scenario.buildings.shape[0] - 0.5) * cell, -cell / 2,
              (scenario.buildings.shape[1] - 0.5) * cell)
    im = ax.imshow(scenario.buildings.T, origin='lower', extent=extent, cmap='Greys')
    fig.colorbar(im, ax=ax, label='building height (m)')
    ax.contour(scenario.traffic.T > 0, levels=[0.5], origin='lower', extent=extent, colors='tab:orange',
               linewidths=0.5)
    uhps = np.asarray(scenario.uhps)
    ax.scatter(uhps[:, 0], uhps[:, 1], marker='*', s=150, c='tab:blue', label='UHP')
    sc = ax.scatter(traj.xyz[:, 0], traj.xyz[:, 1], c=traj.xyz[:, 2], cmap='viridis', s=16, zorder=3)
    ax.plot(traj.xyz[:, 0], traj.xyz[:, 1], c='tab:red', lw=1, zorder=2, label='path')
    fig.colorbar(sc, ax=ax, label='altitude (m)')
    ax.set_title(title or 'best compromise path')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.legend(fontsize=7, loc='upper left')
    return _save(fig, path)


def fatality_map(scenario, altitude: float) -> np.ndarray:
    """Per-cell fatality cost at one altitude: pedestrian + vehicle terms of spec §3.2.

    Uses the scenario's UAV parameters and switches the way the model's ``getV``/``getR_pf``/
    ``getC_Risk`` do (impact energy in grams when the S9 switch says so).
    """
    u, sw = scenario.uav, scenario.switches
    p1 = 2 * u.m * u.g / u.R_I / u.S_hit / u.rho_a
    v2 = p1 * (1 - np.exp(-(altitude * u.R_I * u.S_hit * u.rho_a) / u.m))
    mass = u.m if sw.impact_energy_in_grams else u.m / 1000
    energy = mass * v2 / 2
    r_pf = 1 / (1 + np.sqrt(u.alpha / u.beta) * (u.beta / energy) ** (1 / (4 * u.S_c)))
    p_crash = u.crash_probability(sw)
    return (p_crash * scenario.population * r_pf * u.S_hit) + (p_crash * scenario.traffic * u.R_vf * u.S_hit)


def plot_risk_maps(scenario, path: Path) -> Path:
    """Fig. 2: third-party fatality-risk maps at 30, 60, 90 and 120 m."""
    fig, axes = plt.subplots(1, len(RISK_ALTITUDES), figsize=(4.2 * len(RISK_ALTITUDES), 3.8), layout='constrained')
    maps = [fatality_map(scenario, h) for h in RISK_ALTITUDES]
    vmax = max(float(m.max()) for m in maps)
    for ax, h, m in zip(axes, RISK_ALTITUDES, maps):
        im = ax.imshow(m.T, origin='lower', cmap='inferno', vmin=0.0, vmax=vmax)
        ax.set_title(f'{h:.0f} m')
        ax.set_xlabel('x cell')
        ax.set_ylabel('y cell')
    fig.colorbar(im, ax=list(axes), label='fatality cost per point')
    return _save(fig, path)


def make_figures(preset: Preset, out_dir, seed: int | None = None) -> list:
    """Run one seed per case and algorithm with history and write every figure; returns the paths."""
    from bpuav_planner.model import load_preset
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    problems, runs = figure_runs(preset, seed)
    scenario = load_preset(preset.scenario)
    first = preset.cases[0]
    paths = [plot_risk_maps(scenario, out / 'fig2_risk_maps.png'),
             plot_common_sets(problems, runs, out / 'fig4_common_sets.png'),
             plot_convergence(problems, runs, out / 'fig5_convergence.png'),
             plot_final_populations(problems, runs, first, out / f'fig6_7_final_populations_case{first}.png')]
    shown = 'bpaima' if (first, 'bpaima') in runs else preset.algorithms[-1]
    paths.append(plot_best_path(scenario, problems[first], runs[(first, shown)],
                                out / f'fig3_best_path_case{first}.png',
                                f'{LABELS[shown]}, case {first}: best compromise path'))
    return paths


def _grid(n: int):
    cols = min(3, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.5 * cols, 3.6 * rows), squeeze=False, layout='constrained')
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, list(axes.ravel()[:n])


def _feasible(res) -> np.ndarray:
    if res.violation is None:
        return np.ones(res.F.shape[0], dtype=bool)
    return res.violation.sum(axis=1) == 0.0


def _save(fig, path: Path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=110, bbox_inches='tight')
    plt.close(fig)
    return path
