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

"""Exact collision test against an exact rational oracle, corner grazing included."""

from collections.abc import Iterator
import contextlib
from fractions import Fraction
import gc
import math
import sys

from hypothesis import given, settings, strategies as st
from igwo_planner import collision
from igwo_planner.collision import (path_collides, path_obstacle_counts, points_collide,
                                    segment_obstacle_counts, segments_collide)
from igwo_planner.grid import Grid
import numpy as np
import pytest


def _touches(p: tuple, q: tuple, col: int, row: int) -> bool:
    """Return whether closed segment p-q meets the closed square of a cell, exactly."""
    t0, t1 = Fraction(0), Fraction(1)
    for start, delta, low in ((p[0], q[0] - p[0], col), (p[1], q[1] - p[1], row)):
        if delta == 0:
            if start < low or start > low + 1:
                return False
            continue
        a, b = (low - start) / delta, (low + 1 - start) / delta
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
        if t0 > t1:
            return False
    return True


def _oracle(blocked: np.ndarray, p: np.ndarray, q: np.ndarray) -> int:
    """Distinct blocked cells a segment (cell units, exact rationals) touches."""
    pf = (Fraction(p[0]), Fraction(p[1]))
    qf = (Fraction(q[0]), Fraction(q[1]))
    lo = np.floor(np.minimum(p, q)).astype(int) - 1
    hi = np.floor(np.maximum(p, q)).astype(int) + 1
    rows, cols = np.nonzero(blocked)
    keep = (cols >= lo[0]) & (cols <= hi[0]) & (rows >= lo[1]) & (rows <= hi[1])
    return sum(_touches(pf, qf, c, r) for r, c in zip(rows[keep], cols[keep], strict=True))


BACKENDS = ('compiled', 'numpy')


@contextlib.contextmanager
def _backend(name: str) -> Iterator[None]:
    """Run the collision test with the compiled loops (_collision.c) or with the numpy code."""
    saved = collision.COMPILED
    collision.COMPILED = name == 'compiled'
    try:
        yield
    finally:
        collision.COMPILED = saved


def _random_segments(rng: np.random.Generator, width: int, height: int, count: int,
                     denominator: int) -> tuple[np.ndarray, np.ndarray]:
    """Segments on a 1/denominator lattice (exact in float), many axis-aligned or points."""
    size = np.array([width, height]) * denominator
    p0 = rng.integers(0, size + 1, (count, 2)) / denominator
    p1 = rng.integers(0, size + 1, (count, 2)) / denominator
    p1[::4, 0] = p0[::4, 0]
    p1[1::5, 1] = p0[1::5, 1]
    p1[2::7] = p0[2::7]
    return p0, p1


@pytest.mark.parametrize('backend', BACKENDS)
@settings(deadline=None, max_examples=40)
@given(seed=st.integers(0, 10 ** 6), denominator=st.sampled_from([1, 2, 4]))
def test_counts_match_exact_oracle(backend: str, seed: int, denominator: int) -> None:
    rng = np.random.default_rng(seed)
    width, height = rng.integers(1, 10, 2)
    blocked = rng.random((height, width)) < rng.random()
    grid = Grid.from_mask(blocked, 1.0)
    p0, p1 = _random_segments(rng, width, height, 40, denominator)
    with _backend(backend):
        got = segment_obstacle_counts(grid, p0, p1)
    expected = [_oracle(blocked, a, b) for a, b in zip(p0, p1, strict=True)]
    assert got.tolist() == expected


def test_compiled_and_numpy_agree_bit_for_bit() -> None:
    # Same arithmetic in both: identical counts (and segment lengths) on batches with
    # lattice points, near-parallel and near-degenerate segments.
    rng = np.random.default_rng(4)
    for _ in range(30):
        width, height = rng.integers(1, 200, 2)
        grid = Grid.from_mask(rng.random((height, width)) < rng.random() * 0.3, 1.0)
        size = np.array([width, height])
        denominator = rng.choice([1, 4, 1024])
        p0 = rng.integers(0, size * denominator + 1, (300, 2)) / denominator
        p1 = rng.integers(0, size * denominator + 1, (300, 2)) / denominator
        p1[::3] = np.clip(p0[::3] + rng.normal(0.0, 1e-7, p0[::3].shape), 0, size)
        interior = rng.random((20, 6)) * np.tile(size, 3)
        interior[0, 0] = -1.0  # off the map
        results = []
        for backend in BACKENDS:
            with _backend(backend):
                results.append(segment_obstacle_counts(grid, p0, p1))
                results.append(collision.cell_path_counts(grid, interior, p0[0], p1[0])[1])
        assert np.array_equal(results[0], results[2]), 'segments'
        assert np.array_equal(results[1], results[3]), 'paths'


