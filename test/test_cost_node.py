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
The planner node plans by J on a costmap: cost_weight set at runtime, J reported.

J goes into /diagnostics, the log line, and beside every plan_progress Path on
plan_progress_cost under the Path's own header.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from igwo_planner.grid import Grid
from igwo_planner.path_cost import PathCost
from igwo_planner.planning.polyline import path_length
from igwo_planner.ros import convert
from igwo_planner.ros.planner_node import DIAGNOSTICS_QOS, MAP_QOS
from igwo_planner.testing.messages import pose
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from test_planner_node import (  # noqa: F401 (fixtures)
    assert_good_path, first_plan, Planners, planners, Probe, probe, STARTUP_S,
    wait_for_planner)

pytestmark = pytest.mark.ros

START, GOAL = (2.0, 10.0), (18.0, 10.0)


def costmap() -> OccupancyGrid:
    """
    Return a 20 m map at 0.2 m: a costly disc (value 90) on the direct route, and a band.

    At occupied_threshold 99 both are traversable; at w = 4 crossing the disc costs 4.6 m a
    metre, so a cost-aware path goes round it, and every path crosses the band (value 30,
    x 15-16 m), so J > L.
    """
    n, res = 100, 0.2
    centres = (np.arange(n) + 0.5) * res
    x, y = np.meshgrid(centres, centres)
    data = np.where(np.hypot(x - 10.0, y - 10.0) < 4.0, 90, 0).astype(np.int8)
    data[(x >= 15.0) & (x < 16.0)] = 30
    return convert.occupancy_grid_msg(data.reshape(-1), n, n, res)


def found_after(diagnostics: list[DiagnosticArray], plan: int) -> dict[str, str]:
    """Return the status values of the first path found after plan number ``plan``, or {}."""
    for array in diagnostics:
        for status in array.status:
            values = {v.key: v.value for v in status.values}
            if values.get('reason') == 'NONE' and int(values.get('plan', 0)) > plan:
                return values
    return {}


def stamp_of(msg: PathMsg | DiagnosticArray) -> tuple[int, int]:
    return msg.header.stamp.sec, msg.header.stamp.nanosec


def assert_progress_carries_j(client: Probe, progress: list[PathMsg],
                              progress_cost: list[DiagnosticArray], cost: PathCost) -> None:
    """Each plan_progress_cost message matches a progress Path by header and holds its J."""
    def matched() -> list[tuple[PathMsg, dict[str, str]]]:
        paths = {stamp_of(m): m for m in list(progress)}
        return [(paths[stamp_of(a)], {v.key: v.value for v in a.status[0].values})
                for a in list(progress_cost) if stamp_of(a) in paths]
    pairs = client.wait_for(matched, 5.0, 'a plan_progress Path and its J')
    aware = [(convert.path_to_array(path), values) for path, values in pairs
             if float(values['cost']) > float(values['length']) + 1e-3]
    assert aware, 'no progress of the cost-aware plan (J above the length)'
    for path, values in aware:
        assert float(values['cost']) == pytest.approx(cost.polyline(path), abs=2e-3)
        assert float(values['length']) == pytest.approx(path_length(path), abs=2e-3)
        assert int(values['waypoints']) == len(path)
    assert all(a.status[0].name == '/igwo_planner: plan_progress' for a in progress_cost)
    assert all(a.header.frame_id == 'map' for a in progress_cost)


def test_cost_weight_set_at_runtime_plans_by_j_and_reports_it(
        probe: Probe, planners: Planners) -> None:  # noqa: F811 (the imported fixtures)
    msg = costmap()
    grid = Grid.from_occupancy_grid(**convert.occupancy_grid_args(msg), occupied_threshold=99)
    map_pub = probe.publisher(OccupancyGrid, 'map', MAP_QOS)
    map_pub.publish(msg)
    diagnostics = probe.collect(DiagnosticArray, '/diagnostics', DIAGNOSTICS_QOS)
    progress = probe.collect(PathMsg, 'plan_progress')
    progress_cost = probe.collect(DiagnosticArray, 'plan_progress_cost')
    process = planners.start(params={'occupied_threshold': 99, 'progress_period': 0.0})
    wait_for_planner(probe, planners)
    [shortest] = probe.wait_for(lambda: first_plan(probe, START, GOAL), STARTUP_S,
                                'a plan on the costmap')
    assert_good_path(shortest, START, GOAL, grid)
    first = probe.wait_for(lambda: found_after(diagnostics, 0), 5.0, 'a found plan status')
    assert float(first['cost']) == pytest.approx(float(first['length']), abs=1e-3)

    results = probe.call(SetParameters, '/igwo_planner/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name='cost_weight', value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=4.0))])).results
    assert results[0].successful
    aware = probe.make_plan(pose(*START), pose(*GOAL))
    assert_good_path(aware, START, GOAL, grid)
    cost = PathCost(grid, 4.0)
    assert cost.polyline(aware) < 0.8 * cost.polyline(shortest)  # round the disc
    assert path_length(aware) > path_length(shortest)
    second = probe.wait_for(lambda: found_after(diagnostics, int(first['plan'])), 5.0,
                            'the cost-aware plan status')
    assert float(second['cost']) == pytest.approx(cost.polyline(aware), abs=2e-3)
    assert float(second['length']) == pytest.approx(path_length(aware), abs=2e-3)
    assert float(second['cost']) > float(second['length']) + 1.0  # J, not the length
    assert_progress_carries_j(probe, progress, progress_cost, cost)
    refused = probe.call(SetParameters, '/igwo_planner/set_parameters', SetParameters.Request(
        parameters=[ParameterMsg(name='cost_weight', value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=-1.0))])).results
    assert not refused[0].successful
    assert 'cost=' in process.log()  # the log line reports J
