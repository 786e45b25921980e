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
The planner node under malformed input and a crash, over real DDS (separate processes).

test_planner_node.py sends a batch of bad inputs and checks the node survives it; here each
malformed message is sent *on its own* and must give, before the next one is sent, an
ERROR diagnostics status naming what is wrong and a log line saying so, after which
``make_plan`` must still answer with a good path on the last good map. Then the planner
process is killed (SIGKILL, no cleanup) and started again: the latched map still reaches
the new process and the next goal is planned, while the test's nodes (map publisher,
subscribers) keep running untouched.

The test side is the harness's probe node (a private rclpy context spun on a thread); the
planner is a harness NodeProcess, in its own session, dying with the test run, and stopped
in teardown whatever happens.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
import math
from pathlib import Path
import signal
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from igwo_planner import collision
from igwo_planner.grid import Grid
from igwo_planner.ros import convert
from igwo_planner.ros.planner_node import DIAGNOSTICS_QOS, MAP_QOS, ODOM_QOS, PATH_QOS, POSE_QOS
from igwo_planner.testing.messages import make_map, pose
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from nav_msgs.msg import OccupancyGrid, Odometry, Path as PathMsg
from nav_msgs.srv import GetPlan
import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.timeout(240)]

FAST = {'agents': 20, 'iterations': 60, 'seed': 5, 'max_planning_time': 10.0}
START, GOAL = (2.0, 2.0), (18.0, 18.0)
STARTUP_S = 30.0   # process start + discovery on a loaded 2-core machine
ANSWER_S = 20.0


def grid_of(msg: OccupancyGrid) -> Grid:
    return Grid.from_occupancy_grid(**convert.occupancy_grid_args(msg))


def assert_good_path(path: np.ndarray, start: tuple, goal: tuple, grid: Grid) -> None:
    assert len(path) >= 2, 'empty path'
    np.testing.assert_allclose(path[0], start, atol=1e-6)
    np.testing.assert_allclose(path[-1], goal, atol=1e-6)
    assert not collision.path_collides(grid, path), 'path crosses an obstacle'


# ------------------------------------------------------------------ harness
class Probe(ProbeNode):
    """The test's ROS side: publishers, collectors, service calls, in a private context."""

    def __init__(self) -> None:
        super().__init__('reliability_probe')
        self.diagnostics: list[DiagnosticStatus] = []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag,
                                      DIAGNOSTICS_QOS)

    def _on_diag(self, msg: DiagnosticArray) -> None:
        with self._cond:
            self.diagnostics.extend(s for s in msg.status if s.name.endswith(': planner'))
            self._cond.notify_all()

    def make_plan(self, start: PoseStamped, goal: PoseStamped, timeout: float = ANSWER_S,
                  required: bool = True) -> np.ndarray:
        """
        Return make_plan's path; with ``required`` False no answer is an empty path.

        Polls pass ``required=False`` with a short timeout: a node just started can have
        a reply dropped by the middleware before its reply writer matched this client.
        """
        client = self.node.create_client(GetPlan, 'make_plan')
        try:
            assert client.wait_for_service(timeout_sec=STARTUP_S), 'make_plan not available'
            response = self.call_service(client, GetPlan.Request(start=start, goal=goal),
                                         timeout)
            assert response is not None or not required, \
                f'make_plan did not answer within {timeout:g} s'
            return convert.path_to_array(response.plan) if response else np.zeros((0, 2))
        finally:
            self.node.destroy_client(client)

    def wait_error(self, since: int, needle: str, timeout: float = 10.0) -> DiagnosticStatus:
        """Wait for an ERROR status, published after index `since`, whose message has `needle`."""
        def found() -> DiagnosticStatus | None:
            with self._cond:
                fresh = self.diagnostics[since:]
            return next((s for s in fresh if s.level == DiagnosticStatus.ERROR
                         and needle in s.message), None)
        return self.wait_for(found, timeout, f'an ERROR diagnostics status with {needle!r}')


@pytest.fixture
def probe(ros_env: dict[str, str]) -> Iterator[Probe]:
    test_probe = Probe()
    try:
        yield test_probe
    finally:
        test_probe.close()


