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
The planner node over real DDS: the installed `planner` executable in its own process.

The test side is an rclpy node in a private context (its own DDS participant), playing
map_server, RViz and a service client. Every test runs in a fresh ROS_DOMAIN_ID (the
`ros_env` fixture), so nothing from another test or another developer answers; the planner
processes are stopped in fixture teardown whatever the outcome.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
import functools
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any

from conftest import executable, ROOT
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from igwo_planner import collision
from igwo_planner.experiments import paper_maps
from igwo_planner.experiments.paper_maps import SIZE
from igwo_planner.grid import Grid
from igwo_planner.planning.polyline import path_length
from igwo_planner.ros import convert
from igwo_planner.ros.parameters import PARAMETERS
from igwo_planner.ros.planner_node import (
    DIAGNOSTICS_QOS, MAP_QOS, ODOM_QOS, POSE_QOS)
from igwo_planner.testing.messages import make_map, pose
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from nav_msgs.msg import OccupancyGrid, Odometry, Path as PathMsg
from nav_msgs.srv import GetPlan
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
import yaml

pytestmark = pytest.mark.ros

# Fast but reliable settings for the 20 m test map; seeded so that a failure reproduces.
FAST = {'agents': 30, 'iterations': 120, 'seed': 7, 'max_planning_time': 10.0}
START, GOAL = (2.0, 2.0), (18.0, 18.0)
STARTUP_S = 20.0   # process start + discovery; generous for a loaded 2-core machine
PLAN_S = 20.0


def grid_of(msg: OccupancyGrid) -> Grid:
    """Return the Grid the planner builds from `msg` with its default parameters."""
    return Grid.from_occupancy_grid(**convert.occupancy_grid_args(msg))


class Probe(ProbeNode):
    """The planner tests' side of the graph: publishers, collectors and service calls."""

    def __init__(self) -> None:
        super().__init__('planner_test_probe')
        self._clients: dict[tuple[Any, str], Any] = {}

    def publisher(self, msg_type: Any, topic: str, qos: Any = POSE_QOS) -> Any:
        return self.node.create_publisher(msg_type, topic, qos)

    def client(self, srv_type: Any, name: str) -> Any:
        """
        Return the one client of a service, created on first use.

        Reused rather than created per call: a fresh client's response reader may not be
        matched yet when the server answers (Fast DDS then drops the response).
        """
        key = (srv_type, name)
        if key not in self._clients:
            self._clients[key] = self.node.create_client(srv_type, name)
        return self._clients[key]

    def call(self, srv_type: Any, name: str, request: Any, timeout: float = PLAN_S) -> Any:
        client = self.client(srv_type, name)
        assert client.wait_for_service(timeout_sec=STARTUP_S), f'{name} not available'
        response = self.call_service(client, request, timeout)
        assert response is not None, f'{name} did not answer within {timeout:g} s'
        return response

    def make_plan(self, start: PoseStamped, goal: PoseStamped, tolerance: float = 0.0,
                  namespace: str = '') -> np.ndarray:
        request = GetPlan.Request(start=start, goal=goal, tolerance=tolerance)
        response = self.call(GetPlan, f'{namespace}/make_plan', request)
        return convert.path_to_array(response.plan)

    def wait_matched(self, publisher: Any, timeout: float = STARTUP_S) -> None:
        self.wait_for(publisher.get_subscription_count, timeout,
                      f'a subscriber of {publisher.topic_name}')


class Planners:
    """Starts planner processes; stop_all() is the fixture's teardown."""

    def __init__(self, env: dict[str, str], log_dir: Path) -> None:
        self.env, self.log_dir = env, log_dir
        self.processes: list[NodeProcess] = []

    def start(self, namespace: str = '', params: dict[str, Any] | None = None,
              params_file: Path | None = None,
              remap: dict[str, str] | None = None) -> NodeProcess:
        log = self.log_dir / f'planner{len(self.processes)}{namespace.replace("/", "_")}.log'
        process = NodeProcess('planner', {**FAST, **(params or {})}, env=self.env,
                              log_path=log, namespace=namespace, params_file=params_file,
                              remap=remap)
        self.processes.append(process)
        return process

    def stop_all(self) -> None:
        for process in self.processes:
            code = process.stop(grace=5.0)
            # Shown by pytest only when the test failed.
            print(f'--- {process.log_path.name} (exit {code}) ---\n' + process.log()[-4000:])


