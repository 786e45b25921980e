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
Geofence figures: vertex count, lower bound, free area given up, conversion and upload time.

Maps: ``maps/depot.yaml``, ``maps/tb3_sandbox.yaml`` and ``maps/demo.yaml`` at 0.2 m
inflation (the issue's case), each fenced with both inclusion kinds (``free_space`` from a
fixed start per map, and ``extent``) at the default margin (half the inflation) and at the
largest one (inflation - guard); and a synthetic 4000 x 4000 grid (0.05 m cells, ~3000 blob
obstacles) for the conversion time on a large map (``--quick`` skips it). Each fence is
built with an unlimited budget to show what it needs, beside :func:`lower_bound` (no fence
within that margin has fewer vertices) and the default budget's verdict (64). Depot is then
scanned over inflation radii: at which margin would a fence of 64 exist, and do we build it.
Conversion time is the best of ``--runs`` (wall clock).

The default-margin free_space fence of each Nav2 map is uploaded and read back (mission
type FENCE) to the harness's pymavlink FenceVehicle in a thread on loopback (room for any
size), or to ``--connection URL`` (a vehicle that stores fences; MAVSDK's MissionRawServer
does not, PX4 SITL and ArduPilot SITL do). Prints tables and writes ``<out>/fence.json``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
from pathlib import Path
import sys
import time
from typing import Any

from igwo_planner import mapfile
from igwo_planner.fence import (
    build_fence, DEFAULT_MAX_VERTICES, FenceError, GUARD, INCLUSIONS, lower_bound)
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


def measure(name: str, grid: Grid, start: tuple[float, float], inclusion: str,
            margin: float | None, runs: int) -> dict[str, Any]:
    """Fence one grid one way: figures and the default-budget verdict."""
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        fence = build_fence(grid, margin, UNLIMITED, inclusion=inclusion, start=start)
        times.append(time.perf_counter() - started)
    row: dict[str, Any] = {
        'map': name, 'cells': int(grid.occupied.size), 'inclusion': inclusion,
        'start': list(start), 'margin_m': round(fence.margin, 4),
        'vertices': fence.vertex_count, 'inclusion_vertices': len(fence.inclusion),
        'exclusions': len(fence.exclusions),
        'largest_exclusions': sorted((len(p) for p in fence.exclusions), reverse=True)[:10],
        'lower_bound': fence.lower_bound,
        'area_given_up_m2': round(fence.area_given_up, 3),
        'free_area_m2': round(fence.free_area, 3),
        'given_up_percent': round(100.0 * fence.area_given_up / fence.free_area, 2),
        'conversion_s': round(min(times), 3)}
    try:
        build_fence(grid, margin, inclusion=inclusion, start=start)
        row['default_budget'] = f'fits {DEFAULT_MAX_VERTICES}'
    except FenceError as exc:
        row['default_budget'] = str(exc)
    return row


def upload(row: dict[str, Any], grid: Grid, link: LinkConfig) -> None:
    """Upload the row's fence to ``link`` and read it back; add the times to the row."""
    fence = build_fence(grid, row['margin_m'], UNLIMITED, inclusion=row['inclusion'],
                        start=tuple(row['start']))
    result = upload_fence(fence_to_polygons(fence, ORIGIN), link)
    row.update(upload_s=round(result.upload_s, 3), verify_s=round(result.verify_s, 3),
               upload_total_s=round(result.time_s, 3), upload_message=result.message)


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
                         'given_up_percent': round(
                             100.0 * fence.area_given_up / fence.free_area, 2)})
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run the fence bench; print the tables and write fence.json."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--runs', type=int, default=3, help='conversions per map (best of)')
    parser.add_argument('--quick', action='store_true', help='skip the 4000 x 4000 grid')
    parser.add_argument('--connection', default=None, metavar='URL',
                        help='upload to this vehicle instead of the harness FenceVehicle')
    parser.add_argument('--out', type=Path, default=ROOT / 'results',
                        help='directory for fence.json (default results/)')
    args = parser.parse_args(argv)
    rows = []
    with contextlib.ExitStack() as stack:
        if args.connection is None:
            vehicle = stack.enter_context(FenceVehicle(capacity=UNLIMITED))
            link, uploaded_to = LinkConfig(vehicle.connection), 'harness FenceVehicle'
        else:
            link, uploaded_to = LinkConfig(args.connection), args.connection
        for name, start in STARTS.items():
            grid = mapfile.load_grid(ROOT / 'maps' / name, inflation_radius=INFLATION)
            for margin in (None, INFLATION - GUARD):
                for inclusion in INCLUSIONS:
                    rows.append(measure(name, grid, start, inclusion, margin, args.runs))
                    if margin is None and inclusion == INCLUSIONS[0] and name != 'demo.yaml':
                        upload(rows[-1], grid, link)
    if not args.quick:
        grid = synthetic()
        start = tuple(grid.nearest_free((1.0, 1.0), 1.0))
        for inclusion in INCLUSIONS:
            rows.append(measure('synthetic 4000 x 4000', grid, start, inclusion, None, 1))
    scan = depot_scan()
    print(f'| map | inclusion | margin | vertices (inclusion + exclusions) | lower bound | '
          f'free area given up | conversion | upload + verify | default budget '
          f'({DEFAULT_MAX_VERTICES}) |')
    print('|---|---|---|---|---|---|---|---|---|')
    for row in rows:
        up = f'{row["upload_total_s"]:.2f} s' if 'upload_total_s' in row else '-'
        verdict = row['default_budget'].split(' more than')[0].split(' (inclusion')[0]
        print(f'| {row["map"]} | {row["inclusion"]} | {row["margin_m"]:g} m | '
              f'{row["vertices"]} ({row["inclusion_vertices"]} + {row["exclusions"]} '
              f'polygons) | {row["lower_bound"]} | {row["area_given_up_m2"]:.2f} m2 '
              f'({row["given_up_percent"]} %) | {row["conversion_s"]:.2f} s | {up} | '
              f'{verdict} |')
    print('\n| depot: inflation | margin | free_space vertices | lower bound | given up |')
    print('|---|---|---|---|---|')
    for row in scan:
        print(f'| {row["inflation_m"]:g} m | {row["margin_m"]:g} m | {row["vertices"]} | '
              f'{row["lower_bound"]} | {row["given_up_percent"]} % |')
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / 'fence.json'
    path.write_text(json.dumps({'inflation_m': INFLATION, 'guard_m': GUARD,
                                'uploaded_to': uploaded_to, 'rows': rows,
                                'depot_scan': scan}, indent=2) + '\n')
    print(f'wrote {path}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
