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
Path planning on a :class:`igwo_planner.grid.Grid`: ``plan(grid, start, goal, config)``.

The front door re-exports the public API; the parts live in their own modules:

- :mod:`.config`: :class:`PlanConfig`, the settings of one plan;
- :mod:`.result`: :class:`PlanResult` and :class:`Reason` (Nav2's result vocabulary);
- :mod:`.pipeline`: :func:`plan` and :func:`prepare` (validation, reachability, seeding,
  optimizing, the final re-check);
- :mod:`.seeding`: the per-grid index (free-space components, search graphs) and the grid
  search + string pulling that seeds the population;
- :mod:`.polyline`: length, resampling and interpolation of polylines.
"""

from igwo_planner.planning.config import INIT_MODES, PlanConfig
from igwo_planner.planning.pipeline import plan, prepare
from igwo_planner.planning.result import PlanResult, Reason

__all__ = ['INIT_MODES', 'PlanConfig', 'PlanResult', 'Reason', 'plan', 'prepare']
