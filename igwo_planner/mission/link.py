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

One :class:`VehicleLink` owns the one connection to a vehicle for as long as it is open:
on a companion computer the autopilot is a serial device that can be opened only once, so
telemetry, mission transactions and commands must share it. The link's reader thread is
the only reader of the connection: it sends our HEARTBEAT (and a PING) every
``heartbeat_interval``, filters and checks what arrives, and hands every accepted message
to each subscriber (:meth:`VehicleLink.subscribe`: telemetry, say) and to the one running
:class:`Exchange` (a request/response transaction: a mission upload, a command). Exchanges
run one at a time (a second one waits for the first); subscribers see every message,
whatever the exchange takes. Sends from any thread are serialised. The mission
transactions of :mod:`igwo_planner.mission.protocol` are built on a link, not on a
subclass of it.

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
gives it. :class:`ResendTimer` is the one place that schedules resends and takes
round-trip samples.

Filtering. Only messages from (``target_system``, ``target_component``) addressed to this
component (or broadcast) are considered; anything else, e.g. another vehicle on the same
link, is ignored. A vehicle that sends nothing, HEARTBEAT included, for
``heartbeat_timeout`` is lost (:class:`MissionLinkLostError`), never waited for forever.
Messages that arrive while no exchange runs are not kept for the next one: a stale
MISSION_ACK of an abandoned transfer cannot answer a later one.

