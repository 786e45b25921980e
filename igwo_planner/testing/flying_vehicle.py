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

The :class:`~igwo_planner.testing.vehicle.FakeVehicle` mission server flying a
:class:`~igwo_planner.testing.flight.Flight` (straight lines at a set speed in the map
frame, the geodesy of mission/items.py), and saying about it all that an autopilot says,
which the MAVSDK autopilot of :mod:`igwo_planner.testing.autopilot` cannot all say:

- GLOBAL_POSITION_INT at ``position_rate`` Hz; 0 streams nothing until
  MAV_CMD_SET_MESSAGE_INTERVAL asks for it (interval -1 stops it, 0 is the default rate),
  as ArduPilot without stream rates does; a HEARTBEAT at 5 Hz in PX4's auto modes
  (mission; loiter when paused or done; ready when idle), armed while in a mission.
- MISSION_CURRENT (seq, total, mission state) at ``mission_current_rate`` Hz and on every
  change, MISSION_ITEM_REACHED as it passes each item.
- It starts flying when a mission is uploaded (``autostart``) or on MAV_CMD_MISSION_START
  and holds at the last item; a mission uploaded in flight keeps or resets the current
  index (``current_on_upload``), so a bridge's rule can be tested on both.
- MISSION_SET_CURRENT and MAV_CMD_DO_SET_MISSION_CURRENT jump to an item;
  MAV_CMD_DO_PAUSE_CONTINUE holds the position (param1 0) and continues (1);
  MAV_CMD_REQUEST_MESSAGE sends one GLOBAL_POSITION_INT or MISSION_CURRENT;
  MAV_CMD_GET_MESSAGE_INTERVAL answers MESSAGE_INTERVAL. Every COMMAND_LONG / COMMAND_INT
  gets a COMMAND_ACK (UNSUPPORTED for the others).

Its events (:class:`~igwo_planner.testing.events.EventLog`) are the flight's reports plus
'interval'; :meth:`FlyingVehicle.track` is the flown track, on which a test asserts with
:meth:`~igwo_planner.testing.flight.Track.enters` that it never entered a region.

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
import json
import math
import os
from pathlib import Path
import queue
import sys
import threading
import time
from typing import Any

from igwo_planner.testing.events import EventLog, EventProcess, run_until_signalled
from igwo_planner.testing.flight import (
    add_flight_arguments, Flight, flight_flags, flight_options, FlightOptions, Periodic,
    Track)
from igwo_planner.testing.pty_cable import PtyCable
from igwo_planner.testing.vehicle import FakeVehicle, MAV

#: Rates (Hz) that SET_MESSAGE_INTERVAL's "0 = default interval" gives each stream.
DEFAULT_RATES = {MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5.0,
                 MAV.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0}
# PX4's custom mode: main mode << 16 | sub mode << 24 (px4_custom_mode.h).
_PX4_AUTO = 4
_PX4_SUB_MODE = {'idle': 1, 'flying': 4, 'paused': 3, 'done': 3}  # ready, mission, loiter
_MISSION_STATE = {'none': MAV.MISSION_STATE_NO_MISSION,
                  'idle': MAV.MISSION_STATE_NOT_STARTED, 'flying': MAV.MISSION_STATE_ACTIVE,
                  'paused': MAV.MISSION_STATE_PAUSED, 'done': MAV.MISSION_STATE_COMPLETE}
#: The flight's reports after which MISSION_CURRENT is sent at once.
_CURRENT_CHANGES = frozenset({'current', 'done', 'paused', 'resumed', 'mission'})


