"""SIGINT/SIGTERM at random moments of a running planner process: how do the processes end? (docs/node.md, Shutdown)

Starts ``python -m bpuav_planner.nodes.planner`` on the embedded scenario with a long budget,
waits a random time (so the signal lands during start-up, a plan, a replan or idle), sends SIGINT
(every third trial SIGTERM) and records the exit status and how long the exit took. Prints the
count per exit status; an exit of -11 is the SIGSEGV this loop hunts. A process still running 30 s
after the signal counts as 'hung'; it gets SIGABRT, and the threads' stacks that faulthandler
writes then are printed. ``--root`` runs another
checkout's code (for example an old commit in a ``git worktree``) with this environment.

    .venv/bin/python bench/signal_loop.py --trials 500
    .venv/bin/python bench/signal_loop.py --module bpuav_planner.nodes.planner_node --trials 100
"""
import argparse
import collections
import os
import pathlib
import random
import signal
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def trial(root: pathlib.Path, module: str, delay: float, sig: int, env: dict) -> tuple:
    """(exit status, seconds from the signal to the exit, last stderr line) of one planner process."""
    cmd = [sys.executable, '-m', module, '--ros-args',
           '-p', 'use_default_scenario:=true', '-p', 'evaluations:=4000000']
    with tempfile.TemporaryFile('w+') as err:
        proc = subprocess.Popen(cmd, cwd=root, stdout=subprocess.DEVNULL, stderr=err, env=env)
        time.sleep(delay)
        t0 = time.monotonic()
        proc.send_signal(sig)
        try:
            rc = proc.wait(30.0)
        except subprocess.TimeoutExpired:
            # SIGABRT makes faulthandler (PYTHONFAULTHANDLER) write every thread's stack: where it hangs.
            proc.send_signal(signal.SIGABRT)
            try:
                proc.wait(10.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            rc = 'hung'
        took = time.monotonic() - t0
        err.seek(0)
        text = err.read().strip()
    lines = text.splitlines()
    return rc, took, text if rc == 'hung' else (lines[-1] if lines else '')


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--trials', type=int, default=100)
    p.add_argument('--max-delay', type=float, default=6.0, help='signal after U(0.3, this) seconds')
    p.add_argument('--seed', type=int, default=12)
    p.add_argument('--root', type=pathlib.Path, default=ROOT, help='checkout whose code runs (default this one)')
    p.add_argument('--module', default='bpuav_planner.nodes.planner',
                   help='program module (bpuav_planner.nodes.planner_node: the node without the early handlers)')
    args = p.parse_args()
    rng = random.Random(args.seed)
    # Each process on its own ROS domain and without discovery beyond this machine, as the tests run.
    env = {**os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'ROS_DOMAIN_ID': str(100 + os.getpid() % 100),
           'PYTHONFAULTHANDLER': '1'}
    counts, slow, examples = collections.Counter(), [], {}
    t_start = time.monotonic()
    for i in range(args.trials):
        sig = signal.SIGTERM if i % 3 == 2 else signal.SIGINT
        rc, took, last = trial(args.root, args.module, rng.uniform(0.3, args.max_delay), sig, env)
        counts[rc] += 1
        slow.append(took)
        if rc != 0:
            examples.setdefault(rc, last)
            shown = last if rc == 'hung' else last[-200:]
            print(f'trial {i}: {signal.Signals(sig).name} -> exit {rc} after {took:.2f} s: {shown}', flush=True)
    slow.sort()
    print(f'{args.trials} trials of {args.module} in {args.root} in {time.monotonic() - t_start:.0f} s')
    print('exit status counts:', dict(counts))
    print(f'exit time after the signal: median {slow[len(slow) // 2]:.2f} s, max {slow[-1]:.2f} s')


if __name__ == '__main__':
    main()