Signing. With ``signing_key`` (32 bytes as 64 hex digits) every outgoing message is signed
and incoming unsigned or wrongly signed ones are dropped unless ``accept_unsigned`` (then,
as in pymavlink, both are let through). pymavlink's own check stores a stream's timestamp
before checking the signature, so one forged packet with a future timestamp would make the
genuine stream look like a replay; the check here verifies the signature first.
"""

from collections import Counter
from collections.abc import Callable, Iterator
import contextlib
from dataclasses import dataclass
import hashlib
import logging
import math
import os
import queue
import threading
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
LOG = logging.getLogger('igwo_planner.mission')
#: The longest a waiting thread sleeps between checks of cancel and link loss, s.
CHECK_PERIOD = 0.05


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
    Resend schedule, give-up deadline and round-trip sample of one wait.

    ``start`` is the last progress; ``resends`` counts resends since the last send, at most
    ``max_resends`` (None: unlimited until the give-up deadline). A send made with
    ``sample`` is timed until :meth:`answered`; a resend voids the sample (Karn's rule: an
    answer after a resend cannot be matched to its request).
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

    def sent(self, now: float, sample: bool = True) -> None:
        self.resends = 0
        self.sent_at = now if sample else None
        self._schedule(now)

    def answered(self, now: float) -> None:
        """Take the round trip of the last send as a sample, unless it was resent."""
        if self.sent_at is not None:
            self.link._rtt.add(now - self.sent_at)
            self.sent_at = None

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

    def quiet(self, now: float, resend: Callable[[], None]) -> bool:
        """
        After a wait without an answer: True once given up, else resend if it is time.

        A resend is counted on the link and voids the round-trip sample.
        """
        if self.expired(now):
            return True
        if now >= self.next_at:
            resend()
            self.link.resends += 1
            self.sent_at = None
            self.resends += 1
            self._schedule(now)
        return False


class Exchange:
    """
    The one running request/response transaction on a link: its inbox and its waits.

    Made by :meth:`VehicleLink.exchange`. ``accept`` narrows what reaches the inbox (e.g.
    one mission type); ``cancel`` is polled while waiting and True aborts the exchange
    (:class:`MissionCancelledError`) after calling ``abort``, which a transaction sets to
    tell the vehicle.
    """

    def __init__(self, link: 'VehicleLink', cancel: Callable[[], bool] | None,
                 accept: Callable[[Any], bool] | None) -> None:
        self.link = link
        self._cancel, self._accept = cancel, accept
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        self.abort: Callable[[], None] | None = None

    def deliver(self, msg: Any) -> None:
        """Take one message from the reader thread (those ``accept`` refuses are counted)."""
        if self._accept is not None and not self._accept(msg):
            self.link.ignored += 1
            return
        self._inbox.put(msg)

    def poll(self, until: float) -> Any:
        """Return the next message, or None once ``until`` (monotonic) has passed."""
        link = self.link
        while True:
            if self._cancel is not None and self._cancel():
                if self.abort is not None:
                    # Tell the vehicle, so that it returns to idle at once, not on a timeout.
                    self.abort()
                raise MissionCancelledError('operation cancelled')
            link.check()
            now = time.monotonic()
            try:
                return self._inbox.get(timeout=max(0.0, min(until - now, CHECK_PERIOD)))
            except queue.Empty:
                if time.monotonic() >= until:
                    return None

    def request(self, send: Callable[[], None], answer: Callable[[Any], Any], timeout: float,
                waiting_for: str, *, progressed: bool = False, measure_rtt: bool = False
                ) -> Any:
        """
        Send, and resend on ``timeout`` (with backoff), until ``answer`` takes a message.

        ``answer(msg)`` returns None for a message that is not the answer (it may raise, e.g.
        on a NACK); the first other value is returned. After (retries + 1) timeouts without
        an answer: MissionTimeoutError '``waiting_for`` within N s (k resends)'. With
        ``measure_rtt`` the round trip is sampled when the first send was answered.
        """
        link = self.link
        send()
        timer = ResendTimer(link, timeout, timeout * (link.config.retries + 1))
        while True:
            msg = self.poll(timer.next_at)
            now = time.monotonic()
            if msg is None:
                if timer.quiet(now, send):
                    raise MissionTimeoutError(
                        f'{waiting_for} within {timer.give_up:g} s ({timer.resends} resends)'
                        f'{link.rejected_note()}', progressed)
                continue
            result = answer(msg)
            if result is not None:
                if measure_rtt:
                    timer.answered(now)
                return result


class VehicleLink:
    """
    The long-lived ground-station endpoint on the one connection to one vehicle.

    Use as a context manager: ``with VehicleLink(LinkConfig('udpout:127.0.0.1:14540')) as
    link: link.wait_heartbeat()``; :meth:`connect` starts the reader thread, :meth:`close`
    stops it. Thread-safe: any thread may send, subscribe or run an exchange.
    """

    def __init__(self, config: LinkConfig) -> None:
        """Validate the options; the connection opens on :meth:`connect` / ``with``."""
        config.validate()
        self.config = config
        self._conn: Any = None
        self._rtt = _Rtt()
        self._key = parse_signing_key(config.signing_key)
        self._send_lock = threading.Lock()
        self._exchange_lock = threading.Lock()
        self._state = threading.Condition()  # guards the fields up to _exchange
        self._last_heartbeat: float | None = None
        self._last_heard = 0.0
        self._heartbeat: Any = None
        self._error: MissionError | None = None
        self._subscribers: list[Callable[[Any], None]] = []
        self._exchange: Exchange | None = None
        self._stop = threading.Event()
        self._reader: threading.Thread | None = None
        self.vehicle_autopilot: int | None = None
        self.resends = 0
        self.rejected = 0
        self.ignored = 0
        self.foreign: Counter[str] = Counter()  # by type: from another system or component
        self._ping_seq = 0
        self._pings: dict[int, float] = {}

    # -- connection ---------------------------------------------------------------------

    def connect(self) -> 'VehicleLink':
        """Open the connection (``udpin:``, ``udpout:``, ``tcp:``, serial), start reading."""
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
        self._stop.clear()
        self._reader = threading.Thread(target=self._read, name='mavlink-reader', daemon=True)
        self._reader.start()
        return self

    @property
    def is_open(self) -> bool:
        """Whether the connection is open and its reader runs."""
        return self._conn is not None and self._error is None

    def close(self) -> None:
        """Stop the reader and close the connection (idempotent)."""
        self._stop.set()
        reader, self._reader = self._reader, None
        if reader is not None and reader is not threading.current_thread():
            reader.join(timeout=2.0)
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
        with self._send_lock:  # signing.timestamp is also advanced by every send
            signing.timestamp = max(signing.timestamp, timestamp)
        return True

    @property
    def rtt_ms(self) -> float | None:
        """Return the smoothed round-trip time measured so far, in milliseconds."""
        return None if self._rtt.srtt is None else self._rtt.srtt * 1000.0

    # -- sending ------------------------------------------------------------------------

    def send(self, message: str, *fields: Any) -> None:
        """Send one message by its pymavlink name ('mission_count': mav.mission_count_send)."""
        with self._send_lock:
            conn = self._conn
            if conn is None:
                raise MissionConnectionError('connection is not open')
            try:
                getattr(conn.mav, f'{message}_send')(*fields)
            except OSError as exc:
                raise MissionConnectionError(
                    f'link error on {self.config.connection}: {exc}') from None

    def command_long(self, command: int, *params: float, confirmation: int = 0) -> None:
        """Send COMMAND_LONG ``command`` to the target with up to seven params (rest 0)."""
        cfg = self.config
        values = [float(p) for p in params] + [0.0] * (7 - len(params))
        self.send('command_long', cfg.target_system, cfg.target_component, command,
                  min(confirmation, 255), *values)

    def _send_heartbeat(self) -> None:
        self.send('heartbeat', MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE)
        if self.config.adaptive_timeouts:
            # A PING with our heartbeat gives a round-trip sample before the first
            # operation (PX4, ArduPilot and MAVSDK answer it), so that even a lost first
            # MISSION_COUNT costs a round trip, not the full 1.5 s.
            self._ping_seq = (self._ping_seq + 1) & 0xFFFFFFFF
            self._pings[self._ping_seq] = time.monotonic()
            if len(self._pings) > 8:
                self._pings.pop(next(iter(self._pings)))
            self.send('ping', int(time.time() * 1e6), self._ping_seq, 0, 0)

    # -- subscribers and exchanges ------------------------------------------------------

    def subscribe(self, callback: Callable[[Any], None]) -> Callable[[], None]:
        """
        Call ``callback(msg)`` on the reader thread for every accepted message.

        Returns the function that unsubscribes it. The callback must be quick (it holds
        up the reader); an exception it raises is logged, and it stays subscribed.
        """
        with self._state:
            self._subscribers = [*self._subscribers, callback]

        def unsubscribe() -> None:
            with self._state:
                self._subscribers = [s for s in self._subscribers if s is not callback]
        return unsubscribe

    @contextlib.contextmanager
    def exchange(self, cancel: Callable[[], bool] | None = None,
                 accept: Callable[[Any], bool] | None = None) -> Iterator[Exchange]:
        """Run one transaction: wait for the running one to end, then own the inbox."""
        with self._exchange_lock:
            exchange = Exchange(self, cancel, accept)
            with self._state:
                self._exchange = exchange
            try:
                yield exchange
            finally:
                with self._state:
                    self._exchange = None

    def check(self) -> None:
        """Raise if the connection failed, is closed, or the vehicle was lost."""
        if self._error is not None:
            raise self._error
        if self._conn is None:
            raise MissionConnectionError('connection is not open')
        last_heartbeat, last_heard = self._last_heartbeat, self._last_heard
        if last_heartbeat is not None and (
                time.monotonic() - last_heard > self.config.heartbeat_timeout):
            raise MissionLinkLostError(
                f'lost the vehicle: no HEARTBEAT or other message from {self.who()} '
                f'for {self.config.heartbeat_timeout:g} s')

    def heard_for(self) -> float | None:
        """Seconds since the vehicle was last heard, None if its HEARTBEAT never came."""
        if self._last_heartbeat is None:
            return None
        return time.monotonic() - self._last_heard

    def wait_heartbeat(self, timeout: float | None = None,
                       cancel: Callable[[], bool] | None = None) -> Any:
        """
        Return the vehicle's latest HEARTBEAT once it is there (heard within the timeout).

        On a fresh link that is its first HEARTBEAT (ours go out at ``heartbeat_interval``
        so that udpout peers learn us); on a link that hears it, at once. Raises
        MissionTimeoutError after ``timeout`` (default ``heartbeat_timeout``), and
        MissionCancelledError once ``cancel`` returns True.
        """
        timeout = self.config.heartbeat_timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        with self._state:
            while True:
                if self._error is not None:
                    raise self._error
                if cancel is not None and cancel():
                    raise MissionCancelledError('operation cancelled')
                heard = self.heard_for()
                if heard is not None and heard <= self.config.heartbeat_timeout:
                    return self._heartbeat
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise MissionTimeoutError(
                        f'no HEARTBEAT from {self.who()} on {self.config.connection} within '
                        f'{timeout:g} s{self.rejected_note()}')
                self._state.wait(min(remaining, CHECK_PERIOD))

    # -- reader thread --------------------------------------------------------------------

    def _read(self) -> None:
        """Read, filter and hand out messages; send our heartbeat on time; until closed."""
        conn = self._conn
        next_heartbeat = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            try:
                if now >= next_heartbeat:
                    self._send_heartbeat()
                    next_heartbeat = now + self.config.heartbeat_interval
                msg = self._recv()
                if msg is None:
                    conn.select(max(0.0, min(next_heartbeat - now, CHECK_PERIOD)))
                    continue
            except (OSError, MissionConnectionError) as exc:
                if self._stop.is_set():
                    return
                with self._state:
                    self._error = MissionConnectionError(
                        f'link error on {self.config.connection}: {exc}')
                    self._state.notify_all()
                return
            if self._accept(msg, time.monotonic()):
                self._dispatch(msg)

    def _dispatch(self, msg: Any) -> None:
        with self._state:
            subscribers, exchange = self._subscribers, self._exchange
            if msg.get_type() == 'HEARTBEAT':
                self._state.notify_all()
        for callback in subscribers:
            try:
                callback(msg)
            except Exception:  # a subscriber's bug must not stop the link
                LOG.exception('link subscriber failed on %s', msg.get_type())
        if exchange is not None:
            exchange.deliver(msg)

    def _accept(self, msg: Any, now: float) -> bool:
        mtype = msg.get_type()
        if mtype == 'BAD_DATA':
            if 'signature' in str(getattr(msg, 'reason', '')).lower():
                self.rejected += 1
            return False
        cfg = self.config
        if msg.get_srcSystem() != cfg.target_system or (
                cfg.target_component and msg.get_srcComponent() != cfg.target_component):
            self.ignored += 1
            self.foreign[mtype] += 1
            return False
        self._last_heard = now
        if mtype == 'HEARTBEAT':
            if msg.type != MAV_TYPE_GCS:
                self._last_heartbeat = now
                self._heartbeat = msg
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

    def who(self) -> str:
        """Name the target for messages: 'system 1 component 1'."""
        return f'system {self.config.target_system} component {self.config.target_component}'

    def rejected_note(self) -> str:
        """Say how many messages were dropped for their signatures ('' if none)."""
        if self.rejected:
            return f' ({self.rejected} messages dropped for missing or bad signatures)'
        return ''


@contextlib.contextmanager
def opened(link: 'VehicleLink | LinkConfig', cancel: Callable[[], bool] | None = None
           ) -> Iterator['VehicleLink']:
    """
    Yield an open link: ``link`` itself, or a fresh one for a LinkConfig, closed after.

    What the one-shot helpers (``fetch_origin``, ``upload``) take, so that the CLI opens
    a connection per command while the bridge reuses its one link. Either way the
    vehicle's HEARTBEAT is waited for (``cancel`` as in :meth:`VehicleLink.wait_heartbeat`).
    """
    if isinstance(link, VehicleLink):
        link.wait_heartbeat(cancel=cancel)
        yield link
        return
    with VehicleLink(link) as fresh:
        fresh.wait_heartbeat(cancel=cancel)
        yield fresh
