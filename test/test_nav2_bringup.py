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
The planner inside a standard Nav2 bringup, with Nav2's defaults: TF, bond, costmap updates.

The installed ``planner`` runs in its own process with nothing configured for this test
beyond the fast optimizer settings; the test plays the rest of the bringup over real DDS:
a TF broadcaster (a static map -> odom on ``/tf_static``, a moving odom -> base_link on
``/tf`` stamped now), the lifecycle manager's side of the bond, and a costmap publishing
update windows on ``map_updates``.
"""

from __future__ import annotations

from collections.abc import Iterator
import functools
import math
import threading
import time
from typing import Any

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped, TransformStamped
from igwo_planner.ros import convert
from igwo_planner.ros.bond_side import Bond
from igwo_planner.ros.qos import MAP_QOS
from igwo_planner.testing.messages import make_map, pose
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from map_msgs.msg import OccupancyGridUpdate
from nav2_msgs.action import ComputePathToPose
from nav2_msgs.srv import IsPathValid
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from test_nav2_actions import Graph, graph, through, to_pose, up  # noqa: F401 (a fixture)
from test_planner_node import (
    assert_good_path, first_plan, GOAL, grid_of, PLAN_S, Probe, START, STARTUP_S,
    wait_for_planner)
from tf2_msgs.msg import TFMessage

pytestmark = pytest.mark.ros

TO_POSE = ComputePathToPose.Result
HALF_CELL = 0.1  # make_map's cells are 0.2 m
# tf2_ros's QoS of the two topics
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)
TF_STATIC_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
# map -> odom: (4, 1), turned 90 degrees; so odom (ox, oy) is map (4 - oy, 1 + ox)
ODOM_IN_MAP = (4.0, 1.0, 90.0)


def odom_to_map(x: float, y: float) -> tuple[float, float]:
    return 4.0 - y, 1.0 + x


def transform(parent: str, child: str, x: float, y: float, yaw_deg: float,
              stamp: Any) -> TransformStamped:
    msg = TransformStamped()
    msg.header.frame_id, msg.child_frame_id, msg.header.stamp = parent, child, stamp
    msg.transform.translation.x, msg.transform.translation.y = x, y
    msg.transform.rotation = convert.quaternion_from_yaw(math.radians(yaw_deg))
    return msg


class Broadcaster:
    """The robot's TF as a Nav2 bringup has it: map -> odom static, odom -> base_link live."""

    def __init__(self, probe: Probe) -> None:
        self.probe = probe
        self.robot = (0.0, 0.0)  # base_link in odom
        self._static = probe.node.create_publisher(TFMessage, '/tf_static', TF_STATIC_QOS)
        self._dynamic = probe.node.create_publisher(TFMessage, '/tf', TF_QOS)
        self._timer: Any = None

    def start(self) -> None:
        """Latch map -> odom and send odom -> base_link at 20 Hz, stamped now."""
        now = self.probe.node.get_clock().now().to_msg()
        self._static.publish(TFMessage(transforms=[transform('map', 'odom', *ODOM_IN_MAP, now)]))
        self._timer = self.probe.node.create_timer(0.05, self._send)

    def _send(self) -> None:
        now = self.probe.node.get_clock().now().to_msg()
        self._dynamic.publish(TFMessage(transforms=[
            transform('odom', 'base_link', *self.robot, 0.0, now)]))

    def stop(self) -> None:
        """Stop the live link (as a bridge whose telemetry went stale)."""
        self.probe.node.destroy_timer(self._timer)


@pytest.fixture
def tf(graph: Graph) -> Iterator[Broadcaster]:  # noqa: F811
    broadcaster = Broadcaster(graph.probe)
    yield broadcaster


def starts_at(xy: tuple[float, float]) -> Any:
    return lambda path: len(path) > 0 and np.hypot(*(path[0] - xy)) <= HALF_CELL