def test_world_coordinates_off_the_map_count_alike_compiled_and_numpy() -> None:
    # The compiled entry converts world -> cell units, clips points off the map (NaN, inf,
    # beyond the border) and adds the extra contact itself: it must match the numpy path
    # point for point, on a map whose origin and resolution are not round numbers.
    rng = np.random.default_rng(12)
    grid = Grid.from_mask(rng.random((37, 53)) < 0.1, 0.05, origin_x=-1.3, origin_y=2.7)
    xmin, xmax, ymin, ymax = grid.extent
    n = 400
    p0 = np.column_stack([rng.uniform(xmin - 0.5, xmax + 0.5, n),
                          rng.uniform(ymin - 0.5, ymax + 0.5, n)])
    p1 = np.column_stack([rng.uniform(xmin - 0.5, xmax + 0.5, n),
                          rng.uniform(ymin - 0.5, ymax + 0.5, n)])
    p0[::9] = [xmax, ymin]  # on the border (inside, closed extent)
    p1[::11, 0] = np.nan
    p1[::13, 1] = np.inf
    p0[::17, 0] = -np.inf
    counts = []
    for backend in BACKENDS:
        with _backend(backend):
            counts.append(segment_obstacle_counts(grid, p0, p1))
    assert np.array_equal(counts[0], counts[1])
    outside = ~(grid.contains(p0) & grid.contains(p1))
    assert outside.sum() > 100 and np.all(counts[0][outside] >= 1)


def test_the_compiled_loops_refuse_bad_arguments_with_a_clear_error() -> None:
    # The C extension reads raw buffers: a wrong dtype or shape, or a start or goal off the
    # map, must be an exception naming the problem, never an out-of-bounds read.
    grid = Grid.from_mask(np.zeros((5, 6), dtype=bool), 1.0)
    tables = collision._tables(grid)
    args = (tables.flat, tables.blocks, float(tables.stride), float(tables.col_offset), 6.0, 5.0)
    ends, out = np.zeros((2, 2)), np.zeros(2, dtype=np.int64)
    native = collision._collision
    arrays = (tables.flat, tables.blocks, tables.frame, ends, out)
    held = [sys.getrefcount(a) for a in arrays]
    with pytest.raises(TypeError, match='table'):
        native.world_segment_counts(tables.flat.astype(np.int32), *args[1:], tables.frame,
                                    ends, ends, out, False)
    with pytest.raises(TypeError, match='out'):
        native.world_segment_counts(*args, tables.frame, ends, ends, np.zeros(2), False)
    with pytest.raises(ValueError, match='p0'):
        native.world_segment_counts(*args, tables.frame, np.zeros((2, 3)), ends, out, False)
    with pytest.raises(ValueError, match='frame'):
        native.world_segment_counts(*args, tables.frame[:6].copy(), ends, ends, out, False)
    with pytest.raises(ValueError, match='outside the map'):
        native.path_counts(*args[:4], np.zeros((2, 4)), np.array([9.0, 1.0]), np.zeros(2),
                           np.array([6.0, 5.0]), np.zeros(2), out)
    # the good calls work; an end point off the map is clipped and counts one contact
    far = np.array([[1.0, 1.0], [7.0, 9.0]])
    native.world_segment_counts(*args, tables.frame, ends, far, out, False)
    assert out.tolist() == [0, 1]
    # A refused call holds no buffer: the arrays it had taken are released again.
    gc.collect()
    assert [sys.getrefcount(a) for a in arrays] == held


