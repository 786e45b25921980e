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
``plan()``: the cheapest collision-free path between two points of a grid, by IGWO.

Cheapest by ``J = integral of (1 + w v / 100) ds`` (:mod:`igwo_planner.path_cost`), which
is the length with the default ``cost_weight`` w = 0: then ``plan()`` is the shortest-path
planner it always was, bit for bit.  Pipeline (one helper per step), and where it departs
from the paper:

1. Validate the query (Nav2's result vocabulary, :class:`Reason`).  Start and goal must not
   touch a blocked cell (closed cells, as in :mod:`igwo_planner.collision`).
2. Reachability: the 4-connected components of the free cells (cached per grid, see
   :mod:`igwo_planner.planning.seeding`) decide at once whether any collision-free path
   exists.  A goal walled off from the start gives ``NO_VALID_PATH`` without optimizing.
   (Not in the paper.)
3. Seeding.  ``init='random'`` is the paper: every agent uniform in the map.
   That seldom contains a feasible path on a real map with walls, and IGWO rarely finds one
   from there (see bench/planning.py).  ``init='grid'`` (default) seeds ``seed_fraction`` of
   the agents from the grid search of :mod:`igwo_planner.planning.seeding` (A* without
   corner cutting, coarse on large maps, shortcut by string pulling with the exact collision
   test; with ``seed_neighbours`` several searches of 8/16/32 directions, the cheapest
   kept, and with ``seed_tighten`` pulled taut onto the obstacle corners: see
   :class:`PlanConfig`), resampled to ``waypoints`` points (raised to the number of
   corners the shortcut path needs, when it needs more: the topology decides m, not a
   constant).  String pulling and tightening accept only changes that lower J.  When the
   straight segment start -> goal is collision-free and J is the length it is optimal and
   is returned without optimizing; with a cost field it competes with the grid seed.
4. The objective (:mod:`igwo_planner.objective`): the agents are displacements from the
   seed path, one agent the seed itself, the others copies jittered by 0.5 to
   ``seed_jitter`` cells; the rest stay uniform in the map (the informed region of
   ``search_region``).  IGWO's result is never worse than the seed because the objective
   ranks feasible paths first and the optimizer keeps the best-so-far.
5. ``minimize``; the per-iteration callback enforces ``max_planning_time`` (anytime: the
   best feasible path so far is returned when time is up), ``cancel``, ``progress`` and
   the stall rule.
6. The result: the final path is re-checked with
   :func:`igwo_planner.collision.path_collides`; ``feasible`` is True only if it passes.
   ``path_resolution > 0`` interpolates poses along it (the geometry does not change).
   Length and J are both reported.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
import math
import time
from typing import Any

from igwo_planner import optim
from igwo_planner.collision import path_collides, points_collide, segments_collide
from igwo_planner.grid import Grid
from igwo_planner.objective import PathObjective
from igwo_planner.path_cost import PathCost
from igwo_planner.planning import seeding
from igwo_planner.planning.config import PlanConfig
from igwo_planner.planning.polyline import interpolate, path_length, resample
from igwo_planner.planning.result import PlanResult, Reason
import numpy as np


def prepare(grid: Grid, config: PlanConfig | None = None) -> None:
    """
    Do the per-map preprocessing now instead of in the first :func:`plan` on it.

    Builds (and caches, for as long as the grid lives) the free-space components, the
    search graphs a plan with ``config`` (default: the default one) seeds from (the coarse
    one on a large map) and the collision test's prefix sums.  Call it when a new map
    arrives, off the planning path; plan() calls it too and reports its time as
    ``setup_s``.
    """
    index = seeding.grid_index(grid)
    config = config or PlanConfig()
    if index.factor > 1:
        index.coarse(index.factor)
    else:
        for neighbours in config.seed_neighbours:
            index.graph_of(neighbours, index.split_of(config.seed_refine))
    segments_collide(grid, np.zeros(2), np.zeros(2))


class _StopError(Exception):
    """Internal: the plan ended early (reason carried)."""

    def __init__(self, reason: Reason, message: str) -> None:
        super().__init__(message)
        self.reason = reason
        self.message = message


def _pose(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        raise _StopError(Reason.INVALID_POSE, f'{name} is not a pair of numbers: {value!r}') \
            from None
    if arr.shape != (2,):
        raise _StopError(Reason.INVALID_POSE, f'{name} must be (x, y), got {arr.size} values')
    if not np.all(np.isfinite(arr)):
        raise _StopError(Reason.INVALID_POSE, f'{name} is not finite: {arr.tolist()}')
    return arr


def _failure(reason: Reason, message: str, started: float, **extra: Any) -> PlanResult:
    return PlanResult(path=np.zeros((0, 2)), length=math.inf, cost=math.inf, feasible=False,
                      reason=reason, message=message, time_s=time.perf_counter() - started,
                      **extra)


def plan(grid: Grid, start: Any, goal: Any, config: PlanConfig | None = None) -> PlanResult:
    """
    Plan the cheapest (lowest J; at w = 0 the shortest) collision-free path, world metres.

    Never raises on bad input: a malformed map, pose or unreachable goal is reported in
    ``reason`` / ``message`` (see the module docstring for the pipeline).

    The per-map set-up comes first and is timed apart (``setup_s``, not in ``time_s``, not
    counted against ``max_planning_time``): what :func:`prepare` builds, a few ms on a
    usual map.  A long-lived caller takes it off the planning path with :func:`prepare`
    when a map arrives (the planner node does).  Nothing is loaded or compiled per process:
    the compiled loops are a C extension, so a process's first plan costs what the next
    one does (bench/startup.py).
    """
    entered = time.perf_counter()
    config = PlanConfig() if config is None else config
    if isinstance(grid, Grid):
        prepare(grid, config)  # one-time set-up, a few microseconds once done: setup_s
    started = time.perf_counter()
    try:
        result = _plan(grid, start, goal, config, started)
    except _StopError as stop:
        result = _failure(stop.reason, stop.message, started, algorithm=config.algorithm)
    result.setup_s = started - entered
    return result


def _extent_text(grid: Grid) -> str:
    """Return the map's extent with its parts named, as messages show it."""
    xmin, xmax, ymin, ymax = (float(v) for v in grid.extent)
    return f'x from {xmin:g} to {xmax:g} m, y from {ymin:g} to {ymax:g} m'


def _plan(grid: Grid, start: Any, goal: Any, config: PlanConfig,
          started: float) -> PlanResult:
    """Run the pipeline of the module docstring, one step per helper (each may end it)."""
    start, goal = _validated_query(grid, start, goal, config)
    index = _reachable(grid, start, goal)
    seed = config.seed if config.seed is not None else int(
        np.random.SeedSequence().entropy % (2 ** 63))
    common = {'algorithm': config.algorithm, 'seed': seed}
    cost = PathCost(grid, config.cost_weight, config.unknown_cost)
    if np.array_equal(start, goal):
        path = np.stack([start, goal])
        return PlanResult(path=path, length=0.0, cost=0.0, feasible=True, reason=Reason.NONE,
                          message='start and goal coincide', waypoints=2,
                          time_s=time.perf_counter() - started, **common)
    deadline = started + config.max_planning_time if config.max_planning_time > 0 \
        else math.inf
    seeded = _seed(index, grid, start, goal, config, cost, started, deadline, common)
    if isinstance(seeded, PlanResult):
        return seeded
    m = seeded.waypoints
    if config.cancel is not None and config.cancel():
        raise _StopError(Reason.CANCELED, 'canceled before optimizing')
    if m == 2:  # no interior point: the straight segment is the only 2-point path
        if bool(segments_collide(grid, start, goal)):
            raise _StopError(Reason.NO_VALID_PATH, 'waypoints = 2 leaves only the straight '
                                                   'segment, and it is blocked')
        return _finish(grid, np.stack([start, goal]), config, cost, started, Reason.NONE,
                       'waypoints = 2: the straight segment', waypoints=2, **common)
    reference = resample(seeded.vertices, m) if seeded.vertices is not None else None
    region = informed_region(grid, start, goal, seeded.cost) \
        if reference is not None and config.search_region == 'informed' else None
    objective = PathObjective(grid, start, goal, m, config.objective, config.penalty,
                              reference, region, cost)
    initial = _seed_population(objective, reference, config, seed) \
        if reference is not None else None
    result, ended = _optimize(objective, config, initial, seed, deadline)
    extra = {'evaluations': int(result.evaluations), 'iterations': int(result.iterations),
             'history': np.asarray(result.history), 'waypoints': m,
             'initial_length': seeded.length, 'initial_cost': seeded.cost, **common}
    return _outcome(objective, result, ended, config, cost, started, extra)


def _validated_query(grid: Grid, start: Any, goal: Any,
                     config: PlanConfig) -> tuple[np.ndarray, np.ndarray]:
    """Return start and goal (the goal moved within ``goal_tolerance``), or stop the plan."""
    if not isinstance(grid, Grid):
        raise _StopError(Reason.INVALID_MAP,
                         f'map must be an igwo_planner.grid.Grid, got '
                         f'{type(grid).__name__}')
    start = _pose(start, 'start')
    goal = _pose(goal, 'goal')
    if not bool(grid.contains(start)):
        raise _StopError(Reason.START_OUTSIDE_MAP,
                         f'start {start.tolist()} is outside the map: '
                         f'{_extent_text(grid)}')
    if not bool(grid.contains(goal)):
        raise _StopError(Reason.GOAL_OUTSIDE_MAP,
                         f'goal {goal.tolist()} is outside the map: '
                         f'{_extent_text(grid)}')
    if bool(points_collide(grid, start)):
        raise _StopError(Reason.START_OCCUPIED,
                         f'start {start.tolist()} {grid.what_blocks(start)}')
    if bool(points_collide(grid, goal)):
        substitute = grid.nearest_free(goal, config.goal_tolerance) \
            if config.goal_tolerance > 0 else None
        if substitute is None or bool(points_collide(grid, substitute)):
            raise _StopError(Reason.GOAL_OCCUPIED,
                             f'goal {goal.tolist()} {grid.what_blocks(goal)}')
        goal = substitute
    return start, goal


def _reachable(grid: Grid, start: np.ndarray, goal: np.ndarray) -> seeding.GridIndex:
    """Return the grid's index once start and goal share a free region, or stop the plan."""
    index = seeding.grid_index(grid)
    start_cell = grid.world_to_cell(start)
    goal_cell = grid.world_to_cell(goal)
    if index.labels[start_cell[1], start_cell[0]] != index.labels[goal_cell[1], goal_cell[0]]:
        raise _StopError(Reason.NO_VALID_PATH,
                         'the goal is not reachable from the start: they '
                         'lie in different free regions of the map')
    return index


@dataclass(frozen=True)
class _Seed:
    """The seed of the optimization: its polyline (None with init='random'), L, J and m."""

    vertices: np.ndarray | None
    length: float
    cost: float
    waypoints: int


def _seed(index: seeding.GridIndex, grid: Grid, start: np.ndarray, goal: np.ndarray,
          config: PlanConfig, cost: PathCost, started: float, deadline: float,
          common: dict[str, Any]) -> _Seed | PlanResult:
    """
    Return the seed, or the finished plan when the seed is the answer.

    It is when the straight segment is free and J is the length (then it is optimal) or
    when the time ran out during the grid search (anytime: the seed is collision-free).
    With a cost field a free straight segment can still cost more than a detour round a
    costly area, so it only competes with the grid search's seed, the cheaper one kept.
    """
    if config.init != 'grid':
        return _Seed(None, math.nan, math.nan, config.waypoints)
    straight = np.stack([start, goal])
    straight_free = not bool(segments_collide(grid, start, goal))
    if straight_free and not cost.active:
        vertices = straight
    else:
        vertices = _grid_seed(index, grid, start, goal, grid.world_to_cell(start),
                              grid.world_to_cell(goal), config, cost)
        if straight_free and cost.polyline(straight) <= cost.polyline(vertices):
            vertices = straight
    length = path_length(vertices)
    seed_cost = cost.polyline(vertices) if cost.active else length
    done = {'waypoints': vertices.shape[0], 'initial_length': length,
            'initial_cost': seed_cost, **common}
    if vertices.shape[0] == 2 and not cost.active:
        return _finish(grid, vertices, config, cost, started, Reason.NONE,
                       'the straight segment is collision-free (optimal); not optimized',
                       **done)
    if time.perf_counter() > deadline:
        return _finish(grid, vertices, config, cost, started, Reason.NONE,
                       'time limit reached during the grid search: its path returned, '
                       'not optimized', **done)
    return _Seed(vertices, length, seed_cost, max(config.waypoints, vertices.shape[0]))


@dataclass
class _Ending:
    """Why the optimizer's callback stopped the run (all False: it ran its iterations)."""

    canceled: bool = False
    timeout: bool = False
    stalled: bool = False


def _optimize(objective: PathObjective, config: PlanConfig, initial: np.ndarray | None,
              seed: int, deadline: float) -> tuple[Any, _Ending]:
    """Run the optimizer with the per-iteration callback: progress, cancel, time, stall."""
    best_seen = [math.inf]
    ended = _Ending()
    stalled = _stall_rule(config, objective.grid.resolution, objective.cost.active)

    def feasible(x: np.ndarray) -> bool:
        return bool(objective.evaluate(x[None]).feasible[0])

    def callback(state: Any) -> bool:
        if config.progress is not None and state.fun < best_seen[0]:
            best_seen[0] = state.fun
            if feasible(state.x):
                config.progress(objective.paths(state.x))
        if config.cancel is not None and config.cancel():
            ended.canceled = True
            return True
        if time.perf_counter() > deadline:
            ended.timeout = True
            return True
        if stalled is not None and stalled(state.fun, lambda: feasible(state.x)):
            ended.stalled = True
            return True
        return False

    result = optim.minimize(objective, objective.bounds, algorithm=config.algorithm,
                            agents=config.agents, iterations=config.iterations, seed=seed,
                            callback=callback, initial_population=initial, **config.options)
    return result, ended


def _outcome(objective: PathObjective, result: Any, ended: _Ending, config: PlanConfig,
             cost: PathCost, started: float, extra: dict[str, Any]) -> PlanResult:
    """Turn the optimizer's best agent into the plan's result."""
    if ended.canceled:
        return _failure(Reason.CANCELED, f'canceled after {result.iterations} iterations',
                        started, **extra)
    evaluation = objective.evaluate(result.x[None])
    if evaluation.feasible[0]:
        note = (f'time limit reached after {result.iterations} of {config.iterations} '
                f'iterations; best path so far' if ended.timeout else
                f'{result.iterations} iterations (converged: stall rule)'
                if ended.stalled else f'{result.iterations} iterations')
        return _finish(objective.grid, objective.paths(result.x), config, cost, started,
                       Reason.NONE, note, **extra)
    if ended.timeout:
        return _failure(Reason.TIMEOUT, f'time limit ({config.max_planning_time:g} s) '
                                        f'reached after {result.iterations} iterations '
                                        f'without a collision-free path', started, **extra)
    return _failure(Reason.NO_VALID_PATH, f'the optimizer found no collision-free path in '
                                          f'{result.iterations} iterations (best touches '
                                          f'{int(evaluation.n_obstacles[0])} blocked cells)',
                    started, **extra)


def _grid_seed(index: seeding.GridIndex, grid: Grid, start: np.ndarray, goal: np.ndarray,
               start_cell: np.ndarray, goal_cell: np.ndarray, config: PlanConfig,
               cost: PathCost) -> np.ndarray:
    """
    Return the seed path: per ``seed_neighbours`` a grid search, string-pulled, tightened.

    Searches of different connectivity weigh the two sides of an obstacle differently, so
    when they are close they can pick different homotopy classes; the cheapest candidate
    (lowest J, the length at w = 0) after pulling and tightening is the one IGWO refines
    (a wrong side is the one thing its local refinement cannot undo).
    """
    best, best_cost = None, math.inf
    for neighbours in config.seed_neighbours:
        polyline = seeding.grid_polyline(index, grid, start, goal, start_cell, goal_cell,
                                         neighbours, config.seed_refine, cost)
        vertices = seeding.string_pull(grid, polyline, cost=cost,
                                       tolerance=config.seed_pull_tolerance)
        if config.seed_tighten > 0:
            vertices = seeding.tighten(grid, vertices, config.seed_tighten, cost,
                                       config.seed_pull_tolerance)
        value = cost.polyline(vertices)
        if best is None or value < best_cost:
            best, best_cost = vertices, value
    return best


def informed_region(grid: Grid, start: np.ndarray, goal: np.ndarray,
                    length: float) -> tuple[float, float, float, float]:
    """
    Return the box (xmin, xmax, ymin, ymax) holding every path start -> goal of ``length``.

    The ellipse {p : |p - start| + |p - goal| <= length} holds every point of such a path;
    this is its axis-aligned bounding box (semi-axes a = length / 2 and
    b = sqrt(a^2 - c^2), c half the start-goal distance, rotated by the start-goal angle)
    grown by two cells so that a seed on its rim keeps room for jitter, and clipped to the
    map.  See ``PlanConfig.search_region``.  plan() passes the seed's J: since J >= L for
    every path, a path cheaper than the seed is no longer than the seed's J, so the box
    still holds every path the plan could return.
    """
    centre = 0.5 * (start + goal)
    dx, dy = goal - start
    a = 0.5 * length
    c = 0.5 * math.hypot(dx, dy)
    b = math.sqrt(max(a * a - c * c, 0.0))
    cos, sin = (dx / (2.0 * c), dy / (2.0 * c)) if c > 0 else (1.0, 0.0)
    half = np.array([math.hypot(a * cos, b * sin), math.hypot(a * sin, b * cos)]) \
        + 2.0 * grid.resolution
    xmin, xmax, ymin, ymax = grid.extent
    low = np.maximum(centre - half, [xmin, ymin])
    high = np.minimum(centre + half, [xmax, ymax])
    return float(low[0]), float(high[0]), float(low[1]), float(high[1])


def _stall_rule(config: PlanConfig, resolution: float,
                costly: bool) -> Callable[[float, Callable[[], bool]], bool] | None:
    """
    Return the stall test of ``PlanConfig.stall_iterations``, or None when the rule is off.

    Fed the best value once per iteration (and how to tell whether the best path is
    feasible, asked only when the values say stop): True once the last
    ``stall_iterations`` iterations improved the best by less than ``stall_tolerance *
    resolution`` and the best path is collision-free.  The best is J, in metres of
    length-equivalent cost (1 + w v / 100 per metre), so the tolerance keeps its meaning
    of a length gained at w = 0 and of that much cost saved otherwise; with an active cost
    (``costly``) it is at least ``stall_relative`` of the best J too.
    """
    window = config.stall_iterations
    if window <= 0:
        return None
    tolerance = config.stall_tolerance * resolution
    relative = config.stall_relative if costly else 0.0
    history: deque[float] = deque(maxlen=window + 1)

    def stalled(best: float, feasible: Callable[[], bool]) -> bool:
        history.append(best)
        return len(history) > window and history[0] - best < max(
            tolerance, relative * best) and feasible()

    return stalled


def _seed_population(objective: PathObjective, path: np.ndarray, config: PlanConfig,
                     seed: int) -> np.ndarray:
    """Return the seed agent plus jittered copies (0.5 to ``seed_jitter`` cells, log-uniform)."""
    count = max(1, round(config.seed_fraction * config.agents))
    rng = np.random.default_rng([seed, 1])  # independent of the optimizer's stream
    base = objective.encode(path)
    res = objective.grid.resolution
    top = max(config.seed_jitter, 0.5)
    sigma = res * np.exp(rng.uniform(math.log(0.5), math.log(top), count - 1))
    jittered = base + rng.standard_normal((count - 1, base.size)) * sigma[:, None]
    return np.vstack([base[None], jittered])


def _finish(grid: Grid, path: np.ndarray, config: PlanConfig, cost: PathCost,
            started: float, reason: Reason, message: str, **extra: Any) -> PlanResult:
    """Re-check the final path exactly, interpolate it if asked, and build the result."""
    if path_collides(grid, path):
        return _failure(Reason.NO_VALID_PATH, 'the final path failed the exact collision '
                                              're-check', started, **extra)
    length = path_length(path)
    path_cost = cost.polyline(path) if cost.active else length
    if config.path_resolution > 0:
        path = interpolate(path, config.path_resolution)
        if path_collides(grid, path):
            return _failure(Reason.NO_VALID_PATH, 'the interpolated path failed the exact '
                                                  'collision re-check', started, **extra)
    return PlanResult(path=path, length=length, cost=path_cost, feasible=True, reason=reason,
                      message=message, time_s=time.perf_counter() - started, **extra)
