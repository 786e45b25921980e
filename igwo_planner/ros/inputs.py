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
:class:`~igwo_planner.ros.request.Start`, in the frame it came in: the worker transforms
it) that the worker reads once per plan. Whoever stores one tells the scheduler after
storing it, which is what :meth:`Scheduler.park` relies on. A mixin of
:class:`~igwo_planner.ros.planner_node.PlannerBase`, whose ``jobs``, ``param_values``,
``frames``, ``_refuse``, ``_set_status`` and ``_prepare`` it uses.
"""

from __future__ import annotations

from collections.abc import Callable
import functools
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from igwo_planner.grid import InvalidMapError
from igwo_planner.ros import convert
from igwo_planner.ros.grid_parameters import grid_options
from igwo_planner.ros.map_snapshot import MapSnapshot, UpdateError
from igwo_planner.ros.request import in_frame, Start
from igwo_planner.ros.tf_buffer import stamp_ns
from igwo_planner.ros.transforms import TransformError
from map_msgs.msg import OccupancyGridUpdate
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
        params = self.param_values()
        if params['global_frame'] and frame_id != params['global_frame']:
            self._refuse(f"map refused: it is in frame '{frame_id}' but global_frame is "
                         f"'{params['global_frame']}'")
            return
        if self._map is not None and self._map.same(args, frame_id):
            return
        try:
            snapshot = MapSnapshot(args, frame_id, grid_options(params),
                                   stamp_ns(msg.header.stamp))
        except InvalidMapError as exc:
            self._refuse(f'map refused: {exc}')
            return
        replan = self._use_map(snapshot, params, 'map received')
        self.get_logger().info(f'map received: {snapshot.description}' + (
            '; re-planning the current goal' if replan else ''))

    @guarded
    def _on_map_update(self, msg: OccupancyGridUpdate) -> None:
        """
        Apply a costmap update window to the current map, as a new snapshot.

        Refused with a log line, the map left as it was: an update before any full map, one
        in another frame, or one that does not fit (see MapSnapshot.updated).
        """
        current = self._map
        if current is None:
            self._refuse('map update refused: no full map received yet')
            return
        frame_id = msg.header.frame_id or current.frame_id
        try:
            if frame_id != current.frame_id:
                raise UpdateError(f"it is in frame '{frame_id}' but the map is in "
                                  f"'{current.frame_id}'")
            snapshot = current.updated(int(msg.x), int(msg.y), int(msg.width),
                                       int(msg.height), msg.data, stamp_ns(msg.header.stamp))
        except UpdateError as exc:
            self._refuse(f'map update refused: {exc}')
            return
        replan = self._use_map(snapshot, self.param_values(), 'map updated')
        self.get_logger().debug(  # a costmap sends one per publish period: not at info
            f'map update: {msg.width} x {msg.height} cells at ({msg.x}, {msg.y})'
            + ('; re-planning the current goal' if replan else ''))

    def _use_map(self, snapshot: MapSnapshot, params: dict[str, Any], status: str) -> bool:
        """Make `snapshot` the current map; return whether the current goal is re-planned."""
        self._map = snapshot
        self.jobs.background('prepare', lambda: self._prepare(snapshot))
        replan = self.jobs.replan('replan', always=params['replan_on_map_update'])
        self._set_status(DiagnosticStatus.OK, status)
        return replan

    @guarded
    def _on_goal(self, msg: PoseStamped) -> None:
        try:
            convert.pose_to_xy(msg.pose, 'goal')
        except convert.MessageError as exc:
            self._refuse(f'goal refused: {exc}')
            return
        self.jobs.submit(msg, 'goal_pose')

    def _set_start(self, pose: Any, header: Any, source: str) -> None:
        try:
            xy = convert.pose_to_xy(pose, 'start')
        except convert.MessageError as exc:
            self._refuse(f'start refused ({source}): {exc}')
            return
        self._start = Start(xy, header.frame_id, source, header.stamp)
        self.jobs.wake_waiting()
        self.get_logger().info(f'start set from {source}: ({xy[0]:.2f}, {xy[1]:.2f})'
                               + (f" in '{header.frame_id}'" if header.frame_id else ''))

    @guarded
    def _on_start_pose(self, msg: PoseStamped) -> None:
        self._set_start(msg.pose, msg.header, 'start_pose')

    @guarded
    def _on_initialpose(self, msg: PoseWithCovarianceStamped) -> None:
        self._set_start(msg.pose.pose, msg.header, 'initialpose')

    @guarded
    def _on_odom(self, msg: Odometry) -> None:
        """
        Keep the latest odom pose; a refused one (NaN, untransformable) leaves the previous.

        Only with use_odom_start is odom an input of this node, and then checked: finite,
        and in the map frame or one TF can bring into it now (a UAV stack publishing odom
        in a frame of its own is otherwise no error). Odometry is a stream, so the log line
        is throttled and /diagnostics is published at once at most once per
        DIAGNOSTICS_PERIOD; the status itself is ERROR after every refused pose.
        """
        if not self.param_values()['use_odom_start']:
            return
        try:
            # stamp zero: transformed at the latest time, as the robot's current pose
            start = Start(convert.pose_to_xy(msg.pose.pose, 'odom'), msg.header.frame_id,
                          'odom')
            if self._map is not None:  # no waiting in a callback: TF has it now, or not
                in_frame(start.pose(), self._map.frame_id, 'odom',
                         lambda pose, frame: self.frames.to_frame(pose, frame, 0.0))
        except (convert.MessageError, TransformError) as exc:
            why = f'odom ignored: {exc}'
            self.get_logger().error(why, throttle_duration_sec=5.0)
            now = time.monotonic()
            publish = now - self._odom_reported >= DIAGNOSTICS_PERIOD
            if publish:
                self._odom_reported = now
            self._set_status(DiagnosticStatus.ERROR, why, publish=publish)
            return
        self._odom = start
        self.jobs.wake_waiting()
