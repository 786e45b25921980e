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
The planner node's Nav2 ``planner_server`` contract: two actions and ``is_path_valid``.

A client written for Nav2 (the BT navigator, ``nav2_simple_commander``'s ``getPath()`` /
``getPathThroughPoses()``) talks to this node unchanged:

- ``compute_path_to_pose`` (nav2_msgs/action/ComputePathToPose) and
  ``compute_path_through_poses`` (ComputePathThroughPoses), relative names as in Nav2. A
  goal plans from ``start`` when ``use_start``, else from the start the node tracks (the
  robot pose from TF, as Nav2's; none known, or a stale one, is ``TF_ERROR``); a start or
  goal in another frame is transformed into the map's (no transform: ``TF_ERROR``).
  ``planner_id`` must be empty or one of the ``planner_ids`` parameter
  (``INVALID_PLANNER``). Every other refusal maps to the action's codes by :data:`CODES`
  (no map, an invalid map or configuration: ``UNKNOWN``); the reason is in ``error_msg``.
  While the node is not active (a managed node before activation or after a deactivate)
  a goal is rejected, as Nav2's SimpleActionServer rejects it, with a log line. Success:
  ``NONE``, goal succeeded, ``planning_time`` from acceptance to result, and the path also
  published on ``plan``; a failure aborts the goal with its code, as planner_server's
  ``terminate_current`` does.
- Each goal is a service request of the node's one worker (:mod:`.scheduling`): it waits
  behind the running plan, preempts a running topic goal once, and is withdrawn through
  its :attr:`Job.cancel`. A cancel request withdraws it (canceled after the optimizer's
  next iteration); a new goal of the same action preempts the running one, which ends
  aborted with "preempted" in ``error_msg`` (Nav2's SimpleActionServer aborts it too).
- The path is dense as Nav2's controllers expect: poses at most one map cell apart unless
  ``path_resolution`` asks for another spacing (:func:`dense`). Through poses, each leg
  starts where the previous one ended and the legs are joined with each joint once
  (:func:`igwo_planner.legs.join_legs`); a failed leg's code is the result's, and
  ``error_msg`` names the leg.
- ``is_path_valid`` checks a path against the current (inflated) map with the planner's
  exact test (:func:`igwo_planner.collision.invalid_pose_indices`): a pose on a blocked
  cell, or starting a segment that touches one, is listed. No map, an empty path or a path
  in another frame: invalid, with a log line.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import threading
import time
from typing import Any, Protocol

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import PoseStamped
from igwo_planner import collision
from igwo_planner.legs import join_legs
from igwo_planner.ros import convert
from igwo_planner.ros.grid_parameters import grid_options
from igwo_planner.ros.map_snapshot import MapSnapshot
from igwo_planner.ros.request import Outcome, Start
from igwo_planner.ros.scheduling import Job
from nav2_msgs.action import ComputePathThroughPoses, ComputePathToPose
from nav2_msgs.srv import IsPathValid
from nav_msgs.msg import Path
import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.server import ServerGoalHandle
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup

TO_POSE, THROUGH_POSES = 'compute_path_to_pose', 'compute_path_through_poses'
# Outcome reason -> the name of its code in both actions' Result (2xx to pose, 3xx through
# poses). Any other reason (NO_MAP, INVALID_MAP, INVALID_POSE, INVALID_CONFIG, INACTIVE) is
# UNKNOWN, as planner_server reports an exception it has no code for.
CODES = {
    'NONE': 'NONE',
    'START_OUTSIDE_MAP': 'START_OUTSIDE_MAP',
    'GOAL_OUTSIDE_MAP': 'GOAL_OUTSIDE_MAP',
    'START_OCCUPIED': 'START_OCCUPIED',
    'GOAL_OCCUPIED': 'GOAL_OCCUPIED',
    'TIMEOUT': 'TIMEOUT',
    'NO_VALID_PATH': 'NO_VALID_PATH',
    'NO_START': 'TF_ERROR',   # planner_server: "Unable to get start pose"
    'TF_ERROR': 'TF_ERROR',   # a pose TF cannot bring into the map frame
    'INVALID_PLANNER': 'INVALID_PLANNER',
    'NO_VIAPOINTS_GIVEN': 'NO_VIAPOINTS_GIVEN',
}
CANCEL_SETTLE_S = 1.0  # how long a finished goal waits for rclpy to mark its cancel request


def error_code(result_type: Any, reason: str) -> int:
    """Return the error code of an Outcome `reason` in `result_type` (an action's Result)."""
    return int(getattr(result_type, CODES.get(reason, 'UNKNOWN')))


def dense(values: dict[str, Any], snapshot: MapSnapshot) -> dict[str, Any]:
    """
    Return parameter `values` with the path spacing Nav2's controllers expect.

    A controller walks the path pose by pose, so poses are at most one map cell apart;
    ``path_resolution`` > 0 is taken as it is (a coarser spacing asked for, or a finer one).
    """
    spacing = values['path_resolution'] or snapshot.args['resolution']
    return {**values, 'path_resolution': spacing}


class PlannerHost(Protocol):
    """What the actions use of the planner node, which builds on this module (not back)."""

    jobs: Any  # the node's Scheduler

    @property
    def snapshot(self) -> MapSnapshot | None:
        """Return the current map."""

    def param_values(self) -> dict[str, Any]:
        """Return every parameter's current value."""

    def tracked_start(self, params: dict[str, Any],
                      snapshot: MapSnapshot | None) -> Start | Outcome:
        """Return the start of a goal with use_start false, or why there is none."""

    def inactive(self) -> Outcome | None:
        """Return the refusal while the node is not active."""

    def plan_leg(self, job: Job, goal: PoseStamped, start: Start | PoseStamped | Outcome,
                 snapshot: MapSnapshot | None, params: dict[str, Any]) -> Outcome:
        """Plan one leg."""

    def result_path(self, outcome: Outcome, snapshot: MapSnapshot | None,
                    orientation: Any) -> Path:
        """Return the Path of a finished plan."""

    def publish_plan(self, msg: Path) -> bool:
        """Publish a path found on `plan`."""

    def report(self, job: Job, outcome: Outcome, current: bool, published: bool) -> None:
        """Log and report a finished plan."""

    def get_logger(self) -> Any:
        """Return the node's logger."""


@dataclass
class _Goal:
    """An accepted action goal: its job and why the job was withdrawn, if it was."""

    job: Job
    cancel_requested: bool = False   # by the client: the goal ends canceled
    withdrawn: str = ''              # why the node withdrew it (preempted...): ends aborted


class Nav2Server:
    """The two Nav2 actions and ``is_path_valid`` of `node`; see the module docstring."""

    def __init__(self, node: PlannerHost) -> None:
        self._node = node
        self._lock = threading.Lock()
        self._goals: dict[bytes, _Goal] = {}     # accepted and not finished, by goal id
        self._latest: dict[str, _Goal] = {}      # the newest goal of each action
        group = ReentrantCallbackGroup()  # a cancel is served while the goal's execute waits
        for name, action_type in ((TO_POSE, ComputePathToPose),
                                  (THROUGH_POSES, ComputePathThroughPoses)):
            ActionServer(
                node, action_type, name,
                execute_callback=lambda handle, n=name, t=action_type: self._execute(
                    n, t, handle),
                goal_callback=lambda _request, n=name: self._goal_response(n),
                handle_accepted_callback=lambda handle, n=name: self._accepted(n, handle),
                cancel_callback=self._cancel, callback_group=group)
        node.create_service(IsPathValid, 'is_path_valid', self._is_path_valid,
                            callback_group=MutuallyExclusiveCallbackGroup())

    # ---------------------------------------------------------------- goal lifetime

    def _goal_response(self, name: str) -> GoalResponse:
        """Reject a goal while the node is not active (Nav2's SimpleActionServer does)."""
        refusal = self._node.inactive()
        if refusal is None:
            return GoalResponse.ACCEPT
        self._node.get_logger().warn(f'{name}: goal rejected: {refusal.message}')
        return GoalResponse.REJECT

    def _accepted(self, name: str, handle: ServerGoalHandle) -> None:
        """Queue a new goal's job and preempt the previous goal of the same action."""
        task = self._to_pose if name == TO_POSE else self._through_poses
        goal = _Goal(Job(goal=handle.request, source=name, service=True, task=task))
        with self._lock:
            previous = self._latest.get(name)
            if previous is not None and not previous.job.done.is_set():
                previous.withdrawn = 'preempted by a newer goal'
                previous.job.cancel.set()
            self._latest[name] = goal
            self._goals[bytes(handle.goal_id.uuid)] = goal
        handle.execute()

    def _cancel(self, handle: ServerGoalHandle) -> CancelResponse:
        """Accept a cancel request: the goal's plan stops at its next iteration."""
        with self._lock:
            goal = self._goals.get(bytes(handle.goal_id.uuid))
            if goal is None:
                return CancelResponse.REJECT  # finished already
            goal.cancel_requested = True
            goal.job.cancel.set()
        return CancelResponse.ACCEPT

    def withdraw_all(self, why: str) -> None:
        """Withdraw every accepted goal (deactivation): each ends aborted saying `why`."""
        with self._lock:
            for goal in self._goals.values():
                goal.withdrawn = goal.withdrawn or why
                goal.job.cancel.set()

    def _execute(self, name: str, action_type: Any, handle: ServerGoalHandle) -> Any:
        """Wait for the goal's job on the worker and end the goal as its outcome says."""
        result_type = action_type.Result
        with self._lock:
            goal = self._goals[bytes(handle.goal_id.uuid)]
        job = goal.job
        answer = self._node.jobs.call(job)
        with self._lock:
            del self._goals[bytes(handle.goal_id.uuid)]
        result = result_type()
        outcome, path = answer if answer is not None else (Outcome('CANCELED'), None)
        if path is not None:
            result.path = path
        elapsed = time.monotonic() - job.received
        result.planning_time = Duration(sec=int(elapsed), nanosec=int(elapsed % 1.0 * 1e9))
        if goal.cancel_requested:
            deadline = time.monotonic() + CANCEL_SETTLE_S
            while not handle.is_cancel_requested and time.monotonic() < deadline:
                time.sleep(0.001)  # rclpy marks the goal canceling right after _cancel
            result.error_msg = 'canceled'
            handle.canceled()
            return result
        if job.cancel.is_set():  # preempted, withdrawn, or the node is shutting down
            result.error_code = error_code(result_type, 'UNKNOWN')
            result.error_msg = goal.withdrawn or 'the planner is shutting down'
            handle.abort()
            return result
        result.error_code = error_code(result_type, outcome.reason)
        result.error_msg = outcome.message if not outcome.found else ''
        if outcome.found:
            handle.succeed()
        else:
            handle.abort()
        return result

    # ---------------------------------------------------------------- on the worker

    def _to_pose(self, job: Job) -> None:
        job.response = self._plan_through(job, [job.goal.goal])

    def _through_poses(self, job: Job) -> None:
        job.response = self._plan_through(job, list(job.goal.goals))

    def _plan_through(self, job: Job, goals: list[PoseStamped]) -> tuple[Outcome, Any]:
        """Plan `goals` in order for an action goal; return the outcome and its Path."""
        node, request = self._node, job.goal
        params, snapshot = node.param_values(), node.snapshot
        outcome = node.inactive()
        if outcome is None:
            start = (request.start if request.use_start
                     else node.tracked_start(params, snapshot))
            outcome = self._refusal(request, goals, params, start) or self._legs(
                job, goals, start, snapshot, params)
        path = node.result_path(outcome, snapshot,
                                goals[-1].pose.orientation if goals else None)
        published = outcome.found and node.publish_plan(path)
        node.report(job, outcome, True, published)
        return outcome, path

    def _legs(self, job: Job, goals: list[PoseStamped], start: Start | PoseStamped | Outcome,
              snapshot: MapSnapshot | None, params: dict[str, Any]) -> Outcome:
        """Plan each leg from the previous leg's end; the first failure is the outcome."""
        legs: list[Outcome] = []
        for index, goal in enumerate(goals):
            outcome = self._leg(job, goal, start, snapshot, params)
            if not outcome.found:
                if len(goals) > 1:
                    at = goal.pose.position
                    outcome.message = (f'leg {index + 1} of {len(goals)} (to ({at.x:.2f}, '
                                       f'{at.y:.2f})): {outcome.reason}: {outcome.message}')
                return outcome
            legs.append(outcome)
            start = Start(outcome.path[-1], snapshot.frame_id, f'leg {index + 1}')
        path = join_legs([leg.path for leg in legs])
        return replace(legs[-1], path=path, waypoints=len(path),
                       length=sum(leg.length for leg in legs),
                       time_s=sum(leg.time_s for leg in legs),
                       evaluations=sum(leg.evaluations for leg in legs))

    def _refusal(self, request: Any, goals: list[PoseStamped], params: dict[str, Any],
                 start: Start | PoseStamped | Outcome) -> Outcome | None:
        """Return what refuses an action goal before any leg is planned, in Nav2's order."""
        if not goals:
            return Outcome('NO_VIAPOINTS_GIVEN', 'no viapoints given: goals is empty')
        if isinstance(start, Outcome) and start.reason == 'NO_START':
            # TF_ERROR, as planner_server's getStartPose ("Unable to get start pose")
            return replace(start, message=f'use_start is false and {start.message}')
        if request.planner_id and request.planner_id not in params['planner_ids']:
            return Outcome('INVALID_PLANNER', f"planner_id '{request.planner_id}' is not one "
                                              f"of {', '.join(params['planner_ids'])}")
        return None

    def _leg(self, job: Job, goal: PoseStamped, start: Start | PoseStamped | Outcome,
             snapshot: MapSnapshot | None, params: dict[str, Any]) -> Outcome:
        """Plan one leg, dense (without a map: NO_MAP, as plan_leg says)."""
        return self._node.plan_leg(job, goal, start, snapshot,
                                   params if snapshot is None else dense(params, snapshot))

    # ---------------------------------------------------------------- is_path_valid

    def _is_path_valid(self, request: IsPathValid.Request,
                       response: IsPathValid.Response) -> IsPathValid.Response:
        """Check a path against the current map (in the executor: a cheap, exact test)."""
        snapshot, log = self._node.snapshot, self._node.get_logger()
        path = request.path
        response.is_valid = False
        frames = {path.header.frame_id, *(p.header.frame_id for p in path.poses)} - {''}
        if snapshot is None:
            log.warn('is_path_valid: no map received yet; the path is reported invalid')
        elif not path.poses:
            log.warn('is_path_valid: the path has no poses; reported invalid')
        elif frames - {snapshot.frame_id}:
            log.warn(f"is_path_valid: the path is in frame '{sorted(frames)[0]}' but the map "
                     f"is in '{snapshot.frame_id}'; reported invalid")
        else:
            grid = snapshot.grid(grid_options(self._node.param_values()))
            bad = collision.invalid_pose_indices(grid, convert.path_to_array(path))
            response.is_valid = bad.size == 0
            response.invalid_pose_indices = bad.astype(np.int32).tolist()
        return response
