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
Geofence figures: vertex count against lower bounds, free area given up, conversion, upload.

Maps: ``maps/depot.yaml``, ``maps/tb3_sandbox.yaml`` and ``maps/demo.yaml`` at 0.2 m
inflation (the issue's case), each fenced with both inclusion kinds (``free_space`` from a
fixed start per map, and ``extent``) at the default margin (half the inflation) and at the
largest one (inflation - guard), plus ``--maps YAML...`` ones (``free_space`` from the
largest free component); and a synthetic 4000 x 4000 grid (0.05 m cells, ~3000 blob obstacles) for
the conversion time on a large map (``--quick`` skips it). Each fence is built with an
unlimited budget to show what it needs, beside two lower bounds (no fence within that
margin has fewer vertices): :func:`lower_bound` (per polygon: tangent walks, discs, and
the inclusion's link bound) and the simpler one the issue's targets are set against,
3 per obstacle group + 3 (``group_bound``); the target is at most twice the latter, and
both ratios are reported. Depot is then scanned over inflation radii.
Conversion time is the best of ``--runs`` (wall clock); the machine's load average is
written beside it.

The default-margin free_space fence of each map is uploaded and read back (mission type
FENCE) to the harness's pymavlink FenceVehicle in a thread on loopback (room for any size),
or to ``--connection URL`` (a vehicle that stores fences; MAVSDK's MissionRawServer does
not, PX4 SITL and ArduPilot SITL do). Prints tables, writes ``<out>/fence.json``, the
markdown report ``--report`` and one PNG per map of its default fence beside it.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
from pathlib import Path
import sys
import time
from typing import Any

from igwo_planner import mapfile
from igwo_planner.fence import (
    build_fence, DEFAULT_MAX_VERTICES, Fence, FenceError, GUARD, INCLUSIONS, lower_bound)
from igwo_planner.grid import Grid
from igwo_planner.mission.fence_items import fence_to_polygons
from igwo_planner.mission.items import GeoOrigin
from igwo_planner.mission.protocol import LinkConfig
from igwo_planner.mission.upload import upload_fence
from igwo_planner.testing.vehicle import FenceVehicle
import numpy as np
from scipy import ndimage

ROOT = Path(__file__).resolve().parents[1]
ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)
INFLATION = 0.2
UNLIMITED = 10 ** 7
#: A free point of each map, where its planned paths start (free_space inclusion).
STARTS = {'depot.yaml': (2.0, 2.0), 'tb3_sandbox.yaml': (-2.0, -0.5), 'demo.yaml': (1.0, 1.0)}
#: Depot's scan: inflation radii (m), each at half of it and at the largest margin.
SCAN = (0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0)


def synthetic(size: int = 4000, seed: int = 0) -> Grid:
    """Return a size x size grid of 0.05 m cells with blob obstacles (~3000 of them)."""
    rng = np.random.default_rng(seed)
    occupied = ndimage.binary_dilation(rng.random((size, size)) < 0.0002, iterations=5)
    return Grid.from_mask(occupied, 0.05, inflation_radius=INFLATION)


def measure(name: str, grid: Grid, start: tuple[float, float] | None, inclusion: str,
            margin: float | None, runs: int) -> tuple[dict[str, Any], Fence]:
    """Fence one grid one way: figures, the default-budget verdict, and the fence."""
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        fence = build_fence(grid, margin, UNLIMITED, inclusion=inclusion, start=start)
        times.append(time.perf_counter() - started)
    row: dict[str, Any] = {
        'map': name, 'cells': int(grid.occupied.size), 'inclusion': inclusion,
        'start': None if fence.start is None else [round(v, 3) for v in fence.start],
        'margin_m': round(fence.margin, 4),
        'vertices': fence.vertex_count, 'inclusion_vertices': len(fence.inclusion),
        'exclusions': len(fence.exclusions),
        'largest_exclusions': sorted((len(p) for p in fence.exclusions), reverse=True)[:10],
        'lower_bound': fence.lower_bound, 'groups': fence.groups,
        'group_bound': fence.group_bound,
        'ratio_to_lower_bound': round(fence.vertex_count / fence.lower_bound, 2),
        'ratio_to_group_bound': round(fence.vertex_count / fence.group_bound, 2),
        'area_given_up_m2': round(fence.area_given_up, 3),
        'free_area_m2': round(fence.free_area, 3),
        'given_up_percent': round(100.0 * fence.area_given_up / fence.free_area, 2),
        'conversion_s': round(min(times), 3), 'load_average': round(os.getloadavg()[0], 2)}
    try:
        build_fence(grid, margin, inclusion=inclusion, start=start)
        row['default_budget'] = f'fits {DEFAULT_MAX_VERTICES}'
    except FenceError as exc:
        row['default_budget'] = str(exc)
    return row, fence


