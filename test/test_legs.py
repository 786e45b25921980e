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

"""Joining the legs of a path through poses: each joint once, no jump accepted."""

from __future__ import annotations

from igwo_planner.legs import join_legs
import numpy as np
import pytest


def test_legs_are_joined_with_each_joint_pose_once() -> None:
    legs = [np.array([[0.0, 0.0], [1.0, 0.0]]),
            np.array([[1.0, 0.0], [1.0, 1.0], [1.0, 2.0]]),
            np.array([[1.0, 2.0], [0.0, 2.0]])]
    path = join_legs(legs)
    np.testing.assert_array_equal(path, [[0, 0], [1, 0], [1, 1], [1, 2], [0, 2]])
    assert (np.hypot(*np.diff(path, axis=0).T) > 0).all(), 'a joint pose is repeated'


def test_one_leg_is_the_path_and_empty_legs_are_skipped() -> None:
    leg = np.array([[0.0, 0.0], [3.0, 4.0]])
    np.testing.assert_array_equal(join_legs([leg]), leg)
    np.testing.assert_array_equal(join_legs([np.empty((0, 2)), leg]), leg)
    assert join_legs([]).shape == (0, 2)


def test_a_leg_that_does_not_start_at_the_previous_end_is_refused() -> None:
    with pytest.raises(ValueError, match='leg 3 starts 1 m away from the end of leg 2'):
        join_legs([np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[1.0, 0.0], [2.0, 0.0]]),
                   np.array([[3.0, 0.0], [4.0, 0.0]])])