@pytest.fixture
def probe(ros_env: dict[str, str]) -> Iterator[Probe]:
    test_probe = Probe()
    yield test_probe
    test_probe.close()


@pytest.fixture
def planners(ros_env: dict[str, str], tmp_path: Path) -> Iterator[Planners]:
    started = Planners(ros_env, tmp_path)
    try:
        yield started
    finally:
        started.stop_all()


def wait_for_planner(probe: Probe, planners: Planners, namespace: str = '') -> None:
    """Wait until a planner's goal subscription and service are up (fail fast if it died)."""
    goal = probe.publisher(PoseStamped, f'{namespace}/goal_pose')
    client = probe.client(GetPlan, f'{namespace}/make_plan')

    def up() -> bool:
        dead = [p for p in planners.processes if not p.alive()]
        if dead:
            raise AssertionError(f'planner exited with {dead[0].returncode}:\n'
                                 + dead[0].log()[-2000:])
        # `plan` discovered too: a plan published before the probe's reader has matched
        # the planner's writer is lost (volatile), and the first goal may be that quick.
        return (bool(goal.get_subscription_count()) and client.service_is_ready()
                and bool(probe.node.count_publishers(f'{namespace}/plan')))
    probe.wait_for(up, STARTUP_S, f'the planner in {namespace or "/"}')
    probe.node.destroy_publisher(goal)


def first_plan(probe: Probe, start: tuple[float, float] = START,
               goal: tuple[float, float] = GOAL) -> list[np.ndarray] | None:
    """
    Return [path] of make_plan start -> goal, or None while the map has not arrived.

    A short wait per call, and no answer counts as "not yet": a request that reaches a
    node just started can have its reply dropped by the middleware ("failed to send
    response (timeout)": the reply writer had not matched this client yet), and the next
    request is answered.
    """
    client = probe.client(GetPlan, '/make_plan')
    assert client.wait_for_service(timeout_sec=STARTUP_S), '/make_plan not available'
    response = probe.call_service(client, GetPlan.Request(start=pose(*start),
                                                          goal=pose(*goal)), 5.0)
    path = convert.path_to_array(response.plan) if response is not None else []
    return [path] if len(path) else None


def ends_at(goal: tuple[float, float]) -> Callable[[PathMsg], bool]:
    return lambda msg: bool(msg.poses) and math.isclose(
        msg.poses[-1].pose.position.x, goal[0], abs_tol=1e-6) and math.isclose(
        msg.poses[-1].pose.position.y, goal[1], abs_tol=1e-6)


def assert_good_path(path: np.ndarray, start: tuple[float, float],
                     goal: tuple[float, float], grid: Grid) -> None:
    assert len(path) >= 2
    np.testing.assert_allclose(path[0], start, atol=1e-6)
    np.testing.assert_allclose(path[-1], goal, atol=1e-6)
    assert not collision.path_collides(grid, path), 'path crosses an obstacle'


