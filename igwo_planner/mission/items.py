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
Map-frame paths to MAVLink mission items and back, and valid items (no pymavlink, no rclpy).

The map frame is ROS REP-103 ENU: x east, y north, metres, a local tangent plane whose
geodetic origin is configured (``origin_lat``, ``origin_lon``, ``origin_alt``). Geodesy is
pymap3d's (``enu2geodetic`` / ``geodetic2enu`` on WGS84), never hand-written trigonometry.

A map point (x, y) is the point (e=x, n=y, u=0) of the tangent plane. Going back from a
latitude/longitude therefore has to find the height that puts the point on the plane again:
``geodetic2enu`` at the origin's height would be off by about 1.2 cm horizontally at 10 km
(the plane is 7.8 m above the ellipsoid there and the local vertical is tilted by d / R).
:func:`geodetic_to_map` solves for u = 0, so that a round trip is exact up to the int32
degrees x 1e7 quantization of MISSION_ITEM_INT (at most 0.8 cm).

Items are MISSION_ITEM_INT in ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``; floats are rounded to
float32 when an item is made, exactly as the wire carries them, so that an item read back
from a vehicle compares equal to the one that was sent.
"""

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields, replace
import math
from typing import Any

import numpy as np
import pymap3d

# MAVLink constants (common.xml), spelled out so that this module needs no pymavlink.
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_FRAME_GLOBAL_INT = 5
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6
MAV_FRAME_GLOBAL_TERRAIN_ALT = 10
MAV_FRAME_GLOBAL_TERRAIN_ALT_INT = 11
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_MISSION_TYPE_MISSION = 0
MAV_MISSION_TYPE_FENCE = 1
MAV_MISSION_TYPE_RALLY = 2
#: The mission types the protocol transfers, by the name its messages use for them.
MISSION_TYPE_NAMES = {MAV_MISSION_TYPE_MISSION: 'mission', MAV_MISSION_TYPE_FENCE: 'fence',
                      MAV_MISSION_TYPE_RALLY: 'rally'}
_INT32 = (-2 ** 31, 2 ** 31 - 1)  # MISSION_ITEM_INT's x and y

#: Frames whose x/y are latitude/longitude in degrees x 1e7 (int32) in MISSION_ITEM_INT.
GLOBAL_INT_FRAMES = frozenset(
    {MAV_FRAME_GLOBAL_INT, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV_FRAME_GLOBAL_TERRAIN_ALT_INT})
#: The float-degree frame that file formats (WPL, .plan) write for each int frame, and back.
INT_TO_FLOAT_FRAME = {
    MAV_FRAME_GLOBAL_INT: MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: MAV_FRAME_GLOBAL_TERRAIN_ALT,
}
FLOAT_TO_INT_FRAME = {value: key for key, value in INT_TO_FLOAT_FRAME.items()}

AUTOPILOTS = ('px4', 'ardupilot', 'generic')
END_ACTIONS = ('none', 'rtl', 'land')
DEG_E7 = 1e7


class MissionConfigError(ValueError):
    """A conversion option or an input path is invalid (the message says which)."""


def f32(value: float) -> float:
    """Round a number to the nearest float32, the precision MAVLink carries (NaN stays NaN)."""
    return float(np.float32(value))


def _same_float(a: float, b: float, tolerance: float = 0.0) -> bool:
    """Compare two floats, NaN equal to NaN (a NaN yaw means 'keep heading', not 'unknown')."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tolerance


