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

"""Cost-aware planning: w = 0 is today's planner bit for bit, w > 0 lowers J, soundly."""

import hashlib
import itertools
from pathlib import Path

from igwo_planner.collision import path_collides
from igwo_planner.experiments import paper_maps
from igwo_planner.grid import Grid
from igwo_planner.mapfile import load_grid
from igwo_planner.objective import make_objective
from igwo_planner.path_cost import PathCost
from igwo_planner.planning import plan, PlanConfig, seeding
from igwo_planner.planning.polyline import path_length
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

#: sha256 of the seeded plans of :func:`_fingerprint`, recorded on the planner without the
#: cost-aware objective (the largemap branch at 8f8a8b9, seed_refine 4; main at a83c6bb,
#: before seed_refine, gave b5f8afbf...): w = 0 must keep every bit of them.
SHORTEST_PATH_FINGERPRINT = '0807d94f0b2d8c3076ea49af10fce31a9d3b9106406df902292c618ed7122c96'


def _fingerprint() -> str:
    digest = hashlib.sha256()
    cases = [(m.grid(), m.start, m.goal) for m in paper_maps.paper_maps()]
    tb3 = load_grid(ROOT / 'maps' / 'tb3_sandbox.yaml', inflation_radius=0.1)
    cases.append((tb3, (-1.5, -0.5), (1.5, 0.6)))
    for grid, start, goal in cases:
        for seed in (0, 1):
            result = plan(grid, start, goal, PlanConfig(seed=seed, max_planning_time=0))
            digest.update(np.ascontiguousarray(result.path).tobytes())
            digest.update(np.float64(result.length).tobytes())
            digest.update(np.asarray(result.history, dtype=float).tobytes())
    return digest.hexdigest()


def test_w_0_plans_are_the_shortest_path_planners_bit_for_bit() -> None:
    assert _fingerprint() == SHORTEST_PATH_FINGERPRINT


def _ridge(size: int = 40) -> Grid:
    """
    Return a wall the path goes round, and a costly ridge (value 90) across every route.

    The shortest path crosses the ridge on a slant; at w = 4 crossing it more squarely is
    cheaper.
    """
    data = np.zeros((size, size), dtype=np.int8)
    data[5:35, 20] = 100
    data[18:22, 2:38] = np.maximum(data[18:22, 2:38], 90)
    return Grid.from_occupancy_grid(data.reshape(-1), size, size, 0.25, 0.0, 0.0,
                                    occupied_threshold=99, inflation_radius=0.25)


START, GOAL = (2.0, 3.0), (8.0, 8.0)


def test_a_grid_with_values_at_w_0_plans_as_its_mask() -> None:
    costly = _ridge()
    bare = Grid(costly.occupied, costly.blocked, costly.resolution)
    assert costly.values is not None and bare.values is None
    a = plan(costly, START, GOAL, PlanConfig(seed=3, max_planning_time=0))
    b = plan(bare, START, GOAL, PlanConfig(seed=3, max_planning_time=0))
    assert np.array_equal(a.path, b.path) and np.array_equal(a.history, b.history)
    assert a.cost == a.length == b.length


def test_a_weight_lowers_j_and_reports_length_and_cost() -> None:
    grid = _ridge()
    shortest = plan(grid, START, GOAL, PlanConfig(seed=0, max_planning_time=0))
    aware = plan(grid, START, GOAL, PlanConfig(seed=0, max_planning_time=0, cost_weight=4.0))
    cost = PathCost(grid, 4.0)
    assert aware.feasible and not path_collides(grid, aware.path)
    assert aware.cost == pytest.approx(cost.polyline(aware.path))
    assert aware.length == pytest.approx(path_length(aware.path))
    assert aware.cost >= aware.length
    assert aware.cost < cost.polyline(shortest.path) - 0.1
    assert aware.length > shortest.length
    assert aware.cost <= aware.initial_cost + 1e-9  # never worse than its seed


def _costly_square() -> Grid:
    """Return 20 m of open space with a costly square (value 90) in its middle."""
    data = np.zeros((20, 20), dtype=np.int8)
    data[5:15, 5:15] = 90
    return Grid.from_occupancy_grid(data.reshape(-1), 20, 20, 1.0, 0.0, 0.0,
                                    occupied_threshold=99)


def _detour_round_the_square() -> np.ndarray:
    """Return a 49-vertex polyline going round the costly square (16 points a side)."""
    corners = np.array([(2.5, 10.0), (2.5, 17.5), (17.5, 17.5), (17.5, 10.0)])
    return np.vstack([np.linspace(a, b, 16, endpoint=False)
                      for a, b in itertools.pairwise(corners)] + [corners[-1:]])


def test_a_free_straight_segment_loses_to_a_cheaper_detour() -> None:
    # The straight line is collision-free, so at w = 0 it is the answer; at w = 4 the
    # costed grid search finds the way round the square, which IGWO refines.
    grid = _costly_square()
    start, goal = (2.5, 10.0), (17.5, 10.0)
    straight = plan(grid, start, goal, PlanConfig(seed=0))
    assert straight.waypoints == 2 and straight.cost == straight.length == 15.0
    aware = plan(grid, start, goal, PlanConfig(seed=0, cost_weight=4.0, max_planning_time=0))
    cost = PathCost(grid, 4.0)
    assert aware.feasible and aware.cost == pytest.approx(cost.polyline(aware.path))
    assert aware.cost < 0.7 * cost.polyline(straight.path)  # 15 + 10 x 3.6 = 51 straight
    assert aware.initial_cost < 0.7 * cost.polyline(straight.path)  # the seed went round


