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
The one way both paper experiments run their work: independent tasks in worker processes.

A task is deterministic (it carries or derives its own seeds), so the results do not
depend on the number of workers or on the order tasks finish in.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import as_completed, ProcessPoolExecutor
import os
from typing import TypeVar

TaskT = TypeVar('TaskT')
ResultT = TypeVar('ResultT')


def run_parallel(work: Callable[[TaskT], ResultT], tasks: Sequence[TaskT], *, jobs: int = 0,
                 runs: int = 1, desc: str = 'runs', progress: bool = True,
                 cost: Callable[[TaskT], float] | None = None) -> list[ResultT]:
    """
    Return ``[work(task) for task in tasks]``, computed in ``jobs`` worker processes.

    ``jobs`` 0 means one per CPU, 1 runs in this process.  ``work`` must be picklable (a
    module-level function or a ``functools.partial`` of one).  ``cost`` orders submission
    most expensive first, so that a long task does not start last and leave the other
    workers idle.  A tqdm bar on stderr counts ``runs`` per finished task.
    """
    from tqdm import tqdm

    jobs = jobs or os.cpu_count() or 1
    order = sorted(range(len(tasks)), key=lambda i: -cost(tasks[i])) if cost is not None \
        else list(range(len(tasks)))
    done: dict[int, ResultT] = {}
    bar = tqdm(total=len(tasks) * runs, unit='run', desc=desc, disable=not progress,
               dynamic_ncols=True)
    try:
        if jobs == 1:
            for i in order:
                done[i] = work(tasks[i])
                bar.update(runs)
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futures = {pool.submit(work, tasks[i]): i for i in order}
                for future in as_completed(futures):  # the bar moves as tasks finish
                    done[futures[future]] = future.result()
                    bar.update(runs)
    finally:
        bar.close()
    return [done[i] for i in range(len(tasks))]
