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
MAVLink commands to the vehicle (COMMAND_LONG -> COMMAND_ACK), on a link.

The command protocol (https://mavlink.io/en/services/command.html) resends COMMAND_LONG
with an incremented ``confirmation`` until the COMMAND_ACK for that command arrives;
here the resends follow the link's timers like every request. MAV_RESULT_ACCEPTED (and
IN_PROGRESS, which promises the action) is success; any other result is a
:class:`CommandRefusedError` naming it. The bridge uses:

- ``MAV_CMD_DO_PAUSE_CONTINUE`` (193): param1 0 holds position (PX4 and ArduPilot both
  do), 1 continues the mission;
- ``MAV_CMD_SET_MESSAGE_INTERVAL`` (511): ask for a message stream at a rate.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from igwo_planner.mission.link import mavutil, MissionError, VehicleLink

MAV_CMD_DO_PAUSE_CONTINUE = 193
MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_RESULT_ACCEPTED = 0
MAV_RESULT_IN_PROGRESS = 5
MSG_ID_GLOBAL_POSITION_INT = 33


class CommandRefusedError(MissionError):
    """The vehicle answered a command with a COMMAND_ACK other than accepted."""


def result_name(code: int) -> str:
    """Return the MAV_RESULT name of a code (e.g. 4 -> 'MAV_RESULT_FAILED')."""
    entry = mavutil.mavlink.enums.get('MAV_RESULT', {}).get(int(code))
    return entry.name if entry is not None else f'MAV_RESULT {code}'


def run_command(link: VehicleLink, command: int, *params: float,
                cancel: Callable[[], bool] | None = None, copies: int = 1) -> int:
    """
    Send COMMAND_LONG ``command`` until its COMMAND_ACK; return the (accepting) result.

    ``copies`` > 1 sends the first attempt that many times at once: only for an idempotent
    command whose delay matters (see :func:`pause`). Raises CommandRefusedError for a
    refusal, MissionTimeoutError without an answer.
    """
    confirmation = 0

    def send() -> None:
        nonlocal confirmation
        for _ in range(copies if confirmation == 0 else 1):
            link.command_long(command, *params, confirmation=confirmation)
            confirmation += 1

    def answer(msg: Any) -> int | None:
        if msg.get_type() != 'COMMAND_ACK' or msg.command != command:
            return None
        if msg.result in (MAV_RESULT_ACCEPTED, MAV_RESULT_IN_PROGRESS):
            return int(msg.result)
        raise CommandRefusedError(f'the vehicle refused command {command}: '
                                  f'{result_name(msg.result)}')

    with link.exchange(cancel) as exchange:
        return exchange.request(send, answer, link.config.timeout,
                                f'no COMMAND_ACK for command {command} from {link.who()}')


def pause(link: VehicleLink, hold: bool, cancel: Callable[[], bool] | None = None) -> int:
    """
    Hold position (``hold``) or continue the mission: MAV_CMD_DO_PAUSE_CONTINUE.

    Sent twice at once: it is idempotent, and a vehicle heading for an obstacle should not
    wait a resend timeout because one datagram was lost (at 20 % loss, 1 time in 5; both
    copies, 1 in 25).
    """
    return run_command(link, MAV_CMD_DO_PAUSE_CONTINUE, 0.0 if hold else 1.0, cancel=cancel,
                       copies=2)


def request_interval(link: VehicleLink, message_id: int, rate_hz: float) -> None:
    """Ask for ``message_id`` at ``rate_hz`` (no wait: the stream itself is the answer)."""
    link.command_long(MAV_CMD_SET_MESSAGE_INTERVAL, float(message_id), 1e6 / rate_hz)
