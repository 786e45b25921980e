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
The demo's last steps: a map-frame path through ``mission_bridge`` to a vehicle, and the loop.

What a ground station does with a plan, end to end over real processes: a vehicle, the
installed ``mission_bridge`` node pointed at it, and a probe node that publishes the path on
``plan`` (and the map on ``map``) and calls ``upload_mission``. The mission alone goes to the
harness's MAVSDK autopilot (:func:`run_mission_demo`); fence + mission in one call go to the
pymavlink FenceVehicle, the vehicle here that stores fences (:func:`run_fence_demo`). Then
the closed loop (:func:`run_loop_demo`): a flying vehicle, planned for from its own
position, replanned for when an obstacle appears on its route.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import time
from typing import Any

from igwo_planner.mission.items import (
    compare_missions, GeoOrigin, items_to_path, MAV_MISSION_TYPE_FENCE,
    MAV_MISSION_TYPE_MISSION, MissionItem)
from igwo_planner.ros import convert
from igwo_planner.ros.bridge_node import PLAN_QOS
from igwo_planner.ros.qos import MAP_QOS
from igwo_planner.testing.autopilot import AutopilotProcess
from igwo_planner.testing.flying_vehicle import FlightOptions
from igwo_planner.testing.mission_loop import (
    DEMO_ORIGIN, Loop, map_with_blocks, path_length, point_along)
from igwo_planner.testing.missions import ORIGIN
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from igwo_planner.testing.vehicle import FenceVehicle
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from std_srvs.srv import Trigger


