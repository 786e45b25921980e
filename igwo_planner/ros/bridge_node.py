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
The MAVLink mission bridge node: `ros2 run igwo_planner mission_bridge` (``mission_bridge``).

A thin rclpy shell over :mod:`igwo_planner.mission`. It keeps the latest ``plan``
(nav_msgs/Path) that is in the map frame, and uploads it as a mission when the service
``upload_mission`` (std_srvs/Trigger) is called, or on every new plan with ``auto_upload``.
The answer says whether the vehicle accepted the mission and, with ``verify``, read it
back identical; ``/diagnostics`` reports the last result.

Uploads run on one worker thread, never in an executor callback: the service callback only
queues the job and waits for its result in its own callback group, so the executor
(a MultiThreadedExecutor) keeps taking plans, parameter changes and other calls. Each
upload opens the connection, waits for the vehicle's heartbeat, uploads and verifies, and
closes it again, so a vehicle that restarts between uploads needs nothing special.

The fence. The node also keeps the latest ``map`` (nav_msgs/OccupancyGrid). The service
``upload_fence`` (std_srvs/Trigger) builds the map's geofence (:mod:`igwo_planner.fence`,
with the planner's ``occupied_threshold``, ``unknown_is_occupied`` and
``inflation_radius``, which the bridge's parameters of the same names must repeat) and
uploads it as ``MAV_MISSION_TYPE_FENCE``, read back item by item; with ``fence_on_upload``
every mission upload sends the fence first (a failed fence fails the upload). The mission
and the fence are separate transfers and never overwrite each other.

The origin. ``origin_source`` 'parameters' (default) uses ``origin_lat``/``_lon``/``_alt``;
'gps_global_origin' or 'home_position' asks the vehicle before each upload
(:mod:`igwo_planner.mission.origin`); no answer fails the upload, never a default. The
origin in use and its source are in the log line, the Trigger response and /diagnostics.

A path in another frame than ``map_frame`` is refused (no TF lookup: there is no TF on
PyPI, and a mission must not silently depend on a transform), as are empty paths and
paths with NaN/inf points; the previous plan stays. The geodetic origin (``origin_lat``,
``origin_lon``, ``origin_alt``) has no default: until it is set, uploads are refused rather
than sending waypoints around some default place. SIGINT and SIGTERM cancel a running
upload (the vehicle is told MAV_MISSION_OPERATION_CANCELLED) and exit with code 0.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
import logging
import queue
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from igwo_planner.fence import build_fence
from igwo_planner.grid import Grid
from igwo_planner.mission.fence_items import fence_to_polygons
from igwo_planner.mission.items import GeoOrigin
from igwo_planner.mission.origin import fetch_origin
from igwo_planner.mission.protocol import LinkConfig, MissionError
from igwo_planner.mission.upload import upload_fence, upload_path
from igwo_planner.ros import bridge_parameters, convert, entry
from igwo_planner.ros.bridge_parameters import PARAMETERS
from igwo_planner.ros.qos import DIAGNOSTICS_QOS, MAP_QOS, PATH_QOS
from nav_msgs.msg import OccupancyGrid, Path
import numpy as np
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

NODE_NAME = 'mission_bridge'
# The name the tests and tools/ import: the plan subscription's QoS is qos.PATH_QOS, as
# the planner publishes it (a volatile subscription also matches a transient-local one).
PLAN_QOS = PATH_QOS


@dataclass
class _Job:
    """One upload (a mission, or the fence alone), and where the caller waits for it."""

    path: np.ndarray | None
    source: str
    done: threading.Event
    success: bool = False
    message: str = ''
    number: int = 0
    kind: str = 'mission'


class _RosLogHandler(logging.Handler):
    """Forward the mission library's log records (restarts, ...) to the node's logger."""

    def __init__(self, node: Node) -> None:
        super().__init__(logging.INFO)
        self._logger = node.get_logger()

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        if record.levelno >= logging.ERROR:
            self._logger.error(text)
        elif record.levelno >= logging.WARNING:
            self._logger.warning(text)
        else:
            self._logger.info(text)


