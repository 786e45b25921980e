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

"""Path objectives: eq. (11) and its flaw, the default's ranking and guidance, encoding."""

import math

from hypothesis import given, settings, strategies as st
from igwo_planner.collision import path_obstacle_counts
from igwo_planner.grid import Grid
from igwo_planner.objective import make_objective, OBJECTIVES, paper_objective, PathObjective
from igwo_planner.planning import plan, PlanConfig
import numpy as np
import pytest

START, GOAL = (0.5, 0.5), (19.5, 19.5)


def _paper_map() -> Grid:
    """Return the paper's setting: 20 m x 20 m at 1 m, one obstacle cell on the diagonal."""
    occupied = np.zeros((20, 20), dtype=bool)
    occupied[10, 10] = True
    return Grid.from_mask(occupied, 1.0)


def _straight(objective: PathObjective) -> np.ndarray:
    """
    Return the agent of the straight start -> goal path.

    Its interior points all lie before the blocked cell, so exactly one segment crosses it.
    """
    interior = np.linspace((1.0, 1.0), (9.5, 9.5), objective.waypoints - 2)
    return objective.encode(np.vstack([START, interior, GOAL]))


def test_paper_objective_prefers_a_collision_to_every_feasible_path() -> None:
    grid = _paper_map()
    paper = make_objective(grid, START, GOAL, 20, 'paper')
    crossing = _straight(paper)  # the diagonal touches exactly one blocked cell
    evaluation = paper.evaluate(crossing[None])
    length, n_obstacles = evaluation.length, evaluation.n_obstacles
    assert n_obstacles.tolist() == [1]
    assert paper(crossing[None])[0] == pytest.approx(10.0)  # P * nO
    # Every feasible path is at least as long as the straight line: about 26.9 m > 10.
    assert length[0] == pytest.approx(19 * math.sqrt(2))
    # A real feasible path (found by plan()) scores its length, about 27-28: worse than 10.
    result = plan(grid, START, GOAL, PlanConfig(seed=0))
    assert result.feasible and 26.8 < result.length < 29.0 and result.path.shape == (20, 2)
    feasible = paper.encode(result.path)
    assert paper(feasible[None])[0] == pytest.approx(result.length)
    assert paper(crossing[None])[0] < paper(feasible[None])[0]
    # The default objective ranks them the right way round.
    default = make_objective(grid, START, GOAL, 20, 'default')
    assert default(feasible[None])[0] < default(crossing[None])[0]


def test_paper_objective_on_ingredients() -> None:
    assert paper_objective([27.0, 27.0], [0, 3]).tolist() == [27.0, 30.0]
    assert paper_objective([27.0], [1], penalty=5.0).tolist() == [5.0]


@settings(deadline=None, max_examples=25)
@given(seed=st.integers(0, 10 ** 6))
def test_default_ranks_every_feasible_path_first(seed: int) -> None:
    rng = np.random.default_rng(seed)
    occupied = rng.random((15, 20)) < 0.1
    occupied[0, 0] = occupied[-1, -1] = False
    grid = Grid.from_mask(occupied, 0.5)
    objective = make_objective(grid, (0.25, 0.25), (9.75, 7.25), 6)
    low, high = objective.bounds.T
    agents = low + rng.random((400, objective.dim)) * (high - low)
    # The longest feasible-looking extreme: zig-zag between opposite corners.
    corners = np.tile([[0.0, 0.0], [10.0, 7.5]], (2, 1)).reshape(-1)
    agents = np.vstack([agents, corners[None]])
    values = objective(agents)
    n_obstacles = objective.evaluate(agents).n_obstacles
    feasible = n_obstacles == 0
    if feasible.any() and (~feasible).any():
        assert values[feasible].max() < values[~feasible].min()
    assert np.all(values[~feasible] > objective.infeasible_offset)


