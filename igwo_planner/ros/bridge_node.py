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

A thin rclpy shell over the mission library, built like the planner node: the parameters
of :mod:`~igwo_planner.ros.bridge_parameters`, the :mod:`~igwo_planner.ros.scheduling`
worker thread, statuses of :mod:`~igwo_planner.ros.bridge_diagnostics`. The decisions are
in core modules without rclpy: :mod:`igwo_planner.mission.session` (the one link and what
it hears), :mod:`~igwo_planner.mission.telemetry` (which positions count),
:mod:`~igwo_planner.mission.progress` (the remaining route),
:mod:`~igwo_planner.mission.replan` (when to replan or pause) and
:mod:`~igwo_planner.mission.path_guard` (the last check before an upload).

One link. The bridge opens its connection at start and keeps it: uploads, commands and
telemetry share it (a serial autopilot can be opened once). A changed link parameter
reopens it at the next use.

Uploads. The latest ``plan`` (nav_msgs/Path, in ``map_frame``) is uploaded when the
service ``upload_mission`` (std_srvs/Trigger) is called, or on every new plan with
``auto_upload``; the service ``upload_fence`` uploads the fence of the latest ``map``
alone, ``fence_on_upload`` sends it before each mission. Uploads run on the worker
thread, never in an executor callback. A newer route (auto upload or replan) cancels a
running upload of an older one: the newest route wins; a service call waits its turn.
Every path is first checked (:mod:`~igwo_planner.mission.path_guard`) on the newest map,
built with the planner's grid options (the bridge's ``occupied_threshold``,
``unknown_is_occupied``, ``inflation_radius`` must repeat the planner's), and against
the vehicle's position; a refused path is logged, counted and not sent. An auto-upload
plan is checked as it arrives, too, so that an invalid one neither cancels the upload of
a valid route nor, arriving during a replan, takes the place of its pause or replacement.
Before the first map only the start is checked. The geodetic origin comes from
``origin_lat/lon/alt`` (no default: uploads are refused until it is set) or, with
``origin_source``, from the vehicle. SIGINT and SIGTERM cancel a running upload (the
vehicle is told MAV_MISSION_OPERATION_CANCELLED) and exit with code 0.

The vehicle's pose. ``GLOBAL_POSITION_INT`` (asked for at ``telemetry_rate`` when the
vehicle does not send it) becomes ``vehicle_pose`` (geometry_msgs/PoseStamped, on each
fix) and, with ``publish_vehicle_tf``, TF ``map_frame -> vehicle_frame`` (``/tf``). The
TF is re-stamped every 50 ms from the last fix while that fix is younger than
``telemetry_timeout``, so that the planner's ``transform_tolerance`` (0.3 s) holds when
telemetry datagrams are lost (at 20 % loss, gaps of several periods are common); the pose
is then at most ``telemetry_timeout`` old, and /diagnostics says how old
(``position_age``). Past that the TF stops (the planner answers TF_ERROR, not a plan from
an old pose) and /diagnostics says telemetry is stale.
Mission progress (current item, items reached, distance left) is logged and reported.

