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
Path objectives over a population of agents: the paper's eq. (11) and a safe default.

An agent is the ``2 (m - 2)`` coordinates ``(x1, y1, x2, y2, ...)`` of the interior points
of an m-point path whose first and last points are the fixed start and goal (the paper's
vector X without its two fixed points), bounded so that every point stays in the map's
extent.  The coordinates are metres relative to an *origin* (a departure from world
coordinates, on purpose: GWO's ``|C X_alpha - X|`` and IGWO's ``r3 X_mean`` terms are not
translation invariant, so the search must not depend on where ROS puts the map):

- by default the map's lower-left corner ``(xmin, ymin)``, as in the paper's 20 m x 20 m
  maps whose origin is a corner (the paper-faithful mode);
- with ``reference`` (a path, what ``plan()`` passes with its grid-search seed), that path:
  an agent is then the displacement of each waypoint from the seed.  GWO's steps scale with
  ``|C X_alpha - X|``, i.e. with the distance of the coordinates from the origin; measured
  from a corner they stay metres wide until the last iterations and IGWO hardly refines a
  seeded path (one tb3_sandbox query: seed 1.036 x optimal, result 1.036), measured from
  the seed they shrink to the cell scale (same query: 1.009).  The bounds are still the
  map's extent.

Objectives (``nO`` as defined in :mod:`igwo_planner.collision`: blocked cells touched,
counted per segment; ``L`` the Euclidean length in metres; ``J`` the path's cost of
:mod:`igwo_planner.path_cost`, the integral of ``1 + w v / 100`` along it, which is ``L``
exactly with the default ``cost_weight`` w = 0).  Each is a scorer in :data:`SCORERS`,
picked by name:

``paper``
    Eq. (11) literally: ``L`` if ``nO == 0`` else ``P * nO`` (P = ``penalty``, 10 in the
    paper), with J in place of L when w > 0 (a named departure: the paper has no cost
    field).  Its flaw, kept on purpose for the paper-faithful mode: the value of a
    colliding path does not depend on its length and is *smaller* than many feasible
    lengths, so a path that crosses one obstacle cell (10) beats every feasible path longer
    than 10 m, e.g. all of them on the paper's 20 m maps (about 28 m).  The optimizer then
    converges on a colliding path; only the final feasibility check catches it.
``default``
    ``J`` if ``nO == 0`` else ``C + L + P * resolution * nO``, with
    ``C = (m - 1) * D * (1 + r) + 1``, D the map's diagonal and r the largest rate
    ``w v / 100`` of a free cell.  No feasible path of m points inside the map is longer
    than ``(m - 1) D``, nor costs more than ``(1 + r)`` per metre, so every colliding path
    ranks strictly below every feasible one; among colliding paths the value still
    decreases with fewer blocked cells touched (about the length inside obstacles,
    ``resolution * nO``, weighted by P) and with length, which guides the population toward
    feasibility instead of leaving it on a plateau.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math
from typing import Any

from igwo_planner.collision import cell_path_counts, count_limits as collision_count_limits
from igwo_planner.grid import Grid
from igwo_planner.path_cost import PathCost
import numpy as np


@dataclass(frozen=True)
class PathEvaluation:
    """
    The ingredients of the objective per agent, each (n,).

    ``length`` in metres, ``cost`` the J of :mod:`igwo_planner.path_cost` of each
    collision-free path (the length of a colliding one, which no scorer ranks by J: the
    integral is skipped for it; the same array as ``length`` when the objective's cost is
    inactive, e.g. w = 0), ``n_obstacles`` nO.  ``cut`` (evaluated with count limits
    only): the rows whose nO is above their limit, so possibly a lower bound of nO.
    """

    length: np.ndarray
    cost: np.ndarray
    n_obstacles: np.ndarray
    cut: np.ndarray | None = None

    @property
    def feasible(self) -> np.ndarray:
        """Return whether each agent's path is collision-free (nO == 0), (n,) bool."""
        return self.n_obstacles == 0


