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
The flying test vehicle: it flies what is uploaded, streams, reports and obeys.

Both flying vehicles: the pymavlink FlyingVehicle (in a thread, and as its own process)
and the MAVSDK autopilot with ``flight`` (its own process). The ground side is the
project's MissionClient for uploads and set-current, and a bare pymavlink connection for
commands and for reading the streams, over real sockets and pseudo-terminals. The flight
is checked on the vehicle's own events, by their order and by the vehicle's own clock (its
track's speed), never by the test's wall clock.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
import contextlib
import math
import subprocess
import sys
import time
from typing import Any

from igwo_planner.mission.items import (
    geodetic_to_map, MissionConfig, MissionItem, path_to_items)
from igwo_planner.mission.protocol import LinkConfig, mavutil, MissionClient
from igwo_planner.testing.autopilot import AutopilotProcess
from igwo_planner.testing.flight import FlightOptions, Track
from igwo_planner.testing.flying_vehicle import FlyingVehicle, FlyingVehicleProcess
from igwo_planner.testing.missions import ORIGIN
from igwo_planner.testing.pty_cable import PtyCable
from igwo_planner.testing.vehicle import GCS
import numpy as np
import pytest

MAV = mavutil.mavlink
WAIT = 20.0  # generous: the machine is shared


def mission(points: list[tuple[float, float]], altitude: float = 0.0) -> list[MissionItem]:
    """Return waypoints at ``points`` (map metres), reached exactly (acceptance radius 0)."""
    config = MissionConfig(ORIGIN, altitude=altitude, acceptance_radius=0.0, simplify=False)
    return path_to_items(np.array(points, dtype=float), config)


def upload(connection: str, items: list[MissionItem], **link: Any) -> None:
    with MissionClient(LinkConfig(connection, heartbeat_timeout=5.0, **link)) as client:
        client.wait_heartbeat()
        assert client.upload(items).verified


class Ground:
    """A bare ground station: sends commands, reads what the vehicle sends."""

    def __init__(self, connection: str, **options: Any) -> None:
        self.conn = mavutil.mavlink_connection(connection, source_system=GCS[0],
                                               source_component=GCS[1], **options)
        self.conn.mav.heartbeat_send(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        self.receive('HEARTBEAT')

    def receive(self, kind: str | list[str], predicate: Callable[[Any], bool] | None = None,
                timeout: float = WAIT) -> Any:
        """Return the next message of ``kind`` that passes ``predicate``."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self.conn.recv_match(type=kind, blocking=True, timeout=0.2)
            if msg is not None and (predicate is None or predicate(msg)):
                return msg
        raise AssertionError(f'no {kind} in {timeout} s')

    def until(self, kind: str, count: int) -> list[str]:
        """Return the types of every message up to the ``count``-th ``kind`` after now."""
        seen: list[str] = []
        while seen.count(kind) < count:
            msg = self.conn.recv_match(blocking=True, timeout=WAIT)
            assert msg is not None, f'the vehicle went silent ({seen[-5:]})'
            seen.append(msg.get_type())
        return seen

    def command(self, command: int, *params: float) -> int:
        """Send a COMMAND_LONG; return the result of its COMMAND_ACK."""
        values = [*params, *[0.0] * (7 - len(params))]
        self.conn.mav.command_long_send(1, 1, command, 0, *values)
        return self.receive('COMMAND_ACK', lambda m: m.command == command).result

    def close(self) -> None:
        self.conn.close()


@contextlib.contextmanager
def ground(connection: str, **options: Any) -> Iterator[Ground]:
    station = Ground(connection, **options)
    try:
        yield station
    finally:
        station.close()


def segment_speeds(track: Track) -> np.ndarray:
    """Return the speed between consecutive samples that are apart in time."""
    dt = np.diff(track.t)
    steps = np.linalg.norm(np.diff(track.xy, axis=0), axis=1)
    return steps[dt > 1e-6] / dt[dt > 1e-6]


def reached(vehicle: Any) -> list[int]:
    return [e['seq'] for e in vehicle.log.of('reached')]


def test_flies_a_straight_mission_at_its_speed_and_reports_each_item() -> None:
    items = mission([(15.0, 0.0), (40.0, 0.0)])
    options = FlightOptions(speed=20.0, position_rate=20.0)
    with FlyingVehicle(options) as vehicle:
        with ground(vehicle.connection) as station:
            upload(vehicle.connection, items)
            station.conn.mav.heartbeat_send(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            kinds = ['GLOBAL_POSITION_INT', 'MISSION_ITEM_REACHED', 'MISSION_CURRENT']
            received = [station.receive(kinds)]
            while received[-1].get_type() != 'MISSION_CURRENT' or (
                    received[-1].mission_state != MAV.MISSION_STATE_COMPLETE):
                received.append(station.receive(kinds))
            holding = station.receive('GLOBAL_POSITION_INT')
        done = vehicle.log.wait('done', WAIT)
        track = vehicle.track()
    assert [m.seq for m in received if m.get_type() == 'MISSION_ITEM_REACHED'] == [0, 1]
    samples = [m for m in received if m.get_type() == 'GLOBAL_POSITION_INT']
    assert done['seq'] == 1
    assert reached(vehicle) == [0, 1]
    flown = track.xy[track.t >= vehicle.log.of('started')[0]['t']]
    assert np.all(np.diff(flown[:, 0]) >= -1e-9) and np.allclose(flown[:, 1], 0.0, atol=0.01)
    assert np.allclose(flown[-1], [40.0, 0.0], atol=0.01)
    assert np.allclose(geodetic_to_map(*track.latlon.T, ORIGIN), track.xy, atol=1e-6)
    speeds = segment_speeds(Track(track.t[-len(flown):], flown, track.alt[-len(flown):]))
    moving = speeds[speeds > 0]
    assert len(moving) >= 5 and np.allclose(moving, 20.0, rtol=1e-6)
    # The stream, converted back with the bridge's geodesy, is where the vehicle went.
    streamed = geodetic_to_map(np.array([m.lat for m in [*samples, holding]]) / 1e7,
                               np.array([m.lon for m in [*samples, holding]]) / 1e7, ORIGIN)
    assert np.all(np.diff(streamed[:, 0]) >= -0.02) and np.allclose(streamed[:, 1], 0, atol=0.02)
    assert np.allclose(streamed[-1], [40.0, 0.0], atol=0.02)
    assert holding.relative_alt == 0 and holding.alt == round(ORIGIN.alt * 1000)
    assert (holding.vx, holding.vy) == (0, 0)
    assert any(abs(s.vy - 2000) <= 1 and abs(s.vx) <= 1 and s.hdg == 9000 for s in samples)


def test_pause_holds_the_position_and_continue_resumes() -> None:
    items = mission([(200.0, 0.0)])
    with FlyingVehicle(FlightOptions(speed=10.0)) as vehicle:
        upload(vehicle.connection, items)
        vehicle.log.wait('position', WAIT, lambda e: e['x'] > 2.0)
        with ground(vehicle.connection) as station:
            assert station.command(MAV.MAV_CMD_DO_PAUSE_CONTINUE, 0) == MAV.MAV_RESULT_ACCEPTED
            paused = vehicle.log.wait('paused', WAIT)
            held = [vehicle.log.wait('position', WAIT) for _ in range(10)]
            assert (vehicle.state, vehicle.current) == ('paused', 0)
            assert (vehicle.x, vehicle.y) == (paused['x'], paused['y'])
            current = station.receive('MISSION_CURRENT')
            assert current.mission_state == MAV.MISSION_STATE_PAUSED
            assert station.command(MAV.MAV_CMD_DO_PAUSE_CONTINUE, 1) == MAV.MAV_RESULT_ACCEPTED
            resumed = vehicle.log.wait('resumed', WAIT)
            moved = vehicle.log.wait('position', WAIT, lambda e: e['x'] > paused['x'] + 1.0)
            heartbeat = station.receive('HEARTBEAT')
    assert 2.0 < paused['x'] < 200.0
    assert all((e['x'], e['y']) == (paused['x'], paused['y']) for e in held)
    assert held[-1]['t'] > held[0]['t']  # time went on, the vehicle did not move
    assert (resumed['x'], resumed['y']) == (paused['x'], paused['y'])
    assert moved['t'] > resumed['t'] and heartbeat.base_mode & MAV.MAV_MODE_FLAG_AUTO_ENABLED
    assert heartbeat.custom_mode == (4 << 16 | 4 << 24)  # PX4 auto mission


def test_set_current_skips_to_the_item() -> None:
    items = mission([(60.0, 0.0), (60.0, 60.0), (0.0, 60.0)])
    with FlyingVehicle(FlightOptions(speed=15.0)) as vehicle:
        upload(vehicle.connection, items)
        vehicle.log.wait('started', WAIT)
        with MissionClient(LinkConfig(vehicle.connection)) as client:
            client.wait_heartbeat()
            client.set_current(2)
        vehicle.log.wait('done', WAIT)
        track = vehicle.track()
    assert reached(vehicle)[-1] == 2 and 1 not in reached(vehicle)
    # Straight for the third item: the second one's corner was never flown.
    assert np.min(np.linalg.norm(track.xy - [60.0, 60.0], axis=1)) > 20.0
    assert np.allclose(track.xy[-1], [0.0, 60.0], atol=0.01)


@pytest.mark.parametrize('rule', ['keep', 'reset'])
def test_a_mission_uploaded_in_flight_is_flown_from_where_the_vehicle_is(rule: str) -> None:
    # Item 1 is 3 s away when the new mission is sent: it arrives before the vehicle is there.
    first = mission([(20.0, 0.0), (80.0, 0.0), (140.0, 0.0)])
    second = [(20.0, 20.0), (80.0, 20.0), (140.0, 20.0)]
    speed = 20.0
    with FlyingVehicle(FlightOptions(speed=speed, current_on_upload=rule)) as vehicle:
        upload(vehicle.connection, first)
        vehicle.log.wait('reached', WAIT, lambda e: e['seq'] == 0)
        upload(vehicle.connection, mission(second))
        arrived = vehicle.log.wait('mission', WAIT)
        vehicle.log.wait('done', WAIT)
        track = vehicle.track()
    after = [e for e in vehicle.log.of('reached') if e['t'] > arrived['t']]
    expected = [1, 2] if rule == 'keep' else [0, 1, 2]
    assert arrived['current'] == expected[0]
    assert [e['seq'] for e in after] == expected
    assert np.allclose([(e['x'], e['y']) for e in after],
                       [second[seq] for seq in expected], atol=0.01)
    # No jump anywhere: every step is at most the speed (on the vehicle's clock).
    assert np.all(segment_speeds(track) <= speed * (1 + 1e-6))
    near_b0 = np.min(np.linalg.norm(track.xy - second[0], axis=1))
    assert (near_b0 < 0.01) == (rule == 'reset')


def test_set_message_interval_starts_and_stops_the_position_stream() -> None:
    position = MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    with FlyingVehicle(FlightOptions(position_rate=0.0)) as vehicle, ground(
            vehicle.connection) as station:
        assert 'GLOBAL_POSITION_INT' not in station.until('HEARTBEAT', 4)
        assert station.command(MAV.MAV_CMD_SET_MESSAGE_INTERVAL, position,
                               50_000) == MAV.MAV_RESULT_ACCEPTED
        assert station.until('HEARTBEAT', 2).count('GLOBAL_POSITION_INT') >= 4
        assert station.command(MAV.MAV_CMD_SET_MESSAGE_INTERVAL, position,
                               -1) == MAV.MAV_RESULT_ACCEPTED
        assert 'GLOBAL_POSITION_INT' not in station.until('HEARTBEAT', 4)
        assert station.command(MAV.MAV_CMD_SET_MESSAGE_INTERVAL, position,
                               0) == MAV.MAV_RESULT_ACCEPTED
        assert 'GLOBAL_POSITION_INT' in station.until('HEARTBEAT', 3)
        assert station.command(MAV.MAV_CMD_SET_MESSAGE_INTERVAL, 30,
                               0) == MAV.MAV_RESULT_UNSUPPORTED
    assert [e['rate'] for e in vehicle.log.of('interval')] == [20.0, 0.0, 5.0]


def test_a_test_acts_on_the_vehicle_through_its_serving_thread() -> None:
    position = MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    with FlyingVehicle(FlightOptions(position_rate=20.0)) as vehicle, ground(
            vehicle.connection) as station:
        station.receive('GLOBAL_POSITION_INT', lambda m: m.get_srcSystem() == 1)
        vehicle.call_soon(lambda v: v.send_as(7, v.send_position))
        vehicle.call_soon(lambda v: v.streams[position].set_rate(0.0))
        rogue = station.receive('GLOBAL_POSITION_INT', lambda m: m.get_srcSystem() == 7)
        assert 'GLOBAL_POSITION_INT' not in station.until('HEARTBEAT', 4)
        station.conn.mav.heartbeat_send(MAV.MAV_TYPE_GCS, MAV.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        heartbeat = station.receive('HEARTBEAT')
    assert rogue.lat == round(ORIGIN.lat * 1e7) and heartbeat.get_srcSystem() == 1
    assert heartbeat.custom_mode == (4 << 16 | 1 << 24)  # PX4 auto ready: no mission yet


def test_it_waits_for_mission_start_without_autostart_and_refuses_what_it_cannot_do() -> None:
    with FlyingVehicle(FlightOptions(speed=20.0, autostart=False)) as vehicle, ground(
            vehicle.connection) as station:
        assert station.command(MAV.MAV_CMD_MISSION_START) == MAV.MAV_RESULT_DENIED  # empty
        assert station.command(MAV.MAV_CMD_DO_PAUSE_CONTINUE, 1) == MAV.MAV_RESULT_DENIED
        upload(vehicle.connection, mission([(10.0, 0.0), (20.0, 0.0)]))
        station.command(MAV.MAV_CMD_REQUEST_MESSAGE, MAV.MAVLINK_MSG_ID_MISSION_CURRENT)
        idle = station.receive('MISSION_CURRENT')
        assert (idle.total, idle.mission_state) == (2, MAV.MISSION_STATE_NOT_STARTED)
        assert station.command(MAV.MAV_CMD_DO_REPOSITION) == MAV.MAV_RESULT_UNSUPPORTED
        assert vehicle.log.of('started') == []
        assert station.command(MAV.MAV_CMD_MISSION_START, 1) == MAV.MAV_RESULT_ACCEPTED
        vehicle.log.wait('done', WAIT)
    assert reached(vehicle) == [1]


def test_the_pty_cable_carries_the_upload_the_stream_and_the_progress() -> None:
    options = FlightOptions(speed=20.0, position_rate=10.0)
    with PtyCable() as cable, FlyingVehicle(options, device=cable.vehicle_path) as vehicle:
        upload(cable.ground_path, mission([(10.0, 5.0)]), baud=57600)
        with ground(cable.ground_path, baud=57600) as station:
            assert station.receive('MISSION_ITEM_REACHED').seq == 0
            msg = station.receive('GLOBAL_POSITION_INT')
        vehicle.log.wait('done', WAIT)
    assert np.allclose(geodetic_to_map(msg.lat / 1e7, msg.lon / 1e7, ORIGIN)[0], [10.0, 5.0],
                       atol=0.02)
    assert cable.bytes_up > 0 and cable.bytes_down > 0
    with pytest.raises(RuntimeError, match='serial device'):
        _ = vehicle.connection


def test_the_vehicle_process_flies_over_its_own_pty_and_reports_its_track() -> None:
    options = FlightOptions(speed=25.0, current_on_upload='reset', start=(5.0, 5.0))
    with FlyingVehicleProcess(options, pty=True) as vehicle:
        assert vehicle.connection.startswith('/dev/')
        upload(vehicle.connection, mission([(30.0, 5.0), (30.0, 30.0)]))
        mission_event = vehicle.wait_event('mission', WAIT)
        vehicle.wait_event('done', WAIT)
        track = vehicle.track()
    assert mission_event['count'] == 2
    assert [e['seq'] for e in vehicle.log.of('reached')] == [0, 1]
    assert np.allclose(track.xy[0], [5.0, 5.0]) and np.allclose(track.xy[-1], [30.0, 30.0],
                                                                atol=0.01)
    assert not track.enters(10.0, 25.0, 10.0, 25.0)  # the inside of the corner
    assert track.enters(29.0, 31.0, 10.0, 12.0)


def test_the_program_explains_its_flags_and_refuses_bad_options() -> None:
    command = [sys.executable, '-m', 'igwo_planner.testing.flying_vehicle']
    shown = subprocess.run([*command, '--help'], capture_output=True, text=True, timeout=60)
    assert shown.returncode == 0
    for flag in ('--speed', '--position-rate', '--current-on-upload', '--pty', '--device',
                 '--no-autostart', '--acceptance-radius', '--origin'):
        assert flag in shown.stdout
    bad = subprocess.run([*command, '--speed', '0'], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'speed must be a positive number' in bad.stderr
    with pytest.raises(ValueError, match='current_on_upload'):
        FlyingVehicleProcess(FlightOptions(current_on_upload='px4'))
    autopilot = [sys.executable, '-m', 'igwo_planner.testing.autopilot']
    shown = subprocess.run([*autopilot, '--help'], capture_output=True, text=True, timeout=60)
    assert shown.returncode == 0 and '--fly' in shown.stdout and '--speed' in shown.stdout
    assert '--current-on-upload' not in shown.stdout  # MAVSDK resets: no choice to offer
    bad = subprocess.run([*autopilot, '--fly', '--climb-rate', '-1'], capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and 'climb_rate must be a positive number' in bad.stderr
    with pytest.raises(ValueError, match='track_rate'):
        FlyingVehicle(FlightOptions(track_rate=math.nan))


def test_track_enters_is_exact_on_the_segments_between_samples() -> None:
    track = Track(np.array([0.0, 1.0]), np.array([[0.0, 0.0], [10.0, 10.0]]), np.zeros(2))
    assert track.enters(4.0, 6.0, 4.0, 6.0)  # no sample inside, the segment crosses it
    assert not track.enters(6.0, 8.0, 0.0, 5.0)
    assert not Track(np.zeros(0), np.zeros((0, 2)), np.zeros(0)).enters(0, 1, 0, 1)


# --------------------------------------------------------------------------- MAVSDK

@pytest.fixture
def mavsdk_flying(tmp_path: Any) -> Iterator[AutopilotProcess]:
    options = FlightOptions(speed=15.0, position_rate=20.0)
    with AutopilotProcess(flight=options, log_path=tmp_path / 'autopilot.log') as autopilot:
        yield autopilot


def test_the_mavsdk_autopilot_flies_streams_and_reports_progress(
        mavsdk_flying: AutopilotProcess) -> None:
    items = mission([(30.0, 0.0), (30.0, 120.0), (0.0, 30.0)])  # item 1: 8 s after item 0
    with ground(mavsdk_flying.connection) as station:
        upload(mavsdk_flying.connection, items)
        assert station.receive('MISSION_ITEM_REACHED').seq == 0
        with MissionClient(LinkConfig(mavsdk_flying.connection)) as client:
            client.wait_heartbeat()
            client.set_current(2)  # MissionRawServer answers and reports it: skip item 1
        # SET_MESSAGE_INTERVAL (1 Hz) is acknowledged, but MAVSDK sends what is published
        # (20 Hz): several positions come between two of its 1 Hz heartbeats.
        assert station.command(MAV.MAV_CMD_SET_MESSAGE_INTERVAL,
                               MAV.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
                               1_000_000) == MAV.MAV_RESULT_ACCEPTED
        station.receive('HEARTBEAT')
        assert station.until('HEARTBEAT', 1).count('GLOBAL_POSITION_INT') >= 5
        streamed = [station.receive('GLOBAL_POSITION_INT') for _ in range(5)]
        assert station.receive('MISSION_ITEM_REACHED').seq == 2
        done = mavsdk_flying.wait_event('done', WAIT)
    track = mavsdk_flying.track()
    assert done['seq'] == 2 and [e['seq'] for e in mavsdk_flying.log.of('reached')] == [0, 2]
    assert np.allclose(track.xy[-1], [0.0, 30.0], atol=0.01)
    assert np.min(np.linalg.norm(track.xy - [30.0, 120.0], axis=1)) > 60.0  # item 1 skipped
    assert np.all(segment_speeds(track) <= 15.0 * (1 + 1e-6))
    # The streamed positions, back in the map frame, lie on one straight line to item 2.
    back = geodetic_to_map(np.array([m.lat for m in streamed]) / 1e7,
                           np.array([m.lon for m in streamed]) / 1e7, ORIGIN)
    away = back - [0.0, 30.0]
    line = away[0] / np.linalg.norm(away[0])
    assert np.all(np.abs(away[:, 0] * line[1] - away[:, 1] * line[0]) < 0.03)
    assert np.all(np.diff(np.linalg.norm(away, axis=1)) < 0) and line[0] > 0.5


def test_the_mavsdk_autopilot_pauses_and_flies_a_new_mission_from_item_0(
        mavsdk_flying: AutopilotProcess) -> None:
    upload(mavsdk_flying.connection, mission([(200.0, 0.0)]))
    mavsdk_flying.wait_event('position', WAIT, lambda e: e['x'] > 2.0)
    with ground(mavsdk_flying.connection) as station:
        assert station.command(MAV.MAV_CMD_DO_PAUSE_CONTINUE, 0) == MAV.MAV_RESULT_ACCEPTED
        paused = mavsdk_flying.wait_event('paused', WAIT)
        held = [mavsdk_flying.wait_event('position', WAIT) for _ in range(5)]
        upload(mavsdk_flying.connection, mission([(paused['x'], 20.0), (0.0, 20.0)]))
        assert [e['state'] for e in held] == ['paused'] * 5
        assert station.command(MAV.MAV_CMD_DO_PAUSE_CONTINUE, 1) == MAV.MAV_RESULT_ACCEPTED
        mavsdk_flying.wait_event('done', WAIT)
    assert all((e['x'], e['y']) == (paused['x'], paused['y']) for e in held)
    assert [e['seq'] for e in mavsdk_flying.log.of('reached')] == [0, 1]
    assert np.allclose(mavsdk_flying.track().xy[-1], [0.0, 20.0], atol=0.01)
