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
Summaries of measured times for the benches: percentiles that tolerate an empty sample.

A bench whose every trial failed still writes its JSON: the figures of an empty sample are
NaN (``null`` in the JSON), not an exception that loses the failure counts beside them.
"""

from __future__ import annotations

import math

import numpy as np


def percentile(values: list[float], q: float) -> float:
    """Return the q-th percentile of ``values``, NaN for no values."""
    return float(np.percentile(values, q)) if len(values) else math.nan


def time_stats(values: list[float]) -> dict[str, float]:
    """Return median, p10, p90, mean, min, max (seconds) and the count ``n`` of a sample."""
    return {'median_s': percentile(values, 50), 'p10_s': percentile(values, 10),
            'p90_s': percentile(values, 90),
            'mean_s': float(np.mean(values)) if len(values) else math.nan,
            'min_s': min(values, default=math.nan), 'max_s': max(values, default=math.nan),
            'n': len(values)}
