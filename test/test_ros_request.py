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

"""One plan request as the node's worker runs it, on a real map, without a ROS graph."""

import math
import re
from types import SimpleNamespace
from typing import Any

from geometry_msgs.msg import PoseStamped
from igwo_planner import collision
from igwo_planner.path_cost import PathCost
from igwo_planner.planning.polyline import path_length
from igwo_planner.ros import convert, request
from igwo_planner.ros.grid_parameters import grid_options
from igwo_planner.ros.map_snapshot import MapSnapshot
from igwo_planner.ros.parameters import PARAMETERS
from igwo_planner.ros.request import attempt, no_transforms, Outcome, Start, throttled
from igwo_planner.ros.transforms import TransformError
from igwo_planner.testing.messages import pose
import numpy as np
import pytest

VALUES = {**{name: spec.default for name, spec in PARAMETERS.items()},
          'agents': 10, 'iterations': 30, 'seed': 3}


def snapshot(frame_id: str = 'map') -> MapSnapshot:
    """Return a 10 m x 10 m map at 0.5 m with a wall across the middle, open at the top."""
    data = np.zeros((20, 20), dtype=np.int8)
    data[:14, 9:11] = 100
    args = convert.occupancy_grid_args(convert.occupancy_grid_msg(data.reshape(-1), 20, 20,
                                                                  0.5))
    return MapSnapshot(args, frame_id, grid_options(VALUES))


START = Start(np.array([1.0, 1.0]), 'map', 'start_pose')


def shift(dx: float, dy: float) -> Any:
    """Return a to_frame that moves every pose from 'odom' by (dx, dy) and knows no other."""
    def to_frame(msg: PoseStamped, frame: str) -> PoseStamped:
        if msg.header.frame_id != 'odom':
            raise TransformError(f'"{msg.header.frame_id}" passed to lookupTransform '
                                 'argument source_frame does not exist.')
        return pose(msg.pose.position.x + dx, msg.pose.position.y + dy, frame)
    return to_frame


def run(goal: PoseStamped, start: Any = START, tolerance: float = 0.0,
        snap: MapSnapshot | None = None, to_frame: Any = no_transforms,
        **values: Any) -> Outcome:
    return attempt(goal, start, tolerance, snap or snapshot(), {**VALUES, **values},
                   cancel=lambda: False, progress=lambda path, cost: None, to_frame=to_frame)


def test_a_topic_goal_is_planned_around_the_wall() -> None:
    snap = snapshot()
    outcome = run(pose(9.0, 1.0), snap=snap)
    assert (outcome.reason, outcome.feasible, outcome.found) == ('NONE', True, True)
    np.testing.assert_allclose(outcome.path[[0, -1]], [[1.0, 1.0], [9.0, 1.0]])
    assert not collision.path_collides(snap.grid(grid_options(VALUES)), outcome.path)
    assert outcome.waypoints == len(outcome.path) and outcome.evaluations > 0
    assert outcome.length > 2 * 6.0, 'went through the wall'
    assert outcome.goal == 'goal=(9.00, 1.00)'


def test_a_service_request_brings_its_own_start_message() -> None:
    outcome = run(pose(9.0, 1.0), start=pose(1.0, 2.0, ''))  # empty frame: the map's
    assert outcome.found
    np.testing.assert_allclose(outcome.path[0], [1.0, 2.0])


def test_without_a_map_or_a_start_the_request_waits() -> None:
    no_map = attempt(pose(9.0, 1.0), START, 0.0, None, VALUES, lambda: False, lambda p, j: None)
    assert (no_map.reason, no_map.message, no_map.waiting) == (
        'NO_MAP', 'no map received yet', True)
    assert not no_map.found and no_map.goal == 'goal=(?)'
    why = Outcome('NO_START', 'no robot pose')
    assert run(pose(9.0, 1.0), start=why) is why and why.waiting
    assert not run(pose(9.0, 1.0)).waiting