def test_latched_map_start_and_goal_give_a_collision_free_path_in_the_map_frame(
        probe: Probe, planners: Planners) -> None:
    map_msg = make_map(frame_id='world')
    map_pub = probe.publisher(OccupancyGrid, 'map', MAP_QOS)
    map_pub.publish(map_msg)  # before the planner exists: only transient_local delivers it
    plans = probe.collect(PathMsg, 'plan')
    progress = probe.collect(PathMsg, 'plan_progress')
    diagnostics = probe.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    planners.start(params={'progress_period': 0.0})
    wait_for_planner(probe, planners)
    start_pub = probe.publisher(PoseStamped, 'start_pose')
    goal_pub = probe.publisher(PoseStamped, 'goal_pose')
    probe.wait_matched(start_pub)
    start_pub.publish(pose(*START, 'world'))
    time.sleep(0.3)
    goal_pub.publish(pose(*GOAL, 'world', yaw=1.0))

    msg = probe.wait_for(lambda: plans and plans[-1], PLAN_S, 'a plan')
    assert msg.header.frame_id == 'world'
    assert all(p.header.frame_id == 'world' for p in msg.poses)
    assert msg.header.stamp.sec > 0
    path = convert.path_to_array(msg)
    assert_good_path(path, START, GOAL, grid_of(map_msg))
    assert all(p.pose.position.z == 0.0 for p in msg.poses)
    yaws = [convert.yaw_from_quaternion(p.pose.orientation) for p in msg.poses]
    assert yaws[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(yaws[:-1], convert.path_headings(path)[:-1], atol=1e-9)
    assert progress, 'no plan_progress while planning'
    assert all(p.header.frame_id == 'world' for p in progress)
    ok = probe.wait_for(lambda: [s for d in diagnostics for s in d.status
                                 if s.level == DiagnosticStatus.OK
                                 and {'key': 'reason', 'value': 'NONE'} in
                                 [{'key': v.key, 'value': v.value} for v in s.values]],
                        5.0, 'an OK diagnostics status')
    assert ok[-1].name == '/igwo_planner: planner'


def test_make_plan_service_across_processes_honours_tolerance(
        probe: Probe, planners: Planners) -> None:
    map_msg = make_map()
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(map_msg)
    plans = probe.collect(PathMsg, 'plan')
    planners.start()
    wait_for_planner(probe, planners)
    grid = grid_of(map_msg)
    # The map is latched but may reach the planner after its service is up.
    path = probe.wait_for(lambda: first_plan(probe), PLAN_S, 'make_plan to answer a path')[0]
    assert_good_path(path, START, GOAL, grid)

    inside = (10.0, 10.0)  # the block's centre, 3 m from its edge
    assert len(probe.make_plan(pose(*START), pose(*inside))) == 0
    assert len(probe.make_plan(pose(*START), pose(*inside), tolerance=1.0)) == 0
    near_edge = (7.5, 10.0)  # 0.5 m inside the block
    moved = probe.make_plan(pose(*START), pose(*near_edge), tolerance=1.0)
    assert len(moved) >= 2
    assert np.hypot(*(moved[-1] - near_edge)) <= 1.0 + 1e-9
    assert grid.is_free(moved[-1][None, :])[0]
    assert not collision.path_collides(grid, moved)
    assert len(probe.make_plan(pose(*START, 'odom'), pose(*GOAL))) == 0
    assert not plans, 'make_plan must not publish on plan'


def test_a_burst_of_goals_yields_only_the_last_goals_path(
        probe: Probe, planners: Planners) -> None:
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(make_map())
    plans = probe.collect(PathMsg, 'plan')
    planners.start()
    wait_for_planner(probe, planners)
    start_pub = probe.publisher(PoseStamped, 'start_pose')
    goal_pub = probe.publisher(PoseStamped, 'goal_pose')
    probe.wait_matched(start_pub)
    start_pub.publish(pose(*START))
    time.sleep(0.3)
    goals = [(18.0, 2.0 + 0.8 * i) for i in range(21)]
    for goal in goals:
        goal_pub.publish(pose(*goal))
    probe.wait_for(lambda: any(ends_at(goals[-1])(m) for m in plans), PLAN_S,
                   "the last goal's plan")
    time.sleep(1.0)  # anything still coming would be a stale result
    assert ends_at(goals[-1])(plans[-1])
    assert len(plans) < len(goals) / 2, f'{len(plans)} plans for {len(goals)} goals'


def test_bad_inputs_are_refused_and_the_node_keeps_answering(
        probe: Probe, planners: Planners) -> None:
    good = make_map()
    map_pub = probe.publisher(OccupancyGrid, 'map', MAP_QOS)
    map_pub.publish(good)
    plans = probe.collect(PathMsg, 'plan')
    diagnostics = probe.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    process = planners.start()
    wait_for_planner(probe, planners)
    probe.wait_for(lambda: first_plan(probe), PLAN_S, 'a first plan on the good map')

    def malformed(**info: Any) -> OccupancyGrid:
        msg = make_map()
        for key, value in info.items():
            setattr(msg.info, key, value)
        return msg
    bad_maps = [malformed(width=99), malformed(width=0), malformed(height=0),
                malformed(resolution=0.0), malformed(resolution=-0.2),
                malformed(resolution=math.nan), malformed(width=2**31 - 1, height=2**31 - 1)]
    nan_origin = make_map()
    nan_origin.info.origin.position.y = math.inf
    bad_maps.append(nan_origin)
    for bad in bad_maps:
        map_pub.publish(bad)
        time.sleep(0.1)  # depth 1: give the node time to take each one
    goal_pub = probe.publisher(PoseStamped, 'goal_pose')
    start_pub = probe.publisher(PoseStamped, 'start_pose')
    initial_pub = probe.publisher(PoseWithCovarianceStamped, 'initialpose')
    odom_pub = probe.publisher(Odometry, 'odom', ODOM_QOS)
    for publisher in (goal_pub, start_pub, initial_pub):
        probe.wait_matched(publisher)
    start_pub.publish(pose(*START))  # the only good input: no goal follows it
    nan_q = pose(*GOAL)
    nan_q.pose.orientation.w = math.nan
    wrong_initial = PoseWithCovarianceStamped()
    wrong_initial.header.frame_id = 'odom'
    odom = Odometry()
    odom.header.frame_id = 'map'
    odom.pose.pose.position.x = math.nan
    odom_pub.publish(odom)
    initial_pub.publish(wrong_initial)
    start_pub.publish(pose(math.nan, 1.0))
    for bad_goal in (pose(*GOAL, 'odom'), pose(math.nan, 3.0), pose(3.0, math.inf), nan_q):
        goal_pub.publish(bad_goal)
    # Poses in another frame are not refused on arrival: the plan transforms them through
    # TF, and with no TF the goal in 'odom' ends TF_ERROR (an initialpose in 'odom' is a
    # start like any other until then).
    refusals = ['map refused'] * len(bad_maps) + ['goal refused'] * 3 + ['start refused']
    probe.wait_for(lambda: len([s for d in diagnostics for s in d.status
                                if s.level == DiagnosticStatus.ERROR
                                and 'refused' in s.message]) >= len(refusals),
                   10.0, 'an ERROR diagnostics status for every bad input')
    probe.wait_for(lambda: any(s.level == DiagnosticStatus.ERROR and 'TF_ERROR' in s.message
                               and "frame 'odom'" in s.message
                               for d in diagnostics for s in d.status),
                   10.0, 'TF_ERROR for the goal in odom')

    # Bad service requests answer with an empty path.
    assert len(probe.make_plan(pose(math.nan, 2.0), pose(*GOAL))) == 0
    assert len(probe.make_plan(pose(*START), pose(*GOAL, 'base_link'))) == 0
    assert len(probe.make_plan(pose(*START), pose(*GOAL), tolerance=math.nan)) == 0
    # Bad parameters are refused, good ones accepted, at runtime.
    results = probe.call(SetParameters, '/igwo_planner/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name='algorithm', value=ParameterValue(
            type=ParameterType.PARAMETER_STRING, string_value='simulated_annealing'))])).results
    assert not results[0].successful and 'algorithm' in results[0].reason
    results = probe.call(SetParameters, '/igwo_planner/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name='agents', value=ParameterValue(
            type=ParameterType.PARAMETER_INTEGER, integer_value=1)),
            ParameterMsg(name='iterations', value=ParameterValue(
                type=ParameterType.PARAMETER_INTEGER, integer_value=100))])).results
    assert [r.successful for r in results] == [False, True]

    # Still alive, still on the good map, and nothing was published on `plan`.
    assert process.alive()
    path = probe.make_plan(pose(*START), pose(*GOAL))
    assert_good_path(path, START, GOAL, grid_of(good))
    assert not plans
    log = process.log()
    assert 'Traceback' not in log
    for needle in ('width x height', 'resolution', 'more than', 'origin', "frame 'odom'",
                   'not finite'):
        assert needle in log, f'no log line mentions {needle!r}'


