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
A path through several poses, made of legs planned one after the other.

Nav2's ``compute_path_through_poses`` plans each leg from where the previous one ended
(not from the via pose itself: a goal tolerance may have moved it), then concatenates the
legs. Concatenated as they are, every joint would appear twice, as the last pose of one leg
and the first of the next: a zero-length segment whose heading is undefined and which a
controller counts as a pose to reach. :func:`join_legs` keeps each joint once.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def join_legs(legs: Sequence[np.ndarray]) -> np.ndarray:
    """
    Return the (k, 2) path of consecutive `legs`, each joint pose kept once.

    Leg i + 1 must start where leg i ends (it was planned from there); its first pose is
    dropped. Empty legs are skipped; no legs give an empty (0, 2) path. Raises ValueError
    for a leg that does not start at the previous leg's end, which would be a jump in the
    path rather than a joint.
    """
    arrays = [np.asarray(leg, dtype=float).reshape(-1, 2) for leg in legs]
    arrays = [leg for leg in arrays if len(leg)]
    if not arrays:
        return np.empty((0, 2))
    ends = np.array([leg[-1] for leg in arrays[:-1]]).reshape(-1, 2)
    starts = np.array([leg[0] for leg in arrays[1:]]).reshape(-1, 2)
    gap = np.hypot(*(starts - ends).T)
    if gap.size and gap.max() > 1e-9:
        later = int(np.argmax(gap > 1e-9)) + 2  # legs counted from 1
        raise ValueError(f'leg {later} starts {gap[later - 2]:.3g} m away from the end of '
                         f'leg {later - 1}')
    return np.vstack([arrays[0], *(leg[1:] for leg in arrays[1:])])