def upload(row: dict[str, Any], fence: Fence, link: LinkConfig) -> None:
    """Upload the row's fence to ``link`` and read it back; add the times to the row."""
    result = upload_fence(fence_to_polygons(fence, ORIGIN), link)
    row.update(upload_s=round(result.upload_s, 3), verify_s=round(result.verify_s, 3),
               upload_total_s=round(result.time_s, 3), upload_message=result.message,
               verified=result.verified)


def depot_scan() -> list[dict[str, Any]]:
    """Return depot's free_space fence and lower bound over inflation radii and margins."""
    rows = []
    for radius in SCAN:
        grid = mapfile.load_grid(ROOT / 'maps' / 'depot.yaml', inflation_radius=radius)
        for margin in (0.5 * radius, radius - GUARD):
            fence = build_fence(grid, margin, UNLIMITED, start=STARTS['depot.yaml'])
            rows.append({'inflation_m': radius, 'margin_m': round(margin, 3),
                         'vertices': fence.vertex_count,
                         'lower_bound': lower_bound(grid, margin, STARTS['depot.yaml']),
                         'group_bound': fence.group_bound,
                         'given_up_percent': round(
                             100.0 * fence.area_given_up / fence.free_area, 2)})
    return rows


def plot(name: str, grid: Grid, fence: Fence, out: Path) -> Path:
    """Draw the map's occupied cells and its fence; return the PNG's path."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    # The fenced part of the map (a small arena in a large unknown map is most of them).
    low = np.min([p.min(axis=0) for p in (fence.inclusion, *fence.exclusions)], axis=0)
    high = np.max([p.max(axis=0) for p in (fence.inclusion, *fence.exclusions)], axis=0)
    pad = 0.05 * (high - low).max()
    (xmin, ymin), (xmax, ymax) = low - pad, high + pad
    fig, ax = plt.subplots(figsize=(9, 9 * (ymax - ymin) / (xmax - xmin) + 0.8))
    gxmin, gxmax, gymin, gymax = grid.extent
    ax.imshow(np.asarray(grid.occupied), origin='lower', extent=(gxmin, gxmax, gymin, gymax),
              cmap='Greys', interpolation='nearest')
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    for number, polygon in enumerate((fence.inclusion, *fence.exclusions)):
        ring = np.vstack([polygon, polygon[:1]])
        ax.plot(ring[:, 0], ring[:, 1], '.-', lw=1.0, ms=3,
                color='tab:green' if number == 0 else 'tab:red',
                label={0: f'inclusion ({len(fence.inclusion)})',
                       1: f'exclusions ({fence.vertex_count - len(fence.inclusion)})'}.get(
                           number))
    if fence.start is not None:
        ax.plot(*fence.start, 'b*', ms=10, label='start')
    ax.set_title(f'{name}: {fence.vertex_count} vertices (lower bound {fence.lower_bound}, '
                 f'3 per group + 3: {fence.group_bound}), margin {fence.margin:g} m')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')
    ax.legend(loc='upper right', fontsize=8)
    fig.tight_layout()
    path = out / f'fence_{Path(name).stem}.png'
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def report(rows: list[dict[str, Any]], scan: list[dict[str, Any]], figures: list[Path],
           path: Path) -> None:
    """Write the markdown report: the tables and the figures."""
    lines = ['# Geofence: vertices against the lower bounds', '',
             f'`bench/fence.py`, {INFLATION:g} m inflation, guard {GUARD:g} m. '
             'Conversion: best wall-clock time of the runs, with the 1-minute load average '
             'of the shared machine at that moment. Target: at most twice the bound of '
             '3 vertices per obstacle group + 3; the ratio to the sharper lower bound '
             "(tangent walks, discs, the inclusion's link bound) beside it.", '',
             '| map | inclusion | margin | vertices (inclusion + exclusions) | lower bound '
             '| ratio | 3 per group + 3 | ratio | given up | conversion (load) '
             f'| upload + verify | default budget ({DEFAULT_MAX_VERTICES}) |',
             '|---|---|---|---|---|---|---|---|---|---|---|---|']
    for row in rows:
        lines.append(_row_line(row))
    lines += ['', '| depot: inflation | margin | free_space vertices | lower bound '
              '| 3 per group + 3 | given up |', '|---|---|---|---|---|---|']
    for row in scan:
        lines.append(f'| {row["inflation_m"]:g} m | {row["margin_m"]:g} m | {row["vertices"]} | '
                     f'{row["lower_bound"]} | {row["group_bound"]} | '
                     f'{row["given_up_percent"]} % |')
    lines.append('')
    for figure in figures:
        lines += [f'![{figure.stem}]({os.path.relpath(figure, path.parent)})', '']
    path.write_text('\n'.join(lines))


def _row_line(row: dict[str, Any]) -> str:
    up = f'{row["upload_total_s"]:.2f} s' if 'upload_total_s' in row else '-'
    verdict = row['default_budget'].split(' more than')[0].split(' (inclusion')[0]
    return (f'| {row["map"]} | {row["inclusion"]} | {row["margin_m"]:g} m | '
            f'{row["vertices"]} ({row["inclusion_vertices"]} + {row["exclusions"]} polygons) '
            f'| {row["lower_bound"]} | {row["ratio_to_lower_bound"]} | {row["group_bound"]} | '
            f'{row["ratio_to_group_bound"]} | '
            f'{row["area_given_up_m2"]:.2f} m2 ({row["given_up_percent"]} %) | '
            f'{row["conversion_s"]:.2f} s ({row["load_average"]:g}) | {up} | {verdict} |')


def main(argv: list[str] | None = None) -> int:
    """Run the fence bench; print the tables, write fence.json, the report and the PNGs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--runs', type=int, default=3, help='conversions per map (best of)')
    parser.add_argument('--quick', action='store_true',
                        help='skip the 4000 x 4000 grid and the depot scan')
    parser.add_argument('--maps', type=Path, nargs='+', default=[], metavar='YAML',
                        help='also fence these Nav2 maps (free_space from the largest free '
                             'component, default margin), e.g. maps held out of the repo')
    parser.add_argument('--connection', default=None, metavar='URL',
                        help='upload to this vehicle instead of the harness FenceVehicle')
    parser.add_argument('--out', type=Path, default=ROOT / 'docs' / 'results' / 'bench',
                        help='directory for fence.json (default docs/results/bench/)')
    parser.add_argument('--report', type=Path, default=ROOT / 'docs' / 'results' / 'fence.md',
                        help='markdown report; its PNGs go in a fence_figures/ directory '
                             'beside it (default docs/results/fence.md)')
    args = parser.parse_args(argv)
    figures_dir = args.report.parent / 'fence_figures'
    figures_dir.mkdir(parents=True, exist_ok=True)
    rows, figures = [], []
    cases = [(ROOT / 'maps' / name, start) for name, start in STARTS.items()] + \
        [(path, None) for path in args.maps]
    with contextlib.ExitStack() as stack:
        if args.connection is None:
            vehicle = stack.enter_context(FenceVehicle(capacity=UNLIMITED))
            link, uploaded_to = LinkConfig(vehicle.connection), 'harness FenceVehicle'
        else:
            link, uploaded_to = LinkConfig(args.connection), args.connection
        for path, start in cases:
            print(f'fencing {path.name} ...', file=sys.stderr, flush=True)
            grid = mapfile.load_grid(path, inflation_radius=INFLATION)
            ways = [(None, INCLUSIONS[0])]
            if start is not None:
                ways += [(None, INCLUSIONS[1]), (INFLATION - GUARD, INCLUSIONS[0]),
                         (INFLATION - GUARD, INCLUSIONS[1])]
            for margin, inclusion in ways:
                row, fence = measure(path.name, grid, start, inclusion, margin, args.runs)
                rows.append(row)
                if margin is None and inclusion == INCLUSIONS[0]:
                    upload(row, fence, link)
                    figures.append(plot(path.name, grid, fence, figures_dir))
        if not args.quick:
            print('fencing the synthetic 4000 x 4000 grid ...', file=sys.stderr, flush=True)
            grid = synthetic()
            start = tuple(grid.nearest_free((1.0, 1.0), 1.0))
            rows.append(measure('synthetic 4000 x 4000', grid, start, INCLUSIONS[0], None,
                                1)[0])
    scan = [] if args.quick else depot_scan()
    print('\n'.join(_row_line(row) for row in rows))
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / 'fence.json'
    path.write_text(json.dumps({'inflation_m': INFLATION, 'guard_m': GUARD,
                                'uploaded_to': uploaded_to, 'rows': rows,
                                'depot_scan': scan}, indent=2) + '\n')
    report(rows, scan, figures, args.report)
    print(f'wrote {path}, {args.report} and {len(figures)} PNGs', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
