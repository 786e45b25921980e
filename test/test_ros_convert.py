# Copyright 2026 The igwo_planner Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Message <-> core conversions of the planner node, without a ROS graph."""

import math

from geometry_msgs.msg import Pose, PoseStamped, Quaternion
from igwo_planner.ros import convert
from nav_msgs.msg import OccupancyGrid
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message


def _grid_msg(info: dict[str, float] | None = None) -> OccupancyGrid:
    """Return a valid 4 x 3 grid, then overwrite the `info` fields given."""
    data = np.arange(12, dtype=np.int8)
    msg = convert.occupancy_grid_msg(data, 4, 3, 0.5, origin_x=-1.0, origin_y=2.0,
                                     origin_yaw=0.0, frame_id='world')
    for key, value in (info or {}).items():
        setattr(msg.info, key, value)
    return msg


def test_occupancy_grid_round_trip_keeps_row_major_data_and_geometry() -> None:
    msg = _grid_msg()
    args = convert.occupancy_grid_args(msg)
    assert args['width'] == 4 and args['height'] == 3
    assert args['resolution'] == 0.5
    assert (args['origin_x'], args['origin_y']) == (-1.0, 2.0)
    assert args['origin_yaw'] == pytest.approx(0.0)
    np.testing.assert_array_equal(args['data'], np.arange(12, dtype=np.int8))
    assert args['data'].dtype == np.int8
    assert msg.header.frame_id == 'world'


def test_float32_resolution_comes_back_as_the_decimal_it_stands_for() -> None:
    msg = deserialize_message(serialize_message(_grid_msg({'resolution': 0.1})),
                              OccupancyGrid)
    assert msg.info.resolution != 0.1  # float32 on the wire
    assert convert.occupancy_grid_args(msg)['resolution'] == 0.1
    assert convert.float32_to_decimal(0.05000000074505806) == 0.05
    assert math.isnan(convert.float32_to_decimal(math.nan))


def test_origin_yaw_is_read_from_the_quaternion() -> None:
    msg = _grid_msg()
    msg.info.origin.orientation = convert.quaternion_from_yaw(0.7)
    assert convert.occupancy_grid_args(msg)['origin_yaw'] == pytest.approx(0.7)


@pytest.mark.parametrize(('field', 'value', 'needle'), [
    ('width', 0, 'no cells'),
    ('height', 0, 'no cells'),
    ('width', 5, 'width x height'),
    ('resolution', 0.0, 'resolution'),
    ('resolution', -0.1, 'resolution'),
    ('resolution', math.nan, 'resolution'),
    ('resolution', math.inf, 'resolution'),
])
def test_malformed_grids_are_refused(field: str, value: float, needle: str) -> None:
    with pytest.raises(convert.MessageError, match=needle):
        convert.occupancy_grid_args(_grid_msg({field: value}))


def test_huge_declared_size_with_little_data_is_refused_before_allocating() -> None:
    msg = _grid_msg()
    msg.info.width = msg.info.height = 2**31 - 1
    with pytest.raises(convert.MessageError, match='more than'):
        convert.occupancy_grid_args(msg)


def test_non_finite_origin_and_zero_quaternion_are_refused() -> None:
    msg = _grid_msg()
    msg.info.origin.position.x = math.nan
    with pytest.raises(convert.MessageError, match='origin'):
        convert.occupancy_grid_args(msg)
    msg = _grid_msg()
    msg.info.origin.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)
    with pytest.raises(convert.MessageError, match='rotation'):
        convert.occupancy_grid_args(msg)


def test_pose_to_xy_refuses_nan_positions_and_quaternions() -> None:
    pose = Pose()
    pose.position.x, pose.position.y = 1.5, -2.0
    np.testing.assert_array_equal(convert.pose_to_xy(pose), [1.5, -2.0])
    pose.position.y = math.inf
    with pytest.raises(convert.MessageError, match='position'):
        convert.pose_to_xy(pose)
    pose = Pose()
    pose.orientation.z = math.nan
    with pytest.raises(convert.MessageError, match='orientation'):
        convert.pose_to_xy(pose)


def test_only_a_start_left_at_its_defaults_is_unset() -> None:
    assert convert.is_unset(PoseStamped())
    framed = PoseStamped()
    framed.header.frame_id = 'map'
    moved = PoseStamped()
    moved.pose.position.x = 0.5
    assert not convert.is_unset(framed) and not convert.is_unset(moved)