class FlyingVehicle(FakeVehicle):
    """
    The mission server of FakeVehicle, flying what it stores (see the module's docstring).

    ``link`` are FakeVehicle's options (``port``, ``device``, ``baud``, ``key``...).
    ``on_event`` is called with every event besides its going to ``log``. ``flight`` is
    the serving thread's; another thread reads the events, or glances at ``state``,
    ``current``, ``x`` and ``y`` (each read alone is whole; two reads may straddle a move).
    """

    def __init__(self, options: FlightOptions | None = None,
                 on_event: Callable[[dict], None] | None = None, **link: Any) -> None:
        """Check the options and bind the link; fly on enter."""
        self.options = options or FlightOptions()
        self.options.validate()
        super().__init__(**link)
        self.log = EventLog('flying vehicle')
        self.on_event = on_event
        self._boot = time.monotonic()
        self.flight = Flight(self.options, self._on_report, self._boot)
        self._flown = self.mission
        self.streams = {MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: Periodic(
                            self.options.position_rate),
                        MAV.MAVLINK_MSG_ID_MISSION_CURRENT: Periodic(
                            self.options.mission_current_rate)}
        self._samples = Periodic(self.options.track_rate)
        self._calls: queue.SimpleQueue = queue.SimpleQueue()

    def __enter__(self) -> FlyingVehicle:
        """Start serving and flying."""
        self._boot = self.flight.moved = self.flight.position_time = time.monotonic()
        super().__enter__()
        return self

    def track(self) -> Track:
        """Return the track flown so far."""
        return Track.of(self.log.events)

    @property
    def state(self) -> str:
        """Return the flight state: 'idle', 'flying', 'paused' or 'done'."""
        return self.flight.state

    @property
    def current(self) -> int:
        """Return the current item."""
        return self.flight.current

    @property
    def x(self) -> float:
        """Return the vehicle's east coordinate in the map frame, metres."""
        return self.flight.x

    @property
    def y(self) -> float:
        """Return the vehicle's north coordinate in the map frame, metres."""
        return self.flight.y

    def _on_report(self, kind: str, at: float, **fields: Any) -> None:
        """Record what the flight did and tell the ground station what it must hear."""
        record = {'event': kind, 't': at - self._boot, 'time': time.time(), **fields}
        self.log.append(record)
        if self.on_event is not None:
            self.on_event(record)
        if kind == 'reached':
            self.conn.mav.mission_item_reached_send(fields['seq'])
        if kind in _CURRENT_CHANGES:
            self.send_current()

    # ------------------------------------------------------------------ serving loop

    def call_soon(self, call: Callable[[FlyingVehicle], None]) -> None:
        """
        Have the serving thread run ``call(vehicle)`` before its next move.

        The one safe way for a test to act on the vehicle itself while it flies (the link
        and the flight belong to the serving thread): stop a stream
        (``v.streams[33].set_rate(0)``), send what an autopilot would not (a position of
        another system: ``v.send_as(2, v.send_position)``), or move the vehicle at once.
        """
        self._calls.put(call)

    def send_as(self, system: int, send: Callable[[], None]) -> None:
        """Run ``send()`` with the link's messages coming from ``system`` (serving thread)."""
        mav = self.conn.mav
        own, mav.srcSystem = mav.srcSystem, system
        try:
            send()
        finally:
            mav.srcSystem = own

    def tick(self, now: float) -> None:
        """Run the calls asked for, move, then send the heartbeat and the streams due."""
        while not self._calls.empty():
            self._calls.get()(self)
        super().tick(now)
        self.flight.advance(now)
        if self._samples.due(now):
            self.flight.sample()
        if self.streams[MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT].due(now):
            self.send_position()
        if self.streams[MAV.MAVLINK_MSG_ID_MISSION_CURRENT].due(now):
            self.send_current()

    def send_heartbeat(self) -> None:
        """Send HEARTBEAT in PX4's auto mode of the flight state, armed while in a mission."""
        state = self.flight.state
        airborne = state in ('flying', 'paused')
        base = MAV.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if airborne:
            base |= MAV.MAV_MODE_FLAG_SAFETY_ARMED | MAV.MAV_MODE_FLAG_AUTO_ENABLED
        custom = _PX4_AUTO << 16 | _PX4_SUB_MODE[state] << 24
        self.conn.mav.heartbeat_send(
            MAV.MAV_TYPE_QUADROTOR, self.autopilot_type, base, custom,
            MAV.MAV_STATE_ACTIVE if airborne else MAV.MAV_STATE_STANDBY)

    def send_position(self) -> None:
        """Send GLOBAL_POSITION_INT: WGS84 of the map position, NED velocity, heading."""
        flight = self.flight
        lat, lon = flight.geodetic()
        east, north, up = flight.velocity
        self.conn.mav.global_position_int_send(
            int((time.monotonic() - self._boot) * 1000) & 0xFFFFFFFF,
            round(lat * 1e7), round(lon * 1e7),
            round((self.options.origin.alt + flight.alt) * 1000), round(flight.alt * 1000),
            round(north * 100), round(east * 100), round(-up * 100),
            round(flight.heading * 100) % 36000)

    def send_current(self) -> None:
        """Send MISSION_CURRENT: the current item, the count and the mission's state."""
        flight = self.flight
        self.conn.mav.mission_current_send(
            flight.current, len(flight.mission), _MISSION_STATE[flight.mission_state()],
            0 if flight.state == 'idle' else 1)

    # ------------------------------------------------------------------ commands

    def handle(self, msg: Any) -> None:
        """Answer one message from the ground station; fly a mission that changed."""
        kind, now = msg.get_type(), time.monotonic()
        if kind == 'MISSION_SET_CURRENT':
            if not self.flight.jump(int(msg.seq), now):
                self.send_current()  # the spec's answer to a bad seq: the unchanged current
        elif kind in ('COMMAND_LONG', 'COMMAND_INT'):
            if msg.target_system in (0, 1):
                self.command(msg, now)
        else:
            super().handle(msg)
        if self.mission is not self._flown:
            self._flown = self.mission
            self.flight.adopt(self.mission, now)

    def command(self, msg: Any, now: float) -> None:
        """Carry out a COMMAND_LONG or COMMAND_INT and acknowledge it."""
        command, wanted = int(msg.command), int(msg.param1)
        flight, result = self.flight, MAV.MAV_RESULT_ACCEPTED
        if command == MAV.MAV_CMD_DO_PAUSE_CONTINUE:
            result = self._pause_continue(wanted, now)
        elif command == MAV.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = self._set_interval(wanted, msg.param2)
        elif command == MAV.MAV_CMD_GET_MESSAGE_INTERVAL and wanted in self.streams:
            rate = self.streams[wanted].rate
            self.conn.mav.message_interval_send(wanted, round(1e6 / rate) if rate > 0 else -1)
        elif command == MAV.MAV_CMD_REQUEST_MESSAGE and wanted in self.streams:
            if wanted == MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
                self.send_position()
            else:
                self.send_current()
        elif command == MAV.MAV_CMD_MISSION_START:
            if not flight.start(wanted, now):
                result = MAV.MAV_RESULT_DENIED
        elif command == MAV.MAV_CMD_DO_SET_MISSION_CURRENT:
            if not flight.jump(wanted, now):
                result = MAV.MAV_RESULT_DENIED
        else:
            result = MAV.MAV_RESULT_UNSUPPORTED
        self.conn.mav.command_ack_send(command, result, 0, 0, msg.get_srcSystem(),
                                       msg.get_srcComponent())

    def _pause_continue(self, action: int, now: float) -> int:
        """Hold (0) or continue (1) the mission; DENIED to continue what is not paused."""
        if action == 0:
            self.flight.pause(now)
            return MAV.MAV_RESULT_ACCEPTED
        if action == 1 and self.flight.resume(now):
            return MAV.MAV_RESULT_ACCEPTED
        return MAV.MAV_RESULT_DENIED

    def _set_interval(self, message_id: int, interval_us: float) -> int:
        """Set a stream's rate: -1 us stops it, 0 is the default rate."""
        if message_id not in self.streams:
            return MAV.MAV_RESULT_UNSUPPORTED
        if not math.isfinite(interval_us) or (interval_us < 0 and interval_us != -1):
            return MAV.MAV_RESULT_DENIED
        if interval_us == -1:
            rate = 0.0
        elif interval_us == 0:
            rate = DEFAULT_RATES[message_id]
        else:
            rate = 1e6 / interval_us
        self.streams[message_id].set_rate(rate)
        self._on_report('interval', time.monotonic(), message_id=message_id, rate=rate)
        return MAV.MAV_RESULT_ACCEPTED


# ---------------------------------------------------------------------- as a program

def build_parser() -> argparse.ArgumentParser:
    """Return the program's argument parser: one flag per option."""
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
    add_flight_arguments(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Fly until SIGINT/SIGTERM, printing the events on stdout."""
    args = build_parser().parse_args(argv)
    try:
        options = flight_options(args)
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
        return [*link, '--baud', str(self.baud), *flight_flags(self.options)]

    def on_ready(self, record: dict) -> None:
        """Take what the ground station opens."""
        self.connection = record['connection']

    def track(self) -> Track:
        """Return the track flown so far."""
        return Track.of(self.events)


if __name__ == '__main__':
    sys.exit(main())
