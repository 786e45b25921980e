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
Conversions between ROS 2 messages and the planning core's plain types.

Kept free of any node so that every rule the planner node applies to its input (what counts
as a malformed grid, a bad pose, which way a waypoint faces) is unit-tested without a ROS
graph. Functions that read a message raise :class:`MessageError` with a one-line reason;
the node logs that reason and publishes it in diagnostics instead of crashing.
"""

from __future__ import annotations

from array import array
import math
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose, PoseStamped, Quaternion
from nav_msgs.msg import OccupancyGrid, Path
import numpy as np

# A grid larger than this many cells is refused before numpy touches its data: a message can
# declare any width and height, and 2**32 cells would be a 4 GB allocation downstream.
MAX_CELLS = 100_000_000


class MessageError(ValueError):
    """A message that cannot be used: malformed or non-finite."""


def yaw_from_quaternion(q: Quaternion) -> float:
    """
    Return the heading (rotation about z) of a quaternion, in radians.

    The quaternion need not be normalised (atan2 of the unnormalised terms gives the same
    angle); a zero quaternion gives 0.
    """
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def quaternion_from_yaw(yaw: float) -> Quaternion:
    """Return the unit quaternion of a pure rotation by `yaw` radians about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def _finite(values: tuple[float, ...]) -> bool:
    return all(math.isfinite(v) for v in values)


def pose_to_xy(pose: Pose, what: str = 'pose') -> np.ndarray:
    """
    Return the planar position of a pose as a (2,) float array.

    Raises MessageError for a non-finite position or orientation: a NaN quaternion is as
    much a sign of a broken sender as a NaN position, and the last waypoint inherits the
    goal's orientation. z is ignored (the planner is 2-D).
    """
    p, q = pose.position, pose.orientation
    if not _finite((p.x, p.y, p.z)):
        raise MessageError(f'{what} position is not finite: ({p.x}, {p.y}, {p.z})')
    if not _finite((q.x, q.y, q.z, q.w)):
        raise MessageError(f'{what} orientation is not finite: ({q.x}, {q.y}, {q.z}, {q.w})')
    return np.array([p.x, p.y], dtype=float)


def is_unset(msg: PoseStamped) -> bool:
    """
    Return whether a request's start is left unset: no frame and every field its default.

    That is what a make_plan request carries when the caller fills in only the goal (as
    `ros2 service call` does with the field left out): such a request is planned from the
    start the node tracks, as a Nav2 action goal with ``use_start: false`` is.
    """
    return msg.header.frame_id == '' and msg.pose == Pose()


def tolerance(value: float) -> float:
    """Return a make_plan goal tolerance in metres after checking it is finite and >= 0."""
    value = float(value)
    if not math.isfinite(value) or value < 0.0:
        raise MessageError(f'tolerance must be finite and >= 0, got {value}')
    return value


def float32_to_decimal(value: float) -> float:
    """
    Return the shortest decimal that rounds to the same float32 as `value`, as a float.

    OccupancyGrid's resolution is a float32: a map made at 0.1 m arrives as
    0.10000000149011612. Taken literally, a 0.2 m inflation radius is then 1.99999997
    cells and a whole ring of inflation cells disappears; the decimal the map's author
    wrote (0.1) is what the float32 stands for, so that is what the grid gets.
    """
    value = float(value)
    return float(str(np.float32(value))) if math.isfinite(value) else value


def occupancy_grid_args(msg: OccupancyGrid) -> dict[str, Any]:
    """
    Return the keyword arguments of ``Grid.from_occupancy_grid`` for a message.

    Checks everything that can be checked without building the grid, cheaply and before
    any large allocation: positive dimensions, a cell count under MAX_CELLS, data length
    equal to width x height, a finite positive resolution, a finite origin and a finite,
    non-zero origin quaternion. The grid itself applies its own checks (for instance on a
    rotated origin) and raises InvalidMapError.
    """
    info = msg.info
    width, height = int(info.width), int(info.height)
    resolution = float32_to_decimal(info.resolution)
    if width <= 0 or height <= 0:
        raise MessageError(f'map has no cells: width {width}, height {height}')
    if width * height > MAX_CELLS:
        raise MessageError(f'map declares {width} x {height} cells, more than the '
                           f'{MAX_CELLS} accepted')
    if len(msg.data) != width * height:
        raise MessageError(f'map data has {len(msg.data)} cells but width x height is '
                           f'{width} x {height} = {width * height}')
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise MessageError(f'map resolution must be finite and > 0, got {resolution}')
    p, q = info.origin.position, info.origin.orientation
    if not _finite((p.x, p.y, p.z)):
        raise MessageError(f'map origin is not finite: ({p.x}, {p.y}, {p.z})')
    if not _finite((q.x, q.y, q.z, q.w)) or (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 0.0):
        raise MessageError(
            f'map origin orientation is not a rotation: ({q.x}, {q.y}, {q.z}, {q.w})')
    data = np.frombuffer(msg.data, dtype=np.int8) if isinstance(msg.data, array) else (
        np.asarray(msg.data, dtype=np.int8))
    return {
        'data': data,
        'width': width,
        'height': height,
        'resolution': resolution,
        'origin_x': float(p.x),
        'origin_y': float(p.y),
        'origin_yaw': yaw_from_quaternion(q),
    }


