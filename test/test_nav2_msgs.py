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
The nav2_msgs subset the Makefile builds (interfaces/nav2_msgs): loadable and usable.

A Nav2 client built from apt's ros-jazzy-nav2-msgs only talks to the planner when the type
hashes match, and those follow from the definitions' text: the files must stay byte for
byte upstream's (test_interfaces.py checks them with the other packages'). Run as a
script, this file is the child process of the round-trip test: a minimal
ComputePathToPose action server and IsPathValid service (the planner's real ones are
tested in their own files).
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
import shutil
import subprocess
import sys

from igwo_planner.testing.messages import pose
from igwo_planner.testing.probe import ProbeNode
from igwo_planner.testing.processes import spawn
from nav2_msgs.action import ComputePathToPose
from nav2_msgs.srv import IsPathValid
import pytest
import rclpy
from rclpy.action import ActionClient, ActionServer
from rclpy.action.server import ServerGoalHandle
from rclpy.executors import ExternalShutdownException

# Not conftest's ROOT: this file also runs as the server's script, and importing conftest
# there would tie the server to make's pid (IGWO_TEST_PARENT_PID) instead of this test's.
ROOT = Path(__file__).resolve().parents[1]
# Nav2's names under a namespace of this test's own: a planner of another run that shares the
# domain by chance (`make demo` picks one at random) never takes the goal.
ACTION, SERVICE = 'nav2_msgs_echo/compute_path_to_pose', 'nav2_msgs_echo/is_path_valid'


def test_loads_without_setup_file_or_library_path(tmp_path: Path) -> None:
    """The venv's python finds the types and their C type support as it finds rclpy's."""
    env = {key: value for key, value in os.environ.items()
           if key not in ('LD_LIBRARY_PATH', '_ROS_WHEELS_BOOTSTRAP_COMPLETE')}
    env['AMENT_PREFIX_PATH'] = sys.prefix
    code = ('from ament_index_python import get_package_share_directory as share\n'
            'from nav2_msgs.action import ComputePathToPose as A\n'
            'from rclpy.serialization import deserialize_message, serialize_message\n'
            'goal = A.Goal(planner_id="GridBased", use_start=True)\n'
            'back = deserialize_message(serialize_message(goal), A.Goal)\n'
            'print(back.planner_id, back.use_start, A.Result.NO_VALID_PATH, share("nav2_msgs"))')
    result = subprocess.run([sys.executable, '-c', code], env=env, cwd=tmp_path,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ['GridBased', 'True', '208',
                                     str(Path(sys.prefix) / 'share' / 'nav2_msgs')]


@pytest.mark.parametrize('present', [(), ('cmake',)])
def test_missing_toolchain_is_one_line(tmp_path: Path, present: tuple[str, ...]) -> None:
    """
    Without cmake or a compiler the set-up says what to install, before any CMake runs.

    make rebuilds only the nav2_msgs step (``-W``: its CMakeLists counts as changed; ``-o``:
    the wheels stay as they are), with a PATH that holds at most cmake.
    """
    for tool in present:
        (tmp_path / tool).symlink_to(shutil.which(tool))
    env = dict(os.environ, PATH=str(tmp_path), ROS_DOMAIN_ID='0')
    result = subprocess.run(
        [shutil.which('make'), '-C', str(ROOT), '-o', '.venv/.stamp-wheels',
         '-W', 'interfaces/nav2_msgs/CMakeLists.txt', '.venv/.stamp-nav2_msgs'],
        env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode != 0
    first = result.stderr.splitlines()[0]
    missing = ' '.join(tool for tool in ('cmake', 'cc', 'c++') if tool not in present)
    assert first.endswith(f'not found: {missing}; install them '
                          '(Debian/Ubuntu: apt-get install cmake g++ python3-dev)'), result.stderr
    assert 'CMake' not in result.stdout + result.stderr


class ActionProbe(ProbeNode):
    """A Nav2-style client: the ComputePathToPose action and the IsPathValid service."""

    def __init__(self) -> None:
        super().__init__('nav2_msgs_probe')
        self.action = ActionClient(self.node, ComputePathToPose, ACTION)
        self.service = self.node.create_client(IsPathValid, SERVICE)


def test_action_and_service_round_trip(ros_env: dict[str, str]) -> None:
    """A goal and a request cross to another process and back with every field intact."""
    server = spawn([sys.executable, __file__], env=ros_env, cwd=ROOT,
                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    probe = ActionProbe()
    try:
        # A loaded 2-core machine takes seconds to start a Python rclpy process.
        assert probe.action.wait_for_server(timeout_sec=60.0), 'no action server'
        goal = ComputePathToPose.Goal(goal=pose(4.0, 5.0), start=pose(1.0, 2.0),
                                      planner_id='GridBased', use_start=True)
        sent = probe.on_spin_thread(probe.action.send_goal_async, goal)
        handle = probe.wait_for(lambda: sent.done() and sent.result(), 10.0, 'goal accepted')
        assert handle.accepted
        done = probe.on_spin_thread(handle.get_result_async)
        result = probe.wait_for(lambda: done.done() and done.result(), 10.0, 'result').result
        assert [(p.pose.position.x, p.pose.position.y) for p in result.path.poses] == [
            (1.0, 2.0), (4.0, 5.0)]
        assert (result.error_code, result.error_msg) == (ComputePathToPose.Result.NONE,
                                                         'GridBased')

        assert probe.service.wait_for_service(timeout_sec=10.0), 'no is_path_valid service'
        request = IsPathValid.Request()
        request.path.poses = [pose(1.0, 1.0), pose(-1.0, 1.0), pose(2.0, 1.0)]
        answer = probe.service.call_async(request)
        response = probe.wait_for(lambda: answer.done() and answer.result(), 10.0, 'response')
        assert (response.is_valid, list(response.invalid_pose_indices)) == (False, [1])
    finally:
        probe.close()
        server.terminate()
        try:
            output = server.communicate(timeout=10)[0]
        except subprocess.TimeoutExpired:  # the echo helper's DDS teardown, not the subject
            server.kill()  # of this test, can stall for seconds on a loaded machine
            output = server.communicate()[0]
    assert server.returncode in (0, -15, -9), output


def _serve() -> None:
    """Answer every goal with [start, goal] and flag the poses at x < 0, until terminated."""
    rclpy.init()
    node = rclpy.create_node('nav2_msgs_echo')

    def execute(handle: ServerGoalHandle) -> ComputePathToPose.Result:
        result = ComputePathToPose.Result(error_msg=handle.request.planner_id)
        result.path.poses = [handle.request.start, handle.request.goal]
        handle.succeed()
        return result

    def validate(request: IsPathValid.Request,
                 response: IsPathValid.Response) -> IsPathValid.Response:
        response.invalid_pose_indices = [index for index, stamped in
                                         enumerate(request.path.poses)
                                         if stamped.pose.position.x < 0]
        response.is_valid = not response.invalid_pose_indices
        return response

    ActionServer(node, ComputePathToPose, ACTION, execute)
    node.create_service(IsPathValid, SERVICE, validate)
    with contextlib.suppress(KeyboardInterrupt, ExternalShutdownException):
        rclpy.spin(node)


if __name__ == '__main__':
    _serve()