@pytest.fixture
def start_planner(ros_env: dict[str, str], tmp_path: Path) -> Iterator[Callable]:
    started: list[NodeProcess] = []

    def start(**params: Any) -> NodeProcess:
        planner = NodeProcess('planner', {**FAST, **params}, env=ros_env,
                              log_path=tmp_path / f'planner{len(started)}.log')
        started.append(planner)
        return planner
    try:
        yield start
    finally:
        for planner in started:
            planner.stop()
            print(f'--- {planner.log_path.name} (exit {planner.process.returncode}) ---\n'
                  + planner.log()[-3000:])


def wait_until_up(probe: Probe, planner: NodeProcess) -> None:
    """Wait for the planner's goal subscription and service (fail fast if it died)."""
    goal = probe.node.create_publisher(PoseStamped, 'goal_pose', POSE_QOS)
    client = probe.node.create_client(GetPlan, 'make_plan')

    def up() -> bool:
        if not planner.alive():
            raise AssertionError(f'planner exited with {planner.process.returncode}:\n'
                                 + planner.log()[-2000:])
        return bool(goal.get_subscription_count()) and client.service_is_ready()
    try:
        probe.wait_for(up, STARTUP_S, 'the planner to come up')
    finally:
        probe.node.destroy_publisher(goal)
        probe.node.destroy_client(client)


def planned(probe: Probe, grid: Grid) -> np.ndarray:
    """Return a make_plan START -> GOAL path once the node has its map (asserted good)."""
    path = probe.wait_for(lambda: [p] if len(p := probe.make_plan(
        pose(*START), pose(*GOAL), 5.0, required=False)) else None, ANSWER_S,
        'make_plan to answer with a path')[0]
    assert_good_path(path, START, GOAL, grid)
    return path


# ------------------------------------------------------------------ malformed maps
def _bad_map(**info: Any) -> OccupancyGrid:
    msg = make_map()
    for key, value in info.items():
        setattr(msg.info, key, value)
    return msg


def _with(msg: OccupancyGrid, edit: Callable[[OccupancyGrid], None]) -> OccupancyGrid:
    edit(msg)
    return msg


def _rotated(msg: OccupancyGrid) -> None:
    msg.info.origin.orientation = convert.quaternion_from_yaw(0.5)


BAD_MAPS: list[tuple[str, Callable[[], OccupancyGrid], str]] = [
    ('data shorter than w x h', lambda: _bad_map(width=99), 'width x height'),
    ('data longer than w x h', lambda: _with(make_map(), lambda m: setattr(
        m, 'data', [*m.data, 0])), 'width x height'),
    ('width 0', lambda: _bad_map(width=0), 'no cells'),
    ('height 0', lambda: _bad_map(height=0), 'no cells'),
    ('width and height 0, no data', lambda: _with(_bad_map(width=0, height=0), lambda m: (
        setattr(m, 'data', []))), 'no cells'),
    ('resolution 0', lambda: _bad_map(resolution=0.0), 'resolution'),
    ('resolution negative', lambda: _bad_map(resolution=-0.2), 'resolution'),
    ('resolution NaN', lambda: _bad_map(resolution=math.nan), 'resolution'),
    ('resolution inf', lambda: _bad_map(resolution=math.inf), 'resolution'),
    ('4294967295 x 4294967295 declared, 10000 values', lambda: _bad_map(
        width=2**32 - 1, height=2**32 - 1), 'more than'),
    ('60000 x 60000 declared, 10000 values', lambda: _bad_map(width=60000, height=60000),
     'more than'),
    ('10000 x 10000 declared (at the limit), 10000 values', lambda: _bad_map(
        width=10000, height=10000), 'width x height'),
    ('1 x 100000000 declared, 10000 values', lambda: _bad_map(width=1, height=100_000_000),
     'width x height'),
    ('origin NaN quaternion', lambda: _with(make_map(), lambda m: setattr(
        m.info.origin.orientation, 'x', math.nan)), 'not a rotation'),
    ('origin zero quaternion', lambda: _with(make_map(), lambda m: setattr(
        m.info.origin.orientation, 'w', 0.0)), 'not a rotation'),
    ('origin position inf', lambda: _with(make_map(), lambda m: setattr(
        m.info.origin.position, 'x', math.inf)), 'origin'),
    ('origin rotated 0.5 rad', lambda: _with(make_map(), _rotated), 'yaw'),
]


