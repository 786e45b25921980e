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
The planner node's inputs: the map, goal, start and odom subscriptions' callbacks.

Each input is checked (:mod:`~igwo_planner.ros.convert`), refused with a log line and an
ERROR status when it cannot be used, and otherwise stored whole as one attribute (the map
as a :class:`~igwo_planner.ros.map_snapshot.MapSnapshot`, a start as a
:class:`~igwo_planner.ros.request.Start`) that the worker reads once per plan. Whoever
stores one tells the scheduler after storing it, which is what :meth:`Scheduler.park`
relies on. A mixin of :class:`~igwo_planner.ros.planner_node.PlannerBase`, whose
``jobs``, ``param_values``, ``_refuse``, ``_set_status`` and ``_prepare`` it uses.
"""

from __future__ import annotations

from collections.abc import Callable
import functools
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from igwo_planner.grid import InvalidMapError
from igwo_planner.ros import convert, parameters
from igwo_planner.ros.map_snapshot import MapSnapshot
from igwo_planner.ros.request import Start
from nav_msgs.msg import OccupancyGrid, Odometry

DIAGNOSTICS_PERIOD = 1.0  # s, the diagnostic_updater default


def guarded(callback: Callable[..., None]) -> Callable[..., None]:
    """
    Keep an input callback's unexpected exception from stopping the executor.

    The expected refusals (malformed map, bad pose) are handled inside each callback; this
    is the last line of defence against a bug, which would otherwise end the process.
    """
    @functools.wraps(callback)
    def wrapper(self: PlannerInputs, *args: Any) -> None:
        try:
            callback(self, *args)
        except Exception as exc:  # the node must outlive any single message
            self._refuse(f'{callback.__name__}: unexpected error, message ignored: {exc!r}')
    return wrapper


class PlannerInputs:
    """The input callbacks of the planner node and what they store (none at first)."""

    _map: MapSnapshot | None = None
    _start: Start | None = None
    _odom: Start | None = None
    _odom_reported = -DIAGNOSTICS_PERIOD  # monotonic time odom was last refused

    @guarded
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
        params = self.param_values()
        try:
            self._map = MapSnapshot(args, frame_id, parameters.grid_options(params))
        except InvalidMapError as exc:
            self._refuse(f'map refused: {exc}')
            return
        snapshot = self._map
        self.jobs.background('prepare', lambda: self._prepare(snapshot))
        replan = self.jobs.replan('replan', always=params['replan_on_map_update'])
        self.get_logger().info(f'map received: {self._map.description}' + (
            '; re-planning the current goal' if replan else ''))
        self._set_status(DiagnosticStatus.OK, 'map received')

    @guarded
    def _on_goal(self, msg: PoseStamped) -> None:
        try:
            convert.pose_to_xy(msg.pose, 'goal')
            self._check_frame(msg.header.frame_id, 'goal')
        except convert.MessageError as exc:
            self._refuse(f'goal refused: {exc}')
            return
        self.jobs.submit(msg, 'goal_pose')

    def _set_start(self, pose: Any, frame_id: str, source: str) -> None:
        try:
            xy = convert.pose_to_xy(pose, 'start')
            self._check_frame(frame_id, 'start')
        except convert.MessageError as exc:
            self._refuse(f'start refused ({source}): {exc}')
            return
        self._start = Start(xy, frame_id, source)
        self.jobs.wake_waiting()
        self.get_logger().info(f'start set from {source}: ({xy[0]:.2f}, {xy[1]:.2f})')

    @guarded
    def _on_start_pose(self, msg: PoseStamped) -> None:
        self._set_start(msg.pose, msg.header.frame_id, 'start_pose')

    @guarded
    def _on_initialpose(self, msg: PoseWithCovarianceStamped) -> None:
        self._set_start(msg.pose.pose, msg.header.frame_id, 'initialpose')

    @guarded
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
            self.jobs.wake_waiting()

    def _check_frame(self, frame_id: str, what: str) -> None:
        snapshot = self._map
        if snapshot is not None:
            convert.check_frame(frame_id, snapshot.frame_id, what)