def test_two_planners_in_namespaces_run_side_by_side_without_crosstalk(
        probe: Probe, planners: Planners, tmp_path: Path) -> None:
    # uav2 is configured by a parameters file with the same node key as config/planner.yaml
    # and starts from odometry.
    defaults = yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())
    key = next(iter(defaults))
    overrides = {**defaults[key]['ros__parameters'], 'use_odom_start': True, 'waypoints': 12}
    params_file = tmp_path / 'uav2.yaml'
    params_file.write_text(yaml.safe_dump({key: {'ros__parameters': overrides}}))
    maps = {'/uav1': make_map(), '/uav2': make_map([(2.0, 18.0, 9.0, 11.0)])}
    plans = {}
    for ns, map_msg in maps.items():
        probe.publisher(OccupancyGrid, f'{ns}/map', MAP_QOS).publish(map_msg)
        plans[ns] = probe.collect(PathMsg, f'{ns}/plan')
    planners.start('/uav1')
    planners.start('/uav2', params={'max_planning_time': 10.0}, params_file=params_file)
    for ns in maps:
        wait_for_planner(probe, planners, ns)
    values = probe.call(GetParameters, '/uav2/igwo_planner/get_parameters',
                        GetParameters.Request(names=['use_odom_start', 'waypoints'])).values
    assert (values[0].bool_value, values[1].integer_value) == (True, 12)

    start1 = probe.publisher(PoseStamped, '/uav1/start_pose')
    goal1 = probe.publisher(PoseStamped, '/uav1/goal_pose')
    odom2 = probe.publisher(Odometry, '/uav2/odom', ODOM_QOS)
    goal2 = probe.publisher(PoseStamped, '/uav2/goal_pose')
    probe.wait_matched(start1)
    probe.wait_matched(odom2)
    start1.publish(pose(*START))
    odom = Odometry()
    odom.header.frame_id = 'map'
    odom.pose.pose.position.x, odom.pose.pose.position.y = 10.0, 3.0
    probe.node.create_timer(0.05, lambda: odom2.publish(odom))  # a best-effort stream
    time.sleep(0.3)
    goal1.publish(pose(*GOAL))
    probe.wait_for(lambda: plans['/uav1'], PLAN_S, 'the uav1 plan')
    assert_good_path(convert.path_to_array(plans['/uav1'][-1]), START, GOAL,
                     grid_of(maps['/uav1']))
    time.sleep(0.5)
    assert not plans['/uav2'], 'uav2 planned for a goal sent to uav1'

    goal2.publish(pose(10.0, 17.0))
    probe.wait_for(lambda: plans['/uav2'], PLAN_S, 'the uav2 plan')
    assert_good_path(convert.path_to_array(plans['/uav2'][-1]), (10.0, 3.0), (10.0, 17.0),
                     grid_of(maps['/uav2']))
    assert len(plans['/uav1']) == 1


