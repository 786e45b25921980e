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
The mission client under hostile traffic and a crashing autopilot.

A second peer on the *same link*: every test puts the lossy relay (no loss) between the
ground station and the vehicle, and a rogue pymavlink endpoint injects datagrams into the
relay's vehicle side, so they reach the ground station exactly as the vehicle's own do
(same socket, same source address). The vehicle is the harness's pymavlink
:class:`FakeVehicle`, whose stored mission is inspected directly, so "accepted" can be
checked against what the vehicle really holds, not against what the protocol says.

- Signing: with a key set, a rogue that signs with another key, or does not sign, and
  sends everything a vehicle could (ACK ACCEPTED early, NACKs, out-of-range requests,
  heartbeats, counts and items) changes nothing: the upload completes and verifies, and
  its messages are counted as rejected. A rogue alone, acting as a full vehicle with
  another key, never gets an upload accepted.
- Fuzz: seeded random MAVLink traffic (valid messages of the wrong kind, wrong sysid or
  target, other mission types, random seq numbers and results, raw garbage and corrupted
  frames). Foreign traffic changes nothing; traffic in the vehicle's name may make an
  upload fail, but only with a MissionError, within a bounded time, and an upload
  reported accepted always matches the vehicle's stored mission.
- The MAVSDK autopilot process SIGKILLed mid-upload: a clear MissionError within the
  heartbeat timeout, no hang; the autopilot restarted on the same port takes the next
  upload (a new client, as the bridge node and CLI open one per upload). The same through
  the ``mission_bridge`` node over DDS: ``upload_mission`` answers failure with the reason
  within the timeout, and succeeds again after the restart without restarting the node.
