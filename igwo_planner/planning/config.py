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
:class:`PlanConfig`: the settings of one :func:`igwo_planner.planning.plan` call.

Validated at construction, so a bad setting is a programming error raised where it is made
and never a failure halfway through a plan.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
import math
from typing import Any

from igwo_planner import optim
from igwo_planner.objective import OBJECTIVES
from igwo_planner.path_cost import validate_cost_settings
from igwo_planner.planning.seeding import REFINED_MAX_CELLS
import numpy as np

#: The initial populations plan() can build ('grid': seeded from the grid search; 'random':
#: the paper's uniform initialisation).
INIT_MODES = ('grid', 'random')
#: The connectivities of the seed's grid search (see PlanConfig.seed_neighbours).
SEED_NEIGHBOURS = (8, 16, 32)
#: Values of :attr:`PlanConfig.search_region`.
SEARCH_REGIONS = ('informed', 'map')
#: The largest split :attr:`PlanConfig.seed_refine` can take effect with: the one a
#: single-cell map gets (a larger value splits no map further).
SEED_REFINE_MAX = math.isqrt(REFINED_MAX_CELLS)


@dataclass
class PlanConfig:
    """
    Planner settings.  Defaults: the paper's optimizer settings plus the grid seeding.

    algorithm, agents, iterations
        Passed to :func:`igwo_planner.optim.minimize` ('igwo', 'gwo', 'pso', 'woa').
    waypoints
        m, the number of path points including start and goal (paper: 20).  With
        ``init='grid'`` it is a minimum: raised to the number of vertices of the shortcut
        grid path when that is larger.
    objective, penalty
        'default' or 'paper' (eq. 11) and its P; see :mod:`igwo_planner.objective`.
    cost_weight, unknown_cost
        w >= 0 of the path cost ``J = integral of (1 + w v / 100) ds``, v the cell value
        under the path (:mod:`igwo_planner.path_cost`), and the value (0-100) an unknown
        cell counts as when the grid keeps unknown cells traversable.  Default 0 and 0: J
        is the length and plans are the shortest-path ones, bit for bit.  At w = 1 a metre
        through a cell of value 50 costs 1.5 m; on a Nav2 costmap (inflation costs 1-98)
        w plays the part of Smac 2D's ``cost_penalty`` and NavFn's ``cost_factor`` (see the
        README).  Blocked cells stay blocked whatever w.
    seed
        int for a reproducible plan (same seed, same path, unless a time limit cut the run
        short); None draws one (reported in :attr:`PlanResult.seed`).
    max_planning_time
        Seconds for the whole call (<= 0: no limit).  Anytime: when it runs out, the best
        feasible path so far is returned (reason NONE), else reason TIMEOUT.
    cancel
        Polled before optimizing and once per iteration; returning True ends the plan with
        reason CANCELED (no path).
    progress
        Called with the best feasible (k, 2) path each time it improves.
    path_resolution
        0: the m waypoints; > 0: poses interpolated every ``path_resolution`` metres.
    init, seed_fraction, seed_jitter
        'grid' (default) seeds ``seed_fraction`` of the agents from the grid search, with
        jitter up to ``seed_jitter`` cells; 'random' is the paper's uniform initialisation.
    seed_neighbours
        Connectivities (8, 16, 32) of the seed's grid search, each searched in turn; the
        shortest candidate after string pulling (and ``seed_tighten``) seeds IGWO.  Why:
        the 8-connected octile metric is up to 8 % off the Euclidean one, so its shortest
        path can take the wrong side of an obstacle, a homotopy class IGWO's local
        refinement never leaves; 32 directions are within about 1 %.  (8, 32) fixes most
        of the wrong sides on depot at the cost of a second, 4x larger search.  Default
        (32,).  On maps searched coarse only the coarse 8-connected search runs.
    seed_tighten
        Passes of :func:`igwo_planner.planning.seeding.tighten` over the seed (0: off):
        an elastic band that pulls the string-pulled vertices from cell centres onto the
        obstacle corners, staying collision-free.  Why: the string-pulled seed is 1-7 %
        long on the paper maps and IGWO's jitter wins only part of it back in 200
        iterations; tightened, the seed starts within ~1 % and IGWO refines from there.
        A few ms per plan; it stops early once no vertex moves a hundredth of a cell.
        Default 20.
    seed_refine
        The largest k by which the seed's fine grid search splits each cell (k x k
        sub-cells, blocked where the cell is), taken as large as keeps the split grid
        within :data:`igwo_planner.planning.seeding.REFINED_MAX_CELLS` (1: no split).
        Why: the search walks cell centres, which stay half a cell off the obstacle
        corners a shortest path bends at; through a passage one or two cells wide that
        slack is a larger share of the path than round the open side of an obstacle, so
        the search can pick the longer homotopy class, which tightening and IGWO never
        leave.  Split 4 x 4 the centres come within an eighth of a cell.  Default 4: on
        200 fresh paper-like maps (seeds 5000-5199) the p90 length ratio to the exact
        optimum goes from 1.0003 to 1.0001 and the worst from 1.026 to 1.006 (bench/
        planning.py's ``fresh`` section); maps above REFINED_MAX_CELLS (every Nav2 map
        and large map here) are not split, their plans unchanged.  The planner node's
        ``seed_refine`` parameter and ``igwo-plan --seed-refine`` set it, 1 to
        :data:`SEED_REFINE_MAX`.
    stall_iterations, stall_tolerance
        Stop before ``iterations`` once the best feasible length has improved by less than
        ``stall_tolerance`` cells (times the resolution) over the last
        ``stall_iterations`` iterations (0: off, every iteration runs, as in the paper).
        Why: from a tightened seed IGWO has done its work long before iteration 200 on
        most queries (200 against 100 iterations buys nothing measurable on the paper
        maps, bench/planners.py), and the spare time is what a larger map or a tighter
        seed costs.  Only a feasible best counts: while every path collides the run goes
        on.  Default 40 and 1e-3: on the paper and Nav2 maps the same lengths as all 200
        iterations (median, p90 and worst within 1e-4) in 0.35-0.40 x the time; 20 was
        faster still but left a few paper-map queries 5e-4 longer (bench/planners.py rows).
        Set ``stall_iterations=0`` for the paper's fixed 200 iterations.
    stall_relative
        With an active cost (``cost_weight`` > 0 on a grid with values), the stall test's
        tolerance is also at least this fraction of the best J.  Why: a cost-aware optimum
        lies on the smooth slopes of the cost field, not on obstacle corners, and IGWO
        keeps shaving hundred-thousandths of J off it for hundreds of iterations (depot and
        tb3_sandbox with Nav2 inflation costs: within 1e-4 of the final J after 0-130
        iterations, within 1e-5 only after 35-180), which tripled the plan time for
        nothing a path shows.  Default 1e-3: on bench/cost.py's large warehouses (4000 x
        4000 at 0.03 m, w = 4; 6 queries, both values in one process) 1.80 x the w = 0
        CPU time against 2.33 x with 3e-4 (74 iterations instead of 137 on one query),
        and on its costmaps (144 queries, w = 1 and 4) the same ratios to the Dijkstras
        (median 0.9745, p90 0.9965, worst 0.9992), J within 9e-6 (median), 3e-4 (p90)
        and 1e-2 (worst) of 3e-4's.  0 keeps the
        absolute tolerance alone.  w = 0 plans do not use it.
    search_region
        Where the agents' waypoints may go.  'informed' (default, with ``init='grid'``):
        the bounding box, clipped to the map and grown by two cells, of the ellipse with
        foci start and goal whose major axis is the seed's length.  Why: every point of a
        path no longer than the seed lies in that ellipse (triangle inequality), and the
        plan returns the best path seen, never longer than the seed, so the box loses no
        path that could be returned; on a large map it keeps the randomly initialised
        agents from spending their evaluations on segments across the whole map (a
        quarter of a short query's time at 4000 x 4000).  On the paper's 20 m maps the box
        is about the whole map.  'map': the map's extent (the paper's bounds; always so
        with ``init='random'``, which has no seed).
    goal_tolerance
        Metres: an occupied goal is replaced by the nearest free cell centre this close
        (0: never).
    options
        Extra keyword options for the algorithm (e.g. ``{'acp': False}``).
    seed_pull_tolerance
        With an active cost, the seed's string pulling (and tightening's) accepts a
        shortcut whose J is at most ``1 + seed_pull_tolerance`` times that of the stretch
        it replaces (0: only shortcuts that do not raise J).  Why: along a cost slope each
        vertex of the grid path saves a trace of J, so with 0 the pulls keep them all (126
        waypoints where w = 0 has 30 on a 155 m path of a 2000 x 2000 warehouse), and
        IGWO's time grows with the waypoints.  Default 1e-3: there 48 waypoints, 0.4 x
        the time of 0 and a lower final J; on bench/cost.py's costmaps the ratios to the
        Dijkstras within 1e-3 of 0's (docs/results/cost.md).  A w = 0 plan does not use
        it (its pulls test collisions only).
    """

    algorithm: str = 'igwo'
    agents: int = 40
    iterations: int = 200
    waypoints: int = 20
    objective: str = 'default'
    penalty: float = 10.0
    cost_weight: float = 0.0
    unknown_cost: float = 0.0
    seed: int | None = None
    max_planning_time: float = 5.0
    cancel: Callable[[], bool] | None = None
    progress: Callable[[np.ndarray], None] | None = None
    path_resolution: float = 0.0
    init: str = 'grid'
    seed_fraction: float = 0.5
    seed_jitter: float = 8.0
    goal_tolerance: float = 0.0
    seed_neighbours: tuple[int, ...] = (32,)
    seed_tighten: int = 20
    seed_refine: int = 4
    stall_iterations: int = 40
    stall_tolerance: float = 1e-3
    stall_relative: float = 1e-3
    search_region: str = 'informed'
    options: dict[str, Any] = field(default_factory=dict)
    seed_pull_tolerance: float = 1e-3

    def __post_init__(self) -> None:
        """Reject settings that cannot work (programming errors, raised at construction)."""
        if self.algorithm not in optim.ALGORITHMS:
            raise ValueError(f'unknown algorithm {self.algorithm!r}; choose from '
                             f'{tuple(optim.ALGORITHMS)}')
        if self.objective not in OBJECTIVES:
            raise ValueError(f'unknown objective {self.objective!r}; choose from {OBJECTIVES}')
        problem = validate_cost_settings(self.cost_weight, self.unknown_cost)
        if problem is not None:
            raise ValueError(problem)
        if self.init not in INIT_MODES:
            raise ValueError(f'unknown init {self.init!r}; choose from {INIT_MODES}')
        if self.search_region not in SEARCH_REGIONS:
            raise ValueError(f'unknown search_region {self.search_region!r}; choose from '
                             f'{SEARCH_REGIONS}')
        for name, low in (('agents', 1), ('iterations', 0), ('waypoints', 2),
                          ('seed_tighten', 0), ('seed_refine', 1), ('stall_iterations', 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
                    or value < low:
                raise ValueError(f'{name} must be an integer >= {low}, got {value!r}')
        for name in ('penalty', 'max_planning_time', 'path_resolution', 'seed_jitter',
                     'goal_tolerance', 'stall_tolerance', 'stall_relative',
                     'seed_pull_tolerance'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
                    or math.isnan(value):
                raise ValueError(f'{name} must be a number, got {value!r}')
        for name in ('penalty', 'path_resolution', 'seed_jitter', 'goal_tolerance',
                     'stall_tolerance', 'stall_relative', 'seed_pull_tolerance'):
            if getattr(self, name) < 0 or not math.isfinite(getattr(self, name)):
                raise ValueError(f'{name} must be finite and >= 0, got {getattr(self, name)}')
        if not isinstance(self.seed_neighbours, tuple) or not self.seed_neighbours or any(
                isinstance(n, bool) or n not in SEED_NEIGHBOURS for n in self.seed_neighbours):
            raise ValueError(f'seed_neighbours must be a non-empty tuple of values from '
                             f'{SEED_NEIGHBOURS}, got {self.seed_neighbours!r}')
        if not 0.0 <= float(self.seed_fraction) <= 1.0:
            raise ValueError(f'seed_fraction must be in [0, 1], got {self.seed_fraction}')
        if self.seed is not None and (isinstance(self.seed, bool) or not isinstance(
                self.seed, (int, np.integer)) or self.seed < 0):
            raise ValueError(f'seed must be None or an integer >= 0, got {self.seed!r}')
        spec = optim.ALGORITHMS[self.algorithm]
        if self.agents < spec.min_agents:
            raise ValueError(f'{self.algorithm} needs agents >= {spec.min_agents}, got '
                             f'{self.agents}')
        unknown = sorted(set(self.options) - set(spec.options()))
        if unknown:
            raise ValueError(f'{self.algorithm} has no option(s) {", ".join(unknown)}; '
                             f'valid: {", ".join(spec.options())}')
        for name in ('cancel', 'progress'):
            if getattr(self, name) is not None and not callable(getattr(self, name)):
                raise ValueError(f'{name} must be callable or None')
