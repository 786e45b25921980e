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

A thin rclpy shell over :mod:`igwo_planner.mission.upload`, built like the planner node:
the parameters of :mod:`~igwo_planner.ros.bridge_parameters` (declared and guarded by
:mod:`~igwo_planner.ros.parameter_table`), input rules from
:mod:`~igwo_planner.ros.convert`, the :mod:`~igwo_planner.ros.scheduling` worker thread
and a status of :mod:`~igwo_planner.ros.bridge_diagnostics`, published by
:mod:`~igwo_planner.ros.publishing`. It keeps the latest ``plan`` (nav_msgs/Path) that is
in the map frame, and uploads it as a mission when the service ``upload_mission``
(std_srvs/Trigger) is called, or on every new plan with ``auto_upload``. The answer says
whether the vehicle accepted the mission and, with ``verify``, read it back identical;
``/diagnostics`` reports the last result.

Uploads run on the worker thread, never in an executor callback: the service callback
only queues the job and waits for its result in its own callback group, so the executor
(a MultiThreadedExecutor) keeps taking plans, parameter changes and other calls. The
newest auto-upload plan replaces one still waiting; a running upload always runs to its
end, and a service call waits for it instead of preempting it. Each upload opens the
connection, waits for the vehicle's heartbeat, uploads and verifies, and closes it again,
so a vehicle that restarts between uploads needs nothing special.

