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
The planner node under load: 50 goals/s for 10 s while the map is republished at 5 Hz.

The planner runs as its own process (the installed ``planner`` entry point, default
parameters) in a fresh DDS domain. This process plays map_server, RViz and a service
client at once:

- ``goal_pose``: a new random reachable goal every 20 ms (``--goal-rate``);
- ``map``: republished every 200 ms (``--map-rate``), either the same map (``same``: what
  map_server or a fixed-rate costmap does) or alternating between two maps that differ by
  one far-away cell (``changing``: every sample is a new map to convert);
- ``make_plan``: called back to back from its own thread, each call timed.

Figures, per phase: make_plan answer times (all must be under 2 s) and empty or colliding
answers; published plans, and among them *stale* ones: plans whose goal had already been
superseded by a newer goal sent more than ``--stale-slack`` s before the plan's stamp
(the node must publish only the newest goal's result); whether the last goal's plan
arrived; the planner's thread count (sampled from /proc at 4 Hz; it must not change
during the load) and its RSS (growth from the end of the warm-up must stay under 50 MB).

Prints the figures, writes ``<out>/node_load.json`` and, with ``--report``, the
``node_load`` section of a Markdown report (docs/results/reliability.md).
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import random
import re
import sys
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from igwo_planner import collision
from igwo_planner.experiments import paper_maps
from igwo_planner.grid import Grid
from igwo_planner.ros import convert
from igwo_planner.ros.planner_node import DIAGNOSTICS_QOS, MAP_QOS, PATH_QOS, POSE_QOS
from igwo_planner.testing.messages import pose
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from igwo_planner.testing.timing import percentile
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
from nav_msgs.srv import GetPlan
import numpy as np
from reliability_report import rerender, write_report
from scipy import ndimage
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
ANSWER_LIMIT_S = 2.0
RSS_LIMIT_MB = 50.0


# ------------------------------------------------------------------ helpers
def proc_status(pid: int) -> tuple[int, float] | None:
    """Return (threads, RSS in MB) of a process from /proc, None once it is gone."""
    try:
        text = Path(f'/proc/{pid}/status').read_text()
    except OSError:
        return None
    threads = int(re.search(r'^Threads:\s+(\d+)', text, re.M).group(1))
    rss_kb = int(re.search(r'^VmRSS:\s+(\d+)', text, re.M).group(1))
    return threads, rss_kb / 1024.0


def map_messages(name: str) -> tuple[list[OccupancyGrid], Grid, tuple[float, float],
                                     list[tuple[float, float]]]:
    """Return the map (and its one-cell variant), its grid, the start and reachable goals."""
    m = paper_maps.paper_map(name)
    occupied = m.occupied.copy()
    height, width = occupied.shape
    data = np.where(occupied, 100, 0).astype(np.int8)
    variant = data.copy()
    # The variant differs in one free corner cell far from start and goal.
    corner = (height - 1, 0) if not occupied[height - 1, 0] else (0, width - 1)
    variant[corner] = 100 if variant[corner] == 0 else 0
    messages = [convert.occupancy_grid_msg(d.reshape(-1), width, height, m.resolution)
                for d in (data, variant)]
    grid = Grid.from_occupancy_grid(**convert.occupancy_grid_args(messages[0]))
    free = ~(grid.blocked | np.asarray(variant.astype(bool)))
    labels, _ = ndimage.label(free, structure=ndimage.generate_binary_structure(2, 1))
    col, row = grid.world_to_cell(np.array(m.start))
    rows, cols = np.nonzero(labels == labels[row, col])
    centres = grid.cell_to_world(np.stack([cols, rows], axis=1))
    goals = [tuple(p) for p in centres if math.dist(p, m.start) > 3.0]
    return messages, grid, tuple(m.start), goals


