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

"""
The planner's own TF buffer against hand-computed chains, and the Transforms built on it.

Every expected value below is worked out by hand from the links (a yaw of 90 degrees takes
(x, y) to (-y, x)), not by the code under test.
"""

from __future__ import annotations

import math
import threading
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from igwo_planner.ros import tf_buffer
from igwo_planner.ros.tf_buffer import (
    ConnectivityException, ExtrapolationException, LookupException, TransformBuffer)
from igwo_planner.ros.transforms import TransformError, Transforms
from igwo_planner.testing.messages import pose
from igwo_planner.testing.probe import ProbeNode
import pytest

S = 1_000_000_000  # ns per s


def link(parent: str, child: str, x: float, y: float, yaw_deg: float = 0.0,
         t: float = 0.0) -> TransformStamped:
    msg = TransformStamped()
    msg.header.frame_id, msg.child_frame_id = parent, child
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(round(t * S), S)
    msg.transform.translation.x, msg.transform.translation.y = x, y
    half = math.radians(yaw_deg) / 2.0
    msg.transform.rotation.z, msg.transform.rotation.w = math.sin(half), math.cos(half)
    return msg


def at(t: float) -> Time:
    sec, nanosec = divmod(round(t * S), S)
    return Time(sec=sec, nanosec=nanosec)


def xy_yaw(msg: TransformStamped) -> tuple[float, float, float]:
    r = msg.transform.rotation
    yaw = math.degrees(math.atan2(2 * (r.w * r.z + r.x * r.y), 1 - 2 * (r.y ** 2 + r.z ** 2)))
    return msg.transform.translation.x, msg.transform.translation.y, yaw


def test_a_chain_composes_and_inverts_exactly() -> None:
    buffer = TransformBuffer()
    buffer.set_transforms([link('map', 'odom', 1.0, 2.0, 90.0)], static=True)
    buffer.set_transforms([link('odom', 'base_link', 0.5, 0.0, 30.0, t=5.0)], static=False)
    # base_link's origin: (1, 2) + rot90 (0.5, 0) = (1, 2.5); heading 90 + 30
    msg = buffer.lookup_transform('map', 'base_link', Time())
    assert xy_yaw(msg) == pytest.approx((1.0, 2.5, 120.0))
    assert (msg.header.frame_id, msg.child_frame_id) == ('map', 'base_link')
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (5, 0)
    # the inverse: map's origin seen from base_link, rotated by -120
    back = buffer.lookup_transform('base_link', 'map', Time())
    x, y, yaw = xy_yaw(back)
    c, s = math.cos(math.radians(-120)), math.sin(math.radians(-120))
    assert (x, y, yaw) == pytest.approx((-(c * 1.0 - s * 2.5), -(s * 1.0 + c * 2.5), -120.0))
    rotation = msg.transform.rotation
    assert math.hypot(rotation.x, rotation.y, rotation.z, rotation.w) == pytest.approx(1.0)


def test_siblings_meet_at_their_common_ancestor() -> None:
    buffer = TransformBuffer()
    buffer.set_transforms([link('map', 'odom', 1.0, 0.0), link('map', 'gps', 0.0, 3.0, 90.0)],
                          static=True)
    buffer.set_transforms([link('odom', 'base_link', 2.0, 0.0, t=1.0)], static=False)
    # base_link is at (3, 0) in map; in gps (origin (0, 3), yaw 90): rot-90 ((3, 0) - (0, 3))
    assert xy_yaw(buffer.lookup_transform('gps', 'base_link', Time())) == pytest.approx(
        (-3.0, -3.0, -90.0))


def test_latest_time_is_the_oldest_newest_link_and_links_are_interpolated() -> None:
    buffer = TransformBuffer()
    buffer.set_transforms([link('odom', 'base_link', 0.0, 0.0, 0.0, t=1.0),
                           link('odom', 'base_link', 1.0, 0.0, 90.0, t=2.0)], static=False)
    buffer.set_transforms([link('map', 'odom', 10.0, 0.0, t=1.5)], static=False)
    msg = buffer.lookup_transform('map', 'base_link', Time())
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1, S // 2)
    assert xy_yaw(msg) == pytest.approx((10.5, 0.0, 45.0))  # halfway, slerp
    assert xy_yaw(buffer.lookup_transform('odom', 'base_link', at(1.25))) == pytest.approx(
        (0.25, 0.0, 22.5))


def test_static_links_hold_at_every_time_and_stamp_zero() -> None:
    buffer = TransformBuffer()
    buffer.set_transforms([link('map', 'odom', 1.0, 0.0), link('odom', 'base_link', 1.0, 0.0)],
                          static=True)
    msg = buffer.lookup_transform('map', 'base_link', at(123.0))
    assert xy_yaw(msg) == pytest.approx((2.0, 0.0, 0.0))
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)


