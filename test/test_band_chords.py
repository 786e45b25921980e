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

"""The chord-in-band test: compiled equals numpy, and never accepts what GEOS rejects."""

from __future__ import annotations

import gc
from pathlib import Path
import sys

from igwo_planner import _band_chords, band_chords, fence, mapfile
from igwo_planner.band_chords import BoundaryIndex
from igwo_planner.nested_polygon import _boundary_index
import numpy as np
import pytest
from scipy import ndimage
import shapely

ROOT = Path(__file__).resolve().parents[1]


def staircase_band(rng: np.random.Generator, origin: tuple[float, float]) -> shapely.Polygon:
    """Return a box minus blobs of 0.05 m cells: a polygon with holes, as the maps' bands."""
    blobs = ndimage.binary_dilation(rng.random((24, 24)) < 0.03, iterations=1)
    blobs[[0, -1], :] = blobs[:, [0, -1]] = False
    rows, cols = np.nonzero(blobs)
    cells = shapely.box(cols * 0.05, rows * 0.05, cols * 0.05 + 0.05, rows * 0.05 + 0.05)
    band = shapely.difference(shapely.box(0.0, 0.0, 1.2, 1.2), shapely.union_all(cells))
    return shapely.affinity.translate(band, *origin)


def round_band(rng: np.random.Generator) -> shapely.Polygon:
    """Return a star-shaped polygon minus a few discs: slanted edges and holes."""
    angle = np.sort(rng.uniform(0.0, 2.0 * np.pi, 14))
    radius = rng.uniform(1.0, 2.0, 14)
    star = shapely.Polygon(np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]))
    discs = shapely.buffer(shapely.points(rng.uniform(-0.7, 0.7, (4, 2))), 0.15, quad_segs=3)
    return shapely.difference(shapely.make_valid(star), shapely.union_all(discs))


def index_of(bands: list[shapely.Geometry]) -> BoundaryIndex:
    return _boundary_index(np.array(bands, dtype=object))


