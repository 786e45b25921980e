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
Fault matrix of mission uploads: MAVSDK autopilot behind the lossy relay.

For each cell (datagram loss each way x added latency each way) the same number of
missions is uploaded through tools/lossy_relay.py to a MAVSDK 4.x autopilot process
(tools/mavsdk_autopilot.py), each on a fresh connection by the mission front door
(:func:`igwo_planner.mission.upload.upload`) with the default link settings (the spec's
timeouts and retries, adaptive timeouts, verify on), as the bridge node and the CLI do.
Every upload ends in one of:

- ``verified``: the client reported it accepted and read back identical, and the mission
  MAVSDK itself reports having received is the one sent;
- ``failed``: a MissionError with a one-line message (the message is kept);
- ``silently_wrong``: the client reported success but MAVSDK holds something else (or
  nothing) - must be 0;
- ``crashed``: any other exception - must be 0.

Each mission is different (seeded), so a mission left from an earlier upload cannot pass
for the current one. After a failed upload the next one starts at once, as a user retrying
would (MAVSDK may still be inside its own abandoned transfer).

Prints a table, writes ``<out>/mission_faults.json`` and, with ``--report``, the
``mission_faults`` section of a Markdown report (docs/results/reliability.md).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
from pathlib import Path
import sys
import time
from types import ModuleType
from typing import Any

from igwo_planner.mission import items as mission_items
from igwo_planner.mission.items import GeoOrigin, MissionConfig, MissionItem
from igwo_planner.mission.protocol import LinkConfig, MissionError
from igwo_planner.mission.upload import upload
import numpy as np
from reliability_report import rerender, write_report
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)


def load_tool(name: str) -> ModuleType:
    """Import tools/NAME.py (tools/ is not a package) once, as module NAME."""
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / 'tools' / f'{name}.py')
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def mission(waypoints: int, seed: int) -> list[MissionItem]:
    """Return a seeded random mission: takeoff, `waypoints` waypoints, RTL."""
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.uniform(-25.0, 25.0, (waypoints, 2)), axis=0)
    config = MissionConfig(ORIGIN, simplify=False, takeoff=True, end='rtl')
    return mission_items.path_to_items(path, config)


def upload_once(autopilot: Any, connection: str, items: list[MissionItem],
                link_options: dict[str, Any]) -> dict[str, Any]:
    """Upload once with a fresh client; classify the outcome against what MAVSDK holds."""
    began = time.monotonic()
    seen = len(autopilot.missions())
    outcome: dict[str, Any] = {}
    try:
        result = upload(items, LinkConfig(connection, **link_options))
    except MissionError as exc:
        message = str(exc)
        outcome = {'outcome': 'failed', 'error': type(exc).__name__, 'message': message,
                   'one_line': bool(message) and '\n' not in message}
    except Exception as exc:  # classified as 'crashed'; never expected
        outcome = {'outcome': 'crashed', 'error': type(exc).__name__, 'message': repr(exc)}
    else:
        # What MAVSDK says it received, newest complete mission since this upload began.
        deadline = time.monotonic() + 3.0
        received = None
        while time.monotonic() < deadline:
            fresh = [m for m in autopilot.missions()[seen:] if m.get('result') == 'SUCCESS']
            if fresh:
                received = [MissionItem.from_dict(i) for i in fresh[-1]['items']]
                if not mission_items.compare_missions(items, received):
                    break
            time.sleep(0.02)
        same = received is not None and not mission_items.compare_missions(items, received)
        outcome = {'outcome': 'verified' if result.verified and same else 'silently_wrong',
                   'attempts': result.attempts, 'resends': result.resends,
                   'ack_lost': result.ack_lost, 'rtt_ms': result.rtt_ms}
        if not same:
            outcome['message'] = ('MAVSDK holds nothing new' if received is None else
                                  '; '.join(mission_items.compare_missions(items, received)[:3]))
    outcome['time_s'] = time.monotonic() - began
    return outcome