def plan_from(nav2: Any, goal: Any, start: tuple[float, float]) -> Any:
    """Return [path] of `goal` if it succeeded and starts at `start`, else None."""
    status, result = nav2.plan(goal)
    path = convert.path_to_array(result.path)
    return [path] if status == GoalStatus.STATUS_SUCCEEDED and starts_at(start)(path) else None


def test_without_a_start_the_robot_pose_comes_from_tf(
        graph: Graph, tf: Broadcaster) -> None:  # noqa: F811
    """No TF: TF_ERROR; then every plan starts at base_link's map pose, as the robot moves."""
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    map_msg = make_map()
    process = up(probe, planners, map_msg)
    assert 'TF: igwo_planner.ros.tf_buffer' in process.log() or 'TF: tf2_ros' in process.log()
    status, result = nav2.plan(to_pose(GOAL, start=None))
    assert (status, result.error_code) == (GoalStatus.STATUS_ABORTED, TO_POSE.TF_ERROR)
    assert "'base_link'" in result.error_msg and 'use_start is false' in result.error_msg
    tf.robot = (1.0, 2.0)  # map (2, 2)
    tf.start()
    for robot in ((1.0, 2.0), (1.0, 1.0)):  # then map (3, 2)
        tf.robot = robot
        expected = odom_to_map(*robot)
        for goal in (to_pose(GOAL, start=None), through([(18.0, 2.0), GOAL])):
            goal.use_start = False
            path = probe.wait_for(functools.partial(plan_from, nav2, goal, expected), PLAN_S,
                                  f'a plan from {expected}')[0]
            assert_good_path(path, expected, GOAL, grid_of(map_msg))
    # make_plan with its start left unset is planned from the robot pose as well
    path = probe.make_plan(PoseStamped(), pose(*GOAL))
    assert starts_at(odom_to_map(1.0, 1.0))(path)


def test_a_goal_in_odom_is_transformed_into_the_map_frame(
        graph: Graph, tf: Broadcaster) -> None:  # noqa: F811
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    map_msg = make_map()
    up(probe, planners, map_msg)
    status, result = nav2.plan(ComputePathToPose.Goal(goal=pose(17.0, -14.0, 'odom'),
                                                      start=pose(*START), use_start=True))
    assert (status, result.error_code) == (GoalStatus.STATUS_ABORTED, TO_POSE.TF_ERROR)
    assert "goal is in frame 'odom'" in result.error_msg
    tf.start()
    goal = ComputePathToPose.Goal(goal=pose(17.0, -14.0, 'odom'),  # map (18, 18)
                                  start=pose(-1.0, 2.0, 'odom'), use_start=True)  # map (2, 0)

    def succeeded() -> Any:
        status, result = nav2.plan(goal)
        return status == GoalStatus.STATUS_SUCCEEDED and result
    result = probe.wait_for(succeeded, PLAN_S, 'the transformed plan')
    path = convert.path_to_array(result.path)
    assert result.path.header.frame_id == 'map'
    assert_good_path(path, (2.0, 0.0), GOAL, grid_of(map_msg))


def test_a_stale_robot_pose_is_tf_error_saying_how_old(
        graph: Graph, tf: Broadcaster) -> None:  # noqa: F811
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    up(probe, planners, make_map())
    tf.robot = (1.0, 2.0)
    tf.start()
    probe.wait_for(lambda: nav2.plan(to_pose(GOAL, start=None))[0]
                   == GoalStatus.STATUS_SUCCEEDED, PLAN_S, 'a plan from TF')
    tf.stop()
    time.sleep(1.0)  # older than transform_tolerance (0.3 s) by then
    status, result = nav2.plan(to_pose(GOAL, start=None))
    assert (status, result.error_code) == (GoalStatus.STATUS_ABORTED, TO_POSE.TF_ERROR)
    assert 's old, more than transform_tolerance (0.3 s)' in result.error_msg
    tf.start()
    probe.wait_for(lambda: nav2.plan(to_pose(GOAL, start=None))[0]
                   == GoalStatus.STATUS_SUCCEEDED, PLAN_S, 'a plan once TF is live again')


