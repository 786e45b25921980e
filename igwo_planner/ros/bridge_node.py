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
from igwo_planner.mission.items import MissionConfig
from igwo_planner.mission.protocol import LinkConfig, MissionError
from igwo_planner.mission.upload import upload_path
from igwo_planner.ros import bridge_parameters, convert, entry
from igwo_planner.ros.bridge_parameters import PARAMETERS
from igwo_planner.ros.qos import DIAGNOSTICS_QOS, PATH_QOS
from nav_msgs.msg import Path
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
    """One upload: the plan's points, and where the caller waits for the outcome."""

    path: np.ndarray
    source: str
    done: threading.Event
    success: bool = False
    message: str = ''
    number: int = 0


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
                      'time_s': 0.0, 'rtt_ms': '', 'refused': ''}
        self._busy = False
        self._auto_number = 0
        self._stop = threading.Event()
        self._jobs: queue.Queue[_Job | None] = queue.Queue()
        self._log_handler = _RosLogHandler(self)
        logging.getLogger('igwo_planner.mission').addHandler(self._log_handler)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
        self.create_subscription(Path, 'plan', self._on_plan, PLAN_QOS)
        self.create_service(Trigger, 'upload_mission', self._on_upload,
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

    def _on_upload(self, request: Trigger.Request,
                   response: Trigger.Response) -> Trigger.Response:
        with self._lock:
            plan = self._plan
        if plan is None:
            response.success = False
            response.message = "no plan received yet on 'plan' (in the map frame)"
            return response
        job = _Job(plan, 'upload_mission', threading.Event())
        self._jobs.put(job)
        while not job.done.wait(0.1):
            if self._stop.is_set() or not rclpy.ok(context=self.context):
                response.success = False
                response.message = 'mission bridge shutting down'
                return response
        response.success, response.message = job.success, job.message
        return response

    # -- upload worker --------------------------------------------------------------------

    def _configs(self) -> tuple[MissionConfig, LinkConfig]:
        """Snapshot the parameters into the library's configs (raise ValueError if bad)."""
        return bridge_parameters.configs({name: self._param(name) for name in PARAMETERS})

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

    def _run(self, job: _Job) -> None:
        started = time.monotonic()
        try:
            mission, link = self._configs()
            result = upload_path(job.path, mission, link, verify=self._param('verify'),
                                 cancel=self._stop.is_set)
        except (MissionError, ValueError) as exc:
            job.success, job.message = False, f'upload failed: {exc}'
            with self._lock:
                self._stats['uploads_failed'] += 1
                self._last.update(level=DiagnosticStatus.ERROR, message=job.message,
                                  time_s=time.monotonic() - started, items=0, rtt_ms='')
            self.get_logger().error(f'{job.source}: {job.message}')
            return
        job.success, job.message = True, result.message
        with self._lock:
            self._stats['uploads_ok'] += 1
            self._last.update(
                level=DiagnosticStatus.OK, message=result.message, items=len(result.items),
                time_s=result.time_s,
                rtt_ms='' if result.rtt_ms is None else f'{result.rtt_ms:.2f}')
        self.get_logger().info(f'{job.source}: {result.message}')

    # -- diagnostics, shutdown ------------------------------------------------------------

    def _publish_diagnostics(self) -> None:
        with self._lock:
            stats, last = dict(self._stats), dict(self._last)
            plan_points = 0 if self._plan is None else len(self._plan)
        level = last['level']
        message = last['message']
        if last['refused'] and level == DiagnosticStatus.OK:
            level, message = DiagnosticStatus.WARN, f'plan refused: {last["refused"]}'
        status = DiagnosticStatus(
            level=level, name=f'{self.get_fully_qualified_name()}: mission upload',
            message=message[:500], hardware_id=str(self._param('connection')))
        values = {'busy': str(self._busy).lower(), 'plan_points': str(plan_points),
                  'last_items': str(last['items']), 'last_time_s': f'{last["time_s"]:.3f}',
                  'rtt_ms': str(last['rtt_ms']), 'last_refused': last['refused'],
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
