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

from dataclasses import dataclass
from typing import Any

from igwo_planner.mission.items import GeoOrigin, MissionConfigError
from igwo_planner.mission.link import LinkConfig, MissionError, VehicleLink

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


def fetch_origin(link: LinkConfig, source: str) -> VehicleOrigin:
    """
    Ask the vehicle for its origin on a fresh connection (``source`` in VEHICLE_SOURCES).

    Waits for its HEARTBEAT first. Raises ValueError for an unknown source,
    MissionTimeoutError when the vehicle does not answer, OriginRefusedError when it
    refuses (home: after the legacy command too), and MissionConfigError for an origin
    that is not on the globe.
    """
    if source not in _MESSAGES:
        raise ValueError(f'origin source must be one of {", ".join(VEHICLE_SOURCES)} to ask '
                         f'the vehicle, got {source!r}')
    with _OriginLink(link) as vehicle:
        vehicle.wait_heartbeat()
        return vehicle.request_origin(source)


class _OriginLink(VehicleLink):
    """A link that can ask for GPS_GLOBAL_ORIGIN / HOME_POSITION."""

    def request_origin(self, source: str) -> VehicleOrigin:
        name, msg_id = _MESSAGES[source]
        try:
            msg = self._ask(MAV_CMD_REQUEST_MESSAGE, name, float(msg_id))
            request = f'{name} by MAV_CMD_REQUEST_MESSAGE'
        except OriginRefusedError:
            if source != 'home_position':
                raise
            msg = self._ask(MAV_CMD_GET_HOME_POSITION, name)
            request = f'{name} by MAV_CMD_GET_HOME_POSITION (MAV_CMD_REQUEST_MESSAGE refused)'
        try:
            origin = GeoOrigin(msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1e3)
        except MissionConfigError as exc:
            raise MissionConfigError(f'the vehicle sent {name} with an invalid origin: '
                                     f'{exc}') from None
        return VehicleOrigin(origin, source, request)

    def _ask(self, command: int, name: str, param1: float = 0.0) -> Any:
        """Send ``command`` until ``name`` arrives; an ACK with an error refuses."""
        cfg = self.config

        def send() -> None:
            self._conn.mav.command_long_send(cfg.target_system, cfg.target_component,
                                             command, 0, param1, 0, 0, 0, 0, 0, 0)

        def answer(msg: Any) -> Any:
            if msg.get_type() == name:
                return msg
            if msg.get_type() == 'COMMAND_ACK' and msg.command == command and (
                    msg.result not in (MAV_RESULT_ACCEPTED, MAV_RESULT_IN_PROGRESS)):
                raise OriginRefusedError(f'the vehicle refused to send {name} (COMMAND_ACK '
                                         f'result {msg.result} to command {command})')
            return None

        return self._request(send, answer, cfg.timeout,
                             f'no {name} from {self._who()} (the vehicle has no origin yet, '
                             f'or does not send it)')
