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
The Nav2 launch file, read as source: every node's package, executable, name, parameters.

launch, launch_ros and nav2_costmap_2d have no PyPI wheels, so the file cannot run here;
its ``Node(...)`` calls are read from the syntax tree instead
(:mod:`igwo_planner.testing.launch_file`), and each name is checked
against what it must match: this package's entry points and declared parameters, and the
parameters Nav2's costmap (costmap_2d_ros.cpp) and lifecycle manager (lifecycle_manager.cpp)
declare, jazzy branch.
"""

from __future__ import annotations

from pathlib import Path
import re
from typing import Any

from igwo_planner.ros.parameters import PARAMETERS
from igwo_planner.testing.launch_file import LaunchFile
import pytest

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch' / 'nav2_planner.launch.py'
# What Nav2 jazzy's nodes declare (navigation2, nav2_costmap_2d/src/costmap_2d_ros.cpp and
# nav2_lifecycle_manager/src/lifecycle_manager.cpp), and rclcpp's own parameter.
COSTMAP_PARAMETERS = {
    'always_send_full_costmap', 'filters', 'footprint', 'footprint_padding', 'global_frame',
    'height', 'initial_transform_timeout', 'lethal_cost_threshold', 'map_topic', 'map_vis_z',
    'observation_sources', 'origin_x', 'origin_y', 'plugins', 'publish_frequency',
    'resolution', 'robot_base_frame', 'robot_radius', 'rolling_window', 'track_unknown_space',
    'transform_tolerance', 'trinary_costmap', 'unknown_cost_value', 'update_frequency',
    'use_maximum', 'width'}
MANAGER_PARAMETERS = {'attempt_respawn_reconnection', 'autostart', 'bond_respawn_max_duration',
                      'bond_timeout', 'node_names'}
NODE_PARAMETERS = {'use_sim_time'}


def launched_nodes() -> dict[str, dict[str, Any]]:
    """Return each Node(...) of the launch file by name: its keywords, dict parameters merged."""
    nodes = {}
    for node in LaunchFile(LAUNCH).calls('Node'):
        parameters = node.get('parameters', [])
        node['parameter_names'] = {name for item in parameters if isinstance(item, dict)
                                   for name in item}
        node['parameter_files'] = [item for item in parameters if not isinstance(item, dict)]
        nodes[node['name']] = node
    return nodes


def entry_points() -> set[str]:
    text = (ROOT / 'setup.py').read_text()
    return set(re.findall(r"'([\w-]+) = igwo_planner\.[\w.]+:main'", text))


def test_the_three_nodes_are_nav2s_packages_and_this_planner() -> None:
    nodes = launched_nodes()
    assert {name: (n['package'], n['executable']) for name, n in nodes.items()} == {
        'global_costmap': ('nav2_costmap_2d', 'nav2_costmap_2d'),
        'lifecycle_manager_global_costmap': ('nav2_lifecycle_manager', 'lifecycle_manager'),
        'planner_server': ('igwo_planner', 'planner')}
    assert 'planner' in entry_points()


@pytest.mark.parametrize('name, known', [
    ('global_costmap', COSTMAP_PARAMETERS), ('lifecycle_manager_global_costmap',
                                             MANAGER_PARAMETERS),
    ('planner_server', set(PARAMETERS))])
def test_every_parameter_name_is_one_the_node_declares(name: str, known: set[str]) -> None:
    node = launched_nodes()[name]
    assert node['parameter_names'], f'{name} gets no parameters'
    assert node['parameter_names'] <= known | NODE_PARAMETERS


def test_the_planner_is_managed_on_the_costmap_and_the_manager_manages_the_costmap() -> None:
    nodes = launched_nodes()
    planner, costmap = nodes['planner_server'], nodes['global_costmap']
    assert 'managed' in planner['parameter_names']
    assert ('map', 'global_costmap/costmap') in planner['remappings']
    assert planner['parameter_files'] == costmap['parameter_files'] == ['params_file']
    assert '/global_costmap' in costmap['namespace']
    [managed] = nodes['lifecycle_manager_global_costmap']['parameters']
    assert managed['node_names'] == ['global_costmap/global_costmap']


def test_the_arguments_are_navigation_launchs() -> None:
    declared = {call['arg0'] for call in LaunchFile(LAUNCH).calls('DeclareLaunchArgument')}
    assert declared == {'namespace', 'params_file', 'use_sim_time', 'autostart'}