@dataclass(frozen=True)
class MissionItem:
    """
    One MISSION_ITEM_INT, as sent and as read back.

    ``x``/``y`` are int32 (degrees x 1e7 in the global int frames); ``param1..4`` and ``z``
    are rounded to float32 on construction. ``current`` is carried but not compared by
    :func:`compare_missions`, since vehicles rewrite it.
    """

    seq: int
    command: int
    frame: int = MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    current: int = 0
    autocontinue: int = 1
    mission_type: int = MAV_MISSION_TYPE_MISSION

    def __post_init__(self) -> None:
        """Normalise the field types to what the wire carries."""
        for name in ('param1', 'param2', 'param3', 'param4', 'z'):
            object.__setattr__(self, name, f32(getattr(self, name)))
        for name in ('seq', 'command', 'frame', 'x', 'y', 'current', 'autocontinue',
                     'mission_type'):
            object.__setattr__(self, name, int(getattr(self, name)))

    @property
    def is_global(self) -> bool:
        """Whether x/y are latitude/longitude x 1e7."""
        return self.frame in GLOBAL_INT_FRAMES

    @property
    def lat(self) -> float:
        """Latitude in degrees (global frames only)."""
        return self.x / DEG_E7

    @property
    def lon(self) -> float:
        """Longitude in degrees (global frames only)."""
        return self.y / DEG_E7

    def to_dict(self) -> dict:
        """Return the fields as a JSON-friendly dict (NaN becomes None)."""
        out = {}
        for item_field in fields(self):
            value = getattr(self, item_field.name)
            if isinstance(value, float) and math.isnan(value):
                value = None
            out[item_field.name] = value
        return out

    @classmethod
    def from_dict(cls, data: dict) -> 'MissionItem':
        """Build an item from :meth:`to_dict` output (or any mapping with those keys)."""
        values = {}
        for item_field in fields(cls):
            if item_field.name in data:
                value = data[item_field.name]
                values[item_field.name] = math.nan if value is None else value
        return cls(**values)

    def with_seq(self, seq: int) -> 'MissionItem':
        """Return a copy with another sequence number."""
        return replace(self, seq=seq)


@dataclass(frozen=True)
class GeoOrigin:
    """
    Geodetic position of the map frame's origin: WGS84 degrees and metres.

    ``alt`` is the height of the tangent plane (pymap3d's h0). It does not change the
    relative-altitude waypoints; it only enters the geodesy and the ArduPilot home placeholder.
    """

    lat: float
    lon: float
    alt: float = 0.0

    def __post_init__(self) -> None:
        """Refuse positions that are not on the globe."""
        values = (self.lat, self.lon, self.alt)
        if not all(math.isfinite(float(value)) for value in values):
            raise MissionConfigError(f'origin must be finite numbers, got {values}')
        if not -90.0 <= self.lat <= 90.0:
            raise MissionConfigError(f'origin latitude {self.lat} outside [-90, 90]')
        if not -180.0 <= self.lon <= 180.0:
            raise MissionConfigError(f'origin longitude {self.lon} outside [-180, 180]')


@dataclass
class MissionConfig:
    """
    How a map-frame path becomes a mission (defaults match config/mission_bridge.yaml).

    - ``altitude``: waypoint altitude in metres relative to home (the frame is
      ``MAV_FRAME_GLOBAL_RELATIVE_ALT_INT``).
    - ``acceptance_radius`` (m, NAV_WAYPOINT param2) and ``hold_time`` (s, param1);
      ``yaw`` (deg, param4), NaN = keep the autopilot's heading behaviour.
    - ``takeoff``: a NAV_TAKEOFF to ``takeoff_altitude`` (default ``altitude``) at the first
      point before the waypoints; ``end``: 'none', 'rtl' (NAV_RETURN_TO_LAUNCH) or 'land'
      (NAV_LAND at the last point).
    - ``autopilot``: 'ardupilot' puts a home placeholder at seq 0 (ArduPilot overwrites seq 0
      with its home position) and quantizes parameters as ArduPilot stores them (integer
      seconds and metres, yaw not stored); 'px4' and 'generic' start the mission at seq 0.
    - ``simplify``: drop interior points that lie within ``simplify_tolerance`` metres of the
      straight segment between the points kept around them (collinear points).
    """

    origin: GeoOrigin
    altitude: float = 10.0
    acceptance_radius: float = 1.0
    hold_time: float = 0.0
    yaw: float = math.nan
    takeoff: bool = False
    takeoff_altitude: float | None = None
    end: str = 'none'
    autopilot: str = 'px4'
    simplify: bool = True
    simplify_tolerance: float = 0.01

    def validate(self) -> None:
        """Raise :class:`MissionConfigError` naming the first bad option."""
        if self.autopilot not in AUTOPILOTS:
            raise MissionConfigError(
                f'autopilot must be one of {", ".join(AUTOPILOTS)}, got {self.autopilot!r}')
        if self.end not in END_ACTIONS:
            raise MissionConfigError(
                f'end action must be one of {", ".join(END_ACTIONS)}, got {self.end!r}')
        for name in ('altitude', 'acceptance_radius', 'hold_time', 'simplify_tolerance'):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise MissionConfigError(f'{name} must be finite, got {value}')
        for name in ('acceptance_radius', 'hold_time', 'simplify_tolerance'):
            if getattr(self, name) < 0:
                raise MissionConfigError(f'{name} must be >= 0, got {getattr(self, name)}')
        if self.takeoff_altitude is not None and not math.isfinite(self.takeoff_altitude):
            raise MissionConfigError(
                f'takeoff_altitude must be finite, got {self.takeoff_altitude}')


