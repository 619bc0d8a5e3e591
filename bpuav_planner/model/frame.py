"""The walk frame: the reference encoding for any start and goal (extends spec §2).

The reference walks from S = (0, 0) to E = (48, 48) one cell of map x per
segment, and the genes choose the y increments. For any start/goal the same
encoding runs in a mirrored/transposed frame:

* walk axis ``a`` = the axis of the larger |goal - start| (ties: axis 0);
  cross axis ``b`` = the other one;
* ``B = |goal_a - start_a|`` segments, ``D = 2B`` genes;
* track point k sits at ``cell_a = start_a + s_a k`` with ``s_a = sign(goal_a - start_a)``
  and ``cell_b = start_b + s_b (c_1 + ... + c_k)`` clamped to the map, with
  ``s_b = sign(goal_b - start_b)`` (+1 when equal), so a positive increment
  moves towards the goal exactly as in the reference; point B is the goal.

For start (0, 0), goal (48, 48) the frame is the identity (a = 0, s_a = s_b = +1)
and every number equals the reference's. Decoding returns GLOBAL cells, and all
objectives are computed on global cells and metres, so the UHP distances are
right in every direction (the other objectives are invariant anyway).
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class WalkFrame:
    """Walk axis, signs and sizes of the local frame of one start/goal pair."""

    walk_axis: int
    walk_sign: int
    cross_sign: int
    segments: int
    cross_size: int
    start: tuple
    goal: tuple

    @property
    def n_var(self) -> int:
        """Decision variables D = 2B (spec §2.1)."""
        return 2 * self.segments

    @property
    def cross_axis(self) -> int:
        """The axis the y-genes move along."""
        return 1 - self.walk_axis


def walk_frame(start: tuple, goal: tuple, shape: tuple) -> WalkFrame:
    """The frame of ``start -> goal`` on a map of ``shape`` cells (module docstring)."""
    delta = (goal[0] - start[0], goal[1] - start[1])
    walk = 0 if abs(delta[0]) >= abs(delta[1]) else 1
    cross = 1 - walk
    return WalkFrame(walk_axis=walk,
                     walk_sign=1 if delta[walk] > 0 else -1,
                     cross_sign=-1 if delta[cross] < 0 else 1,
                     segments=abs(delta[walk]),
                     cross_size=shape[cross],
                     start=tuple(start), goal=tuple(goal))
