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
The planner node's ROS parameters: names, defaults, descriptions, ranges and their rules.

The table is the single source: the node declares exactly these (the grid parameters from
:mod:`~igwo_planner.ros.grid_parameters`, shared with the mission bridge),
config/planner.yaml repeats the defaults (a test checks that they are equal), and
:func:`plan_config` and :func:`~igwo_planner.ros.grid_parameters.grid_options` map the
values to the core's types. Every parameter is read afresh when a plan starts, so changing
any of them at runtime is safe: it applies to the next plan. rclpy enforces the types and
the ranges of the descriptors; :func:`refusal` adds the checks that need the core or
several parameters at once, so that a change it accepts never makes a plan fail.
``managed`` is the exception: it chooses the kind of node
(:mod:`~igwo_planner.ros.lifecycle`), so it is read once, before the node exists.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
import math
from typing import Any

from igwo_planner import optim
from igwo_planner.objective import OBJECTIVES
from igwo_planner.planning import PlanConfig
from igwo_planner.planning.config import SEED_NEIGHBOURS, SEED_REFINE_MAX
from igwo_planner.planning.seeding import REFINED_MAX_CELLS
from igwo_planner.ros.grid_parameters import grid_parameters
from igwo_planner.ros.parameter_table import Spec
import numpy as np


PARAMETERS: dict[str, Spec] = {
    'algorithm': Spec('igwo', 'optimizer: one of igwo, gwo, pso, woa'),
    'agents': Spec(40, 'search agents (wolves) per iteration', (3, 10000)),
    'iterations': Spec(200, 'maximum optimizer iterations per plan', (1, 100000)),
    'waypoints': Spec(20, 'path points m incl. start and goal (a minimum: raised when the '
                          'map needs more corners)', (2, 500)),
    'objective': Spec('default', "path objective: 'default' or the paper's Eq. (11) 'paper'"),
    'penalty': Spec(10.0, 'penalty per obstacle crossing (P in the paper)', (0.0, 1.0e9)),
    'cost_weight': Spec(0.0, 'w of the path cost J = integral of (1 + w v / 100) ds, v the '
                             'cell value under the path (on a Nav2 costmap the inflation '
                             'cost); 0 = the shortest path', (0.0, 1000.0)),
    'unknown_cost': Spec(0.0, 'the value v (0-100) of an unknown cell in J when '
                              'unknown_is_occupied is false', (0.0, 100.0)),
    'seed': Spec(-1, 'random seed of each plan; -1 draws a fresh random seed', (-1, 2**31 - 1)),
    'seed_neighbours': Spec(32, "directions of the seed's grid search: 8, 16 or 32 (more: "
                                'closer to Euclidean, the right side of an obstacle)', (8, 32)),
    'seed_tighten': Spec(20, 'elastic-band passes pulling the seed onto obstacle corners; '
                             '0 = off', (0, 1000)),
    'seed_refine': Spec(4, "the seed's fine grid search splits each cell into at most k x k "
                           'sub-cells, k as large as keeps the split grid within '
                           f'{REFINED_MAX_CELLS} cells (small maps: its path then comes '
                           'closer to the obstacle corners); 1 = no split',
                        (1, SEED_REFINE_MAX)),
    'stall_iterations': Spec(40, 'stop once this many iterations gained < 1e-3 cell; 0 = '
                                 'run every iteration', (0, 100000)),
    **grid_parameters(' before planning'),
    'max_planning_time': Spec(5.0, 'time limit of one plan (s); 0 = no limit', (0.0, 3600.0)),
    'path_resolution': Spec(0.0, 'densify the published path to this spacing (m); 0 = off',
                            (0.0, 100.0)),
    'replan_on_map_update': Spec(False, 're-plan the current goal when a new map arrives'),
    'use_odom_start': Spec(False, 'start from the latest odom pose instead of the TF robot '
                                  'pose / start_pose / initialpose'),
    'global_frame': Spec('', "frame the plans are made in (Nav2's costmap global_frame); "
                             "empty = the map's frame_id, else it must equal it"),
    'robot_base_frame': Spec('base_link', 'frame whose TF pose in global_frame is the start '
                                          'of a request that brings none'),
    'transform_tolerance': Spec(0.3, 'how long (s) a TF lookup waits, and how old the robot '
                                     'pose may be before it is refused (TF_ERROR)',
                                (0.0, 60.0)),
    'progress_period': Spec(0.1, 'minimum interval (s) between plan_progress messages; 0 = '
                                 'every improvement', (0.0, 10.0)),
    'planner_ids': Spec(['GridBased'], 'planner_id values the Nav2 actions accept (an empty '
                                       'planner_id too); any other is INVALID_PLANNER'),
    'managed': Spec(False, 'start as a lifecycle node that plans only while active (fixed at '
                           'start-up)'),
}


def refusal(current: Mapping[str, Any], changes: Mapping[str, Any]) -> str:
    """
    Return why setting `changes` on top of the `current` values is refused, or ''.

    At start-up pass no current values and all values as changes. The known names come
    from the core (optimizer registry, objectives), and so does the least number of agents
    an algorithm needs; a float must be finite (the descriptor ranges let NaN through).
    """
    merged = {**current, **changes}
    algorithm = merged.get('algorithm')
    if algorithm not in optim.ALGORITHMS:
        return (f"algorithm '{algorithm}' is not one of "
                f"{', '.join(sorted(optim.ALGORITHMS))}")
    if merged.get('objective') not in OBJECTIVES:
        return f"objective '{merged.get('objective')}' is not one of {', '.join(OBJECTIVES)}"
    min_agents = optim.ALGORITHMS[algorithm].min_agents
    if merged.get('agents', min_agents) < min_agents:
        return f"algorithm '{algorithm}' needs agents >= {min_agents}"
    for name, value in changes.items():
        if isinstance(value, float) and not math.isfinite(value):
            return f'{name} must be finite, got {value}'
    if merged.get('seed_neighbours', 32) not in SEED_NEIGHBOURS:
        return (f"seed_neighbours must be one of {', '.join(map(str, SEED_NEIGHBOURS))}, "
                f"got {merged.get('seed_neighbours')}")
    ids = merged.get('planner_ids', ['GridBased'])
    if not ids or not all(ids) or len(set(ids)) != len(ids):
        return f'planner_ids must be distinct non-empty names, got {list(ids)}'
    if current and changes.get('managed', current['managed']) != current['managed']:
        return 'managed is fixed at start-up (it decides the kind of node)'
    return ''


def plan_config(values: Mapping[str, Any], tolerance: float, cancel: Callable[[], bool],
                progress: Callable[[np.ndarray], None]) -> PlanConfig:
    """
    Return the PlanConfig of one plan from parameter `values`.

    A seed < 0 draws a fresh one per plan; `tolerance` is a make_plan request's (0 for topic
    goals). Raises ValueError for a combination PlanConfig refuses that :func:`refusal` let
    through.
    """
    return PlanConfig(
        algorithm=values['algorithm'], agents=values['agents'],
        iterations=values['iterations'], waypoints=values['waypoints'],
        objective=values['objective'], penalty=values['penalty'],
        cost_weight=values['cost_weight'], unknown_cost=values['unknown_cost'],
        seed=None if values['seed'] < 0 else values['seed'],
        seed_neighbours=(values['seed_neighbours'],), seed_tighten=values['seed_tighten'],
        seed_refine=values['seed_refine'],
        stall_iterations=values['stall_iterations'],
        max_planning_time=values['max_planning_time'],
        path_resolution=values['path_resolution'],
        goal_tolerance=tolerance, cancel=cancel, progress=progress)
