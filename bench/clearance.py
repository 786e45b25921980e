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
The ``inflation_radius`` guarantee: what it gives and what it costs.

Compares the square-to-square inflation rule of ``grid.py`` with the centre-to-centre rule
it replaced (Nav2's: a cell is blocked when its centre is within r of an occupied centre,
computed here as the EDT mask the old code was tested equal to):

``clearance``
    On depot.yaml and tb3_sandbox.yaml at 0.2 m: seeded random queries in the largest free
    component, planned on both grids (same seeds); the closest approach of each path to a
    lethal cell's closed square, by the independent oracle
    (igwo_planner/testing/clearance_oracle.py); paths below the radius; path length new / old.
``area``
    Free area under each rule (m^2 and the share of the map), and the free area lost, on
    the two maps at 0.1, 0.2 and 0.5 m.
``time``
    A 4000 x 4000 grid at 0.05 m (depot tiled) inflated at 0.2-3.5 m: the new rule against
    the old one (the previous grid.py, loaded from git at ``--baseline``), best of repeats;
    and the free cells lost.

The machine is shared with other jobs: times are minima over repeats.  Prints the figures
and writes ``<out>/clearance.json``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
import json
import math
from pathlib import Path
import subprocess
import sys
import time
import types
from typing import Any

from igwo_planner.grid import Grid, inflate
from igwo_planner.mapfile import load_map
from igwo_planner.planning import plan, PlanConfig
from igwo_planner.testing import clearance_oracle as oracle
import numpy as np
from scipy import ndimage

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT / 'maps'
NAV2_MAPS = ('depot', 'tb3_sandbox')
#: The last commit with the centre-to-centre rule in grid.py.
BASELINE = 'b7e9ab6'


def centre_rule(occupied: np.ndarray, radius_cells: float) -> np.ndarray:
    """Return the replaced rule's mask: centre within r of an occupied centre (inclusive)."""
    if radius_cells == 0.0:
        return occupied.copy()
    dist = ndimage.distance_transform_edt(~occupied)
    return dist <= radius_cells * (1.0 + 1e-9)


def _nav2(name: str, radius: float) -> tuple[np.ndarray, Grid, Grid]:
    """Return the lethal mask and the grids under the new and the old rule."""
    m = load_map(MAPS / f'{name}.yaml')
    new = Grid.from_occupancy_grid(m.data, m.width, m.height, m.resolution, m.origin_x,
                                   m.origin_y, inflation_radius=radius)
    old = Grid(new.occupied, centre_rule(new.occupied, radius / m.resolution), m.resolution,
               m.origin_x, m.origin_y, radius)
    return np.asarray(new.occupied), new, old


def _summary(values: list[float]) -> dict[str, float]:
    arr = np.asarray(values, dtype=float)
    return {'n': int(arr.size), 'min': float(arr.min()), 'median': float(np.median(arr)),
            'max': float(arr.max())}


def bench_clearance(count: int, radius: float = 0.2) -> dict[str, Any]:
    """Closest approach of planned paths under both rules (same queries, same seeds)."""
    out: dict[str, Any] = {'radius_m': radius}
    for name in NAV2_MAPS:
        lethal, new, old = _nav2(name, radius)
        origin = (new.origin_x, new.origin_y)
        rows: dict[str, dict[str, list[float]]] = {
            'new': {'clearance': [], 'length': []}, 'old': {'clearance': [], 'length': []}}
        failures = {'new': 0, 'old': 0}
        for k, (start, goal) in enumerate(oracle.queries(new, count, seed=12)):
            for rule, grid in (('new', new), ('old', old)):
                result = plan(grid, start, goal, PlanConfig(seed=k, max_planning_time=0.0))
                if not result.feasible:
                    failures[rule] += 1
                    continue
                got = oracle.clearance(lethal, new.resolution, origin, result.path,
                                       reach=radius + 2 * new.resolution)
                rows[rule]['clearance'].append(min(got, radius + 2 * new.resolution))
                rows[rule]['length'].append(result.length)
        entry: dict[str, Any] = {'queries': count, 'resolution': new.resolution}
        for rule, row in rows.items():
            entry[rule] = {'failures': failures[rule],
                           'clearance_m': _summary(row['clearance']),
                           'below_radius': int(sum(c < radius - 1e-9
                                                   for c in row['clearance']))}
        if len(rows['new']['length']) == len(rows['old']['length']) == count:
            entry['length_new_over_old'] = _summary(
                list(np.divide(rows['new']['length'], rows['old']['length'])))
        out[name] = entry
    return out


def bench_area(radii: tuple[float, ...] = (0.1, 0.2, 0.5)) -> dict[str, Any]:
    """Free area under each rule on the Nav2 maps."""
    out: dict[str, Any] = {}
    for name in NAV2_MAPS:
        for radius in radii:
            _, new, old = _nav2(name, radius)
            cell = new.resolution ** 2
            free_new, free_old = int((~new.blocked).sum()), int((~old.blocked).sum())
            out[f'{name} r={radius:g}'] = {
                'free_old_m2': free_old * cell, 'free_new_m2': free_new * cell,
                'lost_m2': (free_old - free_new) * cell,
                'lost_share_of_old_free': (free_old - free_new) / free_old,
                'map_m2': new.blocked.size * cell}
    return out