def test_default_guides_toward_fewer_obstacle_cells() -> None:
    occupied = np.zeros((10, 20), dtype=bool)
    occupied[:, 9:12] = True  # a 3-cell thick wall across the map
    grid = Grid.from_mask(occupied, 1.0)
    objective = make_objective(grid, (1.5, 5.5), (18.5, 5.5), 3)
    straight = objective.encode([[1.5, 5.5], [10.5, 5.5], [18.5, 5.5]])
    slanted = objective.encode([[1.5, 5.5], [10.5, 9.5], [18.5, 5.5]])  # longer, more cells
    values = objective(np.stack([straight, slanted]))
    n_obstacles = objective.evaluate(np.stack([straight, slanted])).n_obstacles
    assert n_obstacles[0] < n_obstacles[1]
    assert values[0] < values[1]


def test_default_prefers_the_thin_crossing_at_equal_length() -> None:
    """Two mirror-image paths of one length: only the obstacle cells crossed tell them apart."""
    occupied = np.zeros((10, 20), dtype=bool)
    occupied[5:, 9:12] = True   # the upper half of the wall is 3 cells thick
    occupied[:5, 10] = True     # the lower half 1 cell
    objective = make_objective(Grid.from_mask(occupied, 1.0), (1.5, 5.0), (18.5, 5.0), 3)
    thick = objective.encode([[1.5, 5.0], [10.5, 7.5], [18.5, 5.0]])
    thin = objective.encode([[1.5, 5.0], [10.5, 2.5], [18.5, 5.0]])
    evaluation = objective.evaluate(np.stack([thick, thin]))
    assert evaluation.length[0] == pytest.approx(evaluation.length[1])
    assert evaluation.n_obstacles[1] < evaluation.n_obstacles[0]
    values = objective(np.stack([thick, thin]))
    assert values[1] < values[0]


def test_evaluate_matches_the_collision_module() -> None:
    rng = np.random.default_rng(5)
    occupied = rng.random((30, 40)) < 0.15
    grid = Grid.from_mask(occupied, 0.1, origin_x=-2.0, origin_y=1.0)
    start, goal = (-1.95, 1.05), (1.95, 3.95)
    objective = make_objective(grid, start, goal, 8)
    low, high = objective.bounds.T
    agents = low + rng.random((50, objective.dim)) * (high - low)
    evaluation = objective.evaluate(agents)
    length, n_obstacles = evaluation.length, evaluation.n_obstacles
    paths = objective.paths(agents)
    assert np.allclose(paths[:, 0], start) and np.allclose(paths[:, -1], goal)
    assert np.array_equal(n_obstacles, path_obstacle_counts(grid, paths))
    assert np.allclose(length, np.hypot(*np.diff(paths, axis=1).transpose(2, 0, 1)).sum(1))
    # Bounds are the map's extent in world metres, whatever the parametrization.
    xmin, xmax, ymin, ymax = grid.extent
    assert np.allclose(paths.reshape(-1, 2).min(0) >= [xmin, ymin], True)
    assert np.allclose(objective.paths(high)[1:-1], [xmax, ymax])
    assert np.allclose(objective.paths(low)[1:-1], [xmin, ymin])


def test_agents_are_relative_to_the_map_corner() -> None:
    # Moving the map's origin moves nothing for the optimizer: same agents, same values.
    occupied = np.random.default_rng(2).random((20, 20)) < 0.2
    a = make_objective(Grid.from_mask(occupied, 1.0), START, GOAL, 10)
    shifted = Grid.from_mask(occupied, 1.0, origin_x=-500.0, origin_y=1000.0)
    b = make_objective(shifted, np.add(START, (-500, 1000)), np.add(GOAL, (-500, 1000)), 10)
    agents = np.random.default_rng(3).random((30, a.dim)) * 20
    assert np.array_equal(a.bounds, b.bounds)
    assert np.array_equal(a(agents), b(agents))