def test_lookups_that_cannot_be_answered_say_why() -> None:
    buffer = TransformBuffer()
    buffer.set_transforms([link('odom', 'base_link', 0.0, 0.0, t=1.0),
                           link('odom', 'base_link', 1.0, 0.0, t=2.0)], static=False)
    buffer.set_transforms([link('world', 'map', 0.0, 0.0)], static=True)
    with pytest.raises(LookupException, match='"earth" passed to lookupTransform argument '
                                              'target_frame does not exist'):
        buffer.lookup_transform('earth', 'base_link', Time())
    with pytest.raises(ConnectivityException, match="between 'map' and 'base_link'"):
        buffer.lookup_transform('map', 'base_link', Time())
    with pytest.raises(ExtrapolationException, match='extrapolation into the future'):
        buffer.lookup_transform('odom', 'base_link', at(2.5))
    with pytest.raises(ExtrapolationException, match='extrapolation into the past'):
        buffer.lookup_transform('odom', 'base_link', at(0.5))
    assert not buffer.can_transform('map', 'base_link', Time())
    assert buffer.frame_exists('odom') and buffer.frame_exists('/world')
    assert not buffer.frame_exists('earth')


def test_dynamic_history_is_kept_for_the_cache_time_only() -> None:
    buffer = TransformBuffer()
    for t in range(0, 31):
        buffer.set_transforms([link('odom', 'base_link', float(t), 0.0, t=float(t))], False)
    buffer.lookup_transform('odom', 'base_link', at(30.0 - tf_buffer.CACHE_S))
    with pytest.raises(ExtrapolationException):
        buffer.lookup_transform('odom', 'base_link', at(29.0 - tf_buffer.CACHE_S))


def test_a_lookup_with_a_timeout_waits_for_the_transform() -> None:
    buffer = TransformBuffer()
    waiting = threading.Event()
    result: list[TransformStamped] = []

    def lookup() -> None:
        waiting.set()
        result.append(buffer.lookup_transform('map', 'base_link', Time(), 60.0))
    thread = threading.Thread(target=lookup)
    thread.start()
    waiting.wait()
    buffer.set_transforms([link('map', 'base_link', 4.0, 0.0)], static=True)
    thread.join(60.0)
    assert result and xy_yaw(result[0]) == pytest.approx((4.0, 0.0, 0.0))


@pytest.fixture
def transforms(ros_env: dict[str, str]) -> Transforms:
    probe = ProbeNode('transforms_probe')
    yield Transforms(probe.node)
    probe.close()


def test_the_robot_pose_is_refused_once_older_than_the_tolerance(
        transforms: Transforms) -> None:
    """A stale dynamic chain is a TransformError saying its age; static never goes stale."""
    buffer = transforms._buffer
    now = transforms._node.get_clock().now().nanoseconds / S
    buffer.set_transforms([link('map', 'odom', 1.0, 0.0)], static=True)
    buffer.set_transforms([link('odom', 'base_link', 1.0, 2.0, t=now - 2.0)], static=False)
    with pytest.raises(TransformError, match=r"'base_link' to 'map' is 2\.\d\d s old, more "
                                             r'than transform_tolerance \(0\.3 s\)'):
        transforms.robot_pose('map', 'base_link', 0.3)
    assert transforms.robot_pose('map', 'base_link', 5.0).pose.position.x == pytest.approx(2.0)
    buffer.set_transforms([link('odom', 'base_link', 1.0, 2.0, t=now + 0.05)], static=False)
    fresh = transforms.robot_pose('map', 'base_link', 0.3)
    assert (fresh.header.frame_id, fresh.pose.position.x, fresh.pose.position.y) == (
        'map', pytest.approx(2.0), pytest.approx(2.0))
    buffer.set_transforms([link('map', 'fixed_mount', 0.0, 1.0)], static=True)
    assert transforms.robot_pose('map', 'fixed_mount', 0.3).pose.position.y == 1.0
    with pytest.raises(TransformError, match="no transform from 'nowhere' to 'map'"):
        transforms.robot_pose('map', 'nowhere', 0.0)
    assert transforms.knows('base_link') and not transforms.knows('nowhere')


def test_a_pose_is_moved_and_turned_into_the_target_frame(transforms: Transforms) -> None:
    transforms._buffer.set_transforms([link('map', 'odom', 1.0, 2.0, 90.0)], static=True)
    moved = transforms.to_frame(pose(1.0, 0.0, 'odom', yaw=math.radians(10.0)), 'map', 0.0)
    assert (moved.header.frame_id, moved.pose.position.x, moved.pose.position.y) == (
        'map', pytest.approx(1.0), pytest.approx(3.0))
    q = moved.pose.orientation
    assert math.degrees(2 * math.atan2(q.z, q.w)) == pytest.approx(100.0)


def test_a_stale_robot_pose_waits_for_a_fresh_one_within_the_tolerance(
        transforms: Transforms) -> None:
    buffer = transforms._buffer
    now = transforms._node.get_clock().now().nanoseconds / S
    buffer.set_transforms([link('map', 'base_link', 1.0, 0.0, t=now - 100.0)], static=False)
    result: list[Any] = []
    looking = threading.Event()

    def look() -> None:
        looking.set()
        result.append(transforms.robot_pose('map', 'base_link', 30.0))
    thread = threading.Thread(target=look)
    thread.start()
    looking.wait()
    buffer.set_transforms([link('map', 'base_link', 2.0, 0.0, t=now)], static=False)
    thread.join(60.0)
    assert result and result[0].pose.position.x == pytest.approx(2.0)