def _best(func: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    best, out = math.inf, None
    for _ in range(repeats):
        started = time.perf_counter()
        out = func()
        best = min(best, time.perf_counter() - started)
    return best, out


def _baseline_inflate(rev: str) -> Callable[[np.ndarray, float], np.ndarray] | None:
    """Return the ``inflate`` of grid.py at ``rev`` (None without git or the revision)."""
    try:
        source = subprocess.run(['git', '-C', str(ROOT), 'show', f'{rev}:igwo_planner/grid.py'],
                                check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    module = types.ModuleType('baseline_grid')
    sys.modules[module.__name__] = module  # dataclasses look their module up
    exec(compile(source, f'{rev}:igwo_planner/grid.py', 'exec'), module.__dict__)
    return module.inflate


def bench_time(repeats: int, baseline: str) -> dict[str, Any]:
    """Inflate a 4000 x 4000 grid (depot tiled, 0.05 m) under both rules."""
    depot = load_map(MAPS / 'depot.yaml')
    rows = np.asarray(depot.data, dtype=np.int8).reshape(depot.height, depot.width)
    big = np.tile(rows, (4000 // depot.height + 1, 4000 // depot.width + 1))[:4000, :4000]
    occupied = np.ascontiguousarray((big >= 65) | (big < 0))
    old_inflate = _baseline_inflate(baseline)
    out: dict[str, Any] = {'cells': int(occupied.size), 'resolution': 0.05,
                           'baseline': baseline if old_inflate else None, 'radii': {}}
    for radius in (0.2, 0.5, 1.0, 2.0, 3.5):
        cells = radius / 0.05
        row: dict[str, Any] = {'radius_cells': cells}
        row['new_s'], new = _best(lambda: inflate(occupied, cells), repeats)  # noqa: B023
        if old_inflate is not None:
            row['old_s'], old = _best(lambda: old_inflate(occupied, cells), repeats)  # noqa: B023
        else:
            old = centre_rule(occupied, cells)
        row['free_share_old'] = float((~old).mean())
        row['free_share_new'] = float((~new).mean())
        row['free_cells_lost'] = int((~old).sum() - (~new).sum())
        out['radii'][f'{radius:g}'] = row
    return out


def _print(results: dict[str, Any]) -> None:
    for name in NAV2_MAPS:
        row = results.get('clearance', {}).get(name)
        if row:
            for rule in ('old', 'new'):
                c = row[rule]['clearance_m']
                print(f"{name} {rule} rule: closest approach min {c['min']:.4f} m, median "
                      f"{c['median']:.4f} m, {row[rule]['below_radius']}/{c['n']} paths below "
                      f"{results['clearance']['radius_m']} m, failures {row[rule]['failures']}")
            if 'length_new_over_old' in row:
                r = row['length_new_over_old']
                print(f"  length new/old: median {r['median']:.4f}, max {r['max']:.4f}")
    for key, row in results.get('area', {}).items():
        print(f"{key}: free {row['free_old_m2']:.1f} -> {row['free_new_m2']:.1f} m^2, lost "
              f"{row['lost_m2']:.1f} m^2 ({row['lost_share_of_old_free']:.1%} of the free area)")
    timing = results.get('time')
    if timing:
        for radius, row in timing['radii'].items():
            old = f"{row['old_s']:.3f} s" if 'old_s' in row else 'n/a'
            print(f"4000x4000 r={radius} m: new rule {row['new_s']:.3f} s, old {old}; free "
                  f"{row['free_share_old']:.1%} -> {row['free_share_new']:.1%}")


def main() -> int:
    """Run the selected sections, print them and write clearance.json."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--out', type=Path, default=Path('results'),
                        help='directory for clearance.json (default: results)')
    parser.add_argument('--sections', nargs='+', default=['clearance', 'area', 'time'],
                        choices=['clearance', 'area', 'time'], help='what to run')
    parser.add_argument('--queries', type=int, default=10, help='queries per map')
    parser.add_argument('--repeats', type=int, default=3, help='timing repeats')
    parser.add_argument('--baseline', default=BASELINE,
                        help=f'git revision with the old rule (default {BASELINE})')
    args = parser.parse_args()
    results: dict[str, Any] = {}
    if 'clearance' in args.sections:
        results['clearance'] = bench_clearance(args.queries)
    if 'area' in args.sections:
        results['area'] = bench_area()
    if 'time' in args.sections:
        results['time'] = bench_time(args.repeats, args.baseline)
    _print(results)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / 'clearance.json'
    path.write_text(json.dumps(results, indent=2))
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
