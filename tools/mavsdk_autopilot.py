#!/usr/bin/env python3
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
MAVSDK checks neither target_component nor signatures and does not treat seq 0 as home;
those cases are tested with pymavlink vehicles instead.

From Python (tests, bench, demo)::

    with start_autopilot() as autopilot:           # AutopilotProcess
        ... upload to autopilot.connection ...
        mission = autopilot.wait_for_mission(timeout=5.0)   # list of item dicts

Run directly: ``python tools/mavsdk_autopilot.py [--port N] [--out FILE]``; SIGINT or
SIGTERM ends it cleanly.
"""

import argparse
from collections.abc import Callable
import contextlib
import ctypes
import json
import math
import os
from pathlib import Path
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from typing import Any, TextIO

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
          verbose: bool, stop: threading.Event) -> int:
    """Run the MAVSDK autopilot until ``stop`` is set; return an exit code."""
    import mavsdk
    from mavsdk.cmavsdk_loader import _cmavsdk_lib
    from mavsdk.plugins.mission_raw_server import MissionRawServer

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
            sys.stderr.write(f'mavsdk_autopilot: cannot listen on udp {host}:{port}\n')
            return 2
        server = MissionRawServer(instance.server_component())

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
    parser.add_argument('--verbose', action='store_true', help="print all of MAVSDK's log")
    args = parser.parse_args(argv)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    if args.out is None:
        return serve(args.port, args.host, sys.stdout, args.transfer_timeout, args.verbose,
                     stop)
    with open(args.out, 'a', encoding='utf-8') as out:
        return serve(args.port, args.host, out, args.transfer_timeout, args.verbose, stop)


class AutopilotProcess:
    """
    The autopilot above as a child process, with its JSON events collected.

    ``connection`` is the pymavlink connection string for a ground station
    (``udpout:127.0.0.1:PORT``). ``stop()`` (also on leaving ``with``) sends SIGTERM and
    kills after ``grace`` seconds; it is safe to call more than once.
    """

    SCRIPT = Path(__file__).resolve()

    def __init__(self, transfer_timeout: float | None = None, port: int = 0,
                 log_path: str | Path | None = None, env: dict | None = None) -> None:
        """Remember the options; :meth:`start` launches the process."""
        self.transfer_timeout = transfer_timeout
        self.requested_port = port
        self.log_path = Path(log_path) if log_path else None
        self.env = env
        self.process: subprocess.Popen | None = None
        self.port: int | None = None
        self.events: list[dict] = []
        self._queue: queue.Queue = queue.Queue()
        self._reader: threading.Thread | None = None
        self._stderr = None

    @property
    def connection(self) -> str:
        """Return the pymavlink connection string that reaches the autopilot."""
        if self.port is None:
            raise RuntimeError('autopilot not started')
        return f'udpout:127.0.0.1:{self.port}'

    def start(self, timeout: float = 15.0) -> 'AutopilotProcess':
        """Launch and wait for the 'ready' line; raise RuntimeError if it does not come."""
        cmd = [sys.executable, str(self.SCRIPT), '--port', str(self.requested_port)]
        if self.transfer_timeout is not None:
            cmd += ['--transfer-timeout', str(self.transfer_timeout)]
        if self.log_path is not None:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            self._stderr = open(self.log_path, 'a', encoding='utf-8')  # noqa: SIM115
        self.process = subprocess.Popen(
            cmd, stdout=subprocess.PIPE, stderr=self._stderr or subprocess.DEVNULL, text=True,
            env=self.env, start_new_session=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        try:
            ready = self.wait_event('ready', timeout=timeout)
        except TimeoutError:
            self.stop()
            raise RuntimeError('MAVSDK autopilot did not start') from None
        self.port = int(ready['port'])
        return self

    def _read(self) -> None:
        assert self.process is not None and self.process.stdout is not None
        for line in self.process.stdout:
            line = line.strip()
            if not line.startswith('{'):
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                continue
            self.events.append(record)
            self._queue.put(record)
        self._queue.put({'event': 'exit'})

    def wait_event(self, kind: str, timeout: float = 10.0,
                   predicate: Callable[[dict], bool] | None = None) -> dict:
        """Return the next event of ``kind`` (after those already taken); TimeoutError if none."""
        deadline = time.monotonic() + timeout
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError(f'no {kind!r} event from the autopilot in {timeout} s')
            try:
                record = self._queue.get(timeout=remaining)
            except queue.Empty:
                continue
            if record.get('event') == 'exit':
                self._queue.put(record)
                raise TimeoutError(f'autopilot exited before a {kind!r} event')
            if record.get('event') == kind and (predicate is None or predicate(record)):
                return record

    def wait_for_mission(self, timeout: float = 10.0, successful: bool = True) -> list[dict]:
        """Return the items of the next mission received (only SUCCESS ones by default)."""
        record = self.wait_event(
            'mission', timeout,
            (lambda r: r.get('result') == 'SUCCESS') if successful else None)
        return record['items']

    def missions(self) -> list[dict]:
        """Return every 'mission' event so far."""
        return [e for e in self.events if e.get('event') == 'mission']

    def alive(self) -> bool:
        """Whether the process is running."""
        return self.process is not None and self.process.poll() is None

    def kill(self) -> None:
        """SIGKILL the process group at once (a crash, for fault tests)."""
        if self.alive():
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(timeout=5)

    def stop(self, grace: float = 3.0) -> int | None:
        """SIGTERM, then SIGKILL after ``grace`` s; return the exit code."""
        if self.process is None:
            return None
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, signal.SIGTERM)
                self.process.wait(timeout=grace)
            except (subprocess.TimeoutExpired, ProcessLookupError):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=5)
        if self._reader is not None:
            self._reader.join(timeout=2)
        if self.process.stdout is not None:
            self.process.stdout.close()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
        return self.process.returncode

    def __enter__(self) -> 'AutopilotProcess':
        """Start unless started."""
        return self if self.process is not None else self.start()

    def __exit__(self, *exc: object) -> None:
        """Stop."""
        self.stop()


def start_autopilot(transfer_timeout: float | None = None, log_path: str | Path | None = None,
                    timeout: float = 15.0, env: dict | None = None) -> AutopilotProcess:
    """
    Start a MAVSDK autopilot process on a free loopback port and return it, ready.

    Use its ``connection`` for the bridge (parameter ``connection`` of ``mission_bridge``),
    ``wait_for_mission()`` for what it received, and ``stop()`` (or ``with``) at the end.
    """
    return AutopilotProcess(transfer_timeout=transfer_timeout, log_path=log_path,
                            env=env).start(timeout=timeout)


def bridge_executable() -> list[str]:
    """
    Return the command that starts the installed ``mission_bridge`` node.

    As test/conftest.py's ``executable``: ``$IGWO_PREFIX/lib/igwo_planner/mission_bridge``
    (what ``ros2 run`` runs) with IGWO_PREFIX set, else the venv's console script, else
    ``python -m igwo_planner.ros.bridge_node``.
    """
    prefix = os.environ.get('IGWO_PREFIX')
    path = (Path(prefix) / 'lib' / 'igwo_planner' / 'mission_bridge' if prefix
            else Path(sys.prefix) / 'bin' / 'mission_bridge')
    if path.exists():
        return [str(path)]
    return [sys.executable, '-m', 'igwo_planner.ros.bridge_node']


class BridgeProcess:
    """
    A ``mission_bridge`` node process with parameters given as ``-p name:=value``.

    ``stop()`` sends SIGINT (as Ctrl-C / ``ros2 launch`` do) and returns the exit code,
    killing the process after ``grace`` s.
    """

    def __init__(self, params: dict[str, Any], env: dict | None = None,
                 log_path: str | Path | None = None, command: list[str] | None = None) -> None:
        """Start the node now."""
        args = [*(command or bridge_executable()), '--ros-args']
        for name, value in params.items():
            text = str(value).lower() if isinstance(value, bool) else str(value)
            args += ['-p', f'{name}:={text}']
        self.log_path = Path(log_path) if log_path else None
        self._log = open(self.log_path, 'wb') if self.log_path else None  # noqa: SIM115
        self.process = subprocess.Popen(
            args, stdout=self._log or subprocess.DEVNULL, stderr=subprocess.STDOUT, env=env,
            start_new_session=True)

    def alive(self) -> bool:
        """Whether the node is running."""
        return self.process.poll() is None

    def log(self) -> str:
        """Return what the node printed so far (with ``log_path``)."""
        return self.log_path.read_text(errors='replace') if self.log_path else ''

    def stop(self, sig: int = signal.SIGINT, grace: float = 10.0) -> int:
        """Signal the node, wait, kill after ``grace`` s; return the exit code."""
        if self.process.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                self.process.send_signal(sig)
            try:
                self.process.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=5)
        if self._log is not None:
            self._log.close()
            self._log = None
        return self.process.returncode


#: PX4 SITL's default home, the origin the demo uses for its map frame.
DEMO_ORIGIN = (47.397742, 8.545594, 488.0)


def run_mission_demo(path_xy: Any, origin: tuple[float, float, float] = DEMO_ORIGIN,
                     altitude: float = 10.0, frame_id: str = 'map', env: dict | None = None,
                     log_dir: str | Path | None = None, timeout: float = 30.0,
                     params: dict[str, Any] | None = None) -> dict:
    """
    Send a map-frame path through ``mission_bridge`` to a MAVSDK autopilot; report the outcome.

    Starts the autopilot (this module) and the installed ``mission_bridge`` node pointed at
    it, publishes the path as nav_msgs/Path on ``plan`` (reliable, volatile, depth 1, as the
    planner does), calls ``upload_mission`` and converts what the autopilot received back to
    map metres. Both processes are stopped before returning, whatever happened. The ROS
    side uses a private rclpy context, so a caller's context is left alone.

    Returns a dict: ``success`` and ``message`` (the service's answer, e.g. "mission of 12
    items accepted and read back identical ..."), ``received`` (the autopilot's items),
    ``waypoints`` (k, 2) map metres, ``max_error_m`` (largest distance of a received
    waypoint from the nearest point of ``path_xy``), ``bridge_exit`` (0 on a clean exit).
    """
    import numpy as np

    from igwo_planner.mission.items import GeoOrigin, items_to_path, MissionItem
    from nav_msgs.msg import Path as PathMsg
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_srvs.srv import Trigger

    from igwo_planner.ros import convert
    from igwo_planner.ros.bridge_node import PLAN_QOS

    points = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    log_dir = Path(log_dir) if log_dir else None
    if log_dir:
        log_dir.mkdir(parents=True, exist_ok=True)
    deadline = time.monotonic() + timeout
    autopilot = AutopilotProcess(log_path=log_dir / 'autopilot.log' if log_dir else None,
                                 env=env)
    bridge = None
    context = Context()
    outcome: dict = {'success': False, 'message': '', 'received': [], 'bridge_exit': None,
                     'waypoints': np.zeros((0, 2)), 'max_error_m': math.inf}
    try:
        autopilot.start()
        bridge = BridgeProcess(
            {'connection': autopilot.connection, 'origin_lat': float(origin[0]),
             'origin_lon': float(origin[1]), 'origin_alt': float(origin[2]),
             'altitude': float(altitude), 'map_frame': frame_id, **(params or {})},
            env=env, log_path=log_dir / 'mission_bridge.log' if log_dir else None)
        rclpy.init(context=context)
        node = Node('mission_demo_client', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        publisher = node.create_publisher(PathMsg, 'plan', PLAN_QOS)
        client = node.create_client(Trigger, 'upload_mission')
        msg = convert.path_msg(points, frame_id, node.get_clock().now().to_msg())
        while not (publisher.get_subscription_count() and client.service_is_ready()):
            if time.monotonic() > deadline or not bridge.alive():
                raise RuntimeError('mission_bridge did not come up')
            executor.spin_once(timeout_sec=0.05)
        response = None
        while time.monotonic() < deadline:
            msg.header.stamp = node.get_clock().now().to_msg()
            publisher.publish(msg)
            future = client.call_async(Trigger.Request())
            executor.spin_until_future_complete(future, max(0.1, deadline - time.monotonic()))
            response = future.result()
            if response is None or 'no plan received yet' not in response.message:
                break
            time.sleep(0.1)  # the plan is still on its way: publish again
        if response is None:
            raise RuntimeError('upload_mission did not answer')
        outcome['success'], outcome['message'] = bool(response.success), response.message
        if response.success:
            received = autopilot.wait_for_mission(max(0.1, deadline - time.monotonic()))
            outcome['received'] = received
            items = [MissionItem.from_dict(item) for item in received]
            autopilot_kind = (params or {}).get('autopilot', 'px4')
            waypoints = items_to_path(items, GeoOrigin(*origin), autopilot_kind)
            outcome['waypoints'] = waypoints
            if len(waypoints):
                dist = np.linalg.norm(waypoints[:, None, :] - points[None], axis=2)
                outcome['max_error_m'] = float(dist.min(axis=1).max())
        node.destroy_node()
        executor.shutdown()
    except (RuntimeError, TimeoutError) as exc:
        outcome['message'] = outcome['message'] or str(exc)
        outcome['success'] = False
    finally:
        context.try_shutdown()
        if bridge is not None:
            outcome['bridge_exit'] = bridge.stop()
        autopilot.stop()
    return outcome


if __name__ == '__main__':
    sys.exit(main())
