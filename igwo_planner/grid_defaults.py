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
The grid settings every tool defaults to, so that the tools agree on what is an obstacle.

``igwo-plan``, ``igwo-mission fence``, the planner node and the mission bridge (which
fences the planner's map) read their defaults here. The point is one vehicle-radius story:
obstacles are grown by :data:`INFLATION_RADIUS` = vehicle radius + margin, every planned
point keeps at least that distance (:mod:`igwo_planner.grid`'s guarantee), and a fence
built with the defaults grows at most half of it beyond an obstacle
(:mod:`igwo_planner.fence`), so a path planned with the defaults lies inside the fence
built with the defaults on the same map.

0.2 m is a small quadrotor (0.15 m radius) plus 5 cm; it keeps the passages of the Nav2
maps here (0.05 m cells) open. A bigger vehicle sets its own radius, in every tool alike.
The core (:class:`igwo_planner.grid.Grid`, :class:`igwo_planner.planning.PlanConfig`)
keeps radius 0: the paper's experiments plan for a point.
"""

#: Obstacle growth in metres: vehicle radius + margin.
INFLATION_RADIUS = 0.2
#: Occupancy (1-100) from which a cell is an obstacle, as Nav2's costmaps read map_server.
OCCUPIED_THRESHOLD = 65
#: Unknown cells (-1) are obstacles: a UAV must not fly into unmapped space.
UNKNOWN_IS_OCCUPIED = True