def test_replan_on_map_update_avoids_the_new_obstacle(
        probe: Probe, planners: Planners) -> None:
    map_pub = probe.publisher(OccupancyGrid, 'map', MAP_QOS)
    map_pub.publish(make_map())
    plans = probe.collect(PathMsg, 'plan')
    process = planners.start(params={'replan_on_map_update': True})
    wait_for_planner(probe, planners)
    start_pub = probe.publisher(PoseStamped, 'start_pose')
    initial_pub = probe.publisher(PoseWithCovarianceStamped, 'initialpose')
    goal_pub = probe.publisher(PoseStamped, 'goal_pose')
    probe.wait_matched(start_pub)
    probe.wait_matched(initial_pub)
    start_pub.publish(pose(5.0, 1.0))
    # Arrival order decides; a first sample right after matching can lag, so wait for it.
    probe.wait_for(lambda: 'start set from start_pose' in process.log(), STARTUP_S,
                   'the start_pose to arrive')
    initial = PoseWithCovarianceStamped()  # RViz's 2D Pose Estimate: the latest start wins
    initial.header.frame_id = 'map'
    initial.pose.pose = pose(*START).pose
    initial_pub.publish(initial)
    time.sleep(0.3)
    goal_pub.publish(pose(*GOAL))
    first = convert.path_to_array(probe.wait_for(lambda: plans and plans[-1], PLAN_S,
                                                 'the first plan'))
    # Block the first path where it passes the block: a wall from its middle waypoint to
    # the nearest map edge.
    mid = first[len(first) // 2]
    x0, y0 = mid
    wall = ((x0 - 0.6, x0 + 0.6, y0, 20.0) if y0 > x0 else (x0, 20.0, y0 - 0.6, y0 + 0.6))
    new_map = make_map([(7.0, 13.0, 7.0, 13.0), wall])
    assert collision.path_collides(grid_of(new_map), first)
    map_pub.publish(new_map)
    second = probe.wait_for(lambda: len(plans) >= 2 and plans[-1], PLAN_S, 'a re-plan')
    assert_good_path(convert.path_to_array(second), START, GOAL, grid_of(new_map))
    map_pub.publish(new_map)  # the same map again (map_server re-publishing): no re-plan
    time.sleep(1.0)
    assert len(plans) == 2


def test_executor_stays_responsive_while_a_long_plan_runs_and_sigterm_ends_it(
        probe: Probe, planners: Planners) -> None:
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(make_map())
    plans = probe.collect(PathMsg, 'plan')
    # Without a time limit this plan would take many minutes.
    process = planners.start(params={'iterations': 100000, 'stall_iterations': 0,
                                     'agents': 100, 'max_planning_time': 0.0})
    wait_for_planner(probe, planners)
    start_pub = probe.publisher(PoseStamped, 'start_pose')
    goal_pub = probe.publisher(PoseStamped, 'goal_pose')
    probe.wait_matched(start_pub)
    start_pub.publish(pose(*START))
    time.sleep(0.3)
    goal_pub.publish(pose(*GOAL))
    time.sleep(1.0)  # the plan is running now
    assert process.alive() and not plans

    began = time.monotonic()
    values = probe.call(GetParameters, '/igwo_planner/get_parameters',
                        GetParameters.Request(names=['iterations'])).values
    assert values[0].integer_value == 100000
    results = probe.call(SetParameters, '/igwo_planner/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name='max_planning_time', value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=0.3))])).results
    assert results[0].successful
    assert time.monotonic() - began < 3.0, 'parameter services blocked by the plan'
    # make_plan preempts the running goal, answers under the new time limit, and the goal
    # is then planned again (under the new limit too) and published.
    began = time.monotonic()
    assert len(probe.make_plan(pose(*START), pose(*GOAL))) >= 2
    assert time.monotonic() - began < 5.0, 'make_plan waited for the running plan'
    probe.wait_for(lambda: plans, PLAN_S, 'the preempted goal, re-planned')
    assert ends_at(GOAL)(plans[-1])

    # SIGTERM in the middle of an unlimited plan: cooperative cancel, clean exit.
    probe.call(SetParameters, '/igwo_planner/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name='max_planning_time', value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=0.0))]))
    goal_pub.publish(pose(18.0, 16.0))
    time.sleep(1.0)
    assert process.alive()
    began = time.monotonic()
    assert process.stop(signal.SIGTERM) == 0
    assert time.monotonic() - began < 5.0
    assert 'Traceback' not in process.log()


def set_parameter(probe: Probe, name: str, value: int) -> Any:
    """Set an integer parameter of /igwo_planner; return the SetParametersResult."""
    return probe.call(SetParameters, '/igwo_planner/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name=name, value=ParameterValue(
            type=ParameterType.PARAMETER_INTEGER, integer_value=value))])).results[0]