def test_batches_split_over_threads_on_a_large_map_match_numpy() -> None:
    # Above _collision.c's PARALLEL_MIN_CELLS (1e6 cells) path and segment batches are
    # shared out over threads, interleaved; each item must still get its own result.
    rng = np.random.default_rng(8)
    width, height = 1200, 1000
    blocked = rng.random((height, width)) < 0.002
    blocked[rng.integers(0, height, 20), :] |= rng.random((20, width)) < 0.6
    grid = Grid.from_mask(blocked, 1.0)
    interior = rng.random((41, 14)) * np.tile([width, height], 7)
    interior[::5] = np.round(interior[::5])  # lattice points: corner and edge decisions
    interior[7, 3] = np.nan  # off the map: clipped, one extra contact
    start, goal = np.array([3.5, 4.0]), np.array([width - 2.0, height - 7.25])
    results = []
    for backend in BACKENDS:
        with _backend(backend):
            results.append(collision.cell_path_counts(grid, interior, start, goal))
    assert np.array_equal(results[0][1], results[1][1])
    assert np.allclose(results[0][0], results[1][0], rtol=1e-12)
    alone = [collision.cell_path_counts(grid, row[None], start, goal)[1][0] for row in interior]
    assert results[0][1].tolist() == alone  # one path per call: never split
    p0, p1 = _random_segments(rng, width, height, 500, 4)
    counts = []
    for backend in BACKENDS:
        with _backend(backend):
            counts.append(segment_obstacle_counts(grid, p0, p1))
    assert np.array_equal(counts[0], counts[1])
    assert np.array_equal(segments_collide(grid, p0, p1), counts[1] > 0)


@settings(deadline=None, max_examples=15)
@given(seed=st.integers(0, 10 ** 6), density=st.sampled_from([0.0005, 0.003, 0.02]))
def test_chunk_skipping_is_exact_on_long_segments(seed: int, density: float) -> None:
    # The compiled kernel skips chunks of bands whose block box is free; the numpy code
    # walks every band.  On a big sparse grid (long segments: many chunks, most skipped,
    # some grazing a block with a blocked cell just off the segment) both must give the
    # same counts, and a sample must match the exact oracle.
    rng = np.random.default_rng(seed)
    width, height = rng.integers(300, 700, 2)
    blocked = rng.random((height, width)) < density
    blocked[rng.integers(0, height, 3), :] |= rng.random((3, width)) < 0.5  # wall pieces
    grid = Grid.from_mask(blocked, 1.0)
    p0, p1 = _random_segments(rng, width, height, 400, int(rng.choice([1, 4, 1024])))
    p1[3::11] = np.clip(p0[3::11] + rng.normal(0.0, 1e-7, p0[3::11].shape),
                        0, [width, height])  # near-degenerate
    p1[5::13, 0] = p0[5::13, 0] + 1e-10  # within EPS of vertical
    p1[5::13] = np.clip(p1[5::13], 0, [width, height])
    counts = []
    for backend in BACKENDS:
        with _backend(backend):
            counts.append(segment_obstacle_counts(grid, p0, p1))
    assert np.array_equal(counts[0], counts[1])
    lattice = np.setdiff1d(np.arange(400), np.r_[3:400:11, 5:400:13])  # no EPS decisions
    sample = rng.choice(lattice, 8, replace=False)
    assert [int(counts[0][i]) for i in sample] == [
        _oracle(blocked, p0[i], p1[i]) for i in sample]


def test_one_batch_of_many_long_segments_on_a_big_grid() -> None:
    # Thousands of segments in one call (large flat indices), endpoints on the lattice so
    # that every corner crossing is exact: the batch must equal the oracle segment by
    # segment, and splitting the batch must not change anything.
    rng = np.random.default_rng(11)
    width, height = 300, 170
    blocked = rng.random((height, width)) < 0.01
    grid = Grid.from_mask(blocked, 1.0)
    p0, p1 = _random_segments(rng, width, height, 3000, 1)
    batch = segment_obstacle_counts(grid, p0, p1)
    split = np.concatenate([segment_obstacle_counts(grid, p0[i:i + 7], p1[i:i + 7])
                            for i in range(0, 3000, 7)])
    assert np.array_equal(batch, split)
    sample = rng.choice(3000, 60, replace=False)
    assert [int(batch[i]) for i in sample] == [_oracle(blocked, p0[i], p1[i]) for i in sample]


