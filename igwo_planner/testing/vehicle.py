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
A pymavlink vehicle in a thread: the mission server that MAVSDK cannot play.

MAVSDK (:mod:`igwo_planner.testing.autopilot`) checks neither target_component nor
signatures and does not treat seq 0 as home, so the tests of those cases, of NACKs, silence,
faults and hostile traffic use this vehicle instead. Its stored mission is inspected
directly, so "accepted" is checked against what the vehicle really holds, not against what
the protocol says. A test changes one behaviour by overriding one method (``on_count``,
``on_item``, ``request``, ``store``, ``finish``, ``handle``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
import threading
import time
from typing import Any

from igwo_planner.mission.items import MissionItem
from igwo_planner.mission.protocol import mavutil

MAV = mavutil.mavlink
#: The ground station's (system, component), as MissionClient's defaults.
GCS = (255, 190)
#: What a FenceVehicle may answer for GPS_GLOBAL_ORIGIN and HOME_POSITION (lat e7, lon e7,
#: alt mm): two places 20-some metres apart, so a test can tell which one was used.
EKF = (473977420, 85455940, 488250)
HOME = (473980000, 85460000, 489000)


class FakeVehicle:
    """
    A pymavlink mission server (sysid 1, compid 1) on a loopback UDP port, in a thread.

    Stores uploads (re-requesting an item after ``item_timeout`` without progress), answers
    downloads (MISSION_REQUEST_INT and the legacy MISSION_REQUEST), MISSION_CLEAR_ALL and
    MISSION_SET_CURRENT, heartbeats at 5 Hz unless ``heartbeat`` is False. With ``key`` it
    signs and accepts only messages signed with it. It listens on ``port`` (0: a free one;
    a fixed one restarts a vehicle where the client left it), or with ``device`` opens that
    serial device at ``baud`` instead (a :class:`~igwo_planner.testing.pty_cable.PtyCable`
    end: the ground station opens the cable's other end). It takes mission messages only
    from the ground station's system and of the types in ``mission_types``. A subclass
    sends what it sends periodically from :meth:`tick`, which the serving loop calls
    between messages.

    ``mission`` is what it stores; ``received`` every message that passed signing (under
    ``lock``), ``rejected`` the count of dropped ones, ``counts`` the MISSION_COUNTs seen,
    ``uploads`` the uploads completed (an empty one included).
    """

    autopilot_type = MAV.MAV_AUTOPILOT_PX4
    #: The mission types served (MAV_MISSION_TYPE: 0 mission, 1 fence, 2 rally); others ignored.
    mission_types = frozenset({MAV.MAV_MISSION_TYPE_MISSION})
    #: The signing link id of the vehicle's stream (a forger on the link reuses it).
    LINK_ID = 1

    def __init__(self, key: bytes | None = None, heartbeat: bool = True,
                 item_timeout: float = 0.1, port: int = 0, device: str | None = None,
                 baud: int = 57600) -> None:
        """Bind the port now (``port`` and ``connection`` are known at once); serve on enter."""
        self.device = device
        if device is None:
            self.conn = mavutil.mavlink_connection(f'udpin:127.0.0.1:{port}', source_system=1,
                                                   source_component=1)
            self.port = self.conn.port.getsockname()[1]
        else:
            self.conn = mavutil.mavlink_connection(device, baud=baud, source_system=1,
                                                   source_component=1)
            self.port = None
        if key is not None:
            self.conn.setup_signing(key, sign_outgoing=True, link_id=self.LINK_ID)
        self.heartbeat = heartbeat
        self.item_timeout = item_timeout
        self.mission: list[MissionItem] = []
        self.received: list[Any] = []
        self.rejected = 0
        self.counts = 0
        self.uploads = 0
        self._rx: dict | None = None
        self._next_heartbeat = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self.lock = threading.Lock()

    @property
    def connection(self) -> str:
        """Return the pymavlink connection string that reaches the vehicle over UDP."""
        if self.port is None:
            raise RuntimeError(f'the vehicle is on the serial device {self.device}: the '
                               'ground station opens the other end of its cable')
        return f'udpout:127.0.0.1:{self.port}'

    def __enter__(self) -> FakeVehicle:
        """Start serving."""
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop serving and close the port."""
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.conn.close()

    def types(self) -> list[str]:
        """Return the types of the messages received so far, in order."""
        with self.lock:
            return [m.get_type() for m in self.received]

    def _run(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            self.tick(now)
            if self._rx is not None and now - self._rx['t'] > self.item_timeout:
                self.request(self._rx['next'])
            msg = self.conn.recv_match(blocking=True, timeout=0.01)
            if msg is None:
                continue
            if msg.get_type() == 'BAD_DATA':
                self.rejected += 1
                continue
            with self.lock:
                self.received.append(msg)
            if msg.get_srcSystem() == GCS[0] and getattr(
                    msg, 'mission_type', MAV.MAV_MISSION_TYPE_MISSION) in self.mission_types:
                self.handle(msg)

    def tick(self, now: float) -> None:
        """Send what is due at ``now`` (monotonic seconds): the 5 Hz heartbeat."""
        if self.heartbeat and now >= self._next_heartbeat:
            self.send_heartbeat()
            self._next_heartbeat = now + 0.2

    def send_heartbeat(self) -> None:
        """Send one HEARTBEAT: a quadrotor on standby, no mode."""
        self.conn.mav.heartbeat_send(MAV.MAV_TYPE_QUADROTOR, self.autopilot_type, 0, 0,
                                     MAV.MAV_STATE_STANDBY)

    def handle(self, msg: Any) -> None:
        """Answer one message from the ground station."""
        kind = msg.get_type()
        if kind == 'MISSION_COUNT':
            self.counts += 1
            self.on_count(msg)
        elif kind in ('MISSION_ITEM_INT', 'MISSION_ITEM'):
            self.on_item(msg)
        elif kind == 'MISSION_REQUEST_LIST':
            self.conn.mav.mission_count_send(*GCS, len(self.mission), 0)
        elif kind in ('MISSION_REQUEST_INT', 'MISSION_REQUEST') and msg.seq < len(self.mission):
            self.send_item(self.mission[msg.seq])
        elif kind == 'MISSION_CLEAR_ALL':
            self.mission = []
            self.ack(MAV.MAV_MISSION_ACCEPTED)
        elif kind == 'MISSION_SET_CURRENT':
            self.conn.mav.mission_current_send(msg.seq)

    def on_count(self, msg: Any) -> None:
        """Begin an upload (an empty one clears the mission at once)."""
        if msg.count == 0:
            self.mission = []
            self.uploads += 1
            self.ack(MAV.MAV_MISSION_ACCEPTED)
            return
        self._rx = {'count': msg.count, 'next': 0, 'items': [], 't': time.monotonic()}
        self.request(0)

    def request(self, seq: int) -> None:
        """Ask for item ``seq`` and restart the re-request timer."""
        self.conn.mav.mission_request_int_send(*GCS, seq, 0)
        if self._rx is not None:
            self._rx['t'] = time.monotonic()

    def on_item(self, msg: Any) -> None:
        """Take the awaited item; store the mission and acknowledge after the last one."""
        rx = self._rx
        if rx is None or msg.seq != rx['next']:
            return  # a duplicate or out of order: the re-request timer asks again
        rx['items'].append(MissionItem(
            seq=msg.seq, command=msg.command, frame=msg.frame, param1=msg.param1,
            param2=msg.param2, param3=msg.param3, param4=msg.param4, x=msg.x, y=msg.y,
            z=msg.z, current=msg.current, autocontinue=msg.autocontinue))
        rx['next'] += 1
        if rx['next'] == rx['count']:
            self._rx = None
            self.mission = self.store(rx['items'])
            self.uploads += 1
            self.finish()
        else:
            self.request(rx['next'])

    def store(self, items: list[MissionItem]) -> list[MissionItem]:
        """Return what the vehicle keeps of an uploaded mission (all of it, unchanged)."""
        return items

    def finish(self) -> None:
        """Acknowledge a completed upload."""
        self.ack(MAV.MAV_MISSION_ACCEPTED)

    def send_item(self, item: MissionItem) -> None:
        """Send one stored item as MISSION_ITEM_INT."""
        self.conn.mav.mission_item_int_send(
            *GCS, item.seq, item.frame, item.command, item.current, item.autocontinue,
            item.param1, item.param2, item.param3, item.param4, item.x, item.y, item.z, 0)

    def ack(self, result: int, mav: Any = None) -> None:
        """Send MISSION_ACK with ``result`` (from ``mav``, by default the vehicle's own)."""
        (mav or self.conn.mav).mission_ack_send(*GCS, result, 0)


class TypedVehicle(FakeVehicle):
    """
    Keeps a mission, a fence and rally points apart and answers in each one's type.

    With `decoy`, every reply is preceded by a poisoned one of another mission type (a
    NACK, a wrong count, an out-of-range request, a different item): taken for the
    transfer's own, each would fail it, so a transfer that succeeds ignored all of them.
    """

    mission_types = frozenset({MAV.MAV_MISSION_TYPE_MISSION, MAV.MAV_MISSION_TYPE_FENCE,
                               MAV.MAV_MISSION_TYPE_RALLY})

    def __init__(self, decoy: bool = False) -> None:
        super().__init__()
        self.stored: dict[int, list[MissionItem]] = {t: [] for t in range(3)}
        self.decoy = decoy
        self.kind = 0  # the mission type being served

    def handle(self, msg: Any) -> None:
        if msg.get_type() in ('MISSION_ITEM_INT', 'MISSION_ITEM') and self._rx is not None:
            if msg.mission_type != self.kind:
                return  # not the transfer in progress
        elif hasattr(msg, 'mission_type'):
            self.kind = msg.mission_type
        self.mission = self.stored[self.kind]
        if msg.get_type() == 'MISSION_REQUEST_LIST':
            self.other().mission_count_send(*GCS, 999, self.kind ^ 1)
            self.conn.mav.mission_count_send(*GCS, len(self.mission), self.kind)
        else:
            super().handle(msg)

    def other(self) -> Any:
        """Return the mav to send decoys on (a sink unless `decoy`)."""
        return self.conn.mav if self.decoy else _Sink()

    def request(self, seq: int) -> None:
        self.other().mission_request_int_send(*GCS, 60000, self.kind ^ 1)
        self.conn.mav.mission_request_int_send(*GCS, seq, self.kind)
        if self._rx is not None:
            self._rx['t'] = time.monotonic()

    def store(self, items: list[MissionItem]) -> list[MissionItem]:
        return [replace(item, mission_type=self.kind) for item in items]

    def send_item(self, item: MissionItem) -> None:
        for mav, kind, x in ((self.other(), self.kind ^ 1, item.x + 1),
                             (self.conn.mav, self.kind, item.x)):
            mav.mission_item_int_send(
                *GCS, item.seq, item.frame, item.command, item.current, item.autocontinue,
                item.param1, item.param2, item.param3, item.param4, x, item.y, item.z, kind)

    def ack(self, result: int, mav: Any = None) -> None:
        self.stored[self.kind] = self.mission  # every change of it is acknowledged
        self.other().mission_ack_send(*GCS, MAV.MAV_MISSION_ERROR, self.kind ^ 1)
        (mav or self.conn.mav).mission_ack_send(*GCS, result, self.kind)


class _Sink:
    """A mav whose sends go nowhere: TypedVehicle without decoys."""

    def __getattr__(self, name: str) -> Callable[..., None]:
        return lambda *args: None


class FenceVehicle(TypedVehicle):
    """
    Stores fences of up to `capacity` vertices; a larger one is NACKed (no space).

    Answers MAV_CMD_REQUEST_MESSAGE for GPS_GLOBAL_ORIGIN (`ekf_origin`) and HOME_POSITION
    (`home`), each (lat e7, lon e7, alt mm) or None for silence; with `legacy_home` it
    refuses the request for home (MAV_RESULT_UNSUPPORTED) and answers
    MAV_CMD_GET_HOME_POSITION instead.
    """

    def __init__(self, capacity: int = 1000, ekf_origin: tuple | None = None,
                 home: tuple | None = None, legacy_home: bool = False) -> None:
        super().__init__()
        self.capacity = capacity
        self.ekf_origin, self.home, self.legacy_home = ekf_origin, home, legacy_home

    def handle(self, msg: Any) -> None:
        if msg.get_type() != 'COMMAND_LONG':
            super().handle(msg)
            return
        mav, command, wanted = self.conn.mav, int(msg.command), int(msg.param1)
        if command == MAV.MAV_CMD_REQUEST_MESSAGE and wanted == 242 and self.legacy_home:
            mav.command_ack_send(command, MAV.MAV_RESULT_UNSUPPORTED, 0, 0, *GCS)
        elif command == MAV.MAV_CMD_REQUEST_MESSAGE and wanted == 49 and self.ekf_origin:
            mav.command_ack_send(command, MAV.MAV_RESULT_ACCEPTED, 0, 0, *GCS)
            mav.gps_global_origin_send(*self.ekf_origin)
        elif self.home and (command == MAV.MAV_CMD_GET_HOME_POSITION or (
                command == MAV.MAV_CMD_REQUEST_MESSAGE and wanted == 242)):
            mav.command_ack_send(command, MAV.MAV_RESULT_ACCEPTED, 0, 0, *GCS)
            mav.home_position_send(*self.home, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)

    def on_count(self, msg: Any) -> None:
        if self.kind == MAV.MAV_MISSION_TYPE_FENCE and msg.count > self.capacity:
            self.ack(MAV.MAV_MISSION_NO_SPACE)
            return
        super().on_count(msg)
