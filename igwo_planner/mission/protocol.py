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
The MAVLink mission protocol's transactions, ground-station side, built on a :mod:`.link`.

Upload (MISSION_COUNT, answer MISSION_REQUEST_INT / legacy MISSION_REQUEST with
MISSION_ITEM_INT, MISSION_ACK), download (MISSION_REQUEST_LIST, MISSION_COUNT,
MISSION_REQUEST_INT -> MISSION_ITEM_INT, MISSION_ACK), clear (MISSION_CLEAR_ALL) and set
current (MISSION_SET_CURRENT -> MISSION_CURRENT), following https://mavlink.io/en/services/
mission.html; the resend timing is the link's (see :mod:`igwo_planner.mission.link`).
Where this departs from, or fills gaps in, the spec:

Mission types. Upload, download and clear take a ``mission_type``: the mission (default),
the geofence or the rally points, which the spec transfers with the same messages. It is
sent in every MISSION_COUNT / MISSION_REQUEST_LIST / MISSION_REQUEST_INT / MISSION_ITEM_INT
/ MISSION_ACK / MISSION_CLEAR_ALL, and a reply of another mission type (e.g. the vehicle's
MISSION_ACK of a fence transfer during a mission upload) is ignored, so that the mission
and the fence never overwrite each other. Set current exists for the mission only.

During an upload the vehicle drives the item exchange: the spec starts a GCS timeout only
for MISSION_COUNT, and the vehicle re-requests what it did not get. The bridge resends
MISSION_COUNT until the first request, and the last item until the final MISSION_ACK. In
between it makes at most one early resend of an answered item (adaptive mode only): that
recovers a lost item within one round trip, while repeated resends would hold a vehicle
back (MAVSDK restarts its re-request timer on every item it receives, even a duplicate).
The give-up there is (retries + 1) x the *default* timeout, so that the bridge never
abandons a transfer the vehicle is still retrying at its own pace (MAVSDK re-requests
every 0.5 s, 5 times). With 20 % loss each way, the time of an upload is therefore set by
the vehicle's re-request timeout.

Requests are answered whenever they come, duplicates and out-of-order ones included. A
request for seq >= count is a protocol violation: the transfer is cancelled
(MAV_MISSION_OPERATION_CANCELLED) and the error names the seq. MAV_MISSION_INVALID_SEQUENCE
is not fatal (the spec calls out-of-sequence recoverable; ArduPilot sends it for a
duplicate); every other NACK ends the upload with its MAV_MISSION_RESULT name.

Whole-transfer attempts. A vehicle may abandon a transfer after its own retry limit and
then ignore further items. If an attempt made progress and then timed out, the transfer is
restarted from MISSION_COUNT / MISSION_REQUEST_LIST, up to ``attempts`` in total. A
read-back that differs restarts the upload too. A NACK, a protocol violation or a lost
vehicle (nothing from it, HEARTBEAT included, for ``heartbeat_timeout``) is never retried.

