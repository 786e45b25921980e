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
Population optimizers behind one scipy-like entry point, :func:`minimize`.

Each algorithm lives in its own module (update rules + one frozen config dataclass holding
its hyper-parameters) and is registered here by name; :class:`~igwo_planner.optim.base.Problem`
does the bookkeeping every algorithm shares. Contract: docs/architecture.md, "Core interfaces".

>>> import numpy as np
>>> from igwo_planner.optim import minimize
>>> res = minimize(lambda x: (x ** 2).sum(axis=1), (-5, 5), dim=3, seed=1, iterations=50)
>>> res.evaluations    # 40 initial + 3 phases x 40 agents x 50 iterations
6040
"""

from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from types import MappingProxyType
from typing import Any

from igwo_planner.optim import gwo, igwo, pso, woa
from igwo_planner.optim.base import make_rng, parse_bounds, Problem
from igwo_planner.optim.result import IterationState, OptimizeResult
import numpy as np

__all__ = ['ALGORITHMS', 'Algorithm', 'IterationState', 'OptimizeResult', 'minimize',
           'register']


@dataclass(frozen=True)
class Algorithm:
    """A registered optimizer: its config dataclass and its run function."""

    name: str
    config: type
    run: Callable[[Problem, Any], None]
    min_agents: int
    summary: str

    def options(self) -> tuple[str, ...]:
        """Names of the keyword options ``minimize`` accepts for this algorithm."""
        return tuple(field.name for field in fields(self.config))


_REGISTRY: dict[str, Algorithm] = {}
ALGORITHMS = MappingProxyType(_REGISTRY)


def register(name: str, config: type, run: Callable[[Problem, Any], None], *,
             min_agents: int = 1, summary: str = '') -> None:
    """Register an algorithm under ``name`` (used for the four built-ins)."""
    if name in _REGISTRY:
        raise ValueError(f'algorithm {name!r} is already registered')
    _REGISTRY[name] = Algorithm(name, config, run, min_agents, summary)


register('igwo', igwo.IGWOConfig, igwo.run, min_agents=3,
         summary='Improved GWO: ACP + GWO + LOBL (the paper, eq. 1-10)')
register('gwo', gwo.GWOConfig, gwo.run, min_agents=3,
         summary='Grey Wolf Optimizer (Mirjalili et al. 2014)')
register('pso', pso.PSOConfig, pso.run,
         summary='Particle Swarm Optimization, inertia weight (Kennedy & Eberhart 1995)')
register('woa', woa.WOAConfig, woa.run,
         summary='Whale Optimization Algorithm (Mirjalili & Lewis 2016)')


def minimize(func: Callable[[np.ndarray], np.ndarray], bounds: Any, algorithm: str = 'igwo',
             agents: int = 40, iterations: int = 200, seed: Any = None,
             callback: Callable[[IterationState], Any] | None = None, *,
             dim: int | None = None, initial_population: Any = None,
             **options: Any) -> OptimizeResult:
    """
    Minimize a vectorized objective over a box.

    Parameters
    ----------
    func
        ``(n, d)`` float array -> ``(n,)`` values. NaN is treated as +inf. It must not
        modify its argument (the rows may be kept as leaders).
    bounds
        ``(d, 2)`` array of ``[low, high]`` rows, or ``(low, high)`` together with ``dim=``.
    dim
        Number of variables when ``bounds`` is a ``(low, high)`` pair.
    algorithm
        A name in :data:`ALGORITHMS`: 'igwo', 'gwo', 'pso', 'woa'.
    agents, iterations
        Population size and number of iterations (0 = evaluate the initial population only).
    seed
        int, ``numpy.random.Generator`` or None; the same int gives the same result bit for
        bit. With None a fresh seed is drawn and reported in ``result.seed``.
    callback
        Called once per iteration with an :class:`IterationState`; returning True or raising
        StopIteration stops the run (``result.stopped_early`` is then True).
    initial_population
        Optional ``(k, d)`` array, ``k <= agents``: the first ``k`` agents start there
        (clipped to the bounds); the others are uniform in the bounds.
    **options
        Fields of the algorithm's config dataclass (e.g. ``acp=False`` or
        ``lens_k=2.0`` for 'igwo'); an unknown name raises TypeError.

    """
    spec = ALGORITHMS.get(algorithm)
    if spec is None:
        raise ValueError(f'unknown algorithm {algorithm!r}; choose from {tuple(ALGORITHMS)}')
    unknown = sorted(set(options) - set(spec.options()))
    if unknown:
        raise TypeError(f'{algorithm} has no option(s) {", ".join(unknown)}; '
                        f'valid: {", ".join(spec.options())}')
    config = spec.config(**options)
    low, high = parse_bounds(bounds, dim)
    if isinstance(agents, bool) or int(agents) != agents or agents < spec.min_agents:
        raise ValueError(f'{algorithm} needs an integer agents >= {spec.min_agents}, '
                         f'got {agents!r}')
    if isinstance(iterations, bool) or int(iterations) != iterations or iterations < 0:
        raise ValueError(f'iterations must be an integer >= 0, got {iterations!r}')
    init = None
    if initial_population is not None:
        init = np.array(initial_population, dtype=float, ndmin=2)
        if init.ndim != 2 or init.shape[1] != low.shape[0]:
            raise ValueError(f'initial_population must be (k, {low.shape[0]}), '
                             f'got {init.shape}')
        if init.shape[0] > agents:
            raise ValueError(f'initial_population has {init.shape[0]} rows but agents is '
                             f'{agents}')
        if not np.all(np.isfinite(init)):
            raise ValueError('initial_population must be finite')
    rng, seed_used = make_rng(seed)
    problem = Problem(func, low, high, int(agents), int(iterations), rng, callback, init)
    spec.run(problem, config)
    if problem.best_x is None:  # iterations == 0 and the algorithm did not evaluate
        problem.evaluate(problem.initial())
    return problem.result(algorithm, seed_used, asdict(config))