def map_to_geodetic(xy: np.ndarray, origin: GeoOrigin) -> tuple[np.ndarray, np.ndarray]:
    """Convert map points (k, 2) [x east, y north] to latitude and longitude in degrees."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    lat, lon, _ = pymap3d.enu2geodetic(xy[:, 0], xy[:, 1], np.zeros(len(xy)),
                                       origin.lat, origin.lon, origin.alt)
    return np.atleast_1d(np.asarray(lat, dtype=float)), np.atleast_1d(np.asarray(lon, float))


def geodetic_to_map(lat: np.ndarray, lon: np.ndarray, origin: GeoOrigin) -> np.ndarray:
    """
    Convert latitude/longitude (degrees) to map points (k, 2) on the tangent plane u = 0.

    Fixed-point iteration on the height: each step moves h by -u along the local vertical,
    which is within 2e-3 rad of the plane normal inside 10 km, so the residual shrinks by
    that factor per step; three steps reach float64 precision.
    """
    lat = np.atleast_1d(np.asarray(lat, dtype=float))
    lon = np.atleast_1d(np.asarray(lon, dtype=float))
    h = np.full(lat.shape, float(origin.alt))
    for _ in range(4):
        e, n, u = pymap3d.geodetic2enu(lat, lon, h, origin.lat, origin.lon, origin.alt)
        h = h - np.asarray(u, dtype=float)
    e, n, _ = pymap3d.geodetic2enu(lat, lon, h, origin.lat, origin.lon, origin.alt)
    return np.column_stack([np.asarray(e, dtype=float), np.asarray(n, dtype=float)])


def to_deg_e7(degrees: np.ndarray) -> np.ndarray:
    """Encode degrees as int32 degrees x 1e7, rounded to nearest (MISSION_ITEM_INT x/y)."""
    return np.rint(np.asarray(degrees, dtype=float) * DEG_E7).astype(np.int64)


def simplify_path(xy: np.ndarray, tolerance: float) -> np.ndarray:
    """
    Drop interior points within ``tolerance`` m of the segment joining their kept neighbours.

    Ramer-Douglas-Peucker with the distance to the *segment* (not the infinite line), so a
    path that doubles back on itself keeps its turning point, and a slowly curving run of
    points is not flattened by accumulated small deviations (the kept path stays within
    ``tolerance`` of every dropped point). Consecutive duplicate points are dropped first.
    The loop runs once per kept point; each step is vectorized over the points it splits.
    """
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if len(xy) > 1:
        step = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        xy = xy[np.concatenate([[True], step > 1e-9])]
    if len(xy) <= 2:
        return xy.copy()
    keep = np.zeros(len(xy), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(xy) - 1)]
    while stack:
        first, last = stack.pop()
        if last - first < 2:
            continue
        a, b = xy[first], xy[last]
        points = xy[first + 1:last]
        ab = b - a
        denom = float(ab @ ab)
        if denom == 0.0:
            dist = np.linalg.norm(points - a, axis=1)
        else:
            t = np.clip((points - a) @ ab / denom, 0.0, 1.0)
            dist = np.linalg.norm(points - (a + t[:, None] * ab), axis=1)
        worst = int(np.argmax(dist))
        if dist[worst] > tolerance:
            split = first + 1 + worst
            keep[split] = True
            stack.append((first, split))
            stack.append((split, last))
    return xy[keep]


def _validate_path(path_xy: np.ndarray) -> np.ndarray:
    path = np.asarray(path_xy, dtype=float)
    if path.ndim != 2 or path.shape[1] < 2 or len(path) == 0:
        raise MissionConfigError(f'path must be a non-empty (k, 2) array, got shape {path.shape}')
    path = path[:, :2]
    if not np.all(np.isfinite(path)):
        raise MissionConfigError('path contains NaN or infinite coordinates')
    return path


def path_to_items(path_xy: Sequence[Sequence[float]] | np.ndarray,
                  config: MissionConfig) -> list[MissionItem]:
    """
    Turn a map-frame path (k, 2) into the mission items the bridge uploads, seq from 0.

    Order: [ArduPilot home placeholder], [NAV_TAKEOFF], NAV_WAYPOINT per (simplified) point,
    [NAV_RETURN_TO_LAUNCH | NAV_LAND]. Item 0 has ``current`` = 1.
    """
    config.validate()
    path = _validate_path(path_xy)
    if config.simplify:
        path = simplify_path(path, config.simplify_tolerance)
    lat, lon = map_to_geodetic(path, config.origin)
    xs, ys = to_deg_e7(lat), to_deg_e7(lon)
    ardupilot = config.autopilot == 'ardupilot'
    hold, radius, yaw = config.hold_time, config.acceptance_radius, config.yaw
    if ardupilot:
        # ArduPilot stores the delay as whole seconds and the radius as a byte, and ignores
        # (does not store) the waypoint yaw: send what it will give back.
        hold = float(min(round(hold), 65535))
        radius = float(min(round(radius), 255))
        yaw = 0.0
    takeoff_alt = config.altitude if config.takeoff_altitude is None else config.takeoff_altitude
    items: list[MissionItem] = []
    if ardupilot:
        home_x, home_y = to_deg_e7([config.origin.lat]), to_deg_e7([config.origin.lon])
        items.append(MissionItem(seq=0, command=MAV_CMD_NAV_WAYPOINT, frame=MAV_FRAME_GLOBAL_INT,
                                 x=int(home_x[0]), y=int(home_y[0]), z=config.origin.alt))
    if config.takeoff:
        items.append(MissionItem(seq=0, command=MAV_CMD_NAV_TAKEOFF,
                                 param4=0.0 if ardupilot else math.nan,
                                 x=int(xs[0]), y=int(ys[0]), z=takeoff_alt))
    for x, y in zip(xs.tolist(), ys.tolist(), strict=True):
        items.append(MissionItem(seq=0, command=MAV_CMD_NAV_WAYPOINT, param1=hold,
                                 param2=radius, param3=0.0, param4=yaw, x=x, y=y,
                                 z=config.altitude))
    if config.end == 'rtl':
        # QGC writes RTL in MAV_FRAME_MISSION (no position); Mission Planner, for ArduPilot,
        # in the relative-altitude frame, which is what ArduPilot reports back.
        items.append(MissionItem(seq=0, command=MAV_CMD_NAV_RETURN_TO_LAUNCH,
                                 frame=MAV_FRAME_GLOBAL_RELATIVE_ALT_INT if ardupilot
                                 else MAV_FRAME_MISSION))
    elif config.end == 'land':
        items.append(MissionItem(seq=0, command=MAV_CMD_NAV_LAND,
                                 param4=0.0 if ardupilot else math.nan,
                                 x=int(xs[-1]), y=int(ys[-1]), z=0.0))
    return renumber(items)


def renumber(items: Iterable[MissionItem]) -> list[MissionItem]:
    """Give items consecutive seq from 0, ``current`` = 1 on the first only."""
    return [replace(item, seq=seq, current=1 if seq == 0 else 0)
            for seq, item in enumerate(items)]


def waypoint_items(items: Sequence[MissionItem], autopilot: str = 'px4') -> list[MissionItem]:
    """Return the NAV_WAYPOINT items of a mission, without ArduPilot's seq 0 home."""
    start = 1 if autopilot == 'ardupilot' and items and items[0].seq == 0 else 0
    # ArduPilot reports the float-degree frame numbers with int32 degrees x 1e7.
    return [item for item in items[start:]
            if item.command == MAV_CMD_NAV_WAYPOINT
            and (item.is_global or item.frame in FLOAT_TO_INT_FRAME)]