def test_seed_refine_set_at_runtime_splits_the_cells_of_a_small_map(
        probe: Probe, planners: Planners) -> None:
    # A fresh paper-like map on which the whole-cell seed takes the side 3 % longer.
    generated = paper_maps.generate(5175)
    msg = convert.occupancy_grid_msg(np.where(generated.occupied, 100, 0).astype(
        np.int8).reshape(-1), SIZE, SIZE, generated.resolution)
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(msg)
    planners.start(params={'inflation_radius': 0.0})
    wait_for_planner(probe, planners)
    start, goal = generated.start, generated.goal
    [split] = probe.wait_for(lambda: first_plan(probe, start, goal), STARTUP_S, 'a plan')
    optimum = generated.shortest()[0]
    assert_good_path(split, start, goal, generated.grid())
    assert path_length(split) < optimum * 1.001
    assert not set_parameter(probe, 'seed_refine', 0).successful   # out of range
    assert set_parameter(probe, 'seed_refine', 1).successful
    whole = probe.make_plan(pose(*start), pose(*goal))
    assert_good_path(whole, start, goal, generated.grid())
    assert path_length(whole) > optimum * 1.02


def test_a_start_or_goal_on_an_unknown_cell_is_called_unknown(
        probe: Probe, planners: Planners) -> None:
    data = np.zeros((40, 40), dtype=np.int8)   # 20 m at 0.5 m
    data[20:30, 20:30] = -1                    # unknown: x and y 10-15 m
    data[28:32, 4:8] = 100                     # occupied: x 2-4 m, y 14-16 m
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(
        convert.occupancy_grid_msg(data.reshape(-1), 40, 40, 0.5))
    diagnostics = probe.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    process = planners.start()
    wait_for_planner(probe, planners)
    probe.wait_for(lambda: first_plan(probe, (1.0, 1.0), (5.0, 1.0)), STARTUP_S, 'a plan')

    def refusal(reason: str, words: str) -> str:
        """Return the latest diagnostics message of `reason` if it holds `words`, else ''."""
        messages = [s.message for d in diagnostics for s in d.status
                    if s.message.startswith(reason)]
        return messages[-1] if messages and words in messages[-1] else ''
    for start, goal, reason, words in (
            ((1.0, 1.0), (12.5, 12.5), 'GOAL_OCCUPIED', 'touches an unknown cell'),
            ((12.5, 12.5), (1.0, 1.0), 'START_OCCUPIED', 'touches an unknown cell'),
            ((1.0, 1.0), (3.0, 15.0), 'GOAL_OCCUPIED', 'touches an occupied cell'),
            ((1.0, 1.0), (9.9, 12.5), 'GOAL_OCCUPIED', 'within the inflation radius (0.2 m)')):
        assert len(probe.make_plan(pose(*start), pose(*goal))) == 0
        message = probe.wait_for(functools.partial(refusal, reason, words), 5.0,
                                 f'{reason} saying {words!r}')
        assert 'occupied or inflated' not in message
    assert 'which counts as an obstacle' in process.log()