def test_each_malformed_map_is_refused_on_its_own_and_make_plan_keeps_answering(
        probe: Probe, start_planner: Callable) -> None:
    good = make_map()
    map_pub = probe.node.create_publisher(OccupancyGrid, 'map', MAP_QOS)
    map_pub.publish(good)
    planner = start_planner()
    wait_until_up(probe, planner)
    grid = grid_of(good)
    planned(probe, grid)
    for name, build, needle in BAD_MAPS:
        since = len(probe.diagnostics)
        map_pub.publish(build())
        status = probe.wait_error(since, needle)
        assert status.message.startswith('map refused'), (name, status.message)
        # Refused means the last good map stays: the path still avoids its block.
        started = time.monotonic()
        path = probe.make_plan(pose(*START), pose(*GOAL))
        assert_good_path(path, START, GOAL, grid)
        assert time.monotonic() - started < 5.0, f'{name}: make_plan slow after refusal'
        assert planner.alive(), f'planner died on {name}'
    log = planner.log()
    assert 'Traceback' not in log
    refusals = [line for line in log.splitlines() if 'map refused' in line]
    assert len(refusals) == len(BAD_MAPS), '\n'.join(refusals)
    for (name, _, needle), line in zip(BAD_MAPS, refusals, strict=True):
        assert needle in line and 'ERROR' in line, (name, line)


# ------------------------------------------------------------------ bad poses
def _nan_q(msg: Any) -> Any:
    target = msg.pose.pose if isinstance(msg, PoseWithCovarianceStamped) else msg.pose
    target.orientation.z = math.nan
    return msg


def _initial(x: float, y: float, frame_id: str = 'map') -> PoseWithCovarianceStamped:
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = frame_id
    msg.pose.pose = pose(x, y, frame_id).pose
    return msg


def test_each_bad_pose_is_refused_with_a_diagnostics_error_and_the_node_keeps_answering(
        probe: Probe, start_planner: Callable) -> None:
    good = make_map()
    grid = grid_of(good)
    probe.node.create_publisher(OccupancyGrid, 'map', MAP_QOS).publish(good)
    plans = probe.collect(PathMsg, 'plan', PATH_QOS)
    planner = start_planner()
    wait_until_up(probe, planner)
    planned(probe, grid)
    goal_pub = probe.node.create_publisher(PoseStamped, 'goal_pose', POSE_QOS)
    start_pub = probe.node.create_publisher(PoseStamped, 'start_pose', POSE_QOS)
    initial_pub = probe.node.create_publisher(PoseWithCovarianceStamped, 'initialpose',
                                              POSE_QOS)
    for publisher in (goal_pub, start_pub, initial_pub):
        probe.wait_for(publisher.get_subscription_count, STARTUP_S, publisher.topic_name)
    start_pub.publish(pose(*START))
    probe.wait_for(lambda: 'start set from start_pose' in planner.log(), ANSWER_S,
                   'the good start to arrive')

    # A pose in another frame is no refusal on arrival: the plan transforms it, and with no
    # TF the goal ends TF_ERROR (a start in another frame is tested in test_nav2_bringup).
    topic_cases: list[tuple[str, Callable[[], None], str]] = [
        ('goal_pose in frame odom', lambda: goal_pub.publish(pose(*GOAL, 'odom')),
         "goal is in frame 'odom' and cannot be transformed"),
        ('goal_pose NaN quaternion', lambda: goal_pub.publish(_nan_q(pose(*GOAL))),
         'goal refused: goal orientation is not finite'),
        ('start_pose NaN quaternion', lambda: start_pub.publish(_nan_q(pose(5.0, 5.0))),
         'start refused (start_pose): start orientation is not finite'),
        ('initialpose NaN quaternion', lambda: initial_pub.publish(_nan_q(_initial(5.0, 5.0))),
         'start refused (initialpose): start orientation is not finite'),
    ]
    for name, send, needle in topic_cases:
        since = len(probe.diagnostics)
        send()
        probe.wait_error(since, needle)
        path = probe.make_plan(pose(*START), pose(*GOAL))
        assert_good_path(path, START, GOAL, grid)
        assert planner.alive(), f'planner died on {name}'
    assert not plans, 'a refused goal was planned and published'

    service_cases = [
        ('make_plan start in frame odom', pose(*START, 'odom'), pose(*GOAL),
         "start (make_plan) is in frame 'odom'", 'TF_ERROR'),
        ('make_plan goal in frame base_link', pose(*START), pose(*GOAL, 'base_link'),
         "goal is in frame 'base_link'", 'TF_ERROR'),
        ('make_plan start NaN quaternion', _nan_q(pose(*START)), pose(*GOAL), 'not finite',
         'INVALID_POSE'),
        ('make_plan goal NaN quaternion', pose(*START), _nan_q(pose(*GOAL)), 'not finite',
         'INVALID_POSE'),
        ('make_plan goal NaN position', pose(*START), pose(math.nan, 3.0), 'not finite',
         'INVALID_POSE'),
    ]
    for name, start, goal, needle, reason in service_cases:
        since = len(probe.diagnostics)
        assert len(probe.make_plan(start, goal)) == 0, f'{name}: a path was returned'
        status = probe.wait_error(since, needle)
        assert reason in status.message, (name, status.message)

    # The refused starts left the good one in place: a topic goal plans from START.
    goal_pub.publish(pose(*GOAL))
    msg = probe.wait_for(lambda: plans and plans[-1], ANSWER_S, 'the plan of a good goal')
    assert_good_path(convert.path_to_array(msg), START, GOAL, grid)
    log = planner.log()
    assert 'Traceback' not in log
    for _, _, needle in topic_cases:
        assert needle in log, f'no log line says {needle!r}'