def items_to_path(items: Sequence[MissionItem], origin: GeoOrigin,
                  autopilot: str = 'px4') -> np.ndarray:
    """Convert the waypoints of a mission back to map-frame points (k, 2)."""
    wps = waypoint_items(items, autopilot)
    if not wps:
        return np.zeros((0, 2))
    lat = np.array([item.x for item in wps], dtype=float) / DEG_E7
    lon = np.array([item.y for item in wps], dtype=float) / DEG_E7
    return geodetic_to_map(lat, lon, origin)


def _normal_frame(frame: int, autopilot: str) -> int:
    # ArduPilot reports the float-degree frame numbers in MISSION_ITEM_INT downloads.
    if autopilot == 'ardupilot':
        return FLOAT_TO_INT_FRAME.get(frame, frame)
    return frame


def compare_missions(sent: Sequence[MissionItem], received: Sequence[MissionItem],
                     autopilot: str = 'px4', limit: int = 5) -> list[str]:
    """
    Compare a mission item by item; return the differences (empty when identical).

    'px4' and 'generic' compare every field but ``current`` exactly (floats after float32
    rounding; NaN equals NaN). 'ardupilot' follows ArduPilot's storage: seq 0 is the
    vehicle's home and is skipped, altitude is kept in centimetres (1 cm tolerance), the
    integer-stored parameters get 0.5 and yaw (param4) is not stored, and frames 3/6, 0/5,
    10/11 are the same frame. At most ``limit`` differences are described in full.
    """
    diffs: list[str] = []
    if len(sent) != len(received):
        diffs.append(f'count {len(received)} read back, {len(sent)} sent')
        return diffs
    ardupilot = autopilot == 'ardupilot'
    ztol = 0.01 if ardupilot else 0.0
    ptol = 0.5 if ardupilot else 0.0
    for index, (a, b) in enumerate(zip(sent, received, strict=True)):
        if ardupilot and index == 0:
            continue
        bad = []
        for name in ('seq', 'command', 'x', 'y', 'autocontinue', 'mission_type'):
            if getattr(a, name) != getattr(b, name):
                bad.append(f'{name} {getattr(b, name)} != {getattr(a, name)}')
        if _normal_frame(a.frame, autopilot) != _normal_frame(b.frame, autopilot):
            bad.append(f'frame {b.frame} != {a.frame}')
        params = ('param1', 'param2', 'param3') if ardupilot else (
            'param1', 'param2', 'param3', 'param4')
        for name in params:
            if not _same_float(getattr(a, name), getattr(b, name), ptol):
                bad.append(f'{name} {getattr(b, name)!r} != {getattr(a, name)!r}')
        if not _same_float(a.z, b.z, ztol):
            bad.append(f'z {b.z!r} != {a.z!r}')
        if bad:
            diffs.append(f'seq {index}: ' + ', '.join(bad))
    if len(diffs) > limit:
        diffs = [*diffs[:limit], f'... and {len(diffs) - limit} more items differ']
    return diffs


