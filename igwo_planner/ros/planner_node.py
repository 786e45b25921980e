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
:mod:`~igwo_planner.ros.parameters`, takes its inputs through
:class:`~igwo_planner.ros.inputs.PlannerInputs` (the latest map as a
:class:`~igwo_planner.ros.map_snapshot.MapSnapshot`, the latest start), hands goals,
``make_plan`` requests and the Nav2 action goals of :mod:`~igwo_planner.ros.nav2_actions`
to the :mod:`~igwo_planner.ros.scheduling` worker thread (newest goal wins, service
requests and action goals always answered), and publishes what a plan produced, reported
as in :mod:`~igwo_planner.ros.diagnostics`. No plan runs inside an executor callback, so
the executor (a MultiThreadedExecutor) keeps serving the services, cancel requests,
parameter changes and new goals while a plan runs.

:class:`PlannerBase` is the node's body; :class:`PlannerNode` puts it on a plain rclpy
Node (the default), :class:`~igwo_planner.ros.lifecycle.ManagedPlannerNode` on a
LifecycleNode (``managed:=true``), which plans only while active.

Topics, the service, parameters and QoS are listed in the README; the QoS choices are
explained in :mod:`~igwo_planner.ros.qos`.
"""

from __future__ import annotations

import functools
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from igwo_planner.ros import convert, entry, parameter_table, parameters
from igwo_planner.ros.diagnostics import Status
from igwo_planner.ros.inputs import DIAGNOSTICS_PERIOD, PlannerInputs
from igwo_planner.ros.map_snapshot import MapSnapshot
from igwo_planner.ros.nav2_actions import Nav2Server
from igwo_planner.ros.parameters import PARAMETERS
from igwo_planner.ros.publishing import publish
from igwo_planner.ros.qos import (
    DIAGNOSTICS_QOS, MAP_QOS, ODOM_QOS, PATH_QOS, POSE_QOS, publisher_events,
    subscription_events)
from igwo_planner.ros.request import attempt, Outcome, Start, throttled
from igwo_planner.ros.scheduling import Job, Scheduler
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from nav_msgs.srv import GetPlan
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter

NODE_NAME = 'igwo_planner'
# Executor threads: make_plan and each running or preempted action goal block one while
# they wait for the worker; the rest serve inputs, cancel requests and the lifecycle.
EXECUTOR_THREADS = 8


class PlannerBase(PlannerInputs):
    """
    ROS 2 front end of the IGWO planner, mixed into an rclpy node class; see the module.

    The latest map, start and odom (stored by :class:`~.inputs.PlannerInputs`) are read
    once per plan by the worker. ``active`` is False while a managed node is not in the
    lifecycle's active state: then nothing is planned.
    """

    def __init__(self, active: bool = True, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        #: every parameter's current value, by name (read once per plan)
        self.param_values = parameter_table.declare(self, PARAMETERS, parameters.refusal)
        self.add_post_set_parameters_callback(self._after_set_parameters)

        self.active = active
        self.jobs = Scheduler(self._run, self._on_worker_error, name='igwo_planner_worker')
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
        self.nav2 = Nav2Server(self)

        self.jobs.start()
        log.info(
            f"ready: map '{self.resolve_topic_name('map')}', goals "
            f"'{self.resolve_topic_name('goal_pose')}', plans "
            f"'{self.resolve_topic_name('plan')}', service "
            f"'{self.resolve_service_name('make_plan')}', actions "
            f"'{self.resolve_topic_name('compute_path_to_pose')}' and "
            f"'{self.resolve_topic_name('compute_path_through_poses')}'"
            + ('' if active else ' (managed: inactive until activated)'))

    # ---------------------------------------------------------------- parameters

    def _after_set_parameters(self, params: list[Parameter]) -> None:
        changes = ', '.join(f'{p.name}={p.value}' for p in params)
        self.get_logger().info(f'parameters changed: {changes} (applies to the next plan)')

    def _on_make_plan(self, request: GetPlan.Request,
                      response: GetPlan.Response) -> GetPlan.Response:
        """Hand the request to the worker and wait for it (this group runs one at a time)."""
        try:
            answer = self.jobs.call(Job(
                goal=request.goal, source='make_plan', service=True, start=request.start,
                tolerance=float(request.tolerance)))
            if answer is not None:
                response.plan = answer
        except Exception as exc:  # answer (empty) rather than end the process
            self._refuse(f'make_plan: unexpected error: {exc!r}')
        return response

    # ---------------------------------------------------------------- worker

    @property
    def snapshot(self) -> MapSnapshot | None:
        """Return the current map (None before the first one); a plan reads it once."""
        return self._map

    def tracked_start(self, params: dict[str, Any]) -> Start | None:
        """Return the start the node tracks: odom with use_odom_start, else start_pose."""
        return self._odom if params['use_odom_start'] else self._start

    def inactive(self) -> Outcome | None:
        """Return the refusal of a request while the node is not active, else None."""
        if self.active:
            return None
        return Outcome('INACTIVE', 'the planner is not active: configure and activate it '
                       f"through '{self.get_fully_qualified_name()}/change_state'")

    def plan_leg(self, job: Job, goal: PoseStamped, start: Start | PoseStamped | None,
                 snapshot: MapSnapshot | None, params: dict[str, Any]) -> Outcome:
        """Plan `goal` from `start` for `job`: canceled with it, progress on plan_progress."""
        frame = snapshot.frame_id if snapshot is not None else ''

        def publish_progress(path: np.ndarray) -> None:
            self._safe_publish(self._progress_pub, convert.path_msg(
                path, frame, self.get_clock().now().to_msg(), goal.pose.orientation))
        canceled = functools.partial(self.jobs.canceled, job)
        return attempt(goal, start, job.tolerance, snapshot, params, canceled,
                       throttled(publish_progress, params['progress_period'], canceled))

    def _run(self, job: Job) -> None:
        """Plan one goal or make_plan request (on the scheduler's worker thread)."""
        params, snapshot = self.param_values(), self._map
        outcome = self.inactive() or self.plan_leg(
            job, job.goal, job.start if job.service else self.tracked_start(params),
            snapshot, params)
        if job.service or not outcome.waiting:
            self._finish(job, outcome, snapshot.frame_id if snapshot is not None else '')
            return
        self.jobs.park(job, lambda: self._map is not None
                       and self.tracked_start(params) is not None)
        if not self._shutting_down():
            self.get_logger().warn(f'goal kept until it can be planned: {outcome.message}')
        self._set_status(DiagnosticStatus.WARN, outcome.message)

    def _prepare(self, snapshot: MapSnapshot) -> None:
        """Build a new map's per-map caches (on the worker), unless it was replaced already."""
        if snapshot is self._map:
            snapshot.prepare(parameters.grid_options(self.param_values()))

    def _finish(self, job: Job, outcome: Outcome, frame: str) -> None:
        """Publish (or answer) the result, then report it."""
        msg = convert.path_msg(outcome.path if outcome.found else np.empty((0, 2)), frame,
                               self.get_clock().now().to_msg(), job.goal.pose.orientation)

        def deliver() -> bool:
            if job.service:
                job.response = msg  # the path found, or an empty one
                return False
            return outcome.found and self.publish_plan(msg)
        current, published = self.jobs.if_current(job, deliver)
        self.report(job, outcome, current, published)

    def publish_plan(self, msg: Path) -> bool:
        """Publish a path found on `plan`; return whether it was published."""
        return self._safe_publish(self._plan_pub, msg)

    def report(self, job: Job, outcome: Outcome, current: bool, published: bool) -> None:
        """Log a finished plan's line and put it in diagnostics (not a canceled one's)."""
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
        return self.jobs.stopping or not self.context.ok()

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
        self.jobs.stop()
        super().destroy_node()


class PlannerNode(PlannerBase, Node):
    """The planner on a plain rclpy Node (the default, ``managed:=false``): always active."""


def main(args: list[str] | None = None) -> None:
    """
    Entry point of `ros2 run igwo_planner planner`; exits cleanly on SIGINT / SIGTERM.

    ``managed:=true`` starts the lifecycle variant (see :mod:`~igwo_planner.ros.lifecycle`).
    """
    from igwo_planner.ros.lifecycle import make_planner  # it builds on this module
    entry.run(make_planner, NODE_NAME, num_threads=EXECUTOR_THREADS, args=args)


if __name__ == '__main__':
    main()
