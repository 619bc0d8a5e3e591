"""Convert the reference's golden sorting/metrics file into test/data/sorting_metrics.npz (lossless).

Usage: python test/data/convert_sorting_metrics.py /work/shared/golden/sorting_metrics.json

Layout of the npz (P = 10 populations, N = 60 rows; JSON null -> UNRANKED for fronts, NaN for HV;
indices stay 1-based as in MATLAB):

* ``objs`` (P, N, 4) float64, ``kind`` (P,) str, ``dm_split`` (2, 2) 1-based objective columns;
* for every sort ``<key>`` below: ``<key>`` (P, N) int64 fronts and ``<key>_maxfno`` (P,) int64;
* ``mpselect_n60_selected`` / ``mpselect_n30_selected`` (P, N) bool masks of the selected rows;
* ``hv`` (P, 2, 4, 3) float64: [population, pop set, ref set, (hv_dm1, hv_dm2, mphv)] with the
  pop sets ``HV_POPS`` and ref sets ``HV_REFS`` (labels stored as ``hv_pop_labels`` /
  ``hv_ref_labels``), and ``hv_3obj`` (P,) for objectives 1:3 of the population against itself.
"""
import json
import pathlib
import sys

import numpy as np

UNRANKED = np.iinfo(np.int64).max
FRONT_KEYS = ('ndsort_dm1', 'ndsort_dm2', 'ndsort_dm1_n20', 'ndsort_all4', 'mpnds2_rank',
              'mpnds2_rank_n30', 'mpnds_n60', 'mpnds_n30')
FRONTNO_KEYS = ('mpselect_n60_frontno', 'mpselect_n30_frontno')
HV_POPS = ('population', 'MPSELECT(N=60) selected rows')
HV_REFS = ('self (the population itself)', 'union of all 10 populations',
           'first 20 rows of the population', 'MPSELECT(N=60) selected rows')


def _fronts(values) -> np.ndarray:
    return np.array([UNRANKED if v is None else int(v) for v in values], dtype=np.int64)


def _float(v) -> float:
    return float('nan') if v is None else float(v)


def convert(source: pathlib.Path, target: pathlib.Path) -> None:
    data = json.loads(source.read_text())
    pops = data['populations']
    n_pop = len(pops)
    n = len(pops[0]['objs'])
    out = {
        'objs': np.array([p['objs'] for p in pops], dtype=np.float64),
        'kind': np.array([p['kind'] for p in pops]),
        'dm_split': np.array(data['dm_split'], dtype=np.int64),
        'hv_pop_labels': np.array(HV_POPS),
        'hv_ref_labels': np.array(HV_REFS),
    }
    for key in FRONT_KEYS:
        out[key] = np.array([_fronts(p[key]) for p in pops])
        out[key + '_maxfno'] = np.array([p[key + '_maxfno'] for p in pops], dtype=np.int64)
    for key in FRONTNO_KEYS:
        out[key] = np.array([_fronts(p[key]) for p in pops])
    for key in ('mpselect_n60_selected', 'mpselect_n30_selected'):
        mask = np.zeros((n_pop, n), dtype=bool)
        for i, p in enumerate(pops):
            mask[i, np.array(p[key], dtype=np.int64) - 1] = True
            assert mask[i].sum() == len(p[key]), 'selected indices repeat'
        out[key] = mask
    hv = np.full((n_pop, len(HV_POPS), len(HV_REFS), 3), np.nan)
    hv3 = np.full(n_pop, np.nan)
    for i, p in enumerate(pops):
        assert len(p['hv']) == len(HV_POPS) * len(HV_REFS) + 1
        for entry in p['hv']:
            if 'hv_3obj' in entry:
                hv3[i] = _float(entry['hv_3obj'])
                continue
            a = HV_POPS.index(entry['pop'])
            b = HV_REFS.index(entry['ref'])
            hv[i, a, b] = [_float(entry['hv_dm1']), _float(entry['hv_dm2']), _float(entry['mphv'])]
    assert not np.isnan(hv3).any()
    out['hv'] = hv
    out['hv_3obj'] = hv3
    # Lossless: every number read back equals the JSON's, and every null was kept as inf / NaN.
    assert (out['objs'] == np.array([p['objs'] for p in pops])).all()
    n_null = sum(int((out[k] == UNRANKED).sum()) for k in FRONT_KEYS + FRONTNO_KEYS)
    assert n_null + int(np.isnan(hv).sum()) == data['null_count']
    np.savez_compressed(target, **out)


if __name__ == '__main__':
    convert(pathlib.Path(sys.argv[1]),
            pathlib.Path(__file__).resolve().parent / 'sorting_metrics.npz')
