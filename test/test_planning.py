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

"""plan(): every reason code, anytime behaviour, the final check, seeding, small maps."""

import math

from conftest import MAPS
from igwo_planner import objective as objective_module
from igwo_planner.collision import path_collides
from igwo_planner.grid import Grid
from igwo_planner.planning import plan, PlanConfig, PlanResult, Reason, seeding
import numpy as np
import pytest
from scipy import ndimage

START, GOAL = (1.5, 1.5), (18.5, 18.5)


def _blocks() -> Grid:
    """Return a 20 m x 20 m map at 1 m with blocks between start and goal (paper-like)."""
    occupied = np.zeros((20, 20), dtype=bool)
    occupied[4:8, 3:9] = True
    occupied[9:12, 8:16] = True
    occupied[13:17, 4:7] = True
    occupied[14:18, 12:15] = True
    return Grid.from_mask(occupied, 1.0)


def _serpentine(walls: int = 12) -> Grid:
    """Return walls across the map with gaps at alternating ends (2 corners per wall)."""
    size = 4 * walls + 3
    occupied = np.zeros((size, 30), dtype=bool)
    for k in range(walls):
        row = 3 + 4 * k
        if k % 2:
            occupied[row, 3:] = True
        else:
            occupied[row, :-3] = True
    return Grid.from_mask(occupied, 0.5)


def _check_feasible(grid: Grid, result: PlanResult, start: tuple, goal: tuple) -> None:
    assert result.reason is Reason.NONE, result.message
    assert result.feasible
    assert np.allclose(result.path[0], start) and np.allclose(result.path[-1], goal)
    assert not path_collides(grid, result.path)
    seg = np.hypot(*np.diff(result.path, axis=0).T).sum()
    assert result.length == pytest.approx(seg)


# ------------------------------------------------------------------ reason codes
def test_none_on_the_paper_setting() -> None:
    grid = _blocks()
    result = plan(grid, START, GOAL, PlanConfig(seed=1, stall_iterations=0))
    _check_feasible(grid, result, START, GOAL)
    assert result.iterations == 200 and result.evaluations == 40 + 3 * 40 * 200
    assert result.waypoints == 20 and result.path.shape == (20, 2)
    assert result.history.shape == (200,) and np.all(np.diff(result.history) <= 0)
    assert result.length <= result.initial_length + 1e-9
    assert result.length >= math.dist(START, GOAL)


def test_informed_region_holds_every_path_no_longer_than_the_seed() -> None:
    from igwo_planner.planning.pipeline import informed_region

    grid = Grid.from_mask(np.zeros((400, 500), dtype=bool), 0.1)  # 50 m x 40 m
    rng = np.random.default_rng(3)
    for _ in range(50):
        start, goal = rng.uniform([5, 5], [45, 35], (2, 2))
        length = math.dist(start, goal) * rng.uniform(1.0, 1.6) + 1e-9
        xmin, xmax, ymin, ymax = informed_region(grid, start, goal, length)
        # points p with |p - start| + |p - goal| = length: the ellipse's rim
        t = np.linspace(0.0, 2.0 * math.pi, 721)
        a, c = length / 2, math.dist(start, goal) / 2
        b = math.sqrt(max(a * a - c * c, 0.0))
        angle = math.atan2(*(goal - start)[::-1])
        rim = np.column_stack([a * np.cos(t), b * np.sin(t)]) @ np.array(
            [[math.cos(angle), math.sin(angle)], [-math.sin(angle), math.cos(angle)]])
        rim += (start + goal) / 2
        assert np.allclose(np.hypot(*(rim - start).T) + np.hypot(*(rim - goal).T), length)
        inside = rim.clip([0, 0], [50, 40])
        assert np.all(inside[:, 0] >= xmin - 1e-9) and np.all(inside[:, 0] <= xmax + 1e-9)
        assert np.all(inside[:, 1] >= ymin - 1e-9) and np.all(inside[:, 1] <= ymax + 1e-9)
        # and not much more: the rim reaches within two cells of every side
        assert max(inside[:, 0].min() - xmin, xmax - inside[:, 0].max(),
                   inside[:, 1].min() - ymin, ymax - inside[:, 1].max()) <= 0.2 + 1e-3


def test_the_informed_region_narrows_the_agents_bounds_only_with_a_seed() -> None:
    grid = _blocks()
    informed = plan(grid, START, GOAL, PlanConfig(seed=3))
    whole = plan(grid, START, GOAL, PlanConfig(seed=3, search_region='map'))
    for result in (informed, whole):
        _check_feasible(grid, result, START, GOAL)
        assert result.length <= result.initial_length + 1e-9
    with pytest.raises(ValueError, match='search_region'):
        PlanConfig(search_region='box')


