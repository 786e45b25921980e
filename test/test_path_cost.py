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

"""The exact line integral J: against an independent oracle, compiled against numpy."""

import gc
import math
import sys

from hypothesis import given, settings, strategies as st
from igwo_planner import _path_cost, path_cost
from igwo_planner.grid import Grid, InvalidMapError
from igwo_planner.path_cost import PathCost, rate_table
import numpy as np
import pytest

#: Samples per segment of the oracle (midpoint rule on pieces of 1/SAMPLES of the segment).
SAMPLES = 4000


def _oracle(values: np.ndarray, rate: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> float:
    """
    Integral of one segment by fine sampling plus the edge rule, written from the definition.

    Each sample takes the cells whose closed square holds it; on a grid line that an
    axis-aligned segment runs along, that is the two cells either side (the larger value
    counts); elsewhere the single cell under it (samples on a crossing have measure zero).
    """
    height, width = values.shape
    d = p1 - p0
    length = math.hypot(*d)
    if length == 0.0:
        return 0.0
    t = (np.arange(SAMPLES) + 0.5) / SAMPLES
    pts = p0 + t[:, None] * d
    total = 0.0
    for x, y in pts:
        cols = [math.floor(x)]
        rows = [math.floor(y)]
        if d[0] == 0.0 and x == math.floor(x):
            cols = [int(x) - 1, int(x)]
        if d[1] == 0.0 and y == math.floor(y):
            rows = [int(y) - 1, int(y)]
        total += max(rate[values[r, c]] for r in rows for c in cols
                     if 0 <= r < height and 0 <= c < width)
    return total * length / SAMPLES


def _field(seed: int, height: int = 7, width: int = 9) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 100, (height, width)).astype(np.uint8)


points = st.tuples(st.floats(0.0, 9.0), st.floats(0.0, 7.0))
lattice = st.tuples(st.integers(0, 9), st.integers(0, 7)).map(
    lambda p: (float(p[0]), float(p[1])))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10 ** 6), a=st.one_of(points, lattice),
       b=st.one_of(points, lattice), axis=st.sampled_from([None, 0, 1]))
def test_the_integral_matches_fine_sampling_with_the_edge_rule(seed: int, a: tuple,
                                                               b: tuple, axis: int) -> None:
    values = _field(seed)
    rate = rate_table(1.0, 0.0)
    p0, p1 = np.array(a), np.array(b)
    if axis is not None:  # an axis-aligned segment, often on a grid line (lattice points)
        p1[axis] = p0[axis]
    expected = _oracle(values, rate, p0, p1)
    tolerance = 3.0 * float(rate.max()) * (abs(p1 - p0).sum() + 2.0) / SAMPLES + 1e-9
    for compiled in (path_cost.segment_integrals,
                     path_cost.segment_integrals_numpy):
        got = float(compiled(values, rate, p0[None], p1[None])[0])
        assert got == pytest.approx(expected, abs=tolerance)


def test_compiled_and_numpy_agree_on_a_large_batch() -> None:
    rng = np.random.default_rng(3)
    values = _field(4, 30, 40)
    rate = rate_table(4.0, 30.0)
    p0 = rng.uniform(0, (40, 30), (3000, 2))
    p1 = rng.uniform(0, (40, 30), (3000, 2))
    p0[:500] = np.round(p0[:500])  # lattice points: corner crossings, lines, edges
    p1[:500] = p0[:500] + rng.integers(-4, 5, (500, 2))
    p1[500:800, 0] = p0[500:800, 0] = np.round(p0[500:800, 0])
    a = path_cost.segment_integrals(values, rate, p0, p1)
    b = path_cost.segment_integrals_numpy(values, rate, p0, p1)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-11)


def test_the_edge_rule_and_corners_by_hand() -> None:
    values = np.array([[10, 50], [20, 0]], dtype=np.uint8)  # row 0 at the bottom
    rate = rate_table(1.0, 0.0)  # rate = v / 100

    def integral(p0: tuple, p1: tuple) -> float:
        return float(path_cost.segment_integrals(values, rate, np.array([p0]),
                                                 np.array([p1]))[0])

    # along x = 1 between columns 0 and 1: max(10, 50) on row 0, max(20, 0) on row 1
    assert integral((1.0, 0.0), (1.0, 2.0)) == pytest.approx(0.5 + 0.2)
    # along the map's border x = 0: column 0 only
    assert integral((0.0, 2.0), (0.0, 0.0)) == pytest.approx(0.1 + 0.2)
    # along y = 1: max(10, 20) then max(50, 0)
    assert integral((0.0, 1.0), (2.0, 1.0)) == pytest.approx(0.2 + 0.5)
    # the diagonal through the corner (1, 1): cells (0, 0) and (1, 1), none of the others
    assert integral((0.0, 0.0), (2.0, 2.0)) == pytest.approx(math.sqrt(2) * (0.1 + 0.0))
    # inside one cell, off the lines
    assert integral((1.2, 0.5), (1.7, 0.5)) == pytest.approx(0.5 * 0.5)