def test_a_goal_pose_waits_for_the_robot_pose_to_appear(
        graph: Graph, tf: Broadcaster) -> None:  # noqa: F811
    probe, planners = graph.probe, graph.planners
    map_msg = make_map()
    plans = probe.collect(PathMsg, 'plan')
    process = up(probe, planners, map_msg)
    goals = probe.publisher(PoseStamped, 'goal_pose')
    probe.wait_matched(goals)
    goals.publish(pose(*GOAL))
    probe.wait_for(lambda: 'goal kept until it can be planned' in process.log(), PLAN_S,
                   'the goal to be kept')
    assert not plans
    tf.robot = (1.0, 2.0)
    tf.start()
    msg = probe.wait_for(lambda: plans and plans[-1], PLAN_S, 'the plan once TF is there')
    assert_good_path(convert.path_to_array(msg), (2.0, 2.0), GOAL, grid_of(map_msg))


def window(x: int, y: int, width: int, height: int, value: int = 100) -> OccupancyGridUpdate:
    update = OccupancyGridUpdate(x=x, y=y, width=width, height=height,
                                 data=[value] * (width * height))
    update.header.frame_id = 'map'
    return update


def test_a_costmap_update_window_changes_the_map_and_bad_ones_are_refused(
        graph: Graph) -> None:  # noqa: F811
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    updates = probe.publisher(OccupancyGridUpdate, 'map_updates', MAP_QOS)
    process = planners.start()
    wait_for_planner(probe, planners)
    probe.wait_matched(updates)
    updates.publish(window(0, 0, 5, 5))
    probe.wait_for(lambda: 'map update refused: no full map received yet' in process.log(),
                   PLAN_S, 'the refusal of an update before any map')
    map_msg = make_map([])  # all free: the straight line START -> GOAL is open
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(map_msg)
    probe.wait_for(lambda: first_plan(probe), PLAN_S, 'the map to arrive')
    straight = convert.path_msg(np.linspace(START, GOAL, 9), 'map', pose(0, 0).header.stamp)

    def valid() -> bool:
        return probe.call(IsPathValid, 'is_path_valid',
                          IsPathValid.Request(path=straight)).is_valid
    assert valid()
    updates.publish(window(95, 95, 10, 2))  # x 95..104 of 100 columns: does not fit
    probe.wait_for(lambda: 'does not fit the 100 x 100 map' in process.log(), PLAN_S,
                   'the refusal of a window outside the map')
    assert valid(), 'a refused update changed the map'
    updates.publish(window(40, 40, 20, 20))  # cells 40..59: the square 8..12 m, on the line
    probe.wait_for(lambda: not valid(), PLAN_S, 'the update to block the straight line')
    status, result = nav2.plan(to_pose(GOAL))
    assert status == GoalStatus.STATUS_SUCCEEDED
    expected = make_map([(8.0, 12.0, 8.0, 12.0)])
    assert_good_path(convert.path_to_array(result.path), START, GOAL, grid_of(expected))


def lifecycle(probe: Probe, node: str, transition: int | None = None) -> int:
    """Trigger `transition` (if given) on `node` and return its lifecycle state id."""
    if transition is not None:
        request = ChangeState.Request(transition=Transition(id=transition))
        assert probe.call(ChangeState, f'/{node}/change_state', request).success
    return probe.call(GetState, f'/{node}/get_state', GetState.Request()).current_state.id


def manager_bond(probe: Probe, node: str) -> Bond:
    """Start the lifecycle manager's side of the bond with `node`, with Nav2's defaults."""
    bond = Bond(probe.node, 'bond', node)
    bond.heartbeat_period, bond.heartbeat_timeout, bond.connect_timeout = 0.1, 4.0, 4.0
    bond.start()
    return bond


