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

"""The planner node's parameter table and rules, without a node (test_planner_node.py: DDS)."""

import inspect
import math

from conftest import ROOT
from igwo_planner import optim
from igwo_planner.grid import Grid
from igwo_planner.objective import OBJECTIVES
from igwo_planner.planning import PlanConfig
from igwo_planner.ros import parameter_table, parameters
from igwo_planner.ros.bridge_parameters import PARAMETERS as BRIDGE_PARAMETERS
from igwo_planner.ros.grid_parameters import grid_options, GRID_SPECS
from igwo_planner.ros.parameters import PARAMETERS
import numpy as np
import pytest
from rcl_interfaces.msg import ParameterDescriptor
import yaml

DEFAULTS = {name: spec.default for name, spec in PARAMETERS.items()}


def test_the_config_file_has_every_default_with_its_exact_type() -> None:
    # rclpy refuses a parameters-file value of another type than the declared default
    # (penalty: 10 for 10.0), and 10 == 10.0 would pass a plain equality test.
    doc = yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())
    values = doc['/**/igwo_planner']['ros__parameters']
    assert list(values) == list(PARAMETERS)
    assert {name: (type(v), v) for name, v in values.items()} == {
        name: (type(v), v) for name, v in DEFAULTS.items()}


def test_the_defaults_lie_in_their_bounds_and_are_accepted() -> None:
    for name, spec in PARAMETERS.items():
        assert spec.description, name
        if spec.bounds is not None:
            assert spec.bounds[0] <= spec.default <= spec.bounds[1], name
            assert all(type(b) is type(spec.default) for b in spec.bounds), name
    assert parameters.refusal({}, DEFAULTS) == ''


@pytest.mark.parametrize('name', list(PARAMETERS))
def test_each_descriptor_carries_the_description_and_a_range_of_the_right_type(
        name: str) -> None:
    spec = PARAMETERS[name]
    descriptor = parameter_table.descriptor(name, spec)
    assert isinstance(descriptor, ParameterDescriptor)
    assert (descriptor.name, descriptor.description) == (name, spec.description)
    ranges = [(r.from_value, r.to_value, r.step) for r in descriptor.integer_range]
    float_ranges = [(r.from_value, r.to_value, r.step) for r in descriptor.floating_point_range]
    if spec.bounds is None:
        assert ranges == float_ranges == []
    elif isinstance(spec.default, int):
        assert ranges == [(*spec.bounds, 1)] and float_ranges == []
    else:
        assert float_ranges == [(*spec.bounds, 0.0)] and ranges == []


def test_refusal_names_the_problem_with_the_known_choices() -> None:
    reason = parameters.refusal(DEFAULTS, {'algorithm': 'simulated_annealing'})
    assert 'simulated_annealing' in reason and all(a in reason for a in optim.ALGORITHMS)
    reason = parameters.refusal(DEFAULTS, {'objective': 'shortest'})
    assert 'shortest' in reason and all(o in reason for o in OBJECTIVES)
    assert parameters.refusal(DEFAULTS, {'algorithm': 'pso', 'objective': 'paper'}) == ''
    reason = parameters.refusal(DEFAULTS, {'seed_neighbours': 12})
    assert '12' in reason and all(str(n) in reason for n in (8, 16, 32))
    assert parameters.refusal(DEFAULTS, {'seed_neighbours': 16}) == ''


def test_refusal_checks_agents_against_the_algorithm_in_the_merged_values() -> None:
    needs = optim.ALGORITHMS['igwo'].min_agents
    few = {**DEFAULTS, 'algorithm': 'pso', 'agents': needs - 1}
    assert optim.ALGORITHMS['pso'].min_agents < needs
    assert parameters.refusal({}, few) == ''
    # Switching the algorithm alone is refused when the current agents are too few for it.
    assert f'agents >= {needs}' in parameters.refusal(few, {'algorithm': 'igwo'})
    assert parameters.refusal(few, {'algorithm': 'igwo', 'agents': needs}) == ''


@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf])
def test_refusal_refuses_a_non_finite_float_change(value: float) -> None:
    reason = parameters.refusal(DEFAULTS, {'max_planning_time': value})
    assert reason == f'max_planning_time must be finite, got {value}'
    assert parameters.refusal({}, {**DEFAULTS, 'penalty': value}).startswith('penalty')


def test_plan_config_maps_the_values_and_a_negative_seed_to_a_fresh_one() -> None:
    def cancel() -> bool:
        return False

    def progress(path: np.ndarray) -> None:
        pass
    config = parameters.plan_config(DEFAULTS, 0.5, cancel, progress)
    for name in ('algorithm', 'agents', 'iterations', 'waypoints', 'objective', 'penalty',
                 'max_planning_time', 'path_resolution', 'seed_tighten', 'seed_refine',
                 'stall_iterations', 'cost_weight', 'unknown_cost'):
        assert getattr(config, name) == DEFAULTS[name], name
    assert config.seed_neighbours == (DEFAULTS['seed_neighbours'],)
    # the node's defaults are the library's (the seeding and the stall rule)
    library = PlanConfig()
    assert (config.seed_neighbours, config.seed_tighten, config.seed_refine,
            config.stall_iterations) == (library.seed_neighbours, library.seed_tighten,
                                         library.seed_refine, library.stall_iterations)
    assert parameters.plan_config({**DEFAULTS, 'seed_refine': 1}, 0.0, cancel,
                                  progress).seed_refine == 1
    assert DEFAULTS['seed'] < 0 and config.seed is None
    assert (config.goal_tolerance, config.cancel, config.progress) == (0.5, cancel, progress)
    assert parameters.plan_config({**DEFAULTS, 'seed': 0}, 0.0, cancel, progress).seed == 0
    with pytest.raises(ValueError, match='waypoints'):
        parameters.plan_config({**DEFAULTS, 'waypoints': 1}, 0.0, cancel, progress)
    costly = parameters.plan_config({**DEFAULTS, 'cost_weight': 4.0, 'unknown_cost': 30.0},
                                    0.0, cancel, progress)
    assert (costly.cost_weight, costly.unknown_cost) == (4.0, 30.0)
    assert (config.cost_weight, config.unknown_cost) == (0.0, 0.0)  # shortest by default


def test_grid_options_are_the_grid_keywords_and_change_the_grid() -> None:
    options = grid_options(DEFAULTS)
    keywords = inspect.signature(Grid.from_occupancy_grid).parameters
    assert set(options) == set(GRID_SPECS) <= set(keywords)
    # one definition for both nodes: the same names, defaults and ranges
    for name, spec in GRID_SPECS.items():
        for table in (PARAMETERS, BRIDGE_PARAMETERS):
            assert (table[name].default, table[name].bounds) == (spec.default, spec.bounds)
            assert table[name].description.startswith(spec.description)
    data = np.zeros(25, dtype=np.int8)
    data[12] = 70  # the centre cell: occupied at the default threshold
    data[0] = -1
    grid = Grid.from_occupancy_grid(data, 5, 5, 1.0, 0.0, 0.0, **grid_options(
        {**DEFAULTS, 'inflation_radius': 0.0}))
    assert grid.blocked.sum() == 2
    inflated = Grid.from_occupancy_grid(data, 5, 5, 1.0, 0.0, 0.0, **grid_options(
        {**DEFAULTS, 'inflation_radius': 1.0, 'unknown_is_occupied': False,
         'occupied_threshold': 80}))
    assert inflated.blocked.sum() == 0
