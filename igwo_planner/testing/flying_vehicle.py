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
A pymavlink vehicle that flies its stored mission, in a thread or as its own process.

The closed loop (telemetry, replanning, pausing) can only be tested against a vehicle
that moves: this one is the :class:`~igwo_planner.testing.vehicle.FakeVehicle` mission
server plus a point-mass flight. It flies straight lines between its items at
``speed`` m/s horizontally (``climb_rate`` vertically), in the map frame of
:mod:`igwo_planner.mission.items` (ENU about ``origin``, the same pymap3d geodesy), and
speaks what an autopilot speaks about it:

- GLOBAL_POSITION_INT at ``position_rate`` Hz; 0 streams nothing until
  MAV_CMD_SET_MESSAGE_INTERVAL asks for it (interval -1 stops it, 0 is the default rate),
  as ArduPilot without stream rates does; a HEARTBEAT at 5 Hz with PX4's auto modes
  (mission, loiter when paused or done, ready when idle).
- MISSION_CURRENT at ``mission_current_rate`` Hz and on every change, MISSION_ITEM_REACHED
  as it passes each item (within ``acceptance_radius``; None takes the item's param2).
- It starts flying when a mission is uploaded (``autostart``) or on MAV_CMD_MISSION_START,
  and holds at the last item. A mission uploaded in flight is flown from where the vehicle
  is towards the new mission's current item: the index is kept (``current_on_upload =
  'keep'``, as ArduPilot does) or reset to 0 (``'reset'``, as PX4 may), so a bridge's
  rule can be tested on both.
- MISSION_SET_CURRENT and MAV_CMD_DO_SET_MISSION_CURRENT jump to an item;
  MAV_CMD_DO_PAUSE_CONTINUE holds the position (param1 0) and continues (1);
  MAV_CMD_REQUEST_MESSAGE sends one GLOBAL_POSITION_INT or MISSION_CURRENT. Every command
  gets a COMMAND_ACK (UNSUPPORTED for the others).

Items: NAV_WAYPOINT, NAV_LOITER_* and NAV_LAND fly to their latitude/longitude (0, 0 = where
the vehicle is) in the global frames (relative, AMSL, terrain taken as relative altitude);
NAV_TAKEOFF climbs where the vehicle is; NAV_RETURN_TO_LAUNCH flies to the start and
descends; any other item is passed at once. Hold times are not waited.

Everything it does is an event (:class:`~igwo_planner.testing.events.EventLog`): 'mission',
'started', 'position' (at ``track_rate`` Hz and at every turn, pause and resume, so the
samples joined by straight lines are the flown track exactly), 'reached', 'current',
'paused', 'resumed', 'done', 'interval'. :meth:`FlyingVehicle.track` is the flown track; a
test asserts with :meth:`Track.enters` that it never entered a region.

From Python::

    with FlyingVehicle(FlightOptions(speed=20.0, position_rate=10.0)) as vehicle:
        ... upload to vehicle.connection ...
        vehicle.log.wait('done', 30.0)

    with FlyingVehicleProcess(FlightOptions(speed=20.0), pty=True) as vehicle:
        ... the bridge opens vehicle.connection, a serial device path ...

Run directly: ``python -m igwo_planner.testing.flying_vehicle --help``; it prints its
events as JSON lines, the first ``{"event": "ready", "connection": ...}``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import asdict, dataclass
import json
import math
import os
from pathlib import Path
import sys
import threading
import time
from typing import Any

from igwo_planner.mission.items import (
    FLOAT_TO_INT_FRAME, geodetic_to_map, GeoOrigin, GLOBAL_INT_FRAMES, map_to_geodetic,
    MissionItem)
from igwo_planner.testing.events import EventLog, EventProcess, run_until_signalled
from igwo_planner.testing.missions import ORIGIN
from igwo_planner.testing.pty_cable import PtyCable
from igwo_planner.testing.vehicle import FakeVehicle, MAV
import numpy as np
import shapely

