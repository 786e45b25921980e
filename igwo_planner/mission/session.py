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
The bridge's one link to its vehicle, kept open, and what it hears on it (no rclpy).

On a companion computer the autopilot is one serial device: the uploads, the commands and
the telemetry of a bridge all go over the one :class:`~igwo_planner.mission.link.
VehicleLink` a :class:`VehicleSession` keeps. It is opened on first use and reopened
only when the link options change (or the connection failed). On it the session hears
``GLOBAL_POSITION_INT`` (checked by a :class:`~igwo_planner.mission.telemetry.
PositionFilter`), ``MISSION_CURRENT`` and ``MISSION_ITEM_REACHED`` (the
:class:`~igwo_planner.mission.progress.MissionProgress` of the mission it uploaded last;
a MISSION_CURRENT whose ``mission_state`` says complete stands for a lost last
MISSION_ITEM_REACHED), and tells the node through its callbacks, on the link's reader
thread. While the vehicle is heard but sends no position, the position stream is asked for
(``MAV_CMD_SET_MESSAGE_INTERVAL``) every ``REQUEST_PERIOD``: autopilots that stream it on
their own need nothing, the others start.
"""

from __future__ import annotations

from collections.abc import Callable
import contextlib
import threading
import time
from typing import Any

from igwo_planner.mission.command import MSG_ID_GLOBAL_POSITION_INT, request_interval
from igwo_planner.mission.link import LinkConfig, MissionError, VehicleLink
from igwo_planner.mission.progress import MissionProgress
from igwo_planner.mission.telemetry import Fix, PositionFilter

#: MISSION_CURRENT.mission_state (MAVLink 2 extension) of a mission flown to its end.
MISSION_STATE_COMPLETE = 5
#: Seconds between requests for the position stream while none comes.
REQUEST_PERIOD = 2.0


class VehicleSession:
    """
    The long-lived link of one bridge and the vehicle state heard on it.

    ``on_fix(fix)``, ``on_refused(reason, msg)`` and ``on_progress(event, progress)``
    (event 'current' or 'reached') run on the reader thread and must be quick.
    """

    def __init__(self, on_fix: Callable[[Fix], None],
                 on_refused: Callable[[str, Any], None],
                 on_progress: Callable[[str, MissionProgress], None]) -> None:
        """Keep the callbacks; nothing opens before :meth:`link`."""
        self._on_fix, self._on_refused, self._on_progress = on_fix, on_refused, on_progress
        self._lock = threading.Lock()
        self._link: VehicleLink | None = None
        self.filter: PositionFilter | None = None
        self.progress: MissionProgress | None = None
        self._requested = 0.0

    def link(self, config: LinkConfig) -> VehicleLink:
        """Return the open link for ``config``, opening (or reopening) it if needed."""
        with self._lock:
            link = self._link
            if link is not None and link.config == config and link.is_open:
                return link
            if link is not None:
                link.close()
                self._link = None
            link = VehicleLink(config).connect()  # MissionConnectionError if it cannot open
            link.subscribe(self._on_message)
            self._link = link
            return link

    @property
    def current_link(self) -> VehicleLink | None:
        """Return the link if one is open (without opening one)."""
        return self._link

    def watch_position(self, position_filter: PositionFilter) -> None:
        """Check positions with ``position_filter`` (made for the map origin in use)."""
        self.filter = position_filter

    def keep_streaming(self, rate_hz: float) -> None:
        """Ask for the position stream if the vehicle is heard but sends no fresh position."""
        link, now = self._link, time.monotonic()
        if link is None or rate_hz <= 0 or now - self._requested < REQUEST_PERIOD:
            return
        heard = link.heard_for()
        fix = None if self.filter is None else self.filter.fresh(now)
        if heard is None or heard > link.config.heartbeat_timeout or fix is not None:
            return
        self._requested = now
        # A failed link is reopened by the next upload, which says why.
        with contextlib.suppress(MissionError):
            request_interval(link, MSG_ID_GLOBAL_POSITION_INT, rate_hz)

    def _on_message(self, msg: Any) -> None:
        mtype = msg.get_type()
        if mtype == 'GLOBAL_POSITION_INT':
            position_filter = self.filter
            if position_filter is None:
                return
            fix = position_filter.take(msg.lat, msg.lon, msg.relative_alt, msg.hdg,
                                       time.monotonic())
            if isinstance(fix, Fix):
                self._on_fix(fix)
            else:
                self._on_refused(fix, msg)
            return
        progress = self.progress
        if progress is None:
            return
        if mtype == 'MISSION_CURRENT':
            if progress.on_current(int(msg.seq)):
                self._on_progress('current', progress)
            if getattr(msg, 'mission_state', 0) == MISSION_STATE_COMPLETE and (
                    progress.on_complete()):
                self._on_progress('reached', progress)
        elif mtype == 'MISSION_ITEM_REACHED' and progress.on_reached(int(msg.seq)):
            self._on_progress('reached', progress)

    def close(self) -> None:
        """Close the link (idempotent)."""
        with self._lock:
            if self._link is not None:
                self._link.close()
                self._link = None
