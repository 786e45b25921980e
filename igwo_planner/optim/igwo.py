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
Improved Grey Wolf Optimizer, the paper's eq. (1)-(10).

Paper: Teng et al., "An Improved Grey Wolf Optimizer Inspired by Advanced Cooperative
Predation for UAV Shortest Path Planning" (section Methodology).

One iteration, in the paper's order (its Fig. 1 flowchart):

1. ACP, eq. (7)-(9): ``X' = r3 * X_mean + gamma * (L - X)`` with ``L = X_alpha`` when
   ``r3 < 0.5`` else ``(X_beta + X_delta) / 2``, and
   ``gamma = 2 exp(r4 ** ((T - t + 1) / T)) sin(2 pi r4)``, ``t = 1 .. T``. ``r3`` and ``r4``
   are one scalar per agent (the paper writes them without vector arrows, and the same
   ``r3`` both picks the branch and scales the centroid, exactly as eq. (8) is written).
2. GWO exploitation, eq. (4)-(6) (:func:`igwo_planner.optim.gwo.hunt`), always replacing.
3. LOBL, eq. (10): ``X' = (a + b) / 2 + (a + b) / (2 k) - X / k`` with ``a, b`` the search
   bounds per dimension.

The paper leaves these open; each is a named option (see :class:`IGWOConfig`) and
docs/results/benchmarks.md measures every choice:

``acp_selection`` / ``lobl_selection`` ('greedy' | 'replace')
    Eq. (8) and (10) are written as assignments (``replace``). Default ``greedy`` (keep the
    trial point only where it is better), because that is how opposition-based learning is
    defined (Tizhoosh 2005: the fitter of a point and its opposite survives) and because
    replacing makes LOBL flip the whole pack to the mirrored side every iteration.
``lens_k`` ('adaptive' | a number > 0)
    The paper gives no value. ``'adaptive'`` is ``k = (1 + (t / T) ** 0.5) ** 10`` (grows
    from ~1 to 1024), the schedule used by lens-imaging-learning variants of swarm
    optimizers: early on the lens point is a near-opposite (exploration), late it is a small
    step toward the centre of the box. A number fixes ``k`` (``k = 1`` is plain opposition).
