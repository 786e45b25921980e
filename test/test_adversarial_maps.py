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
Hand-made maps that break careless planners: ``plan()`` on each, with the default objective.

Every feasible answer is checked three ways: the project's exact collision test, end points
equal to the request, and a geometric assertion specific to the map that does not use the
project's collision code (the path crosses the wall inside the gap, never crosses the
diagonal line of corner-touching cells, is no shorter than the exact any-angle shortest
path). Optimizer settings are cut (few iterations) to keep the file fast; the properties do
not depend on them.
"""

from __future__ import annotations

import itertools
import math

from igwo_planner.collision import path_collides
from igwo_planner.grid import Grid
from igwo_planner.planning import plan, PlanConfig, PlanResult, Reason
from igwo_planner.visibility import shortest_path
import numpy as np
import pytest

pytestmark = pytest.mark.timeout(120)

FAST = {'agents': 20, 'iterations': 30, 'seed': 11, 'max_planning_time': 30.0}


def assert_feasible(grid: Grid, start: tuple, goal: tuple, result: PlanResult) -> np.ndarray:
    assert result.feasible and result.reason is Reason.NONE, result.message
    path = np.asarray(result.path)
    np.testing.assert_array_equal(path[0], start)
    np.testing.assert_array_equal(path[-1], goal)
    assert not path_collides(grid, path)
    return path


def crossings_of_row(path: np.ndarray, y: float) -> np.ndarray:
    """Return the x of every point where the polyline crosses (or touches) the line y."""
    xs = []
    for (x0, y0), (x1, y1) in itertools.pairwise(path):
        if (y0 - y) * (y1 - y) <= 0 and y0 != y1:
            xs.append(x0 + (y - y0) / (y1 - y0) * (x1 - x0))
    return np.array(xs)


# ------------------------------------------------------------------ single-cell gap
@pytest.mark.parametrize('resolution, origin', [(1.0, (0.0, 0.0)), (0.05, (-3.7, 12.1))])
def test_a_single_cell_gap_is_found_and_passed_through_inside_the_gap(
        resolution: float, origin: tuple[float, float]) -> None:
    size, wall_row, gap_col = 40, 20, 31
    occupied = np.zeros((size, size), dtype=bool)
    occupied[wall_row, :] = True
    occupied[wall_row, gap_col] = False
    grid = Grid.from_mask(occupied, resolution, *origin)
    ox, oy = origin
    start = (ox + 5.5 * resolution, oy + 3.5 * resolution)
    goal = (ox + 5.5 * resolution, oy + 36.5 * resolution)
    result = plan(grid, start, goal, PlanConfig(**FAST))
    path = assert_feasible(grid, start, goal, result)
    # Independent of the collision module: across the wall's whole band, the path stays
    # strictly inside the gap column.
    for y in np.linspace(oy + wall_row * resolution, oy + (wall_row + 1) * resolution, 9):
        xs = crossings_of_row(path, y)
        assert xs.size >= 1
        assert np.all(xs > ox + gap_col * resolution), (y, xs)
        assert np.all(xs < ox + (gap_col + 1) * resolution), (y, xs)


def test_a_gap_closed_by_inflation_gives_no_valid_path_without_optimizing() -> None:
    occupied = np.zeros((40, 40), dtype=bool)
    occupied[20, :] = True
    occupied[20, 18:21] = False  # three cells wide: open without inflation
    start, goal = (5.5, 3.5), (5.5, 36.5)
    assert plan(Grid.from_mask(occupied, 1.0), start, goal, PlanConfig(**FAST)).feasible
    inflated = Grid.from_mask(occupied, 1.0, inflation_radius=2.0)  # closes it
    result = plan(inflated, start, goal, PlanConfig(**FAST))
    assert result.reason is Reason.NO_VALID_PATH and result.evaluations == 0, result.message


# ------------------------------------------------------------------ diagonal wall
def diagonal(size: int, gap: int | None = None) -> np.ndarray:
    """Cells (i, i) blocked: a wall whose cells touch only at corners; optional 2-cell gap."""
    occupied = np.eye(size, dtype=bool)
    if gap is not None:
        # A diagonal step with a free pair beside it is still only a corner: open a gap by
        # clearing two consecutive diagonal cells.
        occupied[gap, gap] = occupied[gap + 1, gap + 1] = False
    return occupied


@pytest.mark.parametrize('init', ['grid', 'random'])
def test_a_diagonal_wall_touching_only_at_corners_cannot_be_slipped_through(init: str) -> None:
    grid = Grid.from_mask(diagonal(30), 1.0)
    start, goal = (20.5, 5.5), (5.5, 20.5)  # below and above the diagonal
    result = plan(grid, start, goal, PlanConfig(**FAST, init=init))
    assert result.reason is Reason.NO_VALID_PATH and not result.feasible, result.message
    assert result.evaluations == 0, 'reachability is decided before optimizing'
    # The straight line through a corner between two diagonal cells is not free.
    assert path_collides(grid, np.array([[10.0, 11.0], [11.0, 10.0]]))
    assert path_collides(grid, np.array([[9.5, 12.5], [12.5, 9.5]]))


@pytest.mark.parametrize('init, objective', [('grid', 'default'), ('random', 'default'),
                                             ('random', 'paper')])
def test_with_a_gap_in_the_diagonal_the_path_crosses_only_there(init: str,
                                                                objective: str) -> None:
    gap = 24
    grid = Grid.from_mask(diagonal(30, gap=gap), 1.0)
    start, goal = (20.5, 5.5), (5.5, 20.5)
    config = PlanConfig(**{**FAST, 'iterations': 60}, init=init, objective=objective)
    result = plan(grid, start, goal, config)
    if init == 'random' and not result.feasible:
        # Paper-faithful mode may not find the long way round; it must never slip through.
        assert result.reason in (Reason.NO_VALID_PATH, Reason.TIMEOUT), result.message
        return
    path = assert_feasible(grid, start, goal, result)
    # Where the path crosses the line y = x (the diagonal), it is inside the gap's two cells.
    d = path[:, 1] - path[:, 0]
    for k in np.flatnonzero(d[:-1] * d[1:] <= 0):
        t = d[k] / (d[k] - d[k + 1]) if d[k] != d[k + 1] else 0.0
        x = path[k, 0] + t * (path[k + 1, 0] - path[k, 0])
        assert gap < x < gap + 2, f'crossed the diagonal at x = {x:.6f}, not in the gap'


# ------------------------------------------------------------------ spiral maze
def spiral(arms: int, pitch: int = 3) -> np.ndarray:
    """
    Return a square spiral wall (arms of 1, 1, 2, 2, ... x pitch cells), corridors pitch - 1 wide.

    Cropped with a 2-cell free margin. The only way from the centre out winds round every
    arm.
    """
    size = (arms + 2) * pitch + 2
    occupied = np.zeros((size, size), dtype=bool)
    x = y = size // 2
    for k in range(arms):
        dx, dy = ((1, 0), (0, 1), (-1, 0), (0, -1))[k % 4]
        for _ in range(pitch * (k // 2 + 1)):
            occupied[y, x] = True
            x, y = x + dx, y + dy
    occupied[y, x] = True
    rows, cols = np.nonzero(occupied)
    return np.pad(occupied[rows.min():rows.max() + 1, cols.min():cols.max() + 1], 2)


def bfs_distance(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """4-connected BFS distance in cells from start (col, row); -1 where unreachable."""
    dist = np.full(free.shape, -1, dtype=int)
    dist[start[1], start[0]] = 0
    frontier = [(start[1], start[0])]
    while frontier:
        nxt = []
        for r, c in frontier:
            for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                if 0 <= rr < free.shape[0] and 0 <= cc < free.shape[1] and free[rr, cc] \
                        and dist[rr, cc] < 0:
                    dist[rr, cc] = dist[r, c] + 1
                    nxt.append((rr, cc))
        frontier = nxt
    return dist


def spiral_query(occupied: np.ndarray, resolution: float) -> tuple[tuple, tuple]:
    """Start in the spiral's innermost corridor, goal in the free margin's corner."""
    rows, cols = np.nonzero(occupied)
    centre = ((cols.min() + cols.max()) // 2, (rows.min() + rows.max()) // 2)
    free = ~occupied
    cells = np.argwhere(free)  # (row, col)
    nearest = cells[np.argmin(np.hypot(cells[:, 1] - centre[0], cells[:, 0] - centre[1]))]
    start = ((nearest[1] + 0.5) * resolution, (nearest[0] + 0.5) * resolution)
    return start, (0.5 * resolution, 0.5 * resolution)


@pytest.mark.parametrize('arms', [12, 20])
def test_a_spiral_maze_is_solved_and_no_shorter_than_the_exact_shortest_path(
        arms: int) -> None:
    occupied = spiral(arms)
    resolution = 0.5
    grid = Grid.from_mask(occupied, resolution)
    start, goal = spiral_query(occupied, resolution)
    result = plan(grid, start, goal, PlanConfig(**FAST))
    path = assert_feasible(grid, start, goal, result)
    exact, _ = shortest_path(grid, np.array(start), np.array(goal))
    assert math.isfinite(exact)
    assert exact > 3 * math.dist(start, goal), 'the maze should force a long detour'
    assert result.length >= exact - 1e-9
    assert result.length == pytest.approx(float(np.hypot(*np.diff(path, axis=0).T).sum()))


def test_a_spiral_sealed_halfway_gives_no_valid_path_quickly() -> None:
    occupied = spiral(16)
    resolution = 0.5
    start, goal = spiral_query(occupied, resolution)
    start_cell = (int(start[0] / resolution), int(start[1] / resolution))
    dist = bfs_distance(~occupied, start_cell)
    goal_cell = (int(goal[0] / resolution), int(goal[1] / resolution))
    half = dist[goal_cell[1], goal_cell[0]] // 2
    sealed = occupied | (dist == half)  # a full cross-section of the corridor
    grid = Grid.from_mask(sealed, resolution)
    config = PlanConfig(**{**FAST, 'iterations': 100000, 'max_planning_time': 20.0})
    result = plan(grid, start, goal, config)
    # Decided by the search (no evaluation), not by the 20 s time-out.
    assert result.reason is Reason.NO_VALID_PATH and result.evaluations == 0, result.message


# ------------------------------------------------------------------ enclosed goal
@pytest.mark.parametrize('ring', ['square', 'corner-touching diamond', 'inflation only'])
def test_an_enclosed_goal_gives_no_valid_path_quickly_not_a_timeout(ring: str) -> None:
    size = 200
    occupied = np.zeros((size, size), dtype=bool)
    goal = (150.5, 150.5)
    inflation = 0.0
    if ring == 'square':
        occupied[140:161, 140] = occupied[140:161, 160] = True
        occupied[140, 140:161] = occupied[160, 140:161] = True
    elif ring == 'corner-touching diamond':
        for k in range(11):  # |dx| + |dy| == 10 around cell (150, 150): only corners touch
            for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
                occupied[150 + sy * (10 - k), 150 + sx * k] = True
    else:  # posts 2 cells apart, closed only once inflated by 1.5 cells
        occupied[140:161:3, 140] = occupied[140:161:3, 160] = True
        occupied[140, 140:161:3] = occupied[160, 140:161:3] = True
        inflation = 1.5
    grid = Grid.from_mask(occupied, 0.1, inflation_radius=inflation * 0.1)
    start, goal = (0.55, 0.55), (goal[0] * 0.1, goal[1] * 0.1)
    if ring == 'inflation only':
        assert plan(Grid.from_mask(occupied, 0.1), start, goal,
                    PlanConfig(**FAST)).feasible, 'without inflation the posts leave gaps'
    config = PlanConfig(**{**FAST, 'max_planning_time': 20.0, 'iterations': 100000})
    result = plan(grid, start, goal, config)
    assert result.reason is Reason.NO_VALID_PATH, result.message
    # Decided by the search (no evaluation), not by the 20 s time-out.
    assert result.evaluations == 0 and result.iterations == 0


# ------------------------------------------------------------------ empty map
@pytest.mark.parametrize('shape, resolution', [((1, 1), 1.0), ((20, 20), 1.0),
                                               ((1700, 1000), 0.03), ((3, 300), 7.5)])
def test_an_empty_map_gives_the_straight_segment(shape: tuple[int, int],
                                                 resolution: float) -> None:
    grid = Grid.from_mask(np.zeros(shape, dtype=bool), resolution, -1.25, 3.5)
    xmin, xmax, ymin, ymax = grid.extent
    start = (xmin + 0.1 * (xmax - xmin), ymin + 0.2 * (ymax - ymin))
    goal = (xmin + 0.9 * (xmax - xmin), ymin + 0.7 * (ymax - ymin))
    result = plan(grid, start, goal, PlanConfig(**FAST))
    path = assert_feasible(grid, start, goal, result)
    assert path.shape == (2, 2)
    assert result.length == pytest.approx(math.dist(start, goal), rel=1e-12)


def test_an_empty_map_with_path_resolution_gives_evenly_spaced_collinear_poses() -> None:
    grid = Grid.from_mask(np.zeros((100, 100), dtype=bool), 0.2)
    start, goal = (1.0, 1.0), (19.0, 13.0)
    result = plan(grid, start, goal, PlanConfig(**FAST, path_resolution=0.5))
    path = assert_feasible(grid, start, goal, result)
    steps = np.hypot(*np.diff(path, axis=0).T)
    assert np.all(steps <= 0.5 + 1e-9) and np.all(steps > 0)
    rel, span = path - start, np.subtract(goal, start)
    cross = rel[:, 0] * span[1] - rel[:, 1] * span[0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-9)
    assert result.length == pytest.approx(math.dist(start, goal))


def test_an_empty_map_in_paper_mode_gives_a_feasible_path_no_shorter_than_straight() -> None:
    grid = Grid.from_mask(np.zeros((20, 20), dtype=bool), 1.0)
    start, goal = (1.0, 1.0), (19.0, 19.0)
    result = plan(grid, start, goal, PlanConfig(**FAST, init='random', objective='paper'))
    assert_feasible(grid, start, goal, result)
    assert result.length >= math.dist(start, goal) - 1e-9