def test_corner_grazing() -> None:
    # Two blocked cells touching only at the corner (2, 2): cells (1, 1) and (2, 2).
    blocked = np.zeros((4, 4), dtype=bool)
    blocked[1, 1] = blocked[2, 2] = True
    grid = Grid.from_mask(blocked, 1.0)
    through_pinch = ([1.0, 3.0], [3.0, 1.0])  # the anti-diagonal through (2, 2)
    grazing_corner = ([0.0, 1.0], [1.5, 2.5])  # y = x + 1: only corner (1, 2) of cell (1, 1)
    along_edge = ([0.5, 1.0], [0.9, 1.0])  # on y = 1, left of cell (1, 1)
    near_miss = ([0.0, 1.0 + 1e-6], [1.5, 2.5 + 1e-6])  # the same line a hair higher
    cases = (through_pinch, grazing_corner, along_edge, near_miss)
    p0 = np.array([case[0] for case in cases])
    p1 = np.array([case[1] for case in cases])
    assert segment_obstacle_counts(grid, p0, p1).tolist() == [2, 1, 0, 0]
    # along_edge runs on y = 1 from x 0.5 to 0.9: it touches cells (0, 0) and (0, 1) only;
    # extended to x = 1 it reaches the corner of cell (1, 1).
    assert segments_collide(grid, [0.5, 1.0], [1.0, 1.0])
    assert not segments_collide(grid, [0.5, 1.0], [1.0 - 1e-6, 1.0])


def test_corner_grazing_in_world_coordinates() -> None:
    # The same pinch on a map with a ROS-like origin and resolution: world -> cell rounding
    # must not open a gap (the tolerance errs on the safe side).
    blocked = np.zeros((40, 40), dtype=bool)
    blocked[10, 10] = blocked[11, 11] = True
    grid = Grid.from_mask(blocked, 0.05, origin_x=-10.0, origin_y=-10.0)
    corner = np.array([-10.0 + 11 * 0.05, -10.0 + 11 * 0.05])
    direction = np.array([1.0, -1.0]) * 0.3
    assert segments_collide(grid, corner - direction, corner + direction)
    # Passing by the corner on the free side, a hair away, is free.
    shift = np.array([0.05, 0.05]) * 1e-6
    assert not segments_collide(grid, corner + shift + np.array([-0.3, 0.3]),
                                corner + shift + np.array([0.3, 0.3]))


def test_sampling_would_miss_what_the_exact_test_finds() -> None:
    # A segment clipping 0.02 cells off a cell corner: sampling every 0.7 cells skips it.
    blocked = np.zeros((3, 3), dtype=bool)
    blocked[1, 1] = True
    grid = Grid.from_mask(blocked, 1.0)
    p0, p1 = np.array([0.25, 1.23]), np.array([1.75, 2.73])  # y = x + 0.98 cuts corner (1, 2)
    t = np.linspace(0.0, 1.0, 4)[:, None]
    samples = p0 + t * (p1 - p0)
    assert not grid.blocked[samples[:, 1].astype(int).clip(0, 2),
                            samples[:, 0].astype(int).clip(0, 2)].any()
    assert segments_collide(grid, p0, p1)


def test_obstacle_count_is_blocked_cells_per_segment() -> None:
    blocked = np.zeros((3, 8), dtype=bool)
    blocked[1, 2:5] = True  # a 3-cell wall
    grid = Grid.from_mask(blocked, 1.0)
    assert segment_obstacle_counts(grid, [0.5, 1.5], [7.5, 1.5]) == 3
    # Two segments meeting at a waypoint inside the wall: the cell counts for both.
    path = np.array([[0.5, 1.5], [3.5, 1.5], [7.5, 1.5]])
    assert path_obstacle_counts(grid, path) == 4
    assert path_obstacle_counts(grid, path[None]).tolist() == [4]


def test_map_border_and_outside() -> None:
    grid = Grid.from_mask(np.zeros((4, 4), dtype=bool), 1.0)
    assert not segments_collide(grid, [0.0, 0.0], [4.0, 0.0])  # along the border: allowed
    assert not segments_collide(grid, [0.0, 0.0], [4.0, 4.0])
    assert segments_collide(grid, [0.5, 0.5], [4.5, 0.5])  # leaves the map
    assert segments_collide(grid, [math.nan, 0.5], [1.0, 1.0])
    assert segment_obstacle_counts(grid, [0.5, 0.5], [-1.0, 0.5]) == 1