Lost final ACK. If every item was requested and sent but no MISSION_ACK arrives, the
result is decided by the read-back: identical means the vehicle took the mission. Without
verify, that is an error. A mission is reported uploaded only when it was acknowledged (or,
in that case, read back) and, with verify on, read back identical.
"""

from collections.abc import Callable, Iterator, Sequence
import contextlib
from dataclasses import dataclass, field
from functools import partial
import logging
import time
from typing import Any

from igwo_planner.mission.items import (
    compare_missions, item_from_message, MAV_MISSION_TYPE_MISSION, MISSION_TYPE_NAMES,
    MissionItem, validate_items)
from igwo_planner.mission.link import (
    Exchange, LinkConfig, mavutil, MissionCancelledError, MissionConnectionError,
    MissionError, MissionLinkLostError, MissionTimeoutError, parse_signing_key, ResendTimer,
    VehicleLink)

# The link's names are part of this module's interface: callers import one module.
__all__ = [
    'LinkConfig',
    'MissionCancelledError',
    'MissionClient',
    'MissionConnectionError',
    'MissionError',
    'MissionLinkLostError',
    'MissionProtocolError',
    'MissionRejectedError',
    'MissionTimeoutError',
    'MissionVerifyError',
    'UploadResult',
    'VehicleLink',
    'mavutil',
    'parse_signing_key',
    'result_name',
    'validate_items',
]

LOG = logging.getLogger('igwo_planner.mission')

MAV_MISSION_ACCEPTED = 0
MAV_MISSION_INVALID_SEQUENCE = 13
MAV_MISSION_OPERATION_CANCELLED = 15
_AUTOPILOT_NAMES = {3: 'ardupilot', 12: 'px4'}  # MAV_AUTOPILOT_ARDUPILOTMEGA, MAV_AUTOPILOT_PX4

Progress = Callable[[str, int, int], None]


class MissionRejectedError(MissionError):
    """The vehicle answered with a MISSION_ACK error (NACK); ``result_name`` says which."""

    def __init__(self, message: str, result: int, result_name: str) -> None:
        """Keep the MAV_MISSION_RESULT code and name."""
        super().__init__(message)
        self.result = result
        self.result_name = result_name


class MissionProtocolError(MissionError):
    """The vehicle broke the protocol (e.g. requested a seq outside the mission)."""


class MissionVerifyError(MissionError):
    """The mission read back differs from the one uploaded; ``differences`` lists how."""

    def __init__(self, message: str, differences: list[str]) -> None:
        """Keep the differences."""
        super().__init__(message)
        self.differences = differences


def result_name(code: int) -> str:
    """Return the MAV_MISSION_RESULT name of a code (e.g. 4 -> 'MAV_MISSION_NO_SPACE')."""
    entry = mavutil.mavlink.enums.get('MAV_MISSION_RESULT', {}).get(int(code))
    return entry.name if entry is not None else f'MAV_MISSION_RESULT {code}'


@dataclass
class UploadResult:
    """What an accepted upload did."""

    items: list[MissionItem]
    verified: bool
    attempts: int
    ack_lost: bool
    time_s: float
    upload_s: float
    verify_s: float
    resends: int
    rtt_ms: float | None
    opaque_id: int = 0
    notes: list[str] = field(default_factory=list)
    mission_type: int = MAV_MISSION_TYPE_MISSION

    @property
    def message(self) -> str:
        """One line for logs, CLI and the ROS service answer."""
        state = 'accepted and read back identical' if self.verified else (
            'accepted (not verified)')
        extra = f', {self.attempts} attempts' if self.attempts > 1 else ''
        return (f'{MISSION_TYPE_NAMES[self.mission_type]} of {len(self.items)} items {state} '
                f'in {self.time_s:.3f} s ({self.resends} resends{extra})')


class MissionClient:
    """
    The mission transactions on a link: upload, download, clear, set current.

    Built on a :class:`~igwo_planner.mission.link.VehicleLink` (shared: the caller keeps
    it open) or on a LinkConfig (then the client opens its own link as a context manager:
    ``with MissionClient(LinkConfig('udpout:127.0.0.1:14540')) as client:
    client.wait_heartbeat(); client.upload(items)``). Each operation is one exchange of
    the link, so operations of several clients on one link run one after the other.
    ``cancel`` is polled while waiting; True aborts the operation.
    """

    def __init__(self, link: VehicleLink | LinkConfig,
                 cancel: Callable[[], bool] | None = None) -> None:
        """Validate the options; a link of its own opens on :meth:`connect` / ``with``."""
        self._owns = not isinstance(link, VehicleLink)
        self.link = VehicleLink(link) if self._owns else link
        self.config = self.link.config
        self._cancel = cancel
        self._mission_type = MAV_MISSION_TYPE_MISSION  # of the running operation
        self._exchange: Exchange | None = None

    def connect(self) -> 'MissionClient':
        """Open the client's own link (nothing to do on a shared one)."""
        if self._owns:
            self.link.connect()
        return self

    def close(self) -> None:
        """Close the client's own link (a shared one stays open)."""
        if self._owns:
            self.link.close()

    def __enter__(self) -> 'MissionClient':
        """Open on entering the context."""
        return self.connect()

    def __exit__(self, *exc: object) -> None:
        """Close on leaving the context."""
        self.close()

    def wait_heartbeat(self, timeout: float | None = None) -> Any:
        """Wait until the vehicle is heard (see :meth:`VehicleLink.wait_heartbeat`)."""
        return self.link.wait_heartbeat(timeout)

    @property
    def rejected(self) -> int:
        """Count the messages the link dropped for missing or bad signatures."""
        return self.link.rejected

    @property
    def ignored(self) -> int:
        """Count the messages of other ids or types that the link or the operations dropped."""
        return self.link.ignored

    def _accepts(self, msg: Any) -> bool:
        """Whether a reply belongs to the running operation's mission type."""
        return getattr(msg, 'mission_type', self._mission_type) == self._mission_type

    @contextlib.contextmanager
    def _operation(self, mission_type: int = MAV_MISSION_TYPE_MISSION) -> Iterator[None]:
        """Run one operation on ``mission_type``, as one exchange of the link."""
        if mission_type not in MISSION_TYPE_NAMES:
            raise ValueError(f'mission_type must be one of {sorted(MISSION_TYPE_NAMES)} '
                             f'({", ".join(MISSION_TYPE_NAMES.values())}), got {mission_type}')
        with self.link.exchange(self._cancel, self._accepts) as exchange:
            self._mission_type, self._exchange = mission_type, exchange
            try:
                yield
            finally:
                self._mission_type, self._exchange = MAV_MISSION_TYPE_MISSION, None

    def _request(self, *args: Any, **kwargs: Any) -> Any:
        assert self._exchange is not None, 'a request outside an operation'
        return self._exchange.request(*args, **kwargs)

    def _poll(self, until: float) -> Any:
        assert self._exchange is not None, 'a poll outside an operation'
        return self._exchange.poll(until)

    @contextlib.contextmanager
    def _transfer(self) -> Iterator[None]:
        """Within a transfer, a cancel tells the vehicle MAV_MISSION_OPERATION_CANCELLED."""
        assert self._exchange is not None, 'a transfer outside an operation'
        self._exchange.abort = partial(self._send_ack, MAV_MISSION_OPERATION_CANCELLED)
        try:
            yield
        finally:
            self._exchange.abort = None

    # -- sending --------------------------------------------------------------------------

    def _send(self, message: str, *fields: Any) -> None:
        """Send ``message`` to the target with ``fields`` (the target ids go first)."""
        cfg = self.config
        self.link.send(message, cfg.target_system, cfg.target_component, *fields)

    def _send_item(self, item: MissionItem) -> None:
        self._send('mission_item_int', item.seq, item.frame, item.command, item.current,
                   item.autocontinue, item.param1, item.param2, item.param3, item.param4,
                   item.x, item.y, item.z, self._mission_type)

    def _send_ack(self, result: int) -> None:
        self._send('mission_ack', result, self._mission_type)

    def _nack(self, msg: Any, stage: str) -> MissionRejectedError:
        name = result_name(msg.type)
        return MissionRejectedError(f'{stage} rejected by the vehicle: {name}', msg.type, name)

    @staticmethod
    def _with_attempts(exc: MissionError, attempts: int, what: str = 'attempts'
                       ) -> MissionError:
        if attempts > 1:
            exc.args = (f'{exc.args[0]} (after {attempts} {what})',)
        return exc

    # -- upload -------------------------------------------------------------------------

    def upload(self, items: Sequence[MissionItem], verify: bool = True,
               autopilot: str = 'px4', progress: Progress | None = None,
               mission_type: int = MAV_MISSION_TYPE_MISSION) -> UploadResult:
        """
        Upload a mission and (by default) verify it by download; raise MissionError if not.

        ``progress(stage, done, total)`` is called with stage 'upload' or 'verify'.
        ``autopilot`` selects how the read-back is compared (see ``compare_missions``).
        ``mission_type`` uploads a fence or rally points instead (every item must carry it).
        """
        items = validate_items(items, mission_type)
        with self._operation(mission_type):
            return self._upload(items, verify, autopilot, progress)

    def _upload(self, items: list[MissionItem], verify: bool, autopilot: str,
                progress: Progress | None) -> UploadResult:
        """Run the upload's attempts (see the module docstring) for :meth:`upload`."""
        started = time.monotonic()
        upload_s = verify_s = 0.0
        notes: list[str] = []
        stack = _AUTOPILOT_NAMES.get(self.link.vehicle_autopilot)
        if stack is not None and stack != autopilot:
            note = (f'the vehicle reports a {stack} autopilot but the mission is made for '
                    f"'{autopilot}'")
            LOG.warning(note)
            notes.append(note)
        last_error: MissionError | None = None
        resends_before = self.link.resends

        def result(attempt: int, verified: bool, ack_lost: bool, opaque_id: int
                   ) -> UploadResult:
            return UploadResult(items, verified, attempt, ack_lost, time.monotonic() - started,
                                upload_s, verify_s, self.link.resends - resends_before,
                                self.link.rtt_ms, opaque_id, notes, self._mission_type)

        for attempt in range(1, self.config.attempts + 1):
            t0 = time.monotonic()
            try:
                with self._transfer():
                    acked, opaque_id = _Upload(self, items, progress, verify).run()
            except MissionTimeoutError as exc:
                upload_s += time.monotonic() - t0
                if not exc.progressed or attempt == self.config.attempts:
                    raise self._with_attempts(exc, attempt) from None
                LOG.warning('attempt %d: %s; restarting the upload', attempt, exc)
                notes.append(f'attempt {attempt}: {exc}')
                last_error = exc
                continue
            upload_s += time.monotonic() - t0
            if not acked and not verify:
                raise MissionTimeoutError(
                    f'no MISSION_ACK after the last of {len(items)} items and verify is off, '
                    'so acceptance is unknown')
            if not verify:
                return result(attempt, False, False, opaque_id)
            t1 = time.monotonic()
            try:
                received = self._download(progress, stage='verify')
            except MissionTimeoutError as exc:
                verify_s += time.monotonic() - t1
                raise self._with_attempts(
                    MissionTimeoutError(f'verify: {exc}', exc.progressed), attempt,
                    'upload attempts') from None
            verify_s += time.monotonic() - t1
            diffs = compare_missions(items, received, autopilot)
            if not diffs:
                if not acked:
                    notes.append('MISSION_ACK lost; the read-back shows the mission was taken')
                return result(attempt, True, not acked, opaque_id)
            if not acked:
                last_error = MissionTimeoutError(
                    f'no MISSION_ACK after the last of {len(items)} items, and the mission '
                    f'read back differs: {"; ".join(diffs[:3])}', True)
            else:
                last_error = MissionVerifyError(
                    f'read-back differs from the upload: {"; ".join(diffs[:3])}', diffs)
            LOG.warning('attempt %d: %s', attempt, last_error)
            notes.append(f'attempt {attempt}: {last_error}')
        assert last_error is not None
        raise self._with_attempts(last_error, self.config.attempts)

    # -- download -------------------------------------------------------------------------

    def download(self, progress: Progress | None = None,
                 mission_type: int = MAV_MISSION_TYPE_MISSION) -> list[MissionItem]:
        """Download the vehicle's mission, or its fence / rally points (stage 'download')."""
        with self._operation(mission_type):
            return self._download(progress, stage='download')

    def _download(self, progress: Progress | None, stage: str) -> list[MissionItem]:
        for attempt in range(1, self.config.attempts + 1):
            try:
                with self._transfer():
                    return self._download_once(progress, stage)
            except MissionTimeoutError as exc:
                if not exc.progressed or attempt == self.config.attempts:
                    raise self._with_attempts(exc, attempt, 'download attempts') from None
                LOG.warning('%s attempt %d: %s; restarting the download', stage, attempt, exc)
        raise AssertionError('unreachable')

    def _download_once(self, progress: Progress | None, stage: str) -> list[MissionItem]:
        cfg = self.config

        def request_list() -> None:
            self._send('mission_request_list', self._mission_type)

        def request(seq: int) -> None:
            self._send('mission_request_int', seq, self._mission_type)

        def count_of(msg: Any) -> int | None:
            if msg.get_type() == 'MISSION_COUNT':
                return int(msg.count)
            if msg.get_type() == 'MISSION_ACK' and msg.type != MAV_MISSION_ACCEPTED:
                raise self._nack(msg, 'download')
            return None

        def item_of(seq: int, msg: Any) -> MissionItem | None:
            mtype = msg.get_type()
            if mtype in ('MISSION_ITEM_INT', 'MISSION_ITEM') and int(msg.seq) == seq:
                return item_from_message(msg)
            if mtype == 'MISSION_ACK' and msg.type != MAV_MISSION_ACCEPTED:
                raise self._nack(msg, 'download')
            return None

        count = self._request(
            request_list, count_of, cfg.timeout,
            'download timed out: no MISSION_COUNT for MISSION_REQUEST_LIST', measure_rtt=True)
        items: list[MissionItem] = []
        if progress:
            progress(stage, 0, count)
        for seq in range(count):
            items.append(self._request(
                partial(request, seq), partial(item_of, seq), cfg.item_timeout,
                f'download timed out: no item {seq} of {count}', progressed=True,
                measure_rtt=True))
            if progress:
                progress(stage, seq + 1, count)
        self._send_ack(MAV_MISSION_ACCEPTED)
        return items

    # -- clear, set current -------------------------------------------------------------

    def clear(self, mission_type: int = MAV_MISSION_TYPE_MISSION) -> None:
        """Delete the vehicle's mission, or fence / rally points (MISSION_CLEAR_ALL, ACK)."""
        cfg = self.config

        def send() -> None:
            self._send('mission_clear_all', self._mission_type)

        def accepted(msg: Any) -> bool | None:
            if msg.get_type() != 'MISSION_ACK':
                return None
            if msg.type == MAV_MISSION_ACCEPTED:
                return True
            raise self._nack(msg, 'clear')

        with self._operation(mission_type):
            self._request(send, accepted, cfg.timeout, 'clear timed out: no MISSION_ACK')

    def set_current(self, seq: int) -> None:
        """Make ``seq`` the current item (MISSION_SET_CURRENT, wait for MISSION_CURRENT)."""
        cfg = self.config

        def send() -> None:
            self._send('mission_set_current', int(seq))

        def current(msg: Any) -> bool | None:
            if msg.get_type() == 'MISSION_CURRENT' and int(msg.seq) == int(seq):
                return True
            return None

        with self._operation():
            self._request(send, current, cfg.timeout,
                          f'set current timed out: no MISSION_CURRENT with seq {seq}')