class Peer(ProbeNode):
    """This process's ROS side: map_server, RViz and a make_plan client in one probe node."""

    def __init__(self) -> None:
        super().__init__('node_load_bench', threads=2)
        self.map_pub = self.node.create_publisher(OccupancyGrid, 'map', MAP_QOS)
        self.goal_pub = self.node.create_publisher(PoseStamped, 'goal_pose', POSE_QOS)
        self.start_pub = self.node.create_publisher(PoseStamped, 'start_pose', POSE_QOS)
        self.client = self.node.create_client(GetPlan, 'make_plan')
        self.lock = threading.Lock()
        self.plans: list[tuple[float, float, np.ndarray]] = []  # (stamp, received, path)
        self.diagnostics: list[dict[str, str]] = []
        self.node.create_subscription(PathMsg, 'plan', self._on_plan, PATH_QOS)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag,
                                      DIAGNOSTICS_QOS)

    def _on_plan(self, msg: PathMsg) -> None:
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        with self.lock:
            self.plans.append((stamp, time.time(), convert.path_to_array(msg)))

    def _on_diag(self, msg: DiagnosticArray) -> None:
        with self.lock:
            for status in msg.status:
                self.diagnostics.append({v.key: v.value for v in status.values})

    def make_plan(self, start: tuple, goal: tuple, timeout: float) -> np.ndarray | None:
        answer = self.call_service(
            self.client, GetPlan.Request(start=pose(*start), goal=pose(*goal)), timeout)
        return None if answer is None else convert.path_to_array(answer.plan)


# ------------------------------------------------------------------ one phase
def run_phase(args: argparse.Namespace, mode: str, env: dict[str, str],
              log_dir: Path) -> dict[str, Any]:
    """Start a planner, load it for args.duration s with the given map mode; return figures."""
    messages, grid, start, goals = map_messages(args.paper_map)
    rng = random.Random(args.seed)
    peer = Peer()
    log = log_dir / f'node_load_{mode}_planner.log'
    process = None
    stop = threading.Event()
    samples: list[tuple[float, int, float]] = []
    sent: list[tuple[float, tuple[float, float], float]] = []  # (wall, goal, monotonic)
    calls: list[tuple[float, float, str]] = []  # (time, answer s, 'ok'|'empty'|'collides'|...)
    try:
        peer.map_pub.publish(messages[0])
        # The paper's 1 m map is planned for a point, as the goals above were drawn.
        process = NodeProcess('planner', {'inflation_radius': 0.0}, env=env, log_path=log)
        deadline = time.monotonic() + args.startup
        while not (peer.goal_pub.get_subscription_count() and peer.client.service_is_ready()
                   and peer.start_pub.get_subscription_count()):
            if not process.alive() or time.monotonic() > deadline:
                raise SystemExit(f'node_load: the planner did not come up (see {log})')
            time.sleep(0.05)
        while (answer := peer.make_plan(start, goals[0], args.startup)) is None or not len(
                answer):
            if time.monotonic() > deadline:
                raise SystemExit('node_load: make_plan never answered with a path')
            time.sleep(0.2)
        peer.start_pub.publish(pose(*start))
        time.sleep(0.3)

        def sampler() -> None:
            while not stop.is_set():
                status = proc_status(process.pid)
                if status is None:
                    return
                samples.append((time.monotonic(), *status))
                stop.wait(0.25)

        def publish_goals(until: float) -> None:
            period = 1.0 / args.goal_rate
            next_at = time.monotonic()
            while not stop.is_set() and time.monotonic() < until:
                goal = rng.choice(goals)
                peer.goal_pub.publish(pose(*goal))
                with peer.lock:
                    sent.append((time.time(), goal, time.monotonic()))
                next_at += period
                time.sleep(max(0.0, next_at - time.monotonic()))

        def publish_maps(until: float) -> None:
            k = 0
            while not stop.is_set() and time.monotonic() < until:
                k += 1
                peer.map_pub.publish(messages[k % 2 if mode == 'changing' else 0])
                stop.wait(1.0 / args.map_rate)

        def call_service(until: float) -> None:
            crng = random.Random(args.seed + 1)
            while not stop.is_set() and time.monotonic() < until:
                goal = crng.choice(goals)
                began = time.monotonic()
                path = peer.make_plan(start, goal, args.call_timeout)
                took = time.monotonic() - began
                if path is None:
                    verdict = 'no answer'
                elif not len(path):
                    verdict = 'empty'
                elif collision.path_collides(grid, path) or not np.allclose(path[-1], goal):
                    verdict = 'wrong'
                else:
                    verdict = 'ok'
                calls.append((began, took, verdict))

        watcher = threading.Thread(target=sampler, daemon=True)
        watcher.start()
        # Warm-up: the same load for args.warmup s (the executor's pool threads, caches and
        # allocator arenas settle), then the measured load.
        warm_end = time.monotonic() + args.warmup
        load_end = warm_end + args.duration
        workers = [threading.Thread(target=f, args=(load_end,), daemon=True)
                   for f in (publish_goals, publish_maps, call_service)]
        for worker in workers:
            worker.start()
        with tqdm(total=round(args.warmup + args.duration), desc=f'load ({mode} map)',
                  unit='s', file=sys.stderr) as bar:
            while time.monotonic() < load_end:
                time.sleep(1.0)
                bar.update(1)
        for worker in workers:
            worker.join(timeout=args.call_timeout + 5.0)
        last_goal = sent[-1][1]
        drain_end = time.monotonic() + args.drain
        while time.monotonic() < drain_end:  # the last goal's plan, and anything stale
            time.sleep(0.1)
        stop.set()
        watcher.join(timeout=2.0)
        alive = process.alive()
    finally:
        stop.set()
        if process is not None:
            process.stop(grace=10.0)
        peer.close()
    return summarize(args, mode, samples, sent, calls, peer.plans, last_goal, warm_end,
                     alive, grid, process.returncode if process else None)


