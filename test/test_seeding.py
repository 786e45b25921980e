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

"""The seed's grid search (moves, costs, components), seed_neighbours and seed_tighten."""

import gc
import itertools
import sys

from igwo_planner import visibility
from igwo_planner.collision import path_collides, segments_collide
from igwo_planner.experiments import paper_maps
from igwo_planner.grid import Grid
from igwo_planner.planning import plan, PlanConfig, prepare, seeding
from igwo_planner.planning.polyline import path_length
import numpy as np
import pytest
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

#: A query on paper map1 where the 8-connected search takes the wrong side of an obstacle
#: (found by bench/planners.py's queries: 1.035 x the exact shortest once tightened).
MAP1_START, MAP1_GOAL = np.array([18.5, 2.5]), np.array([9.5, 17.5])


def _random_grid(seed: int, size: int = 40, density: float = 0.25) -> Grid:
    rng = np.random.default_rng(seed)
    return Grid.from_mask(rng.random((size, size)) < density, 0.5)


def _seed(grid: Grid, start: np.ndarray, goal: np.ndarray, neighbours: int) -> np.ndarray:
    index = seeding.grid_index(grid)
    polyline = seeding.grid_polyline(index, grid, start, goal, grid.world_to_cell(start),
                                     grid.world_to_cell(goal), neighbours)
    return seeding.string_pull(grid, polyline)


def _edges(graph: seeding.SearchGraph) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the forward moves of a search graph as (from, to) (col, row) cell arrays.

    The numpy reference of the compiled footprint check: a move is allowed from the cells
    whose shifted footprint cells are all free, its target on the map.
    """
    free = ~graph.blocked
    height, width = free.shape
    pad = 3
    padded = np.zeros((height + 2 * pad, width + 2 * pad), dtype=bool)
    padded[pad:pad + height, pad:pad + width] = free
    table = graph._table
    sources, targets = [], []
    for m, move in enumerate(table.moves):
        allowed = free.copy()
        dc, dr = move
        allowed &= padded[pad + dr:pad + dr + height, pad + dc:pad + dc + width]
        for col, row in table.cells[table.first[m]:table.first[m + 1]]:
            allowed &= padded[pad + row:pad + row + height, pad + col:pad + col + width]
        rows, cols = np.nonzero(allowed)
        cells = np.column_stack([cols, rows])
        sources.append(cells)
        targets.append(cells + move)
    return np.vstack(sources), np.vstack(targets)


def _cell_lengths(a: np.ndarray, b: np.ndarray) -> list[tuple[int, int, float]]:
    """
    Return (col, row, length inside) of the cells a cell-unit segment a -> b crosses.

    Independent of the planner's clipping: the segment is cut at every grid line it
    crosses, and each piece (of positive length) lies in the cell of its midpoint.
    """
    delta = b - a
    cuts = [0.0, 1.0]
    for axis in range(2):
        if delta[axis] != 0:
            lo, hi = sorted((a[axis], b[axis]))
            for line in range(int(np.ceil(lo)), int(np.floor(hi)) + 1):
                cuts.append((line - a[axis]) / delta[axis])
    cuts = np.unique(np.clip(cuts, 0.0, 1.0))
    out = []
    for t0, t1 in itertools.pairwise(cuts):
        if t1 > t0:
            mid = a + 0.5 * (t0 + t1) * delta
            out.append((int(np.floor(mid[0])), int(np.floor(mid[1])),
                        (t1 - t0) * float(np.hypot(*delta))))
    return out


def _reference_costs(a: np.ndarray, b: np.ndarray, values: np.ndarray | None,
                     scale: float) -> np.ndarray:
    """Return each move's cost: length + scale * (sum of length inside x value)."""
    lengths = np.hypot(*(b - a).T)
    if values is None:
        return lengths
    out = lengths.copy()
    for i, (p, q) in enumerate(zip(a, b, strict=True)):
        for col, row, inside in _cell_lengths(p + 0.5, q + 0.5):
            out[i] += scale * inside * float(values[row, col])
    return out


