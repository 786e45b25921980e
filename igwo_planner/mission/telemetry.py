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
The vehicle's position from its telemetry, checked before anyone plans from it (no rclpy).

The autopilot's ``GLOBAL_POSITION_INT`` (latitude/longitude in degrees x 1e7, height above
home in mm, heading in centidegrees) is converted to the map frame with the upload's
origin and geodesy (:func:`igwo_planner.mission.items.geodetic_to_map`), so a waypoint
uploaded at (x, y) is reached where the vehicle reports (x, y). Telemetry is input like
any other, and a wrong pose would make the planner plan from the wrong place, so a fix is
refused (and counted by reason) when it:

- is not finite, or its latitude/longitude is off the globe (``out_of_range``);
- is farther than ``max_range`` from the origin (``out_of_range``): a (0, 0) "no fix" of
  some autopilots, or a vehicle so far away that the tangent plane is meaningless;
- moved faster than ``max_speed`` since the last accepted fix, plus ``jump_slack`` of GPS
  noise (``jump``): no vehicle makes that move, a glitch does. The allowance grows with
  the time since that fix, so a vehicle that really was far away is taken back in after
  at most (distance / max_speed).

Fixes from another system id never get here: the link drops them (and counts them).
:meth:`PositionFilter.fresh` is the last accepted fix while it is younger than
``timeout``; after that the vehicle's pose is unknown (stale), not its last one.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
import math
import threading

from igwo_planner.mission.items import DEG_E7, geodetic_to_map, GeoOrigin
import numpy as np

#: GLOBAL_POSITION_INT's hdg when the heading is unknown.
HEADING_UNKNOWN = 65535
REJECTIONS = ('out_of_range', 'jump')


@dataclass(frozen=True)
class Fix:
    """One accepted vehicle position: map-frame x, y (m), height above home z (m), yaw."""

    x: float
    y: float
    z: float
    yaw: float  # ENU, radians from +x (east), counter-clockwise; NaN when unknown
    received: float  # monotonic seconds

    @property
    def xy(self) -> np.ndarray:
        """Return (x, y) as an array."""
        return np.array([self.x, self.y])


class PositionFilter:
    """
    Turns GLOBAL_POSITION_INT fields into :class:`Fix` values, refusing implausible ones.

    Thread-safe: the link's reader thread calls :meth:`take`, the node reads the rest.
    ``counts`` holds 'accepted' and each reason of REJECTIONS.
    """

    def __init__(self, origin: GeoOrigin, max_speed: float = 60.0, max_range: float = 50000.0,
                 jump_slack: float = 5.0, timeout: float = 1.0) -> None:
        """Keep the origin (of the map frame) and the plausibility limits."""
        for name, value in (('max_speed', max_speed), ('max_range', max_range),
                            ('timeout', timeout)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be > 0, got {value}')
        self.origin = origin
        self.max_speed, self.max_range = max_speed, max_range
        self.jump_slack, self.timeout = jump_slack, timeout
        self.counts: Counter[str] = Counter()
        self._lock = threading.Lock()
        self._last: Fix | None = None

    def take(self, lat_e7: float, lon_e7: float, relative_alt_mm: float, hdg_cdeg: float,
             now: float) -> Fix | str:
        """Return the fix of one message, or the reason (one of REJECTIONS) it is refused."""
        lat, lon = lat_e7 / DEG_E7, lon_e7 / DEG_E7
        if not (all(math.isfinite(v) for v in (lat, lon, relative_alt_mm))
                and -90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            return self._refuse('out_of_range')
        x, y = geodetic_to_map(np.array([lat]), np.array([lon]), self.origin)[0]
        if not math.hypot(x, y) <= self.max_range:
            return self._refuse('out_of_range')
        with self._lock:
            last = self._last
            if last is not None:
                allowed = self.max_speed * max(0.0, now - last.received) + self.jump_slack
                if math.hypot(x - last.x, y - last.y) > allowed:
                    self.counts['jump'] += 1
                    return 'jump'
            yaw = math.nan if hdg_cdeg == HEADING_UNKNOWN or not math.isfinite(hdg_cdeg) \
                else math.remainder(math.pi / 2.0 - math.radians(hdg_cdeg / 100.0), math.tau)
            fix = Fix(float(x), float(y), relative_alt_mm / 1000.0, yaw, now)
            self._last = fix
            self.counts['accepted'] += 1
        return fix

    def _refuse(self, reason: str) -> str:
        with self._lock:
            self.counts[reason] += 1
        return reason

    def fresh(self, now: float) -> Fix | None:
        """Return the last accepted fix if it is younger than ``timeout``, else None."""
        last = self._last
        return last if last is not None and now - last.received < self.timeout else None

    @property
    def last(self) -> Fix | None:
        """Return the last accepted fix, however old."""
        return self._last


def describe(reason: str, lat_e7: float, lon_e7: float) -> str:
    """Return the log line of a refused fix."""
    why = {'out_of_range': 'off the globe or too far from the map origin',
           'jump': 'a jump no vehicle can make'}[reason]
    return (f'vehicle position ignored ({why}): lat {lat_e7 / DEG_E7:.7f} '
            f'lon {lon_e7 / DEG_E7:.7f}')