def test_stall_rule_stops_a_converged_run_and_only_then() -> None:
    grid = _blocks()
    full = plan(grid, START, GOAL, PlanConfig(seed=2, stall_iterations=0))
    stopped = plan(grid, START, GOAL, PlanConfig(seed=2, stall_iterations=25))
    _check_feasible(grid, stopped, START, GOAL)
    assert stopped.iterations < 200 and 'stall rule' in stopped.message
    # the same run up to where it stopped, and the last 25 iterations gained < the tolerance
    assert np.array_equal(stopped.history, full.history[:stopped.iterations])
    window = stopped.history[-26] - stopped.history[-1]
    assert window < 1e-3 * grid.resolution
    # every earlier window of 25 iterations gained at least the tolerance, or was infeasible
    earlier = stopped.history[:-26] - stopped.history[25:-1]
    assert np.all(earlier >= 1e-3 * grid.resolution)
    assert stopped.length >= full.length - 1e-9


@pytest.mark.parametrize(('start', 'goal', 'reason'), [
    ((-0.5, 1.0), GOAL, Reason.START_OUTSIDE_MAP),
    (START, (20.01, 3.0), Reason.GOAL_OUTSIDE_MAP),
    ((5.5, 5.5), GOAL, Reason.START_OCCUPIED),
    (START, (10.5, 10.5), Reason.GOAL_OCCUPIED),
    (START, (16.0, 10.5), Reason.GOAL_OCCUPIED),  # on a blocked cell's edge (is_free says ok)
    ((math.nan, 1.0), GOAL, Reason.INVALID_POSE),
    (START, (math.inf, 1.0), Reason.INVALID_POSE),
    ((1.0,), GOAL, Reason.INVALID_POSE),
    (START, 'north', Reason.INVALID_POSE),
    (START, [[1.0, 2.0], [3.0, 4.0]], Reason.INVALID_POSE),
    ((10 ** 400, 1.0), GOAL, Reason.INVALID_POSE),  # does not even fit a float
])
def test_refused_queries(start: object, goal: object, reason: Reason) -> None:
    result = plan(_blocks(), start, goal, PlanConfig(seed=0))
    assert result.reason is reason
    assert not result.feasible and result.path.shape == (0, 2)
    assert result.length == math.inf and result.evaluations == 0 and result.message


def test_border_goal_is_free_by_lookup_but_touches() -> None:
    assert _blocks().is_free((16.0, 10.5))


def test_inflated_start_is_occupied() -> None:
    occupied = np.zeros((20, 20), dtype=bool)
    occupied[10, 10] = True
    grid = Grid.from_mask(occupied, 1.0, inflation_radius=2.0)
    assert not grid.occupied[10, 12] and grid.blocked[10, 12]
    assert plan(grid, (12.5, 10.5), GOAL).reason is Reason.START_OCCUPIED


@pytest.mark.parametrize('grid', [None, 'map.yaml', np.zeros((5, 5), dtype=bool)])
def test_invalid_map(grid: object) -> None:
    result = plan(grid, START, GOAL)
    assert result.reason is Reason.INVALID_MAP and not result.feasible


def test_enclosed_goal_is_no_valid_path_at_once() -> None:
    occupied = np.zeros((200, 200), dtype=bool)
    occupied[150:160, 150] = occupied[150:160, 159] = True
    occupied[150, 150:160] = occupied[159, 150:160] = True
    grid = Grid.from_mask(occupied, 0.1)
    result = plan(grid, (1.0, 1.0), (15.5, 15.5), PlanConfig(seed=0))
    assert result.reason is Reason.NO_VALID_PATH and 'reachable' in result.message
    # At once: decided by the components, not one objective evaluation (how fast: bench/).
    assert result.evaluations == 0 and result.iterations == 0


def test_diagonal_pinch_is_not_a_passage() -> None:
    # Two blocked cells meeting at a corner wall off the goal: the pinch is not passable
    # under the closed-cell rule, so the components differ (4-connectivity).
    occupied = np.zeros((10, 10), dtype=bool)
    occupied[np.arange(10), np.arange(10)] = True  # a diagonal line of cells
    grid = Grid.from_mask(occupied, 1.0)
    assert plan(grid, (0.5, 8.5), (8.5, 0.5)).reason is Reason.NO_VALID_PATH


