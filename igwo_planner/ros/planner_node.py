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
The planner node: `ros2 run igwo_planner planner` (node name ``igwo_planner``).

A thin shell over :func:`igwo_planner.planning.plan`: it declares the parameters of
:mod:`~igwo_planner.ros.parameters`, converts messages with :mod:`~igwo_planner.ros.convert`,
keeps the latest map as a :class:`~igwo_planner.ros.map_snapshot.MapSnapshot` and the latest
start, hands goals and ``make_plan`` requests to the :mod:`~igwo_planner.ros.scheduling`
worker thread (newest goal wins, service requests always answered), and publishes what a
plan produced, reported as in :mod:`~igwo_planner.ros.diagnostics`. No plan runs inside an
executor callback, so the executor (a MultiThreadedExecutor) keeps serving the service,
parameter changes and new goals while a plan runs.

Topics, the service, parameters and QoS are listed in the README; the QoS choices are
explained in :mod:`~igwo_planner.ros.qos`.
"""

from __future__ import annotations

from collections.abc import Callable
import functools
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from igwo_planner.grid import InvalidMapError
from igwo_planner.ros import convert, entry, parameter_table, parameters
from igwo_planner.ros.diagnostics import Status
from igwo_planner.ros.map_snapshot import MapSnapshot
from igwo_planner.ros.parameters import PARAMETERS
from igwo_planner.ros.publishing import publish
from igwo_planner.ros.qos import (
    DIAGNOSTICS_QOS, MAP_QOS, ODOM_QOS, PATH_QOS, POSE_QOS, publisher_events,
    subscription_events)
from igwo_planner.ros.request import attempt, Outcome, Start, throttled, warm_up
from igwo_planner.ros.scheduling import Job, Scheduler
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from nav_msgs.srv import GetPlan
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter

DIAGNOSTICS_PERIOD = 1.0  # s, the diagnostic_updater default


def _guarded(callback: Callable[..., None]) -> Callable[..., None]:
    """
    Keep an input callback's unexpected exception from stopping the executor.

    The expected refusals (malformed map, bad pose) are handled inside each callback; this
    is the last line of defence against a bug, which would otherwise end the process.
    """
    @functools.wraps(callback)
    def guarded(self: PlannerNode, *args: Any) -> None:
        try:
            callback(self, *args)
        except Exception as exc:  # the node must outlive any single message
            self._refuse(f'{callback.__name__}: unexpected error, message ignored: {exc!r}')
    return guarded


class PlannerNode(Node):
    """
    ROS 2 front end of the IGWO planner; see the module docstring.

    The latest map, start and odom are plain attributes, each replaced whole by one
    callback and read once per plan by the worker. Whoever stores one calls the scheduler
    after storing it, which is what :meth:`Scheduler.park` relies on.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('igwo_planner', **kwargs)
        self._param_values = parameter_table.declare(self, PARAMETERS, parameters.refusal)
        self.add_post_set_parameters_callback(self._after_set_parameters)

        self._jobs = Scheduler(self._run, self._on_worker_error, name='igwo_planner_worker')
        self._map: MapSnapshot | None = None
        self._start: Start | None = None
        self._odom: Start | None = None
        self._odom_reported = -DIAGNOSTICS_PERIOD  # monotonic time odom was last refused
        self._status = Status(self.get_fully_qualified_name())

        log = self.get_logger()
        inputs = MutuallyExclusiveCallbackGroup()
        map_group = MutuallyExclusiveCallbackGroup()  # building a big grid never delays goals
        self._plan_pub = self.create_publisher(
            Path, 'plan', PATH_QOS, event_callbacks=publisher_events(log, 'plan'))
        self._progress_pub = self.create_publisher(
            Path, 'plan_progress', PATH_QOS,
            event_callbacks=publisher_events(log, 'plan_progress'))
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
        for msg_type, topic, callback, group in (
                (OccupancyGrid, 'map', self._on_map, map_group),
                (PoseStamped, 'goal_pose', self._on_goal, inputs),
                (PoseStamped, 'start_pose', self._on_start_pose, inputs),
                (PoseWithCovarianceStamped, 'initialpose', self._on_initialpose, inputs)):
            self.create_subscription(
                msg_type, topic, callback, MAP_QOS if topic == 'map' else POSE_QOS,
                callback_group=group, event_callbacks=subscription_events(log, topic))
        self.create_subscription(Odometry, 'odom', self._on_odom, ODOM_QOS, callback_group=inputs)
        self.create_service(GetPlan, 'make_plan', self._on_make_plan,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics, callback_group=inputs)

        self._jobs.background('warm_up', self._warm_up)  # the first job the worker runs
        self._jobs.start()
        log.info(
            f"ready: map '{self.resolve_topic_name('map')}', goals "
            f"'{self.resolve_topic_name('goal_pose')}', plans "
            f"'{self.resolve_topic_name('plan')}', service "
            f"'{self.resolve_service_name('make_plan')}'")

    # ---------------------------------------------------------------- parameters

    def _after_set_parameters(self, params: list[Parameter]) -> None:
        changes = ', '.join(f'{p.name}={p.value}' for p in params)
        self.get_logger().info(f'parameters changed: {changes} (applies to the next plan)')

    # ---------------------------------------------------------------- inputs

    @_guarded
    def _on_map(self, msg: OccupancyGrid) -> None:
        """
        Accept a new map after checking it; a refused map leaves the previous one.

        A map identical to the current one (map_server re-publishing, a costmap at a fixed
        rate) changes nothing: the snapshot, its Grid and with it the core's per-grid
        caches are kept, and nothing is re-planned.
        """
        try:
            args = convert.occupancy_grid_args(msg)
        except convert.MessageError as exc:
            self._refuse(f'map refused: {exc}')
            return
        frame_id = msg.header.frame_id or 'map'
        if self._map is not None and self._map.same(args, frame_id):
            return
        params = self._param_values()
        try:
            self._map = MapSnapshot(args, frame_id, parameters.grid_options(params))
        except InvalidMapError as exc:
            self._refuse(f'map refused: {exc}')
            return
        snapshot = self._map
        self._jobs.background('prepare', lambda: self._prepare(snapshot))
        replan = self._jobs.replan('replan', always=params['replan_on_map_update'])
        self.get_logger().info(f'map received: {self._map.description}' + (
            '; re-planning the current goal' if replan else ''))
        self._set_status(DiagnosticStatus.OK, 'map received')

    @_guarded
    def _on_goal(self, msg: PoseStamped) -> None:
        try:
            convert.pose_to_xy(msg.pose, 'goal')
            self._check_frame(msg.header.frame_id, 'goal')
        except convert.MessageError as exc:
            self._refuse(f'goal refused: {exc}')
            return
        self._jobs.submit(msg, 'goal_pose')

    def _set_start(self, pose: Any, frame_id: str, source: str) -> None:
        try:
            xy = convert.pose_to_xy(pose, 'start')
            self._check_frame(frame_id, 'start')
        except convert.MessageError as exc:
            self._refuse(f'start refused ({source}): {exc}')
            return
        self._start = Start(xy, frame_id, source)
        self._jobs.wake_waiting()
        self.get_logger().info(f'start set from {source}: ({xy[0]:.2f}, {xy[1]:.2f})')

    @_guarded
    def _on_start_pose(self, msg: PoseStamped) -> None:
        self._set_start(msg.pose, msg.header.frame_id, 'start_pose')

    @_guarded
    def _on_initialpose(self, msg: PoseWithCovarianceStamped) -> None:
        self._set_start(msg.pose.pose, msg.header.frame_id, 'initialpose')

    @_guarded
    def _on_odom(self, msg: Odometry) -> None:
        """
        Keep the latest odom pose; a refused one (NaN, another frame) leaves the previous.

        A refusal is reported only with use_odom_start (otherwise odom is no input of this
        node, and a UAV stack publishing it in its own frame is no error). Odometry is a
        stream, so the log line is throttled and /diagnostics is published at once at most
        once per DIAGNOSTICS_PERIOD; the status itself is ERROR after every refused pose.
        """
        try:
            xy = convert.pose_to_xy(msg.pose.pose, 'odom')
            self._check_frame(msg.header.frame_id, 'odom')
        except convert.MessageError as exc:
            if self.get_parameter('use_odom_start').value:
                why = f'odom ignored: {exc}'
                self.get_logger().error(why, throttle_duration_sec=5.0)
                now = time.monotonic()
                publish = now - self._odom_reported >= DIAGNOSTICS_PERIOD
                if publish:
                    self._odom_reported = now
                self._set_status(DiagnosticStatus.ERROR, why, publish=publish)
            return
        self._odom = Start(xy, msg.header.frame_id, 'odom')
        if self.get_parameter('use_odom_start').value:
            self._jobs.wake_waiting()

    def _check_frame(self, frame_id: str, what: str) -> None:
        snapshot = self._map
        if snapshot is not None:
            convert.check_frame(frame_id, snapshot.frame_id, what)

    def _on_make_plan(self, request: GetPlan.Request,
                      response: GetPlan.Response) -> GetPlan.Response:
        """Hand the request to the worker and wait for it (this group runs one at a time)."""
        try:
            answer = self._jobs.call(Job(
                goal=request.goal, source='make_plan', service=True, start=request.start,
                tolerance=float(request.tolerance)))
            if answer is not None:
                response.plan = answer
        except Exception as exc:  # answer (empty) rather than end the process
            self._refuse(f'make_plan: unexpected error: {exc!r}')
        return response

    # ---------------------------------------------------------------- worker

    def _topic_start(self, params: dict[str, Any]) -> Start | None:
        return self._odom if params['use_odom_start'] else self._start

    def _run(self, job: Job) -> None:
        """Plan one job on the current map snapshot (on the scheduler's worker thread)."""
        params = self._param_values()
        snapshot, start = self._map, self._topic_start(params)
        frame = snapshot.frame_id if snapshot is not None else ''

        def publish_progress(path: np.ndarray) -> None:
            self._safe_publish(self._progress_pub, convert.path_msg(
                path, frame, self.get_clock().now().to_msg(), job.goal.pose.orientation))
        canceled = functools.partial(self._jobs.canceled, job)
        outcome = attempt(
            job.goal, job.start if job.service else start, job.tolerance, snapshot, params,
            canceled, throttled(publish_progress, params['progress_period'], canceled))
        if job.service or not outcome.waiting:
            self._finish(job, outcome, frame)
            return
        self._jobs.park(job, lambda: self._map is not None
                        and self._topic_start(params) is not None)
        if not self._shutting_down():
            self.get_logger().warn(f'goal kept until it can be planned: {outcome.message}')
        self._set_status(DiagnosticStatus.WARN, outcome.message)

    def _warm_up(self) -> None:
        """Compile the planning kernels (on the worker, before any plan): see warm_up()."""
        began = time.monotonic()
        warm_up()
        if not self._shutting_down():
            self.get_logger().info(
                f'planning kernels ready in {(time.monotonic() - began) * 1e3:.0f} ms')

    def _prepare(self, snapshot: MapSnapshot) -> None:
        """Build a new map's per-map caches (on the worker), unless it was replaced already."""
        if snapshot is self._map:
            snapshot.prepare(parameters.grid_options(self._param_values()))

    def _finish(self, job: Job, outcome: Outcome, frame: str) -> None:
        """Publish (or answer) the result, log one line and update diagnostics."""
        msg = convert.path_msg(outcome.path if outcome.found else np.empty((0, 2)), frame,
                               self.get_clock().now().to_msg(), job.goal.pose.orientation)

        def deliver() -> bool:
            if job.service:
                job.response = msg  # the path found, or an empty one
                return False
            return outcome.found and self._safe_publish(self._plan_pub, msg)
        current, published = self._jobs.if_current(job, deliver)
        if self._shutting_down():
            return  # a plan canceled by shutdown: no log line (rosout is gone already)
        line = outcome.log_line(job.source, time.monotonic() - job.received, current)
        # One call per severity: rclpy refuses one call site logging at several severities.
        if outcome.feasible or outcome.canceled:
            self.get_logger().info(line)
        elif outcome.input_error:
            self.get_logger().error(line)
        else:
            self.get_logger().warn(line)
        if not outcome.canceled:
            self._status.plan_finished(outcome, job.source, published, self._map_text())
            self._publish_diagnostics()

    def _on_worker_error(self, exc: Exception) -> None:
        if not self._shutting_down():
            self.get_logger().error(f'plan failed unexpectedly: {exc!r}')
            self._set_status(DiagnosticStatus.ERROR, f'internal error: {exc!r}')

    # ---------------------------------------------------------------- output

    def _shutting_down(self) -> bool:
        return self._jobs.stopping or not self.context.ok()

    def _safe_publish(self, publisher: Any, msg: Any) -> bool:
        """Publish unless shutting down, logging a failure (see :mod:`.publishing`)."""
        return publish(publisher, msg, self.get_logger(), self._shutting_down)

    def _map_text(self) -> str:
        snapshot = self._map
        return snapshot.description if snapshot is not None else 'none'

    def _refuse(self, why: str) -> None:
        self.get_logger().error(why)
        self._set_status(DiagnosticStatus.ERROR, why)

    def _set_status(self, level: int, message: str, publish: bool = True) -> None:
        self._status.update(level, message, self._map_text())
        if publish:
            self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        self._safe_publish(self._diag_pub, self._status.array(self.get_clock().now().to_msg()))

    def destroy_node(self) -> None:
        """Stop the worker (the running plan is canceled) before the handles go away."""
        self._jobs.stop()
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of `ros2 run igwo_planner planner`; exits cleanly on SIGINT / SIGTERM."""
    entry.run(PlannerNode, 'igwo_planner', num_threads=4, args=args)


if __name__ == '__main__':
    main()