def test_parameter_defaults_match_config_file() -> None:
    doc = yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())
    values = doc['/**/igwo_planner']['ros__parameters']
    assert values == {name: default for name, (default, _, _) in PARAMETERS.items()}
    assert os.access(executable('planner'), os.X_OK)


SHUTDOWN_SCRIPT = """
import rclpy
from rclpy.context import Context
from igwo_planner.ros.planner_node import PlannerNode
context = Context()
rclpy.init(context=context)
node = PlannerNode(context=context)
print('before shutdown published:', node._safe_publish(
    node._diag_pub, node._status.array(node.get_clock().now().to_msg())), flush=True)
context.shutdown()  # what SIGINT does, before main() destroys the node
print('after shutdown published:', node._safe_publish(
    node._diag_pub, node._status.array(node.get_clock().now().to_msg())), flush=True)
node._publish_diagnostics()  # the diagnostics timer firing in that window
node.destroy_node()
"""


def test_a_publish_between_context_shutdown_and_destroy_node_is_dropped_quietly(
        ros_env: dict[str, str]) -> None:
    """SIGINT shuts the context down first; a timer firing before destroy_node logs nothing."""
    done = subprocess.run([sys.executable, '-c', SHUTDOWN_SCRIPT], env=ros_env,
                          capture_output=True, text=True, timeout=60)
    output = done.stdout + done.stderr
    assert done.returncode == 0, output
    assert 'before shutdown published: True' in output, output
    assert 'after shutdown published: False' in output, output
    assert 'publish failed' not in output, output
    assert 'ERROR' not in output, output


def test_odometry_in_another_frame_is_refused_and_a_good_one_is_the_start(
        probe: Probe, planners: Planners) -> None:
    """With use_odom_start, odom is a pose input: a wrong frame is an ERROR, not the start."""
    good = make_map()
    probe.publisher(OccupancyGrid, 'map', MAP_QOS).publish(good)
    plans = probe.collect(PathMsg, 'plan')
    diagnostics = probe.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    process = planners.start(params={'use_odom_start': True})
    wait_for_planner(probe, planners)
    probe.wait_for(lambda: first_plan(probe), PLAN_S, 'the map to arrive')
    odom_pub = probe.publisher(Odometry, 'odom', ODOM_QOS)
    probe.wait_matched(odom_pub)
    odom = Odometry()
    odom.header.frame_id = 'odom'
    odom.pose.pose = pose(*START).pose
    timer = probe.node.create_timer(0.05, lambda: odom_pub.publish(odom))  # best effort
    try:
        status = probe.wait_for(lambda: next(
            (s for d in diagnostics for s in d.status if s.level == DiagnosticStatus.ERROR
             and 'odom ignored' in s.message), None), PLAN_S, 'an ERROR naming odom')
        assert "frame 'odom'" in status.message, status.message
        goal_pub = probe.publisher(PoseStamped, 'goal_pose')
        probe.wait_matched(goal_pub)
        goal_pub.publish(pose(*GOAL))
        time.sleep(1.0)
        assert not plans, 'a goal was planned from a refused odom pose'
        odom.header.frame_id = 'map'  # now a good stream: the parked goal is planned
        msg = probe.wait_for(lambda: plans and plans[-1], PLAN_S, 'the plan from odom')
    finally:
        probe.node.destroy_timer(timer)
    assert_good_path(convert.path_to_array(msg), START, GOAL, grid_of(good))
    log = process.log()
    assert "odom ignored: odom is in frame 'odom'" in log and 'Traceback' not in log