@pytest.mark.parametrize('goal, start, tolerance, needle, goal_text', [
    (pose(math.nan, 1.0), pose(1.0, 1.0, 'odom'), 0.0, 'goal position', 'goal=(?)'),
    (pose(9.0, 1.0), pose(math.inf, 1.0, 'odom'), 0.0, 'start position', 'goal=(9.00, 1.00)'),
    (pose(9.0, 1.0), START, -0.5, 'tolerance must be finite and >= 0', 'goal=(9.00, 1.00)'),
    (pose(9.0, 1.0), START, math.nan, 'tolerance', 'goal=(9.00, 1.00)'),
])
def test_the_first_bad_input_is_reported_as_invalid_pose(
        goal: PoseStamped, start: Any, tolerance: float, needle: str, goal_text: str) -> None:
    outcome = run(goal, start, tolerance)
    assert outcome.reason == 'INVALID_POSE' and outcome.input_error and not outcome.found
    assert needle in outcome.message
    assert outcome.goal == goal_text


def test_poses_in_another_frame_are_transformed_into_the_maps() -> None:
    """A goal, a request's start and a topic start in 'odom' all go through to_frame."""
    odom_to_map = shift(0.5, -0.5)
    outcome = run(pose(8.5, 1.5, 'odom'), start=pose(0.5, 2.5, 'odom'), to_frame=odom_to_map)
    assert outcome.found and outcome.goal == 'goal=(9.00, 1.00)'
    np.testing.assert_allclose(outcome.path[[0, -1]], [[1.0, 2.0], [9.0, 1.0]])
    topic = Start(np.array([0.5, 1.5]), 'odom', 'start_pose')
    np.testing.assert_allclose(run(pose(9.0, 1.0), topic, to_frame=odom_to_map).path[0],
                               [1.0, 1.0])


@pytest.mark.parametrize('goal, start, needle', [
    (pose(9.0, 1.0, 'odom'), START, "goal is in frame 'odom'"),
    (pose(9.0, 1.0), pose(1.0, 1.0, 'world'), "start (make_plan) is in frame 'world'"),
    (pose(9.0, 1.0), Start(np.array([1.0, 1.0]), 'world', 'initialpose'),
     "start (initialpose) is in frame 'world'"),
])
def test_a_pose_tf_cannot_transform_is_tf_error_with_the_lookups_reason(
        goal: PoseStamped, start: Any, needle: str) -> None:
    outcome = run(goal, start, to_frame=shift(0.0, 0.0) if 'odom' not in needle
                  else no_transforms)
    assert (outcome.reason, outcome.input_error, outcome.found) == ('TF_ERROR', True, False)
    assert needle in outcome.message and "the map frame 'map'" in outcome.message
    assert ('does not exist' if 'odom' not in needle else 'no TF buffer') in outcome.message


def test_a_start_in_the_maps_frame_by_name_needs_no_transform() -> None:
    assert run(pose(9.0, 1.0, 'world'), snap=snapshot('world'),
               start=Start(np.array([1.0, 1.0]), 'world', 'initialpose')).found


def test_grid_and_config_problems_are_input_errors_too() -> None:
    bad_grid = run(pose(9.0, 1.0), occupied_threshold=0)
    assert (bad_grid.reason, bad_grid.input_error) == ('INVALID_MAP', True)
    assert 'occupied_threshold' in bad_grid.message
    bad_config = run(pose(9.0, 1.0), waypoints=1)
    assert (bad_config.reason, bad_config.input_error) == ('INVALID_CONFIG', True)
    assert 'waypoints' in bad_config.message


def test_tolerance_moves_an_occupied_goal_to_free_space() -> None:
    assert run(pose(5.0, 3.0)).reason != 'NONE'  # inside the wall
    moved = run(pose(5.0, 3.0), tolerance=1.5)  # out of the wall and its 0.2 m inflation
    assert moved.found and np.hypot(*(moved.path[-1] - [5.0, 3.0])) <= 1.5


