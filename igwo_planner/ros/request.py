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
One plan request as the planner node's worker runs it, and its :class:`Outcome`.

:func:`attempt` checks the request against the map snapshot it runs on (the goal and
start must be finite; a pose in another frame than the map's is transformed into it through
TF, here and nowhere else: the map may have arrived, or changed frame, after the goal was
accepted), builds the Grid and the PlanConfig from the parameters, and calls the core.
Every refusal is an Outcome with a reason in Nav2's vocabulary, never an exception, so the
node logs and reports a refused request like any other plan; without a map or a start the
node lets a topic goal wait, and fails a service request.

No node here: messages are read, not sent, and TF comes in as a function, so all of it is
tested without a ROS graph.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
import math
import time
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from igwo_planner.grid import InvalidMapError
from igwo_planner.path_cost import PathCost
from igwo_planner.planning import plan, PlanResult, Reason
from igwo_planner.ros import convert, parameters
from igwo_planner.ros.grid_parameters import grid_options
from igwo_planner.ros.map_snapshot import MapSnapshot
from igwo_planner.ros.transforms import TransformError
import numpy as np

# Reasons that mean the input was refused (diagnostics ERROR) rather than a plan that did
# not succeed (WARN); the last four come from the Nav2 actions and the lifecycle.
INPUT_ERRORS = {Reason.INVALID_MAP.value, Reason.INVALID_POSE.value, 'INVALID_CONFIG',
                'TF_ERROR', 'INVALID_PLANNER', 'NO_VIAPOINTS_GIVEN', 'INACTIVE'}
# Reasons of a request that came before its input: a topic goal waits for the map or start.
WAITING = {'NO_MAP', 'NO_START'}


# A pose into a frame: (pose, frame) -> the pose in that frame; raises TransformError.
ToFrame = Callable[[PoseStamped, str], PoseStamped]


@dataclass(frozen=True)
class Start:
    """A start position already checked to be finite, its frame and where it came from."""

    xy: np.ndarray
    frame_id: str
    source: str  # 'start_pose', 'initialpose', 'odom', 'tf', 'make_plan' or a leg
    stamp: Time = field(default_factory=Time)  # zero: transform at the latest time

    def pose(self) -> PoseStamped:
        """Return the start as a PoseStamped (to transform it)."""
        msg = PoseStamped()
        msg.header.frame_id, msg.header.stamp = self.frame_id, self.stamp
        msg.pose.position.x, msg.pose.position.y = float(self.xy[0]), float(self.xy[1])
        return msg


def no_transforms(pose: PoseStamped, frame: str) -> PoseStamped:
    """Refuse every transform: a caller without TF."""
    raise TransformError('no TF buffer')


@dataclass
class Outcome:
    """What one plan attempt produced: the path, for the log line and diagnostics too."""

    reason: str
    message: str = ''
    goal_xy: np.ndarray | None = None  # None when the goal could not be read
    path: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    feasible: bool = False
    length: float = math.nan
    waypoints: int = 0
    time_s: float = 0.0
    evaluations: int = 0
    cost: float = math.nan  # J (PlanResult.cost): the length at cost_weight 0

    @classmethod
    def from_result(cls, result: PlanResult, goal_xy: np.ndarray) -> Outcome:
        """Return the outcome of a plan the core ran."""
        reason = getattr(result.reason, 'value', str(result.reason))
        return cls(reason=reason, message=result.message, goal_xy=goal_xy, path=result.path,
                   feasible=bool(result.feasible), length=float(result.length),
                   waypoints=len(result.path), time_s=float(result.time_s),
                   evaluations=int(result.evaluations), cost=float(result.cost))

    @property
    def found(self) -> bool:
        """Whether there is a path to publish."""
        return self.feasible and len(self.path) > 0

    @property
    def canceled(self) -> bool:
        """Return whether the plan was canceled: logged at INFO, leaves diagnostics alone."""
        return self.reason == Reason.CANCELED.value

    @property
    def input_error(self) -> bool:
        """Whether the input was refused (ERROR) rather than the plan not succeeding."""
        return self.reason in INPUT_ERRORS

    @property
    def waiting(self) -> bool:
        """Whether the request came before the map or the start it needs."""
        return self.reason in WAITING

    @property
    def goal(self) -> str:
        """Return the goal as the log line and diagnostics show it; (?) when unreadable."""
        if self.goal_xy is None:
            return 'goal=(?)'
        return f'goal=({self.goal_xy[0]:.2f}, {self.goal_xy[1]:.2f})'

    def log_line(self, source: str, latency: float, current: bool) -> str:
        """Return the plan's log line; `current` is False for a superseded topic goal."""
        line = (f'plan {self.goal} [{source}]: {self.reason} length={self.length:.2f} m '
                f'cost={self.cost:.2f} waypoints={self.waypoints} time={self.time_s:.3f} s '
                f'evaluations={self.evaluations} latency={latency:.3f} s')
        if self.message and not self.feasible:
            line += f' ({self.message})'
        if self.feasible and not current:
            line += ' (superseded, not published)'
        return line


