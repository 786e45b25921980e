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
"""Commands on one shared link: pause/continue, refusals, and a mission client beside them."""

import time

from igwo_planner.mission import command
from igwo_planner.mission.link import LinkConfig, VehicleLink
from igwo_planner.mission.protocol import MissionClient
from igwo_planner.testing.flying_vehicle import FlightOptions, FlyingVehicle
from igwo_planner.testing.missions import random_mission
from igwo_planner.testing.vehicle import MAV
import pytest


def _commands(vehicle: FlyingVehicle, number: int) -> list:
    with vehicle.lock:
        return [m for m in vehicle.received
                if m.get_type() == 'COMMAND_LONG' and m.command == number]


def test_pause_goes_twice_at_once_and_the_vehicle_holds_then_continues() -> None:
    with FlyingVehicle(FlightOptions(speed=5.0)) as vehicle, \
            VehicleLink(LinkConfig(vehicle.connection, heartbeat_timeout=2.0)) as link:
        link.wait_heartbeat()
        # The mission client and the commands share the one link.
        MissionClient(link).upload(random_mission(4, seed=3, step=30.0))
        vehicle.log.wait('started', 5.0)
        assert command.pause(link, hold=True) == MAV.MAV_RESULT_ACCEPTED
        vehicle.log.wait('paused', 5.0)
        deadline = time.monotonic() + 5.0  # the copy may be read after the pause took
        while len(_commands(vehicle, command.MAV_CMD_DO_PAUSE_CONTINUE)) < 2 and (
                time.monotonic() < deadline):
            time.sleep(0.01)
        sent = _commands(vehicle, command.MAV_CMD_DO_PAUSE_CONTINUE)
        assert [(m.param1, m.confirmation) for m in sent] == [(0.0, 0), (0.0, 1)]
        command.pause(link, hold=False)
        vehicle.log.wait('resumed', 5.0)


def test_a_refused_command_names_the_result() -> None:
    with FlyingVehicle() as vehicle, \
            VehicleLink(LinkConfig(vehicle.connection, heartbeat_timeout=2.0)) as link:
        link.wait_heartbeat()
        with pytest.raises(command.CommandRefusedError, match='MAV_RESULT_UNSUPPORTED'):
            command.run_command(link, 31000)  # MAV_CMD_USER_1: not one it knows


def test_the_position_stream_is_asked_for_on_the_link() -> None:
    with FlyingVehicle(FlightOptions(position_rate=0.0)) as vehicle, \
            VehicleLink(LinkConfig(vehicle.connection, heartbeat_timeout=2.0)) as link:
        positions: list = []
        link.subscribe(lambda msg: positions.append(msg)
                       if msg.get_type() == 'GLOBAL_POSITION_INT' else None)
        link.wait_heartbeat()
        time.sleep(0.3)
        assert positions == []
        command.request_interval(link, command.MSG_ID_GLOBAL_POSITION_INT, 20.0)
        vehicle.log.wait('interval', 5.0)
        deadline = time.monotonic() + 5.0
        while len(positions) < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(positions) >= 5