``leader_refresh`` ('iteration' | 'phase')
    ``iteration`` (default) ranks alpha/beta/delta once per iteration, over every row
    evaluated in it, so the three phases of one iteration share one set of leaders, as the
    single leader update per loop of GWO.m. ``phase`` re-ranks after every evaluated phase
    (GWO's step then already uses what ACP found). The ablation in
    docs/results/benchmarks.md finds ``iteration`` never worse than ``phase`` on F1-F13 and
    better on some shifted functions, hence the default. With ``acp_selection='replace'``
    and ``iteration``, ACP's output is not evaluated at all (its value would never be used).
``boundary`` ('clip' | 'random' | 'none')
    Clip after every phase, before evaluation, as GWO.m does. ``gamma`` reaches +-2e, so ACP
    steps often leave the box; ``none`` reproduces what an unbounded implementation reports
    (F8 values far below F8's bounded minimum, as in the paper's Table I).
``acp`` / ``lobl`` (bool)
    Switch the two strategies off for the ablation; with both off the run is bit-for-bit the
    'gwo' run with the same seed.

Evaluations: ``agents`` initially, then per iteration ``agents`` for each evaluated phase
(3 x agents per iteration by default, against GWO's 1 x agents).
"""

from dataclasses import dataclass

from igwo_planner.optim.base import BOUNDARY_MODES, check_choice, Problem
from igwo_planner.optim.gwo import COEFFICIENT_MODES, first_leaders, hunt, update_leaders
import numpy as np

SELECTION_MODES = ('greedy', 'replace')
REFRESH_MODES = ('iteration', 'phase')


@dataclass(frozen=True)
class IGWOConfig:
    """IGWO choices the paper leaves open (defaults justified in the module docstring)."""

    acp: bool = True
    lobl: bool = True
    acp_selection: str = 'greedy'
    lobl_selection: str = 'greedy'
    lens_k: float | str = 'adaptive'
    leader_refresh: str = 'iteration'
    coefficients: str = 'independent'
    boundary: str = 'clip'

    def __post_init__(self) -> None:
        """Validate the named choices."""
        check_choice('acp_selection', self.acp_selection, SELECTION_MODES)
        check_choice('lobl_selection', self.lobl_selection, SELECTION_MODES)
        check_choice('leader_refresh', self.leader_refresh, REFRESH_MODES)
        check_choice('coefficients', self.coefficients, COEFFICIENT_MODES)
        check_choice('boundary', self.boundary, BOUNDARY_MODES)
        if isinstance(self.lens_k, str):
            check_choice('lens_k', self.lens_k, ('adaptive',))
        elif isinstance(self.lens_k, bool) or not float(self.lens_k) > 0:
            raise ValueError(f"lens_k must be 'adaptive' or a number > 0, got {self.lens_k!r}")

    def k(self, t1: int, total: int) -> float:
        """Lens factor at iteration ``t1`` (1-based) of ``total``."""
        if self.lens_k == 'adaptive':
            return (1.0 + (t1 / total) ** 0.5) ** 10
        return float(self.lens_k)


def cooperative_predation(x: np.ndarray, leaders: np.ndarray, t1: int, total: int,
                          rng: np.random.Generator) -> np.ndarray:
    """ACP trial positions, eq. (7)-(9), for every agent at once (``t1`` is 1-based)."""
    r3, r4 = rng.random((2, x.shape[0]))
    gamma = 2.0 * np.exp(r4 ** ((total - t1 + 1) / total)) * np.sin(2.0 * np.pi * r4)
    centroid = x.mean(axis=0)
    toward = np.where((r3 < 0.5)[:, None], leaders[0], 0.5 * (leaders[1] + leaders[2]))
    return r3[:, None] * centroid + gamma[:, None] * (toward - x)


def lens_opposite(x: np.ndarray, low: np.ndarray, high: np.ndarray, k: float) -> np.ndarray:
    """Lens opposition-based learning points, eq. (10)."""
    centre = 0.5 * (low + high)
    return centre + centre / k - x / k


def run(problem: Problem, config: IGWOConfig) -> None:
    """Run IGWO on ``problem``: ACP, GWO exploitation, LOBL per iteration."""
    shared = config.coefficients == 'shared'
    per_phase = config.leader_refresh == 'phase'
    evaluate_acp = per_phase or config.acp_selection == 'greedy'
    rng = problem.rng
    x = problem.initial()
    f = problem.evaluate(x)
    leaders, scores = first_leaders(x, f)
    total = problem.iterations
    for t in range(total):
        t1 = t + 1
        a = 2.0 - 2.0 * t / total
        seen: list[tuple[np.ndarray, np.ndarray]] = []  # rows evaluated, for 'iteration'
        if config.acp:
            trial = problem.bound(cooperative_predation(x, leaders, t1, total, rng),
                                  config.boundary)
            if evaluate_acp:
                ft = problem.evaluate(trial, _needed_below(config.acp_selection, f, scores))
                x, f = _select(config.acp_selection, x, f, trial, ft)
                if per_phase:
                    leaders, scores = update_leaders(leaders, scores, trial, ft)
                else:
                    seen.append((trial, ft))
            else:
                x = trial
        x = problem.bound(hunt(x, leaders, a, rng, shared), config.boundary)
        f = problem.evaluate(x)
        if per_phase:
            leaders, scores = update_leaders(leaders, scores, x, f)
        else:
            seen.append((x, f))
        if config.lobl:
            trial = problem.bound(
                lens_opposite(x, problem.low, problem.high, config.k(t1, total)),
                config.boundary)
            ft = problem.evaluate(trial, _needed_below(config.lobl_selection, f, scores))
            x, f = _select(config.lobl_selection, x, f, trial, ft)
            if per_phase:
                leaders, scores = update_leaders(leaders, scores, trial, ft)
            else:
                seen.append((trial, ft))
        if seen:
            leaders, scores = update_leaders(leaders, scores,
                                             np.concatenate([rows for rows, _ in seen]),
                                             np.concatenate([vals for _, vals in seen]))
        if problem.end_iteration():
            break


def _needed_below(mode: str, f: np.ndarray, scores: np.ndarray) -> np.ndarray | None:
    """
    Return, per trial row, the value above which its exact value changes nothing, or None.

    Under greedy selection a trial point is kept only if strictly better than its agent's
    ``f``, and it joins the leaders only if strictly better than the third leader's score
    (the archive merges with a stable sort, older leaders first), which is no lower than
    the best-so-far: above both, the point is dropped whatever its value (see
    :meth:`igwo_planner.optim.base.Problem.evaluate`).  Replacing selection keeps every
    trial, so it needs every value.
    """
    if mode != 'greedy':
        return None
    return np.maximum(f, scores[2] if scores.size >= 3 else np.inf)


def _select(mode: str, x: np.ndarray, f: np.ndarray, trial: np.ndarray,
            ft: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Greedy (keep trial rows that are strictly better) or replace selection."""
    if mode == 'replace':
        return trial, ft
    better = ft < f
    return np.where(better[:, None], trial, x), np.where(better, ft, f)
