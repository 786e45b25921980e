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
The paper's Table I and Fig. 3 (IGWO, GWO, PSO, WOA on F1-F13), and what it hides: the runs.

Protocol of the paper: 30 independent runs per function, 40 agents, 200 iterations, dim 30;
mean and standard deviation of the final best value. On top of that, this module runs

* an *equal-evaluations* budget: IGWO evaluates 3 x agents rows per iteration, the
  baselines 1 x agents, so the baselines get as many evaluations as IGWO used (600
  iterations for the paper's 40 x 200),
* the *shifted* suite (optimum moved away from the origin, see igwo_planner.optim.functions),
* the strategy ablation GWO / GWO+ACP / GWO+LOBL / IGWO, realised as
  ``minimize(..., algorithm='igwo', lobl=False)`` (GWO+ACP) and ``acp=False`` (GWO+LOBL);
  IGWO with both off is bit-for-bit GWO,
* a one-at-a-time ablation of every IGWO option the paper leaves open.

Runs are seeded ``seed + run`` for every algorithm (common random numbers: run ``r`` of every
algorithm starts from the same population), F7's noise from an independent stream
``default_rng([seed + run, 7])``; results do not depend on the number of worker processes.

The paper's own numbers are in :mod:`.benchmarks_paper`, what the runs show in
:mod:`.benchmarks_findings`, the report in :mod:`.benchmarks_report`.
"""

from dataclasses import dataclass, field
import functools
import json
import math
from pathlib import Path
import time
from typing import Any

from igwo_planner.experiments.benchmarks_paper import PAPER_TABLE_I
from igwo_planner.experiments.runner import run_parallel
from igwo_planner.optim import ALGORITHMS, functions, minimize
import numpy as np

# Algorithm variants by label: (registered algorithm, options).
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    'igwo': ('igwo', {}), 'gwo': ('gwo', {}), 'pso': ('pso', {}), 'woa': ('woa', {}),
    'gwo+acp': ('igwo', {'lobl': False}),
    'gwo+lobl': ('igwo', {'acp': False}),
}
ABLATION = ('gwo', 'gwo+acp', 'gwo+lobl', 'igwo')
# One-at-a-time alternatives to IGWO's defaults (igwo_planner.optim.igwo.IGWOConfig).
OPTION_VARIANTS: dict[str, dict[str, Any]] = {
    'acp_selection=replace': {'acp_selection': 'replace'},
    'lobl_selection=replace': {'lobl_selection': 'replace'},
    'lens_k=1 (plain opposition)': {'lens_k': 1.0},
    'lens_k=2': {'lens_k': 2.0},
    'leader_refresh=phase': {'leader_refresh': 'phase'},
    'boundary=random': {'boundary': 'random'},
    'coefficients=shared': {'coefficients': 'shared'},
}
for _label, _options in OPTION_VARIANTS.items():
    VARIANTS['igwo[' + _label + ']'] = ('igwo', _options)
F8_BOUNDARY = {'igwo[boundary=none]': ('igwo', {'boundary': 'none'}),
               'gwo[boundary=none]': ('gwo', {'boundary': 'none'})}
VARIANTS.update(F8_BOUNDARY)


@dataclass
class Protocol:
    """What to run; the defaults are the paper's protocol plus every extra experiment."""

    runs: int = 30
    agents: int = 40
    iterations: int = 200
    dim: int = 30
    algorithms: tuple[str, ...] = ('igwo', 'gwo', 'pso', 'woa')
    shifted: bool = True
    equal_evaluations: bool = True
    ablation: bool = True
    options_ablation: bool = True
    seed: int = 0
    jobs: int = 0  # 0 = one worker per CPU

    def __post_init__(self) -> None:
        """Validate early, with one-line messages the CLI can print."""
        for name in ('runs', 'agents', 'iterations', 'dim'):
            if getattr(self, name) < 1:
                raise ValueError(f'{name} must be >= 1')
        unknown = [a for a in self.algorithms if a not in ALGORITHMS]
        if unknown or not self.algorithms:
            raise ValueError(f'unknown algorithm(s) {unknown}; choose from {list(ALGORITHMS)}')
        if self.jobs < 0:
            raise ValueError('jobs must be >= 0')


@dataclass(frozen=True)
class Task:
    """One batch of runs: a function, a variant and an iteration budget."""

    function: str
    label: str
    iterations: int


@dataclass
class Record:
    """Results of a Task: one final value and one history per run."""

    task: Task
    algorithm: str
    options: dict[str, Any]
    evaluations: int
    seeds: list[int]
    final: np.ndarray
    history: np.ndarray  # (runs, iterations)


def evaluations_per_iteration(label: str, agents: int) -> int:
    """Rows a variant evaluates per iteration (measured, not assumed)."""
    algorithm, options = VARIANTS[label]
    res = minimize(lambda x: np.zeros(x.shape[0]), (0.0, 1.0), algorithm, agents=agents,
                   iterations=1, seed=0, dim=2, **options)
    return (res.evaluations - agents) // agents


def _run_task(task: Task, agents: int, dim: int, seeds: list[int]) -> Record:
    """Run one Task in a worker process (must stay a picklable module-level function)."""
    algorithm, options = VARIANTS[task.label]
    bench = functions.get(task.function, dim)
    finals, histories, evaluations = [], [], 0
    for seed in seeds:
        func = bench.bind(np.random.default_rng([seed, 7])) if bench.noisy else bench
        res = minimize(func, bench.bounds, algorithm, agents=agents,
                       iterations=task.iterations, seed=seed, **options)
        finals.append(res.fun)
        histories.append(res.history)
        evaluations = res.evaluations
    return Record(task, algorithm, options, evaluations, list(seeds), np.array(finals),
                  np.array(histories))


@dataclass
class Results:
    """Everything one `igwo-experiments benchmarks` invocation measured."""

    protocol: Protocol
    records: dict[Task, Record] = field(default_factory=dict)
    equal_iterations: dict[str, int] = field(default_factory=dict)
    evaluation_budget: int = 0
    wall_time: float = 0.0

    def get(self, function: str, label: str, budget: str = 'paper') -> Record | None:
        """Look up the record of a variant on a function at a budget, 'paper' or 'equal'."""
        iterations = (self.protocol.iterations if budget == 'paper'
                      else self.equal_iterations.get(label, -1))
        return self.records.get(Task(function, label, iterations))


def standard_functions(dim: int) -> list[str]:
    """F1-F13 plus F6c (F6 as the reference code computes it)."""
    return [*functions.suite(dim), *functions.variants(dim)]


def shifted_functions(dim: int) -> list[str]:
    """F1s-F13s."""
    return list(functions.suite(dim, shifted=True))


def plan_tasks(protocol: Protocol) -> tuple[list[Task], dict[str, int], int]:
    """List the Tasks a protocol needs (deduplicated) and the equal-evaluation budget."""
    algos = list(protocol.algorithms)
    base = list(dict.fromkeys(algos + (list(ABLATION) if protocol.ablation else [])))
    per_iter = {label: evaluations_per_iteration(label, protocol.agents) for label in VARIANTS}
    budget = protocol.agents * (1 + per_iter['igwo'] * protocol.iterations)
    equal = {label: (budget - protocol.agents) // (per_iter[label] * protocol.agents)
             for label in VARIANTS}
    names = standard_functions(protocol.dim)
    if protocol.shifted:
        names += shifted_functions(protocol.dim)
    tasks: list[Task] = []
    for fn in names:
        for label in base:
            tasks.append(Task(fn, label, protocol.iterations))
            if protocol.equal_evaluations:
                tasks.append(Task(fn, label, equal[label]))
        if protocol.options_ablation:
            tasks += [Task(fn, 'igwo[' + lbl + ']', protocol.iterations)
                      for lbl in OPTION_VARIANTS]
    tasks += [Task('F8', label, protocol.iterations) for label in F8_BOUNDARY]
    return list(dict.fromkeys(tasks)), equal, budget


def run_tasks(tasks: list[Task], agents: int, dim: int, seeds: list[int], jobs: int = 0,
              progress: bool = True) -> dict[Task, Record]:
    """Run Tasks in ``jobs`` worker processes (0 = one per CPU), longest first."""
    cost = {label: evaluations_per_iteration(label, agents) for label in VARIANTS}
    records = run_parallel(functools.partial(_run_task, agents=agents, dim=dim, seeds=seeds),
                           tasks, jobs=jobs, runs=len(seeds), desc='benchmarks',
                           progress=progress, cost=lambda t: t.iterations * cost[t.label])
    return dict(zip(tasks, records, strict=True))


def run(protocol: Protocol, progress: bool = True) -> Results:
    """Run every Task of the protocol, in parallel worker processes, with a progress bar."""
    tasks, equal, budget = plan_tasks(protocol)
    seeds = [protocol.seed + r for r in range(protocol.runs)]
    results = Results(protocol, equal_iterations=equal, evaluation_budget=budget)
    start = time.perf_counter()
    results.records = run_tasks(tasks, protocol.agents, protocol.dim, seeds, protocol.jobs,
                                progress)
    results.wall_time = time.perf_counter() - start
    return results


def write_json(results: Results, path: Path) -> None:
    """
    Write every run's final value and history, plus the protocol, as JSON.

    Final values keep full precision (the report is rebuilt from them); histories are
    rounded to 7 significant digits to keep the file small.
    """
    def g(values: np.ndarray) -> list[float]:
        return [float(f'{v:.7g}') if math.isfinite(v) else str(v) for v in values.tolist()]

    p = results.protocol
    doc = {
        'protocol': {**p.__dict__, 'algorithms': list(p.algorithms)},
        'evaluation_budget_equal': results.evaluation_budget,
        'equal_iterations': results.equal_iterations,
        'wall_time_s': round(results.wall_time, 2),
        'paper_table_i': PAPER_TABLE_I,
        'records': [{
            'function': r.task.function, 'label': r.task.label, 'algorithm': r.algorithm,
            'options': r.options, 'iterations': r.task.iterations,
            'evaluations': r.evaluations, 'seeds': r.seeds,
            'final': [v if math.isfinite(v) else str(v) for v in r.final.tolist()],
            'history': [g(h) for h in r.history],
        } for r in results.records.values()],
    }
    path.write_text(json.dumps(doc, separators=(',', ':')))


class ReportFileError(ValueError):
    """A --from-json file that is not a benchmarks.json this module wrote."""


def read_json(path: Path) -> Results:
    """
    Rebuild Results from a benchmarks.json written by :func:`write_json`.

    Raises :class:`ReportFileError` naming the file and what is wrong with it: a file that
    cannot be read, is not JSON, or lacks what :func:`write_json` writes.
    """
    try:
        doc = json.loads(Path(path).read_text(encoding='utf-8'))
    except UnicodeDecodeError:
        raise ReportFileError(f'{path}: not JSON (not UTF-8 text)') from None
    except json.JSONDecodeError as exc:
        raise ReportFileError(f'{path}: not JSON ({exc.msg} at line {exc.lineno})') from None
    except OSError as exc:
        raise ReportFileError(f'cannot read {path}: {exc.strerror or exc}') from None
    what = f'{path}: not a benchmarks.json written by igwo-experiments benchmarks'
    if not isinstance(doc, dict) or not {'protocol', 'records', 'wall_time_s'} <= set(doc):
        raise ReportFileError(f'{what} (it needs protocol, records and wall_time_s)')
    try:
        proto = dict(doc['protocol'])
        proto['algorithms'] = tuple(proto['algorithms'])
        results = Results(Protocol(**proto), equal_iterations=doc['equal_iterations'],
                          evaluation_budget=doc['evaluation_budget_equal'],
                          wall_time=float(doc['wall_time_s']))
        for rec in doc['records']:
            task = Task(rec['function'], rec['label'], rec['iterations'])
            results.records[task] = Record(
                task, rec['algorithm'], rec['options'], rec['evaluations'], rec['seeds'],
                np.array(rec['final'], dtype=float),
                np.array(rec['history'], dtype=float).reshape(len(rec['seeds']), -1))
    except KeyError as exc:
        raise ReportFileError(f'{what} (no {exc.args[0]!r} entry)') from None
    except (TypeError, ValueError, AttributeError):
        raise ReportFileError(f'{what} (an entry has the wrong type or shape)') from None
    if not results.records:
        raise ReportFileError(f'{what} (it holds no runs)')
    return results