def item_from_message(msg: Any) -> MissionItem:
    """Build an item from a pymavlink MISSION_ITEM_INT, or a legacy float MISSION_ITEM."""
    frame, x, y = int(msg.frame), msg.x, msg.y
    if msg.get_type() == 'MISSION_ITEM':
        if frame in FLOAT_TO_INT_FRAME:
            frame, x, y = FLOAT_TO_INT_FRAME[frame], round(x * 1e7), round(y * 1e7)
        else:
            x, y = round(x), round(y)
    return MissionItem(seq=int(msg.seq), command=int(msg.command), frame=frame,
                       param1=msg.param1, param2=msg.param2, param3=msg.param3,
                       param4=msg.param4, x=int(x), y=int(y), z=msg.z,
                       current=int(msg.current), autocontinue=int(msg.autocontinue),
                       mission_type=int(getattr(msg, 'mission_type', 0)))


def validate_items(items: Sequence[MissionItem],
                   mission_type: int = MAV_MISSION_TYPE_MISSION) -> list[MissionItem]:
    """
    Check that items fit MISSION_ITEM_INT, are numbered 0..n-1 and of ``mission_type``.

    Return them as a list.
    """
    items = list(items)
    if len(items) > 65535:
        raise ValueError(f'a mission holds at most 65535 items, got {len(items)}')
    for index, item in enumerate(items):
        if item.seq != index:
            raise ValueError(f'item {index} has seq {item.seq}; items must be numbered 0..n-1')
        if not (_INT32[0] <= item.x <= _INT32[1] and _INT32[0] <= item.y <= _INT32[1]):
            raise ValueError(f'item {index}: x/y outside int32')
        if not 0 <= item.command <= 65535 or not 0 <= item.frame <= 255:
            raise ValueError(f'item {index}: command or frame out of range')
        if item.mission_type != mission_type:
            raise ValueError(f'item {index} has mission_type {item.mission_type}, the upload '
                             f'is of mission_type {mission_type}')
    return items
