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
The cost of a costmap update: one 100 x 100 window applied to a 4000 x 4000 map.

What the planner node does with each map_msgs/OccupancyGridUpdate (``<map>_updates``, what
nav2_costmap_2d sends between full maps): :meth:`MapSnapshot.updated` writes the window
into copies of the row blocks it touches, making the new snapshot (plans running on the
old one keep it). The update message is a real one, serialised and deserialised as DDS
delivers it. Target: under 5 ms per update. Also shown, as context and not part of the
target: the worker's later background step for the updated map (joining its blocks and
building its Grid), as for a new full map, before the next plan needs it.

Prints a table and writes ``<out>/costmap_update.json``; ``--plot`` also a histogram PNG.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import time

from igwo_planner.ros import convert
from igwo_planner.ros.map_snapshot import MapSnapshot
from map_msgs.msg import OccupancyGridUpdate
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message

TARGET_MS = 5.0


def main() -> None:
    """Measure and report; see the module docstring."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--size', type=int, default=4000,
                        help='map width and height in cells (default 4000)')
    parser.add_argument('--window', type=int, default=100,
                        help='update window width and height in cells (default 100)')
    parser.add_argument('--updates', type=int, default=200,
                        help='updates applied, each at a random place (default 200)')
    parser.add_argument('--grids', type=int, default=3,
                        help='Grid builds of an updated map timed for context (default 3)')
    parser.add_argument('--out', type=Path, default=Path('results/bench'),
                        help='folder of costmap_update.json (default results/bench)')
    parser.add_argument('--plot', action='store_true',
                        help='also write costmap_update.png, the histogram of update times')
    args = parser.parse_args()

    rng = np.random.default_rng(0)
    size, window = args.size, args.window
    cells = np.where(rng.random(size * size) < 0.05, 100, 0).astype(np.int8)
    map_args = convert.occupancy_grid_args(convert.occupancy_grid_msg(cells, size, size, 0.05))
    options = {'occupied_threshold': 65, 'unknown_is_occupied': True, 'inflation_radius': 0.0}
    snapshot = MapSnapshot(map_args, 'map', None)
    update = OccupancyGridUpdate(width=window, height=window, data=rng.integers(
        0, 101, window * window, dtype=np.int8).tolist())
    wire = serialize_message(update)

    times = []
    for index in range(args.updates):
        msg = deserialize_message(wire, OccupancyGridUpdate)  # as the subscription gets it
        msg.x, msg.y = (int(v) for v in rng.integers(0, size - window + 1, 2))
        began = time.perf_counter()
        snapshot = snapshot.updated(msg.x, msg.y, msg.width, msg.height, msg.data)
        times.append((time.perf_counter() - began) * 1e3)
        if (index + 1) % 50 == 0:
            print(f'  {index + 1} / {args.updates} updates', flush=True)
    grid_s = []
    for _ in range(args.grids):
        began = time.perf_counter()
        snapshot.updated(0, 0, 1, 1, [0]).grid(options)
        grid_s.append(time.perf_counter() - began)

    ms = np.array(times)
    load = os.getloadavg()[0]
    figures = {
        'map_cells': [size, size], 'window_cells': [window, window], 'updates': args.updates,
        'update_ms_median': float(np.median(ms)), 'update_ms_p95': float(np.percentile(ms, 95)),
        'update_ms_max': float(ms.max()), 'target_ms': TARGET_MS,
        'target_met': bool(np.percentile(ms, 95) < TARGET_MS),
        'grid_build_s_median': float(np.median(grid_s)) if grid_s else None,
        'load_average_1min': load,
    }
    print(f'\n{window} x {window} update into a {size} x {size} map, {args.updates} updates '
          f'(load {load:.2f}):')
    print('| figure | value |\n|---|---|')
    print(f"| update, median | {figures['update_ms_median']:.2f} ms |")
    print(f"| update, 95th percentile | {figures['update_ms_p95']:.2f} ms "
          f"(target < {TARGET_MS:g} ms: {'met' if figures['target_met'] else 'MISSED'}) |")
    print(f"| update, max | {figures['update_ms_max']:.2f} ms |")
    if grid_s:
        print('| join + Grid of the updated map (worker, background), median | '
              f"{figures['grid_build_s_median']:.3f} s |")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / 'costmap_update.json').write_text(json.dumps(figures, indent=2) + '\n')
    if args.plot:
        import matplotlib.pyplot as plt
        figure, axes = plt.subplots(figsize=(6, 3.5))
        axes.hist(ms, bins=40)
        axes.axvline(TARGET_MS, color='red', linestyle='--', label=f'target {TARGET_MS:g} ms')
        axes.set_xlabel(f'time to apply a {window} x {window} update to {size} x {size} (ms)')
        axes.set_ylabel('updates')
        axes.legend()
        figure.tight_layout()
        figure.savefig(args.out / 'costmap_update.png', dpi=120)
    print(f"wrote {args.out / 'costmap_update.json'}")


if __name__ == '__main__':
    main()
