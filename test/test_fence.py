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
The fence's two promises, checked with an oracle written here (no shapely, no fence code).

- Conservative: every occupied cell is inside an exclusion polygon or outside the inclusion.
  Oracle: even-odd ray casting of a 5 x 5 lattice of points over each closed cell square
  (corners and edges included) against every polygon.
- Flyable: planned paths (``plan()`` with the grid's inflation) stay inside the inclusion
  polygon and outside every exclusion.  Oracle: no path segment meets a fence edge
  (orientation tests, touching counts), and the path's first point is inside the
  inclusion and outside every exclusion, so the whole path is.
- Clearance: every fence edge point is within R - 2 guard of an occupied cell or 2 guard
  from every free cell square a path may reach (brute-force point-to-square distances), so
  no path can come within the rounding of an edge.

On random maps (hypothesis), on shapes whose fewest vertices are known, and on the Nav2
maps in ``maps/``. The example counts are set here, below the profile's: each example
builds a fence (and plans).
"""

from __future__ import annotations

import math
from pathlib import Path
import subprocess

from conftest import executable
from hypothesis import assume, given, settings, strategies as st
from igwo_planner import mapfile
from igwo_planner.fence import (
    build_fence, DEFAULT_MAX_VERTICES, Fence, FenceError, GUARD, INCLUSIONS,
    largest_free_point, lower_bound, obstacle_polygons)
from igwo_planner.grid import Grid
from igwo_planner.mission import files
from igwo_planner.mission.fence_items import fence_to_polygons, polygon_items
from igwo_planner.mission.items import GeoOrigin
from igwo_planner.planning import plan, PlanConfig
from igwo_planner.testing.autopilot import AutopilotProcess
import numpy as np
import pytest
from scipy import ndimage

MAPS = Path(__file__).resolve().parents[1] / 'maps'
UNLIMITED = 10 ** 6


# ---------------------------------------------------------------- the oracle
def inside(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd ray casting (a ray towards +x) of each point against one polygon."""
    x, y = points[:, 0:1], points[:, 1:2]
    x0, y0 = polygon[:, 0], polygon[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    straddles = (y0 > y) != (y1 > y)
    with np.errstate(divide='ignore', invalid='ignore'):
        cross_x = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return np.count_nonzero(straddles & (x < cross_x), axis=1) % 2 == 1


def inside_any(points: np.ndarray, polygons: tuple[np.ndarray, ...]) -> np.ndarray:
    out = np.zeros(len(points), dtype=bool)
    for polygon in polygons:
        lo, hi = polygon.min(axis=0), polygon.max(axis=0)
        near = np.all((points >= lo) & (points <= hi), axis=1) & ~out
        if near.any():
            out[near] = inside(points[near], polygon)
    return out


def cell_samples(grid: Grid, per_side: int = 5) -> np.ndarray:
    """Return a per_side x per_side lattice over each occupied closed cell square (m)."""
    rows, cols = np.nonzero(grid.occupied)
    steps = np.linspace(0.0, 1.0, per_side)
    du, dv = np.meshgrid(steps, steps)
    x = (cols[:, None] + du.reshape(1, -1)) * grid.resolution + grid.origin_x
    y = (rows[:, None] + dv.reshape(1, -1)) * grid.resolution + grid.origin_y
    return np.stack([x.reshape(-1), y.reshape(-1)], axis=1)


def distance_to_occupied(grid: Grid, points: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point to the nearest occupied closed cell square."""
    rows, cols = np.nonzero(grid.occupied)
    lo = np.stack([cols, rows], axis=1) * grid.resolution + np.array(
        [grid.origin_x, grid.origin_y])
    out = np.full(len(points), np.inf)
    for start in range(0, len(points) if rows.size else 0, 2048):
        chunk = points[start:start + 2048, None, :]
        gap = np.maximum(np.maximum(lo[None] - chunk, chunk - (lo[None] + grid.resolution)),
                         0.0)
        out[start:start + 2048] = np.sqrt((gap ** 2).sum(axis=2)).min(axis=1)
    return out


def _orient(ax, ay, bx, by, cx, cy):
    return np.sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))


def segments_meet(path: np.ndarray, polygon: np.ndarray) -> bool:
    """Whether any path segment meets any polygon edge (touching included)."""
    p, q = path[:-1, None, :], path[1:, None, :]
    a, b = polygon[None, :, :], np.roll(polygon, -1, axis=0)[None, :, :]
    d1 = _orient(a[..., 0], a[..., 1], b[..., 0], b[..., 1], p[..., 0], p[..., 1])
    d2 = _orient(a[..., 0], a[..., 1], b[..., 0], b[..., 1], q[..., 0], q[..., 1])
    d3 = _orient(p[..., 0], p[..., 1], q[..., 0], q[..., 1], a[..., 0], a[..., 1])
    d4 = _orient(p[..., 0], p[..., 1], q[..., 0], q[..., 1], b[..., 0], b[..., 1])
    proper = (d1 * d2 < 0) & (d3 * d4 < 0)
    touch = (d1 == 0) | (d2 == 0) | (d3 == 0) | (d4 == 0)
    return bool(proper.any() or (touch & _boxes_overlap(p, q, a, b)).any())


def _boxes_overlap(p, q, a, b):
    lo1, hi1 = np.minimum(p, q), np.maximum(p, q)
    lo2, hi2 = np.minimum(a, b), np.maximum(a, b)
    return np.all((lo1 <= hi2) & (lo2 <= hi1), axis=-1)


def assert_conservative(grid: Grid, fence: Fence) -> None:
    if not grid.occupied.any():
        return
    samples = cell_samples(grid)
    covered = inside_any(samples, fence.exclusions) | ~inside(samples, fence.inclusion)
    assert covered.all(), f'{np.count_nonzero(~covered)} obstacle points not fenced, e.g. ' \
                          f'{samples[~covered][:3].tolist()}'


def edge_samples(polygon: np.ndarray, per_edge: int = 8) -> np.ndarray:
    """Return points along every edge of a polygon (its vertices included)."""
    t = np.linspace(0.0, 1.0, per_edge, endpoint=False)[:, None, None]
    return (polygon[None] + t * (np.roll(polygon, -1, axis=0) - polygon)[None]).reshape(-1, 2)


def reachable_cells(grid: Grid, start: np.ndarray | None) -> np.ndarray:
    """Return the free cells a path from ``start`` may touch (all free cells for None)."""
    free = ~np.asarray(grid.blocked)
    if start is None:
        return free
    labels, _ = ndimage.label(free)  # 4-connected, as the planner's free space
    col, row = np.floor((np.asarray(start) - [grid.origin_x, grid.origin_y])
                        / grid.resolution).astype(int)
    return labels == labels[row, col]


def distance_to_cells(grid: Grid, cells: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance from each point to the nearest closed square of ``cells`` within 2 cells."""
    out = np.full(len(points), np.inf)
    home = np.floor((points - [grid.origin_x, grid.origin_y]) / grid.resolution).astype(int)
    for dc in range(-2, 3):
        for dr in range(-2, 3):
            col, row = home[:, 0] + dc, home[:, 1] + dr
            on = (col >= 0) & (col < grid.width) & (row >= 0) & (row < grid.height)
            hit = np.zeros(len(points), dtype=bool)
            hit[on] = cells[row[on], col[on]]
            lo = np.stack([col, row], axis=1) * grid.resolution + [grid.origin_x,
                                                                   grid.origin_y]
            gap = np.maximum(np.maximum(lo - points, points - (lo + grid.resolution)), 0.0)
            out = np.where(hit, np.minimum(out, np.hypot(gap[:, 0], gap[:, 1])), out)
    return out


def assert_bounded(grid: Grid, fence: Fence) -> None:
    """
    Check that no fence edge comes within 2 guard of a place a planned path may touch.

    A path keeps the inflation radius R from every occupied cell and only touches the
    squares of free cells it can reach; rounding moves an edge and a path by 0.79 cm each.
    So every edge point must be within R - 2 guard of an occupied cell, or 2 guard from
    every reachable free square.  For the 'extent' kind, sampled points inside exclusions
    are checked too: its exclusions fill nothing a path may reach.
    """
    xmin, xmax, ymin, ymax = grid.extent
    limit = grid.inflation_radius - 2.0 * fence.guard
    assert 2.0 * fence.guard <= 2.0 * grid.resolution  # the 5 x 5 cell search suffices
    points = np.vstack([edge_samples(p) for p in (fence.inclusion, *fence.exclusions)])
    if fence.kind == 'extent' and fence.exclusions:
        step = grid.resolution / 3.0
        xs, ys = np.meshgrid(np.arange(xmin, xmax, step) + step / 2,
                             np.arange(ymin, ymax, step) + step / 2)
        grid_points = np.stack([xs.reshape(-1), ys.reshape(-1)], axis=1)
        points = np.vstack([points, grid_points[inside_any(grid_points, fence.exclusions)]])
    near = distance_to_occupied(grid, points) <= limit + 1e-9
    clear = distance_to_cells(grid, reachable_cells(grid, fence.start), points) \
        >= 2.0 * fence.guard - 1e-9
    assert (near | clear).all(), points[~(near | clear)][:3].tolist()


def assert_flyable(grid: Grid, fence: Fence, path: np.ndarray) -> None:
    assert inside(path[:1], fence.inclusion).all()
    assert not inside_any(path[:1], fence.exclusions).any()
    for polygon in (fence.inclusion, *fence.exclusions):
        assert not segments_meet(path, polygon), 'a planned path crosses a fence edge'


def free_start(grid: Grid, seed: int) -> np.ndarray | None:
    """Return the centre of a random free (unblocked) cell, or None when there is none."""
    rows, cols = np.nonzero(~grid.blocked)
    if rows.size == 0:
        return None
    pick = np.random.default_rng(seed).integers(rows.size)
    return grid.cell_to_world(np.array([cols[pick], rows[pick]]))


# ---------------------------------------------------------------- random maps
@st.composite
def fenced_grids(draw: st.DrawFn) -> Grid:
    height = draw(st.integers(4, 28))
    width = draw(st.integers(4, 28))
    density = draw(st.sampled_from([0.02, 0.08, 0.2, 0.4]))
    seed = draw(st.integers(0, 2 ** 31))
    mask = np.random.default_rng(seed).random((height, width)) < density
    resolution = draw(st.sampled_from([0.05, 0.1, 0.25]))
    cells = draw(st.sampled_from([3.0, 4.0, 6.0]))
    return Grid.from_mask(mask, resolution, origin_x=draw(st.sampled_from([0.0, -3.7, 12.5])),
                          origin_y=draw(st.sampled_from([0.0, 4.2])),
                          inflation_radius=cells * resolution)


@given(fenced_grids(), st.sampled_from(INCLUSIONS), st.integers(0, 2 ** 31))
@settings(deadline=None, max_examples=60)
def test_every_occupied_cell_is_fenced_and_growth_is_bounded(
        grid: Grid, inclusion: str, seed: int) -> None:
    start = free_start(grid, seed)
    assume(start is not None)
    fence = build_fence(grid, max_vertices=UNLIMITED, inclusion=inclusion, start=start)
    assert fence.kind == inclusion
    assert_conservative(grid, fence)
    assert_bounded(grid, fence)
    assert fence.vertex_count == len(fence.inclusion) + sum(len(p) for p in fence.exclusions)
    assert 3 <= fence.lower_bound <= fence.vertex_count
    assert 0.0 <= fence.area_given_up <= fence.free_area


@given(fenced_grids(), st.sampled_from(INCLUSIONS), st.integers(0, 2 ** 31))
@settings(deadline=None, max_examples=40)
def test_planned_paths_are_inside_the_fence(grid: Grid, inclusion: str, seed: int) -> None:
    labels, _ = ndimage.label(~grid.blocked)
    rows, cols = np.nonzero(~grid.blocked)
    assume(rows.size >= 2)
    rng = np.random.default_rng(seed)
    first = rng.integers(rows.size)   # the goal from the start's free region: reachable
    rows, cols = np.nonzero(labels == labels[rows[first], cols[first]])
    assume(rows.size >= 2)
    pick = rng.choice(rows.size, size=2, replace=False)
    ends = grid.cell_to_world(np.stack([cols[pick], rows[pick]], axis=1))
    fence = build_fence(grid, max_vertices=UNLIMITED, inclusion=inclusion, start=ends[0])
    result = plan(grid, ends[0], ends[1], PlanConfig(seed=seed, agents=8, iterations=10,
                                                     max_planning_time=0))
    assert result.feasible, f'{result.reason.value}: {result.message}'
    assert_flyable(grid, fence, result.path)


# ---------------------------------------------------------------- the Nav2 maps
@pytest.mark.parametrize('inclusion', INCLUSIONS)
@pytest.mark.parametrize('name', ['depot.yaml', 'tb3_sandbox.yaml'])
def test_nav2_maps_are_fenced_conservatively(name: str, inclusion: str) -> None:
    grid = mapfile.load_grid(MAPS / name, inflation_radius=0.2)
    labels, _ = ndimage.label(~grid.blocked)
    rows, cols = np.nonzero(~grid.blocked)
    rng = np.random.default_rng(7)
    start = grid.cell_to_world(np.array([cols[0], rows[0]]))
    fence = build_fence(grid, max_vertices=UNLIMITED, inclusion=inclusion, start=start)
    assert math.isclose(fence.margin, 0.1)
    assert_conservative(grid, fence)
    # Planned paths from the start to free cells far apart on the map stay inside the fence;
    # the goals are drawn from the start's free region, so every one must be planned.
    rows, cols = np.nonzero(labels == labels[rows[0], cols[0]])
    for _ in range(4):
        goal = grid.cell_to_world(np.array([cols[p := rng.integers(rows.size)], rows[p]]))
        result = plan(grid, start, goal, PlanConfig(seed=3, iterations=20,
                                                    max_planning_time=0,
                                                    path_resolution=0.05))
        assert result.feasible, f'{result.reason.value}: {result.message}'
        assert_flyable(grid, fence, result.path)


def test_depot_misses_the_default_budget_with_one_clear_line() -> None:
    grid = mapfile.load_grid(MAPS / 'depot.yaml', inflation_radius=0.2)
    with pytest.raises(FenceError) as info:
        build_fence(grid, start=(2.0, 2.0))
    message = str(info.value)
    assert '\n' not in message
    assert f'more than fence_max_vertices {DEFAULT_MAX_VERTICES}' in message
    needed = int(message.split('needs ')[1].split(' ')[0])
    assert needed > DEFAULT_MAX_VERTICES
    assert f'{needed - DEFAULT_MAX_VERTICES} more' in message
    floor = int(message.split('fewer than ')[1].split(' ')[0])
    assert DEFAULT_MAX_VERTICES < floor <= needed  # no fence within 0.1 m fits 64
    assert floor == lower_bound(grid, 0.1, (2.0, 2.0))
    assert 'costliest: ' in message


# ---------------------------------------------------------------- edges and refusals
@pytest.mark.parametrize('inclusion', INCLUSIONS)
def test_an_empty_map_is_the_inclusion_polygon_alone(inclusion: str) -> None:
    grid = Grid.from_mask(np.zeros((10, 20), dtype=bool), 0.1, 1.0, 2.0, inflation_radius=0.3)
    fence = build_fence(grid, inclusion=inclusion, start=(2.0, 2.5))
    assert fence.exclusions == ()
    assert fence.vertex_count == 4
    assert fence.area_given_up == 0.0
    assert fence.lower_bound == lower_bound(grid, fence.margin, (2.0, 2.5))
    xs, ys = fence.inclusion[:, 0], fence.inclusion[:, 1]
    assert (xs.min(), xs.max(), ys.min(), ys.max()) == pytest.approx(
        (1.0 - 0.15, 3.0 + 0.15, 2.0 - 0.15, 3.0 + 0.15))


def ring_grid() -> Grid:
    mask = np.zeros((40, 40), dtype=bool)
    mask[5:35, 5:7] = mask[5:35, 33:35] = mask[5:7, 5:35] = mask[33:35, 5:35] = True
    return Grid.from_mask(mask, 0.05, inflation_radius=0.2)


def test_a_ring_obstacle_keeps_its_free_inside_and_the_polygons_have_no_holes() -> None:
    grid = ring_grid()
    fence = build_fence(grid, max_vertices=UNLIMITED, inclusion='extent')
    assert_conservative(grid, fence)
    assert len(fence.exclusions) >= 2  # cut through the hole: fence polygons have no holes
    centre = np.array([[1.0, 1.0]])
    assert not inside_any(centre, fence.exclusions).any()
    assert_flyable(grid, fence, np.array([[0.6, 0.6], [1.4, 1.4]]))


def test_free_space_fences_in_the_start_s_side_of_a_ring() -> None:
    grid = ring_grid()
    # Inside the ring: the inclusion is the ring's inner outline, nothing else is fenced.
    fence = build_fence(grid, start=(1.0, 1.0))
    assert fence.kind == 'free_space' and fence.exclusions == ()
    assert_conservative(grid, fence)
    assert_bounded(grid, fence)
    assert_flyable(grid, fence, np.array([[0.6, 0.6], [1.4, 1.4]]))
    assert not inside(np.array([[0.1, 0.1]]), fence.inclusion).any()  # outside the ring
    # The ring is left outside the inclusion polygon, a square: its band (between the free
    # square and the ring) holds no triangle, and the fence meets the bound.
    assert fence.lower_bound == fence.vertex_count == 4
    # Outside it: the ring is one exclusion (its unreachable inside filled), no cut needed.
    fence = build_fence(grid, max_vertices=UNLIMITED, start=(0.02, 0.02))
    assert len(fence.exclusions) == 1
    assert inside(np.array([[1.0, 1.0]]), fence.exclusions[0]).all()
    assert_conservative(grid, fence)
    assert_bounded(grid, fence)
    assert_flyable(grid, fence, np.array([[0.02, 0.02], [1.97, 0.02], [1.97, 1.97]]))
    # The inclusion holds the filled map (a square: no triangle fits within the margin), the
    # ring's exclusion its filled square (likewise): 4 + 4, and the fence meets the bound.
    assert fence.groups == 1 and fence.lower_bound == 8 == fence.vertex_count
    assert fence.vertex_count < build_fence(grid, max_vertices=UNLIMITED,
                                            inclusion='extent').vertex_count


def test_walls_on_the_border_become_the_inclusion_polygon() -> None:
    mask = np.zeros((40, 60), dtype=bool)
    mask[:2, :] = mask[-2:, :] = mask[:, :2] = mask[:, -2:] = True  # walls on the border
    mask[18:22, 28:32] = True                                         # one box inside
    grid = Grid.from_mask(mask, 0.05, inflation_radius=0.2)
    fence = build_fence(grid, start=(0.5, 0.5))
    assert len(fence.inclusion) == 4 and len(fence.exclusions) == 1
    # The box's band holds no triangle, nor the map's: 4 + 4, and the fence meets the bound.
    assert fence.vertex_count == 8 == fence.lower_bound
    assert_conservative(grid, fence)
    assert_bounded(grid, fence)
    extent = build_fence(grid, inclusion='extent', max_vertices=UNLIMITED)
    assert extent.vertex_count > fence.vertex_count  # the walls' ring, cut in two


def test_nearby_obstacles_merge_within_the_margin() -> None:
    mask = np.zeros((30, 40), dtype=bool)
    mask[12:16, 10:15] = mask[12:16, 17:22] = True  # 2 cells apart: within 2 x margin
    mask[12:16, 30:33] = True                        # 8 cells away: its own polygon
    grid = Grid.from_mask(mask, 0.05, inflation_radius=0.3)
    fence = build_fence(grid, start=(0.02, 0.02))
    assert len(fence.exclusions) == 2
    assert fence.groups == 2 and fence.group_bound == 3 + 2 * 3
    assert fence.group_bound <= fence.lower_bound <= fence.vertex_count
    assert_conservative(grid, fence)


def test_refusals_are_clear() -> None:
    mask = np.zeros((10, 10), dtype=bool)
    mask[4:6, 4:6] = True
    grid = Grid.from_mask(mask, 0.05, inflation_radius=0.2)
    start = (0.05, 0.05)
    assert build_fence(grid, margin=0.19, start=start).margin == 0.19  # R - guard
    with pytest.raises(FenceError, match=r'could reach planned paths.*at most 0\.19 m'):
        build_fence(grid, margin=0.195, start=start)
    with pytest.raises(FenceError, match='no room to fence'):
        build_fence(Grid.from_mask(mask, 0.05), start=start)
    with pytest.raises(FenceError, match='more than fence_max_vertices 5'):
        build_fence(grid, max_vertices=5, start=start)
    with pytest.raises(FenceError, match='integer >= 4'):
        build_fence(grid, max_vertices=3, start=start)
    with pytest.raises(FenceError, match='Grid'):
        build_fence(mask, start=start)  # type: ignore[arg-type]
    with pytest.raises(FenceError, match='found no free cell'):
        build_fence(Grid.from_mask(np.ones((4, 4), dtype=bool), 0.05))
    with pytest.raises(FenceError, match='within fence_margin of an obstacle'):
        build_fence(grid, start=(0.25, 0.25))
    with pytest.raises(FenceError, match='not a point of the map'):
        build_fence(grid, start=(3.0, 0.2))
    with pytest.raises(FenceError, match='two numbers'):
        build_fence(grid, start='here')  # type: ignore[arg-type]
    with pytest.raises(FenceError, match='fence_inclusion must be one of free_space, extent'):
        build_fence(grid, inclusion='hull', start=start)
    assert build_fence(grid, start=start).guard == GUARD


@given(st.integers(1, 14), st.integers(1, 14), st.integers(0, 2 ** 31),
       st.sampled_from([0.1, 0.3, 0.5, 0.8]))
@settings(deadline=None, max_examples=80)
def test_traced_outlines_are_the_cells_exactly(height: int, width: int, seed: int,
                                               density: float) -> None:
    mask = np.random.default_rng(seed).random((height, width)) < density
    polygons = obstacle_polygons(Grid.from_mask(mask, 1.0))
    assert all(p.is_valid for p in polygons)
    assert sum(p.area for p in polygons) == pytest.approx(mask.sum())
    # Every cell centre is inside exactly when the cell is occupied (oracle: ray casting).
    rows, cols = np.mgrid[0:height, 0:width]
    centres = np.stack([cols.reshape(-1) + 0.5, rows.reshape(-1) + 0.5], axis=1)
    rings = tuple(np.asarray(ring.coords)[:-1] for p in polygons
                  for q in getattr(p, 'geoms', [p]) for ring in [q.exterior, *q.interiors])
    hits = np.zeros(len(centres), dtype=int)
    for ring in rings:
        hits += inside(centres, ring)
    assert np.array_equal(hits % 2 == 1, mask.reshape(-1))


# ---------------------------------------------------------------- few vertices
def disc_grid(radius: float, resolution: float, inside_free: bool) -> Grid:
    """Return a disc of occupied cells (or a free disc in occupied space: a round arena)."""
    size = int(2 * radius / resolution) + 20
    centre = size * resolution / 2.0
    xs = (np.arange(size) + 0.5) * resolution - centre
    disc = np.hypot(*np.meshgrid(xs, xs)) <= radius
    return Grid.from_mask(~disc if inside_free else disc, resolution, -centre, -centre,
                          inflation_radius=0.2)


@pytest.mark.parametrize('resolution', [0.05, 0.1])
def test_a_round_obstacle_needs_few_vertices_not_its_staircase(resolution: float) -> None:
    grid = disc_grid(1.5, resolution, inside_free=False)
    fence = build_fence(grid, start=(grid.extent[0] + 0.05, grid.extent[2] + 0.05))
    (circle,) = fence.exclusions
    assert_conservative(grid, fence)
    assert_bounded(grid, fence)
    # A polygon holding a 1.5 m disc within 0.1 m needs 9 vertices; the disc inscribed in
    # the cells is a little smaller and their outline's corners stick out a little, and the
    # guard takes 2 cm of the band.
    assert 7 <= fence.lower_bound - len(fence.inclusion) <= len(circle) <= 13


def test_a_round_arena_is_fenced_in_by_a_handful_of_vertices() -> None:
    grid = disc_grid(2.0, 0.05, inside_free=True)
    rng = np.random.default_rng(1)
    mask = np.array(grid.occupied)
    edge = mask & ~ndimage.binary_erosion(mask)  # scatter scan noise along the wall
    rows, cols = np.nonzero(ndimage.binary_dilation(edge, iterations=2) & ~mask)
    noise = rng.random(rows.size) < 0.15
    mask[rows[noise], cols[noise]] = True
    grid = Grid.from_mask(mask, 0.05, grid.origin_x, grid.origin_y, inflation_radius=0.2)
    fence = build_fence(grid, start=(0.0, 0.0))
    assert fence.exclusions == ()
    assert 4 <= len(fence.inclusion) <= 16
    assert_conservative(grid, fence)
    assert_bounded(grid, fence)


def test_a_box_is_four_vertices() -> None:
    mask = np.zeros((60, 80), dtype=bool)
    mask[20:35, 25:60] = True
    grid = Grid.from_mask(mask, 0.05, inflation_radius=0.2)
    fence = build_fence(grid, start=(0.1, 0.1))
    assert [len(p) for p in fence.exclusions] == [4]
    # Neither the map (4 x 3 m) nor the box (1.75 x 0.75 m) is a triangle's within the
    # margin: the fence meets the bound.
    assert fence.vertex_count == 8 == fence.lower_bound
    assert_conservative(grid, fence)


@pytest.mark.parametrize('rows, col, exclusions, most', [
    # Six specks 0.3 m in front of a wall, 0.25 m apart: the margin cannot join them (one
    # triangle each: 4 + 6 x 3 = 22 before), the paths never pass behind them.  The
    # inclusion passes in front of all of them in one notch.
    (range(14, 47, 6), 43, 0, 9),
    # Specks 0.1 m from the wall: the inclusion may not hold them (no blocked cell in it),
    # so its outer boundary is cut open to the wall and it passes in front (9 and 13 before,
    # an exclusion of 4 each).
    ((30,), 47, 0, 6),
    ((20, 40), 47, 0, 8),
    # Specks one exclusion can hold together (one hole of the region beyond the margin),
    # and specks far apart: an exclusion is cheaper than a notch, so they keep theirs.
    (range(14, 47, 4), 43, 1, 8),
    ((15, 30, 45), 43, 3, 13),
])
def test_specks_in_front_of_a_wall_cost_a_notch_or_their_exclusions(
        rows: range | tuple[int, ...], col: int, exclusions: int, most: int) -> None:
    mask = np.zeros((60, 60), dtype=bool)
    mask[:, 50:] = True
    mask[list(rows), col] = True
    grid = Grid.from_mask(mask, 0.05, inflation_radius=0.2)
    fence = build_fence(grid, start=(1.0, 1.5))
    assert len(fence.exclusions) == exclusions
    assert fence.lower_bound <= fence.vertex_count <= most
    assert_conservative(grid, fence)
    assert_bounded(grid, fence)
    result = plan(grid, (1.0, 0.4), (1.0, 2.6), PlanConfig(seed=1, max_planning_time=0))
    assert result.feasible
    assert_flyable(grid, fence, result.path)


def test_without_a_start_the_largest_free_component_is_fenced_in() -> None:
    mask = np.zeros((40, 60), dtype=bool)
    mask[:, 20:23] = True  # a wall: 1 m on the left, 1.85 m on the right
    grid = Grid.from_mask(mask, 0.05, inflation_radius=0.2)
    chosen = largest_free_point(grid)
    assert chosen is not None and chosen[0] > 1.15 and bool(grid.is_free(chosen))
    fence = build_fence(grid)
    assert fence.start == chosen
    assert inside(np.array([[2.5, 1.0]]), fence.inclusion).all()
    assert not inside(np.array([[0.5, 1.0]]), fence.inclusion).any()


def test_over_budget_names_the_costliest_polygons() -> None:
    grid = disc_grid(1.5, 0.05, inside_free=False)
    fence = build_fence(grid, start=(grid.extent[0] + 0.05, grid.extent[2] + 0.05))
    with pytest.raises(FenceError) as info:
        build_fence(grid, max_vertices=fence.vertex_count - 1, start=fence.start)
    message = str(info.value)
    circle = fence.exclusions[0]
    assert (f'costliest: the exclusion at ({circle[:, 0].mean():.1f}, '
            f'{circle[:, 1].mean():.1f}) {len(circle)}') in message
    assert f'fewer than {fence.lower_bound} (1 obstacle groups' in message


# ---------------------------------------------------------------- the demo map's .plan
def mavsdk_geofence(plan: Path) -> list[tuple[int, int, int, float]]:
    """Return (command, x, y, param1) of each geofence item MAVSDK's importer reads."""
    import mavsdk
    from mavsdk.plugins.mission_raw import MissionRaw

    # The importer hangs off a connected system: a ground station on a MAVSDK autopilot.
    with AutopilotProcess() as autopilot:
        config = mavsdk.Configuration.create_with_component_type(
            mavsdk.ComponentType.GROUND_STATION)
        ground = mavsdk.Mavsdk(config)
        try:
            port = autopilot.connection.rsplit(':', 1)[1]
            ground.add_any_connection(f'udpout://127.0.0.1:{port}')
            data = MissionRaw(ground.first_autopilot(30.0)).import_qgroundcontrol_mission(
                str(plan))
            return [(i.command, i.x, i.y, i.param1) for i in data.geofence_items]
        finally:
            ground.destroy()


def test_cli_fences_the_demo_map_within_the_budget_and_mavsdk_imports_its_plan(
        tmp_path: Path) -> None:
    plan_file = tmp_path / 'fence.plan'
    done = subprocess.run([executable('igwo-mission'), 'fence', '--map', str(MAPS / 'demo.yaml'),
                           '--origin', '47.397742', '8.545594', '488', '--out', str(plan_file)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert 'no --start: fencing in the largest free component' in done.stderr
    fence = build_fence(mapfile.load_grid(MAPS / 'demo.yaml', inflation_radius=0.2))
    assert fence.vertex_count <= DEFAULT_MAX_VERTICES
    polygons = fence_to_polygons(fence, GeoOrigin(47.397742, 8.545594, 488.0))
    assert files.read_plan_fence(plan_file) == polygons
    assert mavsdk_geofence(plan_file) == [(i.command, i.x, i.y, i.param1)
                                          for i in polygon_items(polygons)]