def test_points_and_paths() -> None:
    blocked = np.zeros((3, 3), dtype=bool)
    blocked[1, 1] = True
    grid = Grid.from_mask(blocked, 1.0)
    # On the edge shared with the blocked cell: the cell lookup says free, contact says no.
    assert grid.is_free([0.999999, 1.5]) and grid.is_free([1.0, 0.5])
    assert points_collide(grid, [[1.0, 1.5], [0.5, 0.5], [1.0, 1.0], [0.99, 1.5]]).tolist() \
        == [True, False, True, False]
    assert path_collides(grid, np.zeros((0, 2)))
    assert not path_collides(grid, [[0.5, 0.5], [2.5, 0.5], [2.5, 2.5]])
    assert path_collides(grid, [[0.5, 0.5], [2.5, 2.5]])
    assert not path_collides(grid, [[0.5, 0.5]])
    with pytest.raises(ValueError):
        path_obstacle_counts(grid, np.zeros(3))


def test_invalid_pose_indices_name_the_poses_on_and_before_blocked_cells() -> None:
    blocked = np.zeros((5, 5), dtype=bool)
    blocked[2, 2] = True
    grid = Grid.from_mask(blocked, 1.0)
    # 0 -> 1 free; 1 -> 2 crosses the block; 2 lies on it; 3 -> 4 free; 4 is off the map.
    path = [[0.5, 0.5], [0.5, 2.5], [2.5, 2.5], [4.5, 4.5], [6.0, 4.5]]
    assert collision.invalid_pose_indices(grid, path).tolist() == [1, 2, 3, 4]
    good = [[0.5, 0.5], [4.5, 0.5], [4.5, 4.5]]
    assert collision.invalid_pose_indices(grid, good).size == 0
    assert collision.invalid_pose_indices(grid, [[2.5, 2.5]]).tolist() == [0]
    assert collision.invalid_pose_indices(grid, [[math.nan, 0.5], [0.5, 0.5]]).tolist() == [0]
    assert collision.invalid_pose_indices(grid, np.zeros((0, 2))).size == 0


@given(st.lists(st.tuples(st.floats(-1.0, 6.0), st.floats(-1.0, 6.0)), min_size=1,
                max_size=8))
def test_a_path_is_valid_exactly_when_it_does_not_collide(points: list) -> None:
    blocked = np.zeros((5, 5), dtype=bool)
    blocked[1:3, 2] = True
    grid = Grid.from_mask(blocked, 1.0)
    bad = collision.invalid_pose_indices(grid, points)
    assert (bad.size > 0) == path_collides(grid, points)
    pts = np.asarray(points)
    for i in bad:  # each listed pose is on a blocked cell or starts a colliding segment
        assert points_collide(grid, pts[i]) or (
            i + 1 < len(pts) and segments_collide(grid, pts[i], pts[i + 1]))


def test_shapes_broadcast() -> None:
    grid = Grid.from_mask(np.zeros((5, 5), dtype=bool), 1.0)
    out = segment_obstacle_counts(grid, np.zeros((2, 3, 2)) + 0.5, [4.5, 4.5])
    assert out.shape == (2, 3)


def test_almost_parallel_segments_cross_lines_in_the_right_place() -> None:
    # Rise 2 ** -22 over 1024 cells (dyadic, exact in float): the segment crosses y = 2
    # exactly at x = 512, although d(long) / d(band) is 2 ** 32.
    blocked = np.zeros((4, 1024), dtype=bool)
    grid = Grid.from_mask(blocked, 1.0)
    p0, p1 = [0.0, 2.0 - 2.0 ** -23], [1024.0, 2.0 + 2.0 ** -23]
    expected = {(511, 2): 1, (510, 2): 0, (512, 1): 1, (513, 1): 0, (700, 2): 1, (300, 1): 1,
                (300, 2): 0, (700, 1): 0}
    for (col, row), count in expected.items():
        cells = blocked.copy()
        cells[row, col] = True
        assert segment_obstacle_counts(Grid.from_mask(cells, 1.0), p0, p1) == count, (col, row)
    assert segment_obstacle_counts(grid, p0, p1) == 0
    # A subnormal rise (its slope overflows a float) is taken as parallel: still tested.
    cells = blocked.copy()
    cells[0, 300] = True
    assert segments_collide(Grid.from_mask(cells, 1.0), [0.2, 5e-324], [999.5, 0.0])


