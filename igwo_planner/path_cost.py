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
The cost of a path on a cost field: ``J = integral along the path of (1 + w v(s) / 100) ds``.

``v`` is the value of the cell under the path (:attr:`igwo_planner.grid.Grid.values`: the
OccupancyGrid value 0..(occupied_threshold - 1) of a traversable cell, ``unknown_cost`` for
an unknown one when unknown cells are not occupied) and ``w`` the ``cost_weight``.  So
``J = L + w / 100 * integral of v ds``: with w = 0, or on a grid without values, J is the
length L exactly, and ``J >= L`` always (``v >= 0``), which keeps the planner's informed
region sound (no path cheaper than the seed is longer than the seed's J).

The integral is exact, not sampled: for each segment, the sum over the cells it crosses of
(length of the segment inside the closed cell) x value.  The edge rule: where a segment
runs exactly along a cell edge (an axis-aligned segment on a grid line), that stretch
counts once, at the larger of the two adjacent values (one side only on the map's border);
a segment through a cell corner gives the cells that only touch it zero length.

Two implementations: the numpy reference (:func:`segment_integrals_numpy`: every crossing
of a grid line as a parameter t, sorted per segment, each piece charged at the cell of its
midpoint) and the compiled walk of :mod:`igwo_planner._path_cost` (``_path_cost.c``: a
cell-to-cell walk, no sort), which the planner uses; they agree to rounding (tested, and
both against an independent fine-sampling oracle).  Both are vectorized over agents and
segments.  Values are looked up through a 256-entry rate table (:func:`rate_table`), so the
weight and ``unknown_cost`` are a table of 2 KB, not a per-cell float copy of the map.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any

from igwo_planner import _path_cost
from igwo_planner.grid import Grid, UNKNOWN_VALUE_MIN
from igwo_planner.per_grid import PerGrid
import numpy as np

#: Use the compiled walk (False: the numpy reference everywhere, for tests comparing them).
COMPILED = True


def rate_table(weight: float, unknown_cost: float) -> np.ndarray:
    """
    Return the (256,) rate ``w v / 100`` per uint8 cell value.

    Values 0..127 are the OccupancyGrid's own (those at or above the occupied threshold are
    blocked, so their rate never reaches a feasible path); 128..255 are the negative int8
    values, i.e. unknown cells, charged ``unknown_cost`` as their value.
    """
    rate = weight * np.arange(256, dtype=float) / 100.0
    rate[UNKNOWN_VALUE_MIN:] = weight * unknown_cost / 100.0
    return rate


@dataclass(frozen=True)
class CostField:
    """
    Per grid: its cell values (None without any) and which values its free cells hold.

    ``free_values`` lets a rate table give the largest rate a feasible path can meet
    (:meth:`max_rate`), which bounds the J of every feasible path (the objective's
    infeasible offset) without a pass over the map per query.
    """

    values: np.ndarray | None
    free_values: np.ndarray
    _search: dict[int, np.ndarray] = field(default_factory=dict, repr=False)

    def max_rate(self, rate: np.ndarray) -> float:
        """Return the largest ``rate`` of a value some free cell holds (0 without values)."""
        if self.values is None or self.free_values.size == 0:
            return 0.0
        return float(rate[self.free_values].max())

    def search_values(self, unknown_cost: float) -> np.ndarray:
        """
        Return the uint8 values the seed's grid search prices moves with (the grid's own).

        The search takes values, not a rate table, so where free cells are unknown a copy
        holds ``unknown_cost`` rounded to a whole value in their place (cached per value);
        the seed is only a start, and everything after it is priced exactly.
        """
        if self.free_values.size == 0 or self.free_values.max() < UNKNOWN_VALUE_MIN:
            return self.values
        key = round(unknown_cost)
        if key not in self._search:
            copy = self.values.copy()
            copy[copy >= UNKNOWN_VALUE_MIN] = key
            copy.flags.writeable = False
            self._search[key] = copy
        return self._search[key]


#: Rows per strip of :func:`_cost_field`'s count: np.bincount widens its input to int64, so
#: the free cells' values are counted a strip at a time (a whole 4000 x 4000 map at once
#: held 128 MB for it).
_COUNT_ROWS = 256


def _cost_field(grid: Grid) -> CostField:
    if grid.values is None:
        return CostField(None, np.zeros(0, dtype=np.intp))
    counts = np.zeros(256, dtype=np.int64)
    for r0 in range(0, grid.height, _COUNT_ROWS):
        rows = slice(r0, r0 + _COUNT_ROWS)
        counts += np.bincount(grid.values[rows][~grid.blocked[rows]], minlength=256)
    return CostField(grid.values, np.flatnonzero(counts))


#: ``cost_field(grid)``: the grid's :class:`CostField`, built once and cached with it.
cost_field: PerGrid[CostField] = PerGrid(_cost_field)


def _pieces(p0: np.ndarray, p1: np.ndarray, width: int,
            height: int) -> tuple[np.ndarray, ...]:
    """
    Split each segment (cell units, on the map) at its grid-line crossings.

    Returns, per piece, the segment index, its length, and two (col, row) cells: the same
    cell for a piece inside one, the two cells either side of the line for a piece lying on
    a grid line (the edge rule picks the larger value; an off-map side is -1 or the size).
    """
    n = p0.shape[0]
    d = p1 - p0
    lo, hi = np.minimum(p0, p1), np.maximum(p0, p1)
    # integers strictly inside (lo, hi) per axis: the grid lines the segment crosses
    first = np.floor(lo) + 1.0
    count = np.where(hi > lo, np.ceil(hi) - first, 0.0).astype(np.int64)
    ts, owners = [np.zeros(n), np.ones(n)], [np.arange(n), np.arange(n)]
    for axis in (0, 1):
        owner = np.repeat(np.arange(n), count[:, axis])
        step = np.arange(owner.size) - np.repeat(np.cumsum(count[:, axis]) - count[:, axis],
                                                 count[:, axis])
        line = first[owner, axis] + step
        ts.append((line - p0[owner, axis]) / d[owner, axis])
        owners.append(owner)
    t, owner = np.concatenate(ts), np.concatenate(owners)
    order = np.lexsort((t, owner))
    t, owner = t[order], owner[order]
    same = owner[1:] == owner[:-1]
    seg, t0, t1 = owner[:-1][same], t[:-1][same], t[1:][same]
    length = (t1 - t0) * np.hypot(d[seg, 0], d[seg, 1])
    mid = p0[seg] + (0.5 * (t0 + t1))[:, None] * d[seg]
    cell = np.floor(mid).astype(np.int64)
    on_line = (d[seg] == 0.0) & (p0[seg] == np.floor(p0[seg]))  # (pieces, 2): x, y lines
    low_side = cell - on_line  # the cell on the other side of the line
    size = np.array([width, height])
    cell = np.minimum(cell, size - 1)
    low_side = np.where(on_line, low_side, cell)
    return seg, length, cell, low_side


def segment_integrals_numpy(values: np.ndarray, rate: np.ndarray, p0: Any,
                            p1: Any) -> np.ndarray:
    """
    Return the integral of ``rate[values]`` along each segment p0 -> p1 (cell units).

    The reference form (see the module docstring); points are clipped onto the map.
    """
    height, width = values.shape
    limits = np.array([width, height], dtype=float)
    a = np.clip(np.nan_to_num(np.asarray(p0, dtype=float).reshape(-1, 2)), 0.0, limits)
    b = np.clip(np.nan_to_num(np.asarray(p1, dtype=float).reshape(-1, 2)), 0.0, limits)
    seg, length, cell, other = _pieces(a, b, width, height)
    here = rate[values[cell[:, 1], cell[:, 0]]]
    valid = (other >= 0).all(axis=1)
    there = np.full(here.shape, -np.inf)
    there[valid] = rate[values[other[valid, 1], other[valid, 0]]]
    return np.bincount(seg, weights=length * np.maximum(here, there), minlength=a.shape[0])


def segment_integrals(values: np.ndarray, rate: np.ndarray, p0: Any, p1: Any) -> np.ndarray:
    """Return the integral of ``rate[values]`` along each segment (cell units), compiled."""
    if not COMPILED:
        return segment_integrals_numpy(values, rate, p0, p1)
    a = np.ascontiguousarray(np.asarray(p0, dtype=float).reshape(-1, 2))
    b = np.ascontiguousarray(np.asarray(p1, dtype=float).reshape(-1, 2))
    out = np.empty(a.shape[0])
    _path_cost.segment_integrals(values, rate, a, b, out)
    return out


def path_integrals(values: np.ndarray, rate: np.ndarray, interior: np.ndarray,
                   start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """
    Return, per row of ``interior`` ((n, 2k) cell units), the integral along its path.

    The path is start -> the row's k points -> goal, as the objective encodes agents.
    """
    interior = np.ascontiguousarray(interior, dtype=float)
    start = np.ascontiguousarray(start, dtype=float)
    goal = np.ascontiguousarray(goal, dtype=float)
    n = interior.shape[0]
    if COMPILED:
        out = np.empty(n)
        _path_cost.path_integrals(values, rate, interior, start, goal, out)
        return out
    pts = np.empty((n, interior.shape[1] // 2 + 2, 2))
    pts[:, 0], pts[:, -1] = start, goal
    pts[:, 1:-1] = interior.reshape(n, -1, 2)
    per_segment = segment_integrals_numpy(values, rate, pts[:, :-1].reshape(-1, 2),
                                          pts[:, 1:].reshape(-1, 2))
    return per_segment.reshape(n, -1).sum(axis=1)


class PathCost:
    """
    J of world segments and paths on one grid for one weight and unknown cost.

    ``active`` is False when J is the length exactly (w = 0, a grid without values, or only
    zero rates on its free cells): then every method returns lengths without calling the
    kernel, so w = 0 plans are today's bit for bit.
    """

    def __init__(self, grid: Grid, weight: float = 0.0, unknown_cost: float = 0.0) -> None:
        self.grid = grid
        self.weight = float(weight)
        self.unknown_cost = float(unknown_cost)
        self.rate = rate_table(self.weight, self.unknown_cost)
        # w = 0 needs nothing of the grid's values (J is the length): no per-grid entry
        field = cost_field(grid) if self.weight > 0.0 else None
        self.max_rate = field.max_rate(self.rate) if field is not None else 0.0
        self.active = self.max_rate > 0.0
        self._values = field.values if field is not None else None
        self._corner = np.array([grid.origin_x, grid.origin_y])

    def segments(self, p0: Any, p1: Any) -> np.ndarray:
        """Return the J (metres) of each world segment p0 -> p1, (n, 2) each -> (n,)."""
        a = np.asarray(p0, dtype=float).reshape(-1, 2)
        b = np.asarray(p1, dtype=float).reshape(-1, 2)
        length = np.hypot(*(b - a).T)
        if not self.active:
            return length
        res = self.grid.resolution
        return length + res * segment_integrals(self._values, self.rate,
                                                (a - self._corner) / res,
                                                (b - self._corner) / res)

    def search_values(self) -> tuple[np.ndarray, float]:
        """
        Return the values and scale s of the seed's costed grid search (active cost only).

        A move then costs ``length + s * sum(length_k * v_k)`` (cells) over its footprint
        (:data:`igwo_planner.planning.seeding.MOVES`): its J over the resolution.
        """
        return cost_field(self.grid).search_values(self.unknown_cost), self.weight / 100.0

    def polyline(self, path: Any) -> float:
        """Return the J (metres) of a (k, 2) world path (0 for a single point)."""
        pts = np.asarray(path, dtype=float).reshape(-1, 2)
        return float(self.segments(pts[:-1], pts[1:]).sum())

    def extra(self, interior_cells: np.ndarray, start_cells: np.ndarray,
              goal_cells: np.ndarray) -> np.ndarray:
        """Return ``J - L`` (metres) per row of agents given in cell units (see path_integrals)."""
        if not self.active:
            return np.zeros(interior_cells.shape[0])
        return self.grid.resolution * path_integrals(self._values, self.rate, interior_cells,
                                                     start_cells, goal_cells)


def validate_cost_settings(weight: Any, unknown_cost: Any) -> str | None:
    """Return why ``cost_weight`` / ``unknown_cost`` cannot be used, or None when they can."""
    for name, value, high in (('cost_weight', weight, math.inf),
                              ('unknown_cost', unknown_cost, 100.0)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer,
                                                             np.floating)):
            return f'{name} must be a number, got {value!r}'
        if not (0.0 <= float(value) <= high) or not math.isfinite(float(value)):
            return f'{name} must be finite and in [0, {high:g}], got {value}'
    return None