def run_cell(args: argparse.Namespace, loss: float, latency: float,
             cell_index: int, bar: Any) -> dict[str, Any]:
    """Run args.uploads uploads through one relay configuration; return the cell's figures."""
    lossy_relay = load_tool('lossy_relay')
    autopilot_tool = load_tool('mavsdk_autopilot')
    log = args.out / f'mission_faults_autopilot_{cell_index}.log'
    autopilot = autopilot_tool.AutopilotProcess(log_path=log).start()
    outcomes = []
    try:
        relay = lossy_relay.LossyRelay(('127.0.0.1', autopilot.port), loss, latency=latency,
                                       reorder=args.reorder, seed=args.seed + cell_index)
        with relay:
            connection = f'udpout:127.0.0.1:{relay.port}'
            for k in range(args.uploads):
                items = mission(args.waypoints, seed=args.seed * 1000 + cell_index * 100 + k)
                outcomes.append(upload_once(autopilot, connection, items,
                                            {'heartbeat_timeout': args.heartbeat_timeout}))
                bar.update(1)
            stats = relay.stats()
    finally:
        autopilot.stop()
    times = [o['time_s'] for o in outcomes if o['outcome'] == 'verified']
    count = {k: sum(1 for o in outcomes if o['outcome'] == k)
             for k in ('verified', 'failed', 'silently_wrong', 'crashed')}
    return {
        'loss': loss, 'latency_s': latency, 'uploads': len(outcomes), **count,
        'failed_with_clear_error': sum(1 for o in outcomes if o['outcome'] == 'failed'
                                       and o.get('one_line')),
        'items': len(mission(args.waypoints, 0)),
        'time_median_s': float(np.median(times)) if times else math.nan,
        'time_max_s': max(times, default=math.nan),
        'attempts_max': max((o.get('attempts', 0) for o in outcomes), default=0),
        'errors': sorted({f"{o['error']}: {o['message'][:160]}" for o in outcomes
                          if o['outcome'] in ('failed', 'crashed')}),
        'relay': stats,
        'outcomes': outcomes,
    }


def print_table(cells: list[dict[str, Any]]) -> None:
    print(f"{'loss':>5} {'latency':>8} {'tried':>6} {'verified':>9} {'failed':>7} "
          f"{'clear':>6} {'wrong':>6} {'crash':>6} {'median s':>9} {'max s':>7}")
    for c in cells:
        print(f"{c['loss']:>5.0%} {c['latency_s'] * 1e3:>6.0f}ms {c['uploads']:>6} "
              f"{c['verified']:>9} {c['failed']:>7} {c['failed_with_clear_error']:>6} "
              f"{c['silently_wrong']:>6} {c['crashed']:>6} {c['time_median_s']:>9.2f} "
              f"{c['time_max_s']:>7.2f}")
        for error in c['errors']:
            print(f'      {error}')