def occupancy_grid_msg(data: np.ndarray, width: int, height: int, resolution: float,
                       origin_x: float = 0.0, origin_y: float = 0.0,
                       origin_yaw: float = 0.0, frame_id: str = 'map',
                       stamp: Time | None = None) -> OccupancyGrid:
    """
    Build the OccupancyGrid that map_server would publish for row-major int8 `data`.

    Used by the demo, the tests and the benchmark; the data is copied in one buffer
    operation, not cell by cell.
    """
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
        msg.info.map_load_time = stamp
    msg.info.width, msg.info.height = int(width), int(height)
    msg.info.resolution = float(resolution)
    msg.info.origin.position.x, msg.info.origin.position.y = float(origin_x), float(origin_y)
    msg.info.origin.orientation = quaternion_from_yaw(origin_yaw)
    msg.data = array('b', np.ascontiguousarray(data, dtype=np.int8).tobytes())
    return msg


def path_headings(path: np.ndarray) -> np.ndarray:
    """
    Return, for each of the k points of `path`, the yaw facing the next point.

    The last entry repeats the last segment's heading (path_msg overrides it with the
    goal's orientation). A zero-length segment (a repeated waypoint) takes the heading of
    the next segment that has a length, i.e. the direction the vehicle leaves that spot in;
    repeated points at the very end keep the heading they were reached with. So no pose ever
    faces the arbitrary atan2(0, 0) direction. Vectorised over the waypoints.
    """
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    k = len(path)
    if k < 2:
        return np.zeros(k)
    delta = np.diff(path, axis=0)
    valid = np.hypot(delta[:, 0], delta[:, 1]) > 0.0
    if not valid.any():
        return np.zeros(k)
    yaw = np.arctan2(delta[:, 1], delta[:, 0])
    segments = np.arange(len(yaw))
    later = np.minimum.accumulate(np.where(valid, segments, len(yaw))[::-1])[::-1]
    earlier = np.maximum.accumulate(np.where(valid, segments, -1))
    yaw = yaw[np.where(later < len(yaw), later, earlier)]
    return np.append(yaw, yaw[-1])


def path_msg(path: np.ndarray, frame_id: str, stamp: Time,
             goal_orientation: Quaternion | None = None) -> Path:
    """
    Build a nav_msgs/Path from a (k, 2) array of world points.

    Every pose is stamped and framed like the path; z = 0. Each pose faces the next
    waypoint and the last one keeps `goal_orientation` (normalised), as Nav2 planners do;
    without a usable goal orientation the last pose keeps the last segment's heading.
    """
    msg = Path()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    points = np.asarray(path, dtype=float).reshape(-1, 2)
    yaws = path_headings(points)
    poses = []
    for (x, y), yaw in zip(points.tolist(), yaws.tolist(), strict=True):
        pose = PoseStamped()
        pose.header.frame_id = frame_id
        pose.header.stamp = stamp
        pose.pose.position.x, pose.pose.position.y = x, y
        pose.pose.orientation = quaternion_from_yaw(yaw)
        poses.append(pose)
    if poses and goal_orientation is not None:
        q = goal_orientation
        norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
        if math.isfinite(norm) and norm > 0.0:
            poses[-1].pose.orientation = Quaternion(x=q.x / norm, y=q.y / norm,
                                                    z=q.z / norm, w=q.w / norm)
    msg.poses = poses
    return msg


def path_to_array(msg: Path) -> np.ndarray:
    """Return the (k, 2) planar points of a nav_msgs/Path (the inverse of path_msg)."""
    return np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses],
                    dtype=float).reshape(-1, 2)


def plan_points(msg: Path, map_frame: str) -> np.ndarray:
    """
    Return the (k, 2) points of a plan to upload as a mission; MessageError if unusable.

    Stricter than the planner's inputs: the frame must be ``map_frame`` by name, an empty
    one included, since a mission must not silently depend on a transform. A path with no
    poses, or a NaN or infinite coordinate, is refused too.
    """
    frame = msg.header.frame_id
    if frame != map_frame:
        raise MessageError(
            f"frame_id '{frame}' is not the map frame '{map_frame}' (no TF lookup)")
    if not msg.poses:
        raise MessageError('the path has no poses')
    points = path_to_array(msg)
    if not np.all(np.isfinite(points)):
        raise MessageError('the path has NaN or infinite coordinates')
    return points
