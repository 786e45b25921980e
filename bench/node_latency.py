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
Latency of the planner node: goal message published -> nav_msgs/Path received, over DDS.

Also the Nav2 contract: a ``compute_path_to_pose`` goal sent -> its result
received (target: median <= 80 ms on the same map and settings), and, on a plan made long
(100000 iterations, no stall rule, no time limit), cancel request sent -> goal canceled
(target <= 100 ms: the optimizer stops at its next iteration, well under 1 ms here, plus
messaging).

The target is a median under 150 ms on the paper's 20 m x 20 m map with the
paper's settings (40 agents, 200 iterations, m = 20), planning itself being the bulk. The
planner runs as its own process (the installed `planner` entry point) in a fresh DDS
domain; this process publishes the latched map and a start, then one goal at a time, and
times each goal until the path to it arrives. The planner's own planning time comes from
its /diagnostics status, so the node + DDS overhead is reported separately.

Prints the figures and writes them to `<out>/node_latency.json`.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import sys
import threading
import time
from typing import Any

from action_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray
from igwo_planner.experiments import paper_maps
from igwo_planner.ros import convert
from igwo_planner.ros.planner_node import DIAGNOSTICS_QOS
from igwo_planner.testing.messages import load_map_msg
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.planner_client import PlannerClient
from igwo_planner.testing.timing import time_stats
from nav2_msgs.action import ComputePathToPose
import numpy as np
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.action import ActionClient
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
TARGET_MEDIAN_S = 0.150
ACTION_TARGET_MEDIAN_S = 0.080
CANCEL_TARGET_S = 0.100


Point = tuple[float, float]


def scenario(args: argparse.Namespace) -> tuple[Any, Point, Point, str]:
    """Return the map message, start, goal and a name for the chosen map."""
    if args.map is not None:
        return (load_map_msg(args.map), tuple(args.start or (1.0, 1.0)),
                tuple(args.goal or (19.0, 19.0)), str(args.map))
    m = paper_maps.paper_map(args.paper_map)
    data = np.where(m.occupied, 100, 0).astype(np.int8).reshape(-1)
    msg = convert.occupancy_grid_msg(data, m.occupied.shape[1], m.occupied.shape[0],
                                     m.resolution)
    return (msg, tuple(args.start or m.start), tuple(args.goal or m.goal),
            f'paper_maps.{m.name}')