def report_section(result: dict[str, Any]) -> str:
    """Return the Markdown of the mission_faults section."""
    lines = ['## Mission uploads under link faults (bench/mission_faults.py)', '',
             f"{result['uploads_per_cell']} uploads per cell of a {result['items']}-item "
             'mission (takeoff, waypoints, RTL) to the MAVSDK 4.1 autopilot through the '
             'lossy UDP relay (loss applies to each direction), a fresh client each time '
             'with the default link settings (verify on).', '',
             '| loss each way | added latency each way | attempted | accepted + verified | '
             'failed, clear error | silently wrong | median / max time (verified) |',
             '|---|---|---|---|---|---|---|']
    for c in result['cells']:
        lines.append(
            f"| {c['loss']:.0%} | {c['latency_s'] * 1e3:.0f} ms | {c['uploads']} | "
            f"{c['verified']} | {c['failed_with_clear_error']} of {c['failed']} | "
            f"{c['silently_wrong'] + c['crashed']} | " + (
                f"{c['time_median_s']:.2f} / {c['time_max_s']:.2f} s |"
                if c['verified'] else '- |'))
    errors = sorted({e for c in result['cells'] for e in c['errors']})
    if errors:
        lines += ['', 'Errors seen:', ''] + [f'- `{e}`' for e in errors]
    lines += ['', f"Generated by `bench/mission_faults.py` on {result['date']}.", '']
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """Parse the flags, run the matrix, print and write the JSON (and the report)."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--loss', type=float, nargs='+', default=[0.0, 0.1, 0.2, 0.4],
                        help='datagram loss fractions each way (default: 0 0.1 0.2 0.4)')
    parser.add_argument('--latency', type=float, nargs='+', default=[0.0, 0.2],
                        help='added latency each way in seconds (default: 0 0.2)')
    parser.add_argument('--uploads', type=int, default=5,
                        help='uploads per cell (default: 5; a cell at 40 %% loss and 200 ms '
                             'takes about a minute per upload)')
    parser.add_argument('--waypoints', type=int, default=20,
                        help='waypoints per mission, plus takeoff and RTL (default: 20)')
    parser.add_argument('--reorder', type=float, default=0.02,
                        help='fraction of datagrams held back 20 ms (default: 0.02)')
    parser.add_argument('--heartbeat-timeout', type=float, default=5.0,
                        help="client's heartbeat timeout in seconds (default: 5)")
    parser.add_argument('--seed', type=int, default=1, help='relay and mission seed')
    parser.add_argument('--out', type=Path, default=ROOT / 'results',
                        help='directory for mission_faults.json and autopilot logs')
    parser.add_argument('--report', type=Path, default=None,
                        help='also write the mission_faults section of this Markdown file '
                             '(e.g. docs/results/reliability.md)')
    parser.add_argument('--from-json', type=Path, default=None,
                        help='do not measure: rewrite the --report section from this '
                             'mission_faults.json of an earlier run')
    args = parser.parse_args(argv)
    if args.from_json is not None:
        return rerender(args.from_json, args.report, 'mission_faults', report_section)
    if args.uploads < 1 or any(not 0.0 <= x <= 1.0 for x in args.loss) or any(
            x < 0 for x in args.latency):
        print('mission_faults: --uploads >= 1, --loss in [0, 1], --latency >= 0',
              file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    grid = [(loss, latency) for latency in args.latency for loss in args.loss]
    cells = []
    with tqdm(total=len(grid) * args.uploads, desc='uploads', file=sys.stderr) as bar:
        for index, (loss, latency) in enumerate(grid):
            bar.set_postfix_str(f'loss {loss:.0%}, latency {latency * 1e3:.0f} ms')
            cells.append(run_cell(args, loss, latency, index, bar))
    print_table(cells)
    result = {'benchmark': 'mission_faults', 'uploads_per_cell': args.uploads,
              'items': cells[0]['items'], 'waypoints': args.waypoints,
              'reorder': args.reorder, 'cells': cells, 'cpu_count': os.cpu_count(),
              'date': time.strftime('%Y-%m-%d %H:%M'),
              'silently_wrong_total': sum(c['silently_wrong'] for c in cells),
              'crashed_total': sum(c['crashed'] for c in cells),
              'note': 'timings are noisy on a shared machine; rerun on an idle one'}
    result['pass'] = result['silently_wrong_total'] == 0 and result['crashed_total'] == 0 \
        and all(c['failed'] == c['failed_with_clear_error'] for c in cells)
    (args.out / 'mission_faults.json').write_text(json.dumps(result, indent=2) + '\n')
    print(f"wrote {args.out / 'mission_faults.json'}")
    if args.report is not None:
        write_report(args.report, 'mission_faults', report_section(result))
    return 0 if result['pass'] else 1


if __name__ == '__main__':
    sys.exit(main())
