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

"""The seeding options of issue 12: seed_neighbours (homotopy) and seed_tighten."""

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
    """Return the forward moves of a search graph as (from, to) (col, row) cell arrays."""
    sources, targets = [], []
    for mask, move in zip(graph.masks, graph.moves, strict=True):
        nodes = np.flatnonzero(mask)
        cells = np.column_stack([nodes % graph.width, nodes // graph.width])
        sources.append(cells)
        targets.append(cells + move)
    return np.vstack(sources), np.vstack(targets)


@pytest.mark.parametrize('neighbours', [8, 16, 32])
@pytest.mark.parametrize('seed', [0, 1, 2])
def test_every_search_move_is_collision_free(neighbours: int, seed: int) -> None:
    grid = _random_grid(seed)
    a, b = (grid.cell_to_world(cells)
            for cells in _edges(seeding.grid_index(grid).graph_of(neighbours)))
    assert len(a) > 0
    assert not segments_collide(grid, a, b).any()


@pytest.mark.parametrize('neighbours', [8, 16, 32])
@pytest.mark.parametrize('seed', [0, 1, 2])
def test_search_is_shortest_against_scipy_dijkstra(neighbours: int, seed: int) -> None:
    """The compiled A* (both move directions) against scipy's Dijkstra on the same edges."""
    grid = _random_grid(seed, density=0.2)
    graph = seeding.grid_index(grid).graph_of(neighbours)
    a, b = _edges(graph)
    ids = np.concatenate([a[:, 1] * grid.width + a[:, 0], b[:, 1] * grid.width + b[:, 0]])
    other = np.concatenate([ids[len(a):], ids[:len(a)]])
    weights = np.tile(np.hypot(*(b - a).T), 2)
    n = grid.width * grid.height
    labels = seeding.grid_index(grid).labels.ravel()
    source = int(np.flatnonzero(labels == np.argmax(np.bincount(labels)[1:]) + 1)[0])
    dist = dijkstra(coo_matrix((weights, (ids, other)), shape=(n, n)).tocsr(), indices=source)
    source_cell = np.array([source % grid.width, source // grid.width])
    reachable = np.flatnonzero(labels == labels[source])
    assert reachable.size > 100
    for target in reachable[::7]:
        cells = graph.shortest(source_cell, np.array([target % grid.width,
                                                      target // grid.width]))
        steps = np.diff(cells, axis=0)
        assert {tuple(s) for s in np.abs(steps)} <= {tuple(np.abs(m)) for m in graph.moves}
        assert np.hypot(*steps.T).sum() == pytest.approx(dist[target], abs=1e-9)
    for target in np.flatnonzero((labels != labels[source]) & (labels > 0))[:5]:
        assert graph.shortest(source_cell, np.array([target % grid.width,
                                                     target // grid.width])) is None


@pytest.mark.parametrize('seed', [0, 1, 2, 3])
def test_components_are_scipys_four_connected_labels(seed: int) -> None:
    free = ~_random_grid(seed, size=60, density=0.4).blocked
    expected, count = ndimage.label(free, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    labels = seeding.free_components(free)
    assert labels.max() == count
    assert np.array_equal(labels, expected)


def test_the_compiled_search_refuses_bad_arguments_with_a_clear_error() -> None:
    graph = seeding.SearchGraph(np.ones((4, 5), dtype=bool))
    native = seeding._grid_search
    with pytest.raises(ValueError, match='source'):
        native.shortest(graph.masks, graph.moves, 5, 4, 20, 0, None)
    with pytest.raises(TypeError, match='moves'):
        native.shortest(graph.masks, graph.moves.astype(np.int64), 5, 4, 0, 3, None)
    with pytest.raises(ValueError, match='masks'):
        native.shortest(np.ascontiguousarray(graph.masks[:, :-1]), graph.moves, 5, 4, 0, 3, None)
    with pytest.raises(TypeError, match='labels'):
        native.label4(np.ones((4, 5), dtype=bool), np.zeros((4, 5), dtype=np.int64))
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
    eight = plan(grid, MAP1_START, MAP1_GOAL, PlanConfig(seed=0, seed_neighbours=(8,)))
    both = plan(grid, MAP1_START, MAP1_GOAL, PlanConfig(seed=0, seed_neighbours=(8, 32)))
    default = plan(grid, MAP1_START, MAP1_GOAL, PlanConfig(seed=0))  # (32,)
    assert eight.feasible and both.feasible and default.feasible
    assert both.length < eight.length - 0.01 * exact
    assert both.length / exact < 1.01 and default.length / exact < 1.01
    assert both.initial_length == pytest.approx(path_length(seeds[32]))
    assert default.initial_length == pytest.approx(path_length(seeds[32]))


def test_prepare_builds_the_graphs_the_plan_seeds_from() -> None:
    # prepare() runs when a map arrives (the node does it off the planning path): it must
    # build the search graphs of the config's seed_neighbours, so the plan builds none.
    grid = _random_grid(7)
    index = seeding.grid_index(grid)
    prepare(grid)
    assert set(index._graphs) == set(PlanConfig().seed_neighbours)
    prepare(grid, PlanConfig(seed_neighbours=(8, 16)))
    assert set(index._graphs) == {8, 16, *PlanConfig().seed_neighbours}