class PathObjective:
    """
    Vectorized cost of m-point paths from ``start`` to ``goal`` on ``grid``.

    ``objective(x)`` maps an ``(n, 2 (m - 2))`` array of agents to ``(n,)`` values in one
    batched collision test (no loop over agents or segments) plus, when ``cost`` is
    active, one batched line integral.  :meth:`evaluate` returns the ingredients (a
    :class:`PathEvaluation`) for reporting.  ``cost`` (a
    :class:`~igwo_planner.path_cost.PathCost` on the same grid; None: J = L) sets what a
    feasible path's value is.  ``region`` (world xmin, xmax, ymin,
    ymax) narrows the agents' bounds from the map's extent to a box inside it (the
    planner's informed region, see :class:`igwo_planner.planning.PlanConfig`); paths are
    still evaluated on the whole map.
    """

    def __init__(self, grid: Grid, start: Any, goal: Any, waypoints: int,
                 name: str = 'default', penalty: float = 10.0,
                 reference: Any = None, region: Any = None,
                 cost: PathCost | None = None) -> None:
        if name not in SCORERS:
            raise ValueError(f'unknown objective {name!r}; choose from {OBJECTIVES}')
        if isinstance(waypoints, bool) or int(waypoints) != waypoints or waypoints < 2:
            raise ValueError(f'waypoints must be an integer >= 2, got {waypoints!r}')
        penalty = float(penalty)
        if not math.isfinite(penalty) or penalty < 0.0:
            raise ValueError(f'penalty must be a finite number >= 0, got {penalty}')
        self.grid = grid
        self.name = name
        self.cost = PathCost(grid) if cost is None else cost
        if self.cost.grid is not grid:
            raise ValueError('cost must be a PathCost of the same grid')
        self.penalty = penalty
        self.waypoints = int(waypoints)
        xmin, xmax, ymin, ymax = grid.extent
        self.corner = np.array([xmin, ymin])
        self.size = np.array([xmax - xmin, ymax - ymin])
        self.start = np.asarray(start, dtype=float).reshape(2)
        self.goal = np.asarray(goal, dtype=float).reshape(2)
        self.dim = 2 * (self.waypoints - 2)
        if reference is None:
            origin = np.broadcast_to(self.corner, (self.waypoints - 2, 2))
        else:
            origin = np.asarray(reference, dtype=float)
            if origin.shape != (self.waypoints, 2) or not np.all(np.isfinite(origin)):
                raise ValueError(f'reference must be a finite ({self.waypoints}, 2) path, '
                                 f'got shape {origin.shape}')
            origin = origin[1:-1]
        # Agent coordinate = world coordinate - origin; bounds are the search region's, the
        # map's extent unless ``region`` (xmin, xmax, ymin, ymax, inside it) narrows them.
        self.origin = np.ascontiguousarray(origin).reshape(-1)
        rxmin, rxmax, rymin, rymax = grid.extent if region is None else region
        low = np.tile([max(rxmin, xmin), max(rymin, ymin)], self.waypoints - 2)
        high = np.tile([min(rxmax, xmax), min(rymax, ymax)], self.waypoints - 2)
        self.bounds = np.stack([low - self.origin, high - self.origin], axis=1)
        self._origin_local = self.origin - np.tile(self.corner, self.waypoints - 2)
        self.infeasible_offset = (self.waypoints - 1) * float(np.hypot(*self.size)) * (
            1.0 + self.cost.max_rate) + 1.0
        res = grid.resolution
        self._limits = np.array([grid.width, grid.height], dtype=float)
        # Start and goal are fixed: clip them once (a point on the far border can round to
        # a hair beyond it), so that only the agents' points are checked against the map.
        self._start_cells = np.clip((self.start - self.corner) / res, 0.0, self._limits)
        self._goal_cells = np.clip((self.goal - self.corner) / res, 0.0, self._limits)
        self._score = SCORERS[name]

    # ------------------------------------------------------------ encoding
    def paths(self, x: Any) -> np.ndarray:
        """
        Decode agents to world paths: (n, d) -> (n, m, 2); a (d,) agent -> (m, 2).

        Decoded as :meth:`evaluate` reads them (offset from the map corner, clipped onto the
        map, then the corner added), so that an agent on its bound does not land a rounding
        error outside the map (origin y 0.1, reference 5.5: -5.4 + 5.5 = 0.0999...96).
        """
        arr = np.asarray(x, dtype=float)
        single = arr.ndim == 1
        local = arr.reshape(-1, self.dim) + self._origin_local
        np.clip(local, 0.0, np.tile(self.size, self.waypoints - 2), out=local)
        out = np.empty((local.shape[0], self.waypoints, 2))
        out[:, 0] = self.start
        out[:, -1] = self.goal
        xmin, xmax, ymin, ymax = self.grid.extent  # and the far side's rounding, likewise
        out[:, 1:-1] = np.clip(local.reshape(-1, self.waypoints - 2, 2) + self.corner,
                               (xmin, ymin), (xmax, ymax))
        return out[0] if single else out

    def encode(self, path: Any) -> np.ndarray:
        """Encode an (m, 2) world path (start and goal included) as a (d,) agent."""
        arr = np.asarray(path, dtype=float)
        if arr.shape != (self.waypoints, 2):
            raise ValueError(f'path must be ({self.waypoints}, 2), got {arr.shape}')
        return arr[1:-1].reshape(-1) - self.origin

    # ------------------------------------------------------------ evaluation
    def _interior_cells(self, x: Any) -> np.ndarray:
        """Return the agents' interior points in cell units from the map corner, (n, d)."""
        interior = np.asarray(x, dtype=float).reshape(-1, self.dim) + self._origin_local
        interior /= self.grid.resolution
        return interior

    def evaluate(self, x: Any, count_limits: np.ndarray | None = None,
                 limit_per_cell: float = 0.0) -> PathEvaluation:
        """
        Return the length, J and nO of each agent's path.

        With ``count_limits`` an nO above its row's limit may be any count above it (see
        :func:`igwo_planner.collision.cell_path_counts`).
        """
        interior = self._interior_cells(x)
        length, n_obstacles = cell_path_counts(self.grid, interior, self._start_cells,
                                               self._goal_cells, count_limits, limit_per_cell)
        cut = None if count_limits is None else n_obstacles > collision_count_limits(
            count_limits, limit_per_cell, length)
        length *= self.grid.resolution
        cost = length
        if self.cost.active:  # only collision-free paths need J (colliding ones rank by L)
            feasible = n_obstacles == 0
            cost = length.copy()
            cost[feasible] += self.cost.extra(interior[feasible], self._start_cells,
                                              self._goal_cells)
        return PathEvaluation(length, cost, n_obstacles, cut)

    #: ``self(x, above=...)`` is understood (the optimizers' :class:`~igwo_planner.optim.
    #: base.Problem` passes it on).
    prunes = True

    def __call__(self, x: np.ndarray, above: np.ndarray | None = None) -> np.ndarray:
        """
        Objective values, (n, d) -> (n,).

        ``above`` ((n,)): the caller only needs row i's value when it is at most
        ``above[i]``; otherwise any value above ``above[i]`` will do (an optimizer's trial
        point that can neither beat the agent it challenges nor join the leaders).  With
        the default objective a colliding path's value ``C + L + P res nO`` grows with nO,
        so its walk stops once its length and the blocked cells counted so far put it above
        ``above[i]`` (on a large map most trial paths cross walls, and counting all their
        blocked cells was most of a long query's time); a value so obtained is checked to
        exceed ``above[i]`` and recomputed exactly if rounding says otherwise, and every
        other value is the exact one, so the optimizer takes the same steps as without
        ``above``.
        """
        if above is None or self._score is not _default_score:
            return self._score(self, self.evaluate(x))
        arr = np.asarray(x, dtype=float).reshape(-1, self.dim)
        above = np.asarray(above, dtype=float)
        step = self.penalty * self.grid.resolution
        # C + L + step * n > above once n > (above - C - L) / step; with above < C any
        # blocked cell puts a path above it
        slack = above - self.infeasible_offset
        if step > 0:  # (slack - L) / step with L = res * (length in cells)
            base = np.where(slack < 0.0, -1.0, slack / step)
            per_cell = self.grid.resolution / step
        else:
            base, per_cell = np.where(slack < 0.0, -1.0, np.inf), 0.0
        evaluation = self.evaluate(arr, np.nan_to_num(base, nan=np.inf), per_cell)
        values = _default_score(self, evaluation)
        if evaluation.cut is None:
            return values
        redo = np.flatnonzero(evaluation.cut & ~(values > above))
        if redo.size:
            values[redo] = _default_score(self, self.evaluate(arr[redo]))
        return values


