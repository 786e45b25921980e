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
IGWO against the planners users would pick instead, on the same grids and queries.

Planners, all in this process, on the same inflated :class:`igwo_planner.grid.Grid`:

- ``IGWO``: ``planning.plan()`` with its default configuration (seed = query index), time
  budget ``PlanConfig.max_planning_time`` (5 s);
- ``RRT*`` and ``BIT*``: OMPL (``ompl.geometric``, PyPI ``ompl``) in a 2-D real vector space
  bounded by the map, path-length objective. State validity is "the point touches no
  blocked cell" and the motion validator is the planner's own exact segment test
  (``collision.segments_collide``), so OMPL plans against exactly the obstacles IGWO sees.
  Budget "same time": each gets, per query, the wall time IGWO took on that query; the
  ``(N s)`` rows repeat them with a fixed budget of ``--fixed-budget`` seconds. The path is
  OMPL's solution as returned (no extra simplification); approximate solutions are failures;
- ``A*``: ``pyastar2d`` 8-connected on the free cells (weights 1, blocked cells infinite),
  the path through the cell centres with the exact start and goal at its ends. A diagonal
  step between two cell centres passes through the lattice point between them, so under
  the closed-cell rule (touching counts) it collides whenever one of the two cells beside
  it is blocked, and pyastar2d takes such steps (it even squeezes between two blocked cells
  that share a corner): the collision-free column shows how often that happens.

Queries: per map ``--pairs`` random (start, goal) pairs of free-cell centres in the largest
free region (4-connected), at least a quarter of that region's bounding-box diagonal apart,
with the straight segment between them blocked (non-trivial), drawn with ``default_rng([seed, map
index])``. Maps: the four generated paper maps (inflation 0, 1 m cells) and
``maps/depot.yaml`` and ``tb3_sandbox.yaml`` (Nav2's, vendored) (inflation ``--inflation``, 0.2 m).

Figures per planner and map: success (a path was returned), collision-free (judged by the
one shared exact checker, ``collision.path_collides``), length / exact shortest (the
visibility-graph lower bound of :mod:`igwo_planner.visibility`) median and p90 over the
collision-free paths, planning time median and p90 over all queries. Prints the tables and
writes ``<out>/planners.md`` and ``<out>/planners.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import sys
import time
from typing import Any

from igwo_planner import visibility
from igwo_planner.collision import path_collides, points_collide, segments_collide
from igwo_planner.experiments import paper_maps
from igwo_planner.grid import Grid
from igwo_planner.mapfile import load_grid
from igwo_planner.planning import plan, PlanConfig
import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
import pyastar2d
from scipy import ndimage
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
REAL_MAPS = ('depot', 'tb3_sandbox')
#: IGWO rows: the default (32-connected seed, tightened, stall rule: issue 12 part 3), the
#: default before issue 12 (8-connected, not tightened, all 200 iterations: the time the
#: targets are held to), and each of the issue's options alone or changed, so the report
#: shows what each one buys and costs.
BEFORE = 'IGWO before issue 12'
IGWO_VARIANTS: dict[str, dict[str, Any]] = {
    'IGWO': {},
    BEFORE: {'seed_neighbours': (8,), 'seed_tighten': 0, 'stall_iterations': 0},
    'IGWO tighten 8, 200 it': {'seed_neighbours': (8,), 'stall_iterations': 0},
    'IGWO 200 it': {'stall_iterations': 0},
    'IGWO 8+32': {'seed_neighbours': (8, 32)},
    'IGWO stall 20': {'stall_iterations': 20},
    'IGWO whole-map bounds': {'search_region': 'map'},
}


# ----------------------------------------------------------------------------- planners

class _ExactMotion(ob.MotionValidator):
    """OMPL motion validator that asks the planner's exact segment test."""

    def __init__(self, si: Any, grid: Grid) -> None:
        super().__init__(si)
        self.grid = grid

    def checkMotion(self, a: Any, b: Any) -> bool:  # noqa: N802 (OMPL's name)
        """Return True when the segment a -> b touches no blocked cell."""
        return not bool(np.any(segments_collide(self.grid, (a[0], a[1]), (b[0], b[1]))))


class OmplPlanner:
    """RRT* or BIT* on one grid, reused across queries (one SpaceInformation per grid)."""

    def __init__(self, grid: Grid, kind: str) -> None:
        self.grid = grid
        self.kind = kind
        xmin, xmax, ymin, ymax = grid.extent
        self.space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, xmin)
        bounds.setHigh(0, xmax)
        bounds.setLow(1, ymin)
        bounds.setHigh(1, ymax)
        self.space.setBounds(bounds)
        self.si = ob.SpaceInformation(self.space)
        self.si.setStateValidityChecker(self._valid)
        self.motion = _ExactMotion(self.si, grid)
        self.si.setMotionValidator(self.motion)
        self.si.setup()

    def _valid(self, state: Any) -> bool:
        return not bool(points_collide(self.grid, (state[0], state[1])))

    def solve(self, start: np.ndarray, goal: np.ndarray, budget: float) -> np.ndarray | None:
        """Plan for ``budget`` seconds; return the (k, 2) path or None (no exact solution)."""
        pdef = ob.ProblemDefinition(self.si)
        s = self.space.allocState()
        g = self.space.allocState()
        s[0], s[1] = float(start[0]), float(start[1])
        g[0], g[1] = float(goal[0]), float(goal[1])
        pdef.setStartAndGoalStates(s, g)
        pdef.setOptimizationObjective(ob.PathLengthOptimizationObjective(self.si))
        planner = og.RRTstar(self.si) if self.kind == 'rrtstar' else og.BITstar(self.si)
        planner.setProblemDefinition(pdef)
        planner.setup()
        planner.solve(max(budget, 1e-3))
        if not pdef.hasExactSolution():
            return None
        path = pdef.getSolutionPath()
        return np.array([(path.getState(i)[0], path.getState(i)[1])
                         for i in range(path.getStateCount())])