def test_a_make_plan_tolerance_must_be_finite_and_not_negative() -> None:
    assert convert.tolerance(0.0) == 0.0
    assert convert.tolerance(1.5) == 1.5
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(convert.MessageError, match=f'tolerance must be .*got {bad}'):
            convert.tolerance(bad)


def test_path_poses_face_the_next_waypoint_and_the_last_keeps_the_goal_orientation() -> None:
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 2.0]])
    goal_q = convert.quaternion_from_yaw(-1.0)
    goal_q = Quaternion(x=goal_q.x * 3, y=goal_q.y * 3, z=goal_q.z * 3, w=goal_q.w * 3)
    msg = convert.path_msg(points, 'map', convert.Time(sec=7, nanosec=5), goal_q)
    assert msg.header.frame_id == 'map' and msg.header.stamp.sec == 7
    assert len(msg.poses) == 4
    yaws = [convert.yaw_from_quaternion(p.pose.orientation) for p in msg.poses]
    assert yaws[:3] == pytest.approx([0.0, math.pi / 2, 3 * math.pi / 4])
    assert yaws[3] == pytest.approx(-1.0)
    last = msg.poses[-1].pose.orientation
    assert math.hypot(last.x, last.y, last.z, last.w) == pytest.approx(1.0)
    for pose in msg.poses:
        assert pose.header.frame_id == 'map' and pose.header.stamp.nanosec == 5
        assert pose.pose.position.z == 0.0
    np.testing.assert_allclose(convert.path_to_array(msg), points)


def test_repeated_waypoints_keep_a_meaningful_heading() -> None:
    points = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 1.0], [0.0, 1.0], [1.0, 1.0]])
    yaws = convert.path_headings(points)
    assert yaws == pytest.approx([math.pi / 2, math.pi / 2, 0.0, 0.0, 0.0])
    # A repeated last waypoint keeps the heading it arrived with.
    yaws = convert.path_headings(np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]]))
    assert yaws == pytest.approx([math.pi / 4] * 3)


def test_last_pose_without_usable_goal_orientation_keeps_the_last_heading() -> None:
    points = np.array([[0.0, 0.0], [0.0, 1.0]])
    msg = convert.path_msg(points, 'map', convert.Time(),
                           Quaternion(x=0.0, y=0.0, z=0.0, w=0.0))
    assert convert.yaw_from_quaternion(msg.poses[-1].pose.orientation) == pytest.approx(
        math.pi / 2)


def test_empty_and_single_point_paths() -> None:
    assert convert.path_msg(np.empty((0, 2)), 'map', convert.Time()).poses == []
    assert convert.path_to_array(convert.path_msg(np.empty((0, 2)), 'map',
                                                  convert.Time())).shape == (0, 2)
    msg = convert.path_msg(np.array([[3.0, 4.0]]), 'map', convert.Time(),
                           convert.quaternion_from_yaw(2.0))
    assert convert.yaw_from_quaternion(msg.poses[0].pose.orientation) == pytest.approx(2.0)


def test_yaw_quaternion_round_trip() -> None:
    for yaw in np.linspace(-3.1, 3.1, 13):
        assert convert.yaw_from_quaternion(convert.quaternion_from_yaw(yaw)) == pytest.approx(
            yaw)


def test_a_plan_to_upload_must_be_named_in_the_map_frame_non_empty_and_finite() -> None:
    points = np.array([[0.0, 0.0], [3.0, 4.0]])
    msg = convert.path_msg(points, 'map', convert.Time())
    assert np.array_equal(convert.plan_points(msg, 'map'), points)
    for frame in ('odom', ''):  # unlike a pose, a plan's empty frame is not the map's
        msg.header.frame_id = frame
        with pytest.raises(convert.MessageError, match=f"frame_id '{frame}' is not the map"):
            convert.plan_points(msg, 'map')
    with pytest.raises(convert.MessageError, match='no poses'):
        convert.plan_points(convert.path_msg(np.empty((0, 2)), 'map', convert.Time()), 'map')
    bad = convert.path_msg(np.array([[0.0, 0.0], [math.nan, 1.0]]), 'map', convert.Time())
    with pytest.raises(convert.MessageError, match='NaN or infinite'):
        convert.plan_points(bad, 'map')
