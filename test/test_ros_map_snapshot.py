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

"""The planner node's map snapshot: re-publication detection and the Grid cache."""

import threading
from typing import Any

from igwo_planner.grid import InvalidMapError
from igwo_planner.planning import seeding
from igwo_planner.ros import convert
from igwo_planner.ros.map_snapshot import MapSnapshot
import numpy as np
import pytest

OPTIONS = {'occupied_threshold': 65, 'unknown_is_occupied': True, 'inflation_radius': 0.0}


def grid_args(resolution: float = 0.1, blocked_cell: int = 12) -> dict[str, Any]:
    """Return what the node gets from a received 5 x 5 map (float32 resolution included)."""
    data = np.zeros(25, dtype=np.int8)
    data[blocked_cell] = 100
    return convert.occupancy_grid_args(convert.occupancy_grid_msg(data, 5, 5, resolution))


def test_the_grid_is_built_on_arrival_and_described() -> None:
    snapshot = MapSnapshot(grid_args(), 'world', OPTIONS)
    assert snapshot.frame_id == 'world'
    assert snapshot.description == "5 x 5 cells at 0.1 m in 'world'"
    grid = snapshot.grid(dict(OPTIONS))
    assert grid.blocked.sum() == 1 and grid.resolution == 0.1


def test_a_map_the_grid_refuses_is_refused_at_arrival() -> None:
    args = grid_args()
    args['origin_yaw'] = 0.5  # a rotated origin passes the message checks, not the Grid's
    with pytest.raises(InvalidMapError, match='yaw'):
        MapSnapshot(args, 'map', OPTIONS)


def test_a_re_published_map_is_recognised_and_any_difference_is_not() -> None:
    snapshot = MapSnapshot(grid_args(), 'map', OPTIONS)
    assert snapshot.same(grid_args(), 'map')
    assert not snapshot.same(grid_args(), 'world')
    assert not snapshot.same(grid_args(blocked_cell=13), 'map')
    assert not snapshot.same(grid_args(resolution=0.2), 'map')
    moved = grid_args()
    moved['origin_x'] = 1.0
    assert not snapshot.same(moved, 'map')


def test_the_grid_is_kept_until_the_grid_options_change() -> None:
    snapshot = MapSnapshot(grid_args(), 'map', OPTIONS)
    first = snapshot.grid(dict(OPTIONS))
    assert snapshot.grid(dict(OPTIONS)) is first
    inflated = snapshot.grid({**OPTIONS, 'inflation_radius': 0.1})
    assert inflated is not first and inflated.blocked.sum() == 9  # the 8 touching cells
    assert snapshot.grid({**OPTIONS, 'inflation_radius': 0.1}) is inflated
    assert snapshot.grid(dict(OPTIONS)) is not first, 'one Grid is cached, the latest'
    with pytest.raises(InvalidMapError):
        snapshot.grid({**OPTIONS, 'occupied_threshold': 0})
    assert snapshot.grid({**OPTIONS}).blocked.sum() == 1


def test_concurrent_readers_share_one_grid() -> None:
    snapshot = MapSnapshot(grid_args(), 'map', OPTIONS)
    options = {**OPTIONS, 'inflation_radius': 0.2}
    grids: list[Any] = []
    threads = [threading.Thread(target=lambda: grids.append(snapshot.grid(options)))
               for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(grids) == 8 and all(grid is grids[0] for grid in grids)


def test_prepare_builds_the_cores_per_map_caches_of_the_grid_in_use() -> None:
    snapshot = MapSnapshot(grid_args(), 'map', OPTIONS)
    grid = snapshot.grid(dict(OPTIONS))
    assert seeding.grid_index.cached(grid) is None
    snapshot.prepare(dict(OPTIONS))
    assert seeding.grid_index.cached(grid) is not None, \
        'prepare() did not build the index of the grid in use'
    assert snapshot.grid(dict(OPTIONS)) is grid
