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
End to end: planner node -> ``plan`` -> mission_bridge -> ``upload_mission`` -> MAVSDK.

Three processes (the installed ``planner`` and ``mission_bridge`` entry points and the
MAVSDK autopilot of tools/mavsdk_autopilot.py) and this test's rclpy node, which plays
map_server and RViz: it publishes a latched map, a start and a goal, and listens to
``plan`` like the bridge does. The planner's own publication reaches the bridge; the
waypoints the autopilot received, converted back to map metres, must be the planner's
path (after the bridge's collinear simplification) within 1 cm.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
import signal
import subprocess
import threading
import time
from typing import Any

from conftest import executable, make_map, pose, ProbeNode
from geometry_msgs.msg import PoseStamped
from igwo_planner.mission.items import GeoOrigin, items_to_path, MissionItem, simplify_path
from igwo_planner.ros import convert
from igwo_planner.ros.planner_node import MAP_QOS, PATH_QOS, POSE_QOS
from mavsdk_autopilot import AutopilotProcess, BridgeProcess
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
import pytest
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros

ORIGIN = (47.397742, 8.545594, 488.0)
STARTUP_S = 30.0
PLANNER = {'agents': 30, 'iterations': 120, 'seed': 7, 'max_planning_time': 10.0}


@pytest.fixture
def processes(ros_env: dict[str, str], tmp_path: Path) -> Iterator[dict[str, Any]]:
    started: dict[str, Any] = {}
    planner_log = tmp_path / 'planner.log'
    try:
        started['autopilot'] = AutopilotProcess(
            log_path=tmp_path / 'autopilot.log').start()
        started['bridge'] = BridgeProcess(
            {'connection': started['autopilot'].connection, 'origin_lat': ORIGIN[0],
             'origin_lon': ORIGIN[1], 'origin_alt': ORIGIN[2], 'altitude': 15.0},
            env=ros_env, command=[executable('mission_bridge')],
            log_path=tmp_path / 'bridge.log')
        args = [executable('planner'), '--ros-args']
        for name, value in PLANNER.items():
            args += ['-p', f'{name}:={value}']
        with open(planner_log, 'wb') as out:
            started['planner'] = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT,
                                                  env=ros_env)
        yield started
    finally:
        planner = started.get('planner')
        if planner is not None and planner.poll() is None:
            planner.send_signal(signal.SIGINT)
            try:
                planner.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                planner.kill()
                planner.wait()
        if 'bridge' in started:
            print('--- bridge ---\n' + started['bridge'].log()[-3000:])
            started['bridge'].stop()
        if 'autopilot' in started:
            started['autopilot'].stop()
        if planner_log.exists():
            print('--- planner ---\n' + planner_log.read_text(errors='replace')[-3000:])


def test_planned_path_reaches_the_autopilot_within_1cm(processes: dict[str, Any]) -> None:
    probe = ProbeNode('end_to_end_probe')
    node = probe.node
    plans: list[PathMsg] = []
    arrived = threading.Event()

    def on_plan(msg: PathMsg) -> None:
        plans.append(msg)
        arrived.set()

    node.create_subscription(PathMsg, 'plan', on_plan, PATH_QOS)
    map_pub = node.create_publisher(OccupancyGrid, 'map', MAP_QOS)
    start_pub = node.create_publisher(PoseStamped, 'start_pose', POSE_QOS)
    goal_pub = node.create_publisher(PoseStamped, 'goal_pose', POSE_QOS)
    upload = node.create_client(Trigger, 'upload_mission')
    try:
        map_pub.publish(make_map())
        deadline = time.monotonic() + STARTUP_S
        # The planner's `plan` publisher must reach both this probe and the bridge, and both
        # of its inputs must be matched, before the goal goes out.
        while not (node.count_subscribers('plan') >= 2 and node.count_publishers('plan') >= 1
                   and start_pub.get_subscription_count() and goal_pub.get_subscription_count()
                   and upload.service_is_ready()):
            for name in ('bridge', 'autopilot'):
                assert processes[name].alive(), f'{name} exited'
            assert processes['planner'].poll() is None, 'planner exited'
            assert time.monotonic() < deadline, 'processes did not come up'
            time.sleep(0.05)
        start_pub.publish(pose(2.0, 2.0))
        time.sleep(0.3)  # the start is taken before the goal (separate topics)
        goal_pub.publish(pose(18.0, 18.0))
        assert arrived.wait(30.0), 'no plan from the planner'
        planned = convert.path_to_array(plans[-1])
        assert len(planned) >= 2 and np.allclose(planned[-1], (18.0, 18.0), atol=1e-6)
        future = upload.call_async(Trigger.Request())
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        assert done.wait(30.0), 'upload_mission did not answer'
        response = future.result()
        assert response.success, response.message
        assert 'accepted and read back identical' in response.message
        received = processes['autopilot'].wait_for_mission(10.0)
    finally:
        probe.close()
    items = [MissionItem.from_dict(item) for item in received]
    waypoints = items_to_path(items, GeoOrigin(*ORIGIN))
    expected = simplify_path(planned, 0.01)
    assert waypoints.shape == expected.shape
    assert np.linalg.norm(waypoints - expected, axis=1).max() < 0.01
    assert {item.z for item in items} == {15.0}
    assert processes['bridge'].stop(signal.SIGTERM) == 0
