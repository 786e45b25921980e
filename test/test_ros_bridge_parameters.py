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


"""The mission bridge's parameter table, its checks and the mapping to the library configs."""

import math

from igwo_planner.mission.items import MissionConfigError
from igwo_planner.ros import parameters as planner_parameters
from igwo_planner.ros.bridge_parameters import configs, PARAMETERS, refusal
from igwo_planner.ros.parameter_table import descriptor, float_range
import pytest

DEFAULTS = {name: default for name, (default, _, _) in PARAMETERS.items()}


def test_the_defaults_need_a_geodetic_origin_and_then_map_to_the_library_configs() -> None:
    with pytest.raises(MissionConfigError, match='origin_lat and origin_lon are not set'):
        configs(DEFAULTS)
    mission, link = configs({**DEFAULTS, 'origin_lat': 47.4, 'origin_lon': 8.5,
                             'takeoff_altitude': 0.0, 'signing_key': ''})
    assert (mission.origin.lat, mission.origin.lon, mission.altitude) == (47.4, 8.5, 10.0)
    assert mission.takeoff_altitude is None, '0 means: the waypoint altitude'
    assert link.signing_key is None and link.connection == DEFAULTS['connection']
    assert (link.retries, link.timeout, link.item_timeout) == (5, 1.5, 0.25)


def test_refusals_name_the_problem_and_accept_the_defaults() -> None:
    assert refusal({}, DEFAULTS) == ''
    assert refusal(DEFAULTS, {'autopilot': 'inav'}).startswith(
        'parameter autopilot: autopilot must be one of')
    for name, value in (('origin_lat', 91.0), ('origin_lon', -180.5),
                        ('origin_alt', math.inf), ('connection', ''), ('signing_key', 'xyz')):
        assert refusal(DEFAULTS, {name: value}).startswith(f'parameter {name}: '), name
    assert refusal({}, {**DEFAULTS, 'end_action': 'loiter'}).startswith('parameter end_action')
    assert refusal(DEFAULTS, {'use_sim_time': True}) == ''  # not ours: rclpy's to check


def test_descriptors_carry_the_ranges_built_as_the_planners_are() -> None:
    baud = descriptor('baud', PARAMETERS['baud'])
    assert (baud.integer_range[0].from_value, baud.integer_range[0].to_value) == (1, 4000000)
    timeout = descriptor('timeout', PARAMETERS['timeout'])
    assert timeout.floating_point_range == float_range(0.01, 60.0)['floating_point_range']
    penalty = descriptor('penalty', planner_parameters.PARAMETERS['penalty'])
    assert penalty.floating_point_range[0].step == 0.0
