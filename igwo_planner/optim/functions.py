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
F1-F13, the classic test functions of the GWO paper (Mirjalili et al. 2014, Table 1-2).

All functions are vectorized, ``(n, d) -> (n,)``, with the standard bounds (the same on every
axis) and known global minima, dimension 30 by default. Formulas follow the GWO paper, which
takes them from Yao, Liu & Lin (1999), with two remarks:

* F6 is the *step* function ``sum(floor(x + 0.5) ** 2)`` the papers write. The GWO authors'
  MATLAB code (Get_Functions_details.m), which many papers run, computes
  ``sum(abs(x + 0.5) ** 2)`` instead, a smooth sphere centred at -0.5; Table I's non-integer
  F6 means (e.g. WOA 0.769) can only come from that version, so it is available as
  ``VARIANTS['F6c']`` for the reproduction.
* F7 adds uniform noise in [0, 1) per row; it needs the run's Generator (``rng=`` or
  :meth:`Function.bind`) so a seeded experiment stays bit-for-bit reproducible.

Shifted variants (:meth:`Function.shifted`) move the optimum away from the origin with the
landscape unchanged, ``f_s(x) = f(x - o)``: IGWO's ACP (eq. 8 scales the population centroid
by ``r3 < 1``) and LOBL (eq. 10 with ``k > 1`` shrinks toward the box centre) both pull
agents toward the origin, where most of F1-F13 have their optimum. F8's optimum is already
near the edge of its box and its formula is not bounded below outside the box, so a shift
would change its minimum; F8 is returned unshifted.
"""

from collections.abc import Callable
from dataclasses import dataclass, replace
import math

import numpy as np

Formula = Callable[[np.ndarray], np.ndarray]
SHIFT_SEED = 2026
F8_ARGMIN = 420.968746359982  # argmin of -x sin(sqrt|x|) on [-500, 500]


def _u(x: np.ndarray, a: float, k: float, m: int) -> np.ndarray:
    """Penalty ``u(x, a, k, m)`` of F12/F13, summed over the coordinates."""
    return (k * (np.maximum(x - a, 0.0) ** m + np.maximum(-x - a, 0.0) ** m)).sum(axis=1)


def f1(x: np.ndarray) -> np.ndarray:
    """Sphere."""
    return (x * x).sum(axis=1)


def f2(x: np.ndarray) -> np.ndarray:
    """Schwefel 2.22: sum |x| + prod |x|."""
    ax = np.abs(x)
    return ax.sum(axis=1) + ax.prod(axis=1)


def f3(x: np.ndarray) -> np.ndarray:
    """Schwefel 1.2: sum of squared prefix sums."""
    c = np.cumsum(x, axis=1)
    return (c * c).sum(axis=1)


def f4(x: np.ndarray) -> np.ndarray:
    """Schwefel 2.21: max |x|."""
    return np.abs(x).max(axis=1)


def f5(x: np.ndarray) -> np.ndarray:
    """Generalized Rosenbrock."""
    head, tail = x[:, :-1], x[:, 1:]
    return (100.0 * (tail - head * head) ** 2 + (head - 1.0) ** 2).sum(axis=1)


def f6(x: np.ndarray) -> np.ndarray:
    """Step: sum floor(x + 0.5)^2 (flat plateaus)."""
    return (np.floor(x + 0.5) ** 2).sum(axis=1)


def f6_code(x: np.ndarray) -> np.ndarray:
    """F6 as the GWO reference MATLAB code computes it: sum |x + 0.5|^2."""
    return ((x + 0.5) ** 2).sum(axis=1)


def f7(x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Quartic with noise: sum i x_i^4 + U[0, 1)."""
    i = np.arange(1, x.shape[1] + 1)
    return (i * x ** 4).sum(axis=1) + rng.random(x.shape[0])


