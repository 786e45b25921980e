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
launch/planner.launch.py: what it starts, checked against the package, then started.

launch and launch_ros have no PyPI wheels, so ``ros2 launch`` cannot run here. The file is
read as a syntax tree instead (its launch arguments and its one ``Node(...)``), every name
in it is checked against what it must match (package.xml, setup.py's entry points and
data files, the node's name and declared parameters, config/planner.yaml), and then the
node is started the way launch_ros would start that ``Node``: the installed executable
with ``-r __ns:=``, the parameters file and ``-p use_sim_time:=``, and asked over ROS for
the parameters it took.
"""

from __future__ import annotations

from pathlib import Path
import re
from typing import Any

from conftest import ROOT
from igwo_planner.ros.parameters import PARAMETERS
from igwo_planner.ros.planner_node import NODE_NAME
from igwo_planner.testing.launch_file import LaunchFile
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
import pytest
from rcl_interfaces.srv import GetParameters
import yaml

LAUNCH = ROOT / 'launch' / 'planner.launch.py'


def _launch() -> tuple[dict[str, Any], dict[str, str]]:
    """Return the Node's keywords and the launch arguments' defaults (source for calls)."""
    launch = LaunchFile(LAUNCH)
    nodes = launch.calls('Node')
    assert len(nodes) == 1
    names = launch.assignments()
    arguments = {a['arg0']: names.get(a.get('default_value'), a.get('default_value'))
                 for a in launch.calls('DeclareLaunchArgument')}
    return nodes[0], arguments


def _used_configurations(value: Any) -> set[str]:
    if isinstance(value, tuple) and value[:1] == ('config',):
        return {value[1]}
    if isinstance(value, dict):
        value = list(value.values())
    if isinstance(value, list):
        return set().union(*map(_used_configurations, value)) if value else set()
    return set()


def test_the_node_is_this_package_s_planner_under_its_own_name() -> None:
    node, _ = _launch()
    package = re.search(r'<name>([^<]+)</name>', (ROOT / 'package.xml').read_text())[1]
    scripts = re.findall(r"'(\w[\w-]*) = igwo_planner\.[\w.]+:main'",
                         (ROOT / 'setup.py').read_text())
    assert node['package'] == package == 'igwo_planner'
    assert node['executable'] in scripts and node['executable'] == 'planner'
    assert node['name'] == NODE_NAME


def test_every_argument_is_used_and_every_configuration_declared() -> None:
    node, arguments = _launch()
    assert set(arguments) == {'namespace', 'params_file', 'use_sim_time'}
    assert _used_configurations(node) == set(arguments)
    assert node['namespace'] == ('config', 'namespace')
    assert node['parameters'] == [('config', 'params_file'),
                                  {'use_sim_time': ('config', 'use_sim_time')}]


def test_the_default_parameters_file_is_installed_and_names_declared_parameters() -> None:
    _, arguments = _launch()
    # The default is in the install tree: <share>/igwo_planner/config/planner.yaml.
    expected = "os.path.join(get_package_share_directory('igwo_planner'), 'config', " \
        "'planner.yaml')"
    assert arguments['params_file'] == expected
    assert "('share/' + package_name + '/config', glob('config/*.yaml'))" in (
        ROOT / 'setup.py').read_text()
    assert "glob('launch/*.launch.py')" in (ROOT / 'setup.py').read_text()
    document = yaml.safe_load((ROOT / 'config' / 'planner.yaml').read_text())
    assert list(document) == [f'/**/{NODE_NAME}']
    assert set(document[f'/**/{NODE_NAME}']['ros__parameters']) <= set(PARAMETERS)


def _argv(node: dict[str, Any], arguments: dict[str, str]) -> dict[str, Any]:
    """Return the NodeProcess arguments launch_ros would build for `node` (defaults given)."""
    values = {'namespace': 'uav7', 'params_file': str(ROOT / 'config' / 'planner.yaml'),
              'use_sim_time': 'false'}
    assert set(values) == set(arguments)
    resolve = (lambda v: values[v[1]] if isinstance(v, tuple) else v)  # noqa: E731
    files = [resolve(p) for p in node['parameters'] if not isinstance(p, dict)]
    params = {k: resolve(v) for p in node['parameters'] if isinstance(p, dict)
              for k, v in p.items()}
    assert len(files) == 1
    return {'namespace': resolve(node['namespace']), 'params_file': files[0], 'params': params}


def test_the_launched_node_runs_with_the_file_s_parameters(ros_env: dict[str, str],
                                                           tmp_path: Path) -> None:
    node, arguments = _launch()
    start = _argv(node, arguments)
    expected = yaml.safe_load(Path(start['params_file']).read_text())[
        f'/**/{NODE_NAME}']['ros__parameters']
    probe = ProbeNode('launch_probe')
    try:
        with NodeProcess(node['executable'], start['params'], env=ros_env,
                         log_path=tmp_path / 'planner.log', namespace=start['namespace'],
                         params_file=start['params_file']) as planner:
            client = probe.node.create_client(
                GetParameters, f'/{start["namespace"]}/{node["name"]}/get_parameters')
            names = ['inflation_radius', 'agents', 'use_sim_time']

            def answer() -> Any:
                assert planner.alive(), planner.log()[-2000:]
                if not client.wait_for_service(timeout_sec=0.5):
                    return None
                return probe.call_service(client, GetParameters.Request(names=names), 5.0)
            values = probe.wait_for(answer, 60.0, 'the launched planner').values
    finally:
        probe.close()
    assert values[0].double_value == pytest.approx(expected['inflation_radius'])
    assert values[1].integer_value == expected['agents']
    assert values[2].bool_value is False
