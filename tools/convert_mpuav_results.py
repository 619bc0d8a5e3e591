"""Extract the MPIA repository's stored MPUAV workspaces into bpuav_planner/experiment/data/mpuav_stored.npz (lossless).

Usage: python tools/convert_mpuav_results.py MPUAV1TO6.mat MPUAV7TO12.mat

(the two files of ``Data/`` in MiLab-HITSZ/2023ChenMPIA; provenance in bpuav_planner/experiment/data/PROVENANCE.md).
Layout of the npz, ``<e>`` = ``e1`` (MPUAV1TO6, cases 1-6) or ``e2`` (MPUAV7TO12, cases 7-12):

* ``<e>_data_seed`` int64, ``<e>_lb`` / ``<e>_ub`` (88,) float64 gene bounds, ``<e>_v``,
  ``<e>_alpha``, ``<e>_beta`` (radians), ``<e>_goal`` (2,) MATLAB grid (1-based);
* ``<e>_population`` / ``<e>_traffic`` (50, 50) float64 (``populations_risk``, ``road_risk``),
  ``<e>_buildings`` float64 (``bulid_xyz`` as stored: 51 × 51 and 51 × 50);
* ``<e>_mean_sum``, ``<e>_std_sum`` (6, 7): per case, the mean and std over 30 runs of the sum of
  the two parties' HVs; ``<e>_mean_both``, ``<e>_std_both`` (12, 7): rows 2c−1, 2c the per-party
  values of case c (efficiency, safety), whose sum is ``mean_sum``; ``<e>_score1..3`` (30, 7): the
  per-run party-1, party-2 and summed values of the file's last case. Columns: NSGA-II, OptMPNDS,
  OptMPNDS2, BPNNIA, BPHEIA, BPAIMA, MPIA (exp_UAV.m's order).
"""
import pathlib
import sys
import warnings

import numpy as np
import scipy.io

TABLES = {'mean_sum': 'problemMean_sum', 'std_sum': 'problemStd_sum', 'mean_both': 'problemMean_both',
          'std_both': 'problemStd_both', 'score1': 'score1', 'score2': 'score2', 'score3': 'score3'}


def extract(path: str, prefix: str) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')       # a duplicate variable name "None" in both files
        d = scipy.io.loadmat(path)
    data = d['data'][0, 0]
    out = {f'{prefix}_data_seed': np.int64(d['data_seed'][0, 0]),
           f'{prefix}_lb': data['lb'].ravel().astype(np.float64), f'{prefix}_ub': data['ub'].ravel().astype(np.float64),
           f'{prefix}_v': np.float64(data['v'][0, 0]), f'{prefix}_alpha': np.float64(data['alpha_trace'][0, 0]),
           f'{prefix}_beta': np.float64(data['beta_trace'][0, 0]), f'{prefix}_goal': data['E'].ravel().astype(np.int64),
           f'{prefix}_population': d['populations_risk'].astype(np.float64),
           f'{prefix}_traffic': d['road_risk'].astype(np.float64),
           f'{prefix}_buildings': d['bulid_xyz'].astype(np.float64)}
    for key, name in TABLES.items():
        out[f'{prefix}_{key}'] = d[name].astype(np.float64)
    return out


def main(first: str, second: str) -> None:
    arrays = {**extract(first, 'e1'), **extract(second, 'e2')}
    target = pathlib.Path(__file__).resolve().parents[1] / 'bpuav_planner' / 'experiment' / 'data' / 'mpuav_stored.npz'
    np.savez_compressed(target, **arrays)
    print(f'wrote {target} ({len(arrays)} arrays)')


if __name__ == '__main__':
    main(*sys.argv[1:3])
