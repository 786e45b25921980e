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
The planner's TF: the robot pose, and poses of other frames brought into the map frame.

As Nav2's planner_server does through its costmap (``getRobotPose``,
``transformPoseToGlobalFrame``): the robot pose is the transform of ``robot_base_frame``
into the global frame at the latest available time, waiting up to
``transform_tolerance`` for it; a pose stamped in another frame is transformed at its own
stamp (zero: the latest). A lookup that fails raises :class:`TransformError` with tf2's
reason, which the node reports as ``TF_ERROR``.

A stale robot pose is unavailable too: when the newest time the whole chain is known at
is older than ``transform_tolerance`` by the node's clock (a broadcaster that stopped, such
as a mission bridge whose vehicle telemetry went stale), the pose is refused saying how
old it is, rather than planned from: the "transform timeout" check of the ROS 1 and early
Nav2 costmaps. Static transforms (``/tf_static``) never go stale: a chain of static links
only is stamped zero.

The buffer is tf2_ros's (Buffer + TransformListener) where tf2_ros is importable, as on any
Jazzy install, and otherwise :mod:`~igwo_planner.ros.tf_buffer` (the PyPI set-up), which
has the same lookup interface; :attr:`Transforms.backend` names the one in use.
"""

from __future__ import annotations

import time
from typing import Any

from geometry_msgs.msg import PoseStamped
from igwo_planner.ros import tf_buffer
from igwo_planner.ros.tf_buffer import quaternion_product, Rigid, rigid_of
from rclpy.duration import Duration
from rclpy.time import Time

try:  # a Jazzy install: the real thing
    import tf2_ros
except ImportError:  # the PyPI set-up: no tf2_ros wheel
    tf2_ros = None


STALE_POLL_S = 0.01  # how often a stale robot pose is looked up again while it may wait


class TransformError(Exception):
    """A pose that cannot be had in the frame asked for; the message says why."""


class Transforms:
    """The TF buffer of `node` and the two lookups the planner makes with it."""

    def __init__(self, node: Any) -> None:
        """Listen to /tf and /tf_static on `node` with tf2_ros if importable, else our own."""
        self._node = node
        if tf2_ros is not None:
            self._buffer = tf2_ros.Buffer(node=node)
            self._listener = tf2_ros.TransformListener(self._buffer, node, spin_thread=False)
            self._failure: type[Exception] = tf2_ros.TransformException
            self.backend = 'tf2_ros'
        else:
            self._buffer = tf_buffer.TransformBuffer()
            self._listener = tf_buffer.TransformListener(self._buffer, node)
            self._failure = tf_buffer.TransformException
            self.backend = 'igwo_planner.ros.tf_buffer (tf2_ros is not installed)'

    def knows(self, frame: str) -> bool:
        """Return whether any transform received names `frame`."""
        exists = getattr(self._buffer, '_frameExists', None) or self._buffer.frame_exists
        return bool(exists(frame))

    def robot_pose(self, global_frame: str, robot_frame: str, tolerance: float,
                   wait: bool = True) -> PoseStamped:
        """
        Return the pose of `robot_frame` in `global_frame` now; TransformError if none.

        Waits up to `tolerance` for the transform, or for a fresh one when the newest is
        stale (a broadcaster's message delayed on a loaded machine), unless `wait` is False
        (a poll).
        """
        deadline = time.monotonic() + (tolerance if wait else 0.0)
        while True:
            left = max(0.0, deadline - time.monotonic())
            msg = self._lookup(global_frame, robot_frame, Time(), left)
            stamp = Time.from_msg(msg.header.stamp)
            if not stamp.nanoseconds:  # static links only, which hold at every time
                break
            age = (self._node.get_clock().now() - stamp).nanoseconds / 1e9
            if age <= tolerance:
                break
            if time.monotonic() >= deadline:
                raise TransformError(
                    f"the transform from '{robot_frame}' to '{global_frame}' is {age:.2f} s "
                    f'old, more than transform_tolerance ({tolerance:g} s): its broadcaster '
                    'stopped or lags')
            time.sleep(STALE_POLL_S)
        pose = PoseStamped()
        pose.header.frame_id, pose.header.stamp = global_frame, msg.header.stamp
        t = msg.transform.translation
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = t.x, t.y, t.z
        pose.pose.orientation = msg.transform.rotation
        return pose

    def to_frame(self, pose: PoseStamped, frame: str, tolerance: float) -> PoseStamped:
        """Return `pose` transformed into `frame` at its stamp; TransformError if it cannot."""
        msg = self._lookup(frame, pose.header.frame_id, Time.from_msg(pose.header.stamp),
                           tolerance)
        out = PoseStamped()
        out.header.frame_id, out.header.stamp = frame, pose.header.stamp
        apply_rigid(rigid_of(msg), pose, out)
        return out

    def _lookup(self, target: str, source: str, time: Time, tolerance: float) -> Any:
        try:
            return self._buffer.lookup_transform(target, source, time,
                                                 Duration(nanoseconds=int(tolerance * 1e9)))
        except self._failure as exc:
            raise TransformError(f"no transform from '{source}' to '{target}': "
                                 f'{str(exc).strip() or type(exc).__name__}') from exc


def apply_rigid(rigid: Rigid, pose: PoseStamped, out: PoseStamped) -> None:
    """Set `out`'s pose to `pose`'s moved by `rigid` (position and orientation)."""
    p, q = pose.pose.position, pose.pose.orientation
    (out.pose.position.x, out.pose.position.y, out.pose.position.z) = rigid.apply((p.x, p.y, p.z))
    o = out.pose.orientation
    o.x, o.y, o.z, o.w = quaternion_product(rigid.rotation, (q.x, q.y, q.z, q.w))