class _Upload:
    """
    One transfer of an upload; :meth:`run` returns (acknowledged, opaque_id).

    Phases: MISSION_COUNT until the first request (resent with backoff); items, where the
    vehicle drives and at most one early resend of the answered item is made (a vehicle
    such as MAVSDK restarts its own re-request timer on every item it receives, so repeated
    resends would hold its re-request back); the final ACK, where resending the last item
    is always what the vehicle needs. Without progress for (retries + 1) default timeouts
    the attempt ends; after the last item, with ``verify``, already after (retries + 1)
    item timeouts, leaving it to the read-back whether the vehicle took it (MAVSDK ignores
    a repeated last item once it has acknowledged): ``run`` then returns (False, 0).
    """

    def __init__(self, client: MissionClient, items: list[MissionItem],
                 progress: Progress | None, verify: bool) -> None:
        cfg = client.config
        self.client, self.items, self.progress = client, items, progress
        self.count = len(items)
        self.give_up = cfg.timeout * (cfg.retries + 1)
        self.ack_give_up = cfg.item_timeout * (cfg.retries + 1) if verify else self.give_up
        self.early = 1 if cfg.adaptive_timeouts else 0
        self.highest = -1              # the highest seq requested so far
        self.last_sent: int | None = None
        self.early_acks = 0            # ACCEPTED before every item was requested
        self.timer = ResendTimer(client.link, cfg.timeout, self.give_up)

    def run(self) -> tuple[bool, int]:
        """Send MISSION_COUNT and answer the vehicle until it acknowledges or goes quiet."""
        self._send_count()
        self.timer.sent(time.monotonic())
        self._report(0)
        while True:
            msg = self.client._poll(self.timer.next_at)
            now = time.monotonic()
            if msg is None:
                if self._quiet(now):
                    return False, 0
                continue
            mtype = msg.get_type()
            if mtype in ('MISSION_REQUEST_INT', 'MISSION_REQUEST'):
                self._on_request(int(msg.seq), now)
            elif mtype == 'MISSION_ACK':
                if msg.type == MAV_MISSION_ACCEPTED:
                    if self.count == 0 or self.highest == self.count - 1:
                        self._report(self.count)
                        return True, int(getattr(msg, 'opaque_id', 0) or 0)
                    self.early_acks += 1
                elif msg.type != MAV_MISSION_INVALID_SEQUENCE:
                    raise self.client._nack(msg, 'upload')

    def _report(self, done: int) -> None:
        if self.progress:
            self.progress('upload', done, self.count)

    def _send_count(self) -> None:
        self.client._send('mission_count', self.count, self.client._mission_type)

    def _quiet(self, now: float) -> bool:
        """
        Resend on schedule; return True when every item went out and no ACK came in time.

        Raises MissionTimeoutError when the vehicle stopped asking before the last item.
        """
        timer = self.timer
        if timer.quiet(now, self._resend):
            if self.count and self.highest == self.count - 1:
                return True
            what = ('no MISSION_REQUEST for MISSION_COUNT' if self.highest < 0 else
                    f'vehicle stopped requesting items after seq {self.highest} of '
                    f'{self.count}')
            if self.early_acks:
                what += f' (it sent {self.early_acks} early MISSION_ACK ACCEPTED)'
            raise MissionTimeoutError(
                f'upload timed out: {what} within {timer.give_up:g} s'
                f'{self.client.link.rejected_note()}', self.highest >= 0)
        return False

    def _resend(self) -> None:
        """Resend what the vehicle has not answered: MISSION_COUNT or the last item."""
        if self.last_sent is None:
            self._send_count()
        else:
            self.client._send_item(self.items[self.last_sent])

    def _on_request(self, seq: int, now: float) -> None:
        """Answer a request for item ``seq`` (duplicates and out-of-order ones included)."""
        client, cfg, timer = self.client, self.client.config, self.timer
        if seq >= self.count:
            client._send_ack(MAV_MISSION_OPERATION_CANCELLED)
            raise MissionProtocolError(
                f'vehicle requested item seq {seq} of a {self.count}-item '
                f'{MISSION_TYPE_NAMES[client._mission_type]}; upload cancelled')
        expected = 0 if self.last_sent is None else self.last_sent + 1
        if seq == expected:
            timer.answered(now)
        if seq > self.highest:
            self.highest = seq
            timer.progress(now)
            self._report(seq)
        client._send_item(self.items[seq])
        resent = seq == self.last_sent
        self.last_sent = seq
        if seq == self.count - 1:
            timer.base, timer.give_up, timer.max_resends = cfg.timeout, self.ack_give_up, None
        else:
            timer.base, timer.give_up, timer.max_resends = (
                cfg.item_timeout, self.give_up, self.early)
        timer.sent(now, sample=not resent)
