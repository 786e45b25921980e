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
Seeded random missions for the mission tests and benches: a random walk from one origin.

Each seed gives another mission, so a mission left from an earlier upload cannot pass for
the current one; the same seed gives the same mission, so a failure reproduces.
"""

from __future__ import annotations

from typing import Any

from igwo_planner.mission import items as mission_items
from igwo_planner.mission.items import GeoOrigin, MissionConfig, MissionItem
import numpy as np

#: PX4 SITL's default home: the map-frame origin of the demo, the tests and the benches.
ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)


def random_path(waypoints: int, seed: int, step: float = 20.0) -> np.ndarray:
    """Return (waypoints, 2) map metres: a walk of steps uniform in [-step, step] each axis."""
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.uniform(-step, step, (waypoints, 2)), axis=0)


def random_mission(waypoints: int, seed: int, step: float = 20.0,
                   **options: Any) -> list[MissionItem]:
    """
    Return the mission of :func:`random_path` from :data:`ORIGIN`, every waypoint kept.

    ``options`` are :class:`MissionConfig` fields (``autopilot``, ``takeoff``, ``end``,
    ``altitude``...); simplification is off, so the mission has one item per waypoint
    (plus takeoff and the end item when asked for).
    """
    config = MissionConfig(ORIGIN, simplify=False, **options)
    return mission_items.path_to_items(random_path(waypoints, seed, step), config)