def test_no_valid_path_when_the_optimizer_finds_nothing() -> None:
    grid = _serpentine()
    config = PlanConfig(init='random', iterations=3, seed=0)
    result = plan(grid, (1.0, 0.5), (1.0, 24.0), config)
    assert result.reason is Reason.NO_VALID_PATH and 'optimizer' in result.message
    assert result.iterations == 3 and result.evaluations == 40 + 3 * 40 * 3


def test_timeout_without_a_feasible_path() -> None:
    config = PlanConfig(init='random', iterations=10 ** 6, max_planning_time=0.1, seed=0)
    result = plan(_serpentine(), (1.0, 0.5), (1.0, 24.0), config)
    assert result.reason is Reason.TIMEOUT and not result.feasible
    # Stopped by the clock: it ran to the limit and far short of the iterations.  How far
    # past the limit a plan may run is a performance figure (bench/planning.py), not a test.
    assert 0 < result.iterations < 10 ** 6 and result.time_s >= config.max_planning_time


def test_canceled() -> None:
    calls = []

    def cancel() -> bool:
        calls.append(1)
        return len(calls) >= 5

    result = plan(_blocks(), START, GOAL, PlanConfig(seed=0, cancel=cancel))
    assert result.reason is Reason.CANCELED and not result.feasible
    # Polled once before optimizing, then once per iteration.
    assert result.iterations == 4 and result.path.shape == (0, 2)
    at_once = plan(_blocks(), START, GOAL, PlanConfig(seed=0, cancel=lambda: True))
    assert at_once.reason is Reason.CANCELED and at_once.evaluations == 0


# ------------------------------------------------------------------ anytime, checks
def test_anytime_returns_the_best_path_when_time_is_up() -> None:
    grid = _serpentine()
    config = PlanConfig(iterations=10 ** 6, max_planning_time=0.3, seed=0, stall_iterations=0)
    result = plan(grid, (1.0, 0.5), (1.0, 24.0), config)
    _check_feasible(grid, result, (1.0, 0.5), (1.0, 24.0))
    assert 'time limit' in result.message and result.iterations < 10 ** 6
    assert result.time_s >= config.max_planning_time


def test_time_up_during_the_grid_search_returns_its_path() -> None:
    grid = _serpentine()
    result = plan(grid, (1.0, 0.5), (1.0, 24.0), PlanConfig(seed=0, max_planning_time=1e-9))
    _check_feasible(grid, result, (1.0, 0.5), (1.0, 24.0))
    assert result.iterations == 0 and 'grid search' in result.message


def test_final_check_catches_an_objective_that_lies(monkeypatch: pytest.MonkeyPatch) -> None:
    # An objective that never sees obstacles: the optimizer "finds" a colliding shortcut,
    # the exact re-check refuses it.
    original = objective_module.PathObjective.evaluate

    def blind(self: objective_module.PathObjective, x: np.ndarray,
              *limits: np.ndarray | float) -> objective_module.PathEvaluation:
        seen = original(self, x, *limits)
        return objective_module.PathEvaluation(seen.length, seen.cost,
                                               np.zeros_like(seen.n_obstacles))

    monkeypatch.setattr(objective_module.PathObjective, 'evaluate', blind)
    result = plan(_blocks(), START, GOAL, PlanConfig(seed=0, iterations=30))
    assert result.reason is Reason.NO_VALID_PATH and 're-check' in result.message
    assert not result.feasible and result.path.shape == (0, 2)


def test_deterministic_for_a_seed() -> None:
    grid = _blocks()
    for init in ('grid', 'random'):
        a = plan(grid, START, GOAL, PlanConfig(seed=7, init=init))
        b = plan(grid, START, GOAL, PlanConfig(seed=7, init=init))
        assert np.array_equal(a.path, b.path) and a.evaluations == b.evaluations
        assert np.array_equal(a.history, b.history) and a.seed == b.seed == 7
    c = plan(grid, START, GOAL, PlanConfig(seed=8, init='random'))
    assert not np.array_equal(c.history, a.history)
    fresh = plan(grid, START, GOAL, PlanConfig(iterations=5))
    assert isinstance(fresh.seed, int)


def test_progress_reports_improving_feasible_paths() -> None:
    grid = _blocks()
    seen: list[np.ndarray] = []
    result = plan(grid, START, GOAL, PlanConfig(seed=3, progress=seen.append))
    assert seen and all(p.shape == (20, 2) and not path_collides(grid, p) for p in seen)
    lengths = [np.hypot(*np.diff(p, axis=0).T).sum() for p in seen]
    assert np.all(np.diff(lengths) <= 1e-12)
    assert lengths[-1] == pytest.approx(result.length)


