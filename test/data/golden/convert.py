"""Convert the reference golden JSON files into the compact test data of this folder.

Usage (from the repository root; the source folder defaults to /work/shared/golden)::

    .venv/bin/python test/data/golden/convert.py [SOURCE_DIR]

Writes ``scenario_test.npz`` and ``case_test_1.npz`` .. ``case_test_6.npz``:
every number as float64 (or bool/int64 where the source is logical/integer),
compressed; the non-array fields as a JSON ``header`` (UTF-8 bytes). JSON
floats read back exactly (the source wrote enough digits), so the conversion
is lossless; ``null`` (non-finite) never occurs in these files and is refused.
The tests read only these .npz files.
"""
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PARTS = ('tracelensum', 'trace_heightsum', 'cosum', 'distsum', 'risk_diesum', 'risk_moneysum',
         'noise_impactsum', 'alphasum', 'cv_alpha', 'cv_beta', 'cv_s', 'cv_dist', 'cv_total')
DETAIL_ARRAYS = ('trace_ijz', 'genes_rounded_clamped', 'trace_heightmin', 'risk_die', 'risk_money',
                 'noise', 'trace_len', 'trace_len_xy', 'trace_alpha', 'trace_beta', 'trace_cos', 'disMat')
SCENARIO_ARRAYS = ('populations_risk', 'road_risk', 'minh', 'IOT_pos', 'lb', 'ub', 'map_step',
                   'map_size', 'S', 'E')


def _floats(value) -> np.ndarray:
    a = np.array(value, dtype=object)
    if any(v is None for v in a.ravel()):
        raise ValueError('null (non-finite) value in the source; the converter does not expect any')
    return np.array(value, dtype=np.float64)


def _save(path: Path, header: dict, arrays: dict) -> None:
    blob = json.dumps(header, sort_keys=True).encode('utf-8')
    np.savez_compressed(path, header=np.frombuffer(blob, dtype=np.uint8), **arrays)


def convert_scenario(src: Path) -> None:
    """scenario_test.json -> scenario_test.npz: the ``data`` struct (arrays + scalar header)."""
    doc = json.loads((src / 'scenario_test.json').read_text())
    data = doc['data']
    arrays = {k: _floats(data[k]) for k in SCENARIO_ARRAYS}
    if not np.array_equal(_floats(doc['bulid_xyz']), arrays['minh']):
        raise ValueError('bulid_xyz differs from data.minh')
    scalars = {k: v for k, v in data.items() if k not in SCENARIO_ARRAYS}
    header = {'meta': doc['meta'], 'setting': doc['setting'], 'built_like': doc['built_like'],
              'map_rng': doc['map_rng'], 'data_scalars': scalars, 'source': 'scenario_test.json'}
    _save(HERE / 'scenario_test.npz', header, arrays)


def convert_case(src: Path, case: int) -> None:
    """case_test_K.json -> case_test_K.npz: X, fit, parts (n, 13), penalised, detail rows."""
    doc = json.loads((src / f'case_test_{case}.json').read_text())
    details = doc['details']
    arrays = {
        'X': _floats(doc['X']),
        'fit': _floats(doc['fit']),
        'parts': np.column_stack([_floats(doc['parts'][k]) for k in PARTS]),
        'penalised': np.array(doc['penalised'], dtype=bool),
        'detail_rows': np.array([d['row'] for d in details], dtype=np.int64),
    }
    for key in DETAIL_ARRAYS:
        arrays['detail_' + key] = np.stack([_floats(d[key]) for d in details])
    header = {k: doc[k] for k in ('meta', 'setting', 'case', 'reference_function', 'objective_names',
                                  'fit_expression', 'penalty', 'random_vectors', 'handmade_vectors',
                                  'handmade_descriptions', 'parts_doc', 'details_doc')}
    header['parts_columns'] = list(PARTS)
    header['source'] = f'case_test_{case}.json'
    _save(HERE / f'case_test_{case}.npz', header, arrays)


def main(argv: list[str]) -> None:
    """Convert every golden file of the source folder (argv[1], default /work/shared/golden)."""
    src = Path(argv[1]) if len(argv) > 1 else Path('/work/shared/golden')
    convert_scenario(src)
    for case in range(1, 7):
        convert_case(src, case)


if __name__ == '__main__':
    main(sys.argv)
