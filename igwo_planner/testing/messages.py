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
Test inputs as ROS messages: a small occupancy grid, a map file's grid, a pose.

The node tests and benches build their inputs here, so a map or a pose means the same in
every one of them.
"""

from __future__ import annotations

from pathlib import Path

from geometry_msgs.msg import PoseStamped
from igwo_planner import mapfile
from igwo_planner.ros import convert
from nav_msgs.msg import OccupancyGrid
import numpy as np


def make_map(blocks: list[tuple[float, float, float, float]] | None = None,
             frame_id: str = 'map') -> OccupancyGrid:
    """
    Return a 20 m x 20 m map at 0.2 m, by default with a 6 m block across the diagonal.

    ``blocks`` are (x0, x1, y0, y1) rectangles in metres, occupied (100); the rest is free.
    """
    n, res = 100, 0.2
    centres = (np.arange(n) + 0.5) * res
    x, y = np.meshgrid(centres, centres)
    occupied = np.zeros((n, n), dtype=bool)
    for x0, x1, y0, y1 in blocks if blocks is not None else [(7.0, 13.0, 7.0, 13.0)]:
        occupied |= (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
    data = np.where(occupied, 100, 0).astype(np.int8).reshape(-1)
    return convert.occupancy_grid_msg(data, n, n, res, frame_id=frame_id)


def load_map_msg(yaml_path: str | Path) -> OccupancyGrid:
    """Return the OccupancyGrid nav2_map_server publishes for ``yaml_path`` (MapFileError)."""
    m = mapfile.load_map(yaml_path)
    return convert.occupancy_grid_msg(m.data, m.width, m.height, m.resolution,
                                      m.origin_x, m.origin_y, m.origin_yaw, m.frame_id)


def pose(x: float, y: float, frame_id: str = 'map', yaw: float = 0.0) -> PoseStamped:
    """Return a PoseStamped at (x, y), z = 0, facing ``yaw``."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    msg.pose.orientation = convert.quaternion_from_yaw(yaw)
    return msg
