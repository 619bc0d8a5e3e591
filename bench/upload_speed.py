"""Bridge timings: conversion, file writing, upload to MAVSDK MissionRawServer over loopback UDP.

Run: .venv/bin/python bench/upload_speed.py (medians in ms; the lossy-link rows take about a minute).
"""
import os
import pathlib
import statistics
import sys
import tempfile
import time

os.environ.setdefault("MAVLINK20", "1")
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'test' / 'bridge'))
import numpy as np
from conftest import MavsdkVehicle
from relays import LossyRelay

from bpuav_planner.bridge.files import write_mission_file
from bpuav_planner.bridge.mission import MissionOptions, build_mission
from bpuav_planner.bridge.upload import upload_mission

y = [1, 2, 3, 4, 5, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 27, 28, 29, 30, 31, 31, 31, 31, 31, 31, 30, 28, 26,
     24, 22, 21, 21, 21, 21, 22, 25, 28, 31, 34, 37, 39, 41, 43, 44, 45, 46, 47, 49, 50]
path = np.column_stack([np.arange(50) * 100.0, (np.array(y) - 1) * 100.0, np.full(50, 45.8)])
path[-1, 2] = 0.0
uhps = np.array([[2500, 3000, 0], [3400, 2000, 0], [4000, 3500, 0.]])
origin = (47.397742, 8.545594, 488.0)

def med(f, n):
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts) * 1e3

print('build_mission 50 pts, 3 UHPs: %.2f ms' % med(lambda: build_mission(path, origin, uhps), 50))
simplified = MissionOptions(simplify_tolerance=5.0)
print('build_mission + simplify 5 m: %.2f ms, %d items (vs %d)' % (
    med(lambda: build_mission(path, origin, uhps, simplified), 20),
    len(build_mission(path, origin, uhps, simplified).items), len(build_mission(path, origin, uhps).items)))
d = pathlib.Path(tempfile.mkdtemp())
print('write .waypoints: %.2f ms, .plan: %.2f ms' % (
    med(lambda: write_mission_file(path, d / 'm.waypoints', origin, uhps), 20),
    med(lambda: write_mission_file(path, d / 'm.plan', origin, uhps), 20)))
for ap in ('ardupilot', 'px4'):
    plan = build_mission(path, origin, uhps, MissionOptions(autopilot=ap))
    v = MavsdkVehicle()
    up = [upload_mission(plan, f'udpout:127.0.0.1:{v.port}').duration_s * 1e3 for _ in range(20)]
    ver = [upload_mission(plan, f'udpout:127.0.0.1:{v.port}', verify=True).duration_s * 1e3 for _ in range(10)]
    print(f'{ap}: {len(plan.items)} items upload median {statistics.median(up):.1f} ms '
          f'(min {min(up):.1f}, max {max(up):.1f}); upload+verify median {statistics.median(ver):.1f} ms')
    v.close()
plan = build_mission(path, origin, uhps, MissionOptions(autopilot='px4'))
for period, phase in ((4, 2), (10, 5)):
    res = []
    for _ in range(2):
        v = MavsdkVehicle()
        r = LossyRelay(v.port, period, phase)
        rep = upload_mission(plan, f'udpout:127.0.0.1:{r.port}', timeout=0.6, retries=3, verify=True)
        res.append((round(rep.duration_s, 2), rep.retransmissions, dict(r.dropped)))
        r.close()
        v.close()
    print(f'lossy 1/{period} of mission packets, timeout 0.6 s: {res}')