A path in another frame than ``map_frame`` is refused (no TF lookup: there is no TF on
PyPI, and a mission must not silently depend on a transform), as are empty paths and
paths with NaN/inf points; the previous plan stays. The geodetic origin (``origin_lat``,
``origin_lon``, ``origin_alt``) has no default: until it is set, uploads are refused rather
than sending waypoints around some default place. SIGINT and SIGTERM cancel a running
upload (the vehicle is told MAV_MISSION_OPERATION_CANCELLED) and exit with code 0.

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
"""

from __future__ import annotations

import logging
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from igwo_planner.fence import build_fence
from igwo_planner.grid import Grid
from igwo_planner.mission.fence_items import fence_to_polygons
from igwo_planner.mission.items import GeoOrigin
from igwo_planner.mission.origin import fetch_origin
from igwo_planner.mission.protocol import LinkConfig, MissionError
from igwo_planner.mission.upload import upload_fence, upload_path
from igwo_planner.ros import bridge_parameters, convert, entry, parameter_table
from igwo_planner.ros.bridge_diagnostics import UploadStatus
from igwo_planner.ros.bridge_parameters import PARAMETERS
from igwo_planner.ros.publishing import publish
from igwo_planner.ros.qos import DIAGNOSTICS_QOS, MAP_QOS, PATH_QOS
from igwo_planner.ros.scheduling import Job, Scheduler
from nav_msgs.msg import OccupancyGrid, Path
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from std_srvs.srv import Trigger

NODE_NAME = 'mission_bridge'
# The names the tests and tools/ import: the plan subscription's QoS is qos.PATH_QOS, as
# the planner publishes it (a volatile subscription also matches a transient-local one).
PLAN_QOS = PATH_QOS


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
    """
    Node ``mission_bridge``: ``plan`` in, a verified mission on the vehicle out.

    The latest plan and map are plain attributes, replaced whole by their callbacks and
    read once per upload; auto uploads carry their plan in the job. A job whose source is
    'upload_fence' uploads the fence alone.
    """

    def __init__(self, **kwargs: Any) -> None:
        """Declare parameters, topics and the service, and start the upload worker."""
        super().__init__(NODE_NAME, **kwargs)
        self._param_values = parameter_table.declare(self, PARAMETERS,
                                                     bridge_parameters.refusal)
        self._plan: np.ndarray | None = None
        self._map: OccupancyGrid | None = None
        self._status = UploadStatus(self.get_fully_qualified_name(),
                                    lambda: str(self._param('connection')))
        self._jobs = Scheduler(self._run, self._on_worker_error, name='mission-upload',
                               preempt=False)
        self._log_handler = _RosLogHandler(self)
        logging.getLogger('igwo_planner.mission').addHandler(self._log_handler)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
        self.create_subscription(Path, 'plan', self._on_plan, PLAN_QOS)
        self.create_subscription(OccupancyGrid, 'map', self._on_map, MAP_QOS)
        self.create_service(Trigger, 'upload_mission', self._on_upload,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.create_service(Trigger, 'upload_fence', self._on_upload_fence,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.create_timer(float(self._param('diagnostics_period')), self._publish_diagnostics)
        self._jobs.start()
        self.get_logger().info(
            f'mission bridge on {self._param("connection")} '
            f'(target {self._param("target_system")}/{self._param("target_component")}, '
            f'autopilot {self._param("autopilot")}, verify {self._param("verify")})')

    def _param(self, name: str) -> Any:
        return self.get_parameter(name).value

    # -- input ----------------------------------------------------------------------------

    def _on_plan(self, msg: Path) -> None:
        try:
            points = convert.plan_points(msg, self._param('map_frame'))
        except convert.MessageError as exc:
            self._status.plan_refused(str(exc))
            self.get_logger().error(f'plan refused: {exc}')
            self._publish_diagnostics()
            return
        self._plan = points
        self._status.plan_received(len(points))
        self.get_logger().info(f'plan with {len(points)} poses received')
        if self._param('auto_upload'):
            self._jobs.submit(points, 'auto_upload')

    def _on_map(self, msg: OccupancyGrid) -> None:
        self._map = msg  # the fence is built from it on the worker, when asked
        self._status.map_received(len(msg.data))

    def _on_upload(self, request: Trigger.Request,
                   response: Trigger.Response) -> Trigger.Response:
        """Hand the upload to the worker and wait for it (this group runs one at a time)."""
        plan = self._plan
        if plan is None:
            response.success = False
            response.message = "no plan received yet on 'plan' (in the map frame)"
            return response
        return self._serve(Job(goal=plan, source='upload_mission', service=True), response)

    def _on_upload_fence(self, request: Trigger.Request,
                         response: Trigger.Response) -> Trigger.Response:
        """Upload the fence of the latest map alone (on the worker, like a mission)."""
        return self._serve(Job(goal=None, source='upload_fence', service=True), response)

    def _serve(self, job: Job, response: Trigger.Response) -> Trigger.Response:
        answer = self._jobs.call(job)
        if answer is None:
            response.success = False
            response.message = ('mission bridge shutting down' if self._shutting_down() else
                                'upload failed unexpectedly (see the log)')
        else:
            response.success, response.message = answer
        return response

    # -- upload worker --------------------------------------------------------------------

    def _origin(self, values: dict[str, Any]) -> tuple[GeoOrigin, str]:
        """Return the map origin and where it came from (the parameters or the vehicle)."""
        source = values['origin_source']
        if source == 'parameters':
            origin = bridge_parameters.parameter_origin(values)
            return origin, (f'lat {origin.lat:.7f} lon {origin.lon:.7f} alt '
                            f'{origin.alt:.2f} m (parameters)')
        fetched = fetch_origin(bridge_parameters.link_config(values), source)
        return fetched.origin, fetched.describe()

    def _upload_fence(self, values: dict[str, Any], origin: GeoOrigin, link: LinkConfig,
                      plan: np.ndarray | None) -> str:
        """
        Build the fence of the latest map and upload it; return the outcome's line.

        ``plan`` is the mission's path, or the latest plan for a fence alone: the
        'free_space' inclusion fences in the free space that holds its start.
        """
        msg = self._map
        if msg is None:
            raise ValueError("no map received yet on 'map' to build the fence from")
        grid = Grid.from_occupancy_grid(**convert.occupancy_grid_args(msg),
                                        **bridge_parameters.grid_options(values))
        fence = build_fence(grid, margin=values['fence_margin'] or None,
                            max_vertices=values['fence_max_vertices'],
                            inclusion=values['fence_inclusion'],
                            start=None if plan is None else tuple(plan[0, :2]))
        result = upload_fence(fence_to_polygons(fence, origin), link, verify=values['verify'],
                              cancel=lambda: self._jobs.stopping)
        self._status.fence_uploaded(fence.vertex_count)
        return (f'{result.message} (1 {fence.kind} inclusion + {len(fence.exclusions)} '
                f'exclusion polygons, '
                f'{fence.area_given_up:.2f} m2 of free area given up)')

    def _run(self, job: Job) -> None:
        """Upload one job (on the worker): fence and/or mission; a service job's answer."""
        started = time.monotonic()
        self._status.upload_started()
        values = self._param_values()
        fence_only = job.source == 'upload_fence'
        where, result, lines = '', None, []
        try:
            origin, where = self._origin(values)
            mission, link = bridge_parameters.configs(values, origin)
            if fence_only or values['fence_on_upload']:
                lines.append(self._upload_fence(
                    values, origin, link, self._plan if fence_only else job.goal))
            if not fence_only:
                result = upload_path(job.goal, mission, link, verify=values['verify'],
                                     cancel=lambda: self._jobs.stopping)
                lines.append(result.message)
        except (MissionError, ValueError) as exc:
            message = f'{"fence " if fence_only else ""}upload failed: {exc}' + (
                f' (origin {where})' if where else '')
            job.response = (False, message)
            self._status.upload_failed(message, time.monotonic() - started, where)
            self.get_logger().error(f'{job.source}: {message}')
        else:
            message = '; '.join(lines) + f' (origin {where})'
            job.response = (True, message)
            self._status.upload_succeeded(result, message, time.monotonic() - started, where)
            self.get_logger().info(f'{job.source}: {message}')
        self._publish_diagnostics()

    def _on_worker_error(self, exc: Exception) -> None:
        self._status.upload_failed(f'internal error: {exc!r}', 0.0)
        self.get_logger().error(f'upload failed unexpectedly: {exc!r}')
        self._publish_diagnostics()

    # -- output, shutdown -------------------------------------------------------------------

    def _shutting_down(self) -> bool:
        return self._jobs.stopping or not self.context.ok()

    def _publish_diagnostics(self) -> None:
        publish(self._diag_pub, self._status.array(self.get_clock().now().to_msg()),
                self.get_logger(), self._shutting_down)

    def destroy_node(self) -> None:
        """Stop the upload worker (a running upload is canceled) before the handles go."""
        self._jobs.stop()
        logging.getLogger('igwo_planner.mission').removeHandler(self._log_handler)
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of `ros2 run igwo_planner mission_bridge`; exits 0 on SIGINT / SIGTERM."""
    entry.run(MissionBridgeNode, NODE_NAME, num_threads=3, args=args)


if __name__ == '__main__':
    main()
