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
The planner as Nav2's planner_server, over real DDS: a Nav2 client's view of it.

The installed `planner` runs in its own process (as in test_planner_node, whose probe and
process fixtures these tests share); the test side uses real rclpy ActionClients of
nav2_msgs' ComputePathToPose / ComputePathThroughPoses, the IsPathValid service, and the
lifecycle_msgs services a lifecycle manager calls. Also here: reading a Nav2 global
costmap (the costmap_2d publisher's QoS and cost values).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
import time
from typing import Any

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from igwo_planner import collision
from igwo_planner.planning import Reason
from igwo_planner.ros import convert
from igwo_planner.ros.nav2_actions import CODES, error_code
from igwo_planner.ros.qos import MAP_QOS, PATH_QOS
from igwo_planner.testing.messages import make_map, pose
from igwo_planner.testing.probe import ProbeNode
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav2_msgs.action import ComputePathThroughPoses, ComputePathToPose
from nav2_msgs.srv import IsPathValid
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from test_planner_node import (
    assert_good_path, first_plan, GOAL, grid_of, PLAN_S, Planners, Probe, START, STARTUP_S,
    wait_for_planner)

pytestmark = pytest.mark.ros

TO_POSE = ComputePathToPose.Result
THROUGH = ComputePathThroughPoses.Result
# Long enough that a plan is still running when the test cancels or preempts it; the time
# limit ends it (anytime: the best path so far) if nothing does.
LONG = {'iterations': 100000, 'stall_iterations': 0, 'agents': 60, 'max_planning_time': 4.0}
# What nav2_costmap_2d's Costmap2DPublisher offers on global_costmap/costmap.
NEAR = (2.0, 5.0)  # in straight view of START: planned at once, whatever the iterations
COSTMAP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Nav2Client:
    """The probe's action clients, as a Nav2 client (BT navigator, simple commander) has."""

    def __init__(self, probe: Probe) -> None:
        self.probe = probe
        self.clients = {
            ComputePathToPose: ActionClient(probe.node, ComputePathToPose,
                                            'compute_path_to_pose'),
            ComputePathThroughPoses: ActionClient(probe.node, ComputePathThroughPoses,
                                                  'compute_path_through_poses')}

    def on_spin_thread(self, call: Any, *args: Any) -> Any:
        """Make an ActionClient request on the probe's spin thread (see ProbeNode)."""
        return self.probe.on_spin_thread(call, *args, timeout=STARTUP_S)

    def send(self, goal: Any, accepted: bool = True) -> Any:
        """Send `goal` (a Goal message) and return its goal handle, accepted (or not)."""
        client = self.clients[ComputePathToPose if isinstance(goal, ComputePathToPose.Goal)
                              else ComputePathThroughPoses]
        assert client.wait_for_server(timeout_sec=STARTUP_S), 'the action server is not up'
        handle = wait(self.on_spin_thread(client.send_goal_async, goal), STARTUP_S,
                      'the goal response')
        assert handle.accepted == accepted, f'the goal was {"not " * accepted}accepted'
        return handle

    def cancel(self, handle: Any) -> Any:
        """Request the cancel of a goal and return the cancel response."""
        return wait(self.on_spin_thread(handle.cancel_goal_async), 5.0, 'the cancel response')

    def result(self, handle: Any, timeout: float = PLAN_S) -> tuple[int, Any]:
        """Return (status, result) of an accepted goal."""
        response = wait(self.on_spin_thread(handle.get_result_async), timeout, 'the result')
        return response.status, response.result

    def plan(self, goal: Any, timeout: float = PLAN_S) -> tuple[int, Any]:
        return self.result(self.send(goal), timeout)


def wait(future: Any, timeout: float, what: str) -> Any:
    return ProbeNode.wait_future(future, timeout, what)


def to_pose(goal: tuple[float, float], start: tuple[float, float] | None = START,
            planner_id: str = '') -> ComputePathToPose.Goal:
    return ComputePathToPose.Goal(goal=pose(*goal), start=pose(*(start or (0.0, 0.0))),
                                  use_start=start is not None, planner_id=planner_id)


def through(goals: list[tuple[float, float]],
            start: tuple[float, float] = START) -> ComputePathThroughPoses.Goal:
    return ComputePathThroughPoses.Goal(goals=[pose(*g) for g in goals], start=pose(*start),
                                        use_start=True, planner_id='GridBased')


def steps(path: np.ndarray) -> np.ndarray:
    return np.hypot(*np.diff(path, axis=0).T)


@dataclass
class Graph:
    """One test's ROS graph: the probe, the planner processes, the probe's Nav2 clients."""

    probe: Probe
    planners: Planners
    nav2: Nav2Client


@pytest.fixture
def graph(ros_env: dict[str, str], tmp_path: Path) -> Iterator[Graph]:
    """test_planner_node's probe and planners fixtures, with the action clients."""
    probe = Probe()
    planners = Planners(ros_env, tmp_path)
    try:
        yield Graph(probe, planners, Nav2Client(probe))
    finally:
        planners.stop_all()
        probe.close()


def up(probe: Probe, planners: Planners, map_msg: OccupancyGrid | None = None,
       **params: Any) -> Any:
    """Publish `map_msg` (latched) unless None, start a planner, wait for its services."""
    if map_msg is not None:
        probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(map_msg)
    process = planners.start(params=params)
    wait_for_planner(probe, planners)
    if map_msg is not None:  # latched, but it may arrive after the services are up
        probe.wait_for(lambda: first_plan(probe, START, NEAR), PLAN_S, 'the map to arrive')
    return process


def test_every_reason_maps_to_a_code_of_both_actions() -> None:
    for reason in [*(r.value for r in Reason), 'NO_MAP', 'NO_START', 'INVALID_CONFIG',
                   'INACTIVE', 'TF_ERROR', 'INVALID_PLANNER', 'NO_VIAPOINTS_GIVEN']:
        name = CODES.get(reason, 'UNKNOWN')
        if reason != 'NO_VIAPOINTS_GIVEN':  # through poses only
            assert error_code(TO_POSE, reason) == getattr(TO_POSE, name)
        assert error_code(THROUGH, reason) == getattr(THROUGH, name)
    placed = ('START_OUTSIDE_MAP', 'GOAL_OUTSIDE_MAP', 'START_OCCUPIED', 'GOAL_OCCUPIED',
              'TIMEOUT', 'NO_VALID_PATH')
    assert [error_code(TO_POSE, r) for r in placed] == list(range(203, 209))
    assert error_code(TO_POSE, 'NO_START') == TO_POSE.TF_ERROR == 202
    assert error_code(TO_POSE, 'INVALID_MAP') == error_code(TO_POSE, 'NO_MAP') == 200
    assert error_code(THROUGH, 'NO_VIAPOINTS_GIVEN') == 309
    assert error_code(THROUGH, 'GOAL_OCCUPIED') == 306


def test_compute_path_to_pose_succeeds_with_a_dense_path_also_published_on_plan(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    map_msg = make_map()
    plans = probe.collect(PathMsg, 'plan', PATH_QOS)
    up(probe, planners, map_msg)
    status, result = nav2.plan(to_pose(GOAL, planner_id='GridBased'))
    assert status == GoalStatus.STATUS_SUCCEEDED
    assert (result.error_code, result.error_msg) == (TO_POSE.NONE, '')
    elapsed = result.planning_time.sec + result.planning_time.nanosec * 1e-9
    assert 0.0 < elapsed < PLAN_S
    assert result.path.header.frame_id == 'map' and result.path.header.stamp.sec > 0
    assert all(p.header.frame_id == 'map' for p in result.path.poses)
    path = convert.path_to_array(result.path)
    assert_good_path(path, START, GOAL, grid_of(map_msg))
    assert steps(path).max() <= map_msg.info.resolution + 1e-6, 'poses more than a cell apart'
    assert steps(path).min() > 0.0
    yaws = [convert.yaw_from_quaternion(p.pose.orientation) for p in result.path.poses]
    np.testing.assert_allclose(yaws[:-1], convert.path_headings(path)[:-1], atol=1e-6)
    shown = probe.wait_for(lambda: plans and plans[-1], 5.0, 'the path on plan')
    np.testing.assert_allclose(convert.path_to_array(shown), path)


def test_path_resolution_asks_for_a_coarser_spacing(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    up(probe, planners, make_map(), path_resolution=1.0)
    status, result = nav2.plan(to_pose(GOAL))
    assert status == GoalStatus.STATUS_SUCCEEDED
    gaps = steps(convert.path_to_array(result.path))
    assert gaps.max() <= 1.0 + 1e-6 and gaps.max() > 0.5


def test_each_refusal_aborts_the_goal_with_its_error_code(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    walled = make_map([(7.0, 13.0, 7.0, 13.0), (16.0, 16.4, 0.0, 4.0),
                       (16.0, 20.0, 3.6, 4.0)])  # (18.5, 1.5) is walled off
    up(probe, planners, walled)
    cases = [
        (to_pose(GOAL, start=(-1.0, 2.0)), TO_POSE.START_OUTSIDE_MAP, 'start'),
        (to_pose((25.0, 2.0)), TO_POSE.GOAL_OUTSIDE_MAP, 'goal'),
        (to_pose(GOAL, start=(10.0, 10.0)), TO_POSE.START_OCCUPIED, 'start'),
        (to_pose((10.0, 10.0)), TO_POSE.GOAL_OCCUPIED, 'goal'),
        (to_pose((18.5, 1.5)), TO_POSE.NO_VALID_PATH, 'not reachable'),
        (to_pose(GOAL, planner_id='NavFn'), TO_POSE.INVALID_PLANNER, "'NavFn'"),
        (to_pose(GOAL, start=None), TO_POSE.TF_ERROR, 'no robot pose'),
        (ComputePathToPose.Goal(goal=pose(*GOAL, 'odom'), start=pose(*START), use_start=True),
         TO_POSE.TF_ERROR, "frame 'odom'"),
    ]
    for goal, code, needle in cases:
        status, result = nav2.plan(goal)
        assert (status, result.error_code) == (GoalStatus.STATUS_ABORTED, code), (
            code, result.error_msg)
        assert needle in result.error_msg and len(result.path.poses) == 0


def test_use_start_false_plans_from_the_tracked_start(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    map_msg = make_map()
    up(probe, planners, map_msg)
    status, result = nav2.plan(to_pose(GOAL, start=None))
    assert (status, result.error_code) == (GoalStatus.STATUS_ABORTED, TO_POSE.TF_ERROR)
    assert 'use_start is false' in result.error_msg
    start_pub = probe.publisher(PoseStamped, 'start_pose')
    probe.wait_matched(start_pub)
    start_pub.publish(pose(3.0, 1.0))
    time.sleep(0.3)
    goal = to_pose(GOAL, start=None)
    goal.start = pose(*START)  # ignored: use_start is false
    status, result = nav2.plan(goal)
    assert status == GoalStatus.STATUS_SUCCEEDED
    assert_good_path(convert.path_to_array(result.path), (3.0, 1.0), GOAL, grid_of(map_msg))


def test_no_map_is_unknown_with_the_reason(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    up(probe, planners)
    status, result = nav2.plan(to_pose(GOAL))
    assert (status, result.error_code) == (GoalStatus.STATUS_ABORTED, TO_POSE.UNKNOWN)
    assert 'no map' in result.error_msg


def test_a_cancel_stops_the_plan_and_the_goal_ends_canceled(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    progress = probe.collect(PathMsg, 'plan_progress', PATH_QOS)
    plans = probe.collect(PathMsg, 'plan', PATH_QOS)
    up(probe, planners, make_map(), **{**LONG, 'max_planning_time': 0.0})  # no time limit
    handle = nav2.send(to_pose(GOAL))
    probe.wait_for(lambda: progress, PLAN_S, 'the plan to run')
    began = time.monotonic()
    nav2.cancel(handle)
    status, _ = nav2.result(handle, 10.0)
    assert status == GoalStatus.STATUS_CANCELED
    assert time.monotonic() - began < 5.0, 'the optimizer did not stop'  # bench: ~ms
    assert not plans, 'a canceled plan was published'
    status, _ = nav2.plan(to_pose(NEAR))  # the worker is free again
    assert status == GoalStatus.STATUS_SUCCEEDED


def test_a_new_goal_preempts_the_running_one(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    progress = probe.collect(PathMsg, 'plan_progress', PATH_QOS)
    map_msg = make_map()
    up(probe, planners, map_msg, **LONG)
    first = nav2.send(to_pose(GOAL))
    probe.wait_for(lambda: progress, PLAN_S, 'the first plan to run')
    second = nav2.send(to_pose((18.0, 16.0)))
    status, result = nav2.result(first, 10.0)
    assert (status, result.error_code) == (GoalStatus.STATUS_ABORTED, TO_POSE.UNKNOWN)
    assert 'preempted' in result.error_msg
    status, result = nav2.result(second)
    assert status == GoalStatus.STATUS_SUCCEEDED
    assert_good_path(convert.path_to_array(result.path), START, (18.0, 16.0),
                     grid_of(map_msg))


def test_compute_path_through_poses_joins_the_legs(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    map_msg = make_map()
    up(probe, planners, map_msg)
    vias = [(18.0, 2.0), (18.0, 18.0), (2.0, 18.0)]
    status, result = nav2.plan(through(vias))
    assert (status, result.error_code) == (GoalStatus.STATUS_SUCCEEDED, THROUGH.NONE)
    path = convert.path_to_array(result.path)
    assert_good_path(path, START, vias[-1], grid_of(map_msg))
    for via in vias:
        assert np.hypot(*(path - via).T).min() < 1e-6, f'the path misses {via}'
    assert steps(path).min() > 0.0, 'a joint pose is repeated'
    assert steps(path).max() <= map_msg.info.resolution + 1e-6

    status, result = nav2.plan(through([]))
    assert (status, result.error_code) == (GoalStatus.STATUS_ABORTED,
                                           THROUGH.NO_VIAPOINTS_GIVEN)
    status, result = nav2.plan(through([(18.0, 2.0), (10.0, 10.0), (2.0, 18.0)]))
    assert (status, result.error_code) == (GoalStatus.STATUS_ABORTED, THROUGH.GOAL_OCCUPIED)
    assert 'leg 2 of 3' in result.error_msg


def test_is_path_valid_lists_the_poses_an_obstacle_cuts(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    map_msg = make_map()
    up(probe, planners, map_msg)
    _, planned = nav2.plan(to_pose(GOAL))
    answer = probe.call(IsPathValid, 'is_path_valid', IsPathValid.Request(path=planned.path))
    assert answer.is_valid and list(answer.invalid_pose_indices) == []
    straight = np.linspace(START, GOAL, 9)  # through the block at (7..13, 7..13)
    cut = convert.path_msg(straight, 'map', planned.path.header.stamp)
    answer = probe.call(IsPathValid, 'is_path_valid', IsPathValid.Request(path=cut))
    expected = collision.invalid_pose_indices(grid_of(map_msg), straight).tolist()
    assert not answer.is_valid and list(answer.invalid_pose_indices) == expected
    assert 2 in expected and 4 in expected and 0 not in expected
    answer = probe.call(IsPathValid, 'is_path_valid', IsPathValid.Request(path=PathMsg()))
    assert not answer.is_valid


def test_is_path_valid_without_a_map_is_invalid(
        graph: Graph) -> None:
    probe, planners = graph.probe, graph.planners
    process = up(probe, planners)
    path = convert.path_msg(np.array([START, GOAL]), 'map', pose(0, 0).header.stamp)
    answer = probe.call(IsPathValid, 'is_path_valid', IsPathValid.Request(path=path))
    assert not answer.is_valid
    probe.wait_for(lambda: 'is_path_valid: no map' in process.log(), 5.0,
                   'the log line')


def lifecycle(probe: Probe, transition: int | None = None) -> int:
    """Trigger `transition` (if given) and return the node's lifecycle state id."""
    if transition is not None:
        request = ChangeState.Request(transition=Transition(id=transition))
        assert probe.call(ChangeState, '/igwo_planner/change_state', request).success
    return probe.call(GetState, '/igwo_planner/get_state',
                      GetState.Request()).current_state.id


def test_a_managed_planner_plans_only_while_active(
        graph: Graph) -> None:
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(make_map())
    process = planners.start(params={'managed': True})
    wait_for_planner(probe, planners)

    def refuses() -> None:
        """Goals are rejected (Nav2's SimpleActionServer), make_plan answers empty."""
        nav2.send(to_pose(GOAL), accepted=False)
        nav2.send(through([GOAL]), accepted=False)
        assert len(probe.make_plan(pose(*START), pose(*GOAL))) == 0
    assert lifecycle(probe) == State.PRIMARY_STATE_UNCONFIGURED
    refuses()
    assert lifecycle(probe, Transition.TRANSITION_CONFIGURE) == State.PRIMARY_STATE_INACTIVE
    refuses()
    assert lifecycle(probe, Transition.TRANSITION_ACTIVATE) == State.PRIMARY_STATE_ACTIVE
    # The latched map may reach the planner after its activation: plan only once it has.
    probe.wait_for(lambda: 'map received' in process.log(), STARTUP_S,
                   'the latched map to reach the planner')
    status, result = nav2.plan(to_pose(GOAL))
    assert (status, result.error_code) == (GoalStatus.STATUS_SUCCEEDED, TO_POSE.NONE)
    assert len(probe.make_plan(pose(*START), pose(*GOAL))) >= 2
    assert lifecycle(probe, Transition.TRANSITION_DEACTIVATE) == State.PRIMARY_STATE_INACTIVE
    refuses()
    assert lifecycle(probe, Transition.TRANSITION_CLEANUP) == State.PRIMARY_STATE_UNCONFIGURED
    assert lifecycle(probe, Transition.TRANSITION_UNCONFIGURED_SHUTDOWN) == \
        State.PRIMARY_STATE_FINALIZED
    assert process.log().count('goal rejected: the planner is not active') == 6


def test_an_unmanaged_planner_has_no_lifecycle_services(
        graph: Graph) -> None:
    probe, planners = graph.probe, graph.planners
    up(probe, planners)
    names = dict(probe.node.get_service_names_and_types())
    assert '/igwo_planner/make_plan' in names or '/make_plan' in names
    assert '/igwo_planner/change_state' not in names


def costmap() -> OccupancyGrid:
    """
    Return a 20 m global costmap as Nav2 publishes it: lethal 100, inscribed 99, graded, -1.

    A band of cost 80 (x 9..11, y 0..16) crosses the direct route (2, 10) -> (18, 10); a
    lethal wall with its inscribed rim closes y 16..20 except a gap, and an unknown patch
    sits at the top left.
    """
    n, res = 100, 0.2
    centres = (np.arange(n) + 0.5) * res
    x, y = np.meshgrid(centres, centres)
    data = np.where((x > 4) & (x < 16), 20, 0)   # graded low cost: free at any threshold
    data = np.where((x >= 9) & (x < 11) & (y < 16), 80, data)
    data = np.where((x >= 9.4) & (x < 10.6) & (y >= 17), 100, data)
    data = np.where((x >= 9) & (x < 11) & (y >= 16.6) & (data != 100), 99, data)
    data = np.where((x < 3) & (y > 17), -1, data)
    return convert.occupancy_grid_msg(data.astype(np.int8).reshape(-1), n, n, res)


def test_a_nav2_global_costmap_is_read_through_a_remap_of_map(
        graph: Graph) -> None:
    probe, planners = graph.probe, graph.planners
    grid_msg = costmap()
    probe.publisher(OccupancyGrid, 'global_costmap/costmap', COSTMAP_QOS).publish(grid_msg)
    # As a Nav2 launch file remaps it: remappings=[('map', 'global_costmap/costmap')].
    # A costmap is inflated already (README): the planner adds nothing to it.
    process = planners.start(params={'occupied_threshold': 99, 'inflation_radius': 0.0},
                             remap={'map': 'global_costmap/costmap'})
    wait_for_planner(probe, planners)
    west, east = (2.0, 10.0), (18.0, 10.0)
    path = probe.wait_for(lambda: first_plan(probe, west, east), PLAN_S,
                          'a plan on the costmap')[0]
    # Threshold 99: lethal and inscribed cells are obstacles, graded cost (80) is not, so
    # the straight route through the band is the shortest.
    assert np.hypot(*np.diff(path, axis=0).T).sum() == pytest.approx(16.0, abs=1e-6)
    assert 'incompatible QoS' not in process.log()

    probe.call(SetParameters, '/igwo_planner/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name='occupied_threshold', value=ParameterValue(
            type=ParameterType.PARAMETER_INTEGER, integer_value=65))]))
    detour = probe.make_plan(pose(*west), pose(*east))
    # Threshold 65: the band (80) blocks; the way round is through the gap in the wall at
    # y 16..16.6, above the band and below the inscribed rim.
    assert len(detour) >= 2
    assert detour[:, 1].max() > 16.0 - 1e-6
    blocked = grid_of(grid_msg)  # threshold 65 and unknown-is-occupied: the defaults
    assert not collision.path_collides(blocked, detour)
    probe.call(SetParameters, '/igwo_planner/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name='occupied_threshold', value=ParameterValue(
            type=ParameterType.PARAMETER_INTEGER, integer_value=100))]))
    through_rim = probe.make_plan(pose(*west), pose(10.0, 16.8))
    assert len(through_rim) >= 2, 'threshold 100: an inscribed cell is free'
    assert len(probe.make_plan(pose(*west), pose(1.0, 19.0))) == 0, 'unknown is an obstacle'