def test_string_pulling_and_tightening_accept_only_lower_j() -> None:
    # A costly square in open space, and a polyline round it: the blind chord cuts
    # straight through the square, the cost-aware pull keeps the detour.
    grid = _costly_square()
    cost = PathCost(grid, 4.0)
    polyline = _detour_round_the_square()
    pulled = seeding.string_pull(grid, polyline, cost=cost)
    blind = seeding.string_pull(grid, polyline)
    assert blind.shape[0] == 2  # the chord is collision-free
    assert cost.polyline(pulled) <= cost.polyline(polyline) + 1e-9
    assert cost.polyline(pulled) < 0.8 * cost.polyline(blind)
    tight = seeding.tighten(grid, pulled, 20, cost)
    assert cost.polyline(tight) <= cost.polyline(pulled) + 1e-9
    assert cost.polyline(tight) < cost.polyline(polyline) - 1.0  # it does pull the corners in
    assert not path_collides(grid, tight)
    assert path_length(seeding.tighten(grid, pulled, 20)) < path_length(tight)  # blind: shorter


def test_every_feasible_path_ranks_above_every_colliding_one_with_a_weight() -> None:
    grid = _ridge()
    objective = make_objective(grid, START, GOAL, 6, cost=PathCost(grid, 4.0, 0.0))
    rng = np.random.default_rng(2)
    low, high = objective.bounds.T
    agents = low + rng.random((400, objective.dim)) * (high - low)
    values = objective(agents)
    evaluation = objective.evaluate(agents)
    feasible = evaluation.feasible
    assert feasible.any() and (~feasible).any()
    assert values[~feasible].min() > values[feasible].max()
    np.testing.assert_array_equal(values[feasible], evaluation.cost[feasible])
    assert np.all(evaluation.cost >= evaluation.length)


def test_a_cost_of_another_grid_is_refused() -> None:
    with pytest.raises(ValueError, match='same grid'):
        make_objective(_ridge(), START, GOAL, 6, cost=PathCost(_ridge(), 1.0))


@pytest.mark.parametrize('field', ['cost_weight', 'unknown_cost'])
def test_plan_config_refuses_bad_cost_settings(field: str) -> None:
    with pytest.raises(ValueError, match=field):
        PlanConfig(**{field: -1.0})


def test_unknown_cells_are_priced_by_unknown_cost_in_the_plan() -> None:
    # An unknown square on the direct route, traversable (unknown_is_occupied false): free
    # to cross at unknown_cost 0, gone round at unknown_cost 90 (the search prices it too).
    data = np.zeros((20, 20), dtype=np.int8)
    data[5:15, 5:15] = -1
    grid = Grid.from_occupancy_grid(data.reshape(-1), 20, 20, 1.0, 0.0, 0.0,
                                    unknown_is_occupied=False)
    start, goal = (2.5, 10.0), (17.5, 10.0)
    through = plan(grid, start, goal, PlanConfig(seed=0, cost_weight=4.0, unknown_cost=0.0))
    around = plan(grid, start, goal, PlanConfig(seed=0, cost_weight=4.0, unknown_cost=90.0,
                                                max_planning_time=0))
    assert through.length == through.cost == 15.0  # the straight segment, J = L
    assert around.feasible and around.length > 20.0
    assert around.cost == pytest.approx(PathCost(grid, 4.0, 90.0).polyline(around.path))
    assert around.cost < 0.7 * PathCost(grid, 4.0, 90.0).polyline(through.path)


def test_a_pull_tolerance_trades_a_bounded_share_of_j_for_fewer_vertices() -> None:
    # seed_pull_tolerance t: a shortcut may cost up to 1 + t times the stretch it replaces,
    # so the pulled J is within 1 + t of the polyline's, from fewer or as many vertices; a
    # large t accepts the chord through the costly square.  At w = 0 nothing changes.
    grid = _costly_square()
    cost = PathCost(grid, 4.0)
    polyline = _detour_round_the_square()
    strict = seeding.string_pull(grid, polyline, cost=cost)
    assert np.array_equal(seeding.string_pull(grid, polyline, cost=cost, tolerance=0.0), strict)
    counts = []
    for tolerance in (0.0, 1e-3, 0.05, 0.3, 10.0):
        pulled = seeding.string_pull(grid, polyline, cost=cost, tolerance=tolerance)
        assert cost.polyline(pulled) <= (1.0 + tolerance) * cost.polyline(polyline) + 1e-9
        assert not path_collides(grid, pulled)
        assert all((polyline == p).all(axis=1).any() for p in pulled)  # its own vertices
        counts.append(pulled.shape[0])
    assert counts == sorted(counts, reverse=True) and counts[-1] == 2 < counts[0]
    tight = seeding.tighten(grid, strict, 20, cost, pull_tolerance=0.05)
    assert cost.polyline(tight) <= 1.05 ** 6 * cost.polyline(strict) and not path_collides(
        grid, tight)
    blind = _costly_square()
    for tolerance in (0.0, 0.3):
        assert np.array_equal(plan(blind, (2.5, 10.0), (17.5, 10.5), PlanConfig(
            seed=1, seed_pull_tolerance=tolerance)).path, plan(blind, (2.5, 10.0), (
                17.5, 10.5), PlanConfig(seed=1)).path)
    with pytest.raises(ValueError, match='seed_pull_tolerance'):
        PlanConfig(seed_pull_tolerance=-1e-3)
