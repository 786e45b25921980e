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
The last check before a path goes to the vehicle: defence in depth (no rclpy).

The PyPI build of Fast DDS has no DDS security, so any process on the ROS domain can
publish on ``plan``. Whatever the source (auto upload, the upload service, a replan), a
path is uploaded only if it passes the planner's own test on the newest map the bridge has
(:func:`igwo_planner.collision.invalid_pose_indices`, what ``is_path_valid`` answers
with, on the Grid built with the planner's grid options) and, when the vehicle's position
is known, starts within ``max_start_distance`` of it: a path from somewhere else would
send the vehicle straight across whatever lies between.
"""

from __future__ import annotations

import math

from igwo_planner import collision
from igwo_planner.grid import Grid
import numpy as np


def refusal(grid: Grid | None, path: np.ndarray, vehicle_xy: np.ndarray | None,
            max_start_distance: float) -> str:
    """Return why ``path`` (k, 2) must not be uploaded, or '' when it may."""
    path = np.asarray(path, dtype=float).reshape(-1, 2)
    if grid is not None:
        bad = collision.invalid_pose_indices(grid, path)
        if bad.size:
            first = int(bad[0])
            x, y = path[first]
            if not bool(np.all(grid.contains(path))):
                outside = int(np.flatnonzero(~grid.contains(path))[0])
                ox, oy = path[outside]
                return f'pose {outside} ({ox:.2f}, {oy:.2f}) is off the map'
            where = (f'pose {first} ({x:.2f}, {y:.2f})' if first == len(path) - 1 else
                     f'the segment from pose {first} ({x:.2f}, {y:.2f})')
            return f'{where} crosses a blocked cell of the newest map'
    if vehicle_xy is not None:
        distance = math.hypot(*(path[0] - np.asarray(vehicle_xy, dtype=float)))
        if distance > max_start_distance:
            return (f'it starts {distance:.1f} m from the vehicle (more than '
                    f'max_start_distance {max_start_distance:g} m)')
    return ''
