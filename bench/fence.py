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
Geofence figures: vertex count, free area given up, conversion time, upload time.

Maps: ``maps/depot.yaml`` and ``maps/tb3_sandbox.yaml`` at 0.2 m inflation (the issue's
case), and a synthetic 4000 x 4000 grid (0.05 m cells, ~3000 blob obstacles) for the
conversion time on a large map. Each map is fenced with an unlimited budget to show what
it needs, then tried against the default budget (64): the one-line refusal is printed when
it misses. Conversion time is the best of ``--runs`` (wall clock).

With ``--connection URL`` the fences are also uploaded to that vehicle as
MAV_MISSION_TYPE_FENCE and read back (the vehicle must store fences; MAVSDK's
MissionRawServer does not, PX4 SITL and ArduPilot SITL do). Prints a table and writes
``<out>/fence.json``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import time
from typing import Any

from igwo_planner import mapfile
from igwo_planner.fence import build_fence, DEFAULT_MAX_VERTICES, FenceError
from igwo_planner.grid import Grid
from igwo_planner.mission.fence_items import fence_to_polygons
from igwo_planner.mission.items import GeoOrigin
from igwo_planner.mission.protocol import LinkConfig
from igwo_planner.mission.upload import upload_fence
import numpy as np
from scipy import ndimage

ROOT = Path(__file__).resolve().parents[1]
ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)
INFLATION = 0.2
UNLIMITED = 10 ** 7


def synthetic(size: int = 4000, seed: int = 0) -> Grid:
    """Return a size x size grid of 0.05 m cells with blob obstacles (~3000 of them)."""
    rng = np.random.default_rng(seed)
    occupied = ndimage.binary_dilation(rng.random((size, size)) < 0.0002, iterations=5)
    return Grid.from_mask(occupied, 0.05, inflation_radius=INFLATION)


def measure(name: str, grid: Grid, runs: int, link: LinkConfig | None) -> dict[str, Any]:
    """Fence one grid: figures, the default-budget verdict, and the upload if asked."""
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        fence = build_fence(grid, max_vertices=UNLIMITED)
        times.append(time.perf_counter() - started)
    row: dict[str, Any] = {
        'map': name, 'cells': int(grid.occupied.size), 'vertices': fence.vertex_count,
        'exclusions': len(fence.exclusions), 'margin_m': fence.margin,
        'area_given_up_m2': round(fence.area_given_up, 3),
        'free_area_m2': round(fence.free_area, 3),
        'given_up_percent': round(100.0 * fence.area_given_up / fence.free_area, 2),
        'conversion_s': round(min(times), 3)}
    try:
        build_fence(grid)
        row['default_budget'] = f'fits {DEFAULT_MAX_VERTICES}'
    except FenceError as exc:
        row['default_budget'] = str(exc)
    if link is not None:
        result = upload_fence(fence_to_polygons(fence, ORIGIN), link)
        row.update(upload_s=round(result.upload_s, 3), verify_s=round(result.verify_s, 3),
                   upload_total_s=round(result.time_s, 3), upload_message=result.message)
    return row


def main(argv: list[str] | None = None) -> int:
    """Run the fence bench; print the table and write fence.json."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--runs', type=int, default=3, help='conversions per map (best of)')
    parser.add_argument('--quick', action='store_true', help='skip the 4000 x 4000 grid')
    parser.add_argument('--connection', default=None, metavar='URL',
                        help='also upload each fence to this vehicle and read it back')
    parser.add_argument('--out', type=Path, default=ROOT / 'results',
                        help='directory for fence.json (default results/)')
    args = parser.parse_args(argv)
    link = None if args.connection is None else LinkConfig(args.connection)
    grids = [(name, mapfile.load_grid(ROOT / 'maps' / name, inflation_radius=INFLATION))
             for name in ('depot.yaml', 'tb3_sandbox.yaml')]
    if not args.quick:
        grids.append(('synthetic 4000 x 4000', synthetic()))
    rows = [measure(name, grid, args.runs if grid.occupied.size < 10 ** 6 else 1,
                    link if grid.occupied.size < 10 ** 6 else None) for name, grid in grids]
    print(f'| map | vertices | exclusions | free area given up | conversion | upload + '
          f'verify | default budget ({DEFAULT_MAX_VERTICES}) |')
    print('|---|---|---|---|---|---|---|')
    for row in rows:
        upload = f'{row["upload_total_s"]:.2f} s' if 'upload_total_s' in row else '-'
        verdict = row['default_budget'].split(';')[0]
        print(f'| {row["map"]} | {row["vertices"]} | {row["exclusions"]} | '
              f'{row["area_given_up_m2"]:.2f} m2 ({row["given_up_percent"]} %) | '
              f'{row["conversion_s"]:.2f} s | {upload} | {verdict} |')
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / 'fence.json'
    path.write_text(json.dumps({'inflation_m': INFLATION, 'rows': rows}, indent=2) + '\n')
    print(f'wrote {path}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
