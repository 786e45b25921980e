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
The MAVLink link to one vehicle, ground-station side, over pymavlink (MAVLink 2, no rclpy).

What every request/response exchange with the vehicle needs, whatever it exchanges: the
connection, signing, heartbeats both ways, the receive loop and its filtering, and the
resend timers. :mod:`igwo_planner.mission.protocol` builds the mission transactions on it.

Timeouts and retries. The mission spec (https://mavlink.io/en/services/mission.html)
recommends 1500 ms (default), 250 ms (mission items) and at most 5 retries. With
``adaptive_timeouts`` off, a message is resent after exactly that timeout and the operation
fails after ``retries`` resends without progress. With it on (the default) the first resend
comes after the measured retransmission timeout (RFC 6298: srtt + 4 rttvar from
request/response pairs never resent, Karn's rule, and PING replies; at least
``min_timeout``, 20 ms), the second after the same interval, then doubling per resend up to
the spec timeout, and the operation fails after the same (retries + 1) x timeout without
progress as with fixed timeouts. A lost datagram on loopback then costs tens of
milliseconds instead of 250 ms, while a slow vehicle is given exactly as long as the spec
gives it.

Filtering. Only messages from (``target_system``, ``target_component``) addressed to this
component (or broadcast) are considered; anything else, e.g. another vehicle on the same
link, is ignored. A vehicle that sends nothing, HEARTBEAT included, for
``heartbeat_timeout`` is lost (:class:`MissionLinkLostError`), never waited for forever.

Signing. With ``signing_key`` (32 bytes as 64 hex digits) every outgoing message is signed
and incoming unsigned or wrongly signed ones are dropped unless ``accept_unsigned`` (then,
as in pymavlink, both are let through). pymavlink's own check stores a stream's timestamp
before checking the signature, so one forged packet with a future timestamp would make the
genuine stream look like a replay; the check here verifies the signature first.
"""

from collections.abc import Callable
import contextlib
from dataclasses import dataclass
import hashlib
import math
import os
import time
from typing import Any

os.environ.setdefault('MAVLINK20', '1')
# MAVLINK20 must be set before pymavlink loads, for MAVLink 2 from the first byte.
from pymavlink import mavutil  # noqa: E402, RUF100 (flake8 only: after MAVLINK20)

if float(mavutil.mavlink.WIRE_PROTOCOL_VERSION) < 2.0:  # loaded earlier as MAVLink 1
    os.environ['MAVLINK20'] = '1'
    mavutil.set_dialect(mavutil.current_dialect)

MAV_TYPE_GCS = 6
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4


class MissionError(RuntimeError):
    """Base of every failure of an operation with the vehicle; the message is one line."""


class MissionConnectionError(MissionError):
    """The connection string cannot be opened, or the open link fails."""


class MissionTimeoutError(MissionError):
    """No (further) answer within the timeouts and retries; ``progressed`` if some came."""

    def __init__(self, message: str, progressed: bool = False) -> None:
        """Keep whether the attempt made progress (a restart makes sense only then)."""
        super().__init__(message)
        self.progressed = progressed


class MissionLinkLostError(MissionError):
    """Nothing (HEARTBEAT or other message) came from the vehicle for ``heartbeat_timeout``."""


class MissionCancelledError(MissionError):
    """The caller's cancel hook returned True."""


def parse_signing_key(key: str | bytes | None) -> bytes | None:
    """Return the 32-byte key of a 64-hex-digit string (or bytes), None for ''/None."""
    if key is None or key == '' or key == b'':
        return None
    if isinstance(key, bytes):
        if len(key) != 32:
            raise ValueError(f'signing key must be 32 bytes, got {len(key)}')
        return key
    text = key.strip().lower()
    if text.startswith('0x'):
        text = text[2:]
    if len(text) != 64:
        raise ValueError(f'signing key must be 64 hex digits (32 bytes), got {len(text)}')
    try:
        return bytes.fromhex(text)
    except ValueError:
        raise ValueError('signing key is not hexadecimal') from None


@dataclass
class LinkConfig:
    """Connection, addressing, timing and signing options (defaults follow the spec)."""

    connection: str
    baud: int = 57600
    source_system: int = 255
    source_component: int = 190
    target_system: int = 1
    target_component: int = 1
    signing_key: str | bytes | None = None
    accept_unsigned: bool = False
    heartbeat_timeout: float = 5.0
    heartbeat_interval: float = 1.0
    timeout: float = 1.5
    item_timeout: float = 0.25
    retries: int = 5
    adaptive_timeouts: bool = True
    min_timeout: float = 0.02
    attempts: int = 3

    def validate(self) -> None:
        """Raise ValueError naming the first bad option."""
        if not self.connection:
            raise ValueError('connection must not be empty')
        for name in ('source_system', 'target_system'):
            if not 1 <= getattr(self, name) <= 255:
                raise ValueError(f'{name} must be 1..255, got {getattr(self, name)}')
        for name in ('source_component', 'target_component'):
            if not 0 <= getattr(self, name) <= 255:
                raise ValueError(f'{name} must be 0..255, got {getattr(self, name)}')
        for name in ('heartbeat_timeout', 'heartbeat_interval', 'timeout', 'item_timeout',
                     'min_timeout'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be > 0 seconds, got {value}')
        if self.retries < 0:
            raise ValueError(f'retries must be >= 0, got {self.retries}')
        if self.attempts < 1:
            raise ValueError(f'attempts must be >= 1, got {self.attempts}')
        parse_signing_key(self.signing_key)


class _Rtt:
    """Round-trip estimator of RFC 6298 (alpha 1/8, beta 1/4)."""

    def __init__(self) -> None:
        self.srtt: float | None = None
        self.rttvar = 0.0
        self.samples = 0

    def add(self, rtt: float) -> None:
        if self.srtt is None:
            self.srtt, self.rttvar = rtt, rtt / 2.0
        else:
            self.rttvar = 0.75 * self.rttvar + 0.25 * abs(self.srtt - rtt)
            self.srtt = 0.875 * self.srtt + 0.125 * rtt
        self.samples += 1

    def rto(self) -> float | None:
        return None if self.srtt is None else self.srtt + 4.0 * self.rttvar


class ResendTimer:
    """
    Resend schedule and give-up deadline of one wait (see the module docstring).

    ``start`` is the last progress; ``resends`` counts resends since the last send, at most
    ``max_resends`` (None: unlimited until the give-up deadline).
    """

    def __init__(self, link: 'VehicleLink', base: float, give_up: float,
                 max_resends: int | None = None) -> None:
        self.link, self.base, self.give_up = link, base, give_up
        self.max_resends = max_resends
        now = time.monotonic()
        self.start = now
        self.sent(now)

    def progress(self, now: float) -> None:
        self.start = now

    def sent(self, now: float) -> None:
        self.resends = 0
        self._schedule(now)

    def _interval(self) -> float:
        if not self.link.config.adaptive_timeouts:
            return self.base
        rto = self.link._rtt.rto()
        if rto is None:
            return self.base
        first = max(self.link.config.min_timeout, rto)
        # Random loss, not congestion, is the usual cause on a link this fast: a second
        # resend at the same interval, then doubling (RFC 6298 backoff) up to the spec value.
        return min(self.base, first * 2.0 ** max(0, self.resends - 1))

    def _schedule(self, now: float) -> None:
        deadline = self.start + self.give_up
        if self.max_resends is not None and self.resends >= self.max_resends:
            self.next_at = deadline
        else:
            self.next_at = min(now + self._interval(), deadline)

    def expired(self, now: float) -> bool:
        return now - self.start >= self.give_up - 1e-6

    def fired(self, now: float) -> None:
        self.resends += 1
        self._schedule(now)


class VehicleLink:
    """
    A ground-station endpoint on one pymavlink connection to one vehicle.

    Use as a context manager: ``with VehicleLink(LinkConfig('udpout:127.0.0.1:14540')) as
    link: link.wait_heartbeat()``. Not thread-safe; one exchange at a time. ``cancel`` is
    polled while waiting; True aborts the exchange (:class:`MissionCancelledError`), after
    calling the abort hook a transaction has set in ``_abort`` to tell the vehicle.
    """

    def __init__(self, config: LinkConfig, cancel: Callable[[], bool] | None = None) -> None:
        """Validate the options; the connection opens on :meth:`connect` / ``with``."""
        config.validate()
        self.config = config
        self._cancel = cancel
        self._conn: Any = None
        self._rtt = _Rtt()
        self._last_heartbeat: float | None = None
        self._last_heard = 0.0
        self._next_heartbeat = 0.0
        self._key = parse_signing_key(config.signing_key)
        self.vehicle_autopilot: int | None = None
        self.resends = 0
        self.rejected = 0
        self.ignored = 0
        self._abort: Callable[[], None] | None = None
        self._ping_seq = 0
        self._pings: dict[int, float] = {}

    # -- connection ---------------------------------------------------------------------

    def connect(self) -> 'VehicleLink':
        """Open the pymavlink connection (``udpin:``, ``udpout:``, ``tcp:``, serial)."""
        cfg = self.config
        try:
            self._conn = mavutil.mavlink_connection(
                cfg.connection, baud=cfg.baud, source_system=cfg.source_system,
                source_component=cfg.source_component, retries=1, autoreconnect=False)
        except Exception as exc:  # pymavlink raises whatever the transport raises
            raise MissionConnectionError(
                f'cannot open {cfg.connection!r}: {exc}'.rstrip()) from None
        self._conn.WIRE_PROTOCOL_VERSION = '2.0'
        if self._key is not None:
            self._conn.setup_signing(
                self._key, sign_outgoing=True,
                allow_unsigned_callback=(lambda mav, msg_id: True) if cfg.accept_unsigned
                else None)
            self._conn.mav.check_signature = self._check_signature
        return self

    def close(self) -> None:
        """Close the connection (idempotent)."""
        if self._conn is not None:
            with contextlib.suppress(Exception):  # closing must not mask the real error
                self._conn.close()
            self._conn = None

    def __enter__(self) -> 'VehicleLink':
        """Open on entering the context."""
        return self.connect()

    def __exit__(self, *exc: object) -> None:
        """Close on leaving the context."""
        self.close()

    def _check_signature(self, msgbuf: bytearray, src_system: int, src_component: int) -> bool:
        """Verify the signature, then the timestamp; only a valid packet moves the stream."""
        signing = self._conn.mav.signing
        digest = hashlib.sha256(signing.secret_key + bytes(msgbuf[:-6])).digest()[:6]
        if digest != bytes(msgbuf[-6:]):
            return False
        tlow, thigh = self._conn.mav.mav_sign_unpacker.unpack(msgbuf[-12:-6])
        timestamp = tlow + (thigh << 32)
        stream = (msgbuf[-13], src_system, src_component)
        last = signing.stream_timestamps.get(stream)
        if last is not None and timestamp <= last:
            return False
        if last is None and timestamp + 6000 * 1000 < signing.timestamp:
            return False  # a new stream more than a minute in the past: a replay
        signing.stream_timestamps[stream] = timestamp
        signing.timestamp = max(signing.timestamp, timestamp)
        return True

    @property
    def rtt_ms(self) -> float | None:
        """Return the smoothed round-trip time measured so far, in milliseconds."""
        return None if self._rtt.srtt is None else self._rtt.srtt * 1000.0

    # -- receive loop -------------------------------------------------------------------

    def _send_heartbeat(self) -> None:
        self._conn.mav.heartbeat_send(MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0,
                                      MAV_STATE_ACTIVE)
        if self.config.adaptive_timeouts:
            # A PING with our heartbeat gives a round-trip sample before the first
            # operation (PX4, ArduPilot and MAVSDK answer it), so that even a lost first
            # MISSION_COUNT costs a round trip, not the full 1.5 s.
            self._ping_seq = (self._ping_seq + 1) & 0xFFFFFFFF
            self._pings[self._ping_seq] = time.monotonic()
            if len(self._pings) > 8:
                self._pings.pop(next(iter(self._pings)))
            self._conn.mav.ping_send(int(time.time() * 1e6), self._ping_seq, 0, 0)

    def _tick(self, now: float) -> None:
        if now >= self._next_heartbeat:
            self._send_heartbeat()
            self._next_heartbeat = now + self.config.heartbeat_interval
        if self._cancel is not None and self._cancel():
            if self._abort is not None:
                # Tell the vehicle, so that it returns to idle at once instead of timing out.
                self._abort()
            raise MissionCancelledError('operation cancelled')

    def _accept(self, msg: Any, now: float) -> bool:
        mtype = msg.get_type()
        if mtype == 'BAD_DATA':
            if 'signature' in str(getattr(msg, 'reason', '')).lower():
                self.rejected += 1
            return False
        cfg = self.config
        if msg.get_srcSystem() != cfg.target_system:
            self.ignored += 1
            return False
        if cfg.target_component and msg.get_srcComponent() != cfg.target_component:
            self.ignored += 1
            return False
        self._last_heard = now
        if mtype == 'HEARTBEAT':
            if msg.type != MAV_TYPE_GCS:
                self._last_heartbeat = now
                self.vehicle_autopilot = msg.autopilot
            return True
        if mtype == 'PING':
            if (msg.target_system == cfg.source_system
                    and msg.target_component == cfg.source_component):
                sent = self._pings.pop(msg.seq, None)
                if sent is not None:
                    self._rtt.add(now - sent)
            return False
        target_system = getattr(msg, 'target_system', None)
        if target_system not in (None, 0, cfg.source_system):
            self.ignored += 1
            return False
        target_component = getattr(msg, 'target_component', None)
        if target_component not in (None, 0, cfg.source_component):
            self.ignored += 1
            return False
        return True

    def _poll(self, until: float) -> Any:
        """Return the next accepted message, or None once ``until`` (monotonic) has passed."""
        conn = self._conn
        if conn is None:
            raise MissionConnectionError('connection is not open')
        while True:
            now = time.monotonic()
            self._tick(now)
            if self._last_heartbeat is not None and (
                    now - self._last_heard > self.config.heartbeat_timeout):
                raise MissionLinkLostError(
                    f'lost the vehicle: no HEARTBEAT or other message from {self._who()} '
                    f'for {self.config.heartbeat_timeout:g} s')
            try:
                msg = self._recv()
            except OSError as exc:
                raise MissionConnectionError(
                    f'link error on {self.config.connection}: {exc}') from None
            if msg is None:
                remaining = until - now
                if remaining <= 0:
                    return None
                conn.select(max(0.0, min(remaining, self._next_heartbeat - now, 0.1)))
                continue
            if self._accept(msg, now):
                return msg

    def _recv(self) -> Any:
        """
        Return the next parsed message (BAD_DATA included), or None if none is buffered.

        pymavlink parses every link as one byte stream. On UDP one datagram carries whole
        frames (MAVLink never splits a frame across datagrams), but pymavlink keeps the tail
        of a truncated or garbage frame and completes it with the next datagram: a valid
        HEARTBEAT after it is swallowed as part of a bad frame. Under a flood of garbage
        most of the vehicle's messages were lost that way (2 s without a parsed HEARTBEAT
        happened). Here, on datagram links, the frames still buffered from the last
        datagram are parsed first, and what is left of it then is dropped before the next
        datagram is read, so garbage costs only its own datagram.
        """
        conn = self._conn
        if not isinstance(conn, mavutil.mavudp):
            return conn.recv_msg()
        mav = conn.mav
        conn.pre_message()
        msg = mav.parse_char(b'') if mav.buf_len() else None
        if msg is None:
            if mav.buf_len():
                mav.buf, mav.buf_index = bytearray(), 0  # a frame cut short: never completed
                mav.expected_length = mavutil.mavlink.HEADER_LEN_V1 + 2  # pymavlink's reset
            data = conn.recv()
            if not data:
                return None
            if conn.first_byte:
                conn.auto_mavlink_version(data)
            msg = mav.parse_char(data)
        if msg is not None:
            conn.post_message(msg)
        return msg

    def _who(self) -> str:
        return f'system {self.config.target_system} component {self.config.target_component}'

    def _rejected_note(self) -> str:
        if self.rejected:
            return f' ({self.rejected} messages dropped for missing or bad signatures)'
        return ''

    def wait_heartbeat(self, timeout: float | None = None) -> Any:
        """
        Wait for the target's HEARTBEAT (sending ours at 1 Hz so that udpout peers learn us).

        Raises MissionTimeoutError after ``timeout`` (default ``heartbeat_timeout``).
        """
        timeout = self.config.heartbeat_timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        self._next_heartbeat = 0.0
        # Waiting for the vehicle is not losing it: a client whose vehicle went away must be
        # able to take it back after a restart, so link-loss detection restarts from here.
        self._last_heartbeat = None
        while True:
            msg = self._poll(deadline)
            if msg is None:
                raise MissionTimeoutError(
                    f'no HEARTBEAT from {self._who()} on {self.config.connection} within '
                    f'{timeout:g} s{self._rejected_note()}')
            if msg.get_type() == 'HEARTBEAT' and msg.type != MAV_TYPE_GCS:
                return msg

    # -- request / response ---------------------------------------------------------------

    def _request(self, send: Callable[[], None], answer: Callable[[Any], Any], timeout: float,
                 waiting_for: str, *, progressed: bool = False, measure_rtt: bool = False
                 ) -> Any:
        """
        Send, and resend on ``timeout`` (with backoff), until ``answer`` takes a message.

        ``answer(msg)`` returns None for a message that is not the answer (it may raise, e.g.
        on a NACK); the first other value is returned. After (retries + 1) timeouts without
        an answer: MissionTimeoutError '``waiting_for`` within N s (k resends)'. With
        ``measure_rtt`` the round trip is sampled only when the first send was answered
        (Karn's rule: an answer after a resend cannot be matched to its request).
        """
        send()
        sent_at: float | None = time.monotonic()
        timer = ResendTimer(self, timeout, timeout * (self.config.retries + 1))
        while True:
            msg = self._poll(timer.next_at)
            now = time.monotonic()
            if msg is None:
                if timer.expired(now):
                    raise MissionTimeoutError(
                        f'{waiting_for} within {timer.give_up:g} s ({timer.resends} resends)'
                        f'{self._rejected_note()}', progressed)
                send()
                self.resends += 1
                sent_at = None
                timer.fired(now)
                continue
            result = answer(msg)
            if result is not None:
                if measure_rtt and sent_at is not None:
                    self._rtt.add(now - sent_at)
                return result
