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
The ``inflation_radius`` guarantee: every point of a published path keeps that clearance.

Judged by an independent oracle (igwo_planner/testing/clearance_oracle.py: exact segment-to-square
distances, no code shared with ``grid.py``) against the lethal cells worked out here from the
raw occupancy values (occupied, and unknown under ``unknown_is_occupied``): the minimum
distance from the returned polyline (the optimized waypoints, or the densified poses when
``path_resolution`` is set) to the closed square of any lethal cell is at least the radius,
to 1e-9 m.  Random maps at 0.025, 0.03, 0.05, 0.1 and 1 m per cell with radii from 0 to 2 m
(and radii that are whole numbers of cells, the boundary case), then the Nav2 maps at 0.2 m.
The example count is the hypothesis profile's (test/conftest.py; 2000 under
``HYPOTHESIS_PROFILE=bench``, run by bench/properties.py).
"""

from __future__ import annotations

import math
from pathlib import Path

from hypothesis import event, given, strategies as st
from igwo_planner.grid import Grid
from igwo_planner.mapfile import load_map
from igwo_planner.planning import plan, PlanConfig
from igwo_planner.testing.clearance_oracle import clearance, queries
import numpy as np
import pytest
from scipy import ndimage

pytestmark = pytest.mark.timeout(240)

MAPS = Path(__file__).resolve().parents[1] / 'maps'
RESOLUTIONS = (0.025, 0.03, 0.05, 0.1, 1.0)
#: The guarantee's tolerance (metres), as the issue states it.
TOLERANCE = 1e-9


def lethal_cells(values: np.ndarray, threshold: int, unknown_is_occupied: bool) -> np.ndarray:
    """Return the cells a path must keep away from, worked out from the message's values."""
    return (values >= threshold) | (unknown_is_occupied & (values < 0))


@st.composite
def maps(draw: st.DrawFn) -> tuple[np.ndarray, dict]:
    """Draw a map of rectangles and unknown specks: message values and grid options."""
    resolution = draw(st.sampled_from(RESOLUTIONS))
    height, width = draw(st.integers(2, 160)), draw(st.integers(2, 160))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    values = np.zeros((height, width), dtype=np.int8)
    for _ in range(draw(st.integers(0, 12))):
        h, w = rng.integers(1, max(2, height // 4 + 1)), rng.integers(1, max(2, width // 4 + 1))
        r, c = rng.integers(0, height), rng.integers(0, width)
        values[r:r + h, c:c + w] = 100
    values[rng.random((height, width)) < draw(st.sampled_from([0.0, 0.0, 0.002, 0.01]))] = -1
    radius = draw(st.one_of(st.floats(0.0, 2.0),
                            st.integers(0, 6).map(lambda k: k * resolution),
                            st.just(0.0)))
    options = {'resolution': resolution, 'origin_x': draw(st.sampled_from([0.0, -3.7, 12.1])),
               'origin_y': draw(st.sampled_from([0.0, 0.45])), 'occupied_threshold': 65,
               'unknown_is_occupied': draw(st.booleans()), 'inflation_radius': radius}
    return values, options


def _free_point(grid: Grid, data: st.DataObject, label: str) -> list[float] | None:
    rows, cols = np.nonzero(~grid.blocked)
    if rows.size == 0:
        return None
    k = data.draw(st.integers(0, rows.size - 1), label=f'{label} cell')
    offset = data.draw(st.sampled_from([(0.5, 0.5), (0.01, 0.99), (0.9, 0.2)]),
                       label=f'{label} offset')
    return grid.cell_to_world(np.array([cols[k], rows[k]]) + np.array(offset) - 0.5).tolist()


def assert_clearance(values: np.ndarray, options: dict, path: np.ndarray) -> float:
    """Assert the guarantee for one path and return its clearance (inf: >= radius + 1 cell)."""
    lethal = lethal_cells(values, options['occupied_threshold'],
                          options['unknown_is_occupied'])
    radius, res = options['inflation_radius'], options['resolution']
    got = clearance(lethal, res, (options['origin_x'], options['origin_y']), path,
                    reach=radius + res)
    assert got >= radius - TOLERANCE, (
        f'path comes within {got!r} m of a lethal cell, inflation_radius {radius!r} m')
    return got


@given(case=maps(), data=st.data(), densify=st.sampled_from([0.0, 0.0, 0.3, 1.7]),
       seed=st.integers(0, 2**16))
def test_every_point_of_a_feasible_path_keeps_the_inflation_radius(
        case: tuple[np.ndarray, dict], data: st.DataObject, densify: float, seed: int) -> None:
    values, options = case
    height, width = values.shape
    grid = Grid.from_occupancy_grid(values.reshape(-1), width, height, **options)
    start, goal = _free_point(grid, data, 'start'), _free_point(grid, data, 'goal')
    if start is None:
        event('no free cell')
        return
    config = PlanConfig(agents=6, iterations=3, waypoints=6, seed=seed, max_planning_time=0.0,
                        path_resolution=densify * options['resolution'])
    result = plan(grid, start, goal, config)
    event(f'feasible {result.feasible}')
    labels, _ = ndimage.label(~grid.blocked, structure=ndimage.generate_binary_structure(2, 1))
    (sc, sr), (gc, gr) = grid.world_to_cell(np.array([start, goal]))
    if labels[sr, sc] == labels[gr, gc]:  # the grid seeding plans every connected query
        assert result.feasible, f'{result.reason.value}: {result.message}'
    if result.feasible:
        got = assert_clearance(values, options, np.asarray(result.path))
        event('clearance within one cell of the radius' if got < math.inf else
              'clearance over radius + one cell')


@pytest.mark.parametrize('k', [0, 1, 2, 5])
@pytest.mark.parametrize('resolution', RESOLUTIONS)
def test_a_radius_of_whole_cells_blocks_exactly_the_closer_cells(k: int,
                                                                 resolution: float) -> None:
    """One occupied cell: the cells k gaps away stay free (distance exactly r), closer do not."""
    n = 2 * k + 7
    occupied = np.zeros((n, n), dtype=bool)
    occupied[n // 2, n // 2] = True
    grid = Grid.from_mask(occupied, resolution, inflation_radius=k * resolution)
    centre = n // 2
    row = grid.blocked[centre]
    assert list(np.nonzero(row)[0]) == list(range(centre - k, centre + k + 1)), row
    if k:  # the diagonal neighbour touches the occupied square: blocked for any r > 0
        assert grid.blocked[centre + 1, centre + 1]


@pytest.mark.parametrize('name', ['depot', 'tb3_sandbox'])
def test_the_nav2_maps_keep_0_2_m_from_every_lethal_cell(name: str) -> None:
    m = load_map(MAPS / f'{name}.yaml')
    values = np.asarray(m.data, dtype=np.int8).reshape(m.height, m.width)
    options = {'resolution': m.resolution, 'origin_x': m.origin_x, 'origin_y': m.origin_y,
               'occupied_threshold': 65, 'unknown_is_occupied': True,
               'inflation_radius': 0.2}
    grid = Grid.from_occupancy_grid(values.reshape(-1), m.width, m.height, **options)
    closest = math.inf
    for k, (start, goal) in enumerate(queries(grid, 4, seed=12)):
        result = plan(grid, start, goal, PlanConfig(seed=k, path_resolution=0.05,
                                                    max_planning_time=0.0))
        assert result.feasible, result.message
        closest = min(closest, assert_clearance(values, options, np.asarray(result.path)))
    assert closest < 0.2 + m.resolution, 'no query came near a wall: the check is vacuous'
