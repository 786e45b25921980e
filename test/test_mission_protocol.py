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
The mission protocol against real vehicle-side implementations.

A MAVSDK 4.x autopilot (igwo_planner.testing.autopilot, its own process) for the normal
protocol, download, clear, set current and a lossy link (igwo_planner.testing.lossy_relay).
MAVSDK checks neither target_component nor signatures and does not treat seq 0 as home, so
pymavlink vehicles in a thread of this process (:class:`FakeVehicle` and subclasses here,
each changing one behaviour) cover NACKs, silence, out-of-range requests, addressing,
signing, ArduPilot's seq 0 and faults.
"""

from collections.abc import Iterator
from dataclasses import replace
import json
from pathlib import Path
import socket
import subprocess
import time
from typing import Any

from conftest import executable
from igwo_planner import mapfile
from igwo_planner.fence import build_fence
from igwo_planner.mission import files, items as mission_items
from igwo_planner.mission.fence_items import (
    fence_to_polygons, FencePolygon, polygon_items, polygons as fence_polygons)
from igwo_planner.mission.items import GeoOrigin, MissionItem
from igwo_planner.mission.origin import fetch_origin
from igwo_planner.mission.protocol import (
    LinkConfig, MissionCancelledError, MissionClient, MissionLinkLostError,
    MissionProtocolError, MissionRejectedError, MissionTimeoutError, MissionVerifyError)
from igwo_planner.mission.upload import upload, upload_fence
from igwo_planner.testing.autopilot import AutopilotProcess
from igwo_planner.testing.lossy_relay import LossyRelay
from igwo_planner.testing.missions import ORIGIN, random_mission
from igwo_planner.testing.vehicle import (
    EKF, FakeVehicle, FenceVehicle, GCS, HOME, MAV, TypedVehicle)
import numpy as np
import pytest

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))


def _items(n: int = 20, autopilot: str = 'px4', **options: Any) -> list[MissionItem]:
    """Return an n-waypoint mission seeded by n: the missions these tests were written with."""
    return random_mission(n, seed=n, step=15.0, autopilot=autopilot, **options)


def _link(connection: str, **options: Any) -> LinkConfig:
    settings = {'heartbeat_timeout': 2.0, 'timeout': 0.3, 'item_timeout': 0.1, 'retries': 3,
                'attempts': 1}
    settings.update(options)
    return LinkConfig(connection, **settings)


# --------------------------------------------------------------------------- MAVSDK

@pytest.fixture
def autopilot() -> Iterator[AutopilotProcess]:
    process = AutopilotProcess()
    try:
        process.start()
        yield process
    finally:
        process.stop()


def _received(record_items: list[dict]) -> list[MissionItem]:
    return [MissionItem.from_dict(item) for item in record_items]


def test_upload_is_received_verified_downloaded_and_cleared(
        autopilot: AutopilotProcess) -> None:
    items = _items(100, takeoff=True, end='rtl')
    stages: list[tuple[str, int, int]] = []
    with MissionClient(LinkConfig(autopilot.connection)) as client:
        client.wait_heartbeat()
        result = client.upload(items, progress=lambda *a: stages.append(a))
        assert result.verified and result.attempts == 1 and not result.ack_lost
        received = _received(autopilot.wait_for_mission(5.0))
        assert mission_items.compare_missions(items, received) == []
        assert [item.current for item in received] == [item.current for item in items]
        assert stages[0] == ('upload', 0, len(items)) and stages[-1][0] == 'verify'
        assert ('upload', len(items), len(items)) in stages
        assert mission_items.compare_missions(items, client.download()) == []
        client.set_current(3)
        assert autopilot.wait_event('current', 5.0, lambda e: e['seq'] == 3)
        client.clear()
        autopilot.wait_event('clear', 5.0)
        assert client.download() == []
    back = mission_items.items_to_path(received, ORIGIN)
    assert len(back) == 100


def test_upload_completes_and_verifies_over_a_lossy_link(autopilot: AutopilotProcess) -> None:
    items = _items(15)
    with LossyRelay(('127.0.0.1', autopilot.port), 0.2, reorder=0.05, seed=11) as relay:
        with MissionClient(LinkConfig(f'udpout:127.0.0.1:{relay.port}')) as client:
            client.wait_heartbeat()
            result = client.upload(items)
        stats = relay.stats()
    assert result.verified and result.resends > 0
    assert stats['up']['dropped'] > 0 and stats['down']['dropped'] > 0
    missions = [m for m in autopilot.missions() if m['result'] == 'SUCCESS']
    assert mission_items.compare_missions(items, _received(missions[-1]['items'])) == []


def test_empty_mission_upload_clears(autopilot: AutopilotProcess) -> None:
    with MissionClient(LinkConfig(autopilot.connection)) as client:
        client.wait_heartbeat()
        client.upload(_items(5))
        result = client.upload([])
        assert result.verified and client.download() == []


# --------------------------------------------------------------------------- fake vehicles

def _upload(vehicle: FakeVehicle, items: list[MissionItem], **options: Any) -> Any:
    verify = options.pop('verify', True)
    autopilot = options.pop('autopilot', 'px4')
    with MissionClient(_link(vehicle.connection, **options)) as client:
        client.wait_heartbeat()
        return client.upload(items, verify=verify, autopilot=autopilot)


def test_fake_vehicle_baseline() -> None:
    items = _items(10)
    with FakeVehicle() as vehicle:
        result = _upload(vehicle, items)
        assert result.verified and mission_items.compare_missions(items, vehicle.mission) == []
        assert result.notes == []
        generic = _upload(vehicle, items, autopilot='generic')
    assert generic.verified and 'vehicle reports a px4 autopilot' in generic.notes[0]


class NackVehicle(FakeVehicle):
    def __init__(self, result: int, at_seq: int | None) -> None:
        super().__init__()
        self.result, self.at_seq = result, at_seq

    def on_count(self, msg: Any) -> None:
        if self.at_seq is None:
            self.ack(self.result)
        else:
            super().on_count(msg)

    def on_item(self, msg: Any) -> None:
        if msg.seq == self.at_seq:
            self._rx = None
            self.ack(self.result)
        else:
            super().on_item(msg)


@pytest.mark.parametrize('result, at_seq, name', [
    (MAV.MAV_MISSION_NO_SPACE, None, 'MAV_MISSION_NO_SPACE'),
    (MAV.MAV_MISSION_DENIED, 3, 'MAV_MISSION_DENIED'),
    (MAV.MAV_MISSION_INVALID_PARAM5_X, 0, 'MAV_MISSION_INVALID_PARAM5_X'),
])
def test_nack_ends_the_upload_with_its_name(result: int, at_seq: int | None, name: str) -> None:
    with NackVehicle(result, at_seq) as vehicle, pytest.raises(
            MissionRejectedError, match=name) as info:
        _upload(vehicle, _items(10), attempts=3)
    assert info.value.result == result and info.value.result_name == name
    assert vehicle.counts == 1  # no retry after a NACK


class SilentVehicle(FakeVehicle):
    def handle(self, msg: Any) -> None:
        pass


def test_vehicle_that_never_answers_times_out_clearly() -> None:
    with SilentVehicle() as vehicle:
        started = time.monotonic()
        with pytest.raises(MissionTimeoutError, match='no MISSION_REQUEST for MISSION_COUNT'):
            _upload(vehicle, _items(5), attempts=3)
        elapsed = time.monotonic() - started
    # (retries + 1) x timeout = 1.2 s, once: no restart when nothing ever came back. Only
    # the lower bound is real time (a loaded machine makes waits longer, never shorter);
    # the schedule itself is tested on a fake clock in test_resend_timer.py.
    assert elapsed >= 1.2 - 0.05
    assert vehicle.types().count('MISSION_COUNT') == 4  # first + 3 retries


def test_no_heartbeat_is_a_clear_timeout() -> None:
    with FakeVehicle(heartbeat=False) as vehicle, MissionClient(
            _link(vehicle.connection, heartbeat_timeout=0.5)) as client:
        started = time.monotonic()
        with pytest.raises(MissionTimeoutError, match='no HEARTBEAT from system 1'):
            client.wait_heartbeat()
        assert time.monotonic() - started >= 0.5 - 0.05  # it waited the heartbeat timeout


class OutOfRangeVehicle(FakeVehicle):
    def on_count(self, msg: Any) -> None:
        self.conn.mav.mission_request_int_send(*GCS, msg.count + 5, 0)


def test_out_of_range_request_cancels_with_a_clear_error() -> None:
    with OutOfRangeVehicle() as vehicle:
        with pytest.raises(MissionProtocolError, match='seq 15 of a 10-item mission'):
            _upload(vehicle, _items(10))
        time.sleep(0.1)
        acks = [m for m in vehicle.received if m.get_type() == 'MISSION_ACK']
    assert acks and acks[-1].type == MAV.MAV_MISSION_OPERATION_CANCELLED


class CrowdedVehicle(FakeVehicle):
    """Another component of the same system, and traffic for another GCS, on the link."""

    def __init__(self) -> None:
        super().__init__()
        self.camera = MAV.MAVLink(self.conn, srcSystem=1, srcComponent=100)

    def on_count(self, msg: Any) -> None:
        self.camera.mission_request_int_send(*GCS, msg.count + 3, 0)  # would be fatal
        self.camera.mission_ack_send(*GCS, MAV.MAV_MISSION_DENIED, 0)  # would be fatal
        self.conn.mav.mission_ack_send(254, 190, MAV.MAV_MISSION_NO_SPACE, 0)  # not for us
        self.conn.mav.mission_request_int_send(255, 191, msg.count + 1, 0)  # not for us
        super().on_count(msg)

    def finish(self) -> None:
        self.camera.mission_ack_send(*GCS, MAV.MAV_MISSION_ERROR, 0)
        super().finish()


def test_only_the_target_component_is_heard_and_addressed() -> None:
    items = _items(10)
    with CrowdedVehicle() as vehicle:
        result = _upload(vehicle, items)
        targets = {(m.target_system, m.target_component) for m in vehicle.received
                   if m.get_type().startswith('MISSION')}
    assert result.verified and mission_items.compare_missions(items, vehicle.mission) == []
    assert targets == {(1, 1)}


def test_target_component_is_configurable() -> None:
    with FakeVehicle() as vehicle, MissionClient(
            _link(vehicle.connection, target_component=2, heartbeat_timeout=0.5)) as client, \
            pytest.raises(MissionTimeoutError, match='component 2'):
        client.wait_heartbeat()


def test_signed_link_works_and_signs_everything() -> None:
    items = _items(10)
    with FakeVehicle(key=KEY) as vehicle:
        result = _upload(vehicle, items, signing_key=KEY.hex())
        signed = [m.get_signed() for m in vehicle.received]
    assert result.verified and signed and all(signed) and vehicle.rejected == 0


def test_unsigned_vehicle_is_rejected_unless_accept_unsigned() -> None:
    with FakeVehicle() as vehicle:
        with pytest.raises(MissionTimeoutError, match='missing or bad signatures'):
            _upload(vehicle, _items(5), signing_key=KEY.hex(), heartbeat_timeout=0.6)
        result = _upload(vehicle, _items(5), signing_key=KEY.hex(), accept_unsigned=True)
    assert result.verified


def test_wrong_key_is_rejected_both_ways() -> None:
    with FakeVehicle(key=OTHER_KEY) as vehicle, pytest.raises(
            MissionTimeoutError, match='missing or bad signatures'):
        _upload(vehicle, _items(5), signing_key=KEY.hex(), heartbeat_timeout=0.6)
    assert vehicle.rejected > 0  # our messages, signed with KEY, were dropped too


class RoguePeerVehicle(FakeVehicle):
    """
    A genuine signed vehicle, plus a peer on the link that forges its ids with another key.

    The forger uses the vehicle's own link id and a timestamp far in the future: with
    pymavlink's own check (timestamp stored before the signature is checked) the genuine
    stream would look like a replay from then on.
    """

    def __init__(self, signed_forgery: bool) -> None:
        super().__init__(key=KEY)
        self.forger = MAV.MAVLink(self.conn, srcSystem=1, srcComponent=1)
        if signed_forgery:
            self.forger.signing.secret_key = OTHER_KEY
            self.forger.signing.sign_outgoing = True
            self.forger.signing.link_id = 1
            self.forger.signing.timestamp = self.conn.mav.signing.timestamp + 10 ** 9

    def on_count(self, msg: Any) -> None:
        self.forger.mission_ack_send(*GCS, MAV.MAV_MISSION_NO_SPACE, 0)
        self.forger.mission_request_int_send(*GCS, msg.count + 9, 0)
        super().on_count(msg)

    def request(self, seq: int) -> None:
        self.forger.mission_ack_send(*GCS, MAV.MAV_MISSION_DENIED, 0)
        super().request(seq)


@pytest.mark.parametrize('signed_forgery', [True, False], ids=['other-key', 'unsigned'])
def test_rogue_peer_on_a_signed_link_is_ignored(signed_forgery: bool) -> None:
    items = _items(10)
    with RoguePeerVehicle(signed_forgery) as vehicle, MissionClient(
            _link(vehicle.connection, signing_key=KEY.hex())) as client:
        client.wait_heartbeat()
        result = client.upload(items)
        dropped = client.rejected
    assert result.verified and mission_items.compare_missions(items, vehicle.mission) == []
    assert dropped >= 12


class ArduPilotVehicle(FakeVehicle):
    """Stores missions as ArduPilot does: seq 0 becomes its home, z in cm, no yaw."""

    autopilot_type = MAV.MAV_AUTOPILOT_ARDUPILOTMEGA
    HOME = MissionItem(seq=0, command=16, frame=0, x=473970000, y=85450000, z=491.37)

    def store(self, items: list[MissionItem]) -> list[MissionItem]:
        stored = [self.HOME]
        for item in items[1:]:
            frame = mission_items.INT_TO_FLOAT_FRAME.get(item.frame, item.frame)
            stored.append(replace(item, frame=frame, param4=0.0, current=0,
                                  z=round(item.z * 100) / 100.0))
        return stored


def test_ardupilot_seq0_home_is_skipped_and_waypoints_start_at_seq1() -> None:
    items = _items(8, autopilot='ardupilot', altitude=12.345)
    assert items[0].frame == mission_items.MAV_FRAME_GLOBAL_INT
    with ArduPilotVehicle() as vehicle:
        result = _upload(vehicle, items, autopilot='ardupilot')
        assert result.verified
        back = mission_items.items_to_path(vehicle.mission, ORIGIN, 'ardupilot')
        assert np.abs(back - mission_items.items_to_path(items, ORIGIN, 'ardupilot')).max() < 1e-9
        # The same read-back is a mismatch for a PX4-style comparison.
        with pytest.raises(MissionVerifyError, match='seq 0'):
            _upload(vehicle, items, autopilot='px4')


class LegacyVehicle(FakeVehicle):
    def request(self, seq: int) -> None:
        self.conn.mav.mission_request_send(*GCS, seq, 0)
        if self._rx is not None:
            self._rx['t'] = time.monotonic()


def test_legacy_mission_request_is_answered_with_mission_item_int() -> None:
    items = _items(6)
    with LegacyVehicle() as vehicle:
        result = _upload(vehicle, items)
        kinds = vehicle.types()
    assert result.verified and 'MISSION_ITEM_INT' in kinds and 'MISSION_ITEM' not in kinds


class ShuffledVehicle(FakeVehicle):
    """Asks for earlier items again and twice for each new one."""

    def request(self, seq: int) -> None:
        if seq >= 2:
            super().request(seq - 2)
            super().request(seq - 1)
        super().request(seq)
        super().request(seq)


def test_duplicate_and_out_of_order_requests_are_answered() -> None:
    items = _items(12)
    with ShuffledVehicle() as vehicle:
        result = _upload(vehicle, items)
    assert result.verified and mission_items.compare_missions(items, vehicle.mission) == []


class NoAckVehicle(FakeVehicle):
    def finish(self) -> None:
        pass


def test_lost_final_ack_is_settled_by_the_read_back() -> None:
    items = _items(6)
    with NoAckVehicle() as vehicle:
        result = _upload(vehicle, items)
        assert result.verified and result.ack_lost and result.notes
        with pytest.raises(MissionTimeoutError, match='no MISSION_ACK'):
            _upload(vehicle, items, verify=False)


class CorruptingVehicle(FakeVehicle):
    def store(self, items: list[MissionItem]) -> list[MissionItem]:
        return [replace(item, x=item.x + 1) if item.seq == 4 else item for item in items]


def test_read_back_mismatch_is_an_error_after_the_attempts() -> None:
    with CorruptingVehicle() as vehicle, pytest.raises(
            MissionVerifyError, match='seq 4: x') as info:
        _upload(vehicle, _items(8), attempts=2)
    assert vehicle.counts == 2 and 'after 2 attempts' in str(info.value)
    assert info.value.differences


class AbandoningVehicle(FakeVehicle):
    """Gives up the first transfer after 3 items (as MAVSDK does after its retries)."""

    def on_item(self, msg: Any) -> None:
        if self.counts == 1 and msg.seq == 3:
            self._rx = None
            return
        super().on_item(msg)


def test_abandoned_transfer_is_restarted() -> None:
    items = _items(8)
    with AbandoningVehicle() as vehicle:
        result = _upload(vehicle, items, attempts=2)
    assert result.verified and result.attempts == 2 and vehicle.counts == 2
    assert 'stopped requesting items after seq 3' in result.notes[0]


class DyingVehicle(FakeVehicle):
    """Goes silent, heartbeat included, after 3 items (an autopilot killed mid-upload)."""

    def on_item(self, msg: Any) -> None:
        if msg.seq == 3:
            self.heartbeat = False
            self._rx = None
            self.handle = lambda msg: None
            return
        super().on_item(msg)


def test_vehicle_lost_mid_upload_fails_within_the_heartbeat_timeout() -> None:
    # Link lost, not a timeout: the silence ends it before the (retries + 1) x 1 s x 3
    # attempts of mission timeouts, which would end in MissionTimeoutError.
    with DyingVehicle() as vehicle, pytest.raises(MissionLinkLostError, match='no HEARTBEAT'):
        _upload(vehicle, _items(8), heartbeat_timeout=0.7, timeout=1.0, attempts=3)


def test_cancel_stops_the_upload_and_tells_the_vehicle() -> None:
    with SilentVehicle() as vehicle:
        def cancel() -> bool:  # cancel once the vehicle has the first MISSION_COUNT
            return 'MISSION_COUNT' in vehicle.types()

        with MissionClient(_link(vehicle.connection, timeout=5.0), cancel=cancel) as client:
            client.wait_heartbeat()
            with pytest.raises(MissionCancelledError):
                client.upload(_items(5))
        deadline = time.monotonic() + 10.0   # a wide margin: the ACK is on its way
        while 'MISSION_ACK' not in vehicle.types() and time.monotonic() < deadline:
            time.sleep(0.01)
        kinds = [t for t in vehicle.types() if t.startswith('MISSION')]
        acks = [m.type for m in vehicle.received if m.get_type() == 'MISSION_ACK']
    # Event order, no clock: one MISSION_COUNT (no resend after the cancel, though the
    # timeout is 5 s), then the cancellation.
    assert kinds == ['MISSION_COUNT', 'MISSION_ACK']
    assert acks == [MAV.MAV_MISSION_OPERATION_CANCELLED]


def test_fixed_timeouts_resend_exactly_at_the_timeout() -> None:
    with SilentVehicle() as vehicle:
        with MissionClient(_link(vehicle.connection, adaptive_timeouts=False, timeout=0.25,
                                 retries=2)) as client:
            client.wait_heartbeat()
            with pytest.raises(MissionTimeoutError):
                client.upload(_items(3))
        with vehicle.lock:
            times = [m._timestamp for m in vehicle.received if m.get_type() == 'MISSION_COUNT']
    gaps = np.diff(times)
    # Never sooner than the timeout (the exact schedule: test_resend_timer.py, fake clock).
    assert len(times) == 3 and np.all(gaps > 0.24)


@pytest.mark.parametrize('options, words', [
    ({'signing_key': 'abcd'}, '64 hex digits'),
    ({'signing_key': 'zz' * 32}, 'hexadecimal'),
    ({'timeout': 0.0}, 'timeout'),
    ({'target_system': 0}, 'target_system'),
    ({'attempts': 0}, 'attempts'),
])
def test_bad_link_options_are_refused(options: dict, words: str) -> None:
    with pytest.raises(ValueError, match=words):
        MissionClient(LinkConfig('udpout:127.0.0.1:9', **options))


# --------------------------------------------------------------------------- igwo-mission CLI

def _cli(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([executable('igwo-mission'), *args], capture_output=True, text=True,
                          timeout=timeout)


def test_cli_upload_download_clear(autopilot: AutopilotProcess, tmp_path: Path) -> None:
    plan = tmp_path / 'plan.json'
    path = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 12.5]]
    plan.write_text(json.dumps({'feasible': True, 'reason': 'NONE', 'path': path}))
    origin = [str(v) for v in (ORIGIN.lat, ORIGIN.lon, ORIGIN.alt)]
    done = _cli('upload', '--connection', autopilot.connection, '--path', str(plan),
                '--origin', *origin, '--altitude', '20', '--takeoff', '--rtl', '--json')
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report['success'] and report['verified'] and report['items'] == 6
    assert 'upload' in done.stderr and 'verify' in done.stderr  # the progress bars
    received = _received(autopilot.wait_for_mission(5.0))
    assert [item.command for item in received] == [22, 16, 16, 16, 16, 20]
    assert np.abs(mission_items.items_to_path(received, ORIGIN) - path).max() < 0.01
    saved = tmp_path / 'back.plan'
    done = _cli('download', '--connection', autopilot.connection, '--out', str(saved),
                '--quiet')
    assert done.returncode == 0 and done.stderr == '', done.stderr
    items, _ = files.read_plan(saved)
    assert mission_items.compare_missions(received, items) == []
    done = _cli('upload', '--connection', autopilot.connection, '--path', str(saved))
    assert done.returncode == 0 and 'read back identical' in done.stdout
    done = _cli('clear', '--connection', autopilot.connection)
    assert done.returncode == 0 and done.stdout.strip() == 'mission cleared'
    autopilot.wait_event('clear', 5.0)


@pytest.mark.parametrize('extra, code, words', [
    (['--origin', '1', '2', '3', '--heartbeat-timeout', '0.3'], 1,
     'igwo-mission: upload failed: no HEARTBEAT from system 1 component 1'),
    ([], 2, 'igwo-mission: error: --origin LAT LON ALT is required'),
    (['--origin', '1', '2', '3', '--signing-key', 'abc'], 2, 'signing key must be 64 hex'),
    (['--origin', '91', '2', '3'], 2, 'origin latitude 91.0 outside'),
    (['--origin', '1', '2', '3', '--rtl', '--land'], 2, 'not allowed with argument'),
])
def test_cli_errors_are_one_line_with_exit_codes(
        tmp_path: Path, extra: list[str], code: int, words: str) -> None:
    plan = tmp_path / 'plan.json'
    plan.write_text(json.dumps({'path': [[0.0, 0.0], [1.0, 1.0]]}))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        port = sock.getsockname()[1]
    done = _cli('upload', '--connection', f'udpout:127.0.0.1:{port}', '--path', str(plan),
                '--quiet', *extra)
    assert done.returncode == code
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and 'Traceback' not in done.stderr


def test_cli_refuses_an_infeasible_plan(tmp_path: Path) -> None:
    plan = tmp_path / 'plan.json'
    plan.write_text(json.dumps({'feasible': False, 'reason': 'GOAL_OCCUPIED', 'path': []}))
    done = _cli('upload', '--connection', 'udpout:127.0.0.1:9', '--path', str(plan),
                '--origin', '1', '2', '3')
    assert done.returncode == 2 and 'no feasible path (GOAL_OCCUPIED)' in done.stderr


# --------------------------------------------------------------------------- mission types

def _fence(vertices: int = 4, mission_type: int = MAV.MAV_MISSION_TYPE_FENCE
           ) -> list[MissionItem]:
    """Return one inclusion polygon of `vertices` corners around ORIGIN (a fence upload)."""
    angles = np.linspace(0.0, 2.0 * np.pi, vertices, endpoint=False)
    lat = ORIGIN.lat + 1e-3 * np.sin(angles)
    lon = ORIGIN.lon + 1e-3 * np.cos(angles)
    return [MissionItem(seq=i, command=MAV.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                        frame=mission_items.MAV_FRAME_GLOBAL_INT, param1=vertices,
                        x=round(lat[i] * 1e7), y=round(lon[i] * 1e7), mission_type=mission_type)
            for i in range(vertices)]


@pytest.mark.parametrize('decoy', [False, True])
def test_mission_and_fence_are_separate_transfers(decoy: bool) -> None:
    mission, fence = _items(8), _fence(5)
    with TypedVehicle(decoy) as vehicle, MissionClient(_link(vehicle.connection)) as client:
        client.wait_heartbeat()
        assert client.upload(mission).verified
        result = client.upload(fence, mission_type=MAV.MAV_MISSION_TYPE_FENCE)
        assert result.verified and result.message.startswith('fence of 5 items')
        same = mission_items.compare_missions
        assert same(mission, vehicle.stored[MAV.MAV_MISSION_TYPE_MISSION]) == []
        assert same(fence, vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE]) == []
        assert same(mission, client.download()) == []
        assert same(fence, client.download(mission_type=MAV.MAV_MISSION_TYPE_FENCE)) == []
        client.clear(mission_type=MAV.MAV_MISSION_TYPE_FENCE)
        assert vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE] == []
        assert same(mission, client.download()) == []  # clearing the fence left the mission
        sent = [m for m in vehicle.received if hasattr(m, 'mission_type')]
    kinds = {(m.get_type(), m.mission_type) for m in sent}
    for kind in ('MISSION_COUNT', 'MISSION_ITEM_INT', 'MISSION_REQUEST_LIST',
                 'MISSION_REQUEST_INT', 'MISSION_ACK', 'MISSION_CLEAR_ALL'):
        assert (kind, MAV.MAV_MISSION_TYPE_FENCE) in kinds, kind
    assert (client.ignored > 0) == decoy  # every decoy was seen and ignored


def _rally(points: int = 3) -> list[MissionItem]:
    """Return `points` rally points (MAV_CMD_NAV_RALLY_POINT) 30 m above home near ORIGIN."""
    return [MissionItem(seq=i, command=MAV.MAV_CMD_NAV_RALLY_POINT,
                        frame=mission_items.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                        x=round((ORIGIN.lat + 2e-4 * i) * 1e7), y=round(ORIGIN.lon * 1e7),
                        z=30.0, mission_type=MAV.MAV_MISSION_TYPE_RALLY)
            for i in range(points)]


def test_rally_points_upload_verified_beside_mission_and_fence() -> None:
    mission, fence, rally = _items(6), _fence(4), _rally(3)
    with TypedVehicle() as vehicle:
        vehicle.stored[MAV.MAV_MISSION_TYPE_MISSION] = list(mission)
        vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE] = list(fence)
        result = upload(rally, _link(vehicle.connection), mission_type=MAV.MAV_MISSION_TYPE_RALLY)
        assert result.verified and result.message.startswith('rally of 3 items'), result.message
        same = mission_items.compare_missions
        assert same(rally, vehicle.stored[MAV.MAV_MISSION_TYPE_RALLY]) == []
        assert same(mission, vehicle.stored[MAV.MAV_MISSION_TYPE_MISSION]) == []
        assert same(fence, vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE]) == []
        rally_messages = {m.get_type() for m in vehicle.received
                          if getattr(m, 'mission_type', None) == MAV.MAV_MISSION_TYPE_RALLY}
        assert {'MISSION_COUNT', 'MISSION_ITEM_INT', 'MISSION_REQUEST_LIST'} <= rally_messages
        done = _cli('clear', '--type', 'rally', '--connection', vehicle.connection, '--json')
        assert done.returncode == 0 and json.loads(done.stdout)['type'] == 'rally', done.stderr
        assert vehicle.stored[MAV.MAV_MISSION_TYPE_RALLY] == []
        assert same(mission, vehicle.stored[MAV.MAV_MISSION_TYPE_MISSION]) == []
        assert same(fence, vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE]) == []


def test_mission_type_mismatch_is_a_clear_error() -> None:
    with TypedVehicle() as vehicle, MissionClient(_link(vehicle.connection)) as client:
        client.wait_heartbeat()
        with pytest.raises(ValueError, match='item 0 has mission_type 0, the upload is of '
                                             'mission_type 1'):
            client.upload(_items(3), mission_type=MAV.MAV_MISSION_TYPE_FENCE)
        with pytest.raises(ValueError, match=r'mission_type must be one of \[0, 1, 2\]'):
            client.clear(mission_type=7)
        assert 'MISSION_COUNT' not in vehicle.types()
        assert 'MISSION_CLEAR_ALL' not in vehicle.types()


# --------------------------------------------------------------------------- map fences

MAPS = Path(__file__).resolve().parents[1] / 'maps'
TB3_START = ('-2', '-0.5')  # a free point of tb3_sandbox: its fence is the free space there


def _map_fence() -> list[FencePolygon]:
    return _map_fence_at(ORIGIN)


def test_map_fence_is_uploaded_read_back_identical_and_leaves_the_mission() -> None:
    polygons = _map_fence()
    fence = polygon_items(polygons)
    mission = _items(6)
    with FenceVehicle() as vehicle:
        with MissionClient(_link(vehicle.connection)) as client:
            client.wait_heartbeat()
            assert client.upload(mission).verified
        result = upload_fence(polygons, _link(vehicle.connection))
        assert result.verified and result.message.startswith(f'fence of {len(fence)} items')
        stored = vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE]
        assert mission_items.compare_missions(fence, stored) == []
        assert fence_polygons(stored) == polygons
        assert mission_items.compare_missions(
            mission, vehicle.stored[MAV.MAV_MISSION_TYPE_MISSION]) == []
        # ... and a new mission leaves the fence.
        with MissionClient(_link(vehicle.connection)) as client:
            client.wait_heartbeat()
            assert client.upload(_items(4)).verified
        assert mission_items.compare_missions(
            fence, vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE]) == []


def test_a_fence_too_big_for_the_vehicle_is_a_clear_failure() -> None:
    polygons = _map_fence()
    with FenceVehicle(capacity=len(polygon_items(polygons)) - 1) as vehicle:
        with pytest.raises(MissionRejectedError, match=r'no room for a fence of \d+ vertices '
                                                       r'\(MAV_MISSION_NO_SPACE\)'):
            upload_fence(polygons, _link(vehicle.connection))
        assert vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE] == []
        done = _cli('fence', '--map', str(MAPS / 'tb3_sandbox.yaml'), '--origin', '47.4', '8.5',
                    '488', '--start', *TB3_START, '--max-vertices', '400', '--connection',
                    vehicle.connection,
                    '--quiet', '--heartbeat-timeout', '3')
    assert done.returncode == 1, done.stderr
    assert done.stderr.count('\n') == 1 and 'MAV_MISSION_NO_SPACE' in done.stderr


def test_cli_fence_uploads_and_writes_a_plan(tmp_path: Path) -> None:
    args = ('fence', '--map', str(MAPS / 'tb3_sandbox.yaml'), '--origin', '47.4', '8.5', '488',
            '--start', *TB3_START, '--max-vertices', '400')
    with FenceVehicle() as vehicle:
        vehicle.stored[MAV.MAV_MISSION_TYPE_MISSION] = mission = _items(3)
        done = _cli(*args, '--connection', vehicle.connection, '--quiet')
        assert done.returncode == 0, done.stderr
        assert 'read back identical' in done.stdout and 'exclusion polygons' in done.stdout
        stored = vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE]
        assert len(stored) > 0
        done = _cli('clear', '--type', 'fence', '--connection', vehicle.connection)
        assert done.returncode == 0 and done.stdout.strip() == 'fence cleared', done.stderr
        assert vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE] == []
        assert vehicle.stored[MAV.MAV_MISSION_TYPE_MISSION] == mission  # clear per type
    out = tmp_path / 'fence.plan'
    done = _cli(*args, '--out', str(out))
    assert done.returncode == 0, done.stderr
    assert polygon_items(files.read_plan_fence(out)) == stored
    assert files.read_plan(out)[0] == []  # a fence file carries no mission items
    done = _cli('fence', '--map', str(MAPS / 'depot.yaml'), '--origin', '47.4', '8.5', '488',
                '--start', '2', '2', '--out', str(out))
    assert done.returncode == 2
    assert 'more than --max-vertices 64' in done.stderr and done.stderr.count('\n') == 1


@pytest.mark.parametrize('source, legacy, expected, how', [
    ('gps_global_origin', False, EKF, 'GPS_GLOBAL_ORIGIN by MAV_CMD_REQUEST_MESSAGE'),
    ('home_position', False, HOME, 'HOME_POSITION by MAV_CMD_REQUEST_MESSAGE'),
    ('home_position', True, HOME, 'HOME_POSITION by MAV_CMD_GET_HOME_POSITION'),
])
def test_the_origin_is_asked_of_the_vehicle(
        source: str, legacy: bool, expected: tuple, how: str) -> None:
    with FenceVehicle(ekf_origin=EKF, home=HOME, legacy_home=legacy) as vehicle:
        got = fetch_origin(_link(vehicle.connection), source)
    assert (got.origin.lat, got.origin.lon, got.origin.alt) == pytest.approx(
        (expected[0] / 1e7, expected[1] / 1e7, expected[2] / 1e3), abs=1e-9)
    assert got.source == source and got.request.startswith(how)
    assert how.split(' by ')[0] in got.describe()


def test_no_origin_from_the_vehicle_is_a_clear_error_never_a_default(tmp_path: Path) -> None:
    with FenceVehicle(home=HOME) as vehicle:  # no EKF origin yet
        with pytest.raises(MissionTimeoutError, match='no GPS_GLOBAL_ORIGIN from system 1'):
            fetch_origin(_link(vehicle.connection), 'gps_global_origin')
        done = _cli('fence', '--map', str(MAPS / 'tb3_sandbox.yaml'), '--origin-from',
                    'gps_global_origin', '--inclusion', 'extent', '--max-vertices', '400',
                    '--connection', vehicle.connection, '--quiet', '--timeout', '0.3',
                    '--retries', '1')
        assert vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE] == []
    assert done.returncode == 1 and 'no GPS_GLOBAL_ORIGIN' in done.stderr, done.stderr
    assert done.stderr.count('\n') == 1
    done = _cli('fence', '--map', str(MAPS / 'tb3_sandbox.yaml'), '--origin-from',
                'home_position', '--out', str(tmp_path / 'f.plan'))
    assert done.returncode == 2 and 'needs --connection' in done.stderr


def test_cli_fence_with_the_vehicle_s_home_as_origin() -> None:
    with FenceVehicle(home=HOME, legacy_home=True) as vehicle:
        done = _cli('fence', '--map', str(MAPS / 'tb3_sandbox.yaml'), '--origin-from',
                    'home_position', '--start', *TB3_START, '--max-vertices', '400',
                    '--connection', vehicle.connection, '--quiet')
        stored = vehicle.stored[MAV.MAV_MISSION_TYPE_FENCE]
    assert done.returncode == 0, done.stderr
    assert 'at origin lat 47.3980000 lon 8.5460000 alt 489.00 m (home_position, ' \
           'HOME_POSITION by MAV_CMD_GET_HOME_POSITION' in done.stdout
    origin = GeoOrigin(HOME[0] / 1e7, HOME[1] / 1e7, HOME[2] / 1e3)
    assert mission_items.compare_missions(polygon_items(_map_fence_at(origin)), stored) == []


def test_cli_origin_from_the_mavsdk_autopilot(tmp_path: Path) -> None:
    # MAVSDK answers the request for HOME_POSITION (altitude in the wrong unit: 489 m
    # arrives as 0 mm, see testing.autopilot) and never sends GPS_GLOBAL_ORIGIN.
    out = tmp_path / 'fence.plan'
    args = ('fence', '--map', str(MAPS / 'tb3_sandbox.yaml'), '--start', *TB3_START,
            '--max-vertices', '400', '--out', str(out), '--timeout', '0.3', '--retries', '1')
    with AutopilotProcess(home=(47.398, 8.546, 489.0)) as autopilot:
        done = _cli(*args, '--origin-from', 'home_position', '--connection',
                    autopilot.connection)
        refused = _cli(*args, '--origin-from', 'gps_global_origin', '--connection',
                       autopilot.connection)
    assert done.returncode == 0, done.stderr
    assert 'at origin lat 47.3980000 lon 8.5460000 alt 0.00 m (home_position, ' \
           'HOME_POSITION by MAV_CMD_REQUEST_MESSAGE' in done.stdout
    expected = polygon_items(_map_fence_at(GeoOrigin(47.398, 8.546, 0.0)))
    assert polygon_items(files.read_plan_fence(out)) == expected
    assert refused.returncode == 1 and 'no GPS_GLOBAL_ORIGIN' in refused.stderr


def _map_fence_at(origin: GeoOrigin) -> list[FencePolygon]:
    grid = mapfile.load_grid(MAPS / 'tb3_sandbox.yaml', inflation_radius=0.2)
    start = (float(TB3_START[0]), float(TB3_START[1]))
    return fence_to_polygons(build_fence(grid, max_vertices=400, start=start), origin)


def test_cli_upload_with_the_vehicle_s_home_as_origin(tmp_path: Path) -> None:
    plan = tmp_path / 'plan.json'
    path = [[0.0, 0.0], [12.0, 4.0], [20.0, -6.0]]
    plan.write_text(json.dumps({'feasible': True, 'path': path}))
    with FenceVehicle(home=HOME) as vehicle:
        done = _cli('upload', '--path', str(plan), '--origin-from', 'home_position',
                    '--connection', vehicle.connection, '--quiet')
        stored = vehicle.stored[MAV.MAV_MISSION_TYPE_MISSION]
    assert done.returncode == 0, done.stderr
    assert 'at origin lat 47.3980000 lon 8.5460000 alt 489.00 m (home_position' in done.stdout
    home = GeoOrigin(HOME[0] / 1e7, HOME[1] / 1e7, HOME[2] / 1e3)
    assert np.allclose(mission_items.items_to_path(stored, home), path, atol=0.02)
    both = _cli('upload', '--path', str(plan), '--origin-from', 'home_position', '--origin',
                '47', '8', '0', '--connection', 'udpout:127.0.0.1:9')
    assert both.returncode == 2 and 'not both' in both.stderr
