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

"""Grid model: OccupancyGrid conversion, inflation, validation and world <-> cell."""

import array
import math

from conftest import MAPS
from hypothesis import given, settings, strategies as st
from igwo_planner import collision, grid as grid_module
from igwo_planner.grid import EPS, Grid, inflate, InvalidMapError
import numpy as np
import pytest
from scipy import ndimage


def _msg(values: list[list[int]]) -> tuple[np.ndarray, int, int]:
    """Row-major int8 data (row 0 first, i.e. at the origin) from rows listed bottom-up."""
    rows = np.array(values, dtype=np.int8)
    return rows.reshape(-1), rows.shape[1], rows.shape[0]


def test_thresholds_and_unknown_policy() -> None:
    data, width, height = _msg([[0, 64, 65, 100, -1]])
    grid = Grid.from_occupancy_grid(data, width, height, 1.0, 0.0, 0.0)
    assert grid.occupied.tolist() == [[False, False, True, True, True]]
    lenient = Grid.from_occupancy_grid(data, width, height, 1.0, 0.0, 0.0,
                                       unknown_is_occupied=False)
    assert lenient.occupied.tolist() == [[False, False, True, True, False]]
    strict = Grid.from_occupancy_grid(data, width, height, 1.0, 0.0, 0.0,
                                      occupied_threshold=50)
    assert strict.occupied.tolist() == [[False, True, True, True, True]]
    assert np.array_equal(grid.blocked, grid.occupied)  # no inflation by default


def test_row_zero_is_at_the_origin() -> None:
    # Two rows: row 0 (y in [origin_y, origin_y + res)) is free, row 1 is occupied.
    data, width, height = _msg([[0, 0, 0], [100, 100, 100]])
    grid = Grid.from_occupancy_grid(data, width, height, 0.5, -1.0, 2.0)
    assert grid.extent == (-1.0, 0.5, 2.0, 3.0)
    assert grid.is_free([-0.9, 2.1])
    assert not grid.is_free([-0.9, 2.6])
    assert grid.world_to_cell([0.4, 2.6]).tolist() == [2, 1]


def test_data_container_types_agree() -> None:
    rng = np.random.default_rng(3)
    values = rng.choice(np.array([-1, 0, 30, 70, 100], dtype=np.int8), size=12)
    reference = Grid.from_occupancy_grid(values, 4, 3, 0.1, 0.0, 0.0).occupied
    for data in (array.array('b', values.tobytes()), values.tobytes(), values.tolist(),
                 values.astype(np.int64), values.view(np.uint8)):
        assert np.array_equal(Grid.from_occupancy_grid(data, 4, 3, 0.1, 0.0, 0.0).occupied,
                              reference)


@pytest.mark.parametrize(('kwargs', 'words'), [
    ({'data': [0] * 5}, 'width x height'),
    ({'width': 0, 'data': []}, 'width'),
    ({'height': 0, 'data': []}, 'height'),
    ({'resolution': 0.0}, 'resolution'),
    ({'resolution': -0.05}, 'resolution'),
    ({'resolution': math.nan}, 'resolution'),
    ({'resolution': math.inf}, 'resolution'),
    ({'origin_x': math.nan}, 'origin_x'),
    ({'origin_yaw': 0.3}, 'yaw'),
    ({'origin_yaw': math.nan}, 'origin_yaw'),
    ({'inflation_radius': -0.1}, 'inflation_radius'),
    ({'occupied_threshold': 0}, 'occupied_threshold'),
    ({'occupied_threshold': 101}, 'occupied_threshold'),
    ({'data': [0.5] * 6}, 'data'),
    ({'data': [300] * 6}, 'int8'),
])
def test_malformed_maps_are_refused(kwargs: dict, words: str) -> None:
    fields = {'data': [0] * 6, 'width': 3, 'height': 2, 'resolution': 0.05,
              'origin_x': 0.0, 'origin_y': 0.0}
    fields.update(kwargs)
    with pytest.raises(InvalidMapError, match=words):
        Grid.from_occupancy_grid(**fields)


def test_yaw_of_a_full_turn_is_zero() -> None:
    grid = Grid.from_occupancy_grid([0] * 4, 2, 2, 1.0, 0.0, 0.0, origin_yaw=2 * math.pi)
    assert grid.width == 2


def test_invalid_map_error_is_a_value_error() -> None:
    assert issubclass(InvalidMapError, ValueError)