def _set_parameters(client: Any, values: dict[str, Any], timeout: float) -> None:
    """Set planner parameters through its set_parameters service (ints and floats)."""
    service = client.node.create_client(SetParameters, '/igwo_planner/set_parameters')
    if not service.wait_for_service(timeout_sec=timeout):
        raise RuntimeError('the planner has no set_parameters service')
    params = [ParameterMsg(name=name, value=ParameterValue(
        type=ParameterType.PARAMETER_INTEGER, integer_value=value) if isinstance(value, int)
        else ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
        for name, value in values.items()]
    request = SetParameters.Request(parameters=params)
    results = client.wait_future(service.call_async(request), timeout,
                                 'set_parameters').results
    if not all(r.successful for r in results):
        raise RuntimeError(f'parameters refused: {[r.reason for r in results]}')


def measure_actions(client: Any, start: Point, goal: Point,
                    args: argparse.Namespace) -> dict[str, Any]:
    """
    Time compute_path_to_pose goals (send -> result) and cancels (cancel -> canceled).

    Goals carry the start (use_start), as Nav2's BT does with its robot pose. A cancel
    trial sends a goal, waits until the plan has run for `args.cancel_after` s, and times
    the cancel request until the goal's result says canceled.
    """
    action = ActionClient(client.node, ComputePathToPose, 'compute_path_to_pose')
    if not action.wait_for_server(timeout_sec=args.timeout):
        raise RuntimeError('no compute_path_to_pose action server')

    def send() -> Any:
        request = ComputePathToPose.Goal(goal=client.pose(*goal), start=client.pose(*start),
                                         use_start=True, planner_id='GridBased')
        handle = client.wait_future(client.on_spin_thread(action.send_goal_async, request),
                                    args.timeout, 'the goal response')
        if not handle.accepted:
            raise RuntimeError('the goal was rejected')
        return handle

    latencies, cancels, failures = [], [], 0
    for index in tqdm(range(args.warmup + args.trials), desc='action goals', file=sys.stderr):
        began = time.monotonic()
        response = client.wait_future(client.on_spin_thread(send().get_result_async),
                                      args.timeout, 'the result')
        elapsed = time.monotonic() - began
        if index < args.warmup:
            continue
        if response.status == GoalStatus.STATUS_SUCCEEDED:
            latencies.append(elapsed)
        else:
            failures += 1
        time.sleep(args.pause)
    _set_parameters(client, {'iterations': 100000, 'stall_iterations': 0,
                             'max_planning_time': 0.0}, args.timeout)
    not_canceled = 0
    for _ in tqdm(range(args.cancel_trials), desc='cancels', file=sys.stderr):
        handle = send()
        time.sleep(args.cancel_after)
        result = client.on_spin_thread(handle.get_result_async)
        began = time.monotonic()
        client.on_spin_thread(handle.cancel_goal_async)
        response = client.wait_future(result, args.timeout, 'the canceled result')
        cancels.append(time.monotonic() - began)
        not_canceled += response.status != GoalStatus.STATUS_CANCELED
    _set_parameters(client, {'iterations': args.iterations, 'stall_iterations': 40,
                             'max_planning_time': 5.0}, args.timeout)
    action.destroy()
    latency, cancel = time_stats(latencies), time_stats(cancels)
    return {
        'action_latency': latency, 'action_failures': failures,
        'action_target_median_s': ACTION_TARGET_MEDIAN_S,
        'action_meets_target': bool(latency['median_s'] <= ACTION_TARGET_MEDIAN_S),
        'cancel_latency': cancel, 'cancel_not_canceled': not_canceled,
        'cancel_after_s': args.cancel_after, 'cancel_target_s': CANCEL_TARGET_S,
        'cancel_meets_target': bool(cancel['max_s'] <= CANCEL_TARGET_S and not not_canceled),
    }


def measure(args: argparse.Namespace) -> dict[str, Any]:
    """Run the planner process and time `args.trials` goals after `args.warmup` ones."""
    map_msg, start, goal, map_name = scenario(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = {'algorithm': args.algorithm, 'agents': args.agents,
              'iterations': args.iterations, 'waypoints': args.waypoints,
              'seed': args.seed,
              'inflation_radius': 0.0}  # the paper's 1 m maps are planned for a point
    client = PlannerClient('igwo_demo')
    plan_times: dict[int, float] = {}  # diagnostics 'plan' counter -> planning time
    lock = threading.Lock()

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            values = {v.key: v.value for v in status.values}
            if 'plan' in values and 'time_s' in values:
                with lock:
                    plan_times[int(values['plan'])] = float(values['time_s'])

    client.node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics,
                                    DIAGNOSTICS_QOS)
    process = None
    latencies, planning, overheads, failures = [], [], [], 0
    try:
        client.map_pub.publish(map_msg)
        process = NodeProcess('planner', params, log_path=out / 'node_latency_planner.log')
        client.wait_for_planner(args.timeout, process)
        client.start_pub.publish(client.pose(*start))
        time.sleep(0.5)
        for index in tqdm(range(args.warmup + args.trials), desc='goals', file=sys.stderr):
            with lock:
                seen = max(plan_times, default=0)
            try:
                received = client.wait_plan(goal, client.send_goal(goal), args.timeout)
            except TimeoutError:
                failures += index >= args.warmup
                continue
            plan_time = None
            deadline = time.monotonic() + 1.0
            while plan_time is None and time.monotonic() < deadline:
                with lock:
                    newer = [n for n in plan_times if n > seen]
                    plan_time = plan_times[min(newer)] if newer else None
                time.sleep(0.005)
            if index < args.warmup:
                continue
            latencies.append(received.latency_s)
            if plan_time is not None:
                planning.append(plan_time)
                overheads.append(received.latency_s - plan_time)
            time.sleep(args.pause)
        actions = measure_actions(client, start, goal, args)
    finally:
        if process is not None:
            process.stop(grace=5.0)
        client.close()
    latency = time_stats(latencies)
    return {
        'benchmark': 'node_latency',
        'description': 'goal_pose published -> plan received over DDS (separate processes)',
        'map': map_name,
        'start': list(start),
        'goal': list(goal),
        'map_cells': [map_msg.info.width, map_msg.info.height],
        'resolution_m': map_msg.info.resolution,
        'parameters': params,
        'trials': args.trials,
        'failures': failures,
        'latency': latency,
        'planning_time': time_stats(planning),
        'node_and_dds_overhead': time_stats(overheads),
        'target_median_s': TARGET_MEDIAN_S,
        'meets_target': bool(latency['median_s'] < TARGET_MEDIAN_S),
        **actions,
        'cpu_count': os.cpu_count(),
        'note': 'timings are noisy on a shared machine; rerun on an idle one',
    }


def main(argv: list[str] | None = None) -> int:
    """Parse the flags, measure, print and write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--paper-map', default='map1',
                        choices=[f'map{i}' for i in range(1, 5)],
                        help="the paper's 20 m x 20 m map to plan on, 1 m cells, start "
                             '(0.5, 0.5), goal (19.5, 19.5) (default: map1)')
    parser.add_argument('--map', type=Path, default=None,
                        help='plan on this Nav2 map YAML instead (e.g. maps/demo.yaml)')
    parser.add_argument('--trials', type=int, default=30, help='timed goals (default: 30)')
    parser.add_argument('--warmup', type=int, default=3,
                        help='goals planned first and not timed (default: 3)')
    parser.add_argument('--start', type=float, nargs=2, metavar=('X', 'Y'),
                        help="start position (default: the paper map's, or 1 1 with --map)")
    parser.add_argument('--goal', type=float, nargs=2, metavar=('X', 'Y'),
                        help="goal position (default: the paper map's, or 19 19 with --map)")
    parser.add_argument('--algorithm', default='igwo', help='optimizer (default: igwo)')
    parser.add_argument('--agents', type=int, default=40, help='agents (default: 40)')
    parser.add_argument('--iterations', type=int, default=200,
                        help='iterations (default: 200)')
    parser.add_argument('--waypoints', type=int, default=20, help='waypoints (default: 20)')
    parser.add_argument('--seed', type=int, default=-1,
                        help='planner seed; -1 (default) a fresh one per plan, so the '
                             'trials are independent runs')
    parser.add_argument('--cancel-trials', type=int, default=20,
                        help='timed cancels of a long compute_path_to_pose goal (default: 20)')
    parser.add_argument('--cancel-after', type=float, default=0.3,
                        help='seconds a goal plans before it is canceled (default: 0.3)')
    parser.add_argument('--pause', type=float, default=0.05,
                        help='idle seconds between goals (default: 0.05)')
    parser.add_argument('--timeout', type=float, default=30.0,
                        help='seconds to wait for start-up and for each plan (default: 30)')
    parser.add_argument('--out', type=Path, default=ROOT / 'results',
                        help='directory for node_latency.json (default: results)')
    args = parser.parse_args(argv)
    os.environ.setdefault('ROS_LOG_DIR', str(ROOT / 'build' / 'ros_log'))
    Path(os.environ['ROS_LOG_DIR']).mkdir(parents=True, exist_ok=True)
    try:
        result = measure(args)
    except (RuntimeError, OSError, ValueError) as exc:  # MapFileError is a ValueError
        print(f'node_latency: error: {exc}', file=sys.stderr)
        return 1
    path = Path(args.out) / 'node_latency.json'
    path.write_text(json.dumps(result, indent=2) + '\n')
    lat, plan_t, over = (result['latency'], result['planning_time'],
                         result['node_and_dds_overhead'])
    print(f"node latency (goal -> path over DDS), {lat['n']} goals, {result['failures']} "
          f"failed: median {lat['median_s'] * 1e3:.1f} ms, p90 {lat['p90_s'] * 1e3:.1f} ms "
          f'(target median < {TARGET_MEDIAN_S * 1e3:.0f} ms: '
          f"{'met' if result['meets_target'] else 'NOT met'})")
    print(f"  planning {plan_t['median_s'] * 1e3:.1f} ms median, node + DDS overhead "
          f"{over['median_s'] * 1e3:.1f} ms median")
    act, cancel = result['action_latency'], result['cancel_latency']
    print(f"compute_path_to_pose (goal -> result), {act['n']} goals, "
          f"{result['action_failures']} failed: median {act['median_s'] * 1e3:.1f} ms, p90 "
          f"{act['p90_s'] * 1e3:.1f} ms (target median <= "
          f'{ACTION_TARGET_MEDIAN_S * 1e3:.0f} ms: '
          f"{'met' if result['action_meets_target'] else 'NOT met'})")
    print(f"cancel -> canceled, {cancel['n']} cancels, {result['cancel_not_canceled']} not "
          f"canceled: median {cancel['median_s'] * 1e3:.1f} ms, max "
          f"{cancel['max_s'] * 1e3:.1f} ms (target <= {CANCEL_TARGET_S * 1e3:.0f} ms: "
          f"{'met' if result['cancel_meets_target'] else 'NOT met'})")
    print(f'  written to {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
