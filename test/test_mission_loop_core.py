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
The closed loop's decisions without a vehicle or a ROS graph.

Which positions count, what is left of a mission, when to replan or pause, and which
paths may go up.
"""

import math

from igwo_planner.grid import Grid
from igwo_planner.mission import path_guard
from igwo_planner.mission.items import (
    map_to_geodetic, MissionConfig, path_to_items, to_deg_e7)
from igwo_planner.mission.progress import MissionProgress
from igwo_planner.mission.replan import NOTHING, PAUSE, PLAN, Replanner, UPLOAD
from igwo_planner.mission.telemetry import Fix, HEADING_UNKNOWN, PositionFilter
from igwo_planner.testing.missions import ORIGIN
import numpy as np
import pytest


def _e7(x: float, y: float) -> tuple[int, int]:
    lat, lon = map_to_geodetic(np.array([[x, y]]), ORIGIN)
    return int(to_deg_e7(lat)[0]), int(to_deg_e7(lon)[0])


# --------------------------------------------------------------------------- telemetry

def test_a_fix_lands_where_the_upload_put_the_waypoint() -> None:
    position_filter = PositionFilter(ORIGIN)
    fix = position_filter.take(*_e7(30.0, -12.0), 10500, 9000, now=1.0)
    assert isinstance(fix, Fix)
    assert fix.x == pytest.approx(30.0, abs=0.02) and fix.y == pytest.approx(-12.0, abs=0.02)
    assert fix.z == pytest.approx(10.5)
    assert fix.yaw == pytest.approx(0.0, abs=1e-9)  # heading 90 deg (east) is ENU yaw 0
    unknown = position_filter.take(*_e7(30.5, -12.0), 0, HEADING_UNKNOWN, now=1.1)
    assert math.isnan(unknown.yaw)


@pytest.mark.parametrize('lat, lon', [(0, 0), (91 * 10 ** 7, 0), (0, -181 * 10 ** 7),
                                      (float('nan'), 0)])
def test_positions_off_the_globe_or_far_away_are_refused_and_counted(
        lat: float, lon: float) -> None:
    position_filter = PositionFilter(ORIGIN)
    assert position_filter.take(lat, lon, 0, 0, now=1.0) == 'out_of_range'
    assert position_filter.counts['out_of_range'] == 1 and position_filter.last is None


def test_a_jump_no_vehicle_makes_is_refused_until_the_time_allows_it() -> None:
    position_filter = PositionFilter(ORIGIN, max_speed=10.0, jump_slack=5.0)
    assert isinstance(position_filter.take(*_e7(0.0, 0.0), 0, 0, now=0.0), Fix)
    assert position_filter.take(*_e7(100.0, 0.0), 0, 0, now=1.0) == 'jump'
    assert position_filter.counts['jump'] == 1
    assert isinstance(position_filter.take(*_e7(14.0, 0.0), 0, 0, now=1.0), Fix)
    # 86 m from the last good fix is possible 8.1 s later at 10 m/s (+5 m).
    assert isinstance(position_filter.take(*_e7(100.0, 0.0), 0, 0, now=9.2), Fix)


def test_a_fix_is_fresh_only_for_the_timeout() -> None:
    position_filter = PositionFilter(ORIGIN, timeout=1.0)
    position_filter.take(*_e7(1.0, 2.0), 0, 0, now=5.0)
    assert position_filter.fresh(5.9) is not None
    assert position_filter.fresh(6.0) is None and position_filter.last is not None


# --------------------------------------------------------------------------- progress

@pytest.mark.parametrize('autopilot', ['px4', 'ardupilot'])
def test_the_remaining_route_starts_at_the_vehicle_and_the_current_item(
        autopilot: str) -> None:
    path = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [20.0, 10.0]])
    items = path_to_items(path, MissionConfig(ORIGIN, autopilot=autopilot))
    progress = MissionProgress.of_items(items, ORIGIN, autopilot)
    first = 1 if autopilot == 'ardupilot' else 0
    assert progress.seqs.tolist() == [first, first + 1, first + 2, first + 3]
    assert np.allclose(progress.remaining_route([0.0, 0.0]), np.vstack([[0, 0], path]),
                       atol=0.02)
    progress.on_current(first + 2)
    route = progress.remaining_route([9.0, 4.0])
    assert np.allclose(route, [[9.0, 4.0], [10.0, 10.0], [20.0, 10.0]], atol=0.02)
    assert progress.distance_left([9.0, 4.0]) == pytest.approx(math.hypot(1, 6) + 10, abs=0.05)
    assert not progress.finished
    assert progress.on_complete() and progress.finished  # its last ITEM_REACHED was lost
    dense = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [10.0, 10.0], [20.0, 10.0]])
    exact = MissionProgress.of_items(items, ORIGIN, autopilot, path=dense)
    exact.live = True
    exact.on_current(first + 1)  # the waypoint (10, 0): the rest of the dense path from it
    assert np.array_equal(exact.remaining_route([6.0, 0.0])[1:], dense[2:])
    going_up = MissionProgress.of_items(items, ORIGIN, autopilot, live=False)
    assert not going_up.on_complete() and not going_up.on_current(first + 1)  # the old one's
    going_up.live = True
    assert going_up.on_current(first + 1) and going_up.current == first + 1
    assert not progress.on_reached(first + 3)


# --------------------------------------------------------------------------- replan

def test_a_valid_route_changes_nothing_and_idle_ignores_maps() -> None:
    replanner = Replanner()
    assert replanner.map_changed(1, blocked=True) == NOTHING
    replanner.mission_started()
    assert replanner.map_changed(2, blocked=False) == NOTHING
    assert replanner.state == 'flying' and replanner.replans == 0


def test_a_blocked_route_is_replanned_and_a_map_during_the_plan_restarts_it() -> None:
    replanner = Replanner()
    replanner.mission_started()
    assert replanner.map_changed(2, blocked=True) == PLAN
    assert replanner.map_changed(3, blocked=False) == PLAN  # restarts on the newest map
    assert replanner.plan_result(2, found=True, valid=True, newest=3) == NOTHING  # stale
    assert replanner.plan_result(3, found=True, valid=True, newest=3) == UPLOAD
    assert replanner.map_changed(4, blocked=False) == NOTHING  # the upload stays valid
    assert replanner.upload_result(True) == NOTHING
    assert replanner.state == 'flying' and replanner.replans == 1


def test_a_path_invalid_on_the_newest_map_is_planned_again_then_given_up() -> None:
    replanner = Replanner(stale_retries=2)
    replanner.mission_started()
    replanner.map_changed(5, blocked=True)
    assert replanner.plan_result(5, found=True, valid=False, newest=5) == PLAN
    assert replanner.plan_result(5, found=True, valid=False, newest=5) == PLAN
    assert replanner.plan_result(5, found=True, valid=False, newest=5) == PAUSE


def test_no_path_pauses_once_and_a_later_path_goes_up_and_continues() -> None:
    replanner = Replanner()
    replanner.mission_started()
    replanner.map_changed(2, blocked=True)
    assert replanner.plan_result(2, found=False, valid=False, newest=2) == PAUSE
    assert replanner.paused and replanner.state == 'no_path'
    assert replanner.map_changed(3, blocked=True) == PLAN
    assert replanner.plan_result(3, found=False, valid=False, newest=3) == NOTHING  # still
    assert replanner.map_changed(4, blocked=False) == PLAN
    assert replanner.plan_result(4, found=True, valid=True, newest=4) == UPLOAD
    assert replanner.paused  # until the upload that continues the mission is through
    replanner.upload_result(True)
    assert not replanner.paused and replanner.pauses == 1


def test_while_no_path_is_left_a_retry_asks_again_and_only_then() -> None:
    replanner = Replanner()
    assert replanner.retry(1) == NOTHING
    replanner.mission_started()
    replanner.map_changed(2, blocked=True)
    assert replanner.retry(2) == NOTHING  # planning: the answer is awaited
    replanner.plan_result(2, found=False, valid=False, newest=2)
    assert replanner.retry(2) == PLAN
    assert replanner.plan_result(2, found=True, valid=True, newest=2) == UPLOAD


def test_without_pause_on_no_path_the_vehicle_is_never_paused() -> None:
    replanner = Replanner(pause_on_no_path=False)
    replanner.mission_started()
    replanner.map_changed(2, blocked=True)
    assert replanner.plan_result(2, found=False, valid=False, newest=2) == NOTHING
    assert not replanner.paused


def test_a_failed_replacement_upload_pauses_the_vehicle() -> None:
    replanner = Replanner()
    replanner.mission_started()
    replanner.map_changed(2, blocked=True)
    replanner.plan_result(2, found=True, valid=True, newest=2)
    assert replanner.upload_result(False) == PAUSE


# --------------------------------------------------------------------------- path guard

def _grid() -> Grid:
    occupied = np.zeros((20, 20), dtype=bool)
    occupied[5:15, 10] = True  # a wall at x = 10..11, y = 5..15
    return Grid.from_mask(occupied, resolution=1.0)


def test_the_guard_refuses_blocked_off_map_and_far_away_paths() -> None:
    grid = _grid()
    assert path_guard.refusal(grid, np.array([[2.0, 2.0], [18.0, 2.0]]), [2.0, 2.5], 5.0) == ''
    assert 'crosses a blocked cell' in path_guard.refusal(
        grid, np.array([[2.0, 10.0], [18.0, 10.0]]), None, 5.0)
    assert 'off the map' in path_guard.refusal(
        grid, np.array([[2.0, 2.0], [25.0, 2.0]]), None, 5.0)
    assert 'starts 10.0 m from the vehicle' in path_guard.refusal(
        grid, np.array([[2.0, 2.0], [18.0, 2.0]]), [2.0, 12.0], 5.0)
    assert path_guard.refusal(None, np.array([[2.0, 2.0]]), None, 5.0) == ''