def test_path_resolution_interpolates_the_same_path() -> None:
    grid = _blocks()
    coarse = plan(grid, START, GOAL, PlanConfig(seed=2))
    fine = plan(grid, START, GOAL, PlanConfig(seed=2, path_resolution=0.25))
    steps = np.hypot(*np.diff(fine.path, axis=0).T)
    assert steps.max() <= 0.25 + 1e-9 and fine.path.shape[0] > coarse.path.shape[0]
    assert fine.length == pytest.approx(coarse.length) == pytest.approx(steps.sum())
    assert np.allclose(fine.path[0], START) and np.allclose(fine.path[-1], GOAL)
    assert not path_collides(grid, fine.path)


def test_trivial_queries() -> None:
    grid = _blocks()
    same = plan(grid, START, START)
    assert same.reason is Reason.NONE and same.length == 0.0 and same.path.shape == (2, 2)
    straight = plan(grid, START, (1.5, 18.5))  # a free corridor along x = 1.5
    _check_feasible(grid, straight, START, (1.5, 18.5))
    assert straight.iterations == 0 and straight.length == pytest.approx(17.0)


def test_two_waypoints_leave_only_the_straight_segment() -> None:
    config = PlanConfig(waypoints=2, init='random', seed=0)
    free = plan(_blocks(), START, (1.5, 18.5), config)
    assert free.reason is Reason.NONE and free.path.shape == (2, 2)
    assert plan(_blocks(), START, GOAL, config).reason is Reason.NO_VALID_PATH


def test_goal_on_the_far_border_despite_rounding() -> None:
    grid = Grid.from_mask(np.zeros((3, 3), dtype=bool), 0.1)  # ymax = 0.30000000000000004
    top = grid.extent[3]
    result = plan(grid, (0.05, 0.05), (0.25, top), PlanConfig(seed=0))
    _check_feasible(grid, result, (0.05, 0.05), (0.25, top))


def test_goal_tolerance_replaces_an_occupied_goal() -> None:
    grid = _blocks()
    assert plan(grid, START, (10.5, 10.2)).reason is Reason.GOAL_OCCUPIED
    result = plan(grid, START, (10.5, 10.2), PlanConfig(seed=0, goal_tolerance=2.0))
    assert result.feasible and grid.is_free(result.path[-1])
    assert math.dist(result.path[-1], (10.5, 10.2)) <= 2.0


def test_config_validation() -> None:
    for bad in ({'algorithm': 'sa'}, {'objective': 'shortest'}, {'init': 'best'},
                {'agents': 0}, {'agents': 2}, {'iterations': -1}, {'waypoints': 1},
                {'penalty': -1.0}, {'max_planning_time': math.nan}, {'seed': -3},
                {'seed_fraction': 1.5}, {'path_resolution': -0.1}, {'options': {'x': 1}},
                {'cancel': 3}):
        with pytest.raises(ValueError):
            PlanConfig(**bad)
    assert PlanConfig(options={'acp': False}).options == {'acp': False}


# ------------------------------------------------------------------ seeding, quality
def test_waypoints_grow_with_the_topology() -> None:
    grid = _serpentine(12)
    result = plan(grid, (1.0, 0.5), (1.0, 24.0), PlanConfig(seed=0, iterations=20))
    _check_feasible(grid, result, (1.0, 0.5), (1.0, 24.0))
    assert result.waypoints > 20 and result.path.shape == (result.waypoints, 2)


def test_random_init_is_the_paper_mode() -> None:
    grid = _blocks()
    result = plan(grid, START, GOAL, PlanConfig(seed=0, init='random'))
    assert math.isnan(result.initial_length) and result.waypoints == 20
    assert result.evaluations == 40 + 3 * 40 * 200


def test_near_optimal_around_one_obstacle() -> None:
    # The any-angle optimum around a square is known exactly: via its corner.
    occupied = np.zeros((100, 100), dtype=bool)
    occupied[40:60, 30:70] = True
    grid = Grid.from_mask(occupied, 0.1)
    start, goal = (5.05, 2.05), (5.05, 9.05)
    corner_a, corner_b = (3.0, 6.0), (7.0, 6.0)  # top corners; bottom ones (3, 4), (7, 4)
    best = min(math.dist(start, (x, 4.0)) + 2.0 + math.dist((x, 6.0), goal)
               for x in (corner_a[0], corner_b[0]))
    result = plan(grid, start, goal, PlanConfig(seed=0))
    _check_feasible(grid, result, start, goal)
    assert best <= result.length <= 1.01 * best


