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
A :class:`~igwo_planner.fence.Fence` as MAVLink fence items, and back.

One item per polygon vertex, ``mission_type = MAV_MISSION_TYPE_FENCE``:
``MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION`` (5001) or ``_EXCLUSION`` (5002),
``param1`` = the polygon's vertex count (repeated on each of its items, as PX4 and
ArduPilot read it), ``MAV_FRAME_GLOBAL_INT`` with latitude/longitude x 1e7 from the same
pymap3d tangent-plane conversion as the mission
(:func:`~igwo_planner.mission.items.map_to_geodetic`), ``z`` = 0 (the fence is 2-D;
altitude is not fenced). The rounding to 1e-7 degrees moves a vertex by at most 0.79 cm,
inside the fence's 1 cm guard; an edge straight in the map frame and the same edge straight
in latitude/longitude differ by under 2 mm for edges up to 200 m.

:func:`polygons` reads items back into polygons (a QGroundControl ``.plan`` ``geoFence``
section holds them that way) and refuses a sequence that is not whole polygons.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from igwo_planner.mission.items import (
    GeoOrigin, map_to_geodetic, MAV_FRAME_GLOBAL_INT, MAV_MISSION_TYPE_FENCE,
    MissionConfigError, MissionItem, to_deg_e7)
import numpy as np

if TYPE_CHECKING:  # the fence's geometry (shapely) is not needed to read or write items
    from igwo_planner.fence import Fence

MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION = 5001
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION = 5002
POLYGON_COMMANDS = (MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)


@dataclass(frozen=True)
class FencePolygon:
    """One fence polygon: inclusion or exclusion, vertices as (lat, lon) x 1e7 integers."""

    inclusion: bool
    vertices: tuple[tuple[int, int], ...]


def fence_to_polygons(fence: Fence, origin: GeoOrigin) -> list[FencePolygon]:
    """Place a map-frame fence on Earth: the inclusion polygon first, then the exclusions."""
    out = []
    for inclusion, polygon in [(True, fence.inclusion)] + [(False, p) for p in fence.exclusions]:
        lat, lon = map_to_geodetic(np.asarray(polygon, dtype=float), origin)
        out.append(FencePolygon(inclusion, tuple(zip(to_deg_e7(lat).tolist(),
                                                     to_deg_e7(lon).tolist(), strict=True))))
    return out


def polygon_items(polygons: Sequence[FencePolygon]) -> list[MissionItem]:
    """Return the fence items of ``polygons``, numbered from 0."""
    items = []
    for polygon in polygons:
        command = POLYGON_COMMANDS[0] if polygon.inclusion else POLYGON_COMMANDS[1]
        for lat, lon in polygon.vertices:
            items.append(MissionItem(seq=len(items), command=command,
                                     frame=MAV_FRAME_GLOBAL_INT,
                                     param1=len(polygon.vertices), x=lat, y=lon, z=0.0,
                                     mission_type=MAV_MISSION_TYPE_FENCE))
    return items


def fence_items(fence: Fence, origin: GeoOrigin) -> list[MissionItem]:
    """Return the fence items of a map-frame fence placed at ``origin``."""
    return polygon_items(fence_to_polygons(fence, origin))


def polygons(items: Sequence[MissionItem]) -> list[FencePolygon]:
    """
    Group fence items into polygons; raise MissionConfigError if they are not whole polygons.

    Each polygon is ``param1`` consecutive items of one polygon command, with at least 3
    vertices (the MAVLink definition of both commands).
    """
    out: list[FencePolygon] = []
    index = 0
    while index < len(items):
        first = items[index]
        if first.command not in POLYGON_COMMANDS:
            raise MissionConfigError(f'fence item {index} has command {first.command}: only '
                                     f'polygon vertices ({POLYGON_COMMANDS}) are supported')
        count = int(first.param1)
        if count < 3 or first.param1 != count:
            raise MissionConfigError(f'fence item {index}: a polygon needs an integer '
                                     f'vertex count >= 3 in param1, got {first.param1}')
        group = items[index:index + count]
        if len(group) < count or any(i.command != first.command or i.param1 != first.param1
                                     for i in group):
            raise MissionConfigError(f'fence items {index}..{index + count - 1} are not one '
                                     f'polygon of {count} vertices')
        out.append(FencePolygon(first.command == POLYGON_COMMANDS[0],
                                tuple((i.x, i.y) for i in group)))
        index += count
    return out
