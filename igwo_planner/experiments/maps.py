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
The paper's map experiment (Table III, Fig. 2) on the four generated maps, and beyond it.

Protocol of the paper: four random 20 m x 20 m maps at 1 m (ours: :mod:`.paper_maps`),
m = 20 path points, P = 10, 40 agents, 200 iterations; IGWO, GWO, PSO and WOA. The paper
gives neither the number of runs nor whether Table III holds means or best runs; we run
``runs`` seeded runs (seed ``seed + r`` for run r of every algorithm: common random numbers)
and report mean, best and standard deviation. Three conditions:

``paper``
    Eq. (11) literally (length if nO = 0, else P x nO) from the paper's uniform random
    initial population: the literal reproduction.
``default-objective``
    The same random initialisation with our default objective (a colliding path always
    ranks below a collision-free one), to separate the objective's effect from the rest.
``default``
    ``planning.plan()`` with its default configuration (grid-seeded initial population,
    default objective, m raised to the corners the topology needs), the planner users get.

Runs of the two random-initialisation conditions call ``optim.minimize`` on the
``PathObjective`` directly, exactly what ``plan(init='random')`` does, so that the best path
of a run that ends *colliding* is kept and reported (length and nO) instead of discarded:
under eq. (11) that is the common outcome and the point of the comparison. Collision-free
means ``collision.path_collides`` is False (the planner's exact, closed-cell checker). All
runs are unlimited in time (``max_planning_time = 0``), so results do not depend on the
machine's load. Means, best and std are over the collision-free runs; the share of such runs
is reported beside them. IGWO evaluates 3 x 40 paths per iteration, the others 40: like the
paper, the comparison is at equal iterations, not equal evaluations.

The report (``maps.md``, Fig. 2) is written by :mod:`.maps_report`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
import functools
import json
import math
from pathlib import Path
import time
from typing import Any

from igwo_planner.experiments import paper_maps
from igwo_planner.experiments.report import ALGORITHM_NAMES
from igwo_planner.experiments.runner import run_parallel
from igwo_planner.experiments.stats import LEVEL, mean_std, p_value
import numpy as np

ALGORITHMS = tuple(ALGORITHM_NAMES)
CONDITIONS = {
    'paper': ('paper', 'random', "eq. (11) literally, random initial population (the paper's "
              'setting)'),
    'default-objective': ('default', 'random', 'default objective, random initial population'),
    'default': ('default', 'grid', 'plan() default configuration (grid-seeded population, '
                'default objective)'),
}

#: The paper's Table III (m): path length per map and method.
PAPER_TABLE_III = {
    'map1': {'igwo': 28.68, 'gwo': 29.24, 'pso': 29.62, 'woa': 29.23},
    'map2': {'igwo': 28.33, 'gwo': 30.87, 'pso': 29.60, 'woa': 30.54},
    'map3': {'igwo': 28.30, 'gwo': 30.49, 'pso': 31.39, 'woa': 30.04},
    'map4': {'igwo': 27.46, 'gwo': 28.98, 'pso': 28.86, 'woa': 30.98},
}
#: The paper's headline: IGWO shorter than GWO, PSO and WOA by these means over the 4 maps (m).
PAPER_DIFFERENCES = {'gwo': 1.70, 'pso': 1.68, 'woa': 2.00}
PAPER_PROTOCOL = (30, 40, 200)  # Table III: runs, agents, iterations
#: Two-sided Mann-Whitney U level at which a per-map difference counts as significant.


@dataclass(frozen=True)
class Protocol:
    """What to run; the defaults are the paper's settings with 30 runs."""

    runs: int = 30
    agents: int = 40
    iterations: int = 200
    waypoints: int = 20
    penalty: float = 10.0
    algorithms: tuple[str, ...] = ALGORITHMS
    conditions: tuple[str, ...] = tuple(CONDITIONS)
    maps: tuple[str, ...] = ('map1', 'map2', 'map3', 'map4')
    seed: int = 0
    jobs: int = 0   # worker processes; 0 = one per CPU

    def __post_init__(self) -> None:
        """Refuse settings that cannot run."""
        if self.runs < 1 or self.agents < 3 or self.iterations < 1 or self.waypoints < 3:
            raise ValueError('runs >= 1, agents >= 3, iterations >= 1 and waypoints >= 3 '
                             'are required')
        for name in self.algorithms:
            if name not in ALGORITHMS:
                raise ValueError(f'unknown algorithm {name!r}; choose from {ALGORITHMS}')
        for name in self.conditions:
            if name not in CONDITIONS:
                raise ValueError(f'unknown condition {name!r}; choose from {tuple(CONDITIONS)}')
        known = {m.name for m in paper_maps.paper_maps()}
        for name in self.maps:
            if name not in known:
                raise ValueError(f'unknown map {name!r}; choose from {sorted(known)}')
        if self.jobs < 0:
            raise ValueError('jobs must be >= 0')


@dataclass
class Run:
    """One run: its outcome and everything needed to redraw it."""

    map_name: str
    condition: str
    algorithm: str
    run: int
    seed: int
    feasible: bool
    length: float          # of the returned best path (colliding or not); inf without path
    n_obstacles: int       # blocked cells it touches (nO of eq. 11); -1 when unknown
    objective: float       # final best objective value
    evaluations: int
    iterations: int
    waypoints: int
    time_s: float
    path: list[list[float]] = field(repr=False)
    history: list[float] = field(repr=False)


@functools.cache
def _grid(name: str) -> Any:
    return paper_maps.paper_map(name).grid()


def run_task(task: tuple[str, str, str], protocol: Protocol) -> list[Run]:
    """Run every seeded run of one (map, condition, algorithm)."""
    from igwo_planner import optim
    from igwo_planner.collision import path_collides
    from igwo_planner.objective import PathObjective
    from igwo_planner.planning import PlanConfig, plan

    name, condition, algorithm = task
    objective_name, init, _ = CONDITIONS[condition]
    m = paper_maps.paper_map(name)
    grid = _grid(name)
    out = []
    for r in range(protocol.runs):
        seed = protocol.seed + r
        started = time.perf_counter()
        if init == 'random':
            objective = PathObjective(grid, m.start, m.goal, protocol.waypoints, objective_name,
                                      protocol.penalty)
            result = optim.minimize(objective, objective.bounds, algorithm=algorithm,
                                    agents=protocol.agents, iterations=protocol.iterations,
                                    seed=seed)
            elapsed = time.perf_counter() - started
            path = objective.paths(result.x)
            evaluation = objective.evaluate(result.x[None])
            length, n_obstacles = float(evaluation.length[0]), evaluation.n_obstacles[0]
            feasible = evaluation.feasible[0] and not path_collides(grid, path)
            out.append(Run(name, condition, algorithm, r, seed, bool(feasible), length,
                           int(n_obstacles), float(result.fun), int(result.evaluations),
                           int(result.iterations), protocol.waypoints, elapsed,
                           path.tolist(), np.asarray(result.history, dtype=float).tolist()))
        else:
            config = PlanConfig(algorithm=algorithm, agents=protocol.agents,
                                iterations=protocol.iterations, waypoints=protocol.waypoints,
                                objective=objective_name, penalty=protocol.penalty, seed=seed,
                                max_planning_time=0.0, init=init,
                                stall_iterations=0)  # the protocol's fixed iterations
            res = plan(grid, m.start, m.goal, config)
            history = np.asarray(res.history, dtype=float)
            out.append(Run(name, condition, algorithm, r, seed, bool(res.feasible),
                           float(res.length), 0 if res.feasible else -1,
                           float(history[-1]) if len(history) else float(res.length),
                           int(res.evaluations), int(res.iterations), int(res.waypoints),
                           float(res.time_s), np.asarray(res.path).tolist(),
                           history.tolist()))
    return out


@dataclass
class Results:
    """All runs plus the reference values they are compared with."""

    protocol: Protocol
    runs: list[Run] = field(default_factory=list)
    shortest: dict[str, float] = field(default_factory=dict)
    shortest_paths: dict[str, list[list[float]]] = field(default_factory=dict)
    wall_time: float = 0.0

    def select(self, condition: str, name: str, algorithm: str) -> list[Run]:
        """Return the runs of one cell of the table, in run order."""
        return [r for r in self.runs if (r.condition, r.map_name, r.algorithm)
                == (condition, name, algorithm)]


def run(protocol: Protocol, progress: bool = True) -> Results:
    """Run the protocol in worker processes with a tqdm bar on stderr."""
    tasks = [(name, condition, algorithm) for condition in protocol.conditions
             for name in protocol.maps for algorithm in protocol.algorithms]
    results = Results(protocol)
    for name in protocol.maps:
        length, path = paper_maps.paper_map(name).shortest()
        results.shortest[name] = length
        results.shortest_paths[name] = path.tolist()
    started = time.perf_counter()
    collected = run_parallel(functools.partial(run_task, protocol=protocol), tasks,
                             jobs=protocol.jobs, runs=protocol.runs, desc='maps',
                             progress=progress)
    results.runs = [r for runs in collected for r in runs]
    results.wall_time = time.perf_counter() - started
    return results


@dataclass(frozen=True)
class Cell:
    """Summary of one (condition, map, algorithm)."""

    runs: int
    feasible: int
    mean: float
    best: float
    std: float
    median: float
    colliding_length: float   # mean length of the colliding best paths (nan if none)
    colliding_contacts: float  # mean nO of the colliding best paths (nan if none)
    time_s: float              # median wall time per run


def summarize(runs: list[Run]) -> Cell:
    """Mean / best / std (ddof 1) over the collision-free runs, and the colliding ones."""
    ok = np.array([r.length for r in runs if r.feasible])
    bad = [r for r in runs if not r.feasible and math.isfinite(r.length)]
    times = np.array([r.time_s for r in runs])
    mean, std = mean_std(ok) if len(ok) else (math.nan, math.nan)
    return Cell(
        runs=len(runs), feasible=len(ok), mean=mean,
        best=float(ok.min()) if len(ok) else math.nan, std=std,
        median=float(np.median(ok)) if len(ok) else math.nan,
        colliding_length=float(np.mean([r.length for r in bad])) if bad else math.nan,
        colliding_contacts=float(np.mean([r.n_obstacles for r in bad])) if bad else math.nan,
        time_s=float(np.median(times)) if len(times) else math.nan)


def differences(results: Results, condition: str) -> dict[str, dict[str, Any]]:
    """Mean over maps of (other's mean - IGWO's mean), as the paper's 1.70 / 1.68 / 2.00 m."""
    out: dict[str, dict[str, Any]] = {}
    proto = results.protocol
    if 'igwo' not in proto.algorithms:
        return out
    for other in proto.algorithms:
        if other == 'igwo':
            continue
        per_map = {}
        for name in proto.maps:
            a = summarize(results.select(condition, name, 'igwo')).mean
            b = summarize(results.select(condition, name, other)).mean
            per_map[name] = b - a
        values = [v for v in per_map.values() if math.isfinite(v)]
        mean = float(np.mean(values)) if values else math.nan
        p_values = _p_values(results, condition, other)
        shorter = sum(1 for k, v in per_map.items() if v > 0 and p_values[k] < LEVEL)
        longer = sum(1 for k, v in per_map.items() if v < 0 and p_values[k] < LEVEL)
        out[other] = {'per_map': per_map, 'mean': mean, 'maps_used': len(values),
                      'paper': PAPER_DIFFERENCES.get(other),
                      'holds': bool(math.isfinite(mean) and mean > 0),
                      'significantly_shorter_maps': shorter,
                      'significantly_longer_maps': longer, 'p_values': p_values}
    return out


def _p_values(results: Results, condition: str, other: str) -> dict[str, float]:
    """Two-sided Mann-Whitney U p-value per map, IGWO vs other, collision-free lengths."""
    out = {}
    for name in results.protocol.maps:
        a = np.array([r.length for r in results.select(condition, name, 'igwo') if r.feasible])
        b = np.array([r.length for r in results.select(condition, name, other) if r.feasible])
        out[name] = p_value(a, b) if len(a) >= 2 and len(b) >= 2 else math.nan
    return out


def _rounded(run: dict[str, Any]) -> dict[str, Any]:
    """Round a run's path (1e-6 m) and history (1e-4) to keep maps.json small."""
    run['path'] = [[round(x, 6), round(y, 6)] for x, y in run['path']]
    run['history'] = [round(v, 4) for v in run['history']]
    return run


def write_json(results: Results, path: Path) -> None:
    """Every run, the protocol, the maps and the exact shortest paths."""
    def clean(value: Any) -> Any:
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, list):
            return [clean(v) for v in value]
        return value

    maps = {}
    for name in results.protocol.maps:
        m = paper_maps.paper_map(name)
        maps[name] = {
            'seed': m.seed, 'attempts': m.attempts, 'start': list(m.start),
            'goal': list(m.goal), 'resolution': m.resolution,
            'rows_bottom_up': [''.join('#' if v else '.' for v in row) for row in m.occupied],
            'shortest_length': results.shortest[name],
            'shortest_path': results.shortest_paths[name],
        }
    doc = {
        'protocol': asdict(results.protocol),
        'conditions': {k: {'objective': v[0], 'init': v[1], 'description': v[2]}
                       for k, v in CONDITIONS.items() if k in results.protocol.conditions},
        'paper_table_iii': PAPER_TABLE_III,
        'paper_differences': PAPER_DIFFERENCES,
        'maps': maps,
        'differences': {c: differences(results, c) for c in results.protocol.conditions},
        'wall_time_s': results.wall_time,
        'runs': [_rounded(asdict(r)) for r in results.runs],
    }
    path.write_text(json.dumps(clean(doc), indent=None, separators=(',', ':')) + '\n')
