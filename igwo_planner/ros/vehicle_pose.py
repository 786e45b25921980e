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
The vehicle's pose as ROS messages: TF ``map_frame -> vehicle_frame`` and ``vehicle_pose``.

tf2_ros is not on PyPI, so the bridge publishes ``/tf`` (tf2_msgs/TFMessage) itself, with
the QoS of tf2_ros's TransformBroadcaster (reliable, volatile, depth 100), which every TF
listener subscribes with. The pose is the :class:`~igwo_planner.mission.telemetry.Fix`:
x, y in the map frame, z the height above home, the yaw from the autopilot's heading
(identity orientation while the heading is unknown).
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TransformStamped
from igwo_planner.mission.telemetry import Fix
from igwo_planner.ros.convert import quaternion_from_yaw
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

TF_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)


def pose_msg(fix: Fix, frame_id: str, stamp: Time) -> PoseStamped:
    """Return the fix as a PoseStamped in ``frame_id``."""
    msg = PoseStamped()
    msg.header.frame_id, msg.header.stamp = frame_id, stamp
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = fix.x, fix.y, fix.z
    msg.pose.orientation = quaternion_from_yaw(0.0 if math.isnan(fix.yaw) else fix.yaw)
    return msg


def tf_msg(fix: Fix, parent: str, child: str, stamp: Time) -> TFMessage:
    """Return the fix as the one transform ``parent -> child`` of a TFMessage."""
    transform = TransformStamped()
    transform.header.frame_id, transform.header.stamp = parent, stamp
    transform.child_frame_id = child
    t = transform.transform.translation
    t.x, t.y, t.z = fix.x, fix.y, fix.z
    transform.transform.rotation = quaternion_from_yaw(0.0 if math.isnan(fix.yaw) else fix.yaw)
    return TFMessage(transforms=[transform])