def _path_cost(cells: np.ndarray, values: np.ndarray | None, scale: float) -> float:
    return float(_reference_costs(cells[:-1], cells[1:], values, scale).sum())


@pytest.mark.parametrize('neighbours', [8, 16, 32])
@pytest.mark.parametrize('seed', [0, 1, 2])
def test_every_search_move_is_collision_free(neighbours: int, seed: int) -> None:
    grid = _random_grid(seed)
    a, b = (grid.cell_to_world(cells)
            for cells in _edges(seeding.grid_index(grid).graph_of(neighbours)))
    assert len(a) > 0
    assert not segments_collide(grid, a, b).any()


def _check_against_dijkstra(graph: seeding.SearchGraph, grid: Grid,
                            values: np.ndarray | None, scale: float) -> None:
    """Check the compiled A* (both move directions) against scipy's Dijkstra, same edges."""
    a, b = _edges(graph)
    ids = np.concatenate([a[:, 1] * grid.width + a[:, 0], b[:, 1] * grid.width + b[:, 0]])
    other = np.concatenate([ids[len(a):], ids[:len(a)]])
    weights = np.tile(_reference_costs(a, b, values, scale), 2)
    n = grid.width * grid.height
    labels = seeding.grid_index(grid).labels.ravel()
    source = int(np.flatnonzero(labels == np.argmax(np.bincount(labels)[1:]) + 1)[0])
    dist = dijkstra(coo_matrix((weights, (ids, other)), shape=(n, n)).tocsr(), indices=source)
    source_cell = np.array([source % grid.width, source // grid.width])
    reachable = np.flatnonzero(labels == labels[source])
    assert reachable.size > 100
    moves = {tuple(m) for m in graph.moves} | {tuple(-m) for m in graph.moves}
    for target in reachable[::7]:
        cells = graph.shortest(source_cell, np.array([target % grid.width,
                                                      target // grid.width]))
        assert {tuple(s) for s in np.diff(cells, axis=0)} <= moves
        assert not segments_collide(grid, grid.cell_to_world(cells[:-1]),
                                    grid.cell_to_world(cells[1:])).any()
        assert _path_cost(cells, values, scale) == pytest.approx(dist[target], abs=1e-9)
    for target in np.flatnonzero((labels != labels[source]) & (labels > 0))[:5]:
        assert graph.shortest(source_cell, np.array([target % grid.width,
                                                     target // grid.width])) is None


@pytest.mark.parametrize('neighbours', [8, 16, 32])
@pytest.mark.parametrize('seed', [0, 1, 2])
def test_search_is_shortest_against_scipy_dijkstra(neighbours: int, seed: int) -> None:
    grid = _random_grid(seed, density=0.2)
    _check_against_dijkstra(seeding.grid_index(grid).graph_of(neighbours), grid, None, 0.0)


@pytest.mark.parametrize('dtype', [np.uint8, np.float32])
@pytest.mark.parametrize('neighbours', [8, 32])
@pytest.mark.parametrize('seed', [0, 1])
def test_costed_search_is_cheapest_against_scipy_dijkstra(
        dtype: type, neighbours: int, seed: int) -> None:
    """Edge cost = length + w / 100 * the exact line integral of the values (w = 4)."""
    grid = _random_grid(seed, density=0.2)
    rng = np.random.default_rng(seed + 10)
    values = rng.integers(0, 99, grid.blocked.shape).astype(dtype)
    graph = seeding.SearchGraph(grid.blocked, neighbours, values, 0.04)
    _check_against_dijkstra(graph, grid, values, 0.04)
    plain = seeding.SearchGraph(grid.blocked, neighbours)
    labels = seeding.grid_index(grid).labels
    largest = np.argwhere(labels == np.argmax(np.bincount(labels.ravel())[1:]) + 1)
    ends = largest[[0, -1]][:, ::-1]
    costed, shortest = graph.shortest(*ends), plain.shortest(*ends)
    # the costed path is the cheaper on the values, the plain one the shorter, and they differ
    assert _path_cost(costed, values, 0.04) < _path_cost(shortest, values, 0.04) - 1e-6
    assert _path_cost(shortest, None, 0.0) <= _path_cost(costed, None, 0.0) + 1e-9


@pytest.mark.parametrize('neighbours', [8, 16, 32])
def test_footprint_lengths_are_the_cells_crossed(neighbours: int) -> None:
    table = seeding.MOVES[neighbours]
    for m, (dc, dr) in enumerate(table.moves):
        span = slice(table.first[m], table.first[m + 1])
        with_length = {(int(c), int(r)): float(x) for (c, r), x in
                       zip(table.cells[span], table.lengths[span], strict=True) if x > 0}
        expected = {(c, r): x for c, r, x in _cell_lengths(np.array([0.5, 0.5]),
                                                           np.array([dc + 0.5, dr + 0.5]))}
        assert with_length.keys() == expected.keys()
        for cell, length in expected.items():
            assert with_length[cell] == pytest.approx(length, abs=1e-12)
        assert table.lengths[span].sum() == pytest.approx(np.hypot(dc, dr), abs=1e-12)


def test_costed_search_refuses_bad_values() -> None:
    blocked = np.zeros((4, 5), dtype=bool)
    for bad in (np.zeros((4, 5), dtype=np.int16), np.zeros((5, 4), dtype=np.uint8),
                np.full((4, 5), -1.0, dtype=np.float32),
                np.full((4, 5), np.nan, dtype=np.float32)):
        with pytest.raises(ValueError, match='values'):
            seeding.SearchGraph(blocked, 8, bad, 0.01)
    with pytest.raises(ValueError, match='cost_scale'):
        seeding.SearchGraph(blocked, 8, np.zeros((4, 5), dtype=np.uint8), -1.0)


@pytest.mark.parametrize('seed', [0, 1, 2, 3])
def test_components_are_scipys_four_connected_labels(seed: int) -> None:
    blocked = _random_grid(seed, size=60, density=0.4).blocked
    expected, count = ndimage.label(~blocked, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    labels = seeding.free_components(blocked)
    assert labels.max() == count
    assert np.array_equal(labels, expected)


@pytest.mark.parametrize('spacing', [2, 3])
def test_components_take_a_wider_label_type_only_when_the_count_needs_it(spacing: int) -> None:
    # isolated free cells every `spacing` cells: 400 (spacing 2) or 196 components
    blocked = np.ones((40, 40), dtype=bool)
    blocked[::spacing, ::spacing] = False
    expected, count = ndimage.label(~blocked, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    labels = seeding.free_components(blocked)
    assert labels.dtype == (np.uint16 if count > 255 else np.uint8)
    assert np.array_equal(labels, expected)
    narrow = np.empty(blocked.shape, dtype=np.uint8)
    assert seeding._grid_search.label4(blocked, narrow) == (-1 if count > 255 else count)


def test_the_compiled_search_refuses_bad_arguments_with_a_clear_error() -> None:
    graph = seeding.SearchGraph(np.zeros((4, 5), dtype=bool))
    native = seeding._grid_search
    t = graph._table
    names = ('blocked', 'moves', 'first', 'cells', 'lengths', 'source', 'target', 'targets',
             'values', 'scale')
    good = (graph.blocked, t.moves, t.first, t.cells, t.lengths, 0, 3, None, None, 0.0)
    arrays = good[:5]
    held = [sys.getrefcount(a) for a in arrays]

    def call(**changes: object) -> object:
        args = dict(zip(names, good, strict=True))
        args.update(changes)
        return native.shortest(*args.values())

    with pytest.raises(ValueError, match='source'):
        call(source=20)
    with pytest.raises(TypeError, match='moves'):
        call(moves=t.moves.astype(np.int64))
    with pytest.raises(ValueError, match='cells'):
        call(cells=t.cells + 2)  # a footprint outside its move's box would read off the map
    with pytest.raises(ValueError, match='first'):
        call(first=t.first[:-1])
    with pytest.raises(ValueError, match='shape'):
        call(targets=np.ones((5, 4), dtype=bool))
    with pytest.raises(TypeError, match='values'):
        call(values=np.zeros((4, 5), dtype=np.float64), scale=1.0)
    with pytest.raises(ValueError, match='scale'):
        call(values=np.zeros((4, 5), dtype=np.uint8), scale=-1.0)
    with pytest.raises(TypeError, match='labels'):
        native.label4(np.zeros((4, 5), dtype=bool), np.zeros((4, 5), dtype=np.int64))
    # A refused call holds no buffer: the arrays it had taken are released again.
    gc.collect()
    assert [sys.getrefcount(a) for a in arrays] == held
    assert graph.shortest(np.array([0, 0]), np.array([4, 3])).tolist()[-1] == [4, 3]


def test_more_directions_give_more_moves_on_a_free_map() -> None:
    grid = Grid.from_mask(np.zeros((10, 10), dtype=bool), 1.0)
    counts = [len(_edges(seeding.grid_index(grid).graph_of(n))[0]) for n in (8, 16, 32)]
    # interior cells have 8, 16 and 32 neighbours: the counts grow accordingly
    assert counts[0] < counts[1] < counts[2]


@pytest.mark.parametrize('seed', [3, 4, 5, 6])
def test_tighten_keeps_the_path_feasible_and_never_longer(seed: int) -> None:
    grid = _random_grid(seed)
    labels = seeding.grid_index(grid).labels
    largest = np.argmax(np.bincount(labels.ravel())[1:]) + 1
    region = np.argwhere(labels == largest)  # (row, col), start and goal connected
    start, goal = grid.cell_to_world(region[0][::-1]), grid.cell_to_world(region[-1][::-1])
    pulled = _seed(grid, start, goal, 8)
    tight = seeding.tighten(grid, pulled, 20)
    assert not path_collides(grid, tight)
    assert np.array_equal(tight[0], start) and np.array_equal(tight[-1], goal)
    assert path_length(tight) <= path_length(pulled) + 1e-9


def test_tighten_pulls_the_seed_onto_the_corners() -> None:
    occupied = np.zeros((30, 30), dtype=bool)
    occupied[8:22, 12:18] = True  # one block across the straight line
    grid = Grid.from_mask(occupied, 1.0)
    start, goal = np.array([3.5, 14.5]), np.array([26.5, 16.5])
    exact, _ = visibility.shortest_path(grid, start, goal)
    pulled = _seed(grid, start, goal, 8)
    tight = seeding.tighten(grid, pulled, 20)
    assert path_length(pulled) / exact > 1.01  # vertices at cell centres: slack
    assert path_length(tight) / exact < 1.001
    assert not path_collides(grid, tight)


def test_bad_seed_options_are_refused() -> None:
    for bad in ({'seed_neighbours': 8}, {'seed_neighbours': ()}, {'seed_neighbours': (12,)},
                {'seed_neighbours': (True,)}, {'seed_tighten': -1},
                {'seed_tighten': 2.5}):
        with pytest.raises(ValueError):
            PlanConfig(**bad)


def test_more_directions_find_the_shorter_side_of_an_obstacle() -> None:
    grid = paper_maps.paper_map('map1').grid()
    exact, _ = visibility.shortest_path(grid, MAP1_START, MAP1_GOAL)
    seeds = {n: seeding.tighten(grid, _seed(grid, MAP1_START, MAP1_GOAL, n), 20)
             for n in (8, 32)}
    for path in seeds.values():
        assert not path_collides(grid, path)
    # the two searches take different sides: no tightening closes the gap between them
    assert path_length(seeds[8]) / exact > 1.02
    assert path_length(seeds[32]) / exact < 1.01
    # on whole cells (seed_refine=1), as the seeds above
    eight = plan(grid, MAP1_START, MAP1_GOAL, PlanConfig(seed=0, seed_neighbours=(8,),
                                                         seed_refine=1))
    both = plan(grid, MAP1_START, MAP1_GOAL, PlanConfig(seed=0, seed_neighbours=(8, 32),
                                                        seed_refine=1))
    default = plan(grid, MAP1_START, MAP1_GOAL, PlanConfig(seed=0, seed_refine=1))  # (32,)
    assert eight.feasible and both.feasible and default.feasible
    assert both.length < eight.length - 0.01 * exact
    assert both.length / exact < 1.01 and default.length / exact < 1.01
    assert both.initial_length == pytest.approx(path_length(seeds[32]))
    assert default.initial_length == pytest.approx(path_length(seeds[32]))


def test_prepare_builds_the_graphs_the_plan_seeds_from() -> None:
    # prepare() runs when a map arrives (the node does it off the planning path): it must
    # build the search graphs of the config's seed_neighbours, so the plan builds none.
    grid = _random_grid(7)  # 40 x 40: split 4 x 4 within REFINED_MAX_CELLS
    index = seeding.grid_index(grid)
    prepare(grid)
    assert set(index._graphs) == {(n, 4) for n in PlanConfig().seed_neighbours}
    prepare(grid, PlanConfig(seed_neighbours=(8, 16), seed_refine=1))
    default = {(n, 4) for n in PlanConfig().seed_neighbours}
    assert set(index._graphs) == {(8, 1), (16, 1), *default}


def test_the_split_is_as_fine_as_the_cell_budget_allows() -> None:
    def split(size: int, refine: int = 4) -> int:
        return seeding.grid_index(Grid.from_mask(np.zeros((size, size), dtype=bool),
                                                 1.0)).split_of(refine)

    assert split(20) == 4 and split(20, refine=2) == 2 and split(20, refine=1) == 1
    assert split(128) == 2  # 128^2 x 2^2 = REFINED_MAX_CELLS
    assert split(129) == 1 and split(300) == 1


@pytest.mark.parametrize('seed', [0, 1, 2, 3])
def test_a_split_search_is_collision_free_from_start_to_goal(seed: int) -> None:
    grid = _random_grid(seed, size=30)
    labels = seeding.grid_index(grid).labels
    largest = np.argwhere(labels == np.argmax(np.bincount(labels.ravel())[1:]) + 1)
    rng = np.random.default_rng(seed)
    for _ in range(5):
        ends = largest[rng.choice(len(largest), 2)][:, ::-1]
        start, goal = grid.cell_to_world(ends) + rng.uniform(-0.2, 0.2, (2, 2))
        polyline = seeding.grid_polyline(seeding.grid_index(grid), grid, start, goal, *ends,
                                         32, 4)
        assert np.array_equal(polyline[0], start) and np.array_equal(polyline[-1], goal)
        assert not path_collides(grid, polyline)
        # sub-cell centres: a quarter of a cell apart
        inner = (polyline[1:-1] - [grid.origin_x, grid.origin_y]) / (grid.resolution / 4)
        assert np.allclose(inner - np.floor(inner), 0.5)


def test_the_split_search_takes_the_narrow_passage_that_is_shorter() -> None:
    # A fresh paper-like map (seed 5045) whose shortest path threads a one-cell passage:
    # searched on whole cells the seed goes round the open side, 2.6 % longer, and stays
    # there; split 4 x 4 it takes the passage.
    m = paper_maps.generate(5045)
    grid = m.grid()
    exact, _ = visibility.shortest_path(grid, np.array(m.start), np.array(m.goal))
    whole = plan(grid, m.start, m.goal, PlanConfig(seed=0, seed_refine=1))
    split = plan(grid, m.start, m.goal, PlanConfig(seed=0))
    assert whole.feasible and split.feasible
    assert whole.length / exact > 1.02
    assert split.length / exact < 1.002