class AStar:
    """8-connected grid A* (pyastar2d) through free cell centres."""

    def __init__(self, grid: Grid) -> None:
        self.grid = grid
        self.weights = np.where(grid.blocked, np.inf, 1.0).astype(np.float32)

    def solve(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray | None:
        """Return the (k, 2) world path or None."""
        s = self.grid.world_to_cell(start)
        g = self.grid.world_to_cell(goal)
        cells = pyastar2d.astar_path(self.weights, (int(s[1]), int(s[0])),
                                     (int(g[1]), int(g[0])), allow_diagonal=True)
        if cells is None:
            return None
        centres = self.grid.cell_to_world(np.asarray(cells)[:, ::-1])
        return np.vstack([start, centres[1:-1], goal]) if len(centres) > 1 else \
            np.vstack([start, goal])


# ----------------------------------------------------------------------------- maps, queries

def load_maps(maps_dir: Path, inflation: float) -> dict[str, Grid]:
    """Load the four paper maps (no inflation) and the two real maps (inflated)."""
    grids = {m.name: m.grid() for m in paper_maps.paper_maps()}
    for name in REAL_MAPS:
        grids[name] = load_grid(maps_dir / f'{name}.yaml', inflation_radius=inflation)
    return grids


def queries(grid: Grid, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded non-trivial (start, goal) pairs of free-cell centres in the largest region."""
    labels, n = ndimage.label(~grid.blocked)
    if n == 0:
        return []
    largest = int(np.argmax(np.bincount(labels.ravel())[1:])) + 1
    rows, cols = np.nonzero(labels == largest)
    centres = grid.cell_to_world(np.column_stack([cols, rows]))
    centres = centres[~points_collide(grid, centres)]
    if len(centres) < 2:
        return []
    span = centres.max(axis=0) - centres.min(axis=0)
    min_dist = 0.25 * math.hypot(*span)
    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for _ in range(200 * count):
        if len(out) == count:
            break
        a, b = centres[rng.integers(len(centres), size=2)]
        if math.dist(a, b) < min_dist or not bool(np.any(segments_collide(grid, a, b))):
            continue
        out.append((a, b))
    return out


# ----------------------------------------------------------------------------- benchmark

def _length(path: np.ndarray) -> float:
    return float(np.hypot(*np.diff(path, axis=0).T).sum())


def _record(planner: str, path: np.ndarray | None, seconds: float, grid: Grid,
            shortest: float) -> dict[str, Any]:
    ok = path is not None and len(path) >= 2
    free = bool(ok and not path_collides(grid, path))
    length = _length(path) if ok else math.inf
    return {'planner': planner, 'success': bool(ok), 'collision_free': free,
            'length': length, 'ratio': length / shortest if ok and shortest > 0 else math.nan,
            'time_s': seconds, 'points': len(path) if ok else 0}


def _command() -> str:
    """Return this run's command line without --out (the output place changes nothing)."""
    words, skip = [], False
    for word in sys.argv[1:]:
        if skip:
            skip = False
        elif word == '--out':
            skip = True
        elif not word.startswith('--out='):
            words.append(word)
    return ' '.join(['python bench/planners.py', *words])


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run every planner on every query of every map; return the JSON document."""
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    grids = load_maps(args.maps_dir, args.inflation)
    names = [n for n in grids if not args.maps or n in args.maps]
    fixed = f'{args.fixed_budget:g} s'
    ompl = [] if args.no_ompl else ['RRT*', 'BIT*', f'RRT* ({fixed})', f'BIT* ({fixed})']
    planners = [*IGWO_VARIANTS, *ompl, 'A*']
    records: list[dict[str, Any]] = []
    meta: dict[str, Any] = {}
    work = {name: queries(grids[name], args.pairs, [args.seed, i])
            for i, name in enumerate(names)}
    bar = tqdm(total=sum(len(q) for q in work.values()), unit='query', desc='planners',
               disable=args.quiet, dynamic_ncols=True, file=sys.stderr)
    for name in names:
        grid = grids[name]
        started = time.perf_counter()
        graph = visibility.graph_for(grid.blocked)
        meta[name] = {'width': grid.width, 'height': grid.height,
                      'resolution': grid.resolution,
                      'inflation': grid.inflation_radius, 'queries': len(work[name]),
                      'visibility_graph_s': time.perf_counter() - started,
                      'corners': len(graph.corners)}
        rrt, bit, astar = OmplPlanner(grid, 'rrtstar'), OmplPlanner(grid, 'bitstar'), AStar(grid)
        for k, (start, goal) in enumerate(work[name]):
            shortest, _ = visibility.shortest_path(grid, start, goal)
            base = {'map': name, 'query': k, 'start': start.tolist(), 'goal': goal.tolist(),
                    'shortest': shortest}
            rows, times = [], {}
            for label, options in IGWO_VARIANTS.items():
                t0 = time.perf_counter()
                result = plan(grid, start, goal, PlanConfig(seed=k, **options))
                times[label] = time.perf_counter() - t0
                rows.append(_record(label, result.path if result.feasible else None,
                                    times[label], grid, shortest))
            igwo_time = times['IGWO']
            budgets = (igwo_time, igwo_time, args.fixed_budget, args.fixed_budget)
            for label, planner, budget in zip(ompl, (rrt, bit, rrt, bit), budgets,
                                              strict=False):  # none with --no-ompl
                t0 = time.perf_counter()
                path = planner.solve(start, goal, budget)
                rows.append(_record(label, path, time.perf_counter() - t0, grid, shortest))
            t0 = time.perf_counter()
            path = astar.solve(start, goal)
            rows.append(_record('A*', path, time.perf_counter() - t0, grid, shortest))
            records += [{**base, **row} for row in rows]
            bar.update(1)
    bar.close()
    return {'command': _command(),
            'settings': {'pairs': args.pairs, 'seed': args.seed, 'inflation': args.inflation,
                         'fixed_budget_s': args.fixed_budget,
                         'igwo_config': 'PlanConfig(seed=query index, **options), options '
                                        + ', '.join(f'{k}: {v}' for k, v in
                                                    IGWO_VARIANTS.items())},
            'maps': meta, 'planners': planners,
            'summary': summarize(records, names, planners), 'records': records}


def _num(value: Any) -> float:
    return math.nan if value is None else float(value)


def _stats(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ratios = np.array([_num(r['ratio']) for r in rows if r['collision_free']])
    returned = np.array([_num(r['ratio']) for r in rows if r['success']])
    times = np.array([r['time_s'] for r in rows])
    n = len(rows)

    def q(values: np.ndarray, p: float) -> float:
        return float(np.percentile(values, p)) if len(values) else math.nan

    return {'queries': n,
            'below_lower_bound': int(np.sum(ratios < 1.0 - 1e-9)),
            'success': sum(r['success'] for r in rows) / n if n else math.nan,
            'collision_free': sum(r['collision_free'] for r in rows) / n if n else math.nan,
            'ratio_median': q(ratios, 50), 'ratio_p90': q(ratios, 90),
            'ratio_max': q(ratios, 100),
            'ratio_returned_median': q(returned, 50),
            'time_median_s': q(times, 50), 'time_p90_s': q(times, 90)}


def summarize(records: list[dict[str, Any]], names: list[str],
              planners: list[str]) -> dict[str, Any]:
    """Figures per (group or map, planner); groups: paper maps, real maps, all."""
    groups = {'paper maps': [n for n in names if n.startswith('map')],
              'real maps': [n for n in names if n in REAL_MAPS], **{n: [n] for n in names}}
    out: dict[str, Any] = {}
    for group, members in groups.items():
        if not members:
            continue
        out[group] = {p: _stats([r for r in records if r['map'] in members
                                 and r['planner'] == p]) for p in planners}
    return out


# ----------------------------------------------------------------------------- report

def _f(value: float, fmt: str) -> str:
    return '—' if value is None or not math.isfinite(value) else format(value, fmt)


def markdown(doc: dict[str, Any]) -> str:
    """Return the markdown report: settings, one table per group, goal checks."""
    s = doc['settings']
    lines = ['# Planner benchmark: IGWO vs OMPL RRT* / BIT* and grid A*', '',
             f'Generated by `{doc["command"]}`. Every query is in `planners.json`; the method '
             'is described in `bench/planners.py`.', '',
             f'{s["pairs"]} seeded non-trivial queries per map (seed {s["seed"]}); real maps '
             f'inflated by {s["inflation"]:g} m, paper maps not inflated. IGWO: '
             f'{s["igwo_config"]}. RRT* / BIT*: the same wall time as IGWO on each query, '
             f'and a fixed {s["fixed_budget_s"]:g} s. "length / shortest": over collision-'
             'free paths, against the exact any-angle shortest path (a lower bound: 1.000 is '
             'unbeatable). "collision-free": share of all queries with a returned path that '
             'the shared exact checker (collision.path_collides) accepts.', '']
    maps = doc['maps']
    lines += ['| map | cells | resolution | inflation | queries | visibility graph |',
              '|---|---|---|---|---|---|']
    for name, m in maps.items():
        lines.append(f'| {name} | {m["width"]} x {m["height"]} | {m["resolution"]:g} m '
                     f'| {m["inflation"]:g} m | {m["queries"]} | {m["corners"]} corners, '
                     f'{m["visibility_graph_s"]:.2f} s |')
    lines.append('')
    for group, table in doc['summary'].items():
        lines += [f'## {group}', '',
                  '| planner | success | collision-free | length / shortest: median '
                  '| p90 | worst | all returned paths: median | time median | p90 |',
                  '|---|---|---|---|---|---|---|---|---|']
        for planner, st in table.items():
            lines.append(
                f'| {planner} | {_f(st["success"], ".0%")} | {_f(st["collision_free"], ".0%")} '
                f'| {_f(st["ratio_median"], ".4f")} | {_f(st["ratio_p90"], ".4f")} '
                f'| {_f(st.get("ratio_max", math.nan), ".4f")} '
                f'| {_f(st["ratio_returned_median"], ".4f")} '
                f'| {_f(st["time_median_s"] * 1e3, ".0f")} ms '
                f'| {_f(st["time_p90_s"] * 1e3, ".0f")} ms |')
        lines.append('')
    lines += ['## Goals of issue 5', '', *goal_lines(doc), '',
              '## Goals of issue 12 (path quality, at no more than the time of the default '
              'before it)', '',
              *quality_lines(doc), '']
    below = {(group, planner): st['below_lower_bound'] for group, table in
             doc['summary'].items() for planner, st in table.items() if st['below_lower_bound']}
    lines += ['Sanity check: no collision-free path is shorter than the exact lower bound.'
              if not below else f'WARNING: paths shorter than the lower bound: {below}', '']
    return '\n'.join(lines)


def goal_lines(doc: dict[str, Any]) -> list[str]:
    """IGWO vs RRT* at equal time (length), and vs A* (success) on the real maps."""
    out = []
    for group in ('paper maps', 'real maps'):
        table = doc['summary'].get(group)
        if not table:
            continue
        igwo, rrt, astar = table['IGWO'], table.get('RRT*'), table['A*']
        if rrt is not None:
            verdict = 'yes' if igwo['ratio_median'] <= rrt['ratio_median'] else 'no'
            out.append(f'- {group}: IGWO median length / shortest '
                       f'{igwo["ratio_median"]:.4f} vs RRT* (same time) '
                       f'{rrt["ratio_median"]:.4f}: at least as short: **{verdict}**.')
        verdict = 'yes' if igwo['collision_free'] >= astar['success'] else 'no'
        out.append(f'- {group}: IGWO collision-free success {igwo["collision_free"]:.0%} vs '
                   f'A* success {astar["success"]:.0%} (a path returned, whether or not the '
                   f'exact checker accepts it; accepted: {astar["collision_free"]:.0%}): '
                   f'no lower: **{verdict}**.')
    return out


#: Issue 12's targets per group: (figure, bound) pairs on length / shortest.
QUALITY_TARGETS = {'paper maps': (('ratio_median', 1.002), ('ratio_p90', 1.005)),
                   'real maps': (('ratio_p90', 1.005), ('ratio_max', 1.015))}


def quality_lines(doc: dict[str, Any]) -> list[str]:
    """Per IGWO row: issue 12's length targets met, and its time against the old default's."""
    out = []
    for group, targets in QUALITY_TARGETS.items():
        table = doc['summary'].get(group)
        if not table:
            continue
        base = table[BEFORE if BEFORE in table else 'IGWO']['time_median_s']
        for label in (p for p in table if p.startswith('IGWO')):
            st = table[label]
            checks = ', '.join(f'{key[6:]} {st.get(key, math.nan):.4f} <= {bound}: '
                               f'{"yes" if st.get(key, math.inf) <= bound else "no"}'
                               for key, bound in targets)
            out.append(f'- {group}, {label}: {checks}; time median '
                       f'{st["time_median_s"] * 1e3:.0f} ms vs {BEFORE} '
                       f'{base * 1e3:.0f} ms ({st["time_median_s"] / base:.2f} x).')
    return out


def _clean(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def main() -> int:
    """Parse arguments, run, print and write the report."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--out', type=Path, default=ROOT / 'docs' / 'results',
                        help='directory for planners.md and planners.json '
                             '(default: docs/results)')
    parser.add_argument('--pairs', type=int, default=20,
                        help='queries per map (default 20)')
    parser.add_argument('--seed', type=int, default=0, help='query seed (default 0)')
    parser.add_argument('--inflation', type=float, default=0.2,
                        help='inflation radius of the real maps in metres (default 0.2)')
    parser.add_argument('--fixed-budget', type=float, default=1.0,
                        help='fixed OMPL time budget of the extra rows, seconds (default 1)')
    parser.add_argument('--maps', nargs='*', default=None,
                        help='only these maps (map1..map4, depot, tb3_sandbox)')
    parser.add_argument('--maps-dir', type=Path, default=ROOT / 'maps',
                        help='directory of depot.yaml and tb3_sandbox.yaml '
                             '(default: maps/, the Nav2 maps vendored from navigation2)')
    parser.add_argument('--no-ompl', action='store_true',
                        help='skip the RRT* / BIT* rows (IGWO variants and A* only: quick)')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.add_argument('--from-json', type=Path, default=None,
                        help='re-render the report from an earlier planners.json (no runs)')
    args = parser.parse_args()
    if args.from_json is not None:
        doc = json.loads(args.from_json.read_text())
        doc['summary'] = summarize(doc['records'], list(doc['maps']), doc['planners'])
    else:
        doc = run(args)
    text = markdown(doc)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / 'planners.md').write_text(text)
    (args.out / 'planners.json').write_text(json.dumps(_clean(doc)) + '\n')
    print(text)
    print(f'wrote {args.out / "planners.md"} and {args.out / "planners.json"}')
    sys.stdout.flush()
    sys.stderr.flush()
    # nanobind (OMPL's bindings) reports its Python-subclassed validators as "leaked" at
    # interpreter shutdown; the process is done, so skip that teardown noise.
    os._exit(0)


if __name__ == '__main__':
    sys.exit(main())