def _brute_inflation(occupied: np.ndarray, radius_cells: float) -> np.ndarray:
    """Cells whose square is closer than radius to an occupied square, by exhaustive gaps."""
    rows, cols = np.nonzero(occupied)
    yy, xx = np.mgrid[0:occupied.shape[0], 0:occupied.shape[1]]
    out = occupied.copy()
    for r, c in zip(rows, cols, strict=True):
        gap_x = np.maximum(np.abs(xx - c) - 1, 0)
        gap_y = np.maximum(np.abs(yy - r) - 1, 0)
        out |= np.hypot(gap_x, gap_y) < radius_cells * (1 - 1e-13)
    return out


@settings(deadline=None, max_examples=60)
@given(seed=st.integers(0, 10 ** 6), radius=st.sampled_from([0.0, 1e-6, 0.5, 1.0, 1.5, 2.0,
                                                             2.5, math.sqrt(5), 3.0, 4.2,
                                                             7.0]))
def test_inflation_is_the_exact_square_to_square_rule(seed: int, radius: float) -> None:
    rng = np.random.default_rng(seed)
    occupied = rng.random((rng.integers(1, 25), rng.integers(1, 25))) < rng.random() * 0.2
    assert np.array_equal(inflate(occupied, radius), _brute_inflation(occupied, radius))


def test_inflation_boundary_is_exclusive_in_metres() -> None:
    """A square exactly r away stays free (clearance r); any closer one is blocked."""
    occupied = np.zeros((9, 9), dtype=bool)
    occupied[4, 4] = True
    grid = Grid.from_mask(occupied, 0.05, inflation_radius=0.1)  # exactly 2 cells
    assert grid.blocked[4, 6] and grid.blocked[6, 4] and not grid.blocked[4, 7]
    assert grid.blocked[6, 6]  # gap (1, 1): sqrt(2) cells < 2
    assert not grid.blocked[7, 6]  # gap (2, 1): sqrt(5) cells > 2
    assert grid.inflation_radius == 0.1
    tiny = Grid.from_mask(occupied, 0.05, inflation_radius=1e-6)
    assert tiny.blocked.sum() == 9  # any radius blocks the 8 cells touching the square