def test_a_bad_odometry_pose_is_refused_with_a_diagnostics_error(
        probe: Probe, start_planner: Callable) -> None:
    """Odometry is a pose input too: NaN or in another frame, refused and reported."""
    probe.node.create_publisher(OccupancyGrid, 'map', MAP_QOS).publish(make_map())
    planner = start_planner(use_odom_start=True)
    wait_until_up(probe, planner)
    odom_pub = probe.node.create_publisher(Odometry, 'odom', ODOM_QOS)
    probe.wait_for(odom_pub.get_subscription_count, STARTUP_S, 'the odom subscription')
    odom = Odometry()
    odom.header.frame_id = 'map'
    odom.pose.pose = _nan_q(pose(*START)).pose
    since = len(probe.diagnostics)
    # A stream, as odometry is (best effort: a single sample may be lost right after
    # matching).
    timer = probe.node.create_timer(0.05, lambda: odom_pub.publish(odom))
    try:
        probe.wait_for(lambda: 'odom ignored' in planner.log(), ANSWER_S,
                       'the planner to log the refused odometry')
        probe.wait_error(since, 'odom')
    finally:
        probe.node.destroy_timer(timer)
    assert planner.alive()
    assert 'not finite' in planner.log()


# ------------------------------------------------------------------ restart
def test_a_killed_planner_restarted_recovers_the_latched_map_and_plans_the_next_goal(
        probe: Probe, start_planner: Callable) -> None:
    good = make_map(frame_id='world')
    grid = grid_of(good)
    map_pub = probe.node.create_publisher(OccupancyGrid, 'map', MAP_QOS)
    map_pub.publish(good)  # published once, for the whole test
    plans = probe.collect(PathMsg, 'plan', PATH_QOS)
    start_pub = probe.node.create_publisher(PoseStamped, 'start_pose', POSE_QOS)
    goal_pub = probe.node.create_publisher(PoseStamped, 'goal_pose', POSE_QOS)

    def plan_via_topics(planner: NodeProcess, goal: tuple[float, float]) -> np.ndarray:
        probe.wait_for(start_pub.get_subscription_count, STARTUP_S, 'start_pose matched')
        before = planner.log().count('start set from start_pose')
        start_pub.publish(pose(*START, 'world'))
        probe.wait_for(lambda: planner.log().count('start set from start_pose') > before,
                       ANSWER_S, 'the start to arrive')
        count = len(plans)
        goal_pub.publish(pose(*goal, 'world'))
        msg = probe.wait_for(lambda: len(plans) > count and plans[-1], ANSWER_S,
                             f'a plan to {goal}')
        assert msg.header.frame_id == 'world'
        path = convert.path_to_array(msg)
        assert_good_path(path, START, goal, grid)
        return path

    first = start_planner()
    wait_until_up(probe, first)
    plan_via_topics(first, GOAL)
    first.kill()
    assert first.process.returncode == -signal.SIGKILL

    second = start_planner()
    wait_until_up(probe, second)
    # Nothing is re-published: the map can only come from the publisher's latched sample.
    probe.wait_for(lambda: 'map received' in second.log(), ANSWER_S,
                   'the latched map to reach the restarted planner')
    plan_via_topics(second, (18.0, 3.0))
    assert_good_path(probe.make_plan(pose(*START, 'world'), pose(*GOAL, 'world')), START,
                     GOAL, grid)
    assert 'Traceback' not in second.log()
