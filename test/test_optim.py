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
The optimizer contract of docs/architecture.md ("Core interfaces"), for all four algorithms.

Determinism, exact evaluation counts, bounds, early stop, initial population, option
validation, and the decomposition IGWO(acp=False, lobl=False) == GWO.
"""

from igwo_planner import optim
from igwo_planner.optim import functions
from igwo_planner.optim import gwo, minimize
import numpy as np
import pytest
from scipy.stats import mannwhitneyu

ALL = ('igwo', 'gwo', 'pso', 'woa')


def sphere(x: np.ndarray) -> np.ndarray:
    """Vectorized sphere, optimum 0 at the origin."""
    return (x ** 2).sum(axis=1)


def shifted_sphere(x: np.ndarray) -> np.ndarray:
    """Sphere with its optimum at 3.0 in every coordinate (away from the box centre)."""
    return ((x - 3.0) ** 2).sum(axis=1)


class Recorder:
    """Objective wrapper that records every batch it is given."""

    def __init__(self, func=sphere) -> None:
        self.func = func
        self.batches: list[np.ndarray] = []

    def __call__(self, x: np.ndarray) -> np.ndarray:
        self.batches.append(x.copy())
        return self.func(x)

    @property
    def rows(self) -> int:
        return sum(b.shape[0] for b in self.batches)


def test_registry_lists_the_four_algorithms() -> None:
    assert tuple(optim.ALGORITHMS) == ALL
    for name in ALL:
        assert 'boundary' in optim.ALGORITHMS[name].options()


@pytest.mark.parametrize('algorithm', ALL)
def test_same_seed_same_result_bit_for_bit(algorithm: str) -> None:
    a = minimize(shifted_sphere, (-10, 10), algorithm, agents=12, iterations=30, seed=7, dim=5)
    b = minimize(shifted_sphere, (-10, 10), algorithm, agents=12, iterations=30, seed=7, dim=5)
    c = minimize(shifted_sphere, (-10, 10), algorithm, agents=12, iterations=30, seed=8, dim=5)
    assert a.x.tobytes() == b.x.tobytes()
    assert a.history.tobytes() == b.history.tobytes()
    assert a.fun == b.fun and a.seed == 7
    assert not np.array_equal(a.history, c.history)


def test_seed_none_reports_a_seed_that_replays_the_run() -> None:
    a = minimize(shifted_sphere, (-10, 10), 'igwo', agents=8, iterations=10, dim=3)
    assert isinstance(a.seed, int)
    b = minimize(shifted_sphere, (-10, 10), 'igwo', agents=8, iterations=10, dim=3, seed=a.seed)
    assert np.array_equal(a.history, b.history)


def test_generator_seed_is_used_and_reported_as_none() -> None:
    a = minimize(sphere, (-1, 1), 'gwo', agents=6, iterations=5, dim=2,
                 seed=np.random.default_rng(3))
    b = minimize(sphere, (-1, 1), 'gwo', agents=6, iterations=5, dim=2,
                 seed=np.random.default_rng(3))
    assert a.seed is None and np.array_equal(a.x, b.x)


@pytest.mark.parametrize(('algorithm', 'options', 'rows_per_iteration'), [
    ('gwo', {}, 1), ('pso', {}, 1), ('woa', {}, 1),
    ('igwo', {}, 3),
    ('igwo', {'acp': False}, 2), ('igwo', {'lobl': False}, 2),
    ('igwo', {'acp': False, 'lobl': False}, 1),
    ('igwo', {'acp_selection': 'replace'}, 2),
    ('igwo', {'acp_selection': 'replace', 'leader_refresh': 'phase'}, 3),
])
def test_evaluations_are_exact(algorithm: str, options: dict, rows_per_iteration: int) -> None:
    rec = Recorder()
    res = minimize(rec, (-5, 5), algorithm, agents=9, iterations=13, seed=1, dim=4, **options)
    assert res.evaluations == rec.rows == 9 + 9 * 13 * rows_per_iteration
    assert res.iterations == 13 == len(res.history)


@pytest.mark.parametrize('options', [
    {'coefficients': 'shared'}, {'acp_selection': 'replace'}, {'lobl_selection': 'replace'},
    {'lens_k': 1.0}, {'lens_k': 'adaptive'}, {'leader_refresh': 'phase'},
    {'boundary': 'random'}, {'acp': False}, {'lobl': False}])
def test_every_igwo_option_keeps_the_contract(options: dict) -> None:
    rec = Recorder(shifted_sphere)
    res = minimize(rec, (-4, 4), 'igwo', agents=10, iterations=30, seed=3, dim=5, **options)
    rows = np.concatenate(rec.batches)
    assert res.evaluations == rec.rows and np.all(np.abs(rows) <= 4)
    assert res.fun == rec.func(res.x[None])[0] < shifted_sphere(np.zeros((1, 5)))[0]
    assert res.options[next(iter(options))] == next(iter(options.values()))


@pytest.mark.parametrize('algorithm', ALL)
@pytest.mark.parametrize('boundary', ['clip', 'random'])
def test_every_evaluated_row_is_inside_the_bounds(algorithm: str, boundary: str) -> None:
    low = np.array([-1.0, 0.0, 2.0])
    high = np.array([1.0, 0.5, 9.0])
    rec = Recorder(shifted_sphere)  # optimum outside the box on two axes: pushes to bounds
    minimize(rec, np.column_stack((low, high)), algorithm, agents=10, iterations=40, seed=2,
             boundary=boundary)
    rows = np.concatenate(rec.batches)
    assert np.all(rows >= low) and np.all(rows <= high)
    if boundary == 'clip':  # clipping must actually happen for this objective
        assert np.any(rows == high[1])


def test_unbounded_mode_lets_igwo_leave_the_box() -> None:
    rec = Recorder(lambda x: -np.abs(x).sum(axis=1))
    minimize(rec, (-1, 1), 'igwo', agents=10, iterations=20, seed=0, dim=3, boundary='none')
    assert np.abs(np.concatenate(rec.batches)).max() > 1.0


@pytest.mark.parametrize('algorithm', ALL)
def test_history_is_best_so_far_and_matches_x(algorithm: str) -> None:
    res = minimize(shifted_sphere, (-10, 10), algorithm, agents=15, iterations=50, seed=4,
                   dim=6)
    assert np.all(np.diff(res.history) <= 0)
    assert res.history[-1] == res.fun == shifted_sphere(res.x[None])[0]
    assert res.fun < shifted_sphere(np.zeros((1, 6)))[0]  # better than the box centre


@pytest.mark.parametrize('algorithm', ALL)
@pytest.mark.parametrize('how', ['return', 'raise'])
def test_callback_stops_the_run(algorithm: str, how: str) -> None:
    seen: list[optim.IterationState] = []

    def callback(state: optim.IterationState) -> bool:
        seen.append(state)
        if state.iteration == 5:
            if how == 'raise':
                raise StopIteration
            return True
        return False

    res = minimize(sphere, (-3, 3), algorithm, agents=8, iterations=100, seed=1, dim=2,
                   callback=callback)
    per_iteration = 3 if algorithm == 'igwo' else 1
    assert res.stopped_early and res.iterations == 5 and len(res.history) == 5
    assert res.evaluations == 8 + 5 * 8 * per_iteration
    assert [s.iteration for s in seen] == [1, 2, 3, 4, 5]
    assert [s.fun for s in seen] == list(res.history)
    assert seen[-1].evaluations == res.evaluations
    assert np.array_equal(seen[-1].x, res.x)


def test_callback_returning_none_does_not_stop() -> None:
    res = minimize(sphere, (-3, 3), 'gwo', agents=5, iterations=7, seed=1, dim=2,
                   callback=lambda state: None)
    assert not res.stopped_early and res.iterations == 7


@pytest.mark.parametrize('algorithm', ALL)
def test_initial_population_is_used_and_rest_is_unchanged(algorithm: str) -> None:
    free = Recorder()
    minimize(free, (-5, 5), algorithm, agents=6, iterations=0, seed=3, dim=2)
    seeded = Recorder()
    start = np.array([[0.0, 0.0], [9.0, -9.0]])  # second row is clipped to the bounds
    res = minimize(seeded, (-5, 5), algorithm, agents=6, iterations=0, seed=3, dim=2,
                   initial_population=start)
    first = seeded.batches[0]
    assert np.array_equal(first[0], [0.0, 0.0]) and np.array_equal(first[1], [5.0, -5.0])
    assert np.array_equal(first[2:], free.batches[0][2:])
    assert res.fun == 0.0 and res.iterations == 0 and res.evaluations == 6


def test_seeded_optimum_is_never_lost() -> None:
    res = minimize(shifted_sphere, (-10, 10), 'igwo', agents=10, iterations=20, seed=5,
                   dim=3, initial_population=np.full((1, 3), 3.0))
    assert res.fun == 0.0


@pytest.mark.parametrize('leader_refresh', ['phase', 'iteration'])
def test_igwo_without_acp_and_lobl_is_gwo(leader_refresh: str) -> None:
    a = minimize(shifted_sphere, (-10, 10), 'igwo', agents=10, iterations=40, seed=11, dim=4,
                 acp=False, lobl=False, leader_refresh=leader_refresh)
    b = minimize(shifted_sphere, (-10, 10), 'gwo', agents=10, iterations=40, seed=11, dim=4)
    assert a.history.tobytes() == b.history.tobytes() and a.evaluations == b.evaluations


def test_leader_update_demotes_old_leaders() -> None:
    leaders = np.array([[1.0], [2.0], [3.0]])
    scores = np.array([1.0, 2.0, 3.0])
    new, new_scores = gwo.update_leaders(leaders, scores, np.array([[9.0], [8.0]]),
                                         np.array([5.0, 0.5]))
    assert new_scores.tolist() == [0.5, 1.0, 2.0]
    assert new[:, 0].tolist() == [8.0, 1.0, 2.0]  # old alpha is now beta, old beta delta
    same, _ = gwo.update_leaders(leaders, scores, np.array([[7.0]]), np.array([1.0]))
    assert same[:, 0].tolist() == [1.0, 7.0, 2.0]  # a tie does not displace the old alpha


def test_nan_objective_values_are_treated_as_worst() -> None:
    def nan_left(x: np.ndarray) -> np.ndarray:
        return np.where(x[:, 0] < 0, np.nan, sphere(x))

    res = minimize(nan_left, (-1, 1), 'igwo', agents=10, iterations=10, seed=0, dim=2)
    assert np.isfinite(res.fun) and res.x[0] >= 0


@pytest.mark.parametrize(('kwargs', 'error'), [
    ({'algorithm': 'cmaes'}, ValueError),
    ({'algorithm': 'gwo', 'acp': True}, TypeError),
    ({'algorithm': 'igwo', 'lens_k': 0}, ValueError),
    ({'algorithm': 'igwo', 'acp_selection': 'sometimes'}, ValueError),
    ({'algorithm': 'gwo', 'agents': 2}, ValueError),
    ({'algorithm': 'pso', 'iterations': -1}, ValueError),
    ({'algorithm': 'woa', 'initial_population': np.zeros((41, 2))}, ValueError),
    ({'algorithm': 'woa', 'initial_population': np.zeros((1, 3))}, ValueError),
    ({'algorithm': 'igwo', 'seed': 1.5}, TypeError),
])
def test_invalid_arguments_are_rejected(kwargs: dict, error: type) -> None:
    with pytest.raises(error):
        minimize(sphere, (-1, 1), dim=2, **{'iterations': 1, **kwargs})


@pytest.mark.parametrize('bounds', [[(1, 1)], [(0, np.inf)], np.zeros((2, 3))])
def test_invalid_bounds_are_rejected(bounds) -> None:
    with pytest.raises(ValueError):
        minimize(sphere, bounds, iterations=1)


def test_bounds_forms_agree() -> None:
    a = minimize(sphere, [(-2, 2)] * 3, 'gwo', agents=5, iterations=5, seed=1)
    b = minimize(sphere, (-2, 2), 'gwo', agents=5, iterations=5, seed=1, dim=3)
    c = minimize(sphere, (np.full(3, -2.0), np.full(3, 2.0)), 'gwo', agents=5, iterations=5,
                 seed=1, dim=3)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.x, c.x)


@pytest.mark.parametrize('name', ['F1', 'F10'])
def test_igwo_beats_gwo_over_10_seeds(name: str) -> None:
    """The paper's headline on two of its functions, at its own budget (40 x 200)."""
    bench = functions.FUNCTIONS[name]
    finals = {alg: [minimize(bench, bench.bounds, alg, seed=seed).fun for seed in range(10)]
              for alg in ('igwo', 'gwo')}
    assert max(finals['igwo']) < min(finals['gwo'])
    assert mannwhitneyu(finals['igwo'], finals['gwo'], alternative='less').pvalue < 0.01