def test_paths_sum_their_segments_and_points_off_the_map_are_clipped() -> None:
    values = _field(5)
    rate = rate_table(2.0, 0.0)
    rng = np.random.default_rng(1)
    interior = rng.uniform(0, 1, (6, 8)) * np.tile([9.0, 7.0], 4)
    start, goal = np.array([0.5, 0.5]), np.array([8.5, 6.5])
    pts = np.concatenate([np.broadcast_to(start, (6, 2)), interior,
                          np.broadcast_to(goal, (6, 2))], axis=1).reshape(6, -1, 2)
    per_segment = path_cost.segment_integrals(values, rate, pts[:, :-1].reshape(-1, 2),
                                              pts[:, 1:].reshape(-1, 2))
    expected = per_segment.reshape(6, -1).sum(axis=1)
    np.testing.assert_allclose(path_cost.path_integrals(values, rate, interior, start, goal),
                               expected, rtol=1e-12)
    off = path_cost.segment_integrals(values, rate, np.array([[-5.0, 3.5]]),
                                      np.array([[20.0, 3.5]]))
    inside = path_cost.segment_integrals(values, rate, np.array([[0.0, 3.5]]),
                                         np.array([[9.0, 3.5]]))
    assert off[0] == pytest.approx(inside[0])


def test_the_kernel_refuses_wrong_buffers_with_a_named_error() -> None:
    values = _field(0)
    rate = rate_table(1.0, 0.0)
    p = np.zeros((3, 2))
    out = np.empty(3)
    held = [sys.getrefcount(a) for a in (values, rate, p, out)]
    with pytest.raises(TypeError, match='values'):
        _path_cost.segment_integrals(values.astype(np.int16), rate, p, p, out)
    with pytest.raises(TypeError, match='rate'):
        _path_cost.segment_integrals(values, rate.astype(np.float32), p, p, out)
    with pytest.raises(ValueError, match='256'):
        _path_cost.segment_integrals(values, rate[:10], p, p, out)
    with pytest.raises(TypeError, match='p1'):
        _path_cost.segment_integrals(values, rate, p, p.T, out)
    with pytest.raises(ValueError, match='out'):
        _path_cost.segment_integrals(values, rate, p, p, np.empty(2))
    with pytest.raises(TypeError, match='out'):
        _path_cost.path_integrals(values, rate, p.reshape(1, -1), p[0], p[0],
                                  np.empty(1).view(np.int64))
    # A refused call holds no buffer: the arrays it had taken are released again.
    gc.collect()
    assert [sys.getrefcount(a) for a in (values, rate, p, out)] == held


def test_grid_keeps_values_only_when_a_free_cell_has_one() -> None:
    data = np.zeros((4, 5), dtype=np.int8)
    data[1, 1] = 100
    binary = Grid.from_occupancy_grid(data.reshape(-1), 5, 4, 1.0, 0.0, 0.0)
    assert binary.values is None
    data[2, 3] = 40
    data[0, 4] = -1
    costly = Grid.from_occupancy_grid(data.reshape(-1), 5, 4, 1.0, 0.0, 0.0,
                                      unknown_is_occupied=False)
    assert costly.values.dtype == np.uint8 and not costly.values.flags.writeable
    assert costly.values[2, 3] == 40 and costly.values[0, 4] == 255
    unknown_only = data.copy()
    unknown_only[2, 3] = 0
    occupied_unknown = Grid.from_occupancy_grid(unknown_only.reshape(-1), 5, 4, 1.0, 0.0, 0.0)
    assert occupied_unknown.values is None  # unknown is occupied: nothing left to cost
    with pytest.raises(InvalidMapError, match='values'):
        Grid(binary.occupied, binary.blocked, 1.0, values=np.zeros((4, 5), dtype=np.int16))


def test_unknown_cells_cost_unknown_cost_and_j_is_the_length_at_w_0() -> None:
    data = np.full((3, 6), -1, dtype=np.int8)
    grid = Grid.from_occupancy_grid(data.reshape(-1), 6, 3, 0.5, 0.0, 0.0,
                                    unknown_is_occupied=False)
    segment = (np.array([[0.25, 0.75]]), np.array([[2.75, 0.75]]))
    assert PathCost(grid, 2.0, 50.0).segments(*segment)[0] == pytest.approx(2.5 * 2.0)
    assert PathCost(grid, 2.0, 0.0).segments(*segment)[0] == pytest.approx(2.5)
    idle = PathCost(grid, 0.0, 50.0)
    assert not idle.active and idle.segments(*segment)[0] == 2.5


@pytest.mark.parametrize(('weight', 'unknown', 'message'), [
    (-1.0, 0.0, 'cost_weight'), (math.nan, 0.0, 'cost_weight'), (math.inf, 0.0, 'cost_weight'),
    (True, 0.0, 'cost_weight'), (1.0, 101.0, 'unknown_cost'), (1.0, 'x', 'unknown_cost')])
def test_bad_cost_settings_are_named(weight: object, unknown: object, message: str) -> None:
    assert message in path_cost.validate_cost_settings(weight, unknown)
