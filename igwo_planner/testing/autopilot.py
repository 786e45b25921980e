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
import ctypes
import json
import math
import os
from pathlib import Path
import socket
import sys
import threading
import time
from typing import Any, TextIO

from igwo_planner.testing.events import EventProcess, run_until_signalled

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
          home: tuple[float, float, float] | None = None) -> int:
    """Run the MAVSDK autopilot until ``stop`` is set; return an exit code."""
    import mavsdk
    from mavsdk.cmavsdk_loader import _cmavsdk_lib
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
        server = MissionRawServer(instance.server_component())
        if home is not None:  # kept by MAVSDK and sent on request
            telemetry = TelemetryServer(instance.server_component())
            telemetry.publish_home(Position(home[0], home[1], home[2], 0.0))

        def on_mission(result: Any, plan: Any, user_data: Any) -> None:
            items = [_item_dict(item) for item in plan.mission_items]
            emit({'event': 'mission', 'result': result.name, 'count': len(items),
                  'items': items, 'time': time.time()})

        server.subscribe_incoming_mission(on_mission)
        server.subscribe_clear_all(lambda value, user_data: emit({'event': 'clear'}))
        server.subscribe_current_item_changed(
            lambda item, user_data: emit({'event': 'current', 'seq': item.seq}))
        emit({'event': 'ready', 'port': chosen, 'connection': f'udpout:{host}:{chosen}',
              'pid': os.getpid(), 'mavsdk': mavsdk.__version__})
        while not stop.wait(0.1):
            pass
        return 0
    finally:
        instance.destroy()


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
    args = parser.parse_args(argv)

    def run(stop: threading.Event) -> int:
        if args.out is None:
            return serve(args.port, args.host, sys.stdout, args.transfer_timeout,
                         args.verbose, stop, args.home)
        with open(args.out, 'a', encoding='utf-8') as out:
            return serve(args.port, args.host, out, args.transfer_timeout, args.verbose,
                         stop, args.home)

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
                 home: tuple[float, float, float] | None = None) -> None:
        """Remember the options; :meth:`start` launches the process."""
        super().__init__(log_path, env)
        self.transfer_timeout = transfer_timeout
        self.home = home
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


if __name__ == '__main__':
    sys.exit(main())