def paper_objective(length: Any, n_obstacles: Any, penalty: float = 10.0) -> np.ndarray:
    """Eq. (11) on precomputed ingredients: length if nO == 0 else P * nO."""
    length = np.asarray(length, dtype=float)
    n_obstacles = np.asarray(n_obstacles)
    return np.where(n_obstacles == 0, length, penalty * n_obstacles)


def _paper_score(objective: PathObjective, evaluation: PathEvaluation) -> np.ndarray:
    return paper_objective(evaluation.cost, evaluation.n_obstacles, objective.penalty)


def _default_score(objective: PathObjective, evaluation: PathEvaluation) -> np.ndarray:
    extra = objective.infeasible_offset + (
        objective.penalty * objective.grid.resolution) * evaluation.n_obstacles
    feasible = evaluation.feasible
    extra[feasible] = 0.0
    extra += np.where(feasible, evaluation.cost, evaluation.length)
    return extra


#: The objectives by name (see the module docstring): each scores a PathEvaluation.
SCORERS: dict[str, Callable[[PathObjective, PathEvaluation], np.ndarray]] = {
    'default': _default_score,
    'paper': _paper_score,
}
OBJECTIVES = tuple(SCORERS)


def make_objective(grid: Grid, start: Any, goal: Any, waypoints: int = 20,
                   name: str = 'default', penalty: float = 10.0,
                   reference: Any = None, cost: PathCost | None = None) -> PathObjective:
    """Return the named objective (see the module docstring) for one planning query."""
    return PathObjective(grid, start, goal, waypoints, name, penalty, reference, cost=cost)
