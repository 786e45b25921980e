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

"""F1-F13: optima, values, shifts, F7's noise, lookup (igwo_planner.optim.functions)."""

from igwo_planner.optim import functions
import numpy as np
import pytest
from scipy.optimize import rosen

ALL = {**functions.FUNCTIONS, **functions.SHIFTED, **functions.VARIANTS}
BOUNDS = {'F1': 100, 'F2': 10, 'F3': 100, 'F4': 100, 'F5': 30, 'F6': 100, 'F7': 1.28,
          'F8': 500, 'F9': 5.12, 'F10': 32, 'F11': 600, 'F12': 50, 'F13': 50}


def test_suite_is_f1_to_f13_in_30_dimensions_with_standard_bounds() -> None:
    assert list(functions.FUNCTIONS) == [f'F{i}' for i in range(1, 14)]
    for name, bench in functions.FUNCTIONS.items():
        assert bench.dim == 30 and bench.bounds.shape == (30, 2)
        assert bench.low == -BOUNDS[name] and bench.high == BOUNDS[name]
    assert functions.FUNCTIONS['F8'].optimum == pytest.approx(-418.9828872724 * 30, abs=1e-6)


@pytest.mark.parametrize('name', list(ALL))
def test_value_at_the_known_optimum(name: str) -> None:
    bench = ALL[name]
    rng = np.random.default_rng(0)
    value = bench(bench.argmin, rng)[0]
    if bench.noisy:
        assert 0.0 <= value - bench.optimum < 1.0
    else:
        assert value == pytest.approx(bench.optimum, abs=1e-12)


@pytest.mark.parametrize('name', list(ALL))
def test_no_random_point_beats_the_optimum(name: str) -> None:
    bench = ALL[name]
    rng = np.random.default_rng(1)
    x = bench.low + rng.random((3000, bench.dim)) * (bench.high - bench.low)
    near = bench.argmin + rng.normal(0.0, 1e-3 * (bench.high - bench.low), (500, bench.dim))
    near = np.clip(near, bench.low, bench.high)
    values = bench(np.concatenate((x, near)), rng)
    assert values.shape == (3500,)
    assert values.min() >= bench.optimum - 1e-9


def test_f8_local_minimiser_is_the_1d_minimum_on_the_box() -> None:
    t = np.linspace(-500, 500, 2_000_001)
    one_d = -t * np.sin(np.sqrt(np.abs(t)))
    assert one_d.min() == pytest.approx(functions.FUNCTIONS['F8'].optimum / 30, abs=1e-6)


def test_hand_checked_values() -> None:
    f = functions.FUNCTIONS
    ones = np.ones((1, 30))
    assert f['F1'](ones)[0] == 30
    assert f['F2'](ones)[0] == 31
    assert f['F3'](ones)[0] == sum(i * i for i in range(1, 31))
    assert f['F4'](np.arange(30.0)[None] - 20)[0] == 20
    assert f['F6'](np.full((1, 30), 0.49))[0] == 0 and f['F6'](np.full((1, 30), 0.5))[0] == 30
    assert f['F9'](ones)[0] == pytest.approx(30.0)
    assert f['F11'](np.zeros((1, 30)))[0] == 0.0
    assert functions.VARIANTS['F6c'](np.zeros((1, 30)))[0] == pytest.approx(7.5)


def test_rosenbrock_matches_scipy() -> None:
    x = np.random.default_rng(2).uniform(-30, 30, (20, 30))
    assert np.allclose(functions.FUNCTIONS['F5'](x), [rosen(row) for row in x])


@pytest.mark.parametrize('name', [n for n in functions.FUNCTIONS if n != 'F7'])
def test_vectorized_rows_equal_single_rows(name: str) -> None:
    bench = functions.FUNCTIONS[name]
    x = np.random.default_rng(3).uniform(bench.low, bench.high, (7, bench.dim))
    together = bench(x)
    assert np.array_equal(together, np.concatenate([bench(row) for row in x]))


def test_penalty_terms_apply_outside_their_band() -> None:
    inside = np.full((1, 30), 1.0)
    outside = inside.copy()
    outside[0, 0] = 12.0  # F13 penalty band |x| <= 5: u = 100 (12 - 5)^4
    f13 = functions.FUNCTIONS['F13']
    assert f13(outside)[0] - f13(inside)[0] > 100 * 7 ** 4 - 1


def test_f7_noise_is_reproducible_and_needs_a_generator() -> None:
    f7 = functions.FUNCTIONS['F7']
    x = np.zeros((5, 30))
    a = f7(x, np.random.default_rng(9))
    b = f7.bind(np.random.default_rng(9))(x)
    assert np.array_equal(a, b) and np.all((a >= 0) & (a < 1)) and len(set(a)) == 5
    with pytest.raises(ValueError):
        f7(x)


@pytest.mark.parametrize('name', [f'F{i}' for i in range(1, 14) if i != 8])
def test_shifted_variant_moves_the_optimum_and_keeps_the_landscape(name: str) -> None:
    base, moved = functions.FUNCTIONS[name], functions.SHIFTED[name + 's']
    half = 0.5 * (base.high - base.low)
    assert np.all(np.abs(moved.argmin) >= 0.2 * half - 1e-9)
    assert np.all(np.abs(moved.argmin) <= 0.6 * half + 1e-9)
    x = np.random.default_rng(4).uniform(base.low, base.high, (6, 30)) * 0.2
    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    assert np.allclose(moved(x + moved.shift, rng_a), base(x, rng_b))


def test_f8_is_not_shifted() -> None:
    assert functions.SHIFTED['F8s'].shift is None
    assert functions.SHIFTED['F8s'].optimum == functions.FUNCTIONS['F8'].optimum


def test_lookup_and_other_dimensions() -> None:
    assert functions.get('F10s').name == 'F10s'
    small = functions.get('F5', dim=4)
    assert small.dim == 4 and small(np.ones(4))[0] == 0.0
    with pytest.raises(KeyError):
        functions.get('F99')
    with pytest.raises(ValueError):
        functions.FUNCTIONS['F1'](np.zeros((2, 3)))