def f8(x: np.ndarray) -> np.ndarray:
    """Generalized Schwefel 2.26: sum -x sin(sqrt |x|)."""
    return (-x * np.sin(np.sqrt(np.abs(x)))).sum(axis=1)


def f9(x: np.ndarray) -> np.ndarray:
    """Rastrigin."""
    return (x * x - 10.0 * np.cos(2.0 * np.pi * x) + 10.0).sum(axis=1)


def f10(x: np.ndarray) -> np.ndarray:
    """Ackley."""
    d = x.shape[1]
    return (-20.0 * np.exp(-0.2 * np.sqrt((x * x).sum(axis=1) / d))
            - np.exp(np.cos(2.0 * np.pi * x).sum(axis=1) / d) + 20.0 + math.e)


def f11(x: np.ndarray) -> np.ndarray:
    """Griewank."""
    i = np.sqrt(np.arange(1, x.shape[1] + 1))
    return (x * x).sum(axis=1) / 4000.0 - np.cos(x / i).prod(axis=1) + 1.0


def f12(x: np.ndarray) -> np.ndarray:
    """Generalized penalized function 1 (y = 1 + (x + 1) / 4)."""
    d = x.shape[1]
    y = 1.0 + (x + 1.0) / 4.0
    s = np.sin(np.pi * y)
    body = (10.0 * s[:, 0] ** 2
            + ((y[:, :-1] - 1.0) ** 2 * (1.0 + 10.0 * s[:, 1:] ** 2)).sum(axis=1)
            + (y[:, -1] - 1.0) ** 2)
    return np.pi / d * body + _u(x, 10.0, 100.0, 4)


def f13(x: np.ndarray) -> np.ndarray:
    """Generalized penalized function 2."""
    body = (np.sin(3.0 * np.pi * x[:, 0]) ** 2
            + ((x[:, :-1] - 1.0) ** 2 * (1.0 + np.sin(3.0 * np.pi * x[:, 1:]) ** 2)).sum(axis=1)
            + (x[:, -1] - 1.0) ** 2 * (1.0 + np.sin(2.0 * np.pi * x[:, -1]) ** 2))
    return 0.1 * body + _u(x, 5.0, 100.0, 4)


