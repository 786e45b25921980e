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
Optimizer speed: the full Table I protocol, and the optimizer's own cost per iteration.

Targets: the paper's protocol (4 algorithms x F1-F13 x 30 runs, 40 agents, 200
iterations, dim 30) in under 60 s wall on the 2-core machine, in worker processes; the
per-iteration overhead of the optimizer itself, objective time excluded, under 150 us for
40 agents x 30 dimensions. The overhead is the best of several repeats (the machine is
shared, the minimum is the least disturbed figure); the objective is timed inside a wrapper
and subtracted.

Prints the figures and writes them to `<out>/optim.json`.
"""

import argparse
import json
import os
from pathlib import Path
import time

from igwo_planner.experiments.benchmarks import run_tasks, Task
from igwo_planner.optim import ALGORITHMS, functions, minimize
import numpy as np

TARGET_PROTOCOL_S = 60.0
TARGET_OVERHEAD_US = 150.0


class TimedObjective:
    """Sphere objective that accumulates the time spent inside it."""

    def __init__(self) -> None:
        self.seconds = 0.0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        start = time.perf_counter()
        value = (x * x).sum(axis=1)
        self.seconds += time.perf_counter() - start
        return value


def overhead(algorithm: str, agents: int, dim: int, iterations: int,
             repeats: int) -> dict[str, float]:
    """Per-iteration time of one algorithm with and without the objective, in microseconds."""
    best_total, best_overhead = float('inf'), float('inf')
    for rep in range(repeats):
        func = TimedObjective()
        start = time.perf_counter()
        minimize(func, (-100.0, 100.0), algorithm, agents=agents, iterations=iterations,
                 seed=rep, dim=dim)
        total = time.perf_counter() - start
        best_total = min(best_total, total / iterations * 1e6)
        best_overhead = min(best_overhead, (total - func.seconds) / iterations * 1e6)
    return {'per_iteration_total_us': round(best_total, 1),
            'per_iteration_overhead_us': round(best_overhead, 1)}


def main() -> int:
    """Run both measurements, print them and write optim.json."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--out', type=Path, default=Path('results'),
                        help='directory for optim.json (default: results)')
    parser.add_argument('--runs', type=int, default=30, help='runs per cell (paper: 30)')
    parser.add_argument('--jobs', type=int, default=0,
                        help='worker processes for the protocol (default 0: one per CPU)')
    parser.add_argument('--repeats', type=int, default=7,
                        help='repeats of the overhead measurement (best is kept)')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    args = parser.parse_args()

    agents, dim, iterations = 40, 30, 200
    tasks = [Task(fn, alg, iterations) for fn in functions.suite(dim) for alg in ALGORITHMS]
    start = time.perf_counter()
    records = run_tasks(tasks, agents, dim, list(range(args.runs)), args.jobs,
                        progress=not args.quiet)
    protocol_s = time.perf_counter() - start
    runs = len(records) * args.runs
    print(f'Table I protocol: {runs} runs ({len(ALGORITHMS)} algorithms x 13 functions x '
          f'{args.runs} runs, {agents} x {iterations}) in {protocol_s:.1f} s wall with '
          f'{args.jobs or os.cpu_count()} workers (target < {TARGET_PROTOCOL_S:.0f} s)')

    per_algorithm = {}
    for alg in ALGORITHMS:
        per_algorithm[alg] = overhead(alg, agents, dim, 500, args.repeats)
        print(f'{alg:5s} per iteration ({agents} x {dim}): optimizer overhead '
              f'{per_algorithm[alg]["per_iteration_overhead_us"]:7.1f} us, with sphere '
              f'{per_algorithm[alg]["per_iteration_total_us"]:7.1f} us '
              f'(target overhead < {TARGET_OVERHEAD_US:.0f} us)')
    doc = {
        'protocol': {'runs': runs, 'agents': agents, 'iterations': iterations, 'dim': dim,
                     'workers': args.jobs or os.cpu_count(), 'wall_s': round(protocol_s, 2),
                     'target_s': TARGET_PROTOCOL_S,
                     'meets_target': protocol_s < TARGET_PROTOCOL_S},
        'overhead': {'agents': agents, 'dim': dim, 'target_us': TARGET_OVERHEAD_US,
                     'algorithms': per_algorithm,
                     'meets_target': all(v['per_iteration_overhead_us'] < TARGET_OVERHEAD_US
                                         for v in per_algorithm.values())},
        'cpu_count': os.cpu_count(),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / 'optim.json'
    path.write_text(json.dumps(doc, indent=2) + '\n')
    print(f'wrote {path}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