#: Rates (Hz) that SET_MESSAGE_INTERVAL's "0 = default interval" gives each stream.
DEFAULT_RATES = {MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5.0,
                 MAV.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0}
CURRENT_ON_UPLOAD = ('keep', 'reset')
#: Altitude error (m) below which an item's altitude counts as reached.
VERTICAL_ACCEPTANCE = 0.05
_AMSL_FRAMES = frozenset({MAV.MAV_FRAME_GLOBAL, MAV.MAV_FRAME_GLOBAL_INT})
_POSITION_COMMANDS = frozenset({
    MAV.MAV_CMD_NAV_WAYPOINT, MAV.MAV_CMD_NAV_LOITER_UNLIM, MAV.MAV_CMD_NAV_LOITER_TURNS,
    MAV.MAV_CMD_NAV_LOITER_TIME, MAV.MAV_CMD_NAV_LOITER_TO_ALT, MAV.MAV_CMD_NAV_LAND})
# PX4's custom mode: main mode << 16 | sub mode << 24 (px4_custom_mode.h).
_PX4_AUTO = 4
_PX4_SUB_MODE = {'idle': 2, 'flying': 4, 'paused': 3, 'done': 3}  # ready, mission, loiter
_MISSION_STATE = {'idle': MAV.MISSION_STATE_NOT_STARTED, 'flying': MAV.MISSION_STATE_ACTIVE,
                  'paused': MAV.MISSION_STATE_PAUSED, 'done': MAV.MISSION_STATE_COMPLETE}


@dataclass
class FlightOptions:
    """
    How the vehicle flies and what it streams (the flags of the program, one each).

    - ``origin``: the geodetic position of the map frame's (0, 0), as the bridge's origin.
    - ``speed`` (m/s, horizontal) and ``climb_rate`` (m/s); ``start`` (x, y in metres) and
      ``start_altitude`` (m above the origin) where it stands before its first mission.
    - ``position_rate``: GLOBAL_POSITION_INT per second, 0 = none until asked for;
      ``mission_current_rate``: MISSION_CURRENT per second besides the ones on change;
      ``track_rate``: 'position' events per second (besides those at turns), 0 = only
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
    """The flown track: ``t`` (s since the vehicle started), ``xy`` (k, 2) map metres, ``alt``."""

    t: np.ndarray
    xy: np.ndarray
    alt: np.ndarray

    @classmethod
    def of(cls, events: list[dict]) -> Track:
        """Collect the 'position' events of a vehicle's events."""
        samples = [e for e in events if e.get('event') == 'position']
        return cls(np.array([e['t'] for e in samples], dtype=float),
                   np.array([(e['x'], e['y']) for e in samples], dtype=float).reshape(-1, 2),
                   np.array([e['alt'] for e in samples], dtype=float))

    def enters(self, x0: float, x1: float, y0: float, y1: float) -> bool:
        """Whether the track (its samples joined by straight lines) touches the box."""
        region = shapely.box(x0, y0, x1, y1)
        if len(self.xy) == 1:
            return bool(region.intersects(shapely.Point(self.xy[0])))
        return len(self.xy) > 0 and bool(region.intersects(shapely.LineString(self.xy)))


class _Stream:
    """One periodic message: its rate (Hz, 0 = off) and when it is next due."""

    def __init__(self, rate: float) -> None:
        self.rate = rate
        self.due = 0.0

    def fire(self, now: float) -> bool:
        """Whether it is due at ``now``; if so, schedule the next one."""
        if self.rate <= 0 or now < self.due:
            return False
        self.due = max(self.due + 1.0 / self.rate, now)
        return True