def summarize(args: argparse.Namespace, mode: str, samples: list, sent: list, calls: list,
              plans: list, last_goal: tuple, warm_end: float, alive: bool, grid: Grid,
              exit_code: int | None) -> dict[str, Any]:
    """Turn the raw records of one phase into its figures."""
    measured = [(t, th, rss) for t, th, rss in samples if t >= warm_end]
    baseline = [s for s in samples if s[0] < warm_end][-1:] or measured[:1]
    threads = [th for _, th, _ in measured]
    rss = [r for _, _, r in measured]
    rss_start = baseline[0][2] if baseline else math.nan
    timed = [(took, verdict) for began, took, verdict in calls if began >= warm_end]
    answers = [took for took, verdict in timed if verdict != 'no answer']
    verdicts = {v: sum(1 for _, x in timed if x == v) for v in
                ('ok', 'empty', 'wrong', 'no answer')}
    sent_times = np.array([t for t, _, _ in sent])
    stale, lags = 0, []
    for stamp, _, path in plans:
        # The goal of this plan: the newest sent goal equal to its end, sent before stamp.
        candidates = [i for i, (t, g, _) in enumerate(sent) if t <= stamp + 0.05
                      and np.allclose(path[-1], g)]
        if not candidates:
            continue
        i = candidates[-1]
        newer = sent_times[i + 1:]
        newer = newer[newer <= stamp]
        if newer.size:
            lag = stamp - float(newer[0])
            lags.append(lag)
            stale += lag > args.stale_slack
    colliding = sum(bool(collision.path_collides(grid, p)) for _, _, p in plans)
    last_ok = bool(plans) and bool(np.allclose(plans[-1][2][-1], last_goal))
    goals_sent = sum(1 for _, _, mono in sent if mono >= warm_end)
    result = {
        'map_mode': mode,
        'goals_sent': goals_sent,
        'goal_rate_hz': args.goal_rate,
        'map_rate_hz': args.map_rate,
        'duration_s': args.duration,
        'make_plan': {
            'calls': len(timed), **verdicts,
            'median_s': percentile(answers, 50), 'p95_s': percentile(answers, 95),
            'max_s': max(answers, default=math.nan),
            'over_limit': sum(1 for a in answers if a > ANSWER_LIMIT_S) + verdicts[
                'no answer'],
        },
        'plans_published': len(plans),
        'plans_colliding': colliding,
        'plans_stale': stale,
        'max_superseded_lag_s': max(lags, default=0.0),
        'last_goal_planned': last_ok,
        'threads': {'min': min(threads, default=0), 'max': max(threads, default=0),
                    'baseline': baseline[0][1] if baseline else 0},
        'rss_mb': {'start': rss_start, 'peak': max(rss, default=math.nan),
                   'end': rss[-1] if rss else math.nan,
                   'growth': (rss[-1] - rss_start) if rss else math.nan},
        'planner_alive_at_end': alive,
        'planner_exit_code': exit_code,
    }
    result['pass'] = bool(
        alive and result['make_plan']['over_limit'] == 0 and verdicts['wrong'] == 0
        and verdicts['empty'] == 0 and stale == 0 and colliding == 0 and last_ok
        and result['threads']['min'] == result['threads']['max']
        and result['rss_mb']['growth'] < RSS_LIMIT_MB)
    return result


