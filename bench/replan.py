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
How fast the closed loop reacts to a map change: replacement mission, and pause.

On the demo map, with the real planner and mission_bridge (the held-out judge's bridge
parameters) and the harness's flying vehicle (3 m/s, GLOBAL_POSITION_INT at 10 Hz, in
this process), each trial sends a goal with no start (planned from the vehicle's TF),
lets the vehicle fly 1 s of it, then publishes a map change and times, on the vehicle's
side (each trial ends at the goal, where the next one starts, once the vehicle's TF has
it there: see :func:`_fly`):

- *replace*: a 1 m block dropped on the route 3 m ahead -> the MISSION_SET_CURRENT the
  bridge sends once the replacement mission is uploaded and read back identical (the
  vehicle receives it only after the verification). Target p90 <= 1 s on loopback,
  <= 3 s at 20 % loss each way (testing.lossy_relay, seeded).
- *pause*: a closed wall around the goal -> the vehicle's pause (DO_PAUSE_CONTINUE 0).
  Target p90 <= 0.5 s. The wall is then opened and the resume timed too.

The clocks are the same (the vehicle runs in this process): the time of publishing the
map to the time the vehicle's socket received the message. Prints each trial, a table,
writes ``<out>/replan.json``, and with ``--report`` a markdown table and a PNG (CDF of
each case).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Any

from igwo_planner.ros import convert
from igwo_planner.testing.flying_vehicle import FlightOptions
from igwo_planner.testing.mission_loop import (
    demo_map, distance_along, Loop, map_with_blocks, path_length, point_along, wait_until)
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ENDS = ((1.0, 1.0), (18.0, 3.0))  # the two goals the vehicle flies between
SETTLED_M = 0.05  # a TF this close to the standing vehicle has it where it stands
SETTLE_S = 0.2  # s that TF must have held (4 re-stamps) before a goal is sent
TARGETS = {('replace', 0.0): 1.0, ('replace', 0.2): 3.0, ('pause', 0.0): 0.5,
           ('pause', 0.2): 0.5}


def _ahead(path: np.ndarray, xy: np.ndarray, distance: float) -> np.ndarray | None:
    """Return the point ``distance`` along ``path`` beyond the vehicle, None past the end."""
    target = distance_along(path, xy) + distance
    return None if target > path_length(path) - 1.5 else point_along(path, target)


def _settled_for(loop: Loop, here: np.ndarray) -> float:
    """Return how long the vehicle's TF has put it where it stands (0 if it does not)."""
    since = None
    for received, transform in reversed(loop.probe.transforms):
        at = transform.transform.translation
        if np.hypot(at.x - here[0], at.y - here[1]) >= SETTLED_M:
            break
        since = received
    return 0.0 if since is None else time.monotonic() - since


def _fly(loop: Loop, goal: tuple[float, float], timeout: float) -> np.ndarray:
    """
    Send a goal with no start once the vehicle's TF has it where it stands.

    Return the goal's plan once the vehicle flies it for 1 s. The planner plans from the
    TF of the bridge's last fix, which lags the vehicle by the positions lost on the way:
    at 20 % loss an arriving vehicle was last heard up to 0.4 s (1.2 m at 3 m/s) short of
    the goal, and a goal sent at once was planned from there. The TF that reached this
    probe may not have reached the planner yet: it must have held for SETTLE_S.
    """
    probe, vehicle = loop.probe, loop.vehicle
    here = np.array([vehicle.x, vehicle.y])
    probe.wait_for(lambda: _settled_for(loop, here) >= SETTLE_S, timeout,
                   'the TF of the vehicle where it stands')
    plans, missions = len(probe.plans), len(vehicle.log.of('mission'))

    def goal_plan() -> list | None:
        # The goal's plan, not a late replacement of the last trial's (also on `plan`).
        for msg in probe.plans[plans:]:
            path = convert.path_to_array(msg)
            if np.hypot(*(path[0] - here)) < 0.5 and np.hypot(*(path[-1] - goal)) < 0.5:
                return path.tolist()
        return None
    probe.send_goal(*goal)
    path = np.array(wait_until(goal_plan, timeout, 'the plan'))
    wait_until(lambda: len(vehicle.log.of('mission')) > missions and (
        vehicle.state == 'flying'), timeout, 'the mission on the vehicle')
    time.sleep(1.0)
    return path


def _received_after(loop: Loop, kind: str, since: float, timeout: float) -> float:
    """Wait for the vehicle to receive a ``kind`` message after ``since``; return when."""
    vehicle = loop.vehicle

    def find() -> float | None:
        with vehicle.lock:
            return next((m._timestamp for m in vehicle.received
                         if m.get_type() == kind and m._timestamp >= since), None)
    return wait_until(find, timeout, kind)


def _event_after(loop: Loop, kind: str, since: float, timeout: float) -> float:
    return wait_until(lambda: next((e['time'] for e in loop.vehicle.log.of(kind)
                                    if e['time'] >= since), None), timeout, kind)


def replace_trial(loop: Loop, goal: tuple[float, float], timeout: float) -> dict[str, Any]:
    """Drop a block 3 m ahead; time map -> verified replacement (its MISSION_SET_CURRENT)."""
    path = _fly(loop, goal, timeout)
    centre = _ahead(path, np.array([loop.vehicle.x, loop.vehicle.y]), 3.0)
    if centre is None:
        return {'ok': False, 'error': 'the route is too short for a block ahead'}
    cx, cy = np.round(centre, 1)
    block = (cx - 0.5, cx + 0.5, cy - 0.5, cy + 0.5)
    started = time.time()
    loop.probe.map_pub.publish(map_with_blocks(demo_map(), [block]))
    try:
        current = _received_after(loop, 'MISSION_SET_CURRENT', started, timeout)
        stored = _event_after(loop, 'mission', started, timeout)
    except AssertionError as exc:
        return {'ok': False, 'error': str(exc)}
    loop.probe.map_pub.publish(demo_map())  # clear it for the next trial
    _event_after(loop, 'done', started, timeout)  # the next trial starts from the far end
    return {'ok': True, 'latency_s': current - started, 'stored_s': stored - started}


def pause_trial(loop: Loop, goal: tuple[float, float], timeout: float) -> dict[str, Any]:
    """Wall the goal in; time map -> pause, then open it and time map -> resume."""
    _fly(loop, goal, timeout)
    gx, gy = goal
    walls = [(gx - 1.5, gx + 1.5, gy - 1.5, gy - 1.2), (gx - 1.5, gx + 1.5, gy + 1.2, gy + 1.5),
             (gx - 1.5, gx - 1.2, gy - 1.5, gy + 1.5), (gx + 1.2, gx + 1.5, gy - 1.5, gy + 1.5)]
    started = time.time()
    loop.probe.map_pub.publish(map_with_blocks(demo_map(), walls))
    try:
        paused = _event_after(loop, 'paused', started, timeout)
        opened = time.time()
        loop.probe.map_pub.publish(demo_map())
        resumed = _event_after(loop, 'resumed', opened, timeout)
        _event_after(loop, 'done', opened, timeout)
    except AssertionError as exc:
        loop.probe.map_pub.publish(demo_map())
        return {'ok': False, 'error': str(exc)}
    return {'ok': True, 'latency_s': paused - started, 'resume_s': resumed - opened}


KINDS = ('replace', 'pause')
TRIALS = {'replace': replace_trial, 'pause': pause_trial}


def run_case(loss: float, trials: int, timeout: float, log_dir: Path, seed: int = 1,
             kinds: tuple[str, ...] = KINDS) -> list[dict[str, Any]]:
    """Run ``trials`` trials of each of ``kinds`` on one loop at ``loss`` (relay ``seed``)."""
    flight = FlightOptions(start=ENDS[0], speed=3.0, position_rate=10.0,
                           acceptance_radius=0.1)
    records = []
    with Loop(dict(os.environ), log_dir, flight=flight, loss=loss, seed=seed) as loop:
        loop.probe.map_pub.publish(demo_map())
        loop.probe.status('vehicle', lambda v: v['x'] != '', 30.0)
        end = 1
        for kind in kinds:
            trial = TRIALS[kind]
            for index in range(trials):
                try:
                    record = trial(loop, ENDS[end], timeout)
                except AssertionError as exc:  # the goal's own plan or upload did not come
                    record = {'ok': False, 'error': str(exc)}
                end = 1 - end
                record.update(kind=kind, loss=loss, trial=index)
                records.append(record)
                figure = (f"{record['latency_s']:.3f} s" if record['ok'] else
                          f"FAILED at {time.strftime('%H:%M:%S')}: {record['error']}")
                print(f'  {loss:.0%} loss {kind} {index + 1}/{trials}: {figure}', flush=True)
    return records


def summarize(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Return the p50/p90/max of each (kind, loss) and whether it meets its target."""
    summaries = []
    for (kind, loss), target in TARGETS.items():
        runs = [r for r in records if r['kind'] == kind and r['loss'] == loss]
        if not runs:
            continue
        times = np.array([r['latency_s'] for r in runs if r['ok']])
        summary = {'kind': kind, 'loss': loss, 'trials': len(runs), 'ok': int(times.size),
                   'target_p90_s': target}
        if times.size:
            summary.update(p50_s=float(np.percentile(times, 50)),
                           p90_s=float(np.percentile(times, 90)), max_s=float(times.max()),
                           meets_target=bool(np.percentile(times, 90) <= target
                                             and times.size == len(runs)))
        summaries.append(summary)
    return summaries


def _figures(summary: dict[str, Any]) -> list[str]:
    return [f'{summary[k]:.3f}' if k in summary else '-' for k in ('p50_s', 'p90_s', 'max_s')]


def write_report(path: Path, summaries: list[dict[str, Any]], records: list[dict[str, Any]],
                 load: str) -> None:
    """Write the markdown table and, next to it, the PNG of the latency CDFs."""
    png = path.with_suffix('.png')
    figure = Figure(figsize=(7.0, 4.0))
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    for s in summaries:
        times = np.sort([r['latency_s'] for r in records if r['ok'] and r['kind'] == s['kind']
                         and r['loss'] == s['loss']])
        if times.size:
            axes.step(times, np.arange(1, times.size + 1) / times.size, where='post',
                      label=f"{s['kind']}, {s['loss']:.0%} loss")
    axes.set_xlabel('map change -> vehicle, s')
    axes.set_ylabel('fraction of trials')
    axes.grid(True, alpha=0.3)
    axes.legend()
    figure.tight_layout()
    figure.savefig(png, dpi=110)
    lines = ['# Closed loop: map change -> vehicle', '',
             '`bench/replan.py` on the demo map. Replace: map change -> the MISSION_SET_CURRENT',
             'that follows the verified replacement upload; pause: map change ->',
             'DO_PAUSE_CONTINUE 0 at the vehicle. Machine load (1, 5, 15 min averages at the',
             f'start -> end of each case): {load}.', '',
             'Each trial starts at the end of the last one, its goal sent once the TF of the',
             "vehicle has held where it stands for 0.2 s: the planner plans from the bridge's",
             'last fix, which at 20 % loss lagged an arriving vehicle by up to 0.4 s (1.2 m at',
             '3 m/s), and a goal sent at once was planned from behind the vehicle.', '',
             'At 20 % loss the replace times fall in two groups: an upload whose final',
             'MISSION_ACK was lost (one in five) waits (retries + 1) x item_timeout = 1.5 s',
             'before the read-back shows the vehicle took it, since the harness vehicle, like',
             'MAVSDK, does not answer a repeated last item (PX4 acknowledges it again).', '',
             '| case | loss | trials (ok) | p50 s | p90 s | max s | target p90 | met |',
             '| --- | --- | --- | --- | --- | --- | --- | --- |']
    for s in summaries:
        figures = ' | '.join(_figures(s))
        lines.append(f"| {s['kind']} | {s['loss']:.0%} | {s['trials']} ({s['ok']}) | "
                     f"{figures} | {s['target_p90_s']:g} s | "
                     f"{'yes' if s.get('meets_target') else 'no'} |")
    lines += ['', f'![latency CDFs]({png.name})', '']
    path.write_text('\n'.join(lines))


def _load() -> str:
    """Return the 1, 5 and 15 minute load averages (other work shares the machine)."""
    return ', '.join(f'{v:.1f}' for v in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    """Run both cases, print the table, write the JSON (and the report)."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--trials', type=int, default=20,
                        help='trials of each kind (replace, pause) per case (default 20)')
    parser.add_argument('--loss', type=float, default=0.2,
                        help='fraction dropped each way in the lossy case (default 0.2)')
    parser.add_argument('--timeout', type=float, default=30.0,
                        help='seconds a trial may wait for each step (default 30)')
    parser.add_argument('--quick', action='store_true', help='2 trials per kind and case')
    parser.add_argument('--seed', type=int, default=1,
                        help='seed of the lossy relay (default 1): the same seed drops the '
                             'same datagrams as far as the endpoints send the same ones')
    parser.add_argument('--cases', choices=('both', 'loopback', 'lossy'), default='both',
                        help='run the loopback case, the lossy one, or both (default)')
    parser.add_argument('--kinds', nargs='+', choices=KINDS, default=list(KINDS),
                        help='the kinds of trial to run (default: replace pause)')
    parser.add_argument('--logs', type=Path, default=None,
                        help='keep the node logs in this directory (default: a temporary one)')
    parser.add_argument('--out', type=Path, default=ROOT / 'results' / 'bench',
                        help='directory for replan.json (default: results/bench)')
    parser.add_argument('--report', type=Path, default=None,
                        help='also write this markdown report and a PNG beside it')
    args = parser.parse_args(argv)
    trials = 2 if args.quick else args.trials
    records: list[dict[str, Any]] = []
    loads = []
    with tempfile.TemporaryDirectory(prefix='replan-bench-') as scratch:
        losses = {'both': (0.0, args.loss), 'loopback': (0.0,), 'lossy': (args.loss,)}
        for loss in losses[args.cases]:
            case_dir = (args.logs or Path(scratch)) / f'loss{loss:g}'
            case_dir.mkdir(parents=True, exist_ok=True)
            before = _load()
            records += run_case(loss, trials, args.timeout, case_dir, args.seed,
                                tuple(args.kinds))
            loads.append(f'{loss:.0%} loss {before} -> {_load()}')
    load = '; '.join(loads)
    summaries = summarize(records)
    print(f'\nmap change -> vehicle on the demo map (load {load}; p50 / p90 / max s)')
    for s in summaries:
        figures = ' / '.join(_figures(s))
        print(f"  {s['kind']:<8} {s['loss']:>4.0%} loss  {s['ok']}/{s['trials']} ok  {figures}"
              f"  target p90 <= {s['target_p90_s']:g} s: "
              f"{'yes' if s.get('meets_target') else 'NO'}")
    args.out.mkdir(parents=True, exist_ok=True)
    out = args.out / 'replan.json'
    out.write_text(json.dumps({'load': load, 'summaries': summaries, 'trials': records},
                              indent=2) + '\n')
    print(f'wrote {out}')
    if args.report is not None:
        write_report(args.report, summaries, records, load)
        print(f'wrote {args.report}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