class FlyingVehicle(FakeVehicle):
    """
    The mission server of FakeVehicle, flying what it stores (see the module's docstring).

    ``link`` are FakeVehicle's options (``port``, ``device``, ``baud``, ``key``...).
    ``on_event`` is called with every event besides its going to ``log``. The flight state
    (``state``: 'idle', 'flying', 'paused', 'done'; ``current``; ``x``, ``y``, ``alt``) is
    the serving thread's; read the events from another thread.
    """

    def __init__(self, options: FlightOptions | None = None,
                 on_event: Callable[[dict], None] | None = None, **link: Any) -> None:
        """Check the options and bind the link; fly on enter."""
        self.options = options or FlightOptions()
        self.options.validate()
        super().__init__(**link)
        self.log = EventLog('flying vehicle')
        self.on_event = on_event
        self.state = 'idle'
        self.current = 0
        self.x, self.y = (float(v) for v in self.options.start)
        self.alt = float(self.options.start_altitude)
        self.velocity = (0.0, 0.0, 0.0)  # east, north, up (m/s)
        self.heading = 0.0  # degrees from north, clockwise
        self._flown: list[MissionItem] = self.mission
        self._boot = time.monotonic()
        self._last_move = self.position_time = self._boot
        self.streams = {MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: _Stream(
                            self.options.position_rate),
                        MAV.MAVLINK_MSG_ID_MISSION_CURRENT: _Stream(
                            self.options.mission_current_rate)}
        self._track = _Stream(self.options.track_rate)

    def __enter__(self) -> FlyingVehicle:
        """Start serving and flying."""
        self._boot = self._last_move = self.position_time = time.monotonic()
        super().__enter__()
        return self

    def track(self) -> Track:
        """Return the track flown so far."""
        return Track.of(self.log.events)

    # ------------------------------------------------------------------ events

    def emit(self, kind: str, at: float | None = None, **fields_: Any) -> None:
        """Record one event at the vehicle's time ``at`` (default now), with the wall clock."""
        record = {'event': kind, 't': (time.monotonic() if at is None else at) - self._boot,
                  'time': time.time(), **fields_}
        self.log.append(record)
        if self.on_event is not None:
            self.on_event(record)

    def emit_position(self) -> None:
        """Record where the vehicle is (a track sample), at the time it was there."""
        lat, lon = map_to_geodetic(np.array([[self.x, self.y]]), self.options.origin)
        self.emit('position', self.position_time, x=self.x, y=self.y, alt=self.alt,
                  lat=float(lat[0]), lon=float(lon[0]), seq=self.current, state=self.state)

    # ------------------------------------------------------------------ serving loop

    def tick(self, now: float) -> None:
        """Move, then send the heartbeat and the streams that are due."""
        super().tick(now)
        self.fly(now)
        if self._track.fire(now):
            self.emit_position()
        if self.streams[MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT].fire(now):
            self.send_position()
        if self.streams[MAV.MAVLINK_MSG_ID_MISSION_CURRENT].fire(now):
            self.send_current()

    def send_heartbeat(self) -> None:
        """Send HEARTBEAT in PX4's auto mode of the flight state, armed while in a mission."""
        airborne = self.state in ('flying', 'paused')
        base = MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if airborne:
            base |= MAV.MAV_MODE_FLAG_SAFETY_ARMED | MAV.MAV_MODE_FLAG_AUTO_ENABLED
        custom = _PX4_AUTO << 16 | _PX4_SUB_MODE[self.state] << 24
        self.conn.mav.heartbeat_send(
            MAV.MAV_TYPE_QUADROTOR, self.autopilot_type, base, custom,
            MAV.MAV_STATE_ACTIVE if airborne else MAV.MAV_STATE_STANDBY)

    def send_position(self) -> None:
        """Send GLOBAL_POSITION_INT: WGS84 of the map position, NED velocity, heading."""
        origin = self.options.origin
        lat, lon = map_to_geodetic(np.array([[self.x, self.y]]), origin)
        east, north, up = self.velocity
        self.conn.mav.global_position_int_send(
            int((time.monotonic() - self._boot) * 1000) & 0xFFFFFFFF,
            round(float(lat[0]) * 1e7), round(float(lon[0]) * 1e7),
            round((origin.alt + self.alt) * 1000), round(self.alt * 1000),
            round(north * 100), round(east * 100), round(-up * 100),
            round(self.heading * 100) % 36000)

    def send_current(self) -> None:
        """Send MISSION_CURRENT: the current item, the count and the mission's state."""
        state = _MISSION_STATE[self.state] if self._flown else MAV.MISSION_STATE_NO_MISSION
        self.conn.mav.mission_current_send(self.current, len(self._flown), state,
                                           1 if self.state != 'idle' else 0)

    # ------------------------------------------------------------------ flight

    def _target(self, item: MissionItem) -> tuple[float, float, float] | None:
        """Return where an item sends the vehicle (x, y, altitude), None for no position."""
        if item.command == MAV.MAV_CMD_NAV_TAKEOFF:
            return self.x, self.y, item.z
        if item.command == MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return *self.options.start, 0.0
        if item.command not in _POSITION_COMMANDS or not (
                item.frame in GLOBAL_INT_FRAMES or item.frame in FLOAT_TO_INT_FRAME):
            return None
        if item.x == 0 and item.y == 0:
            x, y = self.x, self.y
        else:
            point = geodetic_to_map(item.x / 1e7, item.y / 1e7, self.options.origin)[0]
            x, y = float(point[0]), float(point[1])
        if item.command == MAV.MAV_CMD_NAV_LAND:
            return x, y, 0.0
        z = item.z - self.options.origin.alt if item.frame in _AMSL_FRAMES else item.z
        return x, y, float(z)

    def _radius(self, item: MissionItem) -> float:
        if self.options.acceptance_radius is not None:
            return self.options.acceptance_radius
        if item.command == MAV.MAV_CMD_NAV_WAYPOINT and math.isfinite(item.param2):
            return max(float(item.param2), 0.0)
        return 0.0

    def fly(self, now: float) -> None:
        """
        Advance the flight to ``now``: spend speed x dt along the items, passing several.

        Each item is visited at most once per call, so a mission of items with no position
        cannot spin the loop. An item passed inside the step is reported at the time the
        vehicle was there (``position_time``), so that the track's speed is exact.
        """
        tick_start, dt, self._last_move = self._last_move, now - self._last_move, now
        start = (self.x, self.y, self.alt)
        budget = self.options.speed * dt
        climb_budget = self.options.climb_rate * dt
        for _ in range(len(self._flown) + 1):
            if self.state != 'flying':
                break
            item = self._flown[self.current]
            target = self._target(item)
            if target is None:
                self._reached()
                continue
            tx, ty, tz = target
            climb = max(-climb_budget, min(climb_budget, tz - self.alt))
            self.alt += climb
            climb_budget -= abs(climb)
            dx, dy = tx - self.x, ty - self.y
            distance = math.hypot(dx, dy)
            go = max(distance - self._radius(item), 0.0)
            step = min(go, budget)
            if distance > 0:
                self.x, self.y = self.x + dx * step / distance, self.y + dy * step / distance
                self.heading = math.degrees(math.atan2(dx, dy)) % 360.0
            budget -= step
            if step < go or abs(tz - self.alt) > VERTICAL_ACCEPTANCE:
                break
            self.position_time = min(tick_start + (self.options.speed * dt - budget)
                                     / self.options.speed, now)
            self._reached()
        self.position_time = now
        if dt > 0:
            self.velocity = tuple((b - a) / dt for a, b in zip(
                start, (self.x, self.y, self.alt), strict=True))

    def _reached(self) -> None:
        """Pass the current item: report it, then go on to the next or hold at the last."""
        seq = self.current
        self.emit_position()
        self.conn.mav.mission_item_reached_send(seq)
        self.emit('reached', self.position_time, seq=seq, x=self.x, y=self.y)
        if seq + 1 < len(self._flown):
            self._set_current(seq + 1)
        else:
            self.state = 'done'
            self.velocity = (0.0, 0.0, 0.0)
            self.send_current()
            self.emit('done', seq=seq)

    def _set_current(self, seq: int) -> None:
        self.current = seq
        self.send_current()
        self.emit('current', seq=seq)

    def _start(self, first: int) -> None:
        self.state = 'flying'
        self._last_move = self.position_time = time.monotonic()
        self._set_current(first)
        self.emit('started', seq=first)

    def _adopt(self, mission: list[MissionItem]) -> None:
        """Fly the mission just stored, from where the vehicle is."""
        self._flown = mission
        if not mission:
            self.state, self.current = 'idle', 0
            self.emit('mission', count=0, current=0, items=[])
            self.send_current()
            return
        keep = self.options.current_on_upload == 'keep' and self.state != 'idle'
        current = min(self.current, len(mission) - 1) if keep else 0
        self.emit('mission', count=len(mission), current=current,
                  items=[item.to_dict() for item in mission])
        if self.state in ('idle', 'done') and self.options.autostart:
            self._start(current)
        elif self.state == 'done':
            self.state = 'idle'
            self._set_current(current)
        else:
            self._set_current(current)

    # ------------------------------------------------------------------ commands

    def handle(self, msg: Any) -> None:
        """Answer one message from the ground station; fly a mission that changed."""
        kind = msg.get_type()
        if kind == 'MISSION_SET_CURRENT':
            if self._jump(int(msg.seq)) is None:
                self.send_current()  # the spec's answer to a bad seq: the unchanged current
        elif kind in ('COMMAND_LONG', 'COMMAND_INT'):
            if msg.target_system in (0, 1):
                self.command(msg)
        else:
            super().handle(msg)
        if self.mission is not self._flown:
            self._adopt(self.mission)

    def _jump(self, seq: int) -> int | None:
        """Make ``seq`` the current item (a finished mission flies again); None if no such."""
        if not 0 <= seq < len(self._flown):
            return None
        if self.state == 'done':
            self._start(seq)
        else:
            self._set_current(seq)
        return seq

    def command(self, msg: Any) -> None:
        """Carry out a COMMAND_LONG or COMMAND_INT and acknowledge it."""
        command, param1 = int(msg.command), msg.param1
        result = MAV.MAV_RESULT_ACCEPTED
        if command == MAV.MAV_CMD_DO_PAUSE_CONTINUE:
            result = self._pause_continue(int(param1))
        elif command == MAV.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = self._set_interval(int(param1), msg.param2)
        elif command == MAV.MAV_CMD_GET_MESSAGE_INTERVAL and int(param1) in self.streams:
            rate = self.streams[int(param1)].rate
            self.conn.mav.message_interval_send(int(param1),
                                                round(1e6 / rate) if rate > 0 else -1)
        elif command == MAV.MAV_CMD_REQUEST_MESSAGE and int(param1) in self.streams:
            if int(param1) == MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
                self.send_position()
            else:
                self.send_current()
        elif command == MAV.MAV_CMD_MISSION_START:
            if self._flown:
                first = int(param1)
                self._start(first if 0 <= first < len(self._flown) else self.current)
            else:
                result = MAV.MAV_RESULT_DENIED
        elif command == MAV.MAV_CMD_DO_SET_MISSION_CURRENT:
            if self._jump(int(param1)) is None:
                result = MAV.MAV_RESULT_DENIED
        else:
            result = MAV.MAV_RESULT_UNSUPPORTED
        self.conn.mav.command_ack_send(command, result, 0, 0, msg.get_srcSystem(),
                                       msg.get_srcComponent())

    def _pause_continue(self, action: int) -> int:
        """Hold (0) or continue (1) the mission; DENIED to continue what is not paused."""
        if action == 0:
            if self.state == 'flying':
                self.state = 'paused'
                self.velocity = (0.0, 0.0, 0.0)
                self.emit_position()
                self.emit('paused', seq=self.current, x=self.x, y=self.y)
                self.send_current()
            return MAV.MAV_RESULT_ACCEPTED
        if action != 1:
            return MAV.MAV_RESULT_DENIED
        if self.state == 'paused':
            self.state = 'flying'
            self._last_move = self.position_time = time.monotonic()
            self.emit_position()
            self.emit('resumed', seq=self.current, x=self.x, y=self.y)
            self.send_current()
            return MAV.MAV_RESULT_ACCEPTED
        return MAV.MAV_RESULT_ACCEPTED if self.state == 'flying' else MAV.MAV_RESULT_DENIED

    def _set_interval(self, message_id: int, interval_us: float) -> int:
        """Set a stream's rate: -1 us stops it, 0 is the default rate."""
        if message_id not in self.streams or not math.isfinite(interval_us) or (
                interval_us < 0 and interval_us != -1):
            return MAV.MAV_RESULT_UNSUPPORTED if message_id not in self.streams \
                else MAV.MAV_RESULT_DENIED
        if interval_us == -1:
            rate = 0.0
        elif interval_us == 0:
            rate = DEFAULT_RATES[message_id]
        else:
            rate = 1e6 / interval_us
        stream = self.streams[message_id]
        stream.rate, stream.due = rate, 0.0
        self.emit('interval', message_id=message_id, rate=rate)
        return MAV.MAV_RESULT_ACCEPTED