def test_small_completeness_and_quality_on_a_real_map() -> None:
    from igwo_planner.mapfile import load_grid
    from igwo_planner.visibility import shortest_path

    grid = load_grid(MAPS / 'tb3_sandbox.yaml', inflation_radius=0.2)
    labels, _ = ndimage.label(~grid.blocked, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    region = np.argwhere(labels == np.argmax(np.bincount(labels.ravel())[1:]) + 1)
    rng = np.random.default_rng(0)
    ratios = []
    for k in range(6):
        a, b = region[rng.integers(region.shape[0], size=2)]
        start, goal = grid.cell_to_world(a[::-1]), grid.cell_to_world(b[::-1])
        result = plan(grid, start, goal, PlanConfig(seed=k))
        _check_feasible(grid, result, start, goal)
        optimum, _ = shortest_path(grid, start, goal)
        ratios.append(result.length / optimum)
    assert min(ratios) >= 1.0 - 1e-9
    assert np.median(ratios) <= 1.03


@pytest.mark.parametrize(('door', 'used'), [((70, 1), None), ((69, 6), 3), ((66, 12), 6)])
def test_coarse_search_on_large_maps(monkeypatch: pytest.MonkeyPatch, door: tuple,
                                     used: int | None) -> None:
    # Force the large-map path on a small map: coarse factors 6 then 3, then the full grid
    # when the door is too narrow for both.  The seed must be collision-free in all cases.
    monkeypatch.setattr(seeding, 'FINE_SEARCH_MAX_CELLS', 1000)
    monkeypatch.setattr(seeding, 'COARSE_NODES', 400)
    found = []
    original = seeding.coarse_polyline

    def spy(index: object, coarse: object, *args: object) -> object:
        out = original(index, coarse, *args)
        if out is not None:
            found.append(coarse.factor)
        return out

    monkeypatch.setattr(seeding, 'coarse_polyline', spy)
    occupied = np.zeros((120, 120), dtype=bool)
    occupied[60:62, :] = True
    occupied[60:62, door[0]:door[0] + door[1]] = False
    grid = Grid.from_mask(occupied, 0.1)
    assert seeding.grid_index(grid).factors() == [6, 3]
    start, goal = (1.05, 1.05), (1.05, 11.05)
    result = plan(grid, start, goal, PlanConfig(seed=0, iterations=10))
    _check_feasible(grid, result, start, goal)
    assert found == ([] if used is None else [used])
    assert result.length <= result.initial_length + 1e-9  # the seed, or better
    via = (door[0] + door[1] / 2) * 0.1, 6.1
    assert result.length < 1.2 * (math.dist(start, via) + math.dist(via, goal))


def test_trial_values_cut_short_change_no_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    # IGWO asks for the values of its greedy trials only up to what could change a step
    # (objective(x, above=...)); the plans, histories and evaluation counts are those of
    # exact values throughout.
    from igwo_planner.mapfile import load_grid

    grid = load_grid(MAPS / 'depot.yaml', inflation_radius=0.2)
    labels = seeding.grid_index(grid).labels
    region = np.argwhere(labels == np.argmax(np.bincount(labels.ravel())[1:]) + 1)
    rng = np.random.default_rng(5)
    picks = [region[rng.integers(len(region), size=2)] for _ in range(4)]
    queries = [(grid.cell_to_world(a[::-1]), grid.cell_to_world(b[::-1])) for a, b in picks]
    cut = []
    original = objective_module.PathObjective.evaluate

    def counting(self: objective_module.PathObjective, x: np.ndarray,
                 *limits: np.ndarray | float) -> objective_module.PathEvaluation:
        seen = original(self, x, *limits)
        if seen.cut is not None:
            cut.append(int(np.sum(seen.cut)))
        return seen

    monkeypatch.setattr(objective_module.PathObjective, 'evaluate', counting)
    runs = []
    for prunes in (True, False):
        monkeypatch.setattr(objective_module.PathObjective, 'prunes', prunes)
        runs.append([plan(grid, s, g, PlanConfig(seed=k)) for k, (s, g) in enumerate(queries)])
    assert sum(cut) > 0
    for pruned, exact in zip(*runs, strict=True):
        assert np.array_equal(pruned.path, exact.path)
        assert np.array_equal(pruned.history, exact.history)
        assert pruned.evaluations == exact.evaluations and pruned.cost == exact.cost