Replanning (``replan_on_map_change``). While a mission the bridge uploaded is flown,
each new map checks the remaining route (vehicle -> current item -> ... -> last) with the
planner's test. Blocked: ``compute_path_to_pose`` (``use_start`` false: from the TF the
bridge publishes) to the mission's last waypoint; the path, checked on the newest map, is
uploaded (fence first with ``fence_on_upload``) and then MISSION_SET_CURRENT names its
first waypoint. That is the rule whatever the autopilot does with the index of a new
mission (ArduPilot keeps the old one, PX4 resets it to 0): the vehicle flies the new route
from its start, which is where the vehicle was when the planner planned. A map that
arrives during a replan restarts it. No path: ``MAV_CMD_DO_PAUSE_CONTINUE`` param1 0
(``pause_on_no_path``); when a later map gives a path, it is uploaded and param1 1
continues. The planner publishes the replacement on ``plan`` too; the bridge does not
upload it twice.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
import logging
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from igwo_planner import collision
from igwo_planner.fence import build_fence
from igwo_planner.mission import command, path_guard
from igwo_planner.mission.fence_items import fence_to_polygons
from igwo_planner.mission.items import GeoOrigin, path_to_items
from igwo_planner.mission.link import VehicleLink
from igwo_planner.mission.origin import fetch_origin
from igwo_planner.mission.progress import MissionProgress
from igwo_planner.mission.protocol import MissionClient, MissionError
from igwo_planner.mission.replan import PAUSE, PLAN, Replanner, UPLOAD
from igwo_planner.mission.session import VehicleSession
from igwo_planner.mission.telemetry import describe, Fix, PositionFilter
from igwo_planner.mission.upload import upload as upload_items, upload_fence
from igwo_planner.ros import bridge_parameters, convert, entry, parameter_table
from igwo_planner.ros.bridge_diagnostics import UploadStatus, VehicleStatus
from igwo_planner.ros.bridge_parameters import PARAMETERS
from igwo_planner.ros.grid_parameters import grid_options
from igwo_planner.ros.map_snapshot import MapSnapshot, UpdateError
from igwo_planner.ros.publishing import publish
from igwo_planner.ros.qos import (
    DIAGNOSTICS_QOS, MAP_QOS, MAP_UPDATES_QOS, PATH_QOS, POSE_QOS)
from igwo_planner.ros.scheduling import Job, Scheduler
from igwo_planner.ros.tf_buffer import stamp_ns
from igwo_planner.ros.vehicle_pose import pose_msg, tf_msg, TF_QOS
from map_msgs.msg import OccupancyGridUpdate
from nav2_msgs.action import ComputePathToPose
from nav_msgs.msg import OccupancyGrid, Path
import numpy as np
from rclpy.action import ActionClient
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage

NODE_NAME = 'mission_bridge'
# The names the tests and tools/ import: the plan subscription's QoS is qos.PATH_QOS, as
# the planner publishes it (a volatile subscription also matches a transient-local one).
PLAN_QOS = PATH_QOS
TF_PERIOD = 0.05  # s between re-stamped TFs (see the module docstring)
REPLAN_POLL = 0.02  # s between looks at the planner's answer
NO_PATH_RETRY = 1.0  # s between plans asked while no path is left (see mission.replan)