"""

from __future__ import annotations

from collections.abc import Iterator
import contextlib
from pathlib import Path
import random
import socket
import threading
import time
from typing import Any

from igwo_planner.mission import items as mission_items
from igwo_planner.mission.items import MissionItem
from igwo_planner.mission.protocol import (
    LinkConfig, MissionClient, MissionError, MissionLinkLostError)
from igwo_planner.ros import convert as ros_convert
from igwo_planner.ros.bridge_node import PLAN_QOS
from igwo_planner.testing.autopilot import AutopilotProcess
from igwo_planner.testing.lossy_relay import LossyRelay
from igwo_planner.testing.missions import ORIGIN, random_mission, random_path
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from igwo_planner.testing.vehicle import FakeVehicle, GCS, MAV
from nav_msgs.msg import Path as PathMsg
import numpy as np
import pytest
from std_srvs.srv import Trigger

pytestmark = pytest.mark.timeout(180)

KEY = bytes(range(32))
OTHER_KEY = bytes(range(100, 132))


def fast_link(connection: str, **options: Any) -> LinkConfig:
    settings = {'heartbeat_timeout': 2.0, 'timeout': 0.3, 'item_timeout': 0.1, 'retries': 3,
                'attempts': 2}
    settings.update(options)
    return LinkConfig(connection, **settings)


# ------------------------------------------------------------------ a rogue peer
class Rogue:
    """
    A second peer on the link: injects datagrams from a thread, ``rate`` per second.

    They enter the relay's vehicle side and reach the ground station as the vehicle's do.

    ``kind`` picks the traffic: 'impostor' (mission messages in the vehicle's name: ACKs
    of every result, requests for random seqs, counts, random items, heartbeats),
    'foreign' (valid messages from other systems, to other targets, of other mission types
    or of unrelated kinds), 'garbage' (random bytes, truncated and corrupted frames) or
    'mixed'. ``key`` signs with that key (None: unsigned).
    """

    def __init__(self, relay: Any, kind: str, seed: int, key: bytes | None = None,
                 rate: float = 400.0, count: int = 30) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.target = ('127.0.0.1', relay.vehicle_side_port)
        self.kind, self.rate, self.count = kind, rate, count
        self.rng = random.Random(seed)
        self.key = key
        self._mavs: dict[tuple[int, int], Any] = {}
        self.sent = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> Rogue:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.sock.close()

    def _mav(self, system: int, component: int) -> Any:
        """Return an encoder for (system, component), signing with ``key`` if given."""
        if (system, component) not in self._mavs:
            mav = MAV.MAVLink(None, srcSystem=system, srcComponent=component)
            mav.robust_parsing = True
            if self.key is not None:
                mav.signing.secret_key = self.key
                mav.signing.sign_outgoing = True
                mav.signing.link_id = FakeVehicle.LINK_ID  # the genuine vehicle's
                mav.signing.timestamp = int((time.time() - 1420070400) * 1e5) + 10 ** 8
            self._mavs[system, component] = mav
        return self._mavs[system, component]

    def _run(self) -> None:
        period = 1.0 / self.rate
        while not self._stop.is_set():
            kind = self.kind if self.kind != 'mixed' else self.rng.choice(
                ['impostor', 'foreign', 'garbage'])
            data = getattr(self, f'_{kind}')()
            with contextlib.suppress(OSError):
                self.sock.sendto(data, self.target)
                self.sent += 1
            self._stop.wait(period)

    def _seq(self) -> int:
        r = self.rng
        return r.choice([0, self.count - 1, self.count, self.count + r.randint(0, 100),
                         r.randint(0, self.count), 65535, r.randint(0, 65535)])

    def _mission_message(self, mav: Any, target: tuple[int, int], mission_type: int) -> Any:
        r = self.rng
        choice = r.randrange(7)
        if choice == 0:
            result = r.choice([0, 0, 1, 2, 4, 5, 13, 15, r.randint(0, 255)])
            return mav.mission_ack_encode(*target, result, mission_type)
        if choice == 1:
            return mav.mission_request_int_encode(*target, self._seq(), mission_type)
        if choice == 2:
            return mav.mission_request_encode(*target, self._seq(), mission_type)
        if choice == 3:
            return mav.mission_count_encode(*target, self._seq(), mission_type)
        if choice == 4:
            return mav.mission_item_int_encode(
                *target, self._seq(), 6, 16, 0, 1, r.random(), 0.0, 0.0, 0.0,
                r.randint(-2**31, 2**31 - 1), r.randint(-2**31, 2**31 - 1),
                r.uniform(-1e3, 1e3), mission_type)
        if choice == 5:
            return mav.mission_current_encode(self._seq())
        return mav.heartbeat_encode(r.choice([MAV.MAV_TYPE_QUADROTOR, MAV.MAV_TYPE_GCS]),
                                    MAV.MAV_AUTOPILOT_PX4, 0, 0, MAV.MAV_STATE_ACTIVE)

    def _impostor(self) -> bytes:
        mav = self._mav(1, 1)
        target = self.rng.choice([GCS, GCS, (0, 0), (GCS[0], 0)])
        return self._mission_message(mav, target, 0).pack(mav)

    def _foreign(self) -> bytes:
        r = self.rng
        which = r.randrange(5)
        if which == 0:  # another system, mission messages to us
            mav = self._mav(r.randint(2, 254), 1)
            msg = self._mission_message(mav, GCS, 0)
        elif which == 1:  # the vehicle's system, another component (a camera)
            mav = self._mav(1, r.choice([100, 154, 191]))
            msg = self._mission_message(mav, GCS, 0)
        elif which == 2:  # the vehicle, to another GCS
            mav = self._mav(1, 1)
            msg = self._mission_message(mav, r.choice([(254, 190), (GCS[0], 191)]), 0)
        elif which == 3:  # the vehicle, the fence/rally protocols
            mav = self._mav(1, 1)
            msg = self._mission_message(mav, GCS, r.choice([1, 2]))
        else:  # valid messages of unrelated kinds, in the vehicle's name
            mav = self._mav(1, 1)
            msg = r.choice([
                lambda: mav.command_ack_encode(r.randint(0, 600), r.randint(0, 9)),
                lambda: mav.param_value_encode(b'WPNAV_SPEED', r.random(), 9, 100, 3),
                lambda: mav.statustext_encode(6, b'hello'),
                lambda: mav.sys_status_encode(0, 0, 0, 500, 12000, -1, 90, 0, 0, 0, 0, 0, 0),
                lambda: mav.attitude_encode(0, 0.1, 0.2, 0.3, 0, 0, 0),
                lambda: mav.gps_raw_int_encode(0, 3, 473977420, 85455940, 488000, 100, 100,
                                               0, 0, 10),
            ])()
        return msg.pack(mav)

    def _garbage(self) -> bytes:
        r = self.rng
        which = r.randrange(4)
        if which == 0:
            return bytes(r.randrange(256) for _ in range(r.randint(1, 280)))
        good = self._foreign()  # damaged benign frames: nothing valid may come out
        if which == 1:
            return good[:r.randint(1, len(good) - 1)]  # truncated
        if which == 2:
            flipped = bytearray(good)
            flipped[r.randrange(len(flipped))] ^= 1 << r.randrange(8)  # bad CRC (mostly)
            return bytes(flipped)
        return good[:-1] + good[:r.randint(0, len(good) - 1)]  # two broken frames glued


# ------------------------------------------------------------------ fixtures and helpers
@contextlib.contextmanager
def link(vehicle: FakeVehicle, latency: float = 0.0) -> Iterator[Any]:
    with LossyRelay(('127.0.0.1', vehicle.port), 0.0, latency=latency) as relay:
        yield relay


def upload(connection: str, items: list[MissionItem], **options: Any) -> Any:
    with MissionClient(fast_link(connection, **options)) as client:
        client.wait_heartbeat()
        result = client.upload(items)
        result.rejected = client.rejected  # for the assertions below
        return result


# ------------------------------------------------------------------ signing
@pytest.mark.parametrize('rogue_key', [OTHER_KEY, None], ids=['other-key', 'unsigned'])
def test_a_rogue_peer_on_a_signed_link_changes_nothing(rogue_key: bytes | None) -> None:
    items = random_mission(25, seed=1)
    with FakeVehicle(key=KEY) as vehicle, link(vehicle) as relay, Rogue(
            relay, 'impostor', seed=2, key=rogue_key, count=len(items)) as rogue:
        time.sleep(0.1)  # the rogue is already talking when the upload starts
        before = rogue.sent  # (dropped by the relay until the ground station speaks)
        result = upload(f'udpout:127.0.0.1:{relay.port}', items, signing_key=KEY.hex())
        sent = rogue.sent - before
        stored = list(vehicle.mission)
    assert result.verified and result.attempts == 1, result.notes
    assert mission_items.compare_missions(items, stored) == []
    assert sent >= 10 and result.rejected >= sent // 2, (sent, result.rejected)


@pytest.mark.parametrize('rogue_key', [OTHER_KEY, None], ids=['other-key', 'unsigned'])
def test_a_rogue_vehicle_alone_never_gets_a_signed_upload_accepted(
        rogue_key: bytes | None) -> None:
    """The only 'vehicle' on the link is an impostor: the upload must fail, not succeed."""
    with FakeVehicle(key=rogue_key) as impostor, link(impostor) as relay:
        started = time.monotonic()
        with pytest.raises(MissionError) as error:
            upload(f'udpout:127.0.0.1:{relay.port}', random_mission(5, seed=3),
                   signing_key=KEY.hex(), heartbeat_timeout=1.0)
        assert time.monotonic() - started < 5.0
        assert impostor.uploads == 0 or impostor.mission == [], 'impostor took the mission'
    assert 'signature' in str(error.value)


# ------------------------------------------------------------------ fuzz
@pytest.mark.parametrize('seed', range(4))
def test_foreign_and_garbage_traffic_changes_nothing(seed: int) -> None:
    items = random_mission(20 + seed, seed=10 + seed)
    with FakeVehicle() as vehicle, link(vehicle) as relay:
        for kind in ('foreign', 'garbage'):
            with Rogue(relay, kind, seed=seed, count=len(items)) as rogue:
                result = upload(f'udpout:127.0.0.1:{relay.port}', items)
                assert rogue.sent > 0
            assert result.verified and result.attempts == 1, (kind, result.notes)
            assert mission_items.compare_missions(items, vehicle.mission) == [], kind
            vehicle.mission = []


def test_a_frame_cut_short_does_not_swallow_the_heartbeat_in_the_next_datagram() -> None:
    """
    One datagram carries whole frames: a truncated one must cost only its own datagram.

    pymavlink alone completes the cut frame with the next datagram's bytes, so the one
    HEARTBEAT sent here would be lost (under a garbage flood that starved wait_heartbeat).
    """
    mav = MAV.MAVLink(None, srcSystem=1, srcComponent=1)
    status = mav.statustext_encode(6, b'a frame that is cut short here').pack(mav)
    heartbeat = mav.heartbeat_encode(MAV.MAV_TYPE_QUADROTOR, MAV.MAV_AUTOPILOT_PX4, 0, 0,
                                     MAV.MAV_STATE_STANDBY).pack(mav)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as vehicle:
        vehicle.bind(('127.0.0.1', 0))
        vehicle.settimeout(2.0)

        def answer_once() -> None:
            with contextlib.suppress(OSError):
                _, gcs = vehicle.recvfrom(1024)  # the client's first HEARTBEAT
                for data in (status[:12], b'\xfd\xff', heartbeat):
                    vehicle.sendto(data, gcs)

        thread = threading.Thread(target=answer_once, daemon=True)
        thread.start()
        port = vehicle.getsockname()[1]
        with MissionClient(fast_link(f'udpout:127.0.0.1:{port}')) as client:
            msg = client.wait_heartbeat(timeout=1.0)
        thread.join(timeout=2.0)
    assert msg.get_srcSystem() == 1 and msg.type == MAV.MAV_TYPE_QUADROTOR


@pytest.mark.parametrize('seed', range(6))
def test_impostor_traffic_fails_cleanly_or_the_accepted_mission_is_the_vehicles(
        seed: int) -> None:
    """
    Unsigned traffic in the vehicle's name may derail an upload; it must never fake one.

    Each run: several uploads while the rogue injects, with rates from a trickle to a flood.
    """
    outcomes = []
    with FakeVehicle() as vehicle, link(vehicle, latency=0.003) as relay:
        for k, (kind, rate) in enumerate((('impostor', 3.0), ('mixed', 60.0),
                                          ('impostor', 300.0))):
            items = random_mission(15 + 5 * k, seed=100 * seed + k)
            vehicle.mission = []
            with Rogue(relay, kind, seed=1000 * seed + k, rate=rate, count=len(items)):
                started = time.monotonic()
                try:
                    result = upload(f'udpout:127.0.0.1:{relay.port}', items)
                except MissionError as exc:
                    message = str(exc)
                    assert message and '\n' not in message
                    outcomes.append(('failed', type(exc).__name__))
                else:
                    assert result.verified
                    # Accepted means the vehicle holds exactly this mission.
                    assert mission_items.compare_missions(items, vehicle.mission) == [], (
                        f'upload reported verified but the vehicle holds '
                        f'{len(vehicle.mission)} other items')
                    outcomes.append(('verified', result.attempts))
                # Bounded: attempts x (retries + 1) x timeouts, plus the verify.
                assert time.monotonic() - started < 15.0
    # A derailed upload ends in one of the protocol's own verdicts; never a connection
    # error (the socket is fine) or a bare MissionError, which would be a failure that does
    # not say what went wrong. (Whether the trickle run verifies depends on the machine's
    # load, so it is not asserted.)
    allowed = {'MissionTimeoutError', 'MissionRejectedError', 'MissionVerifyError',
               'MissionProtocolError', 'MissionLinkLostError'}
    for kind, detail in outcomes:
        assert kind == 'verified' or detail in allowed, outcomes


# ------------------------------------------------------------------ autopilot killed
def test_the_autopilot_killed_mid_upload_gives_a_clear_error_and_a_restart_takes_the_next(
        tmp_path: Path) -> None:
    autopilot = AutopilotProcess(log_path=tmp_path / 'autopilot1.log').start()
    restarted = None
    try:
        port = autopilot.port
        items = random_mission(200, seed=7)
        killed_at: list[float] = []

        def progress(stage: str, done: int, total: int) -> None:
            if stage == 'upload' and done >= 30 and not killed_at:
                autopilot.kill()
                killed_at.append(time.monotonic())

        link_config = LinkConfig(autopilot.connection, heartbeat_timeout=2.0)
        with MissionClient(link_config) as client:
            client.wait_heartbeat()
            with pytest.raises(MissionError) as error:
                client.upload(items, progress=progress)
            lost_after = time.monotonic() - killed_at[0]
        assert killed_at, 'the autopilot was not killed mid-upload'
        assert isinstance(error.value, MissionLinkLostError), repr(error.value)
        assert 'no HEARTBEAT' in str(error.value) and '\n' not in str(error.value)
        # Within the heartbeat timeout (plus one poll), not the transfer's whole retry budget.
        assert lost_after < link_config.heartbeat_timeout + 0.5, lost_after
        assert not autopilot.missions()

        restarted = AutopilotProcess(port=port, log_path=tmp_path / 'autopilot2.log').start()
        assert restarted.port == port
        with MissionClient(LinkConfig(restarted.connection)) as client:
            client.wait_heartbeat()
            result = client.upload(items)
        assert result.verified
        received = [MissionItem.from_dict(i) for i in restarted.wait_for_mission(timeout=5.0)]
        assert mission_items.compare_missions(items, received) == []
    finally:
        autopilot.stop()
        if restarted is not None:
            restarted.stop()


@pytest.mark.ros
def test_the_bridge_node_reports_a_killed_autopilot_and_uploads_after_its_restart(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    autopilot = AutopilotProcess(log_path=tmp_path / 'autopilot1.log').start()
    port = autopilot.port
    restarted = None
    probe = ProbeNode('mission_reliability_probe')
    # 150 ms each way: an upload of 20 items takes seconds, so the kill lands inside it.
    relay = LossyRelay(('127.0.0.1', port), 0.0, latency=0.15).start()
    bridge = NodeProcess(
        'mission_bridge',
        {'connection': f'udpout:127.0.0.1:{relay.port}', 'origin_lat': ORIGIN.lat,
         'origin_lon': ORIGIN.lon, 'origin_alt': ORIGIN.alt, 'simplify': False,
         'heartbeat_timeout': 2.0},
        env=ros_env, log_path=tmp_path / 'bridge.log')
    try:
        plan_pub = probe.node.create_publisher(PathMsg, 'plan', PLAN_QOS)
        client = probe.node.create_client(Trigger, 'upload_mission')
        deadline = time.monotonic() + 30.0
        while not (plan_pub.get_subscription_count() and client.service_is_ready()):
            assert bridge.alive(), bridge.log()[-2000:]
            assert time.monotonic() < deadline, 'mission_bridge did not come up'
            time.sleep(0.05)
        points = random_path(20, seed=5)
        plan_pub.publish(ros_convert.path_msg(points, 'map', ros_convert.Time()))
        while 'plan with 20 poses received' not in bridge.log():
            assert time.monotonic() < deadline, 'the plan did not reach the bridge'
            time.sleep(0.05)

        def call() -> tuple[threading.Event, Any]:
            future = client.call_async(Trigger.Request())
            done = threading.Event()
            future.add_done_callback(lambda _: done.set())
            return done, future

        done, future = call()
        # Kill once the items flow (MISSION_COUNT and a few items have crossed the relay).
        before = relay.stats()['up']['forwarded']
        while relay.stats()['up']['forwarded'] < before + 8:
            assert not done.is_set(), future.result().message
            assert time.monotonic() < deadline + 30.0, 'the upload did not start'
            time.sleep(0.02)
        autopilot.kill()
        killed = time.monotonic()
        assert done.wait(10.0), 'upload_mission hung after the autopilot died'
        answered = time.monotonic() - killed
        answer = future.result()
        assert not answer.success and 'HEARTBEAT' in answer.message, answer.message
        assert answered < 2.0 + 1.5, answered
        assert bridge.alive() and 'Traceback' not in bridge.log()

        restarted = AutopilotProcess(port=port, log_path=tmp_path / 'autopilot2.log').start()
        done, future = call()
        assert done.wait(60.0), 'upload_mission did not answer after the restart'
        assert future.result().success, future.result().message
        received = [MissionItem.from_dict(i) for i in restarted.wait_for_mission(10.0)]
        back = mission_items.items_to_path(received, ORIGIN)
        np.testing.assert_allclose(back, points, atol=0.01)
    finally:
        bridge.stop()
        relay.stop()
        autopilot.stop()
        if restarted is not None:
            restarted.stop()
        probe.close()


def test_a_client_that_lost_the_vehicle_takes_it_back_after_its_restart() -> None:
    """
    One MissionClient kept across a vehicle restart (a library user's long-lived link).

    The bridge node and the CLI open a client per upload; a program that keeps one must
    not stay 'lost' for ever once the vehicle is back.
    """
    vehicle = FakeVehicle().__enter__()
    port = vehicle.port
    try:
        client = MissionClient(fast_link(f'udpout:127.0.0.1:{port}', heartbeat_timeout=0.5))
        with client:
            client.wait_heartbeat()
            vehicle.__exit__()
            with pytest.raises(MissionLinkLostError):
                client.upload(random_mission(5, seed=1))
            vehicle = FakeVehicle(port=port).__enter__()
            client.wait_heartbeat(timeout=2.0)
            items = random_mission(5, seed=2)
            assert client.upload(items).verified
        assert mission_items.compare_missions(items, vehicle.mission) == []
    finally:
        vehicle.__exit__()
