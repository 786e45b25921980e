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
MAVSDK autopilot of igwo_planner.testing) and this test's rclpy node, which plays
map_server and RViz: it publishes a latched map, a start and a goal, and listens to
``plan`` like the bridge does. The planner's own publication reaches the bridge; the
waypoints the autopilot received, converted back to map metres, must be the planner's
path (after the bridge's collinear simplification) within 1 cm.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
import signal
import threading
import time
from typing import Any

from geometry_msgs.msg import PoseStamped
from igwo_planner.mission.items import items_to_path, MissionItem, simplify_path
from igwo_planner.ros import convert
from igwo_planner.ros.planner_node import MAP_QOS, PATH_QOS, POSE_QOS
from igwo_planner.testing.autopilot import AutopilotProcess
from igwo_planner.testing.messages import make_map, pose
from igwo_planner.testing.missions import ORIGIN
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
import pytest
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros

STARTUP_S = 30.0
PLANNER = {'agents': 30, 'iterations': 120, 'seed': 7, 'max_planning_time': 10.0}


@pytest.fixture
def processes(ros_env: dict[str, str], tmp_path: Path) -> Iterator[dict[str, Any]]:
    started: dict[str, Any] = {}
    try:
        started['autopilot'] = AutopilotProcess(
            log_path=tmp_path / 'autopilot.log').start()
        started['bridge'] = NodeProcess(
            'mission_bridge',
            {'connection': started['autopilot'].connection, 'origin_lat': ORIGIN.lat,
             'origin_lon': ORIGIN.lon, 'origin_alt': ORIGIN.alt, 'altitude': 15.0},
            env=ros_env, log_path=tmp_path / 'bridge.log')
        started['planner'] = NodeProcess('planner', PLANNER, env=ros_env,
                                         log_path=tmp_path / 'planner.log')
        yield started
    finally:
        for name in ('planner', 'bridge'):
            if name in started:
                code = started[name].stop()
                print(f'--- {name} (exit {code}) ---\n' + started[name].log()[-3000:])
        if 'autopilot' in started:
            started['autopilot'].stop()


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
            for name in ('planner', 'bridge', 'autopilot'):
                assert processes[name].alive(), f'{name} exited'
            assert time.monotonic() < deadline, 'processes did not come up'
            time.sleep(0.05)
        start_pub.publish(pose(2.0, 2.0))
        time.sleep(0.3)  # the start is taken before the goal (separate topics)
        goal_pub.publish(pose(18.0, 18.0))
        assert arrived.wait(30.0), 'no plan from the planner'
        planned = convert.path_to_array(plans[-1])
        assert len(planned) >= 2 and np.allclose(planned[-1], (18.0, 18.0), atol=1e-6)
        # The plan reaches this probe and the bridge separately, and `plan` is volatile (as
        # Nav2's): published before the planner's writer has matched the bridge's reader
        # (graph discovery, which the wait above sees, runs ahead of endpoint matching), it
        # is not delivered to the bridge. Then upload_mission answers 'no plan received yet';
        # the goal is sent again, as an operator would, until the bridge has a plan.
        deadline = time.monotonic() + 20.0
        while True:
            response = probe.call_service(upload, Trigger.Request(), 30.0)
            assert response is not None, 'upload_mission did not answer'
            if 'no plan received yet' not in response.message:
                break
            assert time.monotonic() < deadline, 'the bridge never received a plan'
            arrived.clear()
            goal_pub.publish(pose(18.0, 18.0))
            assert arrived.wait(30.0), 'no plan from the planner'
            time.sleep(0.2)
        assert response.success, response.message
        assert 'accepted and read back identical' in response.message
        planned = convert.path_to_array(plans[-1])  # the plan the bridge uploaded
        received = processes['autopilot'].wait_for_mission(10.0)
    finally:
        probe.close()
    items = [MissionItem.from_dict(item) for item in received]
    waypoints = items_to_path(items, ORIGIN)
    expected = simplify_path(planned, 0.01)
    assert waypoints.shape == expected.shape
    assert np.linalg.norm(waypoints - expected, axis=1).max() < 0.01
    assert {item.z for item in items} == {15.0}
    assert processes['bridge'].stop(signal.SIGTERM) == 0
