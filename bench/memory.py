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
Peak memory of whole ``igwo-plan`` processes against the map's cell count.

Maps: bench/planning.py's generated warehouse at 0.03 m, n x n cells for each ``--sizes``
n, written as map_server files (PGM in ``scale`` mode, obstacles black, a grey cost
decaying away from them so that a cost weight has values to price; at the default
occupied threshold every grey cell is free).  Per size and cost weight, one
``igwo-plan MAP --start .. --goal .. --inflation 0.2 --seed 0 --json`` process (start and
goal near opposite corners, in one free region) and its peak resident set size
(``ru_maxrss`` of the child), with the plan's time and length.  A weight above 0 is passed
as ``--cost-weight`` when igwo-plan has it (else the row says so).  ``--baseline REV``
runs the same processes (up to ``--baseline-max-size``) on the package as it was at REV
(exported and built by bench/startup.py's exporter) for a before / after figure.

Where the bytes go: ``--breakdown`` loads and plans one map in a child process stage by
stage (load, grid, free-space index, coarse grid, collision tables, plan, and one search
of the fine 32-connected graph over the whole grid, which a plan runs only when the coarse
search cannot pass), with the numpy bytes resident after each stage and the peak during
it (tracemalloc, which numpy reports to), and the process's peak RSS.

Prints the figures and writes ``<out>/memory.json``, ``--report`` markdown and a PNG of
how the peak grows.  Target (issue 21): peak <= 400 MB at 4000 x 4000, w = 0 and w > 0.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile
from typing import Any

from igwo_planner.grid import Grid
from igwo_planner.planning import seeding
from igwo_planner.ros.entry import installed_executable
from igwo_planner.testing.processes import spawn
import numpy as np
from PIL import Image
from planning import warehouse
from scipy import ndimage
from startup import _export
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
RESOLUTION = 0.03
INFLATION = 0.2
TARGET_MB = 400.0
TARGET_CELLS = 4000 * 4000
#: How far (m) the grey cost around the obstacles reaches, and its darkest grey (140: value
#: 56 in scale mode, below the occupied threshold 65).
COST_REACH = 0.6
COST_DARKEST = 140

BREAKDOWN = """
import json, resource, sys, tracemalloc
tracemalloc.start()
import numpy as np
from igwo_planner import collision, mapfile
from igwo_planner.grid import Grid
from igwo_planner.planning import seeding
from igwo_planner.planning import plan, PlanConfig, seeding
rows = []
def stage(name):
    resident, peak = tracemalloc.get_traced_memory()
    rows.append({'stage': name, 'resident_mb': resident / 1e6, 'peak_mb': peak / 1e6,
                 'rss_max_mb': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3})
    tracemalloc.reset_peak()
stage('imports')
data = mapfile.load_map(MAP)
stage('load_map')
grid = Grid.from_occupancy_grid(data.data, data.width, data.height, data.resolution,
                                data.origin_x, data.origin_y, inflation_radius=INFLATION)
stage('grid (occupied, inflated)')
index = seeding.grid_index(grid)
stage('free-space components')
for factor in index.factors()[:1]:
    index.coarse(factor)
stage('coarse grid')
collision.segments_collide(grid, np.zeros(2), np.zeros(2))
stage('collision tables')
result = plan(grid, START, GOAL, PlanConfig(seed=0))
stage('plan()')
cells = index.graph_of(32).shortest(grid.world_to_cell(START), grid.world_to_cell(GOAL))
stage('fine 32-connected search, whole grid')
print(json.dumps({'stages': rows, 'feasible': bool(result.feasible), 'cells': grid.blocked.size,
                  'fine_search_found': cells is not None}))
"""


def write_map(size: int, directory: Path) -> tuple[Path, list[float], list[float]]:
    """Write the size x size warehouse as a map_server map; return it, a start and a goal."""
    occupied = warehouse(size, size, RESOLUTION)
    distance = ndimage.distance_transform_edt(~occupied) * RESOLUTION
    grey = 254 - np.rint((254 - COST_DARKEST) * np.clip(1 - distance / COST_REACH, 0, 1))
    pixels = np.where(occupied, 0, grey).astype(np.uint8)[::-1]  # image row 0 at the top
    image = directory / f'warehouse{size}.pgm'
    Image.fromarray(pixels).save(image)
    yaml = directory / f'warehouse{size}.yaml'
    yaml.write_text(f'image: {image.name}\nresolution: {RESOLUTION}\norigin: [0.0, 0.0, 0.0]\n'
                    'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: scale\n')
    grid = Grid.from_mask(occupied, RESOLUTION, inflation_radius=INFLATION)
    labels = seeding.grid_index(grid).labels
    largest = np.argmax(np.bincount(labels.ravel())[1:]) + 1
    cells = np.argwhere(labels == largest)[:, ::-1]  # (col, row) of the largest region
    ends = []
    for corner in (0.05 * size, 0.95 * size):
        nearest = cells[np.argmin(np.abs(cells - corner).sum(axis=1))]
        ends.append([float(v) for v in grid.cell_to_world(nearest)])
    return yaml, ends[0], ends[1]


def run_plan(command: list[str], env: dict[str, str], cwd: Path) -> dict[str, Any]:
    """Run one planning process to its end; return its exit code, peak RSS and output."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        child = spawn(command, stdout=out, stderr=err, env=env, cwd=cwd)
        _, status, usage = os.wait4(child.pid, 0)  # the child's own rusage: its peak RSS
        child.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return {'returncode': child.returncode, 'peak_rss_mb': usage.ru_maxrss / 1e3,
                'stdout': out.read().decode(), 'stderr': err.read().decode()}


def has_cost_weight(command: list[str], env: dict[str, str], cwd: Path) -> bool:
    """Whether this igwo-plan takes ``--cost-weight`` (its --help lists it)."""
    done = subprocess.run([*command, '--help'], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=60)
    return '--cost-weight' in done.stdout


def trees(baseline: str | None, tmp: Path) -> dict[str, tuple[list[str], dict[str, str], Path]]:
    """Return, per tree measured, the igwo-plan command, its environment and directory."""
    out = {'current': ([installed_executable('igwo-plan')], dict(os.environ), ROOT)}
    if baseline:
        source = _export(baseline, tmp)
        env = {**os.environ, 'PYTHONPATH': str(source)}
        out['baseline'] = ([sys.executable, '-m', 'igwo_planner.cli.plan'], env, source.parent)
    return out


def bench(sizes: list[int], weights: list[float], baseline: str | None,
          baseline_max_size: int, breakdown_size: int | None) -> dict[str, Any]:
    """Measure every (tree, size, weight); return the rows and the breakdown."""
    rows: list[dict[str, Any]] = []
    load = [os.getloadavg()[0]]
    out: dict[str, Any] = {'resolution': RESOLUTION, 'inflation_radius': INFLATION,
                           'target_mb': TARGET_MB, 'target_cells': TARGET_CELLS,
                           'baseline': baseline}
    with tempfile.TemporaryDirectory(prefix='igwo_memory_') as name:
        tmp = Path(name)
        commands = trees(baseline, tmp)
        costed = {tree: has_cost_weight(*spec) for tree, spec in commands.items()}
        jobs = [(size, weight, tree) for size in sizes for weight in weights
                for tree in commands if tree == 'current' or size <= baseline_max_size]
        maps: dict[int, tuple[Path, list[float], list[float]]] = {}
        for size, weight, tree in tqdm(jobs, desc='memory', file=sys.stderr):
            if size not in maps:
                maps = {size: write_map(size, tmp)}  # one map on disk at a time
            yaml, start, goal = maps[size]
            row: dict[str, Any] = {'tree': tree, 'size': size, 'cells': size * size,
                                   'cost_weight': weight}
            if weight > 0 and not costed[tree]:
                row['skipped'] = 'this igwo-plan has no --cost-weight'
                rows.append(row)
                continue
            command, env, cwd = commands[tree]
            argv = [*command, str(yaml), '--start', *map(str, start), '--goal',
                    *map(str, goal), '--inflation', str(INFLATION), '--seed', '0', '--json']
            if weight > 0:
                argv += ['--cost-weight', str(weight)]
            done = run_plan(argv, env, cwd)
            row['peak_rss_mb'] = done['peak_rss_mb']
            row['bytes_per_cell'] = done['peak_rss_mb'] * 1e6 / (size * size)
            row['returncode'] = done['returncode']
            try:
                doc = json.loads(done['stdout'])
                row.update({key: doc.get(key) for key in ('feasible', 'length', 'time_s',
                                                          'setup_s')})
            except json.JSONDecodeError:
                row['error'] = done['stderr'][-300:]
            rows.append(row)
            load.append(os.getloadavg()[0])
            if size == breakdown_size and weight == 0 and tree == 'current':
                out['breakdown'] = {'size': size, **breakdown(yaml, start, goal)}
    out['rows'] = rows
    out['load_average_1min'] = {'min': min(load), 'max': max(load)}
    return out


def breakdown(yaml: Path, start: list[float], goal: list[float]) -> dict[str, Any]:
    """Run the stage-by-stage measurement of :data:`BREAKDOWN` in a child process."""
    code = (f'MAP = {str(yaml)!r}\nSTART = {start!r}\nGOAL = {goal!r}\n'
            f'INFLATION = {INFLATION!r}\n{BREAKDOWN}')
    done = run_plan([sys.executable, '-c', code], dict(os.environ), ROOT)
    if done['returncode'] != 0:
        raise RuntimeError(f'breakdown failed: {done["stderr"][-500:]}')
    return {**json.loads(done['stdout']), 'peak_rss_mb': done['peak_rss_mb']}


def report(result: dict[str, Any], png: Path) -> str:
    """Return the markdown of the figures (and write the PNG it shows)."""
    lines = ['# Peak memory of `igwo-plan` against the map size', '',
             f'Generated by `bench/memory.py`: the warehouse of bench/planning.py at '
             f'{RESOLUTION} m, inflation {INFLATION} m, one whole `igwo-plan --json` process '
             'per row (start and goal near opposite corners); peak RSS is the child process '
             f'`ru_maxrss`.  1-min load average {result["load_average_1min"]["min"]:.1f}-'
             f'{result["load_average_1min"]["max"]:.1f} (2 cores).  Target: <= '
             f'{TARGET_MB:.0f} MB at 4000 x 4000, w = 0 and w > 0.', '',
             f'![peak RSS against cells]({png.name})', '',
             '| tree | cells | w | peak RSS (MB) | bytes / cell | plan time_s | length (m) |',
             '|---|---|---|---|---|---|---|']
    for row in result['rows']:
        if 'peak_rss_mb' not in row:
            lines.append(f"| {row['tree']} | {row['size']}^2 | {row['cost_weight']:g} | "
                         f"{row.get('skipped', '-')} | | | |")
            continue
        time_s = row.get('time_s')
        length = row.get('length')
        lines.append(f"| {row['tree']} | {row['size']}^2 | {row['cost_weight']:g} | "
                     f"{row['peak_rss_mb']:.0f} | {row['bytes_per_cell']:.1f} | "
                     + (f'{time_s:.3f}' if time_s is not None else '-') + ' | '
                     + (f'{length:.2f}' if length is not None else 'no path') + ' |')
    part = result.get('breakdown')
    if part:
        lines += ['', f"## Where the bytes go ({part['size']} x {part['size']}, w = 0)", '',
                  'numpy bytes resident after each stage and the peak during it '
                  '(tracemalloc), and the peak RSS of the process so far (it adds the '
                  'interpreter and libraries, and the image Pillow decodes).', '',
                  '| stage | resident after (MB) | peak during (MB) | process peak RSS (MB) |',
                  '|---|---|---|---|']
        lines += [f"| {s['stage']} | {s['resident_mb']:.1f} | {s['peak_mb']:.1f} | "
                  f"{s['rss_max_mb']:.0f} |" for s in part['stages']]
    return '\n'.join(lines) + '\n'


def plot(result: dict[str, Any], png: Path) -> None:
    """Draw peak RSS against the cell count, one line per tree and weight."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    series: dict[tuple[str, float], list[tuple[int, float]]] = {}
    for row in result['rows']:
        if 'peak_rss_mb' in row:
            series.setdefault((row['tree'], row['cost_weight']), []).append(
                (row['cells'], row['peak_rss_mb']))
    for (tree, weight), points in sorted(series.items()):
        cells, peak = np.array(sorted(points)).T
        name = f"baseline {result['baseline']}" if tree == 'baseline' else 'this tree'
        ax.plot(cells / 1e6, peak, marker='o', label=f'{name}, w = {weight:g}')
    ax.axhline(TARGET_MB, color='grey', linestyle='--', linewidth=1)
    ax.axvline(TARGET_CELLS / 1e6, color='grey', linestyle=':', linewidth=1)
    ax.annotate(f'target {TARGET_MB:.0f} MB at 4000 x 4000', (TARGET_CELLS / 1e6, TARGET_MB),
                textcoords='offset points', xytext=(4, 4), fontsize=8, color='grey')
    ax.set_xlabel('cells (millions)')
    ax.set_ylabel('peak RSS of igwo-plan (MB)')
    ax.set_title(f'igwo-plan peak memory, warehouse at {RESOLUTION} m')
    ax.legend(loc='upper left', fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main() -> int:
    """Run the bench, print the figures, write the JSON (and markdown + PNG)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--sizes', type=int, nargs='+',
                        default=[1000, 2000, 3000, 4000, 5000, 6000],
                        help='map sides n in cells (n x n maps; default 1000 ... 6000)')
    parser.add_argument('--cost-weights', type=float, nargs='+', default=[0.0, 4.0],
                        help='cost weights w to plan with (0: lengths only; > 0 needs '
                             'igwo-plan --cost-weight; default 0 4)')
    parser.add_argument('--baseline', metavar='REV',
                        help='also measure the package at this git revision')
    parser.add_argument('--baseline-max-size', type=int, default=4000,
                        help='largest map side the baseline runs on (default 4000: a '
                             'baseline may need 50 bytes a cell)')
    parser.add_argument('--breakdown-size', type=int, default=4000,
                        help='map side of the stage-by-stage breakdown (one of --sizes; '
                             'default 4000)')
    parser.add_argument('--out', type=Path, default=Path('results'),
                        help='directory for memory.json (default: results)')
    parser.add_argument('--report', type=Path,
                        help='also write this markdown file, with a PNG beside it')
    args = parser.parse_args()
    if any(size < 100 for size in args.sizes) or any(w < 0 for w in args.cost_weights):
        parser.error('sizes must be >= 100 cells and cost weights >= 0')
    result = bench(args.sizes, args.cost_weights, args.baseline, args.baseline_max_size,
                   args.breakdown_size)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / 'memory.json'
    path.write_text(json.dumps(result, indent=2))
    png = (args.report or path).with_suffix('.png')
    plot(result, png)
    text = report(result, png)
    print(text)
    if args.report:
        args.report.write_text(text)
    print(f'wrote {path}, {png}' + (f', {args.report}' if args.report else ''))
    return 0


if __name__ == '__main__':
    sys.exit(main())
