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
The mission bridge's ``/diagnostics`` status: the last upload, the plans, the counts.

The level is the last upload's: OK when the vehicle took it (read back identical with
``verify``), ERROR when it did not or the last check refused its path (nothing sent),
with the reason as the message. A refused plan
(another frame, no poses, NaN) turns an OK into a WARN naming the reason until the next
plan is taken, since the mission on the vehicle is then older than the newest plan. The
hardware_id is the link's connection string, read when the status is published, so that
a monitor sees which vehicle link the status is about even after it was changed.
"""

from __future__ import annotations

from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticStatus
from igwo_planner.mission.protocol import UploadResult
from igwo_planner.ros.status import NodeStatus

_COUNTS = ('plans_received', 'plans_refused', 'uploads_ok', 'uploads_failed',
           'paths_refused')


class UploadStatus(NodeStatus):
    """The bridge's one status, '<node>: mission upload', set from any thread."""

    def __init__(self, name: str, connection: Callable[[], str]) -> None:
        super().__init__(name, 'mission upload')
        self._connection = connection
        self._counts = dict.fromkeys(_COUNTS, 0)
        self._level = DiagnosticStatus.OK
        self._text = 'no upload yet'
        self._items, self._time_s, self._rtt_ms = 0, 0.0, ''
        self._refused = ''
        self._busy = False
        self._plan_points = 0
        self._map_cells = 0
        self._origin = ''          # the last upload's origin and where it came from
        self._fence_vertices = 0   # of the last fence uploaded

    def plan_received(self, points: int) -> None:
        """Count a plan taken (it clears the last refusal)."""
        with self._lock:
            self._counts['plans_received'] += 1
            self._plan_points, self._refused = points, ''

    def plan_refused(self, reason: str) -> None:
        """Count a refused plan and keep why (the previous plan stays)."""
        with self._lock:
            self._counts['plans_refused'] += 1
            self._refused = reason

    def map_received(self, cells: int) -> None:
        """Note the map the next fence will be built from."""
        with self._lock:
            self._map_cells = cells

    def fence_uploaded(self, vertices: int) -> None:
        """Note the vertex count of a fence the vehicle took."""
        with self._lock:
            self._fence_vertices = vertices

    def upload_started(self) -> None:
        """Mark an upload running ('busy')."""
        with self._lock:
            self._busy = True

    def upload_succeeded(self, result: UploadResult | None, message: str | None = None,
                         time_s: float | None = None, origin: str = '') -> None:
        """
        Set the status of an upload the vehicle took.

        `result` is the mission's (None for a fence alone); `message` and `time_s`, when
        given, cover the whole upload (fence + mission), `origin` says which origin it used.
        """
        with self._lock:
            self._counts['uploads_ok'] += 1
            self._level = DiagnosticStatus.OK
            self._text = message if message is not None else result.message
            self._items = 0 if result is None else len(result.items)
            self._time_s = time_s if time_s is not None else result.time_s
            self._rtt_ms = '' if result is None or result.rtt_ms is None else (
                f'{result.rtt_ms:.2f}')
            self._origin = origin
            self._busy = False

    def upload_failed(self, message: str, time_s: float, origin: str = '') -> None:
        """Set the status of an upload that failed after `time_s` seconds."""
        with self._lock:
            self._counts['uploads_failed'] += 1
            self._level, self._text = DiagnosticStatus.ERROR, message
            self._items, self._time_s, self._rtt_ms = 0, time_s, ''
            self._origin = origin
            self._busy = False

    def path_refused(self, message: str) -> None:
        """Count a path the last check refused (nothing was sent) and say why."""
        with self._lock:
            self._counts['paths_refused'] += 1
            self._level, self._text = DiagnosticStatus.ERROR, message
            self._busy = False

    def _current(self) -> DiagnosticStatus:
        level, text = self._level, self._text
        if self._refused and level == DiagnosticStatus.OK:
            level, text = DiagnosticStatus.WARN, f'plan refused: {self._refused}'
        values = {'busy': str(self._busy).lower(), 'plan_points': str(self._plan_points),
                  'last_items': str(self._items), 'last_time_s': f'{self._time_s:.3f}',
                  'rtt_ms': self._rtt_ms, 'last_refused': self._refused,
                  'map_cells': str(self._map_cells), 'origin': self._origin,
                  'fence_vertices': str(self._fence_vertices),
                  **{key: str(count) for key, count in self._counts.items()}}
        return self._message(level, text[:500], values, hardware_id=self._connection())


class VehicleStatus(NodeStatus):
    """
    The bridge's second status, '<node>: vehicle': telemetry, mission progress, replans.

    OK while positions come (or before any was expected); WARN when telemetry is stale
    (the TF stopped) or the vehicle was paused for want of a path; ERROR never (an upload
    failing is the other status's). The counts say how many positions were taken and
    refused by reason, how many paths the defence check refused, replans and pauses.
    """

    def __init__(self, name: str) -> None:
        super().__init__(name, 'vehicle')
        self._values: dict[str, str] = {}
        self._level, self._text = DiagnosticStatus.OK, 'no telemetry yet'

    def update(self, level: int, text: str, values: dict[str, str]) -> None:
        """Replace the status (the node composes it from its core objects)."""
        with self._lock:
            self._level, self._text, self._values = level, text, dict(values)

    def _current(self) -> DiagnosticStatus:
        return self._message(self._level, self._text[:500], self._values)
