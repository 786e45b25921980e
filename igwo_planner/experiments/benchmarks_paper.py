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
The paper's Table I as printed, and the checks of what it can and cannot be.

Kept apart from the runs: these are the paper's numbers and what we say about them
(misprints, an impossible entry, a claim its own table contradicts), not our results.
"""

import math

from igwo_planner.experiments.report import ALGORITHM_NAMES, fmt
from igwo_planner.optim import functions
import numpy as np

PAPER_ORDER = ('igwo', 'pso', 'gwo', 'woa')  # row order of the paper's Table I

# The paper's Table I: (avg, std) per function and algorithm, as printed.
PAPER_TABLE_I: dict[str, dict[str, tuple[float, float]]] = {
    'F1': {'igwo': (1.94e-76, 8.96e-76), 'pso': (6.80e-3, 1.86e-2),
           'gwo': (3.07e-10, 2.73e-10), 'woa': (6.03e-29, 2.49e-28)},
    'F2': {'igwo': (2.45e-20, 1.23e-39), 'pso': (7.9e-2, 8.30e-2),
           'gwo': (1.06e-06, 3.94e-07), 'woa': (1.07e-20, 3.07e-20)},
    'F3': {'igwo': (1.91e-62, 1.05e-61), 'pso': (3.89e+2, 1.95e+2),
           'gwo': (1.30e+0, 1.54e+0), 'woa': (6.45e+4, 1.72e+4)},
    'F4': {'igwo': (1.41e-38, 4.44e-38), 'pso': (3.80e+0, 1.61e+0),
           'gwo': (1.80e-2, 1.08e-2), 'woa': (5.69e+1, 2.69e+1)},
    'F5': {'igwo': (2.73e+1, 7.20e-1), 'pso': (9.28e+1, 1.11e+2),
           'gwo': (2.75e+1, 7.07e-1), 'woa': (2.86e+1, 2.69e-1)},
    'F6': {'igwo': (8.67e-1, 3.33e-1), 'pso': (4.38e-3, 9.43e-3),
           'gwo': (1.07e+0, 3.82e-1), 'woa': (7.69e-1, 2.40e-1)},
    'F7': {'igwo': (2.90e-4, 2.53e-4), 'pso': (2.88e-2, 1.33e-2),
           'gwo': (4.23e-3, 1.71e-3), 'woa': (9.98e-3, 1.46e-2)},
    'F8': {'igwo': (-1.63e+6, 1.87e+6), 'pso': (-6.84e-3, 8.04e+2),
           'gwo': (-5.68e+3, 1.05e+1), 'woa': (-9.68e+3, 1.64e+3)},
    'F9': {'igwo': (0.0, 0.0), 'pso': (4.62e+1, 1.11e+1),
           'gwo': (1.05e+1, 5.96e+0), 'woa': (3.31e-2, 1.82e-1)},
    'F10': {'igwo': (4.44e-6, 0.0), 'pso': (9.62e-1, 8.2e-1),
            'gwo': (4.12e-6, 1.92e-6), 'woa': (1.02e-14, 5.35e-15)},
    'F11': {'igwo': (0.0, 0.0), 'pso': (2.14e-2, 2.25e-2),
            'gwo': (8.63e-3, 1.41e-2), 'woa': (3.65e-2, 1.40e-1)},
    'F12': {'igwo': (4.29e-2, 2.05e-2), 'pso': (1.79e-1, 2.67e-1),
            'gwo': (5.48e-2, 2.45e-2), 'woa': (6.18e-2, 9.48e-2)},
    'F13': {'igwo': (7.22e-1, 2.67e-1), 'pso': (2.81e-1, 7.58e-1),
            'gwo': (8.66e-1, 2.12e-1), 'woa': (7.52e-1, 3.16e-1)},
}
# Readings of Table I entries that are evidently misprinted (see paper_checks): F10 IGWO
# "4.44E-6" with std 0 is the double-precision value of Ackley at the origin, 4.44E-16.
PAPER_READINGS = {('F10', 'igwo'): 4.44e-16}
PAPER_IMPOSSIBLE = {('F8', 'igwo')}  # below F8's bounded minimum
PAPER_CLAIM_IGWO_FIRST = ('F1', 'F2', 'F3', 'F4', 'F5', 'F7', 'F9', 'F10', 'F11', 'F12')
PAPER_RUNS = 30
PAPER_PROTOCOL = (PAPER_RUNS, 40, 200, 30)  # Table I: runs, agents, iterations, dim


def paper_key(fn: str) -> str | None:
    """Which Table I column our function is compared with (F6c stands in for F6)."""
    if fn == 'F6c':
        return 'F6'
    if fn == 'F6':
        return None
    return fn if fn in PAPER_TABLE_I else None


def expected_initial_best(function: str, agents: int, dim: int, trials: int = 200) -> float:
    """Mean best value of ``agents`` uniform random points: what any elitist run beats."""
    bench = functions.get(function, dim)
    rng = np.random.default_rng(12345)
    x = bench.low + rng.random((trials * agents, dim)) * (bench.high - bench.low)
    return float(bench(x, rng).reshape(trials, agents).min(axis=1).mean())


def paper_checks() -> list[str]:
    """
    Flag Table I entries that cannot, or can hardly, come from a bounded 30-run experiment.

    Three-significant-digit rounding of the printed values is allowed for.
    """
    notes = []
    n, dim, agents = PAPER_RUNS, 30, 40  # Table I's protocol, whatever this run used
    for fn, row in PAPER_TABLE_I.items():
        bench = functions.get(fn, dim)
        init = expected_initial_best(fn, agents, dim)
        for alg, (avg, std) in row.items():
            name = ALGORITHM_NAMES[alg]
            hi_avg = max(avg * (1 - 5e-3), avg * (1 + 5e-3))
            lo_std = std * (1 - 5e-3)
            if hi_avg < bench.optimum:
                notes.append(
                    f'**{fn} {name} avg = {fmt(avg)} is below the global minimum of {fn} on '
                    f'its box ({bench.optimum:.1f}).** No run that keeps its agents inside '
                    f'[{bench.low:g}, {bench.high:g}]^{dim} can report it; it needs points '
                    'far outside the box. Our IGWO with `boundary="none"` (no bound '
                    'handling) shows the mechanism (see the F8 section).')
            elif std > 0 and lo_std > math.sqrt(n) * (hi_avg - bench.optimum):
                notes.append(
                    f'{fn} {name}: std {fmt(std)} > sqrt(30) x (avg - min) = '
                    f'{fmt(math.sqrt(n) * (avg - bench.optimum))}: impossible for 30 values '
                    f'>= {bench.optimum:g} with that mean.')
            if 0 < std < 2.3e-16 * abs(avg):
                notes.append(
                    f'{fn} {name}: std {fmt(std)} is {std / abs(avg):.0E} of the mean '
                    f'{fmt(avg)}, below double-precision resolution (2.2E-16): 30 values '
                    'cannot differ by less than one unit in the last place, so the std is '
                    'either exactly 0 or >= ~1E-16 x mean. Likely a typo.')
            if avg > init and avg > bench.optimum:
                notes.append(
                    f'{fn} {name}: avg {fmt(avg)} is worse than the mean best of '
                    f'{agents} uniform random points ({fmt(init)}), i.e. '
                    'worse than the initial population of an elitist run. Implausible '
                    '(sign or exponent typo?).')
    firsts = {fn: min(row, key=lambda a: row[a][0]) for fn, row in PAPER_TABLE_I.items()}
    contradicted = [fn for fn in PAPER_CLAIM_IGWO_FIRST if firsts[fn] != 'igwo']
    for fn in contradicted:
        row = PAPER_TABLE_I[fn]
        better = [ALGORITHM_NAMES[a] for a in row if row[a][0] < row['igwo'][0]]
        values = '; '.join(f'{ALGORITHM_NAMES[a]} {fmt(row[a][0])}' for a in row)
        notes.append(f'The text says IGWO ranks first on {fn}, but in Table I '
                     f'{", ".join(better)} has a lower avg ({values}).')
    notes.append(
        'F10 IGWO 4.44E-6 with std 0: thirty identical values. Ackley evaluated at the origin '
        'in double precision gives exactly 4.44E-16 (our IGWO reaches it in every run), so '
        '"E-6" is very likely a typo for "E-16"; with E-16 the text\'s claim that IGWO '
        'ranks first on F10 holds.')
    notes.append(
        'F6: the papers write the step function sum(floor(x+0.5)^2), whose values are '
        "integers, but Table I's F6 means (e.g. WOA 0.769, PSO 4.38E-3) are not multiples "
        "of 1/30. They match the GWO authors' code, sum(|x+0.5|^2) (a sphere centred at "
        '-0.5, our F6c). We report both; the paper columns are compared with F6c.')
    notes.append(
        'F8 GWO std 1.05E+1 is unusually small for Schwefel 2.26 (our GWO: std ~ 1E+3 over '
        '30 runs) but not impossible.')
    return notes