# ---------------------------------------------------------------------- as a program

def _options_from(args: argparse.Namespace) -> FlightOptions:
    return FlightOptions(
        origin=GeoOrigin(*args.origin), speed=args.speed, climb_rate=args.climb_rate,
        start=tuple(args.start), start_altitude=args.start_altitude,
        position_rate=args.position_rate, mission_current_rate=args.mission_current_rate,
        track_rate=args.track_rate,
        acceptance_radius=None if args.acceptance_radius < 0 else args.acceptance_radius,
        autostart=not args.no_autostart, current_on_upload=args.current_on_upload)


def _option_flags(options: FlightOptions) -> list[str]:
    """Return the program's flags that give ``options`` (the inverse of the parser)."""
    values = asdict(options)
    flags = ['--origin', *(repr(float(v)) for v in values.pop('origin').values()),
             '--start', *(repr(float(v)) for v in values.pop('start'))]
    radius = values.pop('acceptance_radius')
    flags += ['--acceptance-radius', repr(-1.0 if radius is None else float(radius))]
    if not values.pop('autostart'):
        flags.append('--no-autostart')
    for name, value in values.items():
        flags += [f'--{name.replace("_", "-")}', str(value)]
    return flags


def build_parser() -> argparse.ArgumentParser:
    """Return the program's argument parser: one flag per option."""
    defaults = FlightOptions()
    parser = argparse.ArgumentParser(
        prog='python -m igwo_planner.testing.flying_vehicle',
        description='A pymavlink test vehicle (sysid 1, compid 1, PX4 heartbeat) that flies '
                    'the missions uploaded to it and streams its position. Prints one JSON '
                    'event per line: ready, mission, started, position, reached, current, '
                    'paused, resumed, done, interval.')
    link = parser.add_mutually_exclusive_group()
    link.add_argument('--port', type=int, default=0,
                      help='loopback UDP port to listen on (default 0: a free one)')
    link.add_argument('--device', default=None,
                      help='serial device to open instead of UDP (the ground station opens '
                           "the other end of the device's cable)")
    link.add_argument('--pty', action='store_true',
                      help='make a pty cable and serve on one end; the ready event gives the '
                           "other end's path as the connection")
    parser.add_argument('--baud', type=int, default=57600, help='baud rate of --device/--pty')
    parser.add_argument('--origin', type=float, nargs=3, metavar=('LAT', 'LON', 'ALT'),
                        default=(defaults.origin.lat, defaults.origin.lon,
                                 defaults.origin.alt),
                        help='geodetic position (deg, deg, m AMSL) of the map frame origin '
                             '(default: the harness ORIGIN)')
    parser.add_argument('--speed', type=float, default=defaults.speed,
                        help='horizontal speed in m/s (default %(default)s)')
    parser.add_argument('--climb-rate', type=float, default=defaults.climb_rate,
                        help='vertical speed in m/s (default %(default)s)')
    parser.add_argument('--start', type=float, nargs=2, metavar=('X', 'Y'),
                        default=defaults.start,
                        help='start (and return-to-launch) position in map metres')
    parser.add_argument('--start-altitude', type=float, default=defaults.start_altitude,
                        help='start altitude in m above the origin (default %(default)s)')
    parser.add_argument('--position-rate', type=float, default=defaults.position_rate,
                        help='GLOBAL_POSITION_INT per second; 0 (default): none until '
                             'MAV_CMD_SET_MESSAGE_INTERVAL asks for it')
    parser.add_argument('--mission-current-rate', type=float,
                        default=defaults.mission_current_rate,
                        help='MISSION_CURRENT per second besides those sent on a change '
                             '(default %(default)s)')
    parser.add_argument('--track-rate', type=float, default=defaults.track_rate,
                        help="'position' events per second besides those at turns "
                             '(default %(default)s)')
    parser.add_argument('--acceptance-radius', type=float, default=-1.0,
                        help='an item is reached this close (m); negative (default): the '
                             "item's param2")
    parser.add_argument('--no-autostart', action='store_true',
                        help='wait for MAV_CMD_MISSION_START instead of flying a mission as '
                             'soon as it is uploaded')
    parser.add_argument('--current-on-upload', choices=CURRENT_ON_UPLOAD,
                        default=defaults.current_on_upload,
                        help="the current item when a mission arrives: 'keep' its index "
                             "(ArduPilot) or 'reset' it to 0 (PX4-like)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Fly until SIGINT/SIGTERM, printing the events on stdout."""
    args = build_parser().parse_args(argv)
    try:
        options = _options_from(args)
        options.validate()
    except ValueError as exc:
        sys.stderr.write(f'flying_vehicle: {exc}\n')
        return 2
    lock = threading.Lock()

    def print_event(record: dict) -> None:
        with lock:
            sys.stdout.write(json.dumps(record) + '\n')
            sys.stdout.flush()

    def serve(stop: threading.Event) -> int:
        cable = PtyCable().__enter__() if args.pty else None
        device = cable.vehicle_path if cable else args.device
        try:
            vehicle = FlyingVehicle(options, on_event=print_event, port=args.port,
                                    device=device, baud=args.baud)
            with vehicle:
                connection = cable.ground_path if cable else (
                    vehicle.connection if device is None else None)
                print_event({'event': 'ready', 'connection': connection, 'port': vehicle.port,
                             'device': device, 'pid': os.getpid()})
                stop.wait()
            return 0
        finally:
            if cable is not None:
                cable.__exit__(None, None, None)

    return run_until_signalled(serve)


class FlyingVehicleProcess(EventProcess):
    """
    The flying vehicle as a child process, its events in ``log``.

    ``connection`` is what the ground station opens: ``udpout:127.0.0.1:PORT``, or with
    ``pty`` the path of the ground end of the vehicle's own pty cable. With ``device`` the
    vehicle opens that device and ``connection`` is None (the caller holds the other end).
    """

    module = 'igwo_planner.testing.flying_vehicle'
    source = 'flying vehicle'

    def __init__(self, options: FlightOptions | None = None, *, pty: bool = False,
                 device: str | None = None, baud: int = 57600, port: int = 0,
                 log_path: str | Path | None = None, env: dict | None = None) -> None:
        """Check the options now (a bad one fails here, not as a child that exits)."""
        super().__init__(log_path, env)
        self.options = options or FlightOptions()
        self.options.validate()
        self.pty, self.device, self.baud, self.requested_port = pty, device, baud, port
        self.connection: str | None = None

    def arguments(self) -> list[str]:
        """Return the flags of the link and the flight options."""
        if self.pty:
            link = ['--pty']
        elif self.device is not None:
            link = ['--device', self.device]
        else:
            link = ['--port', str(self.requested_port)]
        return [*link, '--baud', str(self.baud), *_option_flags(self.options)]

    def on_ready(self, record: dict) -> None:
        """Take what the ground station opens."""
        self.connection = record['connection']

    def track(self) -> Track:
        """Return the track flown so far."""
        return Track.of(self.events)


if __name__ == '__main__':
    sys.exit(main())
