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
How a harness vehicle flies its mission: a point mass along the items (no MAVLink).

The closed loop can only be tested against a vehicle that moves, and two harness vehicles
fly (the pymavlink one of :mod:`igwo_planner.testing.flying_vehicle` and the MAVSDK one of
:mod:`igwo_planner.testing.autopilot`); both fly this :class:`Flight`, so they move alike
and differ only in what their MAVLink side can say.

It flies straight lines between its items at ``speed`` m/s horizontally (``climb_rate``
vertically) in the map frame of :mod:`igwo_planner.mission.items` (ENU about ``origin``,
the same pymap3d geodesy): NAV_WAYPOINT, NAV_LOITER_* and NAV_LAND go to their
latitude/longitude (0, 0 = where the vehicle is) in the global frames (relative, AMSL;
terrain taken as relative), NAV_LAND down to 0; NAV_TAKEOFF climbs where the vehicle is;
NAV_RETURN_TO_LAUNCH flies to the start and descends; any other item is passed at once.
Hold times are not waited. An item counts as reached within ``acceptance_radius`` (None:
the item's param2). A mission that arrives in flight is flown from where the vehicle is,
its current index kept ('keep', ArduPilot) or reset to 0 ('reset', PX4-like).

Everything it does is reported, with the (monotonic) time it happened, to the shell's
``report(kind, at, **fields)``: 'position' (a sample), 'reached', 'current', 'started',
'paused', 'resumed', 'done', 'mission'. An item passed inside a step is reported at the
time the vehicle was there, and a sample is taken at every turn, pause and resume, so the
samples joined by straight lines are the flown track exactly and its speed is exact on the
vehicle's clock.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Collection
from dataclasses import asdict, dataclass, fields
import math

from igwo_planner.mission.items import (
    FLOAT_TO_INT_FRAME, geodetic_to_map, GeoOrigin, GLOBAL_INT_FRAMES, map_to_geodetic,
    MAV_CMD_NAV_LAND, MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_INT, MissionItem)
from igwo_planner.testing.missions import ORIGIN
import numpy as np
import shapely

CURRENT_ON_UPLOAD = ('keep', 'reset')
#: Altitude error (m) below which an item's altitude counts as reached.
VERTICAL_ACCEPTANCE = 0.05
# NAV_LOITER_UNLIM, _TURNS, _TIME, _TO_ALT (common.xml): fly to their position.
_POSITION_COMMANDS = frozenset({MAV_CMD_NAV_WAYPOINT, 17, 18, 19, 31, MAV_CMD_NAV_LAND})
_AMSL_FRAMES = frozenset({MAV_FRAME_GLOBAL, MAV_FRAME_GLOBAL_INT})
STATES = ('idle', 'flying', 'paused', 'done')

Report = Callable[..., None]


@dataclass
class FlightOptions:
    """
    How the vehicle flies and what it streams (the flags of the programs, one each).

    - ``origin``: the geodetic position of the map frame's (0, 0), as the bridge's origin.
    - ``speed`` (m/s, horizontal) and ``climb_rate`` (m/s); ``start`` (x, y in metres) and
      ``start_altitude`` (m above the origin) where it stands before its first mission.
    - ``position_rate``: GLOBAL_POSITION_INT per second, 0 = none until asked for;
      ``mission_current_rate``: MISSION_CURRENT per second besides the ones on change;
      ``track_rate``: 'position' samples per second (besides those at turns), 0 = only
      those at turns.
    - ``acceptance_radius`` (m): an item counts as reached this close; None = the item's
      param2 (NAV_WAYPOINT's acceptance radius).
    - ``autostart``: fly a mission once it is uploaded (else wait for MISSION_START);
      ``current_on_upload``: 'keep' or 'reset' the current item when a mission arrives.
    """

    origin: GeoOrigin = ORIGIN
    speed: float = 5.0
    climb_rate: float = 2.0
    start: tuple[float, float] = (0.0, 0.0)
    start_altitude: float = 0.0
    position_rate: float = 0.0
    mission_current_rate: float = 1.0
    track_rate: float = 20.0
    acceptance_radius: float | None = None
    autostart: bool = True
    current_on_upload: str = 'keep'

    def validate(self) -> None:
        """Raise ValueError naming the first bad option."""
        for name in ('speed', 'climb_rate'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value}')
        for name in ('position_rate', 'mission_current_rate', 'track_rate'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f'{name} must be >= 0 (Hz), got {value}')
        radius = self.acceptance_radius
        if radius is not None and not (math.isfinite(radius) and radius >= 0):
            raise ValueError(f'acceptance_radius must be >= 0 (m), got {radius}')
        if not all(math.isfinite(v) for v in (*self.start, self.start_altitude)):
            raise ValueError(f'start must be finite, got {self.start}, {self.start_altitude}')
        if self.current_on_upload not in CURRENT_ON_UPLOAD:
            raise ValueError(f'current_on_upload must be one of {", ".join(CURRENT_ON_UPLOAD)}'
                             f', got {self.current_on_upload!r}')


@dataclass(frozen=True)
class Track:
    """
    The flown track: ``t`` (s since the vehicle started), ``xy`` (k, 2) map metres, ``alt``.

    ``latlon`` (k, 2) are the same samples in WGS84 degrees, when they were recorded.
    """

    t: np.ndarray
    xy: np.ndarray
    alt: np.ndarray
    latlon: np.ndarray | None = None

    @classmethod
    def of(cls, events: list[dict]) -> Track:
        """Collect the 'position' events of a vehicle's events."""
        samples = [e for e in events if e.get('event') == 'position']

        def column(*names: str) -> np.ndarray:
            return np.array([[e[name] for name in names] for e in samples],
                            dtype=float).reshape(-1, len(names))

        return cls(column('t')[:, 0], column('x', 'y'), column('alt')[:, 0],
                   column('lat', 'lon'))

    def enters(self, x0: float, x1: float, y0: float, y1: float) -> bool:
        """Whether the track (its samples joined by straight lines) touches the box."""
        region = shapely.box(x0, y0, x1, y1)
        if len(self.xy) == 1:
            return bool(region.intersects(shapely.Point(self.xy[0])))
        return len(self.xy) > 0 and bool(region.intersects(shapely.LineString(self.xy)))


class Periodic:
    """Something sent ``rate`` times a second (0 = never): :meth:`due` says when."""

    def __init__(self, rate: float) -> None:
        """Start due at once."""
        self.rate = rate
        self.next = 0.0

    def set_rate(self, rate: float) -> None:
        """Change the rate; the next one is due at once."""
        self.rate, self.next = rate, 0.0

    def due(self, now: float) -> bool:
        """Whether one is due at ``now``; if so, schedule the following one."""
        if self.rate <= 0 or now < self.next:
            return False
        period = 1.0 / self.rate
        self.next = self.next + period if self.next + period > now else now + period
        return True


class Flight:
    """
    The flight state (``state`` one of STATES, ``current``, ``x``, ``y``, ``alt``) and its moves.

    Not thread-safe: the shell calls it from one thread or under its own lock. Every method
    that changes something takes ``now`` (monotonic seconds).
    """

    def __init__(self, options: FlightOptions, report: Report, now: float) -> None:
        """Stand at the start, idle, with no mission."""
        options.validate()
        self.options = options
        self.report = report
        self.state = 'idle'
        self.current = 0
        self.mission: list[MissionItem] = []
        self.x, self.y = (float(v) for v in options.start)
        self.alt = float(options.start_altitude)
        self.velocity = (0.0, 0.0, 0.0)  # east, north, up (m/s)
        self.heading = 0.0  # degrees from north, clockwise
        self.moved = self.position_time = now

    def geodetic(self) -> tuple[float, float]:
        """Return the latitude and longitude (degrees) of where the vehicle is."""
        lat, lon = map_to_geodetic(np.array([[self.x, self.y]]), self.options.origin)
        return float(lat[0]), float(lon[0])

    def sample(self) -> None:
        """Report where the vehicle is (a track sample), at the time it was there."""
        lat, lon = self.geodetic()
        self.report('position', self.position_time, x=self.x, y=self.y, alt=self.alt,
                    lat=lat, lon=lon, seq=self.current, state=self.state)

    # ------------------------------------------------------------------ moving

    def target(self, item: MissionItem) -> tuple[float, float, float] | None:
        """Return where an item sends the vehicle (x, y, altitude), None for no position."""
        if item.command == MAV_CMD_NAV_TAKEOFF:
            return self.x, self.y, item.z
        if item.command == MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return *self.options.start, 0.0
        if item.command not in _POSITION_COMMANDS or not (
                item.frame in GLOBAL_INT_FRAMES or item.frame in FLOAT_TO_INT_FRAME):
            return None
        if item.x == 0 and item.y == 0:
            x, y = self.x, self.y
        else:
            point = geodetic_to_map(item.x / 1e7, item.y / 1e7, self.options.origin)[0]
            x, y = float(point[0]), float(point[1])
        if item.command == MAV_CMD_NAV_LAND:
            return x, y, 0.0
        z = item.z - self.options.origin.alt if item.frame in _AMSL_FRAMES else item.z
        return x, y, float(z)

    def radius(self, item: MissionItem) -> float:
        """Return how close counts as reaching ``item``."""
        if self.options.acceptance_radius is not None:
            return self.options.acceptance_radius
        if item.command == MAV_CMD_NAV_WAYPOINT and math.isfinite(item.param2):
            return max(float(item.param2), 0.0)
        return 0.0

    def advance(self, now: float) -> None:
        """
        Fly on to ``now``: spend speed x dt along the items, passing several if need be.

        Each item is visited at most once per call, so a mission of items with no position
        cannot spin the loop.
        """
        tick_start, dt, self.moved = self.moved, now - self.moved, now
        start = (self.x, self.y, self.alt)
        speed = self.options.speed
        budget, climb_budget = speed * dt, self.options.climb_rate * dt
        for _ in range(len(self.mission) + 1):
            if self.state != 'flying':
                break
            item = self.mission[self.current]
            target = self.target(item)
            if target is None:
                self._reached(now)
                continue
            tx, ty, tz = target
            climb = max(-climb_budget, min(climb_budget, tz - self.alt))
            self.alt += climb
            climb_budget -= abs(climb)
            dx, dy = tx - self.x, ty - self.y
            distance = math.hypot(dx, dy)
            go = max(distance - self.radius(item), 0.0)
            step = min(go, budget)
            if distance > 0:
                self.x, self.y = self.x + dx * step / distance, self.y + dy * step / distance
                self.heading = math.degrees(math.atan2(dx, dy)) % 360.0
            budget -= step
            if step < go or abs(tz - self.alt) > VERTICAL_ACCEPTANCE:
                break
            self._reached(min(tick_start + (speed * dt - budget) / speed, now))
        self.position_time = now
        if self.state != 'flying':
            self.velocity = (0.0, 0.0, 0.0)  # it stopped in this step, or was not moving
        elif dt > 0:
            self.velocity = tuple((b - a) / dt for a, b in zip(
                start, (self.x, self.y, self.alt), strict=True))

    def _reached(self, at: float) -> None:
        """Pass the current item: report it, then go on to the next or hold at the last."""
        seq = self.current
        self.position_time = at
        self.sample()
        self.report('reached', at, seq=seq, x=self.x, y=self.y)
        if seq + 1 < len(self.mission):
            self.set_current(seq + 1, at)
        else:
            self.state = 'done'
            self.report('done', at, seq=seq)

    # ------------------------------------------------------------------ orders

    def set_current(self, seq: int, now: float) -> None:
        """Make ``seq`` the current item (no check: the callers check)."""
        self.current = seq
        self.report('current', now, seq=seq)

    def start(self, first: int, now: float) -> bool:
        """Fly the mission from item ``first`` (the current one if out of range)."""
        if not self.mission:
            return False
        self.state = 'flying'
        self.moved = self.position_time = now
        self.set_current(first if 0 <= first < len(self.mission) else self.current, now)
        self.report('started', now, seq=self.current)
        return True

    def jump(self, seq: int, now: float) -> bool:
        """Make ``seq`` current (a finished mission flies again); False if there is none."""
        if not 0 <= seq < len(self.mission):
            return False
        if self.state == 'done':
            self.start(seq, now)
        else:
            self.set_current(seq, now)
        return True

    def adopt(self, mission: list[MissionItem], now: float) -> None:
        """Fly the mission just stored, from where the vehicle is."""
        self.mission = mission
        if not mission:
            self.state, self.current = 'idle', 0
            self.report('mission', now, count=0, current=0, items=[])
            return
        keep = self.options.current_on_upload == 'keep' and self.state != 'idle'
        current = min(self.current, len(mission) - 1) if keep else 0
        self.report('mission', now, count=len(mission), current=current,
                    items=[item.to_dict() for item in mission])
        if self.state in ('idle', 'done') and self.options.autostart:
            self.start(current, now)
            return
        if self.state == 'done':
            self.state = 'idle'
        self.set_current(current, now)

    def pause(self, now: float) -> None:
        """Hold where the vehicle is (only a flying vehicle changes)."""
        if self.state != 'flying':
            return
        self.advance(now)
        self.state = 'paused'
        self.velocity = (0.0, 0.0, 0.0)
        self.sample()
        self.report('paused', now, seq=self.current, x=self.x, y=self.y)

    def resume(self, now: float) -> bool:
        """Continue a paused mission; True also when already flying, False otherwise."""
        if self.state == 'paused':
            self.state = 'flying'
            self.moved = self.position_time = now
            self.sample()
            self.report('resumed', now, seq=self.current, x=self.x, y=self.y)
        return self.state == 'flying'

    def mission_state(self) -> str:
        """Return the state, 'none' without a mission."""
        return self.state if self.mission else 'none'


# ---------------------------------------------------------------------- as program flags

#: Every option's flag, for the programs that fly.
ALL_OPTIONS = frozenset(field.name for field in fields(FlightOptions))


def add_flight_arguments(parser: argparse.ArgumentParser,
                         options: Collection[str] = ALL_OPTIONS) -> None:
    """Add a flag for each of ``options`` (FlightOptions field names) to ``parser``."""
    defaults = FlightOptions()
    flags = {
        'origin': (['--origin'], {
            'type': float, 'nargs': 3, 'metavar': ('LAT', 'LON', 'ALT'),
            'default': (defaults.origin.lat, defaults.origin.lon, defaults.origin.alt),
            'help': 'geodetic position (deg, deg, m AMSL) of the map frame origin (default: '
                    'the harness ORIGIN)'}),
        'speed': (['--speed'], {'type': float, 'default': defaults.speed,
                                'help': 'horizontal speed in m/s (default %(default)s)'}),
        'climb_rate': (['--climb-rate'], {'type': float, 'default': defaults.climb_rate,
                                          'help': 'vertical speed in m/s (default %(default)s)'}),
        'start': (['--start'], {'type': float, 'nargs': 2, 'metavar': ('X', 'Y'),
                                'default': defaults.start,
                                'help': 'start (and return-to-launch) position in map metres'}),
        'start_altitude': (['--start-altitude'], {
            'type': float, 'default': defaults.start_altitude,
            'help': 'start altitude in m above the origin (default %(default)s)'}),
        'position_rate': (['--position-rate'], {
            'type': float, 'default': defaults.position_rate,
            'help': 'GLOBAL_POSITION_INT per second; 0 (default): none, unless '
                    'MAV_CMD_SET_MESSAGE_INTERVAL asks for it (the pymavlink vehicle only)'}),
        'mission_current_rate': (['--mission-current-rate'], {
            'type': float, 'default': defaults.mission_current_rate,
            'help': 'MISSION_CURRENT per second besides those sent on a change '
                    '(default %(default)s)'}),
        'track_rate': (['--track-rate'], {
            'type': float, 'default': defaults.track_rate,
            'help': "'position' events per second besides those at turns "
                    '(default %(default)s)'}),
        'acceptance_radius': (['--acceptance-radius'], {
            'type': float, 'default': -1.0,
            'help': "an item is reached this close (m); negative (default): the item's "
                    'param2'}),
        'autostart': (['--no-autostart'], {
            'action': 'store_false', 'dest': 'autostart',
            'help': 'wait for MAV_CMD_MISSION_START instead of flying a mission as soon as '
                    'it is uploaded'}),
        'current_on_upload': (['--current-on-upload'], {
            'choices': CURRENT_ON_UPLOAD, 'default': defaults.current_on_upload,
            'help': "the current item when a mission arrives: 'keep' its index (ArduPilot) "
                    "or 'reset' it to 0 (PX4-like); default %(default)s"}),
    }
    for name in sorted(options, key=list(flags).index):
        names, settings = flags[name]
        parser.add_argument(*names, **settings)


def flight_options(args: argparse.Namespace) -> FlightOptions:
    """Return the FlightOptions that parsed flags give (defaults for the flags not offered)."""
    values = {name: getattr(args, name) for name in ALL_OPTIONS if hasattr(args, name)}
    if 'origin' in values:
        values['origin'] = GeoOrigin(*values['origin'])
    if 'start' in values:
        values['start'] = tuple(values['start'])
    if 'acceptance_radius' in values and values['acceptance_radius'] < 0:
        values['acceptance_radius'] = None
    return FlightOptions(**values)


def flight_flags(options: FlightOptions, offered: Collection[str] = ALL_OPTIONS) -> list[str]:
    """Return the flags that give ``options`` to a program offering ``offered``."""
    values = {name: value for name, value in asdict(options).items() if name in offered}
    flags: list[str] = []
    for name, value in values.items():
        if name == 'autostart':
            flags += [] if value else ['--no-autostart']
            continue
        flag = f'--{name.replace("_", "-")}'
        if name == 'origin':
            flags += [flag, *(repr(float(v)) for v in value.values())]
        elif name == 'start':
            flags += [flag, *(repr(float(v)) for v in value)]
        elif name == 'acceptance_radius':
            flags += [flag, repr(-1.0 if value is None else float(value))]
        else:
            flags += [flag, str(value)]
    return flags