@dataclass(frozen=True, eq=False)
class Function:
    """
    One benchmark function with its box, dimension and known global minimum.

    ``argmin`` is one global minimiser (F6's is a whole unit cube; its centre is given).
    ``optimum`` is the minimum over the box (for F7 the infimum, the noise being >= 0).
    """

    name: str
    title: str
    kind: str
    low: float
    high: float
    dim: int
    optimum: float
    argmin: np.ndarray
    func: Callable[..., np.ndarray]
    noisy: bool = False
    shift: np.ndarray | None = None

    @property
    def bounds(self) -> np.ndarray:
        """``(dim, 2)`` bounds array, as :func:`igwo_planner.optim.minimize` takes it."""
        return np.tile([self.low, self.high], (self.dim, 1)).astype(float)

    def __call__(self, x: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Evaluate rows of ``x`` (``(n, dim)`` or ``(dim,)``); noisy functions need rng."""
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            return self(x[None], rng)
        if x.shape[1] != self.dim:
            raise ValueError(f'{self.name} takes (n, {self.dim}) rows, got {x.shape}')
        if self.shift is not None:
            x = x - self.shift
        if self.noisy:
            if rng is None:
                raise ValueError(f'{self.name} is noisy: pass rng=, the Generator of the run')
            return self.func(x, rng)
        return self.func(x)

    def bind(self, rng: np.random.Generator | None = None) -> Formula:
        """Return a plain ``(n, d) -> (n,)`` objective (noise drawn from ``rng``)."""
        if not self.noisy:
            return self.__call__
        if rng is None:
            raise ValueError(f'{self.name} is noisy: bind it to the Generator of the run')
        return lambda x: self(x, rng)

    def shifted(self, seed: int = SHIFT_SEED) -> 'Function':
        """
        Return the same landscape with its optimum moved away from the box centre.

        The new minimiser is ``z = centre + s * halfwidth`` with ``|s_j|`` uniform in
        [0.2, 0.6] and a random sign (fixed ``seed``, identical for every function), so it is
        at least 20 % of the half-width from the origin and 40 % from the bounds.
        """
        if self.shift is not None:
            return self
        if self.name == 'F8':
            return replace(self, name='F8s', title=self.title + ' (not shifted)')
        rng = np.random.default_rng(seed)
        s = rng.uniform(0.2, 0.6, self.dim) * rng.choice([-1.0, 1.0], self.dim)
        centre, half = 0.5 * (self.low + self.high), 0.5 * (self.high - self.low)
        z = centre + s * half
        return replace(self, name=self.name + 's', title=self.title + ' (shifted)',
                       shift=z - self.argmin, argmin=z)


def _make(name: str, title: str, kind: str, low: float, high: float, func: Callable,
          argmin: float, dim: int, noisy: bool = False) -> Function:
    """Build a Function; the optimum is 0 except F8's, evaluated at its minimiser."""
    x = np.full(dim, float(argmin))
    optimum = float(func(x[None])[0]) if name == 'F8' else 0.0
    return Function(name, title, kind, low, high, dim, optimum, x, func, noisy)


def suite(dim: int = 30, shifted: bool = False) -> dict[str, Function]:
    """Return F1-F13 (optionally their shifted variants) keyed by name."""
    table = [
        ('F1', 'Sphere', 'unimodal', -100, 100, f1, 0.0),
        ('F2', 'Schwefel 2.22', 'unimodal', -10, 10, f2, 0.0),
        ('F3', 'Schwefel 1.2', 'unimodal', -100, 100, f3, 0.0),
        ('F4', 'Schwefel 2.21', 'unimodal', -100, 100, f4, 0.0),
        ('F5', 'Rosenbrock', 'unimodal', -30, 30, f5, 1.0),
        ('F6', 'Step', 'unimodal', -100, 100, f6, 0.0),
        ('F7', 'Quartic with noise', 'unimodal', -1.28, 1.28, f7, 0.0),
        ('F8', 'Schwefel 2.26', 'multimodal', -500, 500, f8, F8_ARGMIN),
        ('F9', 'Rastrigin', 'multimodal', -5.12, 5.12, f9, 0.0),
        ('F10', 'Ackley', 'multimodal', -32, 32, f10, 0.0),
        ('F11', 'Griewank', 'multimodal', -600, 600, f11, 0.0),
        ('F12', 'Penalized 1', 'multimodal', -50, 50, f12, -1.0),
        ('F13', 'Penalized 2', 'multimodal', -50, 50, f13, 1.0),
    ]
    out = {}
    for name, title, kind, low, high, func, argmin in table:
        bench = _make(name, title, kind, low, high, func, argmin, dim, noisy=name == 'F7')
        if shifted:
            bench = bench.shifted()
        out[bench.name] = bench
    return out


def variants(dim: int = 30) -> dict[str, Function]:
    """Functions outside F1-F13 used by the report: F6c, F6 as the reference code has it."""
    return {'F6c': _make('F6c', 'Step as in GWO reference code (sum |x+0.5|^2)', 'unimodal',
                         -100, 100, f6_code, -0.5, dim)}


FUNCTIONS = suite()
SHIFTED = suite(shifted=True)
VARIANTS = variants()


def get(name: str, dim: int = 30) -> Function:
    """Look a function up by name: 'F1'..'F13', 'F1s'..'F13s' (shifted) or 'F6c'."""
    table = {**suite(dim), **suite(dim, shifted=True), **variants(dim)} if dim != 30 else {
        **FUNCTIONS, **SHIFTED, **VARIANTS}
    if name not in table:
        raise KeyError(f'unknown benchmark {name!r}; known: {", ".join(table)}')
    return table[name]
