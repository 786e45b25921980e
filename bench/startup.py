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
Start-up cost, timed as whole processes: nothing is compiled or loaded at run time.

Three scenarios, each a fresh Python process (one uncounted warm-up run first, for the
page cache and, at a numba-era baseline, numba's disk cache):

``import``
    ``import igwo_planner.planning``: wall time of the process, and the import's own time
    measured inside it (target <= 0.25 s for the import; the process adds the
    interpreter's own start, ~30 ms, and an editable install's path finder, ~20 ms).
``cli``
    ``igwo-plan maps/demo.yaml --start 1 1 --goal 19 19 --json`` (fixed seeds), wall time
    of the process (target <= 0.5 s), with the ``time_s`` (and ``setup_s``) it reports.
``first_plan``
    In one process: load maps/demo.yaml, then ``plan()`` the same query six times (seeds
    0-5); the first call's wall time against the median of the other five (target <= 2),
    and the first call's ``time_s`` / ``setup_s``.

Each scenario runs on this tree and, with ``--baseline REV``, on the package as it was at
``REV`` (exported with ``git archive`` to a temporary directory and put first on
``PYTHONPATH``), in turn A B A B ..., so that the before / after ratio holds while the
machine's load drifts.  Times are median and max over the runs.  Prints the figures and
writes ``<out>/startup.json``.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tarfile
import tempfile
import time
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEMO = str(ROOT / 'maps' / 'demo.yaml')
QUERY = [DEMO, '--start', '1', '1', '--goal', '19', '19', '--json']
FIRST_PLAN = """
import json, time
import igwo_planner
from igwo_planner.mapfile import load_grid
from igwo_planner.planning import plan, PlanConfig
grid = load_grid(DEMO)
runs = []
for seed in range(6):
    started = time.perf_counter()
    result = plan(grid, (1, 1), (19, 19), PlanConfig(seed=seed))
    runs.append({'wall_s': time.perf_counter() - started, 'time_s': result.time_s,
                 'setup_s': getattr(result, 'setup_s', None), 'feasible': result.feasible})
print(json.dumps({'package': igwo_planner.__file__, 'runs': runs}))
"""
IMPORT = ('import time; began = time.perf_counter(); import igwo_planner.planning; '
          'print(time.perf_counter() - began)')
TARGETS = {'import_s': 0.25, 'cli_s': 0.5, 'first_over_steady': 2.0}


def _export(rev: str, into: Path) -> Path:
    """
    Extract ``igwo_planner/`` at ``rev`` into ``into``; return the directory to import from.

    A revision with C extensions (``igwo_planner/**/*.c``) gets them built in place with
    its own setup.py, as ``pip install -e .`` does.
    """
    archive = into / 'baseline.tar'
    with archive.open('wb') as out:
        subprocess.run(['git', '-C', str(ROOT), 'archive', rev, 'igwo_planner', 'setup.py'],
                       check=True, stdout=out)
    source = into / 'src'
    with tarfile.open(archive) as tar:
        tar.extractall(source, filter='data')
    if any(source.glob('igwo_planner/**/*.c')):
        subprocess.run([sys.executable, 'setup.py', '-q', 'build_ext', '--inplace'],
                       cwd=source, check=True, capture_output=True)
    return source


def _run(source: Path, argv: list[str]) -> tuple[float, str]:
    """
    Run one process with ``source`` first on the path; return its wall time and stdout.

    The working directory is ``source``'s parent, not this checkout: ``python -c`` puts the
    working directory first on ``sys.path``, ahead of ``PYTHONPATH``.
    """
    env = {**os.environ, 'PYTHONPATH': str(source)}
    env.pop('IGWO_PLANNER_JIT', None)  # a numba-era baseline's switch: its defaults
    started = time.perf_counter()
    done = subprocess.run([sys.executable, *argv], cwd=source.parent, env=env,
                          capture_output=True, text=True, timeout=300)
    wall = time.perf_counter() - started
    if done.returncode not in (0, 1):
        raise RuntimeError(f'{argv[:3]} failed ({done.returncode}): {done.stderr[-500:]}')
    return wall, done.stdout


def _stats(values: list[float]) -> dict[str, float]:
    arr = np.asarray(values, dtype=float)
    return {'n': int(arr.size), 'median': float(np.median(arr)), 'max': float(arr.max()),
            'min': float(arr.min())}


def _scenarios(source: Path, run: int) -> dict[str, Any]:
    """Run the three scenarios once; return their raw figures."""
    out: dict[str, Any] = {}
    out['import_s'], text = _run(source, ['-c', IMPORT])
    out['import_in_process_s'] = float(text)
    wall, text = _run(source, ['-m', 'igwo_planner.cli.plan', *QUERY, '--seed', str(run)])
    doc = json.loads(text)
    out['cli_s'] = wall
    out['cli_time_s'] = doc['time_s']
    out['cli_setup_s'] = doc.get('setup_s')
    _, text = _run(source, ['-c', f'DEMO = {DEMO!r}\n{FIRST_PLAN}'])
    doc = json.loads(text)
    if not doc['package'].startswith(str(source)):
        raise RuntimeError(f'imported {doc["package"]}, not the package under {source}')
    walls = [r['wall_s'] for r in doc['runs']]
    out['first_plan_s'] = walls[0]
    out['steady_plan_s'] = float(np.median(walls[1:]))
    out['first_over_steady'] = walls[0] / out['steady_plan_s']
    out['first_time_s'] = doc['runs'][0]['time_s']
    out['first_setup_s'] = doc['runs'][0]['setup_s']
    out['all_feasible'] = all(r['feasible'] for r in doc['runs'])
    return out


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key in rows[0]:
        values = [r[key] for r in rows if isinstance(r[key], (int, float))
                  and not isinstance(r[key], bool)]
        if values:
            out[key] = _stats(values)
    out['all_feasible'] = all(r['all_feasible'] for r in rows)
    return out


def bench(runs: int, baseline: str | None) -> dict[str, Any]:
    """Run the scenarios ``runs`` times (after a warm-up), alternating with the baseline."""
    with tempfile.TemporaryDirectory(prefix='igwo_startup_') as tmp:
        trees = {'current': ROOT}
        if baseline:
            trees['baseline'] = _export(baseline, Path(tmp))
        rows: dict[str, list[dict[str, Any]]] = {name: [] for name in trees}
        load = [os.getloadavg()[0]]
        for run in range(runs + 1):
            for name, source in trees.items():
                figures = _scenarios(source, run)
                if run:  # run 0 warms the page cache (and a numba-era baseline's cache)
                    rows[name].append(figures)
            load.append(os.getloadavg()[0])
    out: dict[str, Any] = {'runs': runs, 'baseline': baseline,
                           'load_average_1min': _stats(load), 'targets': TARGETS}
    for name, row in rows.items():
        out[name] = _summary(row)
        out[name]['raw'] = row
    if baseline:
        pairs = list(zip(rows['current'], rows['baseline'], strict=True))
        out['current_over_baseline'] = {
            key: _stats([a[key] / b[key] for a, b in pairs])
            for key in ('import_s', 'cli_s', 'first_plan_s', 'steady_plan_s')}
    return out


def _print(result: dict[str, Any]) -> None:
    load = result['load_average_1min']
    print(f"{result['runs']} runs, 1-min load average {load['min']:.1f}-{load['max']:.1f} "
          '(2 cores)')
    for name in ('current', 'baseline'):
        row = result.get(name)
        if not row:
            continue
        setup = row.get('first_setup_s', {}).get('median')
        print(f"{name}: import {row['import_s']['median']:.3f} s (max "
              f"{row['import_s']['max']:.3f}; in the process "
              f"{row['import_in_process_s']['median']:.3f}) [<= 0.25]; igwo-plan "
              f"{row['cli_s']['median']:.3f}"
              f" s (max {row['cli_s']['max']:.3f}; time_s {row['cli_time_s']['median']:.3f})"
              f" [<= 0.5]; first plan {row['first_plan_s']['median']:.3f} s vs steady "
              f"{row['steady_plan_s']['median']:.3f} s = {row['first_over_steady']['median']:.2f}"
              f" x (max {row['first_over_steady']['max']:.2f}) [<= 2]"
              + (f'; first setup_s {setup:.3f}' if setup is not None else ''))
    ratio = result.get('current_over_baseline')
    if ratio:
        print('current / baseline, pair by pair (median): ' + ', '.join(
            f"{key} {value['median']:.2f}" for key, value in ratio.items()))


def main() -> int:
    """Run the start-up scenarios, print them and write startup.json."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--out', type=Path, default=Path('results'),
                        help='directory for startup.json (default: results)')
    parser.add_argument('--runs', type=int, default=7, help='counted runs (default 7)')
    parser.add_argument('--baseline', default=None,
                        help='git revision to compare with, run in turn (e.g. main)')
    args = parser.parse_args()
    result = bench(args.runs, args.baseline)
    _print(result)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / 'startup.json'
    path.write_text(json.dumps(result, indent=2))
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
