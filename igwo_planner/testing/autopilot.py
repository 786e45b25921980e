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
A vehicle-side mission server on MAVSDK 4.x, run as its own process.

MAVSDK (``pip install mavsdk``, the native binding since 4.0, not the gRPC 1.x-3.x API) is
configured as an autopilot, sysid 1 compid 1, listening on a loopback UDP port with
``MissionRawServer(mavsdk.server_component())``. It stores uploaded missions, answers
downloads and MISSION_CLEAR_ALL, and reports each event as one JSON line on stdout (or
``--out FILE``)::

    {"event": "ready", "port": 41234, "connection": "udpout:127.0.0.1:41234", "pid": 123}
    {"event": "mission", "result": "SUCCESS", "count": 3, "items": [{"seq": 0, ...}, ...]}
    {"event": "clear"}
    {"event": "current", "seq": 2}

Item fields are MAVSDK's MissionItem (MISSION_ITEM_INT) fields; NaN is written as null.
With ``--home LAT LON ALT`` a ``TelemetryServer`` publishes that home position: MAVSDK then
answers ``MAV_CMD_REQUEST_MESSAGE`` for ``HOME_POSITION`` (242), with latitude and longitude
exact but the altitude field in the wrong unit (MAVSDK 4.1.0 sends ``ALT`` x 1e-3 where the
message wants millimetres: 489 m arrives as 0 mm; measured). It sends no
``GPS_GLOBAL_ORIGIN``. It stores no fence either (no fence server).
MAVSDK checks neither target_component nor signatures and does not treat seq 0 as home;
those cases are tested with the pymavlink vehicle of :mod:`igwo_planner.testing.vehicle`.

With ``--fly`` (``AutopilotProcess(flight=FlightOptions(...))``) it also flies each mission
it receives (:class:`MavsdkFlight`: the harness's :class:`~igwo_planner.testing.flight.Flight`
told by TelemetryServer, MissionRawServer and MavlinkDirectServer) and prints the flight's
events too: 'position', 'reached', 'started', 'paused', 'resumed', 'done'. What MAVSDK
cannot play there (SET_MESSAGE_INTERVAL, MISSION_START, the 'keep' rule, a heartbeat with a
mode) the pymavlink :mod:`igwo_planner.testing.flying_vehicle` plays.

From Python (tests, bench, demo)::

    from igwo_planner.testing.autopilot import AutopilotProcess

    with AutopilotProcess() as autopilot:          # started on a free port, ready
        ... upload to autopilot.connection ...
        mission = autopilot.wait_for_mission(timeout=5.0)   # list of item dicts