def run_mission_demo(path_xy: Any, origin: GeoOrigin = ORIGIN, altitude: float = 10.0,
                     frame_id: str = 'map', env: dict | None = None,
                     log_dir: str | Path | None = None, timeout: float = 30.0,
                     params: dict[str, Any] | None = None) -> dict:
    """
    Send a map-frame path through ``mission_bridge`` to a MAVSDK autopilot; report the outcome.

    Starts the autopilot and the installed ``mission_bridge`` node pointed at it (see
    :func:`_bridge_upload`), and converts what the autopilot received back to map metres.
    Both processes are stopped before returning, whatever happened.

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
    outcome: dict = {'success': False, 'message': '', 'received': [], 'bridge_exit': None,
                     'waypoints': np.zeros((0, 2)), 'max_error_m': math.inf}
    try:
        autopilot.start()
        _bridge_upload(outcome, autopilot.connection, points, origin, deadline, env, log_dir,
                       {'altitude': float(altitude), 'map_frame': frame_id, **(params or {})})
        if outcome['success']:
            received = autopilot.wait_for_mission(max(0.1, deadline - time.monotonic()))
            outcome['received'] = received
            items = [MissionItem.from_dict(item) for item in received]
            _waypoints(outcome, items, points, origin, (params or {}).get('autopilot', 'px4'))
    except (RuntimeError, TimeoutError) as exc:
        outcome['message'] = outcome['message'] or str(exc)
        outcome['success'] = False
    finally:
        autopilot.stop()
    return outcome


def run_fence_demo(path_xy: Any, map_msg: Any, fence_items: list[MissionItem],
                   origin: GeoOrigin = ORIGIN, env: dict | None = None,
                   log_dir: str | Path | None = None, timeout: float = 30.0,
                   params: dict[str, Any] | None = None) -> dict:
    """
    Send the map's fence and the path in ONE ``upload_mission`` call (``fence_on_upload``).

    The vehicle is the harness's pymavlink :class:`~igwo_planner.testing.vehicle.FenceVehicle`
    (the MAVSDK autopilot stores no fences, and no PyPI package ships a real PX4 or
    ArduPilot SITL), with room for exactly ``len(fence_items)`` fence items. The map is
    published on ``map`` (transient local, as map_server) for the bridge to fence.  Returns
    :func:`run_mission_demo`'s dict plus ``fence_stored`` (the fence items the vehicle
    holds), ``fence_identical`` (they equal ``fence_items``), ``capacity``.
    """
    points = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    log_dir = Path(log_dir) if log_dir else None
    deadline = time.monotonic() + timeout
    outcome: dict = {'success': False, 'message': '', 'received': [], 'bridge_exit': None,
                     'waypoints': np.zeros((0, 2)), 'max_error_m': math.inf,
                     'fence_stored': [], 'fence_identical': False,
                     'capacity': len(fence_items)}
    try:
        with FenceVehicle(capacity=len(fence_items)) as vehicle:
            _bridge_upload(outcome, vehicle.connection, points, origin, deadline, env,
                           log_dir, {'fence_on_upload': True,
                                     'fence_max_vertices': len(fence_items), **(params or {})},
                           map_msg)
            stored = vehicle.stored
            outcome['received'] = list(stored[MAV_MISSION_TYPE_MISSION])
            outcome['fence_stored'] = list(stored[MAV_MISSION_TYPE_FENCE])
        outcome['fence_identical'] = compare_missions(fence_items,
                                                      outcome['fence_stored']) == []
        _waypoints(outcome, outcome['received'], points, origin,
                   (params or {}).get('autopilot', 'px4'))
    except (RuntimeError, TimeoutError) as exc:
        outcome['message'] = outcome['message'] or str(exc)
        outcome['success'] = False
    return outcome


def _waypoints(outcome: dict, items: list[MissionItem], points: np.ndarray,
               origin: GeoOrigin, autopilot_kind: str) -> None:
    """Convert received items back to map metres and measure them against the path."""
    waypoints = items_to_path(items, origin, autopilot_kind)
    outcome['waypoints'] = waypoints
    if len(waypoints):
        dist = np.linalg.norm(waypoints[:, None, :] - points[None], axis=2)
        outcome['max_error_m'] = float(dist.min(axis=1).max())


def _bridge_upload(outcome: dict, connection: str, points: np.ndarray, origin: GeoOrigin,
                   deadline: float, env: dict | None, log_dir: Path | None,
                   params: dict[str, Any], map_msg: Any = None) -> None:
    """
    Run ``mission_bridge`` on ``connection``, publish the path (and map), call upload_mission.

    The path goes out as nav_msgs/Path on ``plan`` (reliable, volatile, depth 1, as the
    planner publishes it), again until the bridge has it. The ROS side is a probe node in a
    private rclpy context, so a caller's context is left alone. Fills ``success``,
    ``message`` and ``bridge_exit`` of ``outcome``; the bridge is stopped before returning.
    """
    frame_id = params.get('map_frame', 'map')
    bridge = NodeProcess(
        'mission_bridge',
        {'connection': connection, 'origin_lat': float(origin.lat),
         'origin_lon': float(origin.lon), 'origin_alt': float(origin.alt), **params},
        env=env, log_path=log_dir / 'mission_bridge.log' if log_dir else None)
    probe = ProbeNode('mission_demo_client')
    try:
        publisher = probe.node.create_publisher(PathMsg, 'plan', PLAN_QOS)
        if map_msg is not None:
            probe.node.create_publisher(OccupancyGrid, 'map', MAP_QOS).publish(map_msg)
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
            if response is None or not any(wait in response.message for wait in (
                    'no plan received yet', 'no map received yet')):
                break
            time.sleep(0.1)  # the plan (or map) is still on its way: publish again
        if response is None:
            raise RuntimeError('upload_mission did not answer')
        outcome['success'], outcome['message'] = bool(response.success), response.message
    finally:
        probe.close()
        outcome['bridge_exit'] = bridge.stop()


def run_loop_demo(map_msg: Any, start: tuple[float, float], goal: tuple[float, float],
                  inflation_radius: float, log_dir: Path, timeout: float = 60.0,
                  env: dict | None = None) -> dict:
    """
    Fly the closed loop once: plan from the vehicle, an obstacle appears, the route changes.

    A :class:`~igwo_planner.testing.mission_loop.Loop` (planner, ``mission_bridge`` with
    ``replan_on_map_change``, the flying vehicle at ``start``) gets ``map_msg`` and a goal
    with no start; when the vehicle has flown 35 % of the plan, a 1 m block is dropped on
    the route 4 m ahead. Returns the first plan, the replacement route, the block, the
    flown track, whether it stayed out of the block and reached the goal, the number of
    missions the vehicle received and the bridge's log lines about the replan.
    """
    flight = FlightOptions(origin=DEMO_ORIGIN, start=start, speed=2.0,
                           position_rate=10.0, acceptance_radius=0.1)
    grid = {'inflation_radius': float(inflation_radius)}
    with Loop(dict(os.environ) if env is None else env, log_dir, flight=flight,
              bridge_params=grid, planner_params=grid) as loop:
        probe, vehicle = loop.probe, loop.vehicle
        probe.map_pub.publish(map_msg)
        probe.status('vehicle', lambda v: v['x'] != '', timeout)
        probe.send_goal(*goal)
        first = convert.path_to_array(probe.wait_for(
            lambda: probe.plans and probe.plans[0], timeout, 'the plan'))
        vehicle.log.wait('started', timeout)
        length = path_length(first)
        probe.wait_for(lambda: path_length(vehicle.track().xy) >= 0.35 * length, timeout,
                       '35 % of the flight')
        cx, cy = np.round(point_along(first, 0.35 * length + 4.0), 1)
        block = (cx - 0.5, cx + 0.5, cy - 0.5, cy + 0.5)
        probe.map_pub.publish(map_with_blocks(map_msg, [block]))
        vehicle.log.wait('done', 3 * timeout)
        track = vehicle.track()
        replanned = convert.path_to_array(probe.plans[-1])
        missions = len(vehicle.log.of('mission'))
        log = [line for line in loop.bridge.log().splitlines()
               if 'replan' in line or 'route blocked' in line]
    return {'first_plan': first, 'replanned': replanned, 'block': block, 'track': track.xy,
            'avoided': not track.enters(*block), 'missions': missions,
            'reached': bool(math.hypot(*(track.xy[-1] - np.asarray(goal))) < 0.5),
            'log': log}
