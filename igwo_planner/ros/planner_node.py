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

The start of a request that brings none is the one of :meth:`PlannerBase.tracked_start`,
in this order: odom with ``use_odom_start``; else the TF pose of ``robot_base_frame`` in
the map frame (:mod:`~igwo_planner.ros.transforms`) once TF knows that frame; else the
latest ``start_pose`` / ``initialpose``. Poses in other frames are transformed in
:func:`~igwo_planner.ros.request.attempt`, nowhere else.

:class:`PlannerBase` is the node's body and :class:`PlannerNode` puts it on a plain rclpy
Node. Dependencies point one way: :mod:`~igwo_planner.ros.lifecycle` (the LifecycleNode
variant, ``managed:=true``, and the executable's ``main``) builds on this module, which
builds on :mod:`~igwo_planner.ros.nav2_actions`, :mod:`~igwo_planner.ros.transforms` and
:mod:`~igwo_planner.ros.inputs`; none of those imports it.

Topics, the service, parameters and QoS are listed in the README; the QoS choices are
explained in :mod:`~igwo_planner.ros.qos`.
"""

from __future__ import annotations

import functools
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from igwo_planner.planning.polyline import path_length
from igwo_planner.ros import convert, parameter_table, parameters
from igwo_planner.ros.diagnostics import progress_cost, Status
from igwo_planner.ros.grid_parameters import grid_options
from igwo_planner.ros.inputs import DIAGNOSTICS_PERIOD, PlannerInputs
from igwo_planner.ros.map_snapshot import MapSnapshot
from igwo_planner.ros.nav2_actions import Nav2Server
from igwo_planner.ros.parameters import PARAMETERS
from igwo_planner.ros.publishing import publish
from igwo_planner.ros.qos import (
    DIAGNOSTICS_QOS, MAP_QOS, MAP_UPDATES_QOS, ODOM_QOS, PATH_QOS, POSE_QOS, publisher_events,
    subscription_events)
from igwo_planner.ros.request import attempt, Outcome, Start, throttled
from igwo_planner.ros.scheduling import Job, Scheduler
from igwo_planner.ros.transforms import TransformError, Transforms
from map_msgs.msg import OccupancyGridUpdate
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
# How often a goal waiting for the robot pose checks whether TF has it now (a transform
# arriving has no callback of the node's own when tf2_ros fills the buffer).
ROBOT_POSE_POLL_S = 0.1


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
        self._progress_cost_pub = self.create_publisher(
            DiagnosticArray, 'plan_progress_cost', PATH_QOS,
            event_callbacks=publisher_events(log, 'plan_progress_cost'))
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
        # Nav2's costmap convention: the updates of map topic X are on X_updates (after
        # remapping, so `map:=global_costmap/costmap` gets its updates too).
        updates = self.resolve_topic_name('map') + '_updates'
        self.create_subscription(
            OccupancyGridUpdate, updates, self._on_map_update, MAP_UPDATES_QOS,
            callback_group=map_group, event_callbacks=subscription_events(log, updates))
        self.create_service(GetPlan, 'make_plan', self._on_make_plan,
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics, callback_group=inputs)
        self.frames = Transforms(self)
        self._robot_pose_known = False
        self.create_timer(ROBOT_POSE_POLL_S, self._watch_robot_pose, callback_group=inputs)
        self.nav2 = Nav2Server(self)

        self.jobs.start()
        log.info(f'TF: {self.frames.backend}; robot pose: '
                 f"'{self.param_values()['robot_base_frame']}' in the map frame")
        log.info(
            f"ready: map '{self.resolve_topic_name('map')}', goals "
            f"'{self.resolve_topic_name('goal_pose')}', plans "
            f"'{self.resolve_topic_name('plan')}', service "
            f"'{self.resolve_service_name('make_plan')}', map updates '{updates}', actions "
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
        start = None if convert.is_unset(request.start) else request.start
        try:
            answer = self.jobs.call(Job(
                goal=request.goal, source='make_plan', service=True, start=start,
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

    def tracked_start(self, params: dict[str, Any], snapshot: MapSnapshot | None,
                      wait: bool = True) -> Start | Outcome:
        """
        Return the start of a request that brings none, or why there is none (NO_START).

        The one start-source rule (see the module): odom with use_odom_start; else the TF
        pose of robot_base_frame once TF knows that frame (from then on a missing or stale
        transform is no start: an older start_pose is not the robot's pose either); else
        the latest start_pose / initialpose. The TF lookup waits up to transform_tolerance
        unless `wait` is False.
        """
        if params['use_odom_start']:
            return self._odom or Outcome('NO_START', 'no robot pose is known: no odom '
                                         'received yet (use_odom_start is true)')
        base = params['robot_base_frame']
        if self._start is not None and not self.frames.knows(base):
            return self._start
        if snapshot is None:
            return Outcome('NO_MAP', 'no map received yet')
        try:
            pose = self.frames.robot_pose(snapshot.frame_id, base,
                                          params['transform_tolerance'], wait)
        except TransformError as exc:
            return Outcome('NO_START', f'no robot pose is known: {exc} (broadcast TF to '
                           f"'{base}', publish start_pose or initialpose, or send a start)")
        return Start(convert.pose_to_xy(pose.pose, 'robot pose'), pose.header.frame_id, 'tf')

    def _watch_robot_pose(self) -> None:
        """Wake a goal waiting for its start when the robot pose has become available."""
        params, snapshot = self.param_values(), self._map
        if params['use_odom_start'] or snapshot is None:
            return
        try:
            self.frames.robot_pose(snapshot.frame_id, params['robot_base_frame'],
                                   params['transform_tolerance'], wait=False)
        except TransformError:
            self._robot_pose_known = False
            return
        if not self._robot_pose_known:
            self._robot_pose_known = True
            self.jobs.wake_waiting()

    def to_map(self, pose: PoseStamped, frame: str) -> PoseStamped:
        """Return `pose` transformed into `frame` through TF (see request.attempt)."""
        return self.frames.to_frame(pose, frame, self.param_values()['transform_tolerance'])

    def inactive(self) -> Outcome | None:
        """Return the refusal of a request while the node is not active, else None."""
        if self.active:
            return None
        return Outcome('INACTIVE', 'the planner is not active: configure and activate it '
                       f"through '{self.get_fully_qualified_name()}/change_state'")

    def plan_leg(self, job: Job, goal: PoseStamped, start: Start | PoseStamped | Outcome,
                 snapshot: MapSnapshot | None, params: dict[str, Any]) -> Outcome:
        """
        Plan `goal` from `start` for `job`: canceled with it, progress on plan_progress.

        Each progress Path is followed by its length and J on plan_progress_cost, under the
        Path's header.
        """
        def publish_progress(path: np.ndarray, cost: float) -> None:
            msg = self.path_message(path, snapshot, goal.pose.orientation)
            if self._safe_publish(self._progress_pub, msg):
                self._safe_publish(self._progress_cost_pub, progress_cost(
                    self.get_fully_qualified_name(), msg.header, path_length(path), cost,
                    len(path)))
        canceled = functools.partial(self.jobs.canceled, job)
        return attempt(goal, start, job.tolerance, snapshot, params, canceled,
                       throttled(publish_progress, params['progress_period'], canceled),
                       self.to_map)

    def path_message(self, path: np.ndarray, snapshot: MapSnapshot | None,
                     orientation: Any) -> Path:
        """Return `path` as the Path the node sends: in the map's frame, stamped now."""
        return convert.path_msg(path, snapshot.frame_id if snapshot is not None else '',
                                self.get_clock().now().to_msg(), orientation)

    def result_path(self, outcome: Outcome, snapshot: MapSnapshot | None,
                    orientation: Any) -> Path:
        """Return the Path of a finished plan: the one found, or an empty one."""
        return self.path_message(outcome.path if outcome.found else np.empty((0, 2)),
                                 snapshot, orientation)

    def _run(self, job: Job) -> None:
        """Plan one goal or make_plan request (on the scheduler's worker thread)."""
        params, snapshot = self.param_values(), self._map
        outcome = self.inactive() or self.plan_leg(
            job, job.goal,
            job.start if job.start is not None else self.tracked_start(params, snapshot),
            snapshot, params)
        if job.service or not outcome.waiting:
            self._finish(job, outcome, snapshot)
            return
        # asked under the scheduler's lock: no waiting for TF there
        self.jobs.park(job, lambda: self._map is not None and isinstance(
            self.tracked_start(params, self._map, wait=False), Start))
        if not self._shutting_down():
            self.get_logger().warn(f'goal kept until it can be planned: {outcome.message}')
        self._set_status(DiagnosticStatus.WARN, outcome.message)

    def _prepare(self, snapshot: MapSnapshot) -> None:
        """Build a new map's per-map caches (on the worker), unless it was replaced already."""
        if snapshot is self._map:
            snapshot.prepare(grid_options(self.param_values()))

    def _finish(self, job: Job, outcome: Outcome, snapshot: MapSnapshot | None) -> None:
        """Publish (or answer) the result, then report it."""
        msg = self.result_path(outcome, snapshot, job.goal.pose.orientation)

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
