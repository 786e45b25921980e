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
The map's geodetic origin asked of the vehicle, instead of typed in.

A mistyped origin silently moves every waypoint and every fence vertex; on a real UAV the
map frame is the vehicle's EKF origin (what MAVROS's local frames use) or its home. Two
sources besides ``parameters`` (the origin given by the user):

- ``gps_global_origin``: the EKF origin, message ``GPS_GLOBAL_ORIGIN`` (49);
- ``home_position``: message ``HOME_POSITION`` (242).

Both are requested with ``MAV_CMD_REQUEST_MESSAGE`` (512, param1 = the message id) and
resent on the link's timeout like any request. A vehicle that refuses the request for home
(a ``COMMAND_ACK`` other than accepted, as older firmware does) is asked again with the
legacy ``MAV_CMD_GET_HOME_POSITION`` (410). No answer within the link's timeouts is a
:class:`~igwo_planner.mission.link.MissionTimeoutError`, never a default origin.
Latitude/longitude are degrees x 1e7 and altitude millimetres (AMSL) in both messages.
"""

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

from igwo_planner.mission.items import GeoOrigin, MissionConfigError
from igwo_planner.mission.link import LinkConfig, MissionError, opened, VehicleLink

ORIGIN_SOURCES = ('parameters', 'gps_global_origin', 'home_position')
VEHICLE_SOURCES = ORIGIN_SOURCES[1:]
MAV_CMD_REQUEST_MESSAGE = 512
MAV_CMD_GET_HOME_POSITION = 410
MAV_RESULT_ACCEPTED = 0
MAV_RESULT_IN_PROGRESS = 5
_MESSAGES = {'gps_global_origin': ('GPS_GLOBAL_ORIGIN', 49),
             'home_position': ('HOME_POSITION', 242)}


class OriginRefusedError(MissionError):
    """The vehicle refused to send its origin (COMMAND_ACK with an error result)."""


@dataclass(frozen=True)
class VehicleOrigin:
    """The origin the vehicle sent, and how it was obtained (for logs and diagnostics)."""

    origin: GeoOrigin
    source: str
    request: str

    def describe(self) -> str:
        """Return e.g. 'lat 47.3977420 lon 8.5455940 alt 488.00 m (home_position, ...)'."""
        o = self.origin
        return (f'lat {o.lat:.7f} lon {o.lon:.7f} alt {o.alt:.2f} m ({self.source}, '
                f'{self.request})')


def fetch_origin(link: VehicleLink | LinkConfig, source: str,
                 cancel: Callable[[], bool] | None = None) -> VehicleOrigin:
    """
    Ask the vehicle for its origin (``source`` in VEHICLE_SOURCES).

    On an open link (the bridge's), or on a fresh connection for a LinkConfig (the CLI's);
    waits for the vehicle's HEARTBEAT first. Raises ValueError for an unknown source,
    MissionTimeoutError when the vehicle does not answer, OriginRefusedError when it
    refuses (home: after the legacy command too), and MissionConfigError for an origin
    that is not on the globe.
    """
    if source not in _MESSAGES:
        raise ValueError(f'origin source must be one of {", ".join(VEHICLE_SOURCES)} to ask '
                         f'the vehicle, got {source!r}')
    name, msg_id = _MESSAGES[source]
    with opened(link, cancel) as vehicle:
        try:
            msg = _ask(vehicle, cancel, MAV_CMD_REQUEST_MESSAGE, name, float(msg_id))
            request = f'{name} by MAV_CMD_REQUEST_MESSAGE'
        except OriginRefusedError:
            if source != 'home_position':
                raise
            msg = _ask(vehicle, cancel, MAV_CMD_GET_HOME_POSITION, name)
            request = f'{name} by MAV_CMD_GET_HOME_POSITION (MAV_CMD_REQUEST_MESSAGE refused)'
    try:
        origin = GeoOrigin(msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1e3)
    except MissionConfigError as exc:
        raise MissionConfigError(f'the vehicle sent {name} with an invalid origin: '
                                 f'{exc}') from None
    return VehicleOrigin(origin, source, request)


def _ask(link: VehicleLink, cancel: Callable[[], bool] | None, command: int, name: str,
         param1: float = 0.0) -> Any:
    """Send ``command`` until ``name`` arrives; an ACK with an error refuses."""
    def answer(msg: Any) -> Any:
        if msg.get_type() == name:
            return msg
        if msg.get_type() == 'COMMAND_ACK' and msg.command == command and (
                msg.result not in (MAV_RESULT_ACCEPTED, MAV_RESULT_IN_PROGRESS)):
            raise OriginRefusedError(f'the vehicle refused to send {name} (COMMAND_ACK '
                                     f'result {msg.result} to command {command})')
        return None

    with link.exchange(cancel) as exchange:
        return exchange.request(
            partial(link.command_long, command, param1), answer, link.config.timeout,
            f'no {name} from {link.who()} (the vehicle has no origin yet, or does not send '
            f'it)')
