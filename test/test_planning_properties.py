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
Property-based tests of ``plan()``: random maps, random (and hostile) queries.

The example count comes from the hypothesis profile of test/conftest.py (a few hundred in
``make test``, 2000 with ``HYPOTHESIS_PROFILE=bench``); nothing here fixes a count. The
optimizer runs with a handful of agents and iterations: the properties are about what
``plan()`` promises for *any* input, not about path quality, so a long run would only make
each example slower.

What is checked, for grids of 1 x 1 to 300 x 300 cells (noise or rectangles, 0-90 %
occupied, unknown cells under both unknown policies, thresholds, inflation, odd
resolutions and origins) and start/goal anywhere (free and blocked cell centres, cell
borders, the extent's corners, outside, NaN, inf):

- ``plan()`` never raises and always returns a reason from the documented set;
- a failure has no path (shape (0, 2)) and an infinite length; success is reason NONE;
- ``feasible`` implies that the exact collision test passes on the inflated grid, that an
  independent clipping oracle (written here, not the project's) finds no segment entering a
  blocked cell, and that the end points are exactly the requested start and goal;
- the reason is right: with an independent validity and connectivity analysis of the
  query (``scipy.ndimage.label`` on the free cells, written here), a query with a problem
  gets one of the reasons that apply to it, and a valid query whose start and goal are
  connected is planned (the default objective with grid seeding is complete), while a
  disconnected one gets NO_VALID_PATH;
- the same seed gives the same answer, also on a freshly built grid (no hidden state in
  the per-grid caches).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

from hypothesis import assume, event, given, strategies as st
from igwo_planner import optim
from igwo_planner.collision import path_collides
from igwo_planner.grid import Grid
from igwo_planner.objective import PathObjective
from igwo_planner.planning import plan, PlanConfig, PlanResult, Reason
import numpy as np
import pytest
from scipy import ndimage

pytestmark = pytest.mark.timeout(240)

REASONS = frozenset(Reason)
#: Margin (cells) by which the oracle shrinks each blocked cell: a segment the oracle sees
#: inside a blocked cell enters it by more than float rounding, so that is a real collision.
ORACLE_MARGIN = 1e-6
#: Points closer than this (cells) to a grid line are ambiguous for the expected reason.
LINE_TOLERANCE = 1e-6


# ------------------------------------------------------------------ maps
@dataclass
class MapCase:
    """A random occupancy grid and the arguments that built it (to build it again)."""

    args: dict[str, Any]
    grid: Grid
    values: np.ndarray  # (height, width) int8 as in the message
    recipe: dict[str, Any]  # what drew it: build_map(**recipe) gives the same map again

    def rebuild(self) -> Grid:
        return Grid.from_occupancy_grid(**self.args)

    def __repr__(self) -> str:
        """Show how to rebuild the map (the data itself is too long to print usefully)."""
        return f'build_map(**{self.recipe!r})'


def _occupancy(rng: np.random.Generator, height: int, width: int, density: float,
               kind: str) -> np.ndarray:
    """Return an occupied mask: independent noise or random rectangles, about `density`."""
    if kind == 'noise' or density == 0.0:
        return rng.random((height, width)) < density
    mask = np.zeros((height, width), dtype=bool)
    # Add rectangles until the density is reached (bounded: sizes up to a third of a side).
    for _ in range(400):
        if mask.mean() >= density:
            break
        h = int(rng.integers(1, max(2, height // 3 + 1)))
        w = int(rng.integers(1, max(2, width // 3 + 1)))
        r, c = int(rng.integers(0, height)), int(rng.integers(0, width))
        mask[r:r + h, c:c + w] = True
    return mask


def build_map(height: int, width: int, density: float, unknown: float, kind: str, seed: int,
              resolution: float, origin_x: float, origin_y: float, threshold: int,
              unknown_is_occupied: bool, radius_cells: float) -> MapCase:
    """Build the random map of a recipe (deterministic: the recipe reproduces it)."""
    rng = np.random.default_rng(seed)
    occupied = _occupancy(rng, height, width, density, kind)
    values = rng.integers(0, threshold, (height, width)).astype(np.int8)
    values[occupied] = rng.integers(threshold, 128, int(occupied.sum()))  # > 100 too
    unknown_mask = rng.random((height, width)) < unknown
    # Mostly -1 (the message's unknown), a few other negatives (also unknown).
    values[unknown_mask] = np.where(rng.random(int(unknown_mask.sum())) < 0.9, -1,
                                    rng.integers(-128, 0, int(unknown_mask.sum())))
    args = {'data': values.reshape(-1).copy(), 'width': width, 'height': height,
            'resolution': resolution, 'origin_x': origin_x, 'origin_y': origin_y,
            'occupied_threshold': threshold, 'unknown_is_occupied': unknown_is_occupied,
            'inflation_radius': radius_cells * resolution}
    recipe = {'height': height, 'width': width, 'density': density, 'unknown': unknown,
              'kind': kind, 'seed': seed, 'resolution': resolution, 'origin_x': origin_x,
              'origin_y': origin_y, 'threshold': threshold,
              'unknown_is_occupied': unknown_is_occupied, 'radius_cells': radius_cells}
    return MapCase(args, Grid.from_occupancy_grid(**args), values, recipe)


@st.composite
def maps(draw: st.DrawFn) -> MapCase:
    origin = st.one_of(st.just(0.0), st.floats(-1e4, 1e4), st.sampled_from([-0.5, 0.1]))
    return build_map(
        height=draw(st.integers(1, 300)),
        width=draw(st.integers(1, 300)),
        density=draw(st.one_of(st.just(0.0), st.floats(0.0, 0.9))),
        unknown=draw(st.one_of(st.just(0.0), st.floats(0.0, 0.3))),
        kind=draw(st.sampled_from(['noise', 'rects'])),
        seed=draw(st.integers(0, 2**32 - 1)),
        resolution=draw(st.one_of(st.sampled_from([1.0, 0.05, 0.1, 0.03, 0.2, 1 / 3]),
                                  st.floats(1e-3, 50.0))),
        origin_x=draw(origin), origin_y=draw(origin),
        threshold=draw(st.integers(1, 100)),
        unknown_is_occupied=draw(st.booleans()),
        radius_cells=draw(st.one_of(st.just(0.0), st.floats(0.0, 3.0))))


# ------------------------------------------------------------------ queries
def _cell_centre(grid: Grid, data: st.DataObject, mask: np.ndarray, label: str) -> Any:
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return None
    k = data.draw(st.integers(0, rows.size - 1), label=label)
    return grid.cell_to_world(np.array([cols[k], rows[k]])).tolist()


POINT_KINDS = ('free', 'free', 'free', 'blocked', 'uniform', 'line', 'corner', 'outside',
               'nonfinite')
INSIDE_KINDS = ('free', 'free', 'blocked', 'uniform', 'line', 'corner')


def draw_point(grid: Grid, data: st.DataObject, label: str,
               kinds: tuple[str, ...] = POINT_KINDS) -> Any:
    """Draw a start or goal: mostly meaningful points, some hostile ones."""
    xmin, xmax, ymin, ymax = grid.extent
    res = grid.resolution
    kind = data.draw(st.sampled_from(kinds), label=f'{label} kind')
    point = None
    if kind == 'free':
        point = _cell_centre(grid, data, ~grid.blocked, f'{label} free cell')
    elif kind == 'blocked':
        point = _cell_centre(grid, data, grid.blocked, f'{label} blocked cell')
    elif kind == 'line':  # on a vertical or horizontal cell border
        col = data.draw(st.integers(0, grid.width), label=f'{label} col')
        row = data.draw(st.integers(0, grid.height - 1), label=f'{label} row')
        point = [xmin + col * res, ymin + (row + 0.5) * res]
        if data.draw(st.booleans(), label=f'{label} horizontal'):
            point = [xmin + (min(col, grid.width - 1) + 0.5) * res, ymin + row * res]
    elif kind == 'corner':
        point = [data.draw(st.sampled_from([xmin, xmax]), label=f'{label} x'),
                 data.draw(st.sampled_from([ymin, ymax]), label=f'{label} y')]
    elif kind == 'outside':
        gap = data.draw(st.sampled_from([1e-6 * res, res, 1e6]), label=f'{label} gap')
        side = data.draw(st.integers(0, 3), label=f'{label} side')
        mid = [(xmin + xmax) / 2, (ymin + ymax) / 2]
        point = [[xmin - gap, mid[1]], [xmax + gap, mid[1]], [mid[0], ymin - gap],
                 [mid[0], ymax + gap]][side]
    elif kind == 'nonfinite':
        bad = st.sampled_from([math.nan, math.inf, -math.inf])
        good = st.floats(xmin, xmax) if math.isfinite(xmax - xmin) else st.just(xmin)
        point = data.draw(st.sampled_from([
            [math.nan, math.nan], 'x_bad', 'y_bad']), label=f'{label} which')
        if point == 'x_bad':
            point = [data.draw(bad, label=f'{label} bad x'), data.draw(good)]
        elif point == 'y_bad':
            point = [data.draw(good), data.draw(bad, label=f'{label} bad y')]
    if point is None:  # 'uniform', or no cell of the asked kind
        fx = data.draw(st.floats(0.0, 1.0), label=f'{label} fx')
        fy = data.draw(st.floats(0.0, 1.0), label=f'{label} fy')
        point = [xmin + fx * (xmax - xmin), ymin + fy * (ymax - ymin)]
    return point


@st.composite
def configs(draw: st.DrawFn) -> PlanConfig:
    algorithm = draw(st.sampled_from(sorted(optim.ALGORITHMS)))
    low = max(optim.ALGORITHMS[algorithm].min_agents, 1)
    init = draw(st.sampled_from(['grid', 'grid', 'grid', 'random']))
    return PlanConfig(
        algorithm=algorithm,
        agents=draw(st.integers(low, low + 5)),
        iterations=draw(st.integers(0, 4)),
        # waypoints=2 with init='random' raises (see test_two_waypoints_with_random_init);
        # kept out here so that the search explores everything else.
        waypoints=draw(st.integers(2 if init == 'grid' else 3, 10)),
        objective=draw(st.sampled_from(['default', 'default', 'paper'])),
        init=init,
        seed=draw(st.integers(0, 2**32)),
        path_resolution=draw(st.one_of(st.just(0.0), st.floats(0.5, 5.0))),
        max_planning_time=0.0,  # no limit: the answer must not depend on the machine's load
    )


# ------------------------------------------------------------------ independent oracles
def _cell_coords(grid: Grid, xy: np.ndarray) -> np.ndarray:
    return (np.asarray(xy, dtype=float) - [grid.origin_x, grid.origin_y]) / grid.resolution


def oracle_segment_hits(grid: Grid, path: np.ndarray) -> list[tuple[int, int, int]]:
    """
    Return (segment, col, row) for each segment that enters a blocked cell (Liang-Barsky).

    Each blocked cell is shrunk by ORACLE_MARGIN, so only a real entry counts (not a graze,
    which the project's exact test handles with its closed-cell rule).
    """
    pts = _cell_coords(grid, path)
    hits = []
    for s in range(len(pts) - 1):
        p, q = pts[s], pts[s + 1]
        lo = np.maximum(np.floor(np.minimum(p, q)).astype(int) - 1, 0)
        hi = np.minimum(np.floor(np.maximum(p, q)).astype(int) + 1,
                        [grid.width - 1, grid.height - 1])
        window = grid.blocked[lo[1]:hi[1] + 1, lo[0]:hi[0] + 1]
        rows, cols = np.nonzero(window)
        if rows.size == 0:
            continue
        cell_lo = np.stack([cols + lo[0], rows + lo[1]], axis=1) + ORACLE_MARGIN
        cell_hi = cell_lo + 1.0 - 2 * ORACLE_MARGIN
        d = q - p
        t0 = np.zeros(rows.size)
        t1 = np.ones(rows.size)
        inside = np.ones(rows.size, dtype=bool)
        for axis in range(2):
            if d[axis] == 0.0:
                inside &= (p[axis] >= cell_lo[:, axis]) & (p[axis] <= cell_hi[:, axis])
                continue
            a = (cell_lo[:, axis] - p[axis]) / d[axis]
            b = (cell_hi[:, axis] - p[axis]) / d[axis]
            t0 = np.maximum(t0, np.minimum(a, b))
            t1 = np.minimum(t1, np.maximum(a, b))
        entered = inside & (t0 <= t1)
        hits += [(s, int(c), int(r)) for c, r in cell_lo[entered].astype(int)]
    return hits


def _touched_cells(grid: Grid, xy: np.ndarray, tol: float) -> list[tuple[int, int]]:
    """Cells (col, row) whose closed square lies within `tol` cells of the point."""
    u, v = _cell_coords(grid, xy)
    cols = range(max(math.floor(u - tol), 0), min(math.floor(u + tol), grid.width - 1) + 1)
    rows = range(max(math.floor(v - tol), 0), min(math.floor(v + tol), grid.height - 1) + 1)
    return [(c, r) for c in cols for r in rows]


def expected_reasons(grid: Grid, start: Any, goal: Any) -> set[Reason] | None:
    """
    Return the failure reasons that apply to a query, or None if it must be planned.

    Worked out independently of igwo_planner.planning. Ambiguous cases (a point within
    LINE_TOLERANCE of a grid line next to a blocked cell, or on the extent's border within
    rounding) allow both readings, including NONE.
    """
    definite: set[Reason] = set()
    maybe: set[Reason] = set()
    cells = {}
    for name, point in (('start', start), ('goal', goal)):
        outside = Reason.START_OUTSIDE_MAP if name == 'start' else Reason.GOAL_OUTSIDE_MAP
        occupied = Reason.START_OCCUPIED if name == 'start' else Reason.GOAL_OCCUPIED
        arr = np.asarray(point, dtype=float)
        if not np.all(np.isfinite(arr)):
            definite.add(Reason.INVALID_POSE)
            continue
        xmin, xmax, ymin, ymax = grid.extent
        u, v = _cell_coords(grid, arr)
        strict_in = 0.0 <= u <= grid.width and 0.0 <= v <= grid.height
        loose_in = (xmin <= arr[0] <= xmax) and (ymin <= arr[1] <= ymax)
        if not (strict_in or loose_in):
            definite.add(outside)
            continue
        if strict_in != loose_in:  # on the border, within rounding
            maybe |= {outside, occupied}
        near = _touched_cells(grid, arr, LINE_TOLERANCE)
        touching = _touched_cells(grid, arr, 0.0) or near
        if any(grid.blocked[r, c] for c, r in touching):
            definite.add(occupied)
            continue
        if any(grid.blocked[r, c] for c, r in near):
            maybe.add(occupied)
        cells[name] = touching[0]
    if definite:
        return definite | maybe
    if len(cells) == 2:
        four = ndimage.generate_binary_structure(2, 1)
        labels, _ = ndimage.label(~grid.blocked, structure=four)
        (sc, sr), (gc, gr) = cells['start'], cells['goal']
        if labels[sr, sc] != labels[gr, gc]:
            definite.add(Reason.NO_VALID_PATH)
    if maybe:
        return definite | maybe | {Reason.NONE} | (
            set() if definite else {Reason.NO_VALID_PATH})
    return definite or None


# ------------------------------------------------------------------ checks
def check_result(grid: Grid, start: Any, goal: Any, result: PlanResult) -> None:
    """Assert what every PlanResult promises, whatever the input."""
    assert isinstance(result, PlanResult)
    assert result.reason in REASONS, result.reason
    assert isinstance(result.message, str) and result.message
    assert result.feasible == (result.reason is Reason.NONE), (result.reason, result.message)
    path = np.asarray(result.path)
    assert path.ndim == 2 and path.shape[1] == 2
    if not result.feasible:
        assert path.shape == (0, 2), result.message
        assert result.length == math.inf
        return
    assert len(path) >= 2 and np.all(np.isfinite(path))
    assert not path_collides(grid, path), f'feasible path collides: {result.message}'
    hits = oracle_segment_hits(grid, path)
    assert not hits, f'feasible path enters blocked cells (segment, col, row): {hits[:5]}'
    np.testing.assert_array_equal(path[0], np.asarray(start, dtype=float).reshape(-1))
    np.testing.assert_array_equal(path[-1], np.asarray(goal, dtype=float).reshape(-1))
    seg = np.diff(path, axis=0)
    assert result.length == pytest.approx(np.hypot(*seg.T).sum(), rel=1e-9, abs=1e-9)


def same_answer(a: PlanResult, b: PlanResult) -> None:
    assert (a.reason, a.feasible, a.evaluations, a.iterations, a.waypoints) == (
        b.reason, b.feasible, b.evaluations, b.iterations, b.waypoints), (a.message, b.message)
    np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.history, b.history)


# ------------------------------------------------------------------ properties
@given(case=maps(), config=configs(), data=st.data())
def test_plan_keeps_its_promises_on_random_maps_and_queries(
        case: MapCase, config: PlanConfig, data: st.DataObject) -> None:
    grid = case.grid
    expected_occupied = (case.values >= case.args['occupied_threshold']) | (
        case.args['unknown_is_occupied'] & (case.values < 0))
    np.testing.assert_array_equal(grid.occupied, expected_occupied)
    assert not np.any(grid.occupied & ~grid.blocked)
    start = draw_point(grid, data, 'start')
    goal = draw_point(grid, data, 'goal')

    result = plan(grid, start, goal, config)
    event(f'reason {result.reason.value}')
    cells = grid.width * grid.height
    event('cells ' + ('<= 100' if cells <= 100 else '<= 10k' if cells <= 10_000 else '> 10k'))
    check_result(grid, start, goal, result)

    expected = expected_reasons(grid, start, goal)
    complete = config.objective == 'default' and config.init == 'grid'
    if expected is None:
        if complete:
            assert result.reason is Reason.NONE, (
                f'start and goal are free and connected, got {result.reason.value}: '
                f'{result.message}')
        else:  # the paper objective / random init may fail to find a path, nothing else
            assert result.reason in (Reason.NONE, Reason.NO_VALID_PATH), result.message
    else:
        assert result.reason in expected, (
            f'got {result.reason.value} ({result.message}), expected one of '
            f'{sorted(r.value for r in expected)}')

    again = plan(case.rebuild(), start, goal, config)
    same_answer(result, again)


@given(case=maps(), data=st.data(), tolerance=st.floats(0.0, 5.0))
def test_goal_tolerance_moves_an_occupied_goal_at_most_that_far(
        case: MapCase, data: st.DataObject, tolerance: float) -> None:
    grid = case.grid
    start = draw_point(grid, data, 'start')
    goal = draw_point(grid, data, 'goal')
    config = PlanConfig(agents=4, iterations=2, seed=3, max_planning_time=0.0,
                        goal_tolerance=tolerance * grid.resolution)
    result = plan(grid, start, goal, config)
    assert result.reason in REASONS
    # The goal the planner may use instead: the nearest free point within the tolerance.
    target = goal
    if expected_reasons(grid, start, goal) == {Reason.GOAL_OCCUPIED} and tolerance > 0:
        target = grid.nearest_free(np.asarray(goal, dtype=float), tolerance * grid.resolution)
    expected = expected_reasons(grid, start, goal if target is None else target)
    event(f'expected {sorted(r.value for r in expected) if expected else "a path"}')
    if expected is None:  # free, connected: the grid seeding always finds a path
        assert result.feasible, f'{result.reason.value}: {result.message}'
    else:
        assert result.reason in expected, (result.reason.value, result.message)
    if result.feasible:
        path = np.asarray(result.path)
        assert not path_collides(grid, path)
        assert not oracle_segment_hits(grid, path)
        np.testing.assert_array_equal(path[0], start)
        assert np.hypot(*(path[-1] - np.asarray(goal))) <= tolerance * grid.resolution + 1e-9


@given(case=maps(), data=st.data())
def test_same_seed_same_answer_with_the_default_config(case: MapCase,
                                                       data: st.DataObject) -> None:
    """Determinism under the default optimizer settings (iterations cut for speed only)."""
    grid = case.grid
    start = draw_point(grid, data, 'start', INSIDE_KINDS)
    goal = draw_point(grid, data, 'goal')
    seed = data.draw(st.integers(0, 2**32), label='seed')
    config = PlanConfig(iterations=3, seed=seed, max_planning_time=0.0)
    first = plan(grid, start, goal, config)
    check_result(grid, start, goal, first)
    same_answer(first, plan(grid, start, goal, config))


@given(case=maps(), data=st.data())
def test_a_path_the_objective_finds_free_passes_the_final_check(
        case: MapCase, data: st.DataObject) -> None:
    """
    The optimizer's notion of feasible (the objective's nO == 0) is the final check's.

    Otherwise plan() optimizes towards a path it then throws away (NO_VALID_PATH although
    the optimizer found "a collision-free path"). Agents are drawn in the objective's own
    bounds, many exactly on a bound (where clipping puts them), with and without a
    reference path (the grid seeding's coordinate origin).
    """
    grid = case.grid
    start = draw_point(grid, data, 'start', INSIDE_KINDS)
    goal = draw_point(grid, data, 'goal', INSIDE_KINDS)
    assume(grid.contains(start) and grid.contains(goal))
    m = data.draw(st.integers(3, 8), label='waypoints')
    reference = None
    if data.draw(st.booleans(), label='reference'):
        fractions = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=2 * m,
                                                max_size=2 * m), label='reference'))
        xmin, xmax, ymin, ymax = grid.extent
        reference = np.column_stack([xmin + fractions[:m] * (xmax - xmin),
                                     ymin + fractions[m:] * (ymax - ymin)])
        reference[0], reference[-1] = start, goal
    objective = PathObjective(grid, start, goal, m, reference=reference)
    low, high = objective.bounds.T
    picks = data.draw(st.lists(st.sampled_from(['low', 'high', 'inside']),
                               min_size=objective.dim, max_size=objective.dim), label='picks')
    inside = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=objective.dim,
                                         max_size=objective.dim), label='inside'))
    agent = np.where(np.array(picks) == 'low', low, np.where(
        np.array(picks) == 'high', high, low + inside * (high - low)))
    n_obstacles = objective.evaluate(agent[None]).n_obstacles
    if n_obstacles[0] == 0:
        path = objective.paths(agent)
        assert not path_collides(grid, path), (
            f'objective says free, final check says collides: {path.tolist()} in extent '
            f'{grid.extent}')


def test_an_agent_on_its_lower_bound_decodes_inside_the_map() -> None:
    """Origin y = 0.1: bound ymin - 5.5 = -5.4, and -5.4 + 5.5 = 0.09999999999999964."""
    grid = Grid.from_mask(np.zeros((20, 20), dtype=bool), 1.0, 0.0, 0.1)
    reference = np.array([[1.5, 1.6], [5.5, 5.5], [18.5, 18.6]])
    objective = PathObjective(grid, reference[0], reference[-1], 3, reference=reference)
    agent = objective.bounds[:, 0]
    n_obstacles = objective.evaluate(agent[None]).n_obstacles
    assert n_obstacles[0] == 0
    path = objective.paths(agent)
    assert bool(grid.contains(path[1])), path[1].tolist()
    assert not path_collides(grid, path)


# ------------------------------------------------------------------ hostile arguments
HOSTILE_POSES = [
    None, 'abc', b'\x00\x01', {'x': 1.0}, [1.0], [1.0, 2.0, 3.0], [[1.0, 2.0], [3.0, 4.0]],
    [1 + 2j, 0.0], [math.nan, 1.0], [1.0, -math.inf], object(), [None, 1.0],
    [10 ** 400, 1.0], [1.0, -(10 ** 400)],
]


@pytest.mark.parametrize('bad', HOSTILE_POSES, ids=lambda v: repr(v)[:24])
def test_hostile_poses_give_invalid_pose_not_an_exception(bad: Any) -> None:
    grid = Grid.from_mask(np.zeros((4, 4), dtype=bool), 1.0)
    config = PlanConfig(agents=4, iterations=1, seed=0)
    for start, goal in ((bad, [2.5, 2.5]), ([1.5, 1.5], bad)):
        result = plan(grid, start, goal, config)
        assert result.reason is Reason.INVALID_POSE, result.message
        assert not result.feasible and result.path.shape == (0, 2)


@pytest.mark.parametrize('bad', [None, np.zeros((3, 3)), 'map.yaml', 42],
                         ids=lambda v: type(v).__name__)
def test_a_map_that_is_not_a_grid_gives_invalid_map(bad: Any) -> None:
    result = plan(bad, [0.5, 0.5], [1.5, 1.5], PlanConfig(agents=4, iterations=1, seed=0))
    assert result.reason is Reason.INVALID_MAP and not result.feasible


def test_two_waypoints_with_random_init() -> None:
    """With m = 2 there is no interior point to optimize; the straight segment is the only path."""
    grid = Grid.from_mask(np.zeros((1, 2), dtype=bool), 1.0)
    config = PlanConfig(waypoints=2, init='random', agents=4, iterations=1, seed=0)
    result = plan(grid, [0.5, 0.5], [1.5, 0.5], config)
    assert result.feasible and result.reason is Reason.NONE, result.message
    blocked = Grid.from_mask(np.array([[False, True, False]]), 1.0)
    result = plan(blocked, [0.5, 0.5], [2.5, 0.5], config)
    assert result.reason is Reason.NO_VALID_PATH and not result.feasible


def test_a_goal_on_the_far_border_of_the_extent_does_not_raise() -> None:
    """3 rows at 0.1 m: the extent's top is 0.30000000000000004, i.e. 3.0000000000000004 rows."""
    grid = Grid.from_mask(np.zeros((3, 1), dtype=bool), 0.1)
    top = grid.extent[3]
    assert bool(grid.contains([0.05, top]))
    result = plan(grid, [0.05, 0.05], [0.05, top], PlanConfig(agents=4, iterations=1, seed=0))
    check_result(grid, [0.05, 0.05], [0.05, top], result)
    assert result.reason in (Reason.NONE, Reason.GOAL_OCCUPIED), result.message


@pytest.mark.parametrize('start, goal', [([0.2, 5e-324], [12.5, 0.0]),
                                         ([12.5, 5e-324], [0.5, 0.5])])
def test_a_start_with_a_subnormal_coordinate_does_not_raise(start: list, goal: list) -> None:
    """A near-flat segment whose slope overflows (dy subnormal) must still be tested."""
    occupied = np.zeros((3, 25), dtype=bool)
    occupied[0, 1:9] = True
    grid = Grid.from_mask(occupied, 1.0)
    result = plan(grid, start, goal, PlanConfig(agents=4, iterations=2, seed=0))
    check_result(grid, start, goal, result)
