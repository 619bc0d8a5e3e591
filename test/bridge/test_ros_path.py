"""nav_msgs/Path and PoseArray -> arrays (pure: only the message fields are read)."""
import numpy as np
import pytest
from geometry_msgs.msg import Pose, PoseArray, PoseStamped
from nav_msgs.msg import Path

from bpuav_planner.bridge.mission import PathError
from bpuav_planner.bridge.ros_path import path_to_array, pose_array_to_uhps


def make_path(points, frame='map'):
    msg = Path()
    msg.header.frame_id = frame
    for x, y, z in points:
        ps = PoseStamped()
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = x, y, z
        msg.poses.append(ps)
    return msg


def test_path_to_array_keeps_order_and_values():
    pts = [(0.0, 0.0, 45.8), (100.0, 200.0, 60.0), (200.0, 300.0, 0.0)]
    np.testing.assert_array_equal(path_to_array(make_path(pts)), np.array(pts))


@pytest.mark.parametrize('points, frame, match', [([], 'map', r'poses: must have shape|at least 2'),
                                                  ([(0.0, 0.0, 10.0), (1.0, 1.0, -1.0)], 'map', 'negative'),
                                                  ([(0.0, 0.0, 10.0), (1.0, 1.0, 0.0)], '', "got ''")])
def test_path_to_array_rejects_with_named_errors(points, frame, match):
    with pytest.raises(PathError, match=match):
        path_to_array(make_path(points, frame))


def test_pose_array_to_uhps():
    msg = PoseArray()
    msg.header.frame_id = 'map'
    assert pose_array_to_uhps(msg).shape == (0, 3)
    pose = Pose()
    pose.position.x, pose.position.y = 2500.0, 3000.0
    msg.poses.append(pose)
    np.testing.assert_array_equal(pose_array_to_uhps(msg), [[2500.0, 3000.0, 0.0]])
    msg.header.frame_id = 'world'
    with pytest.raises(PathError, match="header.frame_id: expected 'map'"):
        pose_array_to_uhps(msg)