def awkward_chords(rng: np.random.Generator, band: shapely.Geometry, count: int,
                   eps: float) -> np.ndarray:
    """
    Return chords (count, 4) between points that make the predicate's edge cases.

    Corners of the band, points on its edges, corners pushed off by fractions and multiples
    of eps, and points anywhere in its box; chords along a side (two corners of one ring in
    a row) and a side's line carried on through its corner.
    """
    corners, ring = shapely.get_coordinates(shapely.get_rings(shapely.get_parts(band)),
                                            return_index=True)
    side = np.flatnonzero(ring[1:] == ring[:-1])
    at = rng.uniform(0.0, 1.0, (len(side), 1))
    on_edges = corners[side] + at * (corners[side + 1] - corners[side])
    pushed = corners + rng.choice([-3.0, -0.5, 0.0, 0.5, 3.0], corners.shape) * eps
    x0, y0, x1, y1 = shapely.bounds(band)
    anywhere = rng.uniform([x0, y0], [x1, y1], (4 * len(corners), 2))
    pool = np.concatenate([corners, on_edges, pushed, anywhere])
    chords = pool[rng.integers(0, len(pool), (count, 2))].reshape(count, 4)
    along = rng.choice(side, count // 8)
    chords[:along.size] = np.concatenate([corners[along], corners[along + 1]], axis=1)
    beyond = rng.choice(side, count // 8)
    through = corners[beyond + 1] + 0.5 * (corners[beyond + 1] - corners[beyond])
    chords[along.size:along.size + beyond.size] = np.concatenate(
        [corners[beyond], through], axis=1)
    return chords


def random_case(seed: int) -> tuple[list[shapely.Geometry], np.ndarray, np.ndarray]:
    """Return (bands, problem per chord, chords (n, 4)) of three bands."""
    rng = np.random.default_rng(seed)
    bands = [staircase_band(rng, (-3.7, 12.1)), round_band(rng),
             staircase_band(rng, (250.0, -40.0))]
    eps = index_of(bands).eps
    parts = [awkward_chords(rng, band, 600, eps) for band in bands]
    problem = np.repeat(np.arange(len(bands)), [len(p) for p in parts])
    return bands, problem, np.concatenate(parts)


def with_backend(compiled: bool, index: BoundaryIndex, problem: np.ndarray,
                 chords: np.ndarray) -> np.ndarray:
    saved = band_chords.COMPILED
    band_chords.COMPILED = compiled
    try:
        return index.clear(problem, chords[:, :2], chords[:, 2:])
    finally:
        band_chords.COMPILED = saved


@pytest.mark.parametrize('seed', range(6))
def test_the_compiled_walk_answers_as_the_numpy_reference(seed: int) -> None:
    bands, problem, chords = random_case(seed)
    index = index_of(bands)
    compiled = with_backend(True, index, problem, chords)
    np.testing.assert_array_equal(compiled, with_backend(False, index, problem, chords))
    assert 0.02 < compiled.mean() < 0.98  # both answers are tested


def test_a_segment_is_listed_in_the_cell_of_every_point_within_eps_of_it() -> None:
    # Lattice ends put segments on cell borders and corners (and on the grid's own), where
    # rounding to a cell is decided; points eps / 2 off them on every side must find them.
    rng = np.random.default_rng(7)
    eps = 1e-3
    ends = rng.integers(0, 8, (400, 4)).astype(float)
    ends[200:] = np.clip(ends[200:] + rng.uniform(-0.5, 0.5, (200, 4)), 0.0, 8.0)
    frame, shape = np.array([[0.0, 0.0, 1.0]] * 400), np.array([[8, 8]] * 400)
    segment, cell = band_chords._cells_touched(frame, shape, ends, eps)
    at = rng.uniform(0.0, 1.0, (400, 9, 1))
    off = np.stack(np.meshgrid([-0.5, 0.0, 0.5], [-0.5, 0.0, 0.5]), axis=-1).reshape(9, 2)
    points = ends[:, None, :2] + at * (ends[:, None, 2:] - ends[:, None, :2]) + off * eps
    points[:, 0] = ends[:, :2] + off[0] * eps  # the first end itself, pushed off
    column, row = np.clip(np.floor(points), 0, 7).astype(np.int64).transpose(2, 0, 1)
    wanted = np.arange(400)[:, None] * 64 + row * 8 + column
    assert np.isin(wanted, segment * 64 + cell).all()


def covered(bands: list[shapely.Geometry], problem: np.ndarray, chords: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """Return (GEOS covers each chord, its first end lies in the closed band)."""
    geometry = np.array(bands, dtype=object)[problem]
    return (shapely.covers(geometry, shapely.linestrings(chords.reshape(-1, 2, 2))),
            shapely.covers(geometry, shapely.points(chords[:, :2])))


@pytest.mark.parametrize('seed', range(6))
def test_a_clear_chord_from_the_band_is_one_geos_covers_and_away_from_the_boundary_all_are(
        seed: int) -> None:
    bands, problem, chords = random_case(seed)
    index = index_of(bands)
    clear = index.clear(problem, chords[:, :2], chords[:, 2:])
    covers, starts_in = covered(bands, problem, chords)
    assert not np.any(clear & starts_in & ~covers)
    boundary = shapely.boundary(np.array(bands, dtype=object))[problem]
    gap = shapely.distance(boundary, shapely.linestrings(chords.reshape(-1, 2, 2)))
    away = starts_in & (gap > 2.0 * index.eps)  # in the band, not touching its boundary
    assert clear[away].all()  # exact there
    assert not np.any(clear[gap <= 0.5 * index.eps])
    # Not vacuous: many chords of each kind (away, leaving the band, touching it).
    assert min(away.sum(), (starts_in & ~covers).sum(), (covers & ~away).sum()) > 50


def test_touching_the_boundary_is_not_clear_and_a_little_room_is() -> None:
    band = shapely.difference(shapely.box(0.0, 0.0, 4.0, 4.0), shapely.box(1.0, 1.0, 2.0, 2.0))
    index = index_of([band])
    eps = index.eps
    chords = np.array([
        [0.5, 0.5, 3.5, 3.5],  # through the hole
        [0.5, 0.5, 0.5, 3.5],  # in the band
        [0.5, 1.5, 1.5, 0.5],  # touches the hole's corner (1, 1)
        [0.0, 0.0, 4.0, 0.0],  # along the outer side
        [0.5, 0.5, 1.0, 1.0 + 0.5],  # ends on the hole's side
        [0.5, 1.0 - 0.5 * eps, 3.0, 1.0 - 0.5 * eps],  # within eps below the hole
        [0.5, 1.0 - 10.0 * eps, 3.0, 1.0 - 10.0 * eps],  # just clear of it
        [0.5, 0.5, 1.0 - 10.0 * eps, 2.5],  # beside the hole's left side
        [3.0, 3.0, 5.0, 3.0],  # leaves the outer box
        [np.nan, 0.5, 0.5, 0.5],
        [0.5, 0.5, np.inf, 0.5],
    ])
    expected = [False, True, False, False, False, False, True, True, False, False, False]
    problem = np.zeros(len(chords), dtype=np.int64)
    for compiled in (True, False):
        assert with_backend(compiled, index, problem, chords).tolist() == expected
    covers, _ = covered([band], problem[:9], chords[:9])
    assert covers[[2, 3, 4, 5]].all()  # GEOS accepts the touching ones: conservative


def test_a_band_in_pieces_holds_chords_within_a_piece_only() -> None:
    pieces = shapely.union(shapely.box(0.0, 0.0, 1.0, 1.0), shapely.box(2.0, 0.0, 3.0, 1.0))
    band = shapely.difference(pieces, shapely.box(2.4, 0.4, 2.6, 0.6))
    chords = np.array([[0.2, 0.2, 0.8, 0.8], [2.1, 0.1, 2.9, 0.2], [0.5, 0.5, 2.5, 0.9],
                       [2.1, 0.1, 2.9, 0.9]])
    clear = index_of([band]).clear(np.zeros(4, dtype=np.int64), chords[:, :2], chords[:, 2:])
    assert clear.tolist() == [True, True, False, False]  # the last crosses the hole


def test_an_empty_band_holds_no_chord() -> None:
    index = index_of([shapely.Polygon(), shapely.box(0.0, 0.0, 1.0, 1.0)])
    chords = np.array([[0.2, 0.2, 0.8, 0.8], [0.2, 0.2, 0.8, 0.8]])
    assert index.clear(np.array([0, 1]), chords[:, :2], chords[:, 2:]).tolist() == [False, True]


def kernel_arguments(index: BoundaryIndex, problem: np.ndarray, chords: np.ndarray
                     ) -> list[object]:
    return [index.segments, index.box, index.frame, index.shape, index.cell_first,
            index.cell_start, index.items, problem, chords, index.eps,
            np.empty(len(problem), dtype=bool)]


def test_a_wrong_dtype_is_a_type_error_and_a_bad_number_a_value_error() -> None:
    index = index_of([shapely.box(0.0, 0.0, 1.0, 1.0)])
    chords = np.array([[0.2, 0.2, 0.8, 0.8]])
    problem = np.zeros(1, dtype=np.int64)
    good = kernel_arguments(index, problem, chords)
    _band_chords.clear(*good)
    assert good[-1].tolist() == [True]
    held = [sys.getrefcount(a) for a in good]
    wrong_dtypes = ((0, index.segments.astype(np.float32)), (6, index.items.astype(np.int32)),
                    (7, problem.astype(np.int32)), (8, chords.astype(np.float32)),
                    (10, np.empty(1)), (8, chords.tolist()), (8, np.asfortranarray(
                        np.repeat(chords, 2, axis=0))[:, ::2]))
    names = ('segments', 'box', 'frame', 'shape', 'cell_first', 'cell_start', 'items',
             'problem', 'chords', 'eps', 'out')
    for position, wrong in wrong_dtypes:
        arguments = list(good)
        arguments[position] = wrong
        with pytest.raises(TypeError, match=names[position]):
            _band_chords.clear(*arguments)
    wrong_values = ((7, np.array([1])), (7, np.array([-1])), (8, chords.T.copy()),
                    (6, index.items + len(index.segments)), (10, np.empty(2, dtype=bool)),
                    (2, index.frame * [1.0, 1.0, 0.0]), (3, index.shape * 1000))
    for position, wrong in wrong_values:
        arguments = list(good)
        arguments[position] = wrong
        with pytest.raises(ValueError):
            _band_chords.clear(*arguments)
    # A refused call holds no buffer: the arrays it had taken are released again.
    del arguments
    gc.collect()
    assert [sys.getrefcount(a) for a in good] == held
    with pytest.raises(ValueError):
        index.clear(np.array([3]), chords[:, :2], chords[:, 2:])


@pytest.mark.parametrize('name', ['demo.yaml', 'tb3_sandbox.yaml', 'depot.yaml'])
def test_on_the_maps_every_chord_the_walks_ask_about_is_judged_as_geos_does_or_refused(
        name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    asked: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    problems: list[tuple[np.ndarray, np.ndarray]] = []
    ask = BoundaryIndex.clear

    def recorded_clear(self: BoundaryIndex, problem: np.ndarray, starts: np.ndarray,
                       ends: np.ndarray) -> np.ndarray:
        answer = ask(self, problem, starts, ends)
        asked.append((np.concatenate([starts, ends], axis=1), problem, answer))
        return answer

    nest = fence.nested_polygons

    def recorded_nest(inners: np.ndarray, outers: np.ndarray, *args: float) -> list:
        problems.append((inners, outers))
        return nest(inners, outers, *args)

    monkeypatch.setattr(BoundaryIndex, 'clear', recorded_clear)
    monkeypatch.setattr(fence, 'nested_polygons', recorded_nest)
    fence.build_fence(mapfile.load_grid(ROOT / 'maps' / name, inflation_radius=0.2),
                      max_vertices=10 ** 6)
    ((inners, outers),) = problems
    chords, problem, clear = (np.concatenate(parts) for parts in zip(*asked, strict=True))
    covers, starts_in = covered(list(shapely.difference(outers, inners)), problem, chords)
    assert starts_in.all()  # the walks' chords start in the closed band, by construction
    assert not np.any(clear & ~covers)
    assert np.count_nonzero(covers & ~clear) <= 1e-3 * covers.sum()  # touching: rare
