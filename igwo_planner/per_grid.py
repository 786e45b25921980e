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
:class:`PerGrid`: data derived from a :class:`~igwo_planner.grid.Grid`, built once per grid.

A Grid is immutable, so what is computed from it (the planner's free-space index, the
collision test's prefix sums) can be kept for as long as the grid lives and dropped with
it: a weak-keyed cache, so a node that swaps maps does not keep the old ones alive.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar
import weakref

from igwo_planner.grid import Grid

T = TypeVar('T')


class PerGrid(Generic[T]):
    """Call it with a grid: ``build(grid)`` the first time, the same object after."""

    def __init__(self, build: Callable[[Grid], T]) -> None:
        self._build = build
        self._entries: weakref.WeakKeyDictionary[Grid, T] = weakref.WeakKeyDictionary()

    def __call__(self, grid: Grid) -> T:
        """Return the grid's entry, building it on first use."""
        entry = self._entries.get(grid)
        if entry is None:
            entry = self._build(grid)
            self._entries[grid] = entry
        return entry

    def cached(self, grid: Grid) -> T | None:
        """Return the grid's entry if it has been built, else None (never builds)."""
        return self._entries.get(grid)
