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
Mission upload + verify time against the MAVSDK autopilot, over loopback and a lossy link.

The issue's targets: a 200-waypoint mission uploads and verifies over loopback in under
1 s; with 20 % loss each way (tools/lossy_relay.py, seeded, 2 % of datagrams reordered)
the time is reported, aiming under 30 s. The autopilot is MAVSDK 4.1 in its own process
(tools/mavsdk_autopilot.py). During an upload the *vehicle* re-requests what it did not
get, so on a lossy link the time is set mostly by the vehicle's re-request timeout: the
lossy cases run with MAVSDK's default (0.5 s) and with the MAVLink spec's recommended
item timeout (0.25 s, set through MAVSDK's C API).

Every run checks what the autopilot received against what was sent; a run counts as
'silently wrong' if the bridge reported success and the received mission differs (must
be 0). Prints a table and writes ``<out>/mission.json``.
"""

from __future__ import annotations

import argparse
import importlib
import json
from pathlib import Path
import statistics
import sys
import time
from typing import Any

from igwo_planner.mission import items as mission_items
from igwo_planner.mission.items import GeoOrigin, MissionConfig, MissionItem
from igwo_planner.mission.protocol import LinkConfig, MissionError
from igwo_planner.mission.upload import upload
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)
LOOPBACK_TARGET_S = 1.0
LOSSY_TARGET_S = 30.0


sys.path.insert(0, str(ROOT / 'tools'))  # tools/ is a folder of scripts, not a package
autopilot_tool = importlib.import_module('mavsdk_autopilot')
relay_tool = importlib.import_module('lossy_relay')


def mission(waypoints: int, seed: int = 0) -> list[MissionItem]:
    """Return a mission of ``waypoints`` NAV_WAYPOINTs on a random walk (no simplification)."""
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.uniform(-20.0, 20.0, (waypoints, 2)), axis=0)
    return mission_items.path_to_items(path, MissionConfig(ORIGIN, simplify=False))


def run_once(items: list[MissionItem], loss: float, seed: int,
             transfer_timeout: float | None, latency: float = 0.0,
             adaptive: bool = True) -> dict[str, Any]:
    """Upload + verify once against a fresh autopilot; return the figures of the run."""
    record: dict[str, Any] = {'loss': loss, 'seed': seed, 'latency_s': latency,
                              'vehicle_timeout_s': transfer_timeout, 'adaptive': adaptive}
    autopilot = autopilot_tool.AutopilotProcess(transfer_timeout=transfer_timeout)
    relay = None
    try:
        autopilot.start()
        connection = autopilot.connection
        if loss > 0 or latency > 0:
            relay = relay_tool.LossyRelay(('127.0.0.1', autopilot.port), loss,
                                          reorder=0.02 if loss > 0 else 0.0,
                                          latency=latency, seed=seed).start()
            connection = f'udpout:127.0.0.1:{relay.port}'
        started = time.monotonic()
        try:
            result = upload(items, LinkConfig(connection, adaptive_timeouts=adaptive))
        except MissionError as exc:  # its time includes the wait for the heartbeat
            record.update(ok=False, error=str(exc), time_s=time.monotonic() - started)
            return record
        record.update(ok=True, time_s=result.time_s, upload_s=result.upload_s,
                      verify_s=result.verify_s, attempts=result.attempts,
                      resends=result.resends, ack_lost=result.ack_lost,
                      rtt_ms=result.rtt_ms)
        received = [m for m in autopilot.missions() if m['result'] == 'SUCCESS']
        got = [MissionItem.from_dict(i) for i in received[-1]['items']] if received else []
        record['silently_wrong'] = bool(mission_items.compare_missions(items, got))
        if relay is not None:
            record['relay'] = relay.stats()
        return record
    finally:
        if relay is not None:
            relay.stop()
        autopilot.stop()


def summarize(name: str, runs: list[dict[str, Any]], target: float | None) -> dict[str, Any]:
    """Return median/min/max over the successful runs and the failure counts."""
    times = [r['time_s'] for r in runs if r['ok']]
    summary: dict[str, Any] = {
        'case': name, 'runs': len(runs), 'accepted_and_verified': len(times),
        'failed_with_error': sum(not r['ok'] for r in runs),
        'silently_wrong': sum(bool(r.get('silently_wrong')) for r in runs),
        'median_s': statistics.median(times) if times else None,
        'min_s': min(times) if times else None, 'max_s': max(times) if times else None,
        'median_upload_s': statistics.median(r['upload_s'] for r in runs if r['ok'])
        if times else None,
        'median_verify_s': statistics.median(r['verify_s'] for r in runs if r['ok'])
        if times else None,
        'restarts': sum(r.get('attempts', 1) - 1 for r in runs if r['ok']),
        'target_s': target,
    }
    if target is not None and times:
        summary['meets_target'] = summary['median_s'] < target
    return summary


def main(argv: list[str] | None = None) -> int:
    """Run the cases, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--waypoints', type=int, default=200, help='mission size (200)')
    parser.add_argument('--loopback-runs', type=int, default=10,
                        help='runs over plain loopback (default 10)')
    parser.add_argument('--lossy-runs', type=int, default=3,
                        help='runs (seeds) per lossy case (default 3)')
    parser.add_argument('--loss', type=float, default=0.2,
                        help='fraction dropped each way in the lossy cases (default 0.2)')
    parser.add_argument('--quick', action='store_true',
                        help='1 loopback run and 1 run per lossy case (a smoke test)')
    parser.add_argument('--out', type=Path, default=ROOT / 'results',
                        help='directory for mission.json (default: results)')
    args = parser.parse_args(argv)
    if args.quick:
        args.loopback_runs, args.lossy_runs = 1, 1
    items = mission(args.waypoints)
    cases: list[tuple[str, dict[str, Any], int, float | None]] = [
        ('loopback', {'loss': 0.0, 'transfer_timeout': None}, args.loopback_runs,
         LOOPBACK_TARGET_S),
        (f'{args.loss:.0%} loss, vehicle timeout 0.5 s (MAVSDK default)',
         {'loss': args.loss, 'transfer_timeout': None}, args.lossy_runs, LOSSY_TARGET_S),
        (f'{args.loss:.0%} loss, vehicle timeout 0.25 s (MAVLink spec)',
         {'loss': args.loss, 'transfer_timeout': 0.25}, args.lossy_runs, LOSSY_TARGET_S),
        (f'{args.loss:.0%} loss, vehicle 0.25 s, bridge fixed timeouts',
         {'loss': args.loss, 'transfer_timeout': 0.25, 'adaptive': False},
         max(1, min(2, args.lossy_runs)), None),
    ]
    summaries, all_runs = [], []
    for name, options, runs, target in cases:
        records = []
        for seed in range(runs):
            record = run_once(items, seed=seed, **options)
            record['case'] = name
            records.append(record)
            state = f"{record['time_s']:.2f} s" if record['ok'] else f"FAILED: {record['error']}"
            print(f'  {name} seed {seed}: {state}', flush=True)
        summaries.append(summarize(name, records, target))
        all_runs += records
    print(f'\n{len(items)}-item mission, upload + verify against MAVSDK 4.1 '
          f'(median [min-max] s; accepted+verified / failed / silently wrong)')
    for s in summaries:
        if s['median_s'] is None:
            figures = 'no successful run'
        else:
            figures = (f"{s['median_s']:.3f} [{s['min_s']:.3f}-{s['max_s']:.3f}] "
                       f"(upload {s['median_upload_s']:.2f}, verify {s['median_verify_s']:.2f})")
        target = '' if s['target_s'] is None else (
            f"  target < {s['target_s']:g} s: {'yes' if s.get('meets_target') else 'NO'}")
        print(f"  {s['case']:<50} {figures}  {s['accepted_and_verified']}/"
              f"{s['failed_with_error']}/{s['silently_wrong']}, {s['restarts']} restarts"
              f'{target}')
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / 'mission.json'
    path.write_text(json.dumps({'waypoints': len(items), 'summaries': summaries,
                                'runs': all_runs}, indent=2) + '\n')
    print(f'wrote {path}')
    return 0 if all(s['silently_wrong'] == 0 for s in summaries) else 1


if __name__ == '__main__':
    sys.exit(main())
