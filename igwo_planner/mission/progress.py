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
How far the vehicle is along the mission the bridge uploaded, and what is left of it.

The autopilot reports ``MISSION_CURRENT`` (the item it flies to) and
``MISSION_ITEM_REACHED``; with the mission's waypoints in the map frame that gives the
remaining route: the vehicle's position, then the current waypoint, then every later one
up to the last. That route, not the whole mission, is what a map change can block: the
part already flown does not matter. No rclpy, no pymavlink: the node feeds the numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
import threading

from igwo_planner.mission.items import (
    GeoOrigin, items_to_path, MissionItem, waypoint_items)
import numpy as np


@dataclass
class MissionProgress:
    """
    One uploaded mission's waypoints (seqs and map-frame points) and the vehicle's progress.

    ``current`` is the seq the vehicle flies to (None until it says), ``reached`` the
    highest seq it reported reached. Until ``live`` (the vehicle holds the mission: its
    upload was verified) reports are ignored: they are about the mission before it.
    Thread-safe for one writer (the link's reader).
    """

    seqs: np.ndarray
    points: np.ndarray
    route: np.ndarray | None = None        # the planned path (exact), if the mission has one
    route_index: np.ndarray | None = None  # each waypoint's index in ``route``
    current: int | None = None
    reached: int | None = None
    items_reached: int = 0
    live: bool = True
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @classmethod
    def of_items(cls, items: Sequence[MissionItem], origin: GeoOrigin, autopilot: str,
                 live: bool = True, path: np.ndarray | None = None) -> MissionProgress:
        """
        Return the progress of a fresh mission of ``items`` (uploaded with ``origin``).

        ``path`` is the planned path the items were made of: the remaining route is then
        checked on it, exactly as the planner made it, not on the waypoints as the
        mission's degrees x 1e7 round them (a path that passes an inflated band at
        distance 0 would be 'blocked' by a millimetre of rounding).
        """
        seqs = np.array([item.seq for item in waypoint_items(items, autopilot)], dtype=int)
        points = items_to_path(items, origin, autopilot)
        if path is None:
            return cls(seqs, points, live=live)
        route = np.asarray(path, dtype=float).reshape(-1, 2)
        index, start = [], 0
        for point in points:  # each waypoint is a point of the path, in order
            start += int(np.argmin(np.hypot(*(route[start:] - point).T)))
            index.append(start)
        return cls(seqs, points, route, np.array(index), live=live)

    @property
    def last_seq(self) -> int:
        """Return the seq of the mission's last waypoint."""
        return int(self.seqs[-1])

    @property
    def goal(self) -> np.ndarray:
        """Return the map-frame (x, y) of the mission's last waypoint (the path's end)."""
        return self.points[-1] if self.route is None else self.route[-1]

    def on_current(self, seq: int) -> bool:
        """Take a MISSION_CURRENT; return whether it changed the current item."""
        if not self.live:
            return False
        with self._lock:
            changed = seq != self.current
            self.current = int(seq)
        return changed

    def on_reached(self, seq: int) -> bool:
        """Take a MISSION_ITEM_REACHED; return whether it is new."""
        if not self.live:
            return False
        with self._lock:
            if self.reached is not None and seq <= self.reached:
                return False
            self.reached = int(seq)
            self.items_reached += 1
        return True

    def on_complete(self) -> bool:
        """Take a MISSION_CURRENT saying the mission is complete (its ITEM_REACHED was lost)."""
        return self.on_reached(self.last_seq)

    @property
    def finished(self) -> bool:
        """Whether the vehicle reached the mission's last waypoint."""
        return self.reached is not None and self.reached >= self.last_seq

    def next_index(self) -> int:
        """Return the index (into ``points``) of the waypoint the vehicle flies to."""
        with self._lock:
            current, reached = self.current, self.reached
        start = 0
        if current is not None:
            start = int(np.searchsorted(self.seqs, current))
        if reached is not None:
            start = max(start, int(np.searchsorted(self.seqs, reached, side='right')))
        return min(start, len(self.seqs) - 1)

    def remaining_route(self, vehicle_xy: np.ndarray) -> np.ndarray:
        """Return (k, 2): the vehicle, the current waypoint and what follows to the end."""
        rest = self.points[self.next_index():] if self.route is None else (
            self.route[self.route_index[self.next_index()]:])
        return np.vstack([np.asarray(vehicle_xy, dtype=float).reshape(1, 2), rest])

    def distance_left(self, vehicle_xy: np.ndarray) -> float:
        """Return the length of the remaining route, m."""
        route = self.remaining_route(vehicle_xy)
        return float(np.sum(np.hypot(*np.diff(route, axis=0).T)))
