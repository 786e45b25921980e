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

"""The pty cable: bytes cross unchanged, nothing echoes, a side nobody reads loses bytes."""

from __future__ import annotations

import os
import select

from igwo_planner.testing.pty_cable import PtyCable


def _read(fd: int, count: int, timeout: float = 10.0) -> bytes:
    data = b''
    while len(data) < count:
        ready, _, _ = select.select([fd], [], [], timeout)
        assert ready, f'only {len(data)} of {count} bytes arrived'
        data += os.read(fd, count - len(data))
    return data


def test_bytes_cross_both_ways_unchanged_and_are_not_echoed() -> None:
    payload = bytes(range(256)) * 4  # every byte value, the line discipline's too
    with PtyCable() as cable:
        ground = os.open(cable.ground_path, os.O_RDWR | os.O_NOCTTY)
        vehicle = os.open(cable.vehicle_path, os.O_RDWR | os.O_NOCTTY)
        try:
            os.write(ground, payload)
            assert _read(vehicle, len(payload)) == payload
            os.write(vehicle, b'back')
            assert _read(ground, 4) == b'back'  # and not the payload echoed first
            assert not select.select([vehicle], [], [], 0.2)[0]
        finally:
            os.close(ground)
            os.close(vehicle)
    assert (cable.bytes_up, cable.bytes_down, cable.bytes_dropped) == (len(payload), 4, 0)


def test_a_side_that_does_not_read_loses_bytes_and_the_other_direction_flows() -> None:
    with PtyCable() as cable:
        ground = os.open(cable.ground_path, os.O_RDWR | os.O_NOCTTY)
        vehicle = os.open(cable.vehicle_path, os.O_RDWR | os.O_NOCTTY)
        try:
            chunk = b'x' * 4096
            for _ in range(64):  # 256 KiB towards a vehicle that reads nothing
                os.write(ground, chunk)
            os.write(vehicle, b'alive')
            assert _read(ground, 5) == b'alive'
        finally:
            os.close(ground)
            os.close(vehicle)
    assert cable.bytes_dropped > 0
    assert cable.bytes_up + cable.bytes_dropped <= 64 * 4096
