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
The grid-search seed of ``init='grid'``: a feasible polyline start -> goal, shortcut.

Per grid (built lazily, cached for as long as the grid lives, see :data:`grid_index`):
the 4-connected components of the free cells, which decide at once whether any
collision-free path exists, and the search graph.  Four-connected because under the
closed-cell rule two free cells that share only a corner are joined only if one of the two
other cells at that corner is free too.

Per query (:func:`grid_polyline`): A* on the free cells, 8-connected (or 16, 32) without
corner cutting (every move is collision-free under the closed-cell rule).  The search and
the labelling are the C extension :mod:`igwo_planner.planning._grid_search` over an
implicit graph, :class:`SearchGraph` (one mask per move, built with numpy): scipy's
``ndimage.label`` and ``csgraph.dijkstra`` did the same, but cost ~0.5 s to import and a
CSR graph to build, a first plan several times as slow as the next (issue 12 part 2).
Maps above
:data:`FINE_SEARCH_MAX_CELLS` are searched on a coarse grid of about :data:`COARSE_NODES`
cells (a coarse cell is free when all its cells are), joined to start and goal by a small
fine search (:func:`coarse_polyline`); a passage too narrow for it makes the search retry
with the factor halved, then on the full grid.  :func:`string_pull` then shortcuts the
polyline with the exact collision test.
"""

from __future__ import annotations

import math

from igwo_planner.collision import segments_collide
from igwo_planner.grid import Grid
from igwo_planner.per_grid import PerGrid
from igwo_planner.planning import _grid_search
import numpy as np

#: Grids up to this many cells are searched at full resolution; larger ones on a coarse
#: grid of about COARSE_NODES cells (each coarse cell f x f fine cells, free if all are).
FINE_SEARCH_MAX_CELLS = 400_000
COARSE_NODES = 100_000


class CoarseGrid:
    """A coarse copy of the free space: factor, mask, search graph, components."""

    def __init__(self, free: np.ndarray, factor: int) -> None:
        height, width = free.shape
        rows, cols = -(-height // factor), -(-width // factor)
        padded = np.zeros((rows * factor, cols * factor), dtype=bool)
        padded[:height, :width] = free
        self.factor = factor
        self.free = padded.reshape(rows, factor, cols, factor).all(axis=(1, 3))
        self.graph = SearchGraph(self.free)
        self.labels = free_components(self.free)


class GridIndex:
    """Free-space components and search graphs of one grid, built lazily and cached."""

    def __init__(self, grid: Grid) -> None:
        free = ~grid.blocked
        self.labels = free_components(free)
        self.free = free
        self.factor = 1 if free.size <= FINE_SEARCH_MAX_CELLS else math.ceil(
            math.sqrt(free.size / COARSE_NODES))
        self._graphs: dict[int, SearchGraph] = {}
        self._coarse: dict[int, CoarseGrid] = {}

    def graph_of(self, neighbours: int) -> SearchGraph:
        """Return the 8-, 16- or 32-connected search graph (see :func:`_moves`), cached."""
        if neighbours not in self._graphs:
            self._graphs[neighbours] = SearchGraph(self.free, neighbours)
        return self._graphs[neighbours]

    def coarse(self, factor: int) -> CoarseGrid:
        """Return the coarse search grid of a factor (> 1), built on first use."""
        if factor not in self._coarse:
            self._coarse[factor] = CoarseGrid(self.free, factor)
        return self._coarse[factor]

    def factors(self) -> list[int]:
        """Return the coarse factors to try in turn: f, f / 2, ... down to 2."""
        out, factor = [], self.factor
        while factor > 1:
            out.append(factor)
            factor //= 2
        return out


#: ``grid_index(grid)``: the grid's :class:`GridIndex`, built on first use (by plan() or
#: prepare()) and cached with the grid; ``grid_index.cached(grid)`` peeks without building.
grid_index: PerGrid[GridIndex] = PerGrid(GridIndex)


def free_components(free: np.ndarray) -> np.ndarray:
    """Label the 4-connected components of the True cells of ``free`` (0 elsewhere)."""
    labels = np.empty(free.shape, dtype=np.int32)
    _grid_search.label4(np.ascontiguousarray(free), labels)
    return labels


def _swept(dc: int, dr: int) -> tuple[tuple[int, int], ...]:
    """
    Return the cells (col, row offsets) whose closed square the centre-to-centre move meets.

    Liang-Barsky clipping of the segment (0.5, 0.5) -> (dc + 0.5, dr + 0.5) against each
    cell of its bounding box, boundaries included (the closed-cell rule: touching a blocked
    cell, even at a corner, is a collision).  Once per move at import, a handful of cells.
    """
    cells = []
    for col in range(min(0, dc), max(0, dc) + 1):
        for row in range(min(0, dr), max(0, dr) + 1):
            low, high = 0.0, 1.0
            for start, delta, lo, hi in ((0.5, dc, col, col + 1), (0.5, dr, row, row + 1)):
                if delta == 0:
                    if not lo <= start <= hi:
                        low, high = 1.0, 0.0
                    continue
                t0, t1 = sorted(((lo - start) / delta, (hi - start) / delta))
                low, high = max(low, t0), min(high, t1)
            if low <= high:
                cells.append((col, row))
    return tuple(cells)


def _moves(neighbours: int) -> tuple[tuple[int, int, float, tuple[tuple[int, int], ...]], ...]:
    """
    Return half the moves of a 8-, 16- or 32-connected grid (the reverses are implied).

    A move (dc, dr) with coprime components, its length and the cells it sweeps.  More
    directions bring the grid metric closer to the Euclidean one: the octile distance of
    the 8-connected grid is up to 8 % long, so its shortest path can pick the wrong side of
    an obstacle when the two sides differ by less; 16 directions cut that to 2.7 %, 32 to
    about 1 %.
    """
    reach = {8: 1, 16: 2, 32: 3}[neighbours]
    out = []
    for dc in range(0, reach + 1):
        for dr in range(-reach, reach + 1):
            if (dc == 0 and dr <= 0) or math.gcd(dc, dr) != 1:
                continue
            out.append((dc, dr, math.hypot(dc, dr), _swept(dc, dr)))
    return tuple(out)


#: The seed search's neighbourhoods (``PlanConfig.seed_neighbours``), moves precomputed.
MOVES = {n: _moves(n) for n in (8, 16, 32)}


class SearchGraph:
    """
    The moves between free cells whose centre-to-centre segment sweeps only free cells.

    Implicit: ``masks[m]`` marks the cells from which half-move ``moves[m] = (dc, dr)`` is
    allowed (the reverse move from a cell is allowed when the forward one is from its
    target), one byte per cell and move, built with a few numpy calls per move.
    """

    def __init__(self, free: np.ndarray, neighbours: int = 8) -> None:
        height, width = free.shape
        pad = 3
        padded = np.zeros((height + 2 * pad, width + 2 * pad), dtype=bool)
        padded[pad:pad + height, pad:pad + width] = free
        moves = MOVES[neighbours]
        self.masks = np.empty((len(moves), height, width), dtype=bool)
        for mask, (_, _, _, swept) in zip(self.masks, moves, strict=True):
            mask[:] = free  # the padding is blocked: targets off the map drop out
            for col, row in swept:
                mask &= padded[pad + row:pad + row + height, pad + col:pad + col + width]
        self.masks = self.masks.reshape(len(moves), -1)
        self.moves = np.array([(dc, dr) for dc, dr, _, _ in moves], dtype=np.int32)
        self.width = width
        self.height = height

    def shortest(self, source: np.ndarray, target: np.ndarray) -> np.ndarray | None:
        """Return the (col, row) cells of a shortest path source -> target, or None (A*)."""
        found = _grid_search.shortest(self.masks, self.moves, self.width, self.height,
                                      self._node(source), self._node(target), None)
        return None if found is None else self._cells(found)

    def nearest(self, source: np.ndarray, targets: np.ndarray) -> np.ndarray | None:
        """Return the cells of a shortest path from source to the nearest True of targets."""
        found = _grid_search.shortest(self.masks, self.moves, self.width, self.height,
                                      self._node(source), 0,
                                      np.ascontiguousarray(targets, dtype=bool).reshape(-1))
        return None if found is None else self._cells(found)

    def _node(self, cell: np.ndarray) -> int:
        return int(cell[1]) * self.width + int(cell[0])

    def _cells(self, found: bytes) -> np.ndarray:
        nodes = np.frombuffer(found, dtype=np.int64)
        return np.stack([nodes % self.width, nodes // self.width], axis=1)


def _to_coarse(index: GridIndex, coarse: CoarseGrid, cell: np.ndarray) -> np.ndarray | None:
    """
    Return fine cells from ``cell`` into a free coarse cell, nearest first found, or None.

    A local search on the fine cells of a window around ``cell`` (growing 2f, 4f, 8f)
    finds the nearest reachable fine cell lying in a free coarse cell.
    """
    factor = coarse.factor
    height, width = index.free.shape
    col, row = int(cell[0]), int(cell[1])
    for half in (2 * factor, 4 * factor, 8 * factor):
        c0, c1 = max(col - half, 0), min(col + half + 1, width)
        r0, r1 = max(row - half, 0), min(row + half + 1, height)
        inside = coarse.free[np.arange(r0, r1)[:, None] // factor,
                             np.arange(c0, c1)[None, :] // factor]
        path = SearchGraph(index.free[r0:r1, c0:c1]).nearest(
            np.array([col - c0, row - r0]), inside)
        if path is not None:
            return path + np.array([c0, r0])
        if c0 == 0 and r0 == 0 and c1 == width and r1 == height:
            return None
    return None


def coarse_polyline(index: GridIndex, coarse: CoarseGrid, grid: Grid, start_cell: np.ndarray,
                    goal_cell: np.ndarray) -> np.ndarray | None:
    """
    Return a feasible world polyline through the coarse grid, or None (use the fine one).

    start cell -> fine cells -> centre of a free coarse cell -> coarse path -> ... -> goal
    cell.  Every piece is collision-free: fine moves as in the fine graph, a coarse cell
    is entirely free so the step from any of its fine cells to its centre is, and coarse
    moves (8-connected, no corner cutting) cross only free coarse cells.
    """
    head = _to_coarse(index, coarse, start_cell)
    tail = _to_coarse(index, coarse, goal_cell)
    if head is None or tail is None:
        return None
    factor = coarse.factor
    c_start, c_goal = head[-1] // factor, tail[-1] // factor
    if coarse.labels[c_start[1], c_start[0]] != coarse.labels[c_goal[1], c_goal[0]]:
        return None
    middle = coarse.graph.shortest(c_start, c_goal)
    if middle is None:
        return None
    centres = (middle * factor + 0.5 * factor) * grid.resolution + np.array(
        [grid.origin_x, grid.origin_y])
    return np.vstack([grid.cell_to_world(head), centres, grid.cell_to_world(tail[::-1])])


def grid_polyline(index: GridIndex, grid: Grid, start: np.ndarray, goal: np.ndarray,
                  start_cell: np.ndarray, goal_cell: np.ndarray,
                  neighbours: int = 8) -> np.ndarray:
    """
    Return a feasible world polyline start -> goal from the grid search (see module).

    ``neighbours`` (8, 16 or 32) is the fine search's connectivity; the coarse search of a
    large map stays 8-connected.
    """
    middle = None
    for factor in index.factors():  # halve the factor when a passage is too narrow
        middle = coarse_polyline(index, index.coarse(factor), grid, start_cell, goal_cell)
        if middle is not None:
            break
    if middle is None:
        cells = index.graph_of(neighbours).shortest(start_cell, goal_cell)
        middle = grid.cell_to_world(cells)
    return np.vstack([start, middle, goal])


def string_pull(grid: Grid, points: np.ndarray, reach: int | None = None) -> np.ndarray:
    """
    Shortcut a feasible polyline greedily (string pulling with the exact test).

    From each kept vertex, jump to the farthest later vertex in view (no more than
    ``reach`` vertices on, when given).  Candidates are tested in one batch per vertex
    (offsets growing by about 1.5x, then every index between the farthest visible candidate
    and the next one), so the loop runs once per *output* vertex.
    """
    count = points.shape[0]
    keep = [0]
    i = 0
    growth = np.unique(np.round(1.5 ** np.arange(60)).astype(np.int64))
    if reach is not None:
        growth = growth[growth <= reach]
    while i < count - 1:
        last = count - 1 if reach is None else min(count - 1, i + reach)
        cand = i + growth
        cand = np.unique(np.append(cand[cand < last], last))
        visible = ~segments_collide(grid, np.broadcast_to(points[i], (cand.size, 2)),
                                    points[cand])
        best_pos = int(np.flatnonzero(visible).max()) if visible.any() else -1
        best = int(cand[best_pos]) if best_pos >= 0 else i + 1
        upper = int(cand[best_pos + 1]) if 0 <= best_pos < cand.size - 1 else best + 1
        if upper - best > 1:
            between = np.arange(best + 1, upper)
            if between.size > 512:
                between = between[np.linspace(0, between.size - 1, 512).astype(np.int64)]
            seen = ~segments_collide(grid, np.broadcast_to(points[i], (between.size, 2)),
                                     points[between])
            if seen.any():
                best = int(between[np.flatnonzero(seen).max()])
        keep.append(best)
        i = best
    return points[np.array(keep)]


#: Step fractions tried at once for each vertex by :func:`tighten` (largest free one wins).
TIGHTEN_STEPS = 0.5 ** np.arange(10)
#: :func:`tighten` stops early once no vertex moved (a round gained) this many cells...
TIGHTEN_SETTLED = 0.01
#: ... or a round gained less than this fraction of the length: on a long path the last
#: rounds gain hundredths of a cell each while costing the most (more vertices, longer
#: string-pull batches; a 367 m path at 0.03 m: rounds 4-6 gained 0.03 m in 0.3 s), and
#: IGWO refines what is left.  On the paper maps (1 m cells) TIGHTEN_SETTLED decides.
TIGHTEN_RELATIVE = 1e-4
#: :func:`tighten` re-pulls each banded polyline looking this many vertices ahead at most:
#: it was string-pulled before the round, and a band step moves vertices by less than a
#: cell, so a new shortcut spans a few vertices; testing every vertex up to the goal
#: (long segments across the map) made the re-pulls half of a long query's seed time.
TIGHTEN_REACH = 16
#: At most this many rounds of split, band, string pull in :func:`tighten`.
TIGHTEN_ROUNDS = 6


def tighten(grid: Grid, points: np.ndarray, passes: int) -> np.ndarray:
    """
    Pull a feasible polyline taut within its homotopy class (an elastic band), keep it feasible.

    Why: string pulling keeps vertices on the grid path, at cell centres half a cell or more
    from the obstacle corners the shortest path bends at, a few per cent of length that
    IGWO's jitter seldom wins back in its iteration budget.  Each of up to
    :data:`TIGHTEN_ROUNDS` rounds splits the segments in two (spare vertices, so that one
    vertex never has to cover two corners), runs :func:`_band` and drops the vertices left
    redundant with :func:`string_pull`; the rounds stop once the length gains less than a
    hundredth of a cell or :data:`TIGHTEN_RELATIVE` of itself.  The length never grows and
    every segment stays collision-free.
    """
    pts = points
    length = _length(pts)
    for _ in range(TIGHTEN_ROUNDS):
        mids = 0.5 * (pts[:-1] + pts[1:])
        split = np.empty((2 * pts.shape[0] - 1, 2))
        split[0::2], split[1::2] = pts, mids
        pts = string_pull(grid, _band(grid, split, passes), TIGHTEN_REACH)
        before, length = length, _length(pts)
        if before - length < max(TIGHTEN_SETTLED * grid.resolution, TIGHTEN_RELATIVE * length):
            break
    return pts


def _length(points: np.ndarray) -> float:
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def _band(grid: Grid, pts: np.ndarray, passes: int) -> np.ndarray:
    """
    Shorten every other interior vertex's two segments, ``passes`` times.

    Candidate moves go towards the foot of the vertex's perpendicular on the chord of its
    neighbours and towards each neighbour (which lets a vertex slide round a corner whose
    chord is blocked), by each of :data:`TIGHTEN_STEPS`; the shortest candidate whose two
    segments are collision-free wins (exact test, one batch per pass and parity).  Stops
    early when no vertex gained :data:`TIGHTEN_SETTLED` cells.
    """
    pts = pts.copy()
    settled = TIGHTEN_SETTLED * grid.resolution
    for _ in range(passes):
        gained = 0.0
        for parity in (1, 2):
            idx = np.arange(parity, pts.shape[0] - 1, 2)
            if idx.size == 0:
                continue
            a, v, b = pts[idx - 1], pts[idx], pts[idx + 1]
            ab = b - a
            t = np.clip(np.einsum('ij,ij->i', v - a, ab) / np.maximum(
                np.einsum('ij,ij->i', ab, ab), 1e-300), 0.0, 1.0)
            targets = np.stack([a + t[:, None] * ab, a, b], axis=1)  # (k, 3, 2)
            cand = (v[:, None, None] + TIGHTEN_STEPS[None, None, :, None]
                    * (targets - v[:, None])[:, :, None]).reshape(idx.size, -1, 2)
            per = cand.shape[1]
            flat = cand.reshape(-1, 2)
            ends_a, ends_b = np.repeat(a, per, axis=0), np.repeat(b, per, axis=0)
            bad = segments_collide(grid, np.vstack([ends_a, ends_b]), np.vstack([flat, flat]))
            bad = (bad[:flat.shape[0]] | bad[flat.shape[0]:]).reshape(idx.size, per)
            length = (np.hypot(*(flat - ends_a).T) + np.hypot(*(ends_b - flat).T)).reshape(
                idx.size, per)
            length[bad] = np.inf
            pick = np.argmin(length, axis=1)
            best = length[np.arange(idx.size), pick]
            now = np.hypot(*(v - a).T) + np.hypot(*(b - v).T)
            better = best < now
            pts[idx[better]] = cand[np.flatnonzero(better), pick[better]]
            if better.any():
                gained = max(gained, float(np.max(now[better] - best[better])))
        if gained < settled:
            break
    return pts
