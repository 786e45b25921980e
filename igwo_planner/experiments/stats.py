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
The statistics both paper experiments report: mean/std, Mann-Whitney U, win/tie/loss, ranks.

One module, so Table I and Table III call a result significant by one and the same rule.
Samples are minimised quantities (best objective values, path lengths): smaller is better.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.stats import mannwhitneyu, rankdata

#: Two-sided Mann-Whitney U level used for every win/tie/loss and "significantly" call.
LEVEL = 0.05


def mean_std(values: np.ndarray) -> tuple[float, float]:
    """Mean and sample standard deviation (ddof=1, as MATLAB's std; 0 for one value)."""
    with np.errstate(invalid='ignore', over='ignore'):
        return float(np.mean(values)), float(np.std(values, ddof=1)) if len(values) > 1 else 0.0


def p_value(a: np.ndarray, b: np.ndarray) -> float:
    """
    Two-sided Mann-Whitney U p-value of two samples.

    nan when both samples are one and the same constant: there is nothing to rank and
    scipy would warn.  (Two equal non-constant samples give exactly 1.)
    """
    if np.ptp(a) == 0 and np.ptp(b) == 0 and a[0] == b[0]:
        return math.nan
    return float(mannwhitneyu(a, b, alternative='two-sided').pvalue)


def compare(a: np.ndarray, b: np.ndarray) -> tuple[str, float]:
    """Win/tie/loss of sample ``a`` against ``b`` (minimisation) and the two-sided p-value."""
    p = p_value(a, b)
    if math.isnan(p):
        return '=', 1.0
    if p >= LEVEL:
        return '=', p
    return ('+' if np.median(a) < np.median(b) or (np.median(a) == np.median(b)
                                                   and a.mean() < b.mean()) else '-'), p


def ranks(means: dict[str, float]) -> dict[str, int]:
    """Rank by mean, 1 = best; exact ties share the better rank (nan ranks last)."""
    keys = list(means)
    values = np.array([means[k] for k in keys], dtype=float)
    values = np.where(np.isnan(values), np.inf, values)
    return dict(zip(keys, rankdata(values, method='min').astype(int).tolist(), strict=True))
