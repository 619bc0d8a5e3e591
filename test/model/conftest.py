"""Golden test data of test/data/golden (converted from the reference run; see PROVENANCE.md there)."""
import json
import pathlib

import numpy as np
import pytest

from bpuav_planner.model import load_reference_json

GOLDEN = pathlib.Path(__file__).resolve().parents[1] / 'data' / 'golden'


def _read_golden(name: str) -> tuple[dict, dict]:
    """(header, arrays) of one converted golden file."""
    with np.load(GOLDEN / name, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files if k != 'header'}
        header = json.loads(npz['header'].tobytes().decode('utf-8'))
    return header, arrays


def _assert_close(actual, expected, what: str) -> None:
    """Every number within max(rel 1e-12, abs 1e-9) of the golden value."""
    actual, expected = np.asarray(actual, dtype=np.float64), np.asarray(expected, dtype=np.float64)
    assert actual.shape == expected.shape, f'{what}: shape {actual.shape} != {expected.shape}'
    tol = np.maximum(1e-12 * np.abs(expected), 1e-9)
    bad = np.abs(actual - expected) > tol
    assert not bad.any(), (f'{what}: {int(bad.sum())} values differ, first at {np.argwhere(bad)[0]}: '
                           f'{actual[bad][0]!r} vs {expected[bad][0]!r}')


@pytest.fixture(scope='session')
def golden_json(tmp_path_factory) -> pathlib.Path:
    """The golden reference data struct written back as JSON (exercises load_reference_json)."""
    header, arrays = _read_golden('scenario_test.npz')
    data = dict(header['data_scalars'])
    data.update({k: v.tolist() for k, v in arrays.items()})
    path = tmp_path_factory.mktemp('golden') / 'scenario_test.json'
    path.write_text(json.dumps({'setting': header['setting'], 'data': data}))
    return path


@pytest.fixture(scope='session')
def golden_scenario(golden_json):
    """Scenario of the golden (Octave) map, test.m setting."""
    return load_reference_json(golden_json)


@pytest.fixture(scope='session')
def read_golden():
    """``read_golden(name) -> (header, arrays)`` of one converted golden file."""
    return _read_golden


@pytest.fixture(scope='session')
def assert_close():
    """``assert_close(actual, expected, what)``: every number within max(rel 1e-12, abs 1e-9)."""
    return _assert_close