@dataclass(frozen=True)
class Upload:
    """What one worker job sends: a mission ('plan'), a 'replan', a 'fence' or a 'pause'."""

    kind: str
    points: np.ndarray | None = None
    resume: bool = False  # a replan that ends a pause continues the mission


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
    Node ``mission_bridge``: plans in, verified missions out; the vehicle's pose back.

    The latest plan, map snapshot and fix are plain attributes, replaced whole by their
    callbacks and read once per use.
    """

    def __init__(self, **kwargs: Any) -> None:
        """Declare parameters, topics, services; open the link and start the worker."""
        super().__init__(NODE_NAME, **kwargs)
        self._values = parameter_table.declare(self, PARAMETERS, bridge_parameters.refusal)
        values = self._values()
        self._plan: np.ndarray | None = None
        self._snapshot: MapSnapshot | None = None
        self._map_version = 0
        self._replan_path: np.ndarray | None = None  # the replacement being uploaded
        self._held_plan: np.ndarray | None = None    # a plan that came during a replan
        self._answer: np.ndarray | None = None       # the planner's last replan answer
        # A replan's answer switches the replan state before its path is recorded, and the
        # planner publishes that path on `plan` too: the two are decided one at a time.
        self._plans_lock = threading.Lock()
        self._replan_asked = 0.0
        self._wanted: int | None = None   # the map version a plan is to be asked on
        self._recheck = False  # a mission just went up: check it on the newest map
        self._asked: tuple[int, Any, Any] | None = None  # (version, goal future, result)
        self._watched: tuple | None = None           # the PositionFilter's settings
        self._stale_logged = True
        self._foreign_logged = 0  # positions of other ids already told in the log
        name = self.get_fully_qualified_name()
        self._status = UploadStatus(name, lambda: str(self._values()['connection']))
        self._vehicle = VehicleStatus(name)
        self._replanner = Replanner()
        self._session = VehicleSession(self._on_fix, self._on_position_refused,
                                       self._on_progress)
        self._jobs = Scheduler(self._run, self._on_worker_error, name='mission-upload',
                               preempt=False)
        self._log_handler = _RosLogHandler(self)
        logging.getLogger('igwo_planner.mission').addHandler(self._log_handler)
        self._diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
        self._tf_pub = self.create_publisher(TFMessage, '/tf', TF_QOS)
        self._pose_pub = self.create_publisher(PoseStamped, 'vehicle_pose', POSE_QOS)
        self.create_subscription(Path, 'plan', self._on_plan, PLAN_QOS)
        # rclpy's ActionClient is not thread-safe (ros2/rclpy#1123: a response taken while
        # another thread's send_goal_async has not registered its request is dropped), so
        # everything that asks the planner runs in one mutually exclusive group with it,
        # and its futures are polled there (a done callback would run on any thread).
        replan_group = MutuallyExclusiveCallbackGroup()
        self.create_subscription(OccupancyGrid, 'map', self._on_map, MAP_QOS,
                                 callback_group=replan_group)
        # Nav2's costmap convention, as the planner: the updates of map topic X on X_updates.
        self.create_subscription(OccupancyGridUpdate, self.resolve_topic_name('map') +
                                 '_updates', self._on_map_update, MAP_UPDATES_QOS,
                                 callback_group=replan_group)
        for service, kind in (('upload_mission', 'plan'), ('upload_fence', 'fence')):
            self.create_service(Trigger, service, partial(self._on_service, kind),
                                callback_group=MutuallyExclusiveCallbackGroup())
        self._planner = ActionClient(self, ComputePathToPose, 'compute_path_to_pose',
                                     callback_group=replan_group)
        self.create_timer(float(values['diagnostics_period']), self._tick,
                          callback_group=replan_group)
        self.create_timer(REPLAN_POLL, self._replan_step, callback_group=replan_group)
        self.create_timer(TF_PERIOD, self._restamp)
        self._jobs.start()
        self._jobs.background('link', self._open_link)
        self.get_logger().info(
            f'mission bridge on {values["connection"]} (target {values["target_system"]}/'
            f'{values["target_component"]}, autopilot {values["autopilot"]}, verify '
            f'{values["verify"]}, replan_on_map_change {values["replan_on_map_change"]})')

    # -- input ----------------------------------------------------------------------------

    def _on_plan(self, msg: Path) -> None:
        try:
            points = convert.plan_points(msg, self._values()['map_frame'])
        except convert.MessageError as exc:
            self._status.plan_refused(str(exc))
            self.get_logger().error(f'plan refused: {exc}')
            self._publish_diagnostics()
            return
        self._plan = points
        self._status.plan_received(len(points))
        self.get_logger().info(f'plan with {len(points)} poses received')
        if not self._values()['auto_upload']:
            return
        refused = self._refusal(points, self._values())
        with self._plans_lock:
            if any(route is not None and np.array_equal(route, points)
                   for route in (self._replan_path, self._answer)):
                self.get_logger().info("plan is the replan's own route: not uploaded again")
            elif refused:
                # At once: held, it would displace the replan's decision (a pause, a
                # replacement); queued, it would cancel the upload of a valid route.
                self._report_refusal('auto_upload', f'path refused: {refused}; nothing sent')
            elif self._replanner.state == 'planning':
                self._held_plan = points  # ours or someone's: told at the replan's result
            else:
                self._jobs.submit(Upload('plan', points), 'auto_upload')

    def _on_map(self, msg: OccupancyGrid) -> None:
        """Take a full map as the planner does (same snapshot, same Grid options)."""
        values = self._values()
        frame_id = msg.header.frame_id or values['map_frame']
        try:
            args = convert.occupancy_grid_args(msg)
            if self._snapshot is not None and self._snapshot.same(args, frame_id):
                return  # a re-publication: nothing changed
            snapshot = MapSnapshot(args, frame_id, grid_options(values),
                                   stamp_ns(msg.header.stamp))
        except ValueError as exc:  # MessageError, InvalidMapError
            self.get_logger().error(f'map refused: {exc}')
            return
        self._use_map(snapshot, values)

    def _on_map_update(self, msg: OccupancyGridUpdate) -> None:
        """Apply a costmap update window, as the planner does (MapSnapshot.updated)."""
        current, values = self._snapshot, self._values()
        try:
            if current is None:
                raise UpdateError('no full map received yet')
            if (msg.header.frame_id or current.frame_id) != current.frame_id:
                raise UpdateError(f"it is in frame '{msg.header.frame_id}' but the map is in "
                                  f"'{current.frame_id}'")
            snapshot = current.updated(int(msg.x), int(msg.y), int(msg.width),
                                       int(msg.height), msg.data, stamp_ns(msg.header.stamp))
        except UpdateError as exc:
            self.get_logger().error(f'map update refused: {exc}')
            return
        self._use_map(snapshot, values)

    def _use_map(self, snapshot: MapSnapshot, values: dict[str, Any]) -> None:
        self._snapshot = snapshot
        self._map_version += 1
        self._status.map_received(int(snapshot.args['width'] * snapshot.args['height']))
        if values['replan_on_map_change']:
            self._check_route(values)

    def _on_service(self, kind: str, request: Trigger.Request,
                    response: Trigger.Response) -> Trigger.Response:
        """Hand the upload to the worker and wait for it (this group runs one at a time)."""
        plan = self._plan
        if kind == 'plan' and plan is None:
            response.success = False
            response.message = "no plan received yet on 'plan' (in the map frame)"
            return response
        source = 'upload_mission' if kind == 'plan' else 'upload_fence'
        answer = self._jobs.call(Job(goal=Upload(kind, plan), source=source, service=True))
        if answer is None:
            response.success = False
            response.message = ('mission bridge shutting down' if self._shutting_down() else
                                'upload failed unexpectedly (see the log)')
        else:
            response.success, response.message = answer
        return response

    # -- telemetry (on the link's reader thread) ----------------------------------------------

    def _on_fix(self, fix: Fix) -> None:
        values, stamp = self._values(), self.get_clock().now().to_msg()
        publish(self._pose_pub, pose_msg(fix, values['map_frame'], stamp), self.get_logger(),
                self._shutting_down)
        if self._stale_logged:
            self._stale_logged = False
            self.get_logger().info(f'vehicle position: ({fix.x:.2f}, {fix.y:.2f}) m')
        self._publish_tf(fix, values, stamp)

    def _on_position_refused(self, reason: str, msg: Any) -> None:
        self.get_logger().warning(describe(reason, msg.lat, msg.lon))

    def _on_progress(self, event: str, progress: MissionProgress) -> None:
        fix = self._fresh_fix()
        left = '' if fix is None else f', {progress.distance_left(fix.xy):.1f} m left'
        if event == 'current':
            self.get_logger().info(f'mission: flying to item {progress.current} (last '
                                   f'{progress.last_seq}){left}')
        else:
            self.get_logger().info(f'mission: item {progress.reached} reached '
                                   f'({progress.items_reached} so far){left}')
        if progress.finished:
            self._replanner.mission_finished()
            self.get_logger().info('mission: last item reached')

    def _fresh_fix(self) -> Fix | None:
        position_filter = self._session.filter
        return None if position_filter is None else position_filter.fresh(time.monotonic())

    def _publish_tf(self, fix: Fix, values: dict[str, Any], stamp: Any) -> None:
        if values['publish_vehicle_tf']:
            publish(self._tf_pub, tf_msg(fix, values['map_frame'], values['vehicle_frame'],
                                         stamp), self.get_logger(), self._shutting_down)

    def _restamp(self) -> None:
        fix = self._fresh_fix()
        if fix is not None:
            self._publish_tf(fix, self._values(), self.get_clock().now().to_msg())
        elif not self._stale_logged and self._session.filter is not None:
            self._stale_logged = True
            self.get_logger().warning(
                f'vehicle position stale (none valid for telemetry_timeout '
                f'{self._values()["telemetry_timeout"]:g} s): TF {self._values()["vehicle_frame"]}'
                ' stopped')

    def _watch(self, origin: GeoOrigin, values: dict[str, Any]) -> None:
        """Check positions against `origin` (a new filter only when a setting changed)."""
        key = (origin, values['max_vehicle_speed'], values['telemetry_timeout'])
        if key != self._watched:
            self._watched = key
            self._session.watch_position(PositionFilter(
                origin, max_speed=values['max_vehicle_speed'],
                timeout=values['telemetry_timeout']))

    # -- replanning (executor callbacks) --------------------------------------------------

    def _check_route(self, values: dict[str, Any]) -> None:
        """Check the route the replanner watches on the newest map; plan if it is blocked."""
        snapshot, version = self._snapshot, self._map_version
        route = self._watched_route()
        blocked = route is not None and snapshot is not None and collision.invalid_pose_indices(
            snapshot.grid(grid_options(values)), route).size > 0
        self._replanner.pause_on_no_path = values['pause_on_no_path']
        if self._replanner.map_changed(version, blocked) == PLAN:
            self._ask_planner(version)
            self._replan_step()  # at once: this callback is in the replan group

    def _watched_route(self) -> np.ndarray | None:
        if self._replanner.state == 'uploading':
            return self._replan_path
        progress, fix = self._session.progress, self._fresh_fix()
        if progress is None:
            return None
        if fix is None:
            return progress.points[progress.next_index():]
        return progress.remaining_route(fix.xy)

    def _ask_planner(self, version: int) -> None:
        """Ask for a plan on map `version` (sent from the replan group: now or next poll)."""
        self._wanted = version
        self._replan_asked = time.monotonic()

    def _replan_step(self) -> None:
        """Send the wanted plan request, or move the one asked along (in the replan group)."""
        if self._recheck:
            # A map that came while the mission was going up was not checked against it.
            self._recheck = False
            values = self._values()
            if values['replan_on_map_change']:
                self._check_route(values)
        if self._wanted is not None:
            version, self._wanted = self._wanted, None
            progress = self._session.progress
            goal = ComputePathToPose.Goal(use_start=False)
            goal.goal.header.frame_id = self._values()['map_frame']
            goal.goal.header.stamp = self.get_clock().now().to_msg()
            goal.goal.pose.position.x, goal.goal.pose.position.y = (
                float(v) for v in progress.goal)
            goal.goal.pose.orientation.w = 1.0
            self.get_logger().info(f'route blocked on map {version}: replanning to '
                                   f'({progress.goal[0]:.2f}, {progress.goal[1]:.2f})')
            self._asked = (version, self._planner.send_goal_async(goal), None)
            return
        if self._asked is None:
            return
        version, sent, result = self._asked
        if result is None and sent.done():
            handle = sent.result()
            if handle is None or not handle.accepted:
                self._asked = None
                self._plan_done(version, None, 'the planner refused the goal')
            else:
                self._asked = (version, sent, handle.get_result_async())
        elif result is not None and result.done():
            self._asked = None
            answer = result.result().result
            if answer.error_code == 0 and answer.path.poses:
                self._plan_done(version, convert.path_to_array(answer.path), '')
            else:
                self._plan_done(version, None,
                                answer.error_msg or f'error {answer.error_code}')

    def _plan_done(self, version: int, path: np.ndarray | None, why: str) -> None:
        values, newest = self._values(), self._map_version
        refused = '' if path is None else self._refusal(path, values)
        with self._plans_lock:
            if path is not None:
                self._answer = path
            action = self._replanner.plan_result(version, path is not None, not refused,
                                                 newest)
            held, self._held_plan = self._held_plan, None
            if held is not None and not (path is not None and np.array_equal(held, path)):
                late = self._refusal(held, values)  # a map may have come since it was held
                if not late:
                    self._jobs.submit(Upload('plan', held), 'auto_upload')  # someone's, newer
                    return
                self._report_refusal('auto_upload', f'path refused: {late}; nothing sent')
            if action == UPLOAD:
                self._replan_path = path
                self._jobs.submit(Upload('replan', path, resume=self._replanner.paused),
                                  'replan', cancel_service=True)
        if action == PLAN:
            self.get_logger().info(f'replacement route refused ({refused}): planning again')
            self._ask_planner(newest)
        elif action == PAUSE:
            self.get_logger().warning(f'no replacement route ({why or refused}): pausing')
            self._jobs.submit(Upload('pause'), 'pause', cancel_service=True)

    def _refusal(self, points: np.ndarray, values: dict[str, Any]) -> str:
        snapshot, fix = self._snapshot, self._fresh_fix()
        grid = None if snapshot is None else snapshot.grid(grid_options(values))
        return path_guard.refusal(grid, points, None if fix is None else fix.xy,
                                  values['max_start_distance'])

    # -- worker -----------------------------------------------------------------------------

    def _open_link(self) -> None:
        """Open the link at start, and watch positions once the origin is known."""
        values = self._values()
        try:
            link = self._session.link(bridge_parameters.link_config(values))
            self._watch(self._origin(values, link, lambda: self._jobs.stopping)[0], values)
        except (MissionError, ValueError) as exc:
            self.get_logger().warning(f'vehicle link: {exc} (retried at the next upload)')

    def _origin(self, values: dict[str, Any], link: VehicleLink, cancel: Any
                ) -> tuple[GeoOrigin, str]:
        """Return the map origin and where it came from (the parameters or the vehicle)."""
        source = values['origin_source']
        if source == 'parameters':
            origin = bridge_parameters.parameter_origin(values)
            return origin, (f'lat {origin.lat:.7f} lon {origin.lon:.7f} alt '
                            f'{origin.alt:.2f} m (parameters)')
        fetched = fetch_origin(link, source, cancel)
        return fetched.origin, fetched.describe()

    def _upload_fence(self, values: dict[str, Any], origin: GeoOrigin, link: VehicleLink,
                      plan: np.ndarray | None, cancel: Any) -> str:
        """
        Build the fence of the latest map and upload it; return the outcome's line.

        ``plan`` is the mission's path, or the latest plan for a fence alone: the
        'free_space' inclusion fences in the free space that holds its start.
        """
        snapshot = self._snapshot
        if snapshot is None:
            raise ValueError("no map received yet on 'map' to build the fence from")
        fence = build_fence(snapshot.grid(grid_options(values)),
                            margin=values['fence_margin'] or None,
                            max_vertices=values['fence_max_vertices'],
                            inclusion=values['fence_inclusion'],
                            start=None if plan is None else tuple(plan[0, :2]))
        result = upload_fence(fence_to_polygons(fence, origin), link, verify=values['verify'],
                              cancel=cancel)
        self._status.fence_uploaded(fence.vertex_count)
        return (f'{result.message} (1 {fence.kind} inclusion + {len(fence.exclusions)} '
                f'exclusion polygons, '
                f'{fence.area_given_up:.2f} m2 of free area given up)')

    def _run(self, job: Job) -> None:
        """Run one job on the worker: fence and/or mission, or a pause; a service's answer."""
        upload: Upload = job.goal
        values = self._values()

        def cancel() -> bool:
            return self._jobs.canceled(job)

        if upload.kind == 'pause':
            self._command(values, hold=True, cancel=cancel)
            return
        started = time.monotonic()
        self._status.upload_started()
        where, result, lines = '', None, []
        try:
            link = self._session.link(bridge_parameters.link_config(values))
            origin, where = self._origin(values, link, cancel)
            self._watch(origin, values)
            mission, _ = bridge_parameters.configs(values, origin)
            refused = '' if upload.kind == 'fence' else self._refusal(upload.points, values)
            if refused:
                self._refuse(job, f'path refused: {refused}; nothing sent')
                return
            if upload.kind == 'fence' or values['fence_on_upload']:
                lines.append(self._upload_fence(
                    values, origin, link, self._plan if upload.kind == 'fence' else
                    upload.points, cancel))
            if upload.kind != 'fence':
                items = path_to_items(upload.points, mission)
                resume = upload.resume or self._replanner.paused
                if upload.kind == 'plan':
                    # Watched from the start of its upload: a map that blocks it while it is
                    # read back (seconds on a lossy link) acts at once, not after.
                    self._watch_mission(items, origin, mission.autopilot, upload.points)
                result = upload_items(items, link, autopilot=mission.autopilot,
                                      verify=values['verify'], cancel=cancel)
                lines.append(result.message)
                self._flown(upload, items, origin, mission.autopilot, link, cancel, values,
                            resume, lines)
        except (MissionError, ValueError) as exc:
            why = 'superseded by a newer route' if cancel() and not self._jobs.stopping \
                else exc
            message = f'{"fence " if upload.kind == "fence" else ""}upload failed: {why}' + (
                f' (origin {where})' if where else '')
            job.response = (False, message)
            self._status.upload_failed(message, time.monotonic() - started, where)
            self.get_logger().error(f'{job.source}: {message}')
            if upload.kind == 'replan' and not cancel() and (
                    self._replanner.upload_result(False) == PAUSE):
                self._command(values, hold=True, cancel=cancel)
            elif upload.kind == 'plan' and not cancel():
                self._replanner.mission_finished()  # what the vehicle flies is unknown
        else:
            message = '; '.join(lines) + f' (origin {where})'
            job.response = (True, message)
            self._status.upload_succeeded(result, message, time.monotonic() - started, where)
            self.get_logger().info(f'{job.source}: {message}')
        self._publish_diagnostics()

    def _watch_mission(self, items: list, origin: GeoOrigin, autopilot: str,
                       path: np.ndarray) -> None:
        """Watch a mission of ours on the newest map (see _replan_step) as it goes up."""
        self._session.progress = MissionProgress.of_items(items, origin, autopilot,
                                                          live=False, path=path)
        self._replanner.mission_started()
        self._recheck = True

    def _flown(self, upload: Upload, items: list, origin: GeoOrigin, autopilot: str,
               link: VehicleLink, cancel: Any, values: dict[str, Any], resume: bool,
               lines: list[str]) -> None:
        """
        Have the vehicle fly the mission that went up (a replacement from its start).

        A vehicle the bridge paused for want of a path continues, unless a decision taken
        during this upload paused it again.
        """
        if upload.kind != 'replan':
            self._session.progress.live = True  # the vehicle holds it: its reports count
        else:
            progress = MissionProgress.of_items(items, origin, autopilot, path=upload.points)
            self._session.progress = progress
            first = int(progress.seqs[0])
            MissionClient(link, cancel).set_current(first)
            lines.append(f'current item set to {first}')
            self._replanner.upload_result(True)
            self._replan_path = None
            self._recheck = True
        if resume and not self._replanner.paused:
            self._command(values, hold=False, cancel=cancel)
            lines.append('mission continued')

    def _command(self, values: dict[str, Any], hold: bool, cancel: Any) -> None:
        """Pause the vehicle (hold) or continue its mission; log and report the outcome."""
        what = 'pause (DO_PAUSE_CONTINUE 0)' if hold else 'continue (DO_PAUSE_CONTINUE 1)'
        try:
            command.pause(self._session.link(bridge_parameters.link_config(values)), hold,
                          cancel)
        except MissionError as exc:
            self.get_logger().error(f'{what} failed: {exc}')
        else:  # rclpy fixes the severity of a log call site: two calls
            if hold:
                self.get_logger().warning(f'vehicle told to {what}')
            else:
                self.get_logger().info(f'vehicle told to {what}')
        self._publish_diagnostics()

    def _refuse(self, job: Job, message: str) -> None:
        job.response = (False, message)
        if job.goal.kind == 'replan':
            self._replan_path = None
        self._report_refusal(job.source, message)

    def _report_refusal(self, source: str, message: str) -> None:
        # A warning, not an error: a route published before the newest map is refused as
        # a matter of course while the map changes, and nothing was sent.
        self._status.path_refused(message)
        self.get_logger().warning(f'{source}: {message}')
        self._publish_diagnostics()

    def _on_worker_error(self, exc: Exception) -> None:
        self._status.upload_failed(f'internal error: {exc!r}', 0.0)
        self.get_logger().error(f'upload failed unexpectedly: {exc!r}')
        self._publish_diagnostics()

    # -- output, shutdown -------------------------------------------------------------------

    def _tick(self) -> None:
        """Once per diagnostics period: keep telemetry coming, time out a replan, report."""
        values = self._values()
        self._session.keep_streaming(values['telemetry_rate'])
        link = self._session.current_link
        foreign = 0 if link is None else link.foreign['GLOBAL_POSITION_INT']
        if foreign < self._foreign_logged:  # a reopened link counts afresh
            self._foreign_logged = 0
        if foreign > self._foreign_logged:
            self.get_logger().warning(
                f'{foreign - self._foreign_logged} vehicle positions from another system or '
                f'component than {link.who()} ignored')
            self._foreign_logged = foreign
        if self._session.current_link is None or self._session.filter is None:
            self._jobs.background('link', self._open_link)
        waited = time.monotonic() - self._replan_asked
        if self._replanner.state == 'planning' and waited > values['replan_timeout']:
            self._plan_done(self._replanner.version, None, 'the planner did not answer')
        elif waited >= NO_PATH_RETRY and self._replanner.retry(self._map_version) == PLAN:
            self._ask_planner(self._map_version)  # no path yet: maybe on an older map
        self._publish_diagnostics()

    def _vehicle_values(self) -> tuple[int, str, dict[str, str]]:
        position_filter, progress = self._session.filter, self._session.progress
        link, fix = self._session.current_link, self._fresh_fix()
        counts = {} if position_filter is None else position_filter.counts
        replanner = self._replanner
        values = {'positions_accepted': str(counts.get('accepted', 0)),
                  'positions_out_of_range': str(counts.get('out_of_range', 0)),
                  'positions_jump': str(counts.get('jump', 0)),
                  'positions_foreign': str(0 if link is None else
                                           link.foreign['GLOBAL_POSITION_INT']),
                  'x': '' if fix is None else f'{fix.x:.2f}',
                  'y': '' if fix is None else f'{fix.y:.2f}',
                  # The TF and a plan from the vehicle carry this fix: how far behind it is.
                  'position_age': '' if fix is None else
                  f'{time.monotonic() - fix.received:.2f}',
                  'current_item': '' if progress is None else str(progress.current),
                  'items_reached': '0' if progress is None else str(progress.items_reached),
                  'distance_left': '' if progress is None or fix is None else
                  f'{progress.distance_left(fix.xy):.1f}',
                  'replan_state': replanner.state, 'replans': str(replanner.replans),
                  'pauses': str(replanner.pauses), 'paused': str(replanner.paused).lower()}
        if replanner.paused:
            return DiagnosticStatus.WARN, 'vehicle paused: no route to the goal', values
        if fix is None and counts.get('accepted', 0):
            return DiagnosticStatus.WARN, 'telemetry stale: no valid position', values
        if fix is None:
            return DiagnosticStatus.OK, 'no telemetry yet', values
        return DiagnosticStatus.OK, f'vehicle at ({fix.x:.2f}, {fix.y:.2f})', values

    def _shutting_down(self) -> bool:
        return self._jobs.stopping or not self.context.ok()

    def _publish_diagnostics(self) -> None:
        self._vehicle.update(*self._vehicle_values())
        stamp = self.get_clock().now().to_msg()
        msg = self._status.array(stamp)
        msg.status.extend(self._vehicle.array(stamp).status)
        publish(self._diag_pub, msg, self.get_logger(), self._shutting_down)

    def destroy_node(self) -> None:
        """Stop the worker (a running upload is canceled) and close the link."""
        self._jobs.stop()
        self._session.close()
        logging.getLogger('igwo_planner.mission').removeHandler(self._log_handler)
        super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of `ros2 run igwo_planner mission_bridge`; exits 0 on SIGINT / SIGTERM."""
    entry.run(MissionBridgeNode, NODE_NAME, num_threads=3, args=args)


if __name__ == '__main__':
    main()