@pytest.mark.parametrize('large', [False, True])
def test_first_free_detours_and_last_free_match_the_full_batch(large: bool) -> None:
    # The early-stopping searches give what testing every segment and picking from the
    # results gives, compiled or numpy, on a small map and on one above the thread
    # threshold (chunked walks).
    rng = np.random.default_rng(11)
    width, height = (1500, 900) if large else (40, 30)
    blocked = rng.random((height, width)) < (0.0005 if large else 0.08)
    blocked[rng.integers(0, height, 12), :] |= rng.random((12, width)) < 0.7
    grid = Grid.from_mask(blocked, 0.5)
    size = np.array([width, height]) * 0.5
    k, c = 60, 9
    a, b = rng.random((k, 2)) * size, rng.random((k, 2)) * size
    via = a[:, None] + rng.normal(0.0, 2.0, (k, c, 2))  # some off the map
    order = np.argsort(rng.random((k, c)), axis=1)
    flat = via.reshape(-1, 2)
    bad = segments_collide(grid, np.repeat(a, c, axis=0), flat) | segments_collide(
        grid, np.repeat(b, c, axis=0), flat)
    free_in_order = ~np.take_along_axis(bad.reshape(k, c), order, axis=1)
    expected = [int(order[i, np.argmax(row)]) if row.any() else -1
                for i, row in enumerate(free_in_order)]
    assert -1 in expected and any(e >= 0 for e in expected)  # both outcomes exercised
    free_cells = np.argwhere(~grid.blocked)[:, ::-1]
    origin = grid.cell_to_world(free_cells[rng.integers(len(free_cells))])
    targets = np.clip(origin + rng.normal(0.0, 1.0, (40, 2)) * size / 6, 0.0, size)
    visible = np.flatnonzero(~segments_collide(grid, np.broadcast_to(origin, targets.shape),
                                               targets))
    assert 0 < visible.size < 40
    for backend in BACKENDS:
        with _backend(backend):
            assert collision.first_free_detours(grid, a, b, via, order).tolist() == expected
            assert collision.last_free(grid, origin, targets) == visible[-1]
            assert collision.last_free(grid, origin, targets[:0]) == -1


def test_count_limits_stop_only_counts_above_them() -> None:
    # A path whose nO is at most its limit gets its exact nO; one above gets a count above
    # the limit (the compiled walk stops there); lengths are exact either way.
    rng = np.random.default_rng(12)
    width, height = 1200, 1000
    blocked = rng.random((height, width)) < 0.01
    blocked[rng.integers(0, height, 30), :] = True
    grid = Grid.from_mask(blocked, 1.0)
    interior = rng.random((60, 10)) * np.tile([width, height], 5)
    start, goal = np.array([3.5, 4.0]), np.array([width - 2.0, height - 7.25])
    exact = collision.cell_path_counts(grid, interior, start, goal)[1]
    base = rng.uniform(-5.0, 2.0 * exact.max(), exact.size) + 1e-3 * 4000.0
    base[:5] = -1.0
    for backend in BACKENDS:
        with _backend(backend):
            length = collision.cell_path_counts(grid, interior, start, goal)[0]
            got_length, got = collision.cell_path_counts(grid, interior, start, goal, base,
                                                         1e-3)
        assert np.array_equal(got_length, length)
        limits = collision.count_limits(base, 1e-3, length)
        assert limits.min() == 0 and np.array_equal(
            limits, np.maximum(np.floor(base - 1e-3 * length), 0))
        within = exact <= limits
        assert np.array_equal(got[within], exact[within])
        assert np.all(got[~within] > limits[~within]) and np.all(got <= exact)
        if backend == 'compiled':
            assert (got < exact).any()  # the compiled walk did stop early somewhere
    with pytest.raises(ValueError, match='count_limits'):
        collision.cell_path_counts(grid, interior, start, goal, np.full(60, np.nan))
