"""Long fuzzing run of every msg_adapters decoder and of the planner node's callbacks.

The same properties as test/msg_adapters/test_fuzz.py and test/nodes/test_fuzz_callbacks.py
(CI runs 150 and 120 examples), with a large example count:

    .venv/bin/python bench/fuzz_adapters.py [--examples 5000] [--node-examples 1000]

Prints the time per decoder; an escaping exception is reported by hypothesis (shrunk) and
ends the run with a traceback.
"""
import argparse
import os
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
sys.path.insert(0, str(ROOT))
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='bpuav_fuzz_'))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import importlib.util  # noqa: E402

import adapter_strategies as S  # noqa: E402


def main() -> int:
    """Fuzz every decoder, then the node callbacks; returns 0 when nothing escaped."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--examples', type=int, default=5000, help='examples per decoder')
    ap.add_argument('--node-examples', type=int, default=1000, help='messages fed to the node callbacks')
    args = ap.parse_args()
    for name, strategy, decoder in S.decoders():
        t0 = time.perf_counter()
        S.fuzz_decoder(strategy, decoder, args.examples)
        print(f'{name:22s} {args.examples} examples ok in {time.perf_counter() - t0:.1f} s')
    spec = importlib.util.spec_from_file_location('fuzz_callbacks', ROOT / 'test' / 'nodes' / 'test_fuzz_callbacks.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    t0 = time.perf_counter()
    module.fuzz_callbacks(args.node_examples)
    print(f'{"node callbacks":22s} {args.node_examples} examples ok in {time.perf_counter() - t0:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
