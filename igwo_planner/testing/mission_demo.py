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
The demo's last step: a map-frame path through ``mission_bridge`` to a MAVSDK autopilot.

What a ground station does with a plan, end to end over real processes: the harness's MAVSDK
autopilot, the installed ``mission_bridge`` node pointed at it, and a probe node that
publishes the path on ``plan`` and calls ``upload_mission``.
"""

from __future__ import annotations

import math
from pathlib import Path
import time
from typing import Any

from igwo_planner.mission.items import GeoOrigin, items_to_path, MissionItem
from igwo_planner.ros import convert
from igwo_planner.ros.bridge_node import PLAN_QOS
from igwo_planner.testing.autopilot import AutopilotProcess
from igwo_planner.testing.missions import ORIGIN
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from nav_msgs.msg import Path as PathMsg
import numpy as np
from std_srvs.srv import Trigger


def run_mission_demo(path_xy: Any, origin: GeoOrigin = ORIGIN, altitude: float = 10.0,
                     frame_id: str = 'map', env: dict | None = None,
                     log_dir: str | Path | None = None, timeout: float = 30.0,
                     params: dict[str, Any] | None = None) -> dict:
    """
    Send a map-frame path through ``mission_bridge`` to a MAVSDK autopilot; report the outcome.

    Starts the autopilot and the installed ``mission_bridge`` node pointed at it, publishes
    the path as nav_msgs/Path on ``plan`` (reliable, volatile, depth 1, as the planner
    does), calls ``upload_mission`` and converts what the autopilot received back to map
    metres. Both processes are stopped before returning, whatever happened. The ROS side is
    a probe node in a private rclpy context, so a caller's context is left alone.

    Returns a dict: ``success`` and ``message`` (the service's answer, e.g. "mission of 12
    items accepted and read back identical ..."), ``received`` (the autopilot's items),
    ``waypoints`` (k, 2) map metres, ``max_error_m`` (largest distance of a received
    waypoint from the nearest point of ``path_xy``), ``bridge_exit`` (0 on a clean exit).
    """
    points = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    log_dir = Path(log_dir) if log_dir else None
    deadline = time.monotonic() + timeout
    autopilot = AutopilotProcess(log_path=log_dir / 'autopilot.log' if log_dir else None,
                                 env=env)
    bridge = None
    probe = ProbeNode('mission_demo_client')
    outcome: dict = {'success': False, 'message': '', 'received': [], 'bridge_exit': None,
                     'waypoints': np.zeros((0, 2)), 'max_error_m': math.inf}
    try:
        autopilot.start()
        bridge = NodeProcess(
            'mission_bridge',
            {'connection': autopilot.connection, 'origin_lat': float(origin.lat),
             'origin_lon': float(origin.lon), 'origin_alt': float(origin.alt),
             'altitude': float(altitude), 'map_frame': frame_id, **(params or {})},
            env=env, log_path=log_dir / 'mission_bridge.log' if log_dir else None)
        publisher = probe.node.create_publisher(PathMsg, 'plan', PLAN_QOS)
        client = probe.node.create_client(Trigger, 'upload_mission')
        msg = convert.path_msg(points, frame_id, probe.node.get_clock().now().to_msg())
        while not (publisher.get_subscription_count() and client.service_is_ready()):
            if time.monotonic() > deadline or not bridge.alive():
                raise RuntimeError('mission_bridge did not come up')
            time.sleep(0.05)
        response = None
        while time.monotonic() < deadline:
            msg.header.stamp = probe.node.get_clock().now().to_msg()
            publisher.publish(msg)
            response = probe.call_service(client, Trigger.Request(),
                                          max(0.1, deadline - time.monotonic()))
            if response is None or 'no plan received yet' not in response.message:
                break
            time.sleep(0.1)  # the plan is still on its way: publish again
        if response is None:
            raise RuntimeError('upload_mission did not answer')
        outcome['success'], outcome['message'] = bool(response.success), response.message
        if response.success:
            received = autopilot.wait_for_mission(max(0.1, deadline - time.monotonic()))
            outcome['received'] = received
            items = [MissionItem.from_dict(item) for item in received]
            autopilot_kind = (params or {}).get('autopilot', 'px4')
            waypoints = items_to_path(items, origin, autopilot_kind)
            outcome['waypoints'] = waypoints
            if len(waypoints):
                dist = np.linalg.norm(waypoints[:, None, :] - points[None], axis=2)
                outcome['max_error_m'] = float(dist.min(axis=1).max())
    except (RuntimeError, TimeoutError) as exc:
        outcome['message'] = outcome['message'] or str(exc)
        outcome['success'] = False
    finally:
        probe.close()
        if bridge is not None:
            outcome['bridge_exit'] = bridge.stop()
        autopilot.stop()
    return outcome