class MissionBridgeNode(Node):
    """Node ``mission_bridge``: ``plan`` in, a verified mission on the vehicle out."""

    def __init__(self, **kwargs: Any) -> None:
        """Declare parameters, topics and the service, and start the upload worker."""
        super().__init__(NODE_NAME, **kwargs)
        for name, (default, _, _) in PARAMETERS.items():
            self.declare_parameter(name, default, bridge_parameters.descriptor(name))
        for name in PARAMETERS:
            problem = bridge_parameters.refusal(name, self.get_parameter(name).value)
            if problem:
                raise ValueError(f'parameter {name}: {problem}')
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._lock = threading.Lock()
        self._plan: np.ndarray | None = None
        self._plan_stamp = 0.0
        self._stats = {'plans_received': 0, 'plans_refused': 0, 'uploads_ok': 0,
                       'uploads_failed': 0}
        self._last = {'level': DiagnosticStatus.OK, 'message': 'no upload yet', 'items': 0,
                      'time_s': 0.0, 'rtt_ms': '', 'refused': '', 'origin': '',
                      'fence_vertices': 0}
        self._map: OccupancyGrid | None = None
        self._busy = False
        self._auto_number = 0
        self._stop = threading.Event()
        self._jobs: queue.Queue[_Job | None] = queue.Queue()
        self._log_handler = _RosLogHandler(self)
        logging.getLogger('igwo_planner.mission').addHandler(self._log_handler)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
        self.create_subscription(Path, 'plan', self._on_plan, PLAN_QOS)
        self.create_subscription(OccupancyGrid, 'map', self._on_map, MAP_QOS)
        self.create_service(Trigger, 'upload_mission', self._on_upload,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.create_service(Trigger, 'upload_fence', self._on_upload_fence,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.create_timer(float(self.get_parameter('diagnostics_period').value),
                          self._publish_diagnostics)
        self._worker = threading.Thread(target=self._work, name='mission-upload', daemon=True)
        self._worker.start()
        self.get_logger().info(
            f'mission bridge on {self._param("connection")} '
            f'(target {self._param("target_system")}/{self._param("target_component")}, '
            f'autopilot {self._param("autopilot")}, verify {self._param("verify")})')

    def _param(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        for param in params:
            if param.name in PARAMETERS:
                problem = bridge_parameters.refusal(param.name, param.value)
                if problem:
                    return SetParametersResult(successful=False, reason=problem)
        return SetParametersResult(successful=True)

    # -- input ----------------------------------------------------------------------------

    def _refuse(self, reason: str) -> None:
        with self._lock:
            self._stats['plans_refused'] += 1
            self._last['refused'] = reason
        self.get_logger().error(f'plan refused: {reason}')
        self._publish_diagnostics()

    def _on_plan(self, msg: Path) -> None:
        frame = msg.header.frame_id
        expected = self._param('map_frame')
        if frame != expected:
            self._refuse(f"frame_id '{frame}' is not the map frame '{expected}' (no TF lookup)")
            return
        if not msg.poses:
            self._refuse('the path has no poses')
            return
        points = convert.path_to_array(msg)
        if not np.all(np.isfinite(points)):
            self._refuse('the path has NaN or infinite coordinates')
            return
        with self._lock:
            self._plan = points
            self._plan_stamp = time.time()
            self._stats['plans_received'] += 1
            self._last['refused'] = ''
        self.get_logger().info(f'plan with {len(points)} poses received')
        if self._param('auto_upload'):
            with self._lock:
                self._auto_number += 1
                number = self._auto_number
            self._jobs.put(_Job(points, 'auto_upload', threading.Event(), number=number))

    def _on_map(self, msg: OccupancyGrid) -> None:
        with self._lock:  # the fence is built from it in the worker, when asked
            self._map = msg

    def _on_upload(self, request: Trigger.Request,
                   response: Trigger.Response) -> Trigger.Response:
        with self._lock:
            plan = self._plan
        if plan is None:
            response.success = False
            response.message = "no plan received yet on 'plan' (in the map frame)"
            return response
        return self._serve(_Job(plan, 'upload_mission', threading.Event()), response)

    def _on_upload_fence(self, request: Trigger.Request,
                         response: Trigger.Response) -> Trigger.Response:
        return self._serve(_Job(None, 'upload_fence', threading.Event(), kind='fence'),
                           response)

    def _serve(self, job: _Job, response: Trigger.Response) -> Trigger.Response:
        """Queue a job for the worker and answer with its outcome."""
        self._jobs.put(job)
        while not job.done.wait(0.1):
            if self._stop.is_set() or not rclpy.ok(context=self.context):
                response.success = False
                response.message = 'mission bridge shutting down'
                return response
        response.success, response.message = job.success, job.message
        return response

    # -- upload worker --------------------------------------------------------------------

    def _work(self) -> None:
        while not self._stop.is_set():
            try:
                job = self._jobs.get(timeout=0.2)
            except queue.Empty:
                continue
            if job is None:
                return
            with self._lock:
                superseded = job.number and job.number < self._auto_number
            if superseded:  # a newer plan came while this one waited: upload that one only
                job.message = 'superseded by a newer plan'
                job.done.set()
                continue
            self._busy = True
            try:
                self._run(job)
            finally:
                self._busy = False
                job.done.set()
                self._publish_diagnostics()

    def _origin(self, values: dict[str, Any]) -> tuple[GeoOrigin, str]:
        """Return the map origin and where it came from (the parameters or the vehicle)."""
        source = values['origin_source']
        if source == 'parameters':
            origin = bridge_parameters.parameter_origin(values)
            return origin, (f'lat {origin.lat:.7f} lon {origin.lon:.7f} alt '
                            f'{origin.alt:.2f} m (parameters)')
        fetched = fetch_origin(bridge_parameters.link_config(values), source)
        return fetched.origin, fetched.describe()

    def _upload_fence(self, values: dict[str, Any], origin: GeoOrigin,
                      link: LinkConfig) -> str:
        """Build the fence of the latest map and upload it; return the outcome's line."""
        with self._lock:
            msg = self._map
        if msg is None:
            raise ValueError("no map received yet on 'map' to build the fence from")
        grid = Grid.from_occupancy_grid(**convert.occupancy_grid_args(msg),
                                        **bridge_parameters.grid_options(values))
        fence = build_fence(grid, margin=values['fence_margin'] or None,
                            max_vertices=values['fence_max_vertices'])
        result = upload_fence(fence_to_polygons(fence, origin), link, verify=values['verify'],
                              cancel=self._stop.is_set)
        with self._lock:
            self._last['fence_vertices'] = fence.vertex_count
        return (f'{result.message} (1 inclusion + {len(fence.exclusions)} exclusion polygons, '
                f'{fence.area_given_up:.2f} m2 of free area given up)')

    def _run(self, job: _Job) -> None:
        started = time.monotonic()
        where = ''
        try:
            values = {name: self._param(name) for name in PARAMETERS}
            origin, where = self._origin(values)
            mission, link = bridge_parameters.configs(values, origin)
            lines = []
            if job.kind == 'fence' or values['fence_on_upload']:
                lines.append(self._upload_fence(values, origin, link))
            result = None
            if job.kind == 'mission':
                result = upload_path(job.path, mission, link, verify=values['verify'],
                                     cancel=self._stop.is_set)
                lines.append(result.message)
        except (MissionError, ValueError) as exc:
            job.success = False
            job.message = f'{job.kind} upload failed: {exc}' + (
                f' (origin {where})' if where else '')
            with self._lock:
                self._stats['uploads_failed'] += 1
                self._last.update(level=DiagnosticStatus.ERROR, message=job.message,
                                  time_s=time.monotonic() - started, items=0, rtt_ms='',
                                  origin=where)
            self.get_logger().error(f'{job.source}: {job.message}')
            return
        job.success, job.message = True, '; '.join(lines) + f' (origin {where})'
        with self._lock:
            self._stats['uploads_ok'] += 1
            self._last.update(
                level=DiagnosticStatus.OK, message=job.message, origin=where,
                items=0 if result is None else len(result.items),
                time_s=time.monotonic() - started,
                rtt_ms='' if result is None or result.rtt_ms is None else
                f'{result.rtt_ms:.2f}')
        self.get_logger().info(f'{job.source}: {job.message}')

    # -- diagnostics, shutdown ------------------------------------------------------------

    def _publish_diagnostics(self) -> None:
        with self._lock:
            stats, last = dict(self._stats), dict(self._last)
            plan_points = 0 if self._plan is None else len(self._plan)
            map_cells = 0 if self._map is None else len(self._map.data)
        level = last['level']
        message = last['message']
        if last['refused'] and level == DiagnosticStatus.OK:
            level, message = DiagnosticStatus.WARN, f'plan refused: {last["refused"]}'
        status = DiagnosticStatus(
            level=level, name=f'{self.get_fully_qualified_name()}: mission upload',
            message=message[:500], hardware_id=str(self._param('connection')))
        values = {'busy': str(self._busy).lower(), 'plan_points': str(plan_points),
                  'map_cells': str(map_cells),
                  'last_items': str(last['items']), 'last_time_s': f'{last["time_s"]:.3f}',
                  'rtt_ms': str(last['rtt_ms']), 'last_refused': last['refused'],
                  'origin': last['origin'], 'origin_source': str(self._param('origin_source')),
                  'fence_vertices': str(last['fence_vertices']),
                  **{key: str(value) for key, value in stats.items()}}
        status.values = [KeyValue(key=key, value=value) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        with contextlib.suppress(Exception):  # the context may be shutting down
            self._diag_pub.publish(array)

    def stop(self) -> None:
        """Cancel a running upload and stop the worker (bounded wait)."""
        self._stop.set()
        self._jobs.put(None)
        self._worker.join(timeout=5.0)
        logging.getLogger('igwo_planner.mission').removeHandler(self._log_handler)

    def destroy_node(self) -> None:
        """Stop the upload worker (a running upload is canceled) before the handles go."""
        self.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of `ros2 run igwo_planner mission_bridge`; exits 0 on SIGINT / SIGTERM."""
    entry.run(MissionBridgeNode, NODE_NAME, num_threads=3, args=args)


if __name__ == '__main__':
    main()