def test_cancel_and_progress_reach_the_core() -> None:
    outcome = attempt(pose(9.0, 1.0), START, 0.0, snapshot(), VALUES, cancel=lambda: True,
                      progress=lambda path, cost: None)
    assert (outcome.reason, outcome.canceled, outcome.input_error) == ('CANCELED', True, False)
    seen: list[tuple[np.ndarray, float]] = []
    assert attempt(pose(9.0, 1.0), START, 0.0, snapshot(), VALUES, cancel=lambda: False,
                   progress=lambda path, cost: seen.append((path, cost))).found
    assert seen and all(p.shape[1] == 2 for p, _ in seen)
    assert all(cost == pytest.approx(path_length(p), abs=1e-9) for p, cost in seen)


def test_progress_reports_the_j_of_each_path_on_the_plans_grid() -> None:
    data = np.zeros((20, 20), dtype=np.int8)
    data[:14, 9:11] = 100
    data[14:, 9:11] = 40   # the gap every path takes costs 40: J > L on every path
    snap = MapSnapshot(convert.occupancy_grid_args(
        convert.occupancy_grid_msg(data.reshape(-1), 20, 20, 0.5)), 'map', None)
    seen: list[tuple[np.ndarray, float]] = []
    outcome = attempt(pose(9.0, 1.0), START, 0.0, snap, {**VALUES, 'cost_weight': 4.0},
                      cancel=lambda: False,
                      progress=lambda path, cost: seen.append((path, cost)))
    assert outcome.found and seen
    cost = PathCost(snap.grid(grid_options(VALUES)), 4.0)
    for path, reported in seen:
        assert reported == pytest.approx(cost.polyline(path), rel=1e-12)
        assert reported > path_length(path) + 0.5
    assert seen[-1][1] >= outcome.cost - 1e-9   # the result is no worse than its progress


def test_the_log_line_says_what_happened() -> None:
    outcome = run(pose(9.0, 1.0))
    line = outcome.log_line('goal_pose', 0.25, current=True)
    assert re.fullmatch(r'plan goal=\(9\.00, 1\.00\) \[goal_pose\]: NONE length=\d+\.\d\d m '
                        r'cost=\d+\.\d\d waypoints=\d+ time=\d\.\d{3} s evaluations=\d+ '
                        r'latency=0\.250 s',
                        line), line
    assert outcome.log_line('goal_pose', 0.25, current=False).endswith(
        ' (superseded, not published)')
    refused = Outcome('INVALID_POSE', 'goal position is not finite')
    assert refused.log_line('make_plan', 0.0, current=True) == (
        'plan goal=(?) [make_plan]: INVALID_POSE length=nan m cost=nan waypoints=0 '
        'time=0.000 s '
        'evaluations=0 latency=0.000 s (goal position is not finite)')
    assert not refused.log_line('make_plan', 0.0, current=False).endswith('published)')


def test_progress_is_throttled_to_one_path_per_period_and_stops_on_cancel(
        monkeypatch: pytest.MonkeyPatch) -> None:
    now = [1000.0]   # a fake clock: the throttle reads time.monotonic, nothing else
    monkeypatch.setattr(request, 'time', SimpleNamespace(monotonic=lambda: now[0]))
    sent: list[int] = []
    canceled = [False]
    progress = throttled(lambda path, cost: sent.append(len(path)), 0.5,
                         lambda: canceled[0])
    progress(np.zeros((1, 2)), 0.0)  # the first improvement goes out at once
    now[0] += 0.375
    progress(np.zeros((2, 2)), 0.0)
    assert sent == [1]
    now[0] += 0.125           # one period after the last one sent
    progress(np.zeros((3, 2)), 0.0)
    assert sent == [1, 3]
    now[0] += 5.0
    canceled[0] = True
    progress(np.zeros((4, 2)), 0.0)
    assert sent == [1, 3]
    every: list[int] = []
    unthrottled = throttled(lambda path, cost: every.append(len(path)), 0.0, lambda: False)
    for k in range(5):
        unthrottled(np.zeros((k, 2)), 0.0)
    assert every == [0, 1, 2, 3, 4]
