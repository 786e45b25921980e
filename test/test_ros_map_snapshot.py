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
from igwo_planner.ros.map_snapshot import (
    BLOCK_ROWS, grid_from_message, MapSnapshot, UpdateError)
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


def test_an_update_window_makes_a_new_snapshot_and_leaves_the_old_one() -> None:
    old = MapSnapshot(grid_args(), 'map', OPTIONS, stamp_ns=5)
    old_grid = old.grid(OPTIONS)
    new = old.updated(1, 3, 3, 2, [100, 0, 100, 0, 100, 0], stamp_ns=6)
    cells = np.asarray(new.args['data']).reshape(5, 5)
    expected = np.zeros((5, 5), dtype=np.int8)
    expected[2, 2] = 100  # the map's own obstacle (cell 12)
    expected[3, 1:4] = [100, 0, 100]
    expected[4, 1:4] = [0, 100, 0]
    np.testing.assert_array_equal(cells, expected)
    assert (new.frame_id, new.stamp_ns, new.description) == ('map', 6, old.description)
    assert new.grid(OPTIONS).blocked.sum() == 4
    assert old.grid(OPTIONS) is old_grid and old_grid.blocked.sum() == 1
    np.testing.assert_array_equal(np.asarray(old.args['data']), grid_args()['data'])


@pytest.mark.parametrize('x, y, width, height, data, stamp, needle', [
    (4, 0, 2, 1, [0, 0], 6, r'\[4, 6\) x \[0, 1\) does not fit the 5 x 5 map'),
    (-1, 0, 1, 1, [0], 6, 'does not fit'),
    (0, 4, 1, 2, [0, 0], 6, 'does not fit'),
    (0, 0, 0, 3, [], 6, r'empty \(0 x 3 cells\)'),
    (0, 0, 2, 2, [0, 0, 0], 6, 'has 3 cells but its window is 2 x 2 = 4'),
    (0, 0, 1, 1, [0], 4, r'0\.000 s older than the map'),
])
def test_an_update_that_does_not_fit_is_refused_whole(
        x: int, y: int, width: int, height: int, data: list[int], stamp: int,
        needle: str) -> None:
    old = MapSnapshot(grid_args(), 'map', OPTIONS, stamp_ns=5)
    with pytest.raises(UpdateError, match=needle):
        old.updated(x, y, width, height, data, stamp_ns=stamp)
    np.testing.assert_array_equal(np.asarray(old.args['data']), grid_args()['data'])


def test_grid_from_message_is_the_grid_the_snapshot_builds() -> None:
    data = np.zeros(25, dtype=np.int8)
    data[7] = 100
    msg = convert.occupancy_grid_msg(data, 5, 5, 0.1)
    grid = grid_from_message(msg, OPTIONS)
    snapshot_grid = MapSnapshot(convert.occupancy_grid_args(msg), 'map', OPTIONS).grid(OPTIONS)
    np.testing.assert_array_equal(grid.blocked, snapshot_grid.blocked)
    assert grid.resolution == snapshot_grid.resolution == 0.1


def test_updates_across_row_blocks_match_writing_the_windows_into_a_copy() -> None:
    """Each window lands where a plain numpy write puts it; earlier snapshots keep theirs."""
    rng = np.random.default_rng(3)
    height, width = 3 * BLOCK_ROWS + 5, 70
    cells = rng.integers(-1, 101, height * width).astype(np.int8)
    args = convert.occupancy_grid_args(convert.occupancy_grid_msg(cells, width, height, 0.1))
    snapshots = [MapSnapshot(args, 'map', None)]
    expected = [cells.reshape(height, width).copy()]
    for x, y, w, h in [(3, BLOCK_ROWS - 4, 20, 9), (0, 0, width, height), (65, height - 1, 5, 1),
                       (10, BLOCK_ROWS - 1, 1, BLOCK_ROWS + 2)]:
        window = rng.integers(-1, 101, w * h).astype(np.int8)
        snapshots.append(snapshots[-1].updated(x, y, w, h, window.tobytes()))
        expected.append(expected[-1].copy())
        expected[-1][y:y + h, x:x + w] = window.reshape(h, w)
    for snapshot, cells_expected in zip(snapshots, expected, strict=True):
        np.testing.assert_array_equal(
            np.asarray(snapshot.args['data']).reshape(height, width), cells_expected)
    assert not snapshots[-1].args['data'].flags.writeable
