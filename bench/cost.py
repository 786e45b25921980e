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
Cost-aware planning on Nav2-style inflation costmaps: J of IGWO against grid Dijkstra.

The maps: depot, tb3_sandbox and the four paper maps, each turned into the OccupancyGrid a
Nav2 global costmap publishes (:func:`nav2_costmap`): the lethal cells (occupied or
unknown) at 100, the cells within the inscribed radius at 99, the inflation layer's
exponential decay ``252 exp(-k (d - r_inscribed))`` (d the distance to the nearest lethal
cell centre, up to ``inflation_radius``) squeezed into 1..98 by costmap_2d's translation
table, as ``nav2_costmap_2d``'s InflationLayer and Costmap2DPublisher compute them.  The
planner reads it the way the README says to use a Nav2 costmap: ``occupied_threshold: 99``
(lethal and inscribed blocked), no extra inflation, a ``cost_weight``.

Per query and weight w in {1, 4}: J of IGWO's path, and J of two Dijkstra baselines on the
cell centres without corner cutting (8-connected, NavFn-like; 32-connected), each edge
costed by the exact J of its move (length + w / 100 x the footprint integral, the same
edge rule as the planner's kernel); the ratio is
against the better of the two.  Figures: median and p90 of the ratio, the share of queries
no worse than the 8-connected baseline, the share collision-free; and the planning time at
w > 0 against w = 0 on the same queries.  A figure of one query at w = 0, 1, 4 goes to
docs/results/cost_figures/ (the README's).

Section ``large``: the speed figure on large maps, bench/memory.py's generated warehouse
(0.03 m cells, inflation 0.2 m, a grey cost decaying over 0.6 m from the walls, values up
to 56) at ``--large-sizes`` n x n cells, ``--large-queries`` seeded random queries in one
free region (bench/planning.py's sampler) planned at w = 0 and w = 4: CPU time
(``time.process_time``, the planner's threads included; the least of ``--large-repeats``
runs, each query's w = 0 and w = 4 plans interleaved in one process) and wall time, their
ratio over the queries, waypoints, iterations and J.  ``--sections large`` runs it alone
(and keeps the other figures of an existing cost.json).

    python bench/cost.py [--queries N] [--quick] [--sections maps large] [--out docs/results]
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Any

from igwo_planner import mapfile
from igwo_planner.collision import path_collides, segments_collide
from igwo_planner.experiments import paper_maps
from igwo_planner.grid import Grid
from igwo_planner.path_cost import PathCost
from igwo_planner.planning import plan, PlanConfig, prepare, seeding
import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
WEIGHTS = (1.0, 4.0)
#: Nav2's costmap values (nav2_costmap_2d/cost_values.hpp).
LETHAL, INSCRIBED = 254, 253
#: Inflation settings per map kind: inscribed radius (m), inflation radius (m), cost
#: scaling factor (1/m).  The Nav2 maps use nav2_params.yaml's global costmap values
#: (inflation_radius 0.55, cost_scaling_factor 3.0) with a 0.1 m inscribed radius; the
#: paper maps (1 m cells, 20 m) the same shape scaled by 20 x their resolution.
NAV2_INFLATION = (0.1, 0.55, 3.0)
PAPER_INFLATION = (0.0, 3.0, 1.0)
TARGETS = {'median': 1.00, 'p90': 1.01, 'no_worse_than_8': 0.95, 'collision_free': 1.0,
           'time_ratio': 2.0}


def nav2_costmap(occupied: np.ndarray, resolution: float, inscribed: float, radius: float,
                 scaling: float) -> np.ndarray:
    """
    Return the int8 OccupancyGrid values a Nav2 global costmap publishes for ``occupied``.

    InflationLayer::computeCost on the distance (cells, centre to centre) to the nearest
    lethal cell: 254 on it, 253 within ``inscribed`` metres, else
    ``int(252 exp(-scaling (d res - inscribed)))`` up to ``radius`` metres, 0 beyond; then
    Costmap2DPublisher's table: 0 -> 0, 1..252 -> 1 + 97 (c - 1) // 251, 253 -> 99,
    254 -> 100.
    """
    distance = ndimage.distance_transform_edt(~occupied) * resolution
    cost = np.zeros(occupied.shape, dtype=np.int64)
    decay = distance <= radius
    cost[decay] = (252.0 * np.exp(-scaling * (distance[decay] - inscribed))).astype(np.int64)
    cost[distance <= inscribed] = INSCRIBED
    cost[occupied] = LETHAL
    table = np.zeros(256, dtype=np.int8)
    table[1:253] = 1 + (97 * (np.arange(1, 253) - 1)) // 251
    table[INSCRIBED], table[LETHAL] = 99, 100
    return table[np.minimum(cost, LETHAL)]


def cost_maps() -> dict[str, Grid]:
    """Return the benchmark's costmap grids: depot, tb3_sandbox, map1..map4."""
    out = {}
    for name in ('depot', 'tb3_sandbox'):
        data = mapfile.load_map(ROOT / 'maps' / f'{name}.yaml')
        cells = np.asarray(data.data).reshape(data.height, data.width)
        values = nav2_costmap((cells >= 65) | (cells < 0), data.resolution, *NAV2_INFLATION)
        out[name] = Grid.from_occupancy_grid(values.reshape(-1), data.width, data.height,
                                             data.resolution, data.origin_x, data.origin_y,
                                             occupied_threshold=99)
    for m in paper_maps.paper_maps():
        values = nav2_costmap(np.asarray(m.occupied), m.resolution, *PAPER_INFLATION)
        height, width = values.shape
        out[m.name] = Grid.from_occupancy_grid(values.reshape(-1), width, height,
                                               m.resolution, 0.0, 0.0, occupied_threshold=99)
    return out


def sample_queries(grid: Grid, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded (start, goal) cell centres of one free region, the straight line blocked."""
    labels = seeding.grid_index(grid).labels
    rng = np.random.default_rng(seed)
    largest = int(np.argmax(np.bincount(labels.ravel())[1:])) + 1
    rows, cols = np.nonzero(labels == largest)
    centres = grid.cell_to_world(np.column_stack([cols, rows]))
    far = 0.3 * math.hypot(*(centres.max(axis=0) - centres.min(axis=0)))
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for _ in range(1000 * count):
        if len(out) == count:
            break
        a, b = centres[rng.integers(len(centres), size=2)]
        if math.dist(a, b) >= far and bool(segments_collide(grid, a, b)):
            out.append((a, b))
    return out


class LatticeDijkstra:
    """
    Dijkstra over the cell centres with 8 or 32 directions, edges costed by their exact J.

    The moves are the planner's grid-search moves (:data:`seeding.MOVES`): a move exists
    when the centre-to-centre segment touches no blocked cell (no corner cutting under the
    closed-cell rule), and it costs ``resolution x (hypot(dc, dr) + sum over its footprint
    of length x rate)``, which is the J of the segment.
    """

    def __init__(self, grid: Grid, neighbours: int, weight: float) -> None:
        table = seeding.MOVES[neighbours]
        rate = PathCost(grid, weight).rate
        height, width = grid.height, grid.width
        pad = 3
        blocked = np.ones((height + 2 * pad, width + 2 * pad), dtype=bool)
        blocked[pad:pad + height, pad:pad + width] = grid.blocked
        values = np.zeros(blocked.shape, dtype=np.uint8)
        if grid.values is not None:
            values[pad:pad + height, pad:pad + width] = grid.values
        index = np.arange(height * width).reshape(height, width)
        rows, cols, weights = [], [], []
        for m, (dc, dr) in enumerate(table.moves):
            allowed = ~grid.blocked
            edge = np.full((height, width), math.hypot(dc, dr))
            for k in range(table.first[m], table.first[m + 1]):
                oc, orow = table.cells[k]
                window = (slice(pad + orow, pad + orow + height),
                          slice(pad + oc, pad + oc + width))
                allowed &= ~blocked[window]
                edge += table.lengths[k] * rate[values[window]]
            rows.append(index[allowed])
            cols.append(index[allowed] + dr * width + dc)
            weights.append(edge[allowed] * grid.resolution)
        size = height * width
        self.matrix = coo_matrix((np.concatenate(weights),
                                  (np.concatenate(rows), np.concatenate(cols))),
                                 shape=(size, size)).tocsr()
        self.grid = grid

    def path(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
        """Return the world polyline of the cheapest lattice path between two cells."""
        grid = self.grid
        s, g = (int(c[1]) * grid.width + int(c[0]) for c in
                (grid.world_to_cell(start), grid.world_to_cell(goal)))
        distance, previous = dijkstra(self.matrix, directed=False, indices=s,
                                      return_predecessors=True)
        if not math.isfinite(distance[g]):
            return None
        nodes = [g]
        while nodes[-1] != s:
            nodes.append(int(previous[nodes[-1]]))
        nodes = np.array(nodes[::-1])
        cells = np.column_stack([nodes % grid.width, nodes // grid.width])
        return np.vstack([start, grid.cell_to_world(cells)[1:-1], goal])


def _percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else math.nan


def bench_map(name: str, grid: Grid, count: int, seed: int) -> dict[str, Any]:
    """Plan each query at w = 0 and each weight; return the rows and the map's figures."""
    prepare(grid)
    pairs = sample_queries(grid, count, seed)
    rows: list[dict[str, Any]] = []
    baselines = {(n, w): LatticeDijkstra(grid, n, w) for n in (8, 32) for w in WEIGHTS}
    for i, (start, goal) in enumerate(tqdm(pairs, desc=name, leave=False)):
        times = {}
        for weight in (0.0, *WEIGHTS):
            config = PlanConfig(seed=1000 + i, cost_weight=weight, max_planning_time=0)
            result = plan(grid, start, goal, config)
            times[weight] = result.time_s
            if weight == 0.0:
                continue
            cost = PathCost(grid, weight)
            lattice = {n: cost.polyline(baselines[(n, weight)].path(start, goal))
                       for n in (8, 32)}
            ours = cost.polyline(result.path) if result.feasible else math.inf
            rows.append({
                'map': name, 'query': i, 'weight': weight, 'start': start.tolist(),
                'goal': goal.tolist(), 'feasible': bool(result.feasible),
                'collision_free': bool(result.feasible and not path_collides(grid,
                                                                             result.path)),
                'cost': ours, 'reported_cost': result.cost, 'length': result.length,
                'dijkstra8': lattice[8], 'dijkstra32': lattice[32],
                'ratio': ours / min(lattice.values()),
                'ratio8': ours / lattice[8], 'time_s': result.time_s,
                'time_w0_s': times[0.0], 'waypoints': result.waypoints,
                'iterations': result.iterations, 'initial_cost': result.initial_cost})
    return {'rows': rows}


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Return the figures of a set of rows (see the module docstring)."""
    ratios = [r['ratio'] for r in rows]
    time_w = sum(r['time_s'] for r in rows)
    time_0 = sum(r['time_w0_s'] for r in rows)  # each row carries its query's w = 0 time
    return {'queries': len(rows), 'median': _percentile(ratios, 50),
            'p90': _percentile(ratios, 90), 'worst': max(ratios) if ratios else math.nan,
            'no_worse_than_8': float(np.mean([r['ratio8'] <= 1.0 + 1e-9 for r in rows])),
            'collision_free': float(np.mean([r['collision_free'] for r in rows])),
            'time_ratio': time_w / time_0 if time_0 > 0 else math.nan,
            'median_time_s': _percentile([r['time_s'] for r in rows], 50),
            'median_time_w0_s': _percentile([r['time_w0_s'] for r in rows], 50)}


def figure(grid: Grid, start: np.ndarray, goal: np.ndarray, out: Path, title: str) -> None:
    """Draw one query planned at w = 0, 1, 4 over the cost field (the README's figure)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    values = np.ma.masked_where(grid.blocked, grid.values.astype(float))
    fig, ax = plt.subplots(figsize=(8, 8 * grid.height / grid.width + 0.8))
    ax.imshow(np.where(grid.blocked, 1.0, np.nan), origin='lower', extent=grid.extent,
              cmap='Greys', vmin=0, vmax=1.2, interpolation='nearest')
    shown = ax.imshow(values, origin='lower', extent=grid.extent, cmap='YlOrRd', vmin=0,
                      vmax=100, interpolation='nearest')
    fig.colorbar(shown, ax=ax, shrink=0.7, label='costmap value v')
    for weight, colour in ((0.0, '#1565c0'), (1.0, '#2e7d32'), (4.0, '#6a1b9a')):
        result = plan(grid, start, goal, PlanConfig(seed=1, cost_weight=weight,
                                                    max_planning_time=0))
        j4 = PathCost(grid, 4.0).polyline(result.path)
        ax.plot(*result.path.T, '-', color=colour, lw=2,
                label=f'w = {weight:g}: L {result.length:.2f} m, J(w=4) {j4:.2f}')
    ax.plot(*start, 'o', color='k', ms=8, label='start')
    ax.plot(*goal, '*', color='k', ms=12, label='goal')
    ax.legend(loc='upper left', fontsize=8)
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def ratio_figure(rows: list[dict[str, Any]], out: Path) -> None:
    """Plot the ratio's distribution per weight and the time against w = 0 per query."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for weight, colour in zip(WEIGHTS, ('#2e7d32', '#6a1b9a'), strict=True):
        mine = [r for r in rows if r['weight'] == weight]
        ratios = np.sort([r['ratio'] for r in mine])
        left.step(ratios, np.arange(1, ratios.size + 1) / ratios.size, where='post',
                  color=colour, label=f'w = {weight:g}')
        right.scatter([r['time_w0_s'] for r in mine], [r['time_s'] for r in mine], s=12,
                      color=colour, label=f'w = {weight:g}')
    left.axvline(1.0, color='k', lw=0.8, ls='--')
    left.set_xlabel('J(IGWO) / J(best Dijkstra, 8- or 32-connected)')
    left.set_ylabel('share of queries')
    left.legend(fontsize=8)
    top = max(max(r['time_s'], r['time_w0_s']) for r in rows)
    right.plot([0, top], [0, 2 * top], 'k--', lw=0.8, label='2 x the w = 0 time')
    right.set_xlim(0, top * 1.05)
    right.set_ylim(0, top * 1.05)
    right.set_xlabel('plan time at w = 0 (s)')
    right.set_ylabel('plan time at w > 0 (s)')
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def markdown(result: dict[str, Any]) -> str:
    """Return docs/results/cost.md."""
    if 'summary' not in result:  # the large section alone
        return '\n'.join(['# Cost-aware planning: large maps', *large_markdown(
            result['large']), ''])
    lines = ['# Cost-aware planning on Nav2-style inflation costmaps', '',
             f'`{result["command"]}`; machine load (1-min average) {result["load"]:.1f} on '
             f'{os.cpu_count()} cores.', '',
             'Ratio = J(IGWO) / J(best of the 8- and 32-connected Dijkstra, edges costed by '
             'exact J); targets: median <= 1.00, p90 <= 1.01, no worse than 8-connected in '
             '>= 95 %, 100 % collision-free, time(w > 0) <= 2 x time(w = 0).', '',
             '| maps | w | queries | median | p90 | worst | <= 8-conn. | collision-free '
             '| time w / w=0 | median time (s) |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for key, s in result['summary'].items():
        group, weight = key.split('@')
        lines.append(f'| {group} | {weight} | {s["queries"]} | {s["median"]:.4f} | '
                     f'{s["p90"]:.4f} | {s["worst"]:.4f} | {100 * s["no_worse_than_8"]:.0f} % '
                     f'| {100 * s["collision_free"]:.0f} % | {s["time_ratio"]:.2f} | '
                     f'{s["median_time_s"]:.3f} |')
    lines += ['', '![ratio distribution and time per query](cost_figures/ratios.png)', '',
              '![one query at w = 0, 1, 4](cost_figures/query.png)']
    if 'large' in result:
        lines += large_markdown(result['large'])
    return '\n'.join([*lines, ''])


#: The weight of the ``large`` section's cost-aware plans.
LARGE_WEIGHT = 4.0


def bench_large(sizes: list[int], queries: int, repeats: int) -> dict[str, Any]:
    """Plan seeded queries at w = 0 and LARGE_WEIGHT on each warehouse size (see module)."""
    from memory import INFLATION, write_map  # bench/memory.py's map, made the same way
    from planning import _pairs

    out: dict[str, Any] = {'weight': LARGE_WEIGHT, 'repeats': repeats, 'sizes': {}}
    load = [os.getloadavg()[0]]
    for size in sizes:
        with tempfile.TemporaryDirectory(prefix='igwo_cost_') as name:
            yaml = write_map(size, Path(name))[0]
            grid = mapfile.load_grid(yaml, inflation_radius=INFLATION)
        prepare(grid)
        starts, goals = _pairs(grid, seeding.grid_index(grid).labels, queries,
                               np.random.default_rng(size))
        rows = []
        for k in tqdm(range(queries), desc=f'large {size}', file=sys.stderr, leave=False):
            row: dict[str, Any] = {'query': k, 'start': starts[k].tolist(),
                                   'goal': goals[k].tolist()}
            for weight in (0.0, LARGE_WEIGHT):
                cpu, wall = math.inf, math.inf
                for _ in range(repeats):
                    started = time.process_time()
                    result = plan(grid, starts[k], goals[k],
                                  PlanConfig(seed=k, cost_weight=weight, max_planning_time=0))
                    cpu = min(cpu, time.process_time() - started)
                    wall = min(wall, result.time_s)
                key = 'w0' if weight == 0 else 'w'
                row.update({f'cpu_{key}_s': cpu, f'time_{key}_s': wall,
                            f'waypoints_{key}': result.waypoints,
                            f'iterations_{key}': result.iterations,
                            f'cost_{key}': result.cost, f'length_{key}': result.length,
                            f'feasible_{key}': bool(result.feasible)})
                if weight == 0:
                    row['j_of_w0_path'] = PathCost(grid, LARGE_WEIGHT).polyline(result.path)
            rows.append(row)
            load.append(os.getloadavg()[0])
        ratios = [r['cpu_w_s'] / r['cpu_w0_s'] for r in rows]
        out['sizes'][str(size)] = {
            'queries': queries, 'rows': rows,
            'cpu_ratio': sum(r['cpu_w_s'] for r in rows) / sum(r['cpu_w0_s'] for r in rows),
            'wall_ratio': sum(r['time_w_s'] for r in rows) / sum(r['time_w0_s'] for r in rows),
            'cpu_ratio_per_query': {'median': _percentile(ratios, 50), 'max': max(ratios)},
            'j_over_j_of_w0_path': _percentile([r['cost_w'] / r['j_of_w0_path']
                                                for r in rows], 50),
            'all_feasible': all(r['feasible_w0'] and r['feasible_w'] for r in rows)}
    out['load'] = {'min': min(load), 'max': max(load)}
    return out


def large_markdown(large: dict[str, Any]) -> list[str]:
    """Return the markdown lines of the ``large`` section."""
    lines = ['', f'## Large maps: time at w = {large["weight"]:g} against w = 0', '',
             "bench/memory.py's warehouse at 0.03 m (inflation 0.2 m, grey cost near the "
             'walls), seeded random queries, each planned at w = 0 and w = '
             f'{large["weight"]:g} in one process (least of {large["repeats"]} runs); CPU '
             "time counts the planner's threads.  1-min load average "
             f'{large["load"]["min"]:.1f}-{large["load"]["max"]:.1f} on {os.cpu_count()} '
             'cores.  Target: time(w > 0) <= 2 x time(w = 0).', '',
             '| cells | queries | CPU w / w=0 (sum) | per query: median, max | wall w / w=0 '
             '| median CPU w=0 / w (s) | median waypoints w=0 / w | median iterations '
             'w=0 / w | J / J of the w = 0 path (median) |',
             '|---|---|---|---|---|---|---|---|---|']
    for size, s in large['sizes'].items():
        def median(key: str, rows: list[dict[str, Any]] = s['rows']) -> float:
            return _percentile([r[key] for r in rows], 50)

        per = s['cpu_ratio_per_query']
        lines.append(
            f'| {size}^2 | {s["queries"]} | {s["cpu_ratio"]:.2f} | {per["median"]:.2f}, '
            f'{per["max"]:.2f} | {s["wall_ratio"]:.2f} | {median("cpu_w0_s"):.3f} / '
            f'{median("cpu_w_s"):.3f} | {median("waypoints_w0"):.0f} / '
            f'{median("waypoints_w"):.0f} | {median("iterations_w0"):.0f} / '
            f'{median("iterations_w"):.0f} | {s["j_over_j_of_w0_path"]:.4f} |')
    return [*lines, '', f'(`{large["command"]}`)']


def main() -> int:
    """Run the benchmark, print the figures, write JSON, markdown and the figure."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--queries', type=int, default=12,
                        help='queries per map (default 12; each planned at w = 0, 1, 4)')
    parser.add_argument('--quick', action='store_true',
                        help='3 queries per map (2 per large size): a smoke run, not a result')
    parser.add_argument('--sections', nargs='+', default=['maps', 'large'],
                        choices=['maps', 'large'],
                        help="'maps': quality and time on the costmaps; 'large': the time "
                             'on large warehouses (default both); a section not run keeps '
                             'its figures from an existing cost.json')
    parser.add_argument('--large-sizes', type=int, nargs='+', default=[2000, 4000],
                        help='map sides n (cells) of the large section (default 2000 4000)')
    parser.add_argument('--large-queries', type=int, default=6,
                        help='queries per large map (default 6)')
    parser.add_argument('--large-repeats', type=int, default=2,
                        help='runs of each large plan, the least time kept (default 2)')
    parser.add_argument('--out', type=Path, default=ROOT / 'docs' / 'results',
                        help='where cost.md, cost_figures/ and bench/cost.json go')
    args = parser.parse_args()
    count = 3 if args.quick else args.queries
    path = args.out / 'bench' / 'cost.json'
    result = json.loads(path.read_text()) if path.exists() else {}
    result['targets'] = TARGETS
    if 'maps' in args.sections:
        grids = cost_maps()
        rows: list[dict[str, Any]] = []
        for k, (name, grid) in enumerate(grids.items()):
            rows += bench_map(name, grid, count, seed=k)['rows']
        groups = {'all': rows,
                  'nav2': [r for r in rows if r['map'] in ('depot', 'tb3_sandbox')],
                  'paper': [r for r in rows if r['map'].startswith('map')]}
        result.update({
            'command': 'python bench/cost.py ' + ' '.join(sys.argv[1:]),
            'load': os.getloadavg()[0],
            'summary': {f'{g}@{w:g}': summary([r for r in group if r['weight'] == w])
                        for g, group in groups.items() for w in WEIGHTS},
            'rows': rows})
        result['summary']['all@1,4'] = summary(rows)
        (args.out / 'cost_figures').mkdir(parents=True, exist_ok=True)
        ratio_figure(rows, args.out / 'cost_figures' / 'ratios.png')
        depot = grids['depot']
        start, goal = sample_queries(depot, 1, seed=0)[0]
        figure(depot, start, goal, args.out / 'cost_figures' / 'query.png',
               'depot with Nav2 inflation costs: the same query at w = 0, 1, 4')
    if 'large' in args.sections:
        result['large'] = bench_large(args.large_sizes, 2 if args.quick else
                                      args.large_queries, args.large_repeats)
        result['large']['command'] = 'python bench/cost.py ' + ' '.join(sys.argv[1:])
    (args.out / 'bench').mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=1) + '\n')
    (args.out / 'cost.md').write_text(markdown(result))
    print(markdown(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
