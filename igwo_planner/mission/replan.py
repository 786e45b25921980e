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
When the bridge replans a flying mission, pauses the vehicle, or leaves it alone.

The rules (issue: the UAV closed loop), as a state machine with no I/O: the node tells it
what happened (a mission went up, a map arrived and whether it blocks the route, a plan
or an upload ended) and does what it answers (:data:`NOTHING`, :data:`PLAN`,
:data:`UPLOAD`, :data:`PAUSE`).

- ``idle``: no mission of ours is being flown (none uploaded, or its last item reached).
  Maps change nothing.
- ``flying``: a map that leaves the remaining route valid changes nothing; one that
  blocks it starts a plan from the vehicle to the mission's last waypoint (``planning``).
- ``planning``: every map restarts the plan (the running one may be on the older map),
  so the route that goes up is planned on the newest map. A path that is valid on the
  newest map goes up (``uploading``). A path the planner found on an older map than the
  bridge's newest is planned again, at most ``stale_retries`` times in a row. No path:
  the vehicle is paused (``pause_on_no_path``) and the bridge waits for a map that opens
  one (``no_path``).
- ``uploading``: a map that blocks the path being uploaded restarts the plan (the
  upload is then superseded); one that leaves it valid lets it finish. Verified: the
  vehicle flies it (``flying``; continued if it was paused). Failed: the vehicle would
  fly the blocked route, so it is paused as with no path.
- ``no_path``: every map starts a plan (it may have opened a way), and so does
  :meth:`Replanner.retry`, which the node calls every second or so: the planner may have
  answered "no path" on the map before the one that opened the way, if that map reached
  the bridge first.

``paused`` says whether the vehicle holds position on the bridge's command; the upload
that ends it continues the mission (the node sends DO_PAUSE_CONTINUE 1 after it).
"""

from __future__ import annotations

from dataclasses import dataclass
import threading

NOTHING, PLAN, UPLOAD, PAUSE = 'nothing', 'plan', 'upload', 'pause'
STATES = ('idle', 'flying', 'planning', 'uploading', 'no_path')


@dataclass
class Replanner:
    """The replan state (see the module docstring); thread-safe."""

    pause_on_no_path: bool = True
    stale_retries: int = 3
    state: str = 'idle'
    paused: bool = False
    version: int = -1  # the map version the running plan was asked on
    replans: int = 0   # replacement missions asked for
    pauses: int = 0
    _stale: int = 0

    def __post_init__(self) -> None:
        """Make the lock (not a field: it is not state)."""
        self._lock = threading.Lock()

    def mission_started(self) -> None:
        """Watch a mission of ours (not a replacement) that went up."""
        with self._lock:
            self.state, self.paused, self._stale = 'flying', False, 0

    def mission_finished(self) -> None:
        """Stop watching: the vehicle reached the mission's last item."""
        with self._lock:
            self.state = 'idle'

    def map_changed(self, version: int, blocked: bool) -> str:
        """
        Take map ``version``; return what to do.

        ``blocked``: the route it is checked on (the remaining route when flying, the path
        being uploaded when uploading) is invalid on it.
        """
        with self._lock:
            if self.state == 'idle' or (self.state in ('flying', 'uploading') and not blocked):
                return NOTHING
            if self.state == 'flying':
                self.replans += 1
            self.state, self.version, self._stale = 'planning', version, 0
            return PLAN

    def retry(self, version: int) -> str:
        """Ask again on map ``version`` while no path is left; return what to do."""
        with self._lock:
            if self.state != 'no_path':
                return NOTHING
            self.state, self.version, self._stale = 'planning', version, 0
            return PLAN

    def plan_result(self, version: int, found: bool, valid: bool, newest: int) -> str:
        """
        Take the end of the plan asked on map ``version``; return what to do.

        ``found``: the planner found a path; ``valid``: it is valid on the bridge's
        ``newest`` map version.
        """
        with self._lock:
            if self.state != 'planning' or version != self.version:
                return NOTHING  # superseded by a newer map's plan
            if found and valid:
                self.state = 'uploading'
                return UPLOAD
            if found and self._stale < self.stale_retries:
                self._stale += 1
                self.version = newest
                return PLAN
            return self._no_path()

    def upload_result(self, ok: bool) -> str:
        """Take the end of the replacement upload."""
        with self._lock:
            if self.state != 'uploading':
                return NOTHING
            if ok:
                self.state, self.paused = 'flying', False
                return NOTHING
            return self._no_path()

    def _no_path(self) -> str:
        self.state = 'no_path'
        if self.pause_on_no_path and not self.paused:
            self.paused = True
            self.pauses += 1
            return PAUSE
        return NOTHING