def test_edt_branch_agrees_with_separable(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(7)
    occupied = rng.random((60, 70)) < 0.02
    separable = inflate(occupied, 5.5)
    monkeypatch.setattr(grid_module, 'SEPARABLE_MAX_RADIUS_CELLS', 1)
    edt = inflate(occupied, 5.5)
    assert np.array_equal(separable, edt)
    assert np.array_equal(edt, _brute_inflation(occupied, 5.5))


def test_masks_are_read_only() -> None:
    grid = Grid.from_mask(np.zeros((3, 3), dtype=bool), 1.0, inflation_radius=1.0)
    with pytest.raises(ValueError):
        grid.blocked[0, 0] = True
    with pytest.raises(ValueError):
        grid.occupied[0, 0] = True


def test_from_mask_validates() -> None:
    with pytest.raises(InvalidMapError, match='boolean'):
        Grid.from_mask(np.zeros((2, 2)), 1.0)
    with pytest.raises(InvalidMapError, match='non-empty'):
        Grid.from_mask(np.zeros((0, 3), dtype=bool), 1.0)
    with pytest.raises(InvalidMapError, match='resolution'):
        Grid.from_mask(np.zeros((2, 2), dtype=bool), 0.0)
    with pytest.raises(InvalidMapError, match='blocked'):
        occupied = np.ones((2, 2), dtype=bool)
        Grid(occupied, np.zeros((2, 2), dtype=bool), 1.0)


def test_world_cell_round_trip_and_extent() -> None:
    grid = Grid.from_mask(np.zeros((4, 6), dtype=bool), 0.25, origin_x=-1.0, origin_y=3.0)
    cells = np.array([[0, 0], [5, 3], [2, 1]])
    centres = grid.cell_to_world(cells)
    assert np.allclose(centres[0], [-0.875, 3.125])
    assert np.array_equal(grid.world_to_cell(centres), cells)
    xmin, xmax, ymin, ymax = grid.extent
    # The closed extent: the far border maps to the last cell, just beyond is outside.
    assert grid.world_to_cell([xmax, ymax]).tolist() == [5, 3]
    assert grid.contains([[xmin, ymin], [xmax, ymax]]).all()
    assert not grid.contains([[xmax + 1e-9, ymin], [xmin, ymin - 1e-9], [math.nan, 3.5]]).any()
    assert not grid.is_free([math.nan, math.nan])


def test_nearest_free() -> None:
    occupied = np.zeros((10, 10), dtype=bool)
    occupied[3:7, 3:7] = True
    grid = Grid.from_mask(occupied, 1.0)
    assert np.array_equal(grid.nearest_free([1.2, 1.7], 0.5), [1.2, 1.7])  # already free
    found = grid.nearest_free([3.6, 5.5], 2.0)
    assert np.allclose(found, [2.5, 5.5]) and grid.is_free(found)
    assert grid.nearest_free([5.0, 5.0], 1.0) is None  # centre of the block: too far
    assert grid.nearest_free([math.nan, 1.0], 5.0) is None


def test_real_map_inflation_grows_the_obstacles() -> None:
    from igwo_planner.mapfile import load_grid

    grid = load_grid(MAPS / 'depot.yaml', inflation_radius=0.2)
    assert grid.occupied.shape == (307, 604)
    assert grid.blocked.sum() > grid.occupied.sum()
    assert not np.any(grid.occupied & ~grid.blocked)
    near = ndimage.binary_dilation(grid.occupied, structure=np.ones((3, 3), dtype=bool))
    dist = ndimage.distance_transform_edt(~near) * grid.resolution  # gap to the squares
    assert np.array_equal(grid.blocked, dist < 0.2 - 1e-12)


def test_blocking_cell_names_the_worst_cell_a_point_touches() -> None:
    data = np.zeros((6, 8), dtype=np.int8)
    data[:, 4] = -1      # an unknown column, x 4-5
    data[2, 6] = 100     # one occupied cell, x 6-7, y 2-3
    grid = Grid.from_occupancy_grid(data.reshape(-1), 8, 6, 1.0, 0.0, 0.0,
                                    inflation_radius=0.5)
    assert grid.values is None and grid.unknown.nbytes == 6   # one bit a cell, packed rows
    assert grid.blocking_cell((4.5, 1.5)) == ('unknown', 4, 1)
    assert grid.blocking_cell((5.0, 3.0)) == ('unknown', 4, 2)   # a corner: the worst cell
    assert grid.blocking_cell((6.5, 2.5)) == ('occupied', 6, 2)
    assert grid.blocking_cell((6.0, 2.5)) == ('occupied', 6, 2)  # the edge to an inflated cell
    assert grid.blocking_cell((3.9, 1.5)) == ('inflation', 3, 1)
    assert grid.blocking_cell((1.5, 1.5)) is None
    assert grid.blocking_cell((8.5, 1.5)) is None                # off the map
    assert 'unknown cell' in grid.what_blocks((4.5, 1.5))
    assert grid.what_blocks((6.5, 2.5)) == 'touches an occupied cell'
    assert '(0.5 m)' in grid.what_blocks((3.9, 1.5))
    bare = Grid.from_occupancy_grid(data.reshape(-1), 8, 6, 1.0, 0.0, 0.0)
    assert bare.blocking_cell((4.0, 1.5)) == ('unknown', 4, 1)   # on the edge, radius 0
    assert bare.blocking_cell((3.9, 1.5)) is None
    # Within EPS of the edge is on it, as the collision test has it (both refuse the point).
    near_edge = np.array([[4.0 - 0.5 * EPS, 1.5]])
    assert bool(collision.points_collide(bare, near_edge)[0])
    assert bare.blocking_cell(near_edge[0]) == ('unknown', 4, 1)
    assert bare.blocking_cell((4.0 - 2.0 * EPS, 1.5)) is None
    free = Grid.from_occupancy_grid(data.reshape(-1), 8, 6, 1.0, 0.0, 0.0,
                                    unknown_is_occupied=False)
    assert free.unknown is None and free.blocking_cell((4.5, 1.5)) is None
    with pytest.raises(InvalidMapError, match='packed'):
        Grid(grid.occupied, grid.blocked, 1.0, unknown=np.zeros((6, 8), dtype=np.uint8))
    plain = Grid.from_occupancy_grid(np.where(data < 0, 0, data).reshape(-1), 8, 6, 1.0,
                                     0.0, 0.0)
    assert plain.values is None and plain.unknown is None        # 0 and 100: nothing kept
    assert plain.blocking_cell((6.5, 2.5)) == ('occupied', 6, 2)