# A plan's progress: the best feasible path so far and its J (the length at cost_weight 0).
Progress = Callable[[np.ndarray, float], None]


def throttled(send: Callable[[np.ndarray, float], Any], period: float,
              canceled: Callable[[], bool]) -> Progress:
    """
    Return a progress callback that sends an improved path at most once per `period` s.

    The first improvement is always sent; none once `canceled` says so, because a canceled
    plan's progress would show a path for a goal that is no longer wanted.
    """
    last = [-math.inf]

    def progress(path: np.ndarray, cost: float) -> None:
        now = time.monotonic()
        if canceled() or now - last[0] < period:
            return
        last[0] = now
        send(path, cost)
    return progress


def attempt(goal: PoseStamped, start: Start | PoseStamped | Outcome, tolerance: float,
            snapshot: MapSnapshot | None, values: dict[str, Any], cancel: Callable[[], bool],
            progress: Progress, to_frame: ToFrame = no_transforms) -> Outcome:
    """
    Plan from `start` to `goal` on `snapshot` with parameter `values`; refusals are Outcomes.

    `start` is a topic start (checked finite when it arrived), a request's message, or the
    Outcome that says why there is none (NO_START: :attr:`Outcome.waiting`; TF_ERROR);
    `tolerance` a make_plan request's (0 for topic goals: :meth:`Grid.nearest_free` in
    plan()). A goal or start in another frame than the map's goes through `to_frame`. The
    first problem found is reported, in this order: no map (NO_MAP), no start, the goal
    (INVALID_POSE), its transform (TF_ERROR), the start, its transform, the tolerance, the
    Grid for the grid parameters (INVALID_MAP), the PlanConfig (INVALID_CONFIG).
    `progress` gets each improved path with its J on the plan's own grid.
    """
    if snapshot is None:
        return Outcome('NO_MAP', 'no map received yet')
    if isinstance(start, Outcome):
        return start
    frame, goal_xy = snapshot.frame_id, None
    try:
        convert.pose_to_xy(goal.pose, 'goal')
        goal_xy = convert.pose_to_xy(in_frame(goal, frame, 'goal', to_frame).pose, 'goal')
        if isinstance(start, Start):
            what = f'start ({start.source})'
            start = start.pose()
        else:
            what = 'start (make_plan)'
            convert.pose_to_xy(start.pose, 'start')
        start_xy = convert.pose_to_xy(in_frame(start, frame, what, to_frame).pose, 'start')
        tolerance = convert.tolerance(tolerance)
    except TransformError as exc:
        return Outcome('TF_ERROR', str(exc), goal_xy)
    except convert.MessageError as exc:
        return Outcome(Reason.INVALID_POSE.value, str(exc), goal_xy)
    try:
        grid = snapshot.grid(grid_options(values))
    except InvalidMapError as exc:
        return Outcome(Reason.INVALID_MAP.value, str(exc), goal_xy)
    try:
        cost = PathCost(grid, values['cost_weight'], values['unknown_cost'])
        config = parameters.plan_config(values, tolerance, cancel,
                                        lambda path: progress(path, cost.polyline(path)))
    except ValueError as exc:  # parameters the validation let through
        return Outcome('INVALID_CONFIG', str(exc), goal_xy)
    return Outcome.from_result(plan(grid, start_xy, goal_xy, config), goal_xy)


def in_frame(pose: PoseStamped, frame: str, what: str, to_frame: ToFrame) -> PoseStamped:
    """
    Return `pose` in `frame`: as it is when it is in `frame` (or in none), else transformed.

    An empty frame_id is taken to mean `frame` (what `ros2 topic pub` and `ros2 service
    call` send when the field is left out). A failed transform raises TransformError naming
    `what` and both frames.
    """
    if not pose.header.frame_id or pose.header.frame_id == frame:
        return pose
    try:
        return to_frame(pose, frame)
    except TransformError as exc:
        raise TransformError(f"{what} is in frame '{pose.header.frame_id}' and cannot be "
                             f"transformed into the map frame '{frame}': {exc}") from exc
