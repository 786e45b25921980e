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
The grid parameters both nodes declare: what a map's cells are to the planner.

The planner plans on the Grid they make of a map; the mission bridge builds the fence and
checks the remaining route on the same Grid, so its values must repeat the planner's. One
definition keeps the two tables from drifting apart (names, defaults from
:mod:`igwo_planner.grid_defaults`, ranges); each node adds a note to the descriptions.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from igwo_planner.grid_defaults import INFLATION_RADIUS, OCCUPIED_THRESHOLD, UNKNOWN_IS_OCCUPIED
from igwo_planner.ros.parameter_table import Spec

#: The parameters that change the Grid built from a map (Grid.from_occupancy_grid keywords).
GRID_SPECS: dict[str, Spec] = {
    'occupied_threshold': Spec(OCCUPIED_THRESHOLD, 'cells with occupancy >= this value are '
                               'obstacles', (1, 100)),
    'unknown_is_occupied': Spec(UNKNOWN_IS_OCCUPIED, 'treat unknown (-1) cells as obstacles'),
    'inflation_radius': Spec(INFLATION_RADIUS, 'obstacles are grown by this radius (m: the '
                             "vehicle's radius + margin)", (0.0, 100.0)),
}


def grid_parameters(note: str) -> dict[str, Spec]:
    """Return the grid parameters' Specs with `note` after each description."""
    return {name: spec._replace(description=f'{spec.description}{note}')
            for name, spec in GRID_SPECS.items()}


def grid_options(values: Mapping[str, Any]) -> dict[str, Any]:
    """Return the Grid.from_occupancy_grid keywords that come from parameter `values`."""
    return {name: values[name] for name in GRID_SPECS}