Run directly: ``python -m igwo_planner.testing.autopilot [--port N] [--out FILE]``; SIGINT or
SIGTERM ends it cleanly.
"""

from __future__ import annotations

import argparse
import collections
from collections.abc import Callable
import ctypes
from dataclasses import replace
import json
import math
import os
from pathlib import Path
import socket
import sys
import threading
import time
from typing import Any, TextIO

from igwo_planner.mission.items import MissionItem
from igwo_planner.testing.events import EventProcess, run_until_signalled
from igwo_planner.testing.flight import (
    add_flight_arguments, Flight, flight_flags, flight_options, FlightOptions, Periodic,
    Track)

#: The flight options MAVSDK can play (no MISSION_START, no 'keep', no periodic
#: MISSION_CURRENT).
FLIGHT_FLAGS = ('origin', 'speed', 'climb_rate', 'start', 'start_altitude', 'position_rate',
                'track_rate', 'acceptance_radius')
#: How often (s) a flying autopilot moves and publishes.
FLIGHT_STEP = 0.01
PAUSE_CONTINUE = 193  # MAV_CMD_DO_PAUSE_CONTINUE
_ITEM_FIELDS = ('seq', 'frame', 'command', 'current', 'autocontinue', 'param1', 'param2',
                'param3', 'param4', 'x', 'y', 'z', 'mission_type')


def _free_udp_port(host: str) -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind((host, 0))
        return sock.getsockname()[1]


def _item_dict(item: Any) -> dict:
    out = {}
    for name in _ITEM_FIELDS:
        value = getattr(item, name)
        if isinstance(value, float) and math.isnan(value):
            value = None
        out[name] = value
    return out


def serve(port: int, host: str, out: TextIO, transfer_timeout: float | None,
          verbose: bool, stop: threading.Event,
          home: tuple[float, float, float] | None = None,
          flight: FlightOptions | None = None) -> int:
    """Run the MAVSDK autopilot until ``stop`` is set; return an exit code."""
    import mavsdk
    from mavsdk.cmavsdk_loader import _cmavsdk_lib
    from mavsdk.plugins.mavlink_direct_server import MavlinkDirectServer
    from mavsdk.plugins.mission_raw_server import MissionRawServer
    from mavsdk.plugins.telemetry_server import Position, TelemetryServer

    lock = threading.Lock()

    def emit(record: dict) -> None:
        with lock:
            out.write(json.dumps(record) + '\n')
            out.flush()

    def on_log(level: Any, message: str, file: str | None, line: int) -> bool:
        if verbose or int(level) >= int(mavsdk.LogLevel.WARN):
            sys.stderr.write(f'[mavsdk {level.name}] {message}\n')
        return True

    mavsdk.log_subscribe(on_log)
    config = mavsdk.Configuration.create_with_component_type(mavsdk.ComponentType.AUTOPILOT)
    config.system_id = 1
    config.component_id = 1
    instance = mavsdk.Mavsdk(config)
    try:
        if transfer_timeout is not None:
            # Not wrapped by the Python binding in 4.1; the C function is exported.
            _cmavsdk_lib.mavsdk_set_timeout_s.argtypes = [ctypes.c_void_p, ctypes.c_double]
            _cmavsdk_lib.mavsdk_set_timeout_s.restype = None
            _cmavsdk_lib.mavsdk_set_timeout_s(instance._handle, float(transfer_timeout))
        chosen = None
        for _ in range(20):
            candidate = port or _free_udp_port(host)
            result = instance.add_any_connection(f'udpin://{host}:{candidate}')
            if result == mavsdk.ConnectionResult.SUCCESS:
                chosen = candidate
                break
            if port:
                break
        if chosen is None:
            sys.stderr.write(f'autopilot: cannot listen on udp {host}:{port}\n')
            return 2
        component = instance.server_component()
        server = MissionRawServer(component)
        telemetry = TelemetryServer(component) if home or flight else None
        if home is not None:  # kept by MAVSDK and sent on request
            telemetry.publish_home(Position(home[0], home[1], home[2], 0.0))
        flier = None if flight is None else MavsdkFlight(
            flight, server, telemetry, MavlinkDirectServer(component), emit)

        def on_mission(result: Any, plan: Any, user_data: Any) -> None:
            items = [_item_dict(item) for item in plan.mission_items]
            emit({'event': 'mission', 'result': result.name, 'count': len(items),
                  'items': items, 'time': time.time()})
            if flier is not None and result.name == 'SUCCESS':
                flier.adopt(items)

        def on_clear(value: Any, user_data: Any) -> None:
            emit({'event': 'clear'})
            if flier is not None:
                flier.adopt([])

        def on_current(item: Any, user_data: Any) -> None:
            emit({'event': 'current', 'seq': item.seq})
            if flier is not None:
                flier.current_changed(int(item.seq))

        server.subscribe_incoming_mission(on_mission)
        server.subscribe_clear_all(on_clear)
        server.subscribe_current_item_changed(on_current)
        emit({'event': 'ready', 'port': chosen, 'connection': f'udpout:{host}:{chosen}',
              'pid': os.getpid(), 'mavsdk': mavsdk.__version__})
        while not stop.wait(0.1 if flier is None else FLIGHT_STEP):
            if flier is not None:
                flier.step(time.monotonic())
        return 0
    finally:
        instance.destroy()


def _truncates_to_nearest(value: float, scale: float) -> float:
    """
    Return what makes MAVSDK's ``int(value * scale)`` the nearest integer, not the lower one.

    TelemetryServer converts with a C cast, which truncates: a latitude would lose up to
    1e-7 degrees (1.1 cm). Half a unit away from zero makes the truncation a rounding.
    """
    nearest = round(value * scale)
    return (nearest + math.copysign(0.5, nearest)) / scale


class MavsdkFlight:
    """
    A :class:`~igwo_planner.testing.flight.Flight` told by MAVSDK's server plugins.

    What MAVSDK 4.1 plays, and how (read from its sources and measured):

    - TelemetryServer sends GLOBAL_POSITION_INT only when ``publish_position`` is called,
      so the position is published at ``position_rate`` Hz while flying and holding.
      SET_MESSAGE_INTERVAL is acknowledged (ACCEPTED) but changes nothing: its periodic
      sending is commented out in telemetry_server_impl.cpp. Worse, interval -1 for a
      message whose interval was never set kills the process (the handler dereferences
      the end iterator; measured): never send it to this autopilot. REQUEST_MESSAGE is
      answered only for HOME_POSITION (GLOBAL_POSITION_INT: no answer, no ACK).
    - MissionRawServer: ``set_current_item_complete`` sends MISSION_ITEM_REACHED and then
      MISSION_CURRENT (seq + 1; the count at the end); MISSION_CURRENT carries no total or
      mission state and is sent only on change. An upload resets the current item to 0 (the
      'reset' rule; the options' ``current_on_upload`` is ignored); MISSION_SET_CURRENT is
      answered with MISSION_CURRENT and reported here, out-of-range with a STATUSTEXT.
    - MavlinkDirectServer's ``subscribe_command`` takes MAV_CMD_DO_PAUSE_CONTINUE, which no
      plugin handles (unhandled commands get no ACK at all); the COMMAND_ACK is sent here.
    - Not played: MISSION_START (no handler: it flies every mission at once), a heartbeat
      with a mode (MAVSDK's is type 0, autopilot generic, no mode), the 'keep' rule,
      GLOBAL_POSITION_INT on request. The pymavlink
      :class:`~igwo_planner.testing.flying_vehicle.FlyingVehicle` plays all of those.

    Each set_current_item_complete makes MAVSDK report the new current item back through
    ``current_changed``; those echoes are expected in order and only other changes (the
    ground station's) move the flight.
    """

    def __init__(self, options: FlightOptions, server: Any, telemetry: Any, direct: Any,
                 emit: Callable[[dict], None]) -> None:
        """Take the plugins; subscribe to DO_PAUSE_CONTINUE."""
        from mavsdk.plugins.mavlink_direct_server import MavlinkMessage
        from mavsdk.plugins.telemetry_server import Heading, Position, VelocityNed

        self._message, self._position = MavlinkMessage, (Position, VelocityNed, Heading)
        self.options = replace(options, current_on_upload='reset', autostart=True)
        self.server, self.telemetry, self.direct, self.emit = server, telemetry, direct, emit
        self.boot = time.monotonic()
        self.lock = threading.Lock()
        self.flight = Flight(self.options, self._on_report, self.boot)
        self._echoes: collections.deque[int] = collections.deque()
        self._samples = Periodic(self.options.track_rate)
        self._publish = Periodic(self.options.position_rate)
        direct.subscribe_command(PAUSE_CONTINUE, self._on_pause_continue)

    def _on_report(self, kind: str, at: float, **fields: Any) -> None:
        if kind in ('current', 'mission'):
            return  # MAVSDK's own 'current' and 'mission' events say these
        self.emit({'event': kind, 't': at - self.boot, 'time': time.time(), **fields})
        if kind == 'reached':
            self._echoes.append(min(fields['seq'] + 1, len(self.flight.mission) - 1))
            self.server.set_current_item_complete()

    def adopt(self, items: list[dict]) -> None:
        """Fly a mission MAVSDK received (it has set the current item to 0)."""
        with self.lock:
            if items:
                self._echoes.append(0)
            self.flight.adopt([MissionItem.from_dict(item) for item in items],
                              time.monotonic())

    def current_changed(self, seq: int) -> None:
        """Follow a current item that the ground station set, not one this flight set."""
        with self.lock:
            if self._echoes and self._echoes[0] == seq:
                self._echoes.popleft()
                return
            self.flight.jump(seq, time.monotonic())

    def step(self, now: float) -> None:
        """Fly on; take a track sample and publish the position when they are due."""
        with self.lock:
            flight = self.flight
            flight.advance(now)
            if self._samples.due(now):
                flight.sample()
            if not self._publish.due(now):
                return
            lat, lon = flight.geodetic()
            east, north, up = flight.velocity
            position, velocity, heading = self._position
            self.telemetry.publish_position(
                position(_truncates_to_nearest(lat, 1e7), _truncates_to_nearest(lon, 1e7),
                         _truncates_to_nearest(self.options.origin.alt + flight.alt, 1e3),
                         _truncates_to_nearest(flight.alt, 1e3)),
                velocity(_truncates_to_nearest(north, 1e2), _truncates_to_nearest(east, 1e2),
                         _truncates_to_nearest(-up, 1e2)),
                heading(_truncates_to_nearest(flight.heading, 1e2) % 360.0))

    def _on_pause_continue(self, message: Any, user_data: Any) -> None:
        fields = json.loads(message.fields_json)
        action = int(fields.get('param1', -1))
        with self.lock:
            now = time.monotonic()
            if action == 0:
                self.flight.pause(now)
                result = 0  # MAV_RESULT_ACCEPTED
            else:
                result = 0 if action == 1 and self.flight.resume(now) else 2  # 2: DENIED
        self.direct.send_message(self._message(
            message_name='COMMAND_ACK', system_id=1, component_id=1,
            target_system_id=message.system_id, target_component_id=message.component_id,
            fields_json=json.dumps({
                'command': PAUSE_CONTINUE, 'result': result, 'progress': 0,
                'result_param2': 0, 'target_system': message.system_id,
                'target_component': message.component_id})))


def main(argv: list[str] | None = None) -> int:
    """Parse the arguments and serve until SIGINT/SIGTERM."""
    parser = argparse.ArgumentParser(
        description='MAVSDK 4.x autopilot (sysid 1, compid 1) with a MissionRawServer on '
                    'a loopback UDP port; prints JSON lines: ready, mission, clear, current.')
    parser.add_argument('--port', type=int, default=0,
                        help='UDP port to listen on (default 0: pick a free one)')
    parser.add_argument('--host', default='127.0.0.1', help='address to listen on')
    parser.add_argument('--out', type=Path, default=None,
                        help='append the JSON lines to this file instead of stdout')
    parser.add_argument('--transfer-timeout', type=float, default=None,
                        help="MAVSDK's mission transfer timeout in seconds (MAVSDK default "
                             '0.5; the MAVLink spec recommends 0.25 for items)')
    parser.add_argument('--home', type=float, nargs=3, default=None,
                        metavar=('LAT', 'LON', 'ALT'),
                        help='publish this home position (degrees, degrees, metres AMSL)')
    parser.add_argument('--verbose', action='store_true', help="print all of MAVSDK's log")
    parser.add_argument('--fly', action='store_true',
                        help='fly the received missions (TelemetryServer position, '
                             'MissionRawServer progress, DO_PAUSE_CONTINUE) with the flags '
                             'below; prints the flight events too (position, reached, '
                             'started, paused, resumed, done)')
    add_flight_arguments(parser.add_argument_group('flight (with --fly)'), FLIGHT_FLAGS)
    args = parser.parse_args(argv)
    flight = flight_options(args) if args.fly else None
    try:
        if flight is not None:
            flight.validate()
    except ValueError as exc:
        sys.stderr.write(f'autopilot: {exc}\n')
        return 2

    def run(stop: threading.Event) -> int:
        if args.out is None:
            return serve(args.port, args.host, sys.stdout, args.transfer_timeout,
                         args.verbose, stop, args.home, flight)
        with open(args.out, 'a', encoding='utf-8') as out:
            return serve(args.port, args.host, out, args.transfer_timeout, args.verbose,
                         stop, args.home, flight)

    return run_until_signalled(run)


class AutopilotProcess(EventProcess):
    """
    The autopilot above as a child process, with its JSON events collected.

    ``connection`` is the pymavlink connection string for a ground station
    (``udpout:127.0.0.1:PORT``); starting, waiting for events and stopping are
    :class:`~igwo_planner.testing.events.EventProcess`'s.
    """

    module = 'igwo_planner.testing.autopilot'
    source = 'MAVSDK autopilot'

    def __init__(self, transfer_timeout: float | None = None, port: int = 0,
                 log_path: str | Path | None = None, env: dict | None = None,
                 home: tuple[float, float, float] | None = None,
                 flight: FlightOptions | None = None) -> None:
        """Remember the options (``flight``: fly the missions so); :meth:`start` launches."""
        super().__init__(log_path, env)
        self.transfer_timeout = transfer_timeout
        self.home = home
        self.flight = flight
        if flight is not None:
            flight.validate()
        self.requested_port = port
        self.port: int | None = None

    @property
    def connection(self) -> str:
        """Return the pymavlink connection string that reaches the autopilot."""
        if self.port is None:
            raise RuntimeError('autopilot not started')
        return f'udpout:127.0.0.1:{self.port}'

    def arguments(self) -> list[str]:
        """Return the flags of the options given."""
        cmd = ['--port', str(self.requested_port)]
        if self.transfer_timeout is not None:
            cmd += ['--transfer-timeout', str(self.transfer_timeout)]
        if self.home is not None:
            cmd += ['--home', *(repr(float(v)) for v in self.home)]
        if self.flight is not None:
            cmd += ['--fly', *flight_flags(self.flight, FLIGHT_FLAGS)]
        return cmd

    def on_ready(self, record: dict) -> None:
        """Take the port it listens on."""
        self.port = int(record['port'])

    def wait_for_mission(self, timeout: float = 10.0, successful: bool = True) -> list[dict]:
        """Return the items of the next mission received (only SUCCESS ones by default)."""
        record = self.wait_event(
            'mission', timeout,
            (lambda r: r.get('result') == 'SUCCESS') if successful else None)
        return record['items']

    def missions(self) -> list[dict]:
        """Return every 'mission' event so far."""
        return self.log.of('mission')

    def track(self) -> Track:
        """Return the track flown so far (with ``flight``)."""
        return Track.of(self.events)


if __name__ == '__main__':
    sys.exit(main())