def test_reference_parametrization_and_encoding() -> None:
    grid = _paper_map()
    reference = np.linspace(START, GOAL, 6)
    objective = make_objective(grid, START, GOAL, 6, reference=reference)
    assert np.array_equal(objective.encode(reference), np.zeros(8))
    assert np.allclose(objective.paths(np.zeros(8)), reference)
    path = reference + np.array([0.3, -0.2])
    path[0], path[-1] = START, GOAL
    assert np.allclose(objective.paths(objective.encode(path)), path)
    with pytest.raises(ValueError):
        make_objective(grid, START, GOAL, 6, reference=reference[:3])


def test_points_off_the_map_count_as_collisions() -> None:
    grid = Grid.from_mask(np.zeros((20, 20), dtype=bool), 1.0)
    objective = make_objective(grid, START, GOAL, 3)
    values = objective(np.array([[10.0, 10.0], [25.0, 10.0], [math.nan, 1.0]]))
    n_obstacles = objective.evaluate(np.array([[25.0, 10.0]])).n_obstacles
    assert n_obstacles[0] >= 1
    assert values[0] == pytest.approx(19 * math.sqrt(2))
    assert values[1] > objective.infeasible_offset and values[2] > objective.infeasible_offset


def test_validation() -> None:
    grid = _paper_map()
    assert OBJECTIVES == ('default', 'paper')
    with pytest.raises(ValueError, match='objective'):
        make_objective(grid, START, GOAL, 20, 'nope')
    with pytest.raises(ValueError, match='waypoints'):
        make_objective(grid, START, GOAL, 1)
    with pytest.raises(ValueError, match='penalty'):
        make_objective(grid, START, GOAL, 20, penalty=-1.0)


def test_agents_on_their_bounds_decode_inside_the_map() -> None:
    # Offsets from a reference: low = xmin - ref, and (xmin - ref) + ref can round outside.
    for origin in ((0.0, 0.1), (-10.0, -10.0), (0.3, 7.7)):
        grid = Grid.from_mask(np.zeros((20, 20), dtype=bool), 0.05, *origin)
        xmin, xmax, ymin, ymax = grid.extent
        reference = np.array([[xmin + 0.07, ymin + 0.08], [xmin + 0.55, ymax - 0.35],
                              [xmax - 0.01, ymax - 0.03]])
        objective = make_objective(grid, reference[0], reference[-1], 3, reference=reference)
        for agent in objective.bounds.T:
            path = objective.paths(agent)
            assert grid.contains(path).all(), (origin, path.tolist())
            counts = objective.evaluate(agent[None]).n_obstacles
            assert counts[0] == path_obstacle_counts(grid, path)


def test_values_above_what_is_needed_may_be_bounds_the_rest_are_exact() -> None:
    # objective(x, above): a value at most above[i] is the exact one; a larger one may be
    # any value above above[i] (the walk of a colliding path stops once nO puts it there).
    rng = np.random.default_rng(3)
    occupied = rng.random((60, 60)) < 0.01
    occupied[:3, :3] = occupied[-3:, -3:] = False
    grid = Grid.from_mask(occupied, 0.5)
    objective = make_objective(grid, (0.25, 0.25), (29.75, 29.75), 12)
    x = rng.random((200, objective.dim)) * 30.0 - objective.origin
    x[::4] = rng.normal(0.0, 0.5, x[::4].shape) - objective.origin + np.tile(
        np.linspace(0.25, 29.75, 12)[1:-1, None], (1, 2)).reshape(-1)  # near the diagonal
    exact = objective(x)
    assert (exact < objective.infeasible_offset).any()  # some feasible, most colliding
    above = np.concatenate([np.full(50, 0.0), rng.choice(exact, 100),
                            exact[150:] + rng.normal(0.0, 1.0, 50)])
    got = objective(x, above=above)
    needed = exact <= above
    assert np.array_equal(got[needed], exact[needed])
    assert np.all(got[~needed] > above[~needed]) and np.all(got <= exact)
    assert (got < exact).any()  # some walks did stop early
    paper = make_objective(grid, (0.25, 0.25), (29.75, 29.75), 12, 'paper')
    assert np.array_equal(paper(x, above=above), paper(x))  # eq. (11) is always exact