# ------------------------------------------------------------------ output
def print_phase(r: dict[str, Any]) -> None:
    mp = r['make_plan']
    print(f"[{r['map_mode']} map] {r['goals_sent']} goals at {r['goal_rate_hz']:g}/s, map "
          f"at {r['map_rate_hz']:g} Hz, {r['duration_s']:g} s: "
          f"{'PASS' if r['pass'] else 'FAIL'}")
    print(f"  make_plan: {mp['calls']} calls, {mp['ok']} ok, {mp['empty']} empty, "
          f"{mp['wrong']} wrong, {mp['no answer']} unanswered; answer median "
          f"{mp['median_s'] * 1e3:.0f} ms, p95 {mp['p95_s'] * 1e3:.0f} ms, max "
          f"{mp['max_s'] * 1e3:.0f} ms (limit {ANSWER_LIMIT_S:g} s, {mp['over_limit']} over)")
    print(f"  plans published: {r['plans_published']} (stale {r['plans_stale']}, colliding "
          f"{r['plans_colliding']}; last goal planned: {r['last_goal_planned']}; longest a "
          f"superseded goal's plan came after its successor was sent: "
          f"{r['max_superseded_lag_s'] * 1e3:.0f} ms)")
    print(f"  threads: {r['threads']['min']}-{r['threads']['max']} (baseline "
          f"{r['threads']['baseline']}); RSS {r['rss_mb']['start']:.1f} -> "
          f"{r['rss_mb']['end']:.1f} MB (peak {r['rss_mb']['peak']:.1f}, growth "
          f"{r['rss_mb']['growth']:+.1f} MB, limit {RSS_LIMIT_MB:g})")