def test_the_managed_planner_rejects_goals_until_active_and_keeps_a_bond(
        graph: Graph) -> None:  # noqa: F811
    """As nav2_lifecycle_manager sees planner_server: rejections, bond formed, ended, broken."""
    probe, planners, nav2 = graph.probe, graph.planners, graph.nav2
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(make_map())
    process = planners.start(params={'managed': True}, remap={'__node': 'planner_server'})
    wait_for_planner(probe, planners)
    assert lifecycle(probe, 'planner_server', Transition.TRANSITION_CONFIGURE) == \
        State.PRIMARY_STATE_INACTIVE
    nav2.send(to_pose(GOAL), accepted=False)
    # The latched map may reach the planner after its activation: plan only once it has.
    probe.wait_for(lambda: 'map received' in process.log(), STARTUP_S,
                   'the latched map to reach the planner')
    bonds: list[Bond] = []
    try:
        for ending in ('deactivate', 'kill'):
            assert lifecycle(probe, 'planner_server', Transition.TRANSITION_ACTIVATE) == \
                State.PRIMARY_STATE_ACTIVE
            bonds.append(manager_bond(probe, 'planner_server'))
            assert bonds[-1].wait_until_formed(1.0), 'no bond within 1 s of activation'
            assert nav2.plan(to_pose(GOAL))[0] == GoalStatus.STATUS_SUCCEEDED
            if ending == 'deactivate':
                assert lifecycle(probe, 'planner_server', Transition.TRANSITION_DEACTIVATE) \
                    == State.PRIMARY_STATE_INACTIVE
                assert bonds[-1].wait_until_broken(STARTUP_S)
                assert bonds[-1].sister_died_first, 'the planner did not end the bond itself'
                nav2.send(to_pose(GOAL), accepted=False)
            else:
                killed = time.monotonic()
                process.kill()
                assert bonds[-1].wait_until_broken(STARTUP_S)
                assert not bonds[-1].sister_died_first
                assert time.monotonic() - killed < 4.0 + 1.0, 'broken later than the timeout'
    finally:
        for bond in bonds:
            bond.shutdown()
    assert 'bond: igwo_planner.ros.bond_side' in process.log() or 'bond: bondpy' in \
        process.log()


def test_the_bond_protocol_between_two_sides() -> None:
    """Formed once both hear each other; a clean break is seen as the sister's death."""
    left, right = Probe(), Probe()
    formed = threading.Event()
    try:
        a = Bond(left.node, 'bond_pair', 'pair', on_formed=formed.set)
        b = Bond(right.node, 'bond_pair', 'pair')
        stranger = Bond(right.node, 'bond_pair', 'someone_else')
        for bond in (a, b, stranger):
            bond.heartbeat_period, bond.connect_timeout = 0.1, STARTUP_S
            bond.start()
        assert a.wait_until_formed(STARTUP_S) and b.wait_until_formed(STARTUP_S)
        assert formed.is_set() and a.sister_instance_id == b.instance_id
        assert not stranger.wait_until_formed(0.5), 'another id formed a bond'
        b.break_bond()
        assert a.wait_until_broken(STARTUP_S) and a.sister_died_first
        assert b.wait_until_broken(STARTUP_S) and not b.sister_died_first
        for bond in (a, b, stranger):
            bond.shutdown()
    finally:
        left.close()
        right.close()


def test_an_unanswered_bond_dies_at_its_connect_timeout() -> None:
    alone = Probe()
    try:
        bond = Bond(alone.node, 'bond_alone', 'nobody')
        bond.connect_timeout = 0.5
        bond.start()
        assert bond.wait_until_broken(STARTUP_S) and not bond.wait_until_formed(0.0)
        bond.shutdown()
    finally:
        alone.close()


def test_a_map_in_another_frame_than_global_frame_is_refused(
        graph: Graph) -> None:  # noqa: F811
    probe, planners = graph.probe, graph.planners
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(make_map(frame_id='world'))
    process = planners.start(params={'global_frame': 'map'})
    wait_for_planner(probe, planners)
    probe.wait_for(lambda: "map refused: it is in frame 'world' but global_frame is 'map'"
                   in process.log(), PLAN_S, 'the refusal of the map')
    assert len(probe.make_plan(pose(*START, 'world'), pose(*GOAL, 'world'))) == 0
    assert 'no map received yet' in process.log()
