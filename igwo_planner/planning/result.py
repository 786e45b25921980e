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
What a plan returns: :class:`PlanResult`, and why it ended, :class:`Reason`.

Kept apart from the pipeline so the ROS shell and the CLI can name the result types
without reading how a plan is made.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
import math

import numpy as np


class Reason(str, Enum):
    """Why a plan ended, in the vocabulary of Nav2's ComputePathToPose error codes."""

    NONE = 'NONE'
    START_OUTSIDE_MAP = 'START_OUTSIDE_MAP'
    GOAL_OUTSIDE_MAP = 'GOAL_OUTSIDE_MAP'
    START_OCCUPIED = 'START_OCCUPIED'
    GOAL_OCCUPIED = 'GOAL_OCCUPIED'
    NO_VALID_PATH = 'NO_VALID_PATH'
    TIMEOUT = 'TIMEOUT'
    CANCELED = 'CANCELED'
    INVALID_MAP = 'INVALID_MAP'
    INVALID_POSE = 'INVALID_POSE'


@dataclass
class PlanResult:
    """
    Outcome of :func:`plan`.

    ``path`` is (k, 2) world metres from start to goal, or (0, 2) when there is none;
    ``feasible`` is True only when it passed the final exact collision check.  ``length``
    is the path's length (inf without a path), ``cost`` its J
    (:mod:`igwo_planner.path_cost`: the length itself at ``cost_weight`` 0, inf without a
    path).  ``history`` is the optimizer's best-so-far
    objective per iteration.  ``waypoints`` is the m actually optimized, ``initial_length``
    and ``initial_cost`` the length and J of the grid-search seed (nan with
    ``init='random'``), ``seed`` the seed used.
    ``time_s`` is the planning time; ``setup_s`` the one-time set-up done before it in the
    same call (loading kernels and scipy in a fresh process, the per-map caches of a new
    grid; ~0 once done, see :func:`igwo_planner.planning.prepare`).
    """

    path: np.ndarray
    length: float
    feasible: bool
    reason: Reason
    message: str
    evaluations: int = 0
    iterations: int = 0
    time_s: float = 0.0
    history: np.ndarray = field(default_factory=lambda: np.zeros(0))
    algorithm: str = ''
    seed: int | None = None
    waypoints: int = 0
    initial_length: float = math.nan
    setup_s: float = 0.0
    cost: float = math.inf
    initial_cost: float = math.nan