def report_section(result: dict[str, Any]) -> str:
    """Return the Markdown of the node_load section."""
    first = result['phases'][0]
    lines = ['## Planner node under load (bench/node_load.py)', '',
             f"{first['goal_rate_hz']:g} goals/s on `goal_pose` for "
             f"{first['duration_s']:g} s while `map` is republished at "
             f"{first['map_rate_hz']:g} Hz and `make_plan` is called back to back; paper "
             f"map `{result['paper_map']}`, default planner parameters but inflation 0 "
             '(a point, as in the paper), '
             f"{result['cpu_count']} cores (shared).", '',
             '| map republished | goals | make_plan calls | answer median / p95 / max | '
             'over 2 s | plans published | stale | threads | RSS growth | pass |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for r in result['phases']:
        mp = r['make_plan']
        lines.append(
            f"| {r['map_mode']} | {r['goals_sent']} | {mp['calls']} ({mp['ok']} ok) | "
            f"{mp['median_s'] * 1e3:.0f} / {mp['p95_s'] * 1e3:.0f} / "
            f"{mp['max_s'] * 1e3:.0f} ms | {mp['over_limit']} | {r['plans_published']} | "
            f"{r['plans_stale']} | {r['threads']['min']}-{r['threads']['max']} | "
            f"{r['rss_mb']['growth']:+.1f} MB | {'yes' if r['pass'] else 'NO'} |")
    lines += ['', f"Generated by `bench/node_load.py` on {result['date']}.", '']
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """Parse the flags, run the phases, print and write the JSON (and the report)."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--paper-map', default='map1',
                        choices=[f'map{i}' for i in range(1, 5)],
                        help="the paper's 20 m map to plan on (default: map1)")
    parser.add_argument('--modes', nargs='+', default=['same', 'changing'],
                        choices=['same', 'changing'],
                        help='map republishing modes to run, one planner process each')
    parser.add_argument('--duration', type=float, default=10.0,
                        help='seconds of measured load per mode (default: 10)')
    parser.add_argument('--warmup', type=float, default=2.0,
                        help='seconds of the same load before measuring (default: 2)')
    parser.add_argument('--goal-rate', type=float, default=50.0,
                        help='goals per second on goal_pose (default: 50)')
    parser.add_argument('--map-rate', type=float, default=5.0,
                        help='map republishing rate in Hz (default: 5)')
    parser.add_argument('--call-timeout', type=float, default=10.0,
                        help='seconds before a make_plan call counts as unanswered')
    parser.add_argument('--stale-slack', type=float, default=0.25,
                        help='a plan published this long after its goal was superseded '
                             'counts as stale (delivery slack, default: 0.25 s)')
    parser.add_argument('--drain', type=float, default=3.0,
                        help='seconds to wait after the load for the last plan (default: 3)')
    parser.add_argument('--startup', type=float, default=30.0,
                        help='seconds allowed for the planner to come up (default: 30)')
    parser.add_argument('--seed', type=int, default=1, help='goal sequence seed')
    parser.add_argument('--out', type=Path, default=ROOT / 'results',
                        help='directory for node_load.json and the planner logs')
    parser.add_argument('--report', type=Path, default=None,
                        help='also write the node_load section of this Markdown file '
                             '(e.g. docs/results/reliability.md)')
    parser.add_argument('--from-json', type=Path, default=None,
                        help='do not measure: rewrite the --report section from this '
                             'node_load.json of an earlier run')
    args = parser.parse_args(argv)
    if args.from_json is not None:
        return rerender(args.from_json, args.report, 'node_load', report_section)
    if args.duration <= 0 or args.goal_rate <= 0 or args.map_rate <= 0:
        print('node_load: --duration, --goal-rate and --map-rate must be > 0',
              file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('ROS_LOG_DIR', str(ROOT / 'build' / 'ros_log'))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    Path(env['ROS_LOG_DIR']).mkdir(parents=True, exist_ok=True)
    phases = []
    for mode in args.modes:
        # A fresh domain per phase: the previous planner's participant cannot answer.
        env['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 100))
        os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_LOG_DIR',
                                               'ROS_AUTOMATIC_DISCOVERY_RANGE')})
        phase = run_phase(args, mode, env, args.out)
        print_phase(phase)
        phases.append(phase)
    result = {'benchmark': 'node_load', 'paper_map': args.paper_map, 'phases': phases,
              'answer_limit_s': ANSWER_LIMIT_S, 'rss_limit_mb': RSS_LIMIT_MB,
              'stale_slack_s': args.stale_slack, 'cpu_count': os.cpu_count(),
              'date': time.strftime('%Y-%m-%d %H:%M'),
              'pass': all(p['pass'] for p in phases),
              'note': 'timings are noisy on a shared machine; rerun on an idle one'}
    (args.out / 'node_load.json').write_text(json.dumps(result, indent=2) + '\n')
    print(f"wrote {args.out / 'node_load.json'}")
    if args.report is not None:
        write_report(args.report, 'node_load', report_section(result))
    return 0 if result['pass'] else 1


if __name__ == '__main__':
    sys.exit(main())
