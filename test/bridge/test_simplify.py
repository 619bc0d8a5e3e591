"""Waypoint simplification: drops points within tolerance, never breaks the turn or climb limits."""
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bpuav_planner.bridge.simplify import climb_angles, simplify_path, turn_angles

EPS = 1e-9


@st.composite
def paths(draw):
    n = draw(st.integers(3, 25))
    step = st.floats(-300.0, 300.0, allow_nan=False)
    xy = np.cumsum(np.array([[draw(step), draw(step)] for _ in range(n)]), axis=0)
    z = np.array([draw(st.floats(5.0, 150.0)) for _ in range(n)])
    if draw(st.booleans()):
        z[-1] = 0.0
    return np.column_stack([xy, z])


def _segment_distance(p, a, b):
    ab = b - a
    t = 0.0 if ab @ ab == 0 else min(max((p - a) @ ab / (ab @ ab), 0.0), 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def check_simplified(path, kept, tolerance, alpha, beta, keep=()):
    assert kept[0] == 0 and kept[-1] == len(path) - 1 and np.all(np.diff(kept) > 0)
    assert set(keep) <= set(kept.tolist())
    for a, b in zip(kept[:-1], kept[1:]):
        for k in range(a + 1, b):
            assert _segment_distance(path[k], path[a], path[b]) <= tolerance + EPS
        if b > a + 1:   # a new segment
            assert climb_angles(path[[a, b]])[0] <= beta + EPS
    for a, b, c in zip(kept[:-2], kept[1:-1], kept[2:]):
        if not (b == a + 1 and c == b + 1):   # a new turn (not one of the original path)
            assert turn_angles(path[[a, b, c]])[0] <= alpha + EPS


@settings(max_examples=300, deadline=None)
@given(paths(), st.floats(0.1, 400.0), st.floats(0.05, math.pi), st.floats(0.05, math.pi / 2),
       st.data())
def test_simplification_never_breaks_the_limits(path, tolerance, alpha, beta, data):
    keep = data.draw(st.lists(st.integers(0, len(path) - 1), max_size=3, unique=True))
    kept = simplify_path(path, tolerance, alpha, beta, keep=keep)
    check_simplified(path, kept, tolerance, alpha, beta, keep)
    if (turn_angles(path) <= alpha).all() and (climb_angles(path) <= beta).all():
        sub = path[kept]   # a feasible path stays feasible
        assert (turn_angles(sub) <= alpha + EPS).all() and (climb_angles(sub) <= beta + EPS).all()


def test_straight_level_track_collapses_to_its_ends():
    path = np.column_stack([np.arange(10) * 100.0, np.zeros(10), np.full(10, 40.0)])
    assert simplify_path(path, 1.0, math.pi / 3, math.pi / 4).tolist() == [0, 9]
    assert simplify_path(path, 1.0, math.pi / 3, math.pi / 4, keep=[4]).tolist() == [0, 4, 9]


def test_zero_tolerance_keeps_every_point():
    path = np.column_stack([np.arange(5) * 100.0, np.zeros(5), np.full(5, 40.0)])
    assert simplify_path(path, 0.0, math.pi / 3, math.pi / 4).tolist() == [0, 1, 2, 3, 4]


def test_a_shortcut_that_would_climb_too_steeply_is_refused():
    # Point 1 lies within 20 m of the chord 0-2, but that chord climbs at 63° (limit 45°).
    path = np.array([[0, 0, 10.0], [5, 0, 12.0], [10, 0, 30.0]])
    assert simplify_path(path, 20.0, math.pi, math.radians(45)).tolist() == [0, 1, 2]
    assert simplify_path(path, 20.0, math.pi, math.radians(89)).tolist() == [0, 2]


def test_a_shortcut_that_would_turn_too_sharply_is_refused():
    # Chord 0-2 then 2-4 turns by 75° at point 2: allowed under 90°, refused under 60°, where the
    # original corner at point 1 (72°, already over the limit) is kept as it is.
    path = np.array([[0, 0, 40.0], [100, 0, 40.0], [110, 30, 40.0], [110, 100, 40.0], [110, 200, 40.0]])
    assert simplify_path(path, 40.0, math.radians(90), math.pi / 4).tolist() == [0, 2, 4]
    assert simplify_path(path, 40.0, math.radians(60), math.pi / 4).tolist() == [0, 1, 2, 4]
