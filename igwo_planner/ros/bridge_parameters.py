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
The mission bridge node's ROS parameters and how their values map to the mission library.

One table (defaults equal config/mission_bridge.yaml), the checks rclpy's descriptor types
and ranges do not make (:func:`refusal`), and :func:`configs`, which turns one snapshot of
the values into :mod:`igwo_planner.mission`'s MissionConfig and LinkConfig. No node here,
so the mapping is tested without a ROS graph.
"""

from __future__ import annotations

from collections.abc import Mapping
import math
from typing import Any

from igwo_planner.fence import DEFAULT_INCLUSION, DEFAULT_MAX_VERTICES, INCLUSIONS
from igwo_planner.mission.items import (
    AUTOPILOTS, END_ACTIONS, GeoOrigin, MissionConfig, MissionConfigError)
from igwo_planner.mission.origin import ORIGIN_SOURCES
from igwo_planner.mission.protocol import LinkConfig, parse_signing_key
from igwo_planner.ros.grid_parameters import grid_parameters
from igwo_planner.ros.parameter_table import Spec

# Defaults equal config/mission_bridge.yaml (a test checks it).
PARAMETERS: dict[str, Spec] = {
    'connection': Spec('udpin:0.0.0.0:14550', 'pymavlink connection string: udpin:HOST:PORT, '
                       'udpout:HOST:PORT, tcp:HOST:PORT or a serial device (with baud)'),
    'baud': Spec(57600, 'serial baud rate', (1, 4000000)),
    'source_system': Spec(255, 'our MAVLink system id', (1, 255)),
    'source_component': Spec(190, 'our MAVLink component id (190 = mission planner)',
                             (0, 255)),
    'target_system': Spec(1, "the vehicle's system id", (1, 255)),
    'target_component': Spec(1, "the autopilot's component id (0 = any)", (0, 255)),
    'map_frame': Spec('map', 'the only frame_id a plan may have'),
    'origin_lat': Spec(math.nan, 'WGS84 latitude of the map origin, degrees (required)'),
    'origin_lon': Spec(math.nan, 'WGS84 longitude of the map origin, degrees (required)'),
    'origin_alt': Spec(0.0, 'height of the map origin, m (geodesy, ArduPilot home placeholder)'),
    'altitude': Spec(10.0, 'waypoint altitude relative to home, m', (-1000.0, 10000.0)),
    'acceptance_radius': Spec(0.0, 'NAV_WAYPOINT acceptance radius, m; 0 flies to each '
                              "waypoint (the planner's paths pass obstacle corners, so "
                              'turning early cuts into them; PX4 takes 0 as its default)',
                              (0.0, 1000.0)),
    'hold_time': Spec(0.0, 'NAV_WAYPOINT hold time, s', (0.0, 3600.0)),
    'takeoff': Spec(False, 'start the mission with NAV_TAKEOFF at the first point'),
    'takeoff_altitude': Spec(0.0, 'NAV_TAKEOFF altitude relative to home, m; 0 = altitude',
                             (0.0, 10000.0)),
    'end_action': Spec('none', "after the last waypoint: 'none', 'rtl' or 'land'"),
    'autopilot': Spec('px4', "'px4', 'ardupilot' (seq 0 is home) or 'generic'"),
    'simplify': Spec(True, 'drop collinear interior waypoints'),
    'simplify_tolerance': Spec(0.01, 'max distance of a dropped point from the kept path, m',
                               (0.0, 100.0)),
    'verify': Spec(True, 'download the mission after upload and compare item by item'),
    'auto_upload': Spec(False, 'upload every new plan, not only on upload_mission'),
    'timeout': Spec(1.5, 'mission protocol default timeout, s (spec: 1.5)',
                    (0.01, 60.0)),
    'item_timeout': Spec(0.25, 'mission item timeout, s (spec: 0.25)', (0.01, 60.0)),
    'retries': Spec(5, 'resends without progress before giving up (spec: 5)', (0, 100)),
    'attempts': Spec(3, 'whole-transfer attempts when the vehicle abandons a transfer',
                     (1, 20)),
    'adaptive_timeouts': Spec(True, 'resend early, after the measured round-trip timeout'),
    'heartbeat_timeout': Spec(5.0, "wait for / lose the vehicle's HEARTBEAT after this, s",
                              (0.1, 600.0)),
    'signing_key': Spec('', 'MAVLink 2 signing key, 64 hex digits; empty = no signing'),
    'accept_unsigned': Spec(False, 'with a key, still accept unsigned/wrongly signed messages'),
    'diagnostics_period': Spec(1.0, 'seconds between /diagnostics messages',
                               (0.1, 3600.0)),
    'origin_source': Spec('parameters', "where the map origin comes from: 'parameters' "
                          "(origin_lat/lon/alt), 'gps_global_origin' (the vehicle's EKF "
                          "origin) or 'home_position' (its home), asked before each upload"),
    'fence_on_upload': Spec(False, 'upload the fence of the latest map before each mission'),
    'fence_max_vertices': Spec(DEFAULT_MAX_VERTICES, 'fence items the autopilot stores (PX4 '
                               '64, ArduPilot 70)', (4, 100000)),
    'fence_inclusion': Spec(DEFAULT_INCLUSION, "the fence's inclusion polygon: 'free_space' "
                            "(the outline of the free space that holds the plan's start) or "
                            "'extent' (the map's)"),
    'fence_margin': Spec(0.0, 'how far a fence polygon may grow beyond an obstacle, m; 0 = '
                         'half the inflation radius', (0.0, 100.0)),
    **grid_parameters(" (set as the planner's: the fence and the route check use its grid)"),
    'vehicle_frame': Spec('base_link', "the TF child frame of the vehicle's pose (the "
                          "planner's robot_base_frame)"),
    'publish_vehicle_tf': Spec(True, 'publish TF map_frame -> vehicle_frame from telemetry'),
    'telemetry_timeout': Spec(1.0, 'after this long without a valid position the pose is '
                              'stale: no TF, reported in /diagnostics, s', (0.05, 60.0)),
    'telemetry_rate': Spec(10.0, 'GLOBAL_POSITION_INT rate asked of a vehicle that sends '
                           'none (SET_MESSAGE_INTERVAL), Hz; 0 = never ask', (0.0, 100.0)),
    'max_vehicle_speed': Spec(60.0, 'a position further from the last one than this speed '
                              'allows (+5 m) is a glitch and ignored, m/s', (0.1, 1000.0)),
    'max_start_distance': Spec(5.0, 'a path starting further than this from the vehicle '
                               'is refused (when its position is known), m',
                               (0.0, 100000.0)),
    'replan_on_map_change': Spec(False, 'check the remaining route on every new map and '
                                 'replace it by a new plan when blocked'),
    'pause_on_no_path': Spec(True, 'pause the vehicle (DO_PAUSE_CONTINUE) when a blocked '
                             'route has no replacement; continue when one is found'),
    'replan_timeout': Spec(10.0, 'a replan the planner has not answered after this is '
                           'taken as no path, s', (0.1, 600.0)),
}


def _problem(name: str, value: Any) -> str:
    """Return why one value of parameter `name` is unacceptable, or '' if it is fine."""
    if name == 'autopilot' and value not in AUTOPILOTS:
        return f'autopilot must be one of {", ".join(AUTOPILOTS)}'
    if name == 'end_action' and value not in END_ACTIONS:
        return f'end_action must be one of {", ".join(END_ACTIONS)}'
    if name == 'signing_key':
        try:
            parse_signing_key(value)
        except ValueError as exc:
            return str(exc)
    if name == 'origin_lat' and not (math.isnan(value) or -90.0 <= value <= 90.0):
        return 'origin_lat must be within [-90, 90]'
    if name == 'origin_lon' and not (math.isnan(value) or -180.0 <= value <= 180.0):
        return 'origin_lon must be within [-180, 180]'
    if name == 'origin_alt' and not math.isfinite(value):
        return 'origin_alt must be finite'
    if name == 'fence_inclusion' and value not in INCLUSIONS:
        return f'fence_inclusion must be one of {", ".join(INCLUSIONS)}'
    if name == 'origin_source' and value not in ORIGIN_SOURCES:
        return f'origin_source must be one of {", ".join(ORIGIN_SOURCES)}'
    if name in ('connection', 'map_frame', 'vehicle_frame') and not value:
        return f'{name} must not be empty'
    return ''


def refusal(current: Mapping[str, Any], changes: Mapping[str, Any]) -> str:
    """
    Return why setting `changes` on top of the `current` values is refused, or ''.

    The planner's signature (:func:`igwo_planner.ros.parameters.refusal`): at start-up no
    current values and all values as changes. Each value is checked on its own (the
    origin may stay unset: uploads are refused until it is set, see :func:`configs`), and
    the reason names the parameter.
    """
    for name, value in changes.items():
        problem = _problem(name, value) if name in PARAMETERS else ''
        if problem:
            return f'parameter {name}: {problem}'
    return ''


def parameter_origin(values: Mapping[str, Any]) -> GeoOrigin:
    """Return the origin of origin_lat/lon/alt; MissionConfigError while it is not set."""
    lat, lon = values['origin_lat'], values['origin_lon']
    if math.isnan(lat) or math.isnan(lon):
        raise MissionConfigError('origin_lat and origin_lon are not set: the geodetic '
                                 'origin of the map frame is required')
    return GeoOrigin(lat, lon, values['origin_alt'])


def configs(values: Mapping[str, Any], origin: GeoOrigin | None = None
            ) -> tuple[MissionConfig, LinkConfig]:
    """
    Map one snapshot of the parameter `values` to the library's configs.

    ``origin`` (asked of the vehicle) replaces origin_lat/lon/alt. Raises
    MissionConfigError (a ValueError) while the geodetic origin is not set, and ValueError
    for a combination the library refuses.
    """
    takeoff_alt = values['takeoff_altitude']
    mission = MissionConfig(
        origin=parameter_origin(values) if origin is None else origin,
        altitude=values['altitude'], acceptance_radius=values['acceptance_radius'],
        hold_time=values['hold_time'], takeoff=values['takeoff'],
        takeoff_altitude=takeoff_alt if takeoff_alt > 0 else None,
        end=values['end_action'], autopilot=values['autopilot'],
        simplify=values['simplify'],
        simplify_tolerance=values['simplify_tolerance'])
    return mission, link_config(values)


def link_config(values: Mapping[str, Any]) -> LinkConfig:
    """Map the link parameters of one snapshot of `values` to a LinkConfig."""
    return LinkConfig(
        connection=values['connection'], baud=values['baud'],
        source_system=values['source_system'],
        source_component=values['source_component'],
        target_system=values['target_system'],
        target_component=values['target_component'],
        signing_key=values['signing_key'] or None,
        accept_unsigned=values['accept_unsigned'],
        heartbeat_timeout=values['heartbeat_timeout'],
        timeout=values['timeout'], item_timeout=values['item_timeout'],
        retries=values['retries'], attempts=values['attempts'],
        adaptive_timeouts=values['adaptive_timeouts'])
