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
Bookkeeping shared by every algorithm: bounds, seeding, evaluation count, history, stop.

An algorithm module only implements its update rules; :class:`Problem` owns everything the
contract in docs/architecture.md ("Core interfaces") promises (exact evaluation count,
best-so-far over every evaluated row, one callback per iteration, early stop), so the four
algorithms cannot drift apart on those points.
"""

from collections.abc import Callable
import math
from typing import Any

from igwo_planner.optim.result import IterationState, OptimizeResult
import numpy as np


Objective = Callable[[np.ndarray], np.ndarray]
BOUNDARY_MODES = ('clip', 'random', 'none')


def parse_bounds(bounds: Any, dim: int | None) -> tuple[np.ndarray, np.ndarray]:
    """
    Return ``(low, high)`` float arrays of shape ``(d,)``.

    ``bounds`` is a ``(d, 2)`` array, or with ``dim=`` a ``(low, high)`` pair whose items are
    scalars or ``(dim,)`` arrays.
    """
    if dim is not None:
        if isinstance(dim, bool) or int(dim) != dim or dim < 1:
            raise ValueError(f'dim must be a positive integer, got {dim!r}')
        dim = int(dim)
        arr = np.asarray(bounds, dtype=float)
        if arr.shape == (dim, 2):
            low, high = arr[:, 0], arr[:, 1]
        elif arr.shape[:1] == (2,) and arr.ndim <= 2:
            low = np.broadcast_to(arr[0], (dim,))
            high = np.broadcast_to(arr[1], (dim,))
        else:
            raise ValueError(f'bounds with dim={dim} must be (low, high) or ({dim}, 2); '
                             f'got shape {arr.shape}')
    else:
        arr = np.asarray(bounds, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
            raise ValueError('bounds must be a (d, 2) array, or (low, high) together with '
                             f'dim=; got shape {arr.shape}')
        low, high = arr[:, 0], arr[:, 1]
    low = np.array(low, dtype=float)
    high = np.array(high, dtype=float)
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        raise ValueError('bounds must be finite')
    if np.any(high <= low):
        raise ValueError('every lower bound must be strictly below its upper bound')
    return low, high


def make_rng(seed: Any) -> tuple[np.random.Generator, int | None]:
    """
    Return the run's Generator and the integer that reproduces it.

    ``None`` draws a fresh 128-bit seed from OS entropy and reports it, so every run can be
    replayed; a Generator passed in is used as is (and consumed) and reported as ``None``.
    """
    if isinstance(seed, np.random.Generator):
        return seed, None
    if seed is None:
        seed = int(np.random.SeedSequence().entropy)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f'seed must be an int, a numpy Generator or None, got {seed!r}')
    seed = int(seed)
    if seed < 0:
        raise ValueError(f'seed must be non-negative, got {seed}')
    return np.random.default_rng(seed), seed


class Problem:
    """
    One run: objective, bounds, Generator, counters and the stop logic.

    ``evaluate`` is the only way an algorithm may call the objective: it counts the rows,
    maps NaN to +inf (so comparisons and sorting stay total) and keeps the best-so-far over
    every evaluated row. ``end_iteration`` records the history and runs the callback.
    """

    def __init__(self, func: Objective, low: np.ndarray, high: np.ndarray, agents: int,
                 iterations: int, rng: np.random.Generator,
                 callback: Callable[[IterationState], Any] | None,
                 initial_population: np.ndarray | None) -> None:
        self.func = func
        self.low = low
        self.high = high
        self.span = high - low
        self.dim = low.shape[0]
        self.agents = agents
        self.iterations = iterations
        self.rng = rng
        self.callback = callback
        self.evaluations = 0
        self.iteration = 0
        self.best_f = math.inf
        self.best_x: np.ndarray | None = None
        self.history: list[float] = []
        self.stopped_early = False
        self._initial = initial_population

    def initial(self) -> np.ndarray:
        """
        Return the starting ``(agents, d)`` population, uniform in the bounds.

        All ``agents`` rows are always drawn, then the first ``k`` are overwritten by the
        caller's ``initial_population`` (clipped to the bounds), so the random agents are the
        same with or without seeding.
        """
        x = self.low + self.rng.random((self.agents, self.dim)) * self.span
        if self._initial is not None:
            k = self._initial.shape[0]
            x[:k] = np.minimum(np.maximum(self._initial, self.low), self.high)
        return x

    def evaluate(self, x: np.ndarray, above: np.ndarray | None = None) -> np.ndarray:
        """
        Evaluate the rows of ``x``, count them and update the best-so-far.

        ``above`` (n,): the algorithm only needs row i's value when it is at most
        ``above[i]`` (no more than the best-so-far's, nor than any value it compares it
        with); an objective whose ``prunes`` attribute is true is given it and may then
        return any larger value for such a row, at less cost.  The others ignore it.
        """
        n = x.shape[0]
        f = np.asarray(self.func(x, above=above) if above is not None and getattr(
            self.func, 'prunes', False) else self.func(x), dtype=float)
        if f.shape != (n,):
            if f.size != n:
                raise ValueError(f'objective returned shape {f.shape} for {n} rows; '
                                 f'expected ({n},)')
            f = f.reshape(n)
        self.evaluations += n
        nan = np.isnan(f)
        if nan.any():
            f = np.where(nan, np.inf, f)
        i = int(np.argmin(f))
        if f[i] < self.best_f or self.best_x is None:
            self.best_f = float(f[i])
            self.best_x = x[i].copy()
        return f

    def bound(self, x: np.ndarray, mode: str) -> np.ndarray:
        """
        Apply a boundary mode to ``x`` in place and return it.

        ``clip`` puts a violating coordinate on the violated bound (what the reference
        GWO/WOA MATLAB codes do); ``random`` redraws it uniformly in the bounds; ``none``
        leaves the search unbounded (diagnostic only: it is how a run can report F8 values
        below the function's bounded minimum).
        """
        if mode == 'clip':
            np.maximum(x, self.low, out=x)
            np.minimum(x, self.high, out=x)
        elif mode == 'random':
            bad = (x < self.low) | (x > self.high)
            count = int(bad.sum())
            if count:
                low = np.broadcast_to(self.low, x.shape)[bad]
                span = np.broadcast_to(self.span, x.shape)[bad]
                x[bad] = low + self.rng.random(count) * span
        elif mode != 'none':
            raise ValueError(f'unknown boundary mode {mode!r}; choose from {BOUNDARY_MODES}')
        return x

    def end_iteration(self) -> bool:
        """Close one iteration: record history, call the callback; True means stop."""
        self.iteration += 1
        self.history.append(self.best_f)
        if self.callback is None:
            return False
        state = IterationState(iteration=self.iteration, fun=self.best_f,
                               x=self.best_x.copy(), evaluations=self.evaluations)
        try:
            stop = self.callback(state)
        except StopIteration:
            stop = True
        if stop is not None and bool(stop):
            self.stopped_early = True
            return True
        return False

    def result(self, algorithm: str, seed: int | None, options: dict) -> OptimizeResult:
        """Package the run as an :class:`OptimizeResult`."""
        return OptimizeResult(x=self.best_x.copy(), fun=self.best_f,
                              history=np.array(self.history, dtype=float),
                              evaluations=self.evaluations, iterations=self.iteration,
                              algorithm=algorithm, seed=seed,
                              stopped_early=self.stopped_early, options=options)


def check_choice(name: str, value: Any, choices: tuple) -> None:
    """Raise a one-line ValueError when an option is not one of its named choices."""
    if value not in choices:
        raise ValueError(f'{name} must be one of {choices}, got {value!r}')
