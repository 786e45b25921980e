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
collision-free path exists.  Four-connected because under the closed-cell rule two free
cells that share only a corner are joined only if one of the two other cells at that
corner is free too.

Per query (:func:`grid_polyline`): A* on the free cells, 8-connected (or 16, 32) without
corner cutting (every move is collision-free under the closed-cell rule).  The search and
the labelling are the C extension :mod:`igwo_planner.planning._grid_search` over an
implicit graph, :class:`SearchGraph`: a move is checked against the blocked mask on the
fly through its footprint (the cells its segment meets), so a graph costs no memory per
cell and no time to build, and the same footprint with the length inside each cell
prices a move on a cost field.  Maps above :data:`FINE_SEARCH_MAX_CELLS` are searched on a
coarse grid of about :data:`COARSE_NODES` cells (a coarse cell is free when all its cells
are), joined to start and goal by a small fine search (:func:`coarse_polyline`); a passage
too narrow for it makes the search retry with the factor halved, then on the full grid.
:func:`string_pull` then shortcuts the polyline with the exact collision test.
"""

from __future__ import annotations

from collections.abc import Callable
import math

from igwo_planner.collision import first_free_detours, last_free
from igwo_planner.grid import Grid
from igwo_planner.path_cost import PathCost
from igwo_planner.per_grid import PerGrid
from igwo_planner.planning import _grid_search
import numpy as np

#: Grids up to this many cells are searched at full resolution; larger ones on a coarse
#: grid of about COARSE_NODES cells (each coarse cell f x f fine cells, free if all are).
FINE_SEARCH_MAX_CELLS = 400_000
COARSE_NODES = 100_000
#: The fine search of a small map may split its cells k x k (``PlanConfig.seed_refine``)
#: while the split grid has at most this many cells (a paper map: 20 x 20 split 4 x 4).
REFINED_MAX_CELLS = 65_536


class CoarseGrid:
    """A coarse copy of the blocked mask: factor, mask, search graph, components."""

    def __init__(self, blocked: np.ndarray, factor: int) -> None:
        height, width = blocked.shape
        rows, cols = -(-height // factor), -(-width // factor)
        padded = np.ones((rows * factor, cols * factor), dtype=bool)  # off the map: blocked
        padded[:height, :width] = blocked
        self.factor = factor
        self.blocked = padded.reshape(rows, factor, cols, factor).any(axis=(1, 3))
        self.graph = SearchGraph(self.blocked)
        self.labels = free_components(self.blocked)


class GridIndex:
    """Free-space components and search graphs of one grid, built lazily and cached."""

    def __init__(self, grid: Grid) -> None:
        self.blocked = grid.blocked
        self.labels = free_components(self.blocked)
        self.factor = 1 if self.blocked.size <= FINE_SEARCH_MAX_CELLS else math.ceil(
            math.sqrt(self.blocked.size / COARSE_NODES))
        self._graphs: dict[tuple[int, int], SearchGraph] = {}
        self._coarse: dict[int, CoarseGrid] = {}

    def graph_of(self, neighbours: int, split: int = 1,
                 cost: PathCost | None = None) -> SearchGraph:
        """
        Return the 8-, 16- or 32-connected search graph (see :class:`Moves`), cached.

        With ``split`` k > 1, of the grid whose cells are split k x k (each sub-cell
        blocked where its cell is): see :meth:`split_of`.  With an active ``cost``, the
        same graph pricing each move by its J (the values split alike; built per call,
        which costs a reference on an unsplit grid and a copy of a small one otherwise).
        """
        if (neighbours, split) not in self._graphs:
            blocked = self.blocked if split == 1 else np.kron(
                self.blocked, np.ones((split, split), dtype=bool))
            self._graphs[neighbours, split] = SearchGraph(blocked, neighbours)
        graph = self._graphs[neighbours, split]
        if cost is None or not cost.active:
            return graph
        values, scale = cost.search_values()
        if split > 1:
            values = np.kron(values, np.ones((split, split), dtype=np.uint8))
        return SearchGraph(graph.blocked, neighbours, values, scale)

    def split_of(self, refine: int) -> int:
        """
        Return the split k <= ``refine`` of the fine search: k x k sub-cells per cell.

        As large as keeps the split grid within :data:`REFINED_MAX_CELLS`; 1 on maps
        searched coarse.  A sub-cell path is a cell path at 1 / k of the resolution: its
        moves touch a sub-cell of a blocked cell exactly when they touch the cell.
        """
        if self.factor > 1:
            return 1
        return max(1, min(refine, math.isqrt(REFINED_MAX_CELLS // self.blocked.size)))

    def coarse(self, factor: int) -> CoarseGrid:
        """Return the coarse search grid of a factor (> 1), built on first use."""
        if factor not in self._coarse:
            self._coarse[factor] = CoarseGrid(self.blocked, factor)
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


def free_components(blocked: np.ndarray) -> np.ndarray:
    """
    Label the 4-connected components of the free cells (0 = blocked).

    The labels take the smallest type that holds their count (one byte per cell on most
    maps instead of four; they are only ever compared with each other), labelled straight
    into it: a wider type is tried only when the count overflows the narrower one.
    """
    blocked = np.ascontiguousarray(blocked)
    for dtype in (np.uint8, np.uint16):
        labels = np.empty(blocked.shape, dtype=dtype)
        if _grid_search.label4(blocked, labels) >= 0:
            return labels
    labels = np.empty(blocked.shape, dtype=np.int32)  # any count: a grid has < 2^31 cells
    _grid_search.label4(blocked, labels)
    return labels


def _footprint(dc: int, dr: int) -> tuple[tuple[int, int, float], ...]:
    """
    Return the cells (col, row offsets) whose closed square the centre-to-centre move meets.

    With each, the length of the move inside it.  Liang-Barsky clipping of the segment
    (0.5, 0.5) -> (dc + 0.5, dr + 0.5) against each cell of its bounding box, boundaries
    included (the closed-cell rule: touching a blocked cell, even at a corner, is a
    collision; a corner touch has length 0).  A centre-to-centre segment never runs along
    a cell edge (its lines sit at half-integers where it is axis-parallel), so the lengths
    add up to the move's.  Once per move at import, a handful of cells.
    """
    cells = []
    size = math.hypot(dc, dr)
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
                cells.append((col, row, (high - low) * size))
    return tuple(cells)


class Moves:
    """
    Half the moves of a 8-, 16- or 32-connected grid (the reverses are implied), as arrays.

    Moves (dc, dr) with coprime components.  More directions bring the grid metric closer
    to the Euclidean one: the octile distance of the 8-connected grid is up to 8 % long, so
    its shortest path can pick the wrong side of an obstacle when the two sides differ by
    less; 16 directions cut that to 2.7 %, 32 to about 1 %.  Move m's footprint (see
    :func:`_footprint`) is ``cells[first[m]:first[m + 1]]``, with ``lengths``.
    """

    def __init__(self, neighbours: int) -> None:
        reach = {8: 1, 16: 2, 32: 3}[neighbours]
        moves, footprints = [], []
        for dc in range(0, reach + 1):
            for dr in range(-reach, reach + 1):
                if (dc == 0 and dr <= 0) or math.gcd(dc, dr) != 1:
                    continue
                moves.append((dc, dr))
                footprints.append(_footprint(dc, dr))
        self.moves = np.array(moves, dtype=np.int32)
        self.first = np.cumsum([0] + [len(f) for f in footprints]).astype(np.int32)
        flat = [cell for footprint in footprints for cell in footprint]
        self.cells = np.array([(c, r) for c, r, _ in flat], dtype=np.int32)
        self.lengths = np.array([length for _, _, length in flat], dtype=float)


#: The seed search's neighbourhoods (``PlanConfig.seed_neighbours``), moves precomputed.
MOVES = {n: Moves(n) for n in (8, 16, 32)}


class SearchGraph:
    """
    The moves between free cells whose centre-to-centre segment sweeps only free cells.

    Implicit: the compiled search checks each move's footprint against ``blocked`` as it
    goes, so the graph holds only a reference to the mask.  With ``values`` ((H, W) uint8
    or float32, >= 0) and ``cost_scale`` s > 0 a move costs its length plus s times the
    integral of the values along it (sum over its footprint of the length inside each
    cell times the cell's value); otherwise its length.
    """

    def __init__(self, blocked: np.ndarray, neighbours: int = 8,
                 values: np.ndarray | None = None, cost_scale: float = 0.0) -> None:
        self.blocked = np.ascontiguousarray(blocked)
        self.height, self.width = self.blocked.shape
        table = MOVES[neighbours]
        self.moves = table.moves
        self._table = table
        if values is not None:
            values = np.ascontiguousarray(values)
            if values.shape != self.blocked.shape or values.dtype not in (np.uint8,
                                                                          np.float32):
                raise ValueError(f'values must be a {self.blocked.shape} uint8 or float32 '
                                 f'array, got {values.dtype} {values.shape}')
            if values.dtype == np.float32 and not (np.isfinite(values).all()
                                                   and values.min(initial=0.0) >= 0.0):
                raise ValueError('values must be finite and >= 0 (the A* heuristic is the '
                                 'straight-line length)')
        if not (math.isfinite(cost_scale) and cost_scale >= 0.0):
            raise ValueError(f'cost_scale must be finite and >= 0, got {cost_scale!r}')
        self.values = values
        self.cost_scale = float(cost_scale)

    def shortest(self, source: np.ndarray, target: np.ndarray) -> np.ndarray | None:
        """Return the (col, row) cells of a shortest path source -> target, or None (A*)."""
        return self._search(self._node(source), self._node(target), None)

    def nearest(self, source: np.ndarray, targets: np.ndarray) -> np.ndarray | None:
        """Return the cells of a shortest path from source to the nearest True of targets."""
        return self._search(self._node(source), 0,
                            np.ascontiguousarray(targets, dtype=bool))

    def _search(self, source: int, target: int,
                targets: np.ndarray | None) -> np.ndarray | None:
        table = self._table
        found = _grid_search.shortest(self.blocked, table.moves, table.first, table.cells,
                                      table.lengths, source, target, targets, self.values,
                                      self.cost_scale)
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
    height, width = index.blocked.shape
    col, row = int(cell[0]), int(cell[1])
    for half in (2 * factor, 4 * factor, 8 * factor):
        c0, c1 = max(col - half, 0), min(col + half + 1, width)
        r0, r1 = max(row - half, 0), min(row + half + 1, height)
        inside = ~coarse.blocked[np.arange(r0, r1)[:, None] // factor,
                                 np.arange(c0, c1)[None, :] // factor]
        path = SearchGraph(index.blocked[r0:r1, c0:c1]).nearest(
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
                  neighbours: int = 8, refine: int = 1,
                  cost: PathCost | None = None) -> np.ndarray:
    """
    Return a feasible world polyline start -> goal from the grid search (see module).

    ``neighbours`` (8, 16 or 32) is the fine search's connectivity, ``refine`` the largest
    split of its cells (:meth:`GridIndex.split_of`); the coarse search of a large map stays
    8-connected, and prices moves by length (its coarse cells have no single value).
    With an active ``cost`` the fine search is the cheapest path by J: each move costs the
    exact J of its segment.
    """
    middle = None
    for factor in index.factors():  # halve the factor when a passage is too narrow
        middle = coarse_polyline(index, index.coarse(factor), grid, start_cell, goal_cell)
        if middle is not None:
            break
    if middle is None:
        split = index.split_of(refine)
        graph = index.graph_of(neighbours, split, cost)
        if split == 1:
            middle = grid.cell_to_world(graph.shortest(start_cell, goal_cell))
        else:
            middle = _split_search(graph, grid, start, goal, split)
    return np.vstack([start, middle, goal])


def _split_search(graph: SearchGraph, grid: Grid, start: np.ndarray, goal: np.ndarray,
                  split: int) -> np.ndarray:
    """Return the sub-cell centres (world) of the search on a grid split ``split`` x."""
    origin = np.array([grid.origin_x, grid.origin_y])
    size = split / grid.resolution
    top = np.array([graph.width - 1, graph.height - 1])
    ends = [np.clip(np.floor((p - origin) * size), 0, top).astype(np.int64)
            for p in (start, goal)]
    cells = graph.shortest(*ends)
    return (cells + 0.5) / size + origin


def string_pull(grid: Grid, points: np.ndarray, reach: int | None = None,
                cost: PathCost | None = None, tolerance: float = 0.0) -> np.ndarray:
    """
    Shortcut a feasible polyline greedily (string pulling with the exact test).

    From each kept vertex, jump to the farthest later vertex in view (no more than
    ``reach`` vertices on, when given).  Candidates are tested in one batch per vertex
    (offsets growing by about 1.5x, then every index between the farthest visible candidate
    and the next one), so the loop runs once per *output* vertex.  With an active ``cost``
    a shortcut must also cost no more J than the stretch of polyline it replaces, times
    ``1 + tolerance`` (``PlanConfig.seed_pull_tolerance``): on a cost field the straight
    chord can cross what the grid search went round, and without the tolerance every
    vertex of a stretch along a cost slope stays, each saving a trace of J.  The
    tolerance raises the pulled polyline's J by at most that fraction of its own.
    """
    count = points.shape[0]
    farthest = _farthest_shortcut(grid, points, cost, tolerance)
    keep = [0]
    i = 0
    growth = np.unique(np.round(1.5 ** np.arange(60)).astype(np.int64))
    if reach is not None:
        growth = growth[growth <= reach]
    while i < count - 1:
        last = count - 1 if reach is None else min(count - 1, i + reach)
        cand = i + growth
        cand = np.unique(np.append(cand[cand < last], last))
        best_pos = farthest(i, cand)
        best = int(cand[best_pos]) if best_pos >= 0 else i + 1
        upper = int(cand[best_pos + 1]) if 0 <= best_pos < cand.size - 1 else best + 1
        if upper - best > 1:
            between = np.arange(best + 1, upper)
            if between.size > 512:
                between = between[np.linspace(0, between.size - 1, 512).astype(np.int64)]
            seen = farthest(i, between)
            if seen >= 0:
                best = int(between[seen])
        keep.append(best)
        i = best
    return points[np.array(keep)]


def _farthest_shortcut(grid: Grid, points: np.ndarray, cost: PathCost | None,
                       tolerance: float) -> Callable[[int, np.ndarray], int]:
    """
    Return the test of :func:`string_pull`: the last of ``later`` vertex i may jump to.

    Its position in ``later`` (ascending indices), -1 for none.  A jump must be
    collision-free, and with an active cost no dearer than ``1 + tolerance`` times the
    polyline between them (prefix sums of its segments' J): the chords' J is computed
    first, so that only the cheap enough ones are walked for collisions, farthest first.
    """
    if cost is None or not cost.active:
        return lambda i, later: last_free(grid, points[i], points[later])
    along = np.concatenate([[0.0], np.cumsum(cost.segments(points[:-1], points[1:]))])

    def free_and_cheaper(i: int, later: np.ndarray) -> int:
        chord = cost.segments(np.broadcast_to(points[i], (later.size, 2)), points[later])
        cheap = np.flatnonzero(chord <= (along[later] - along[i]) * (1.0 + tolerance))
        pos = last_free(grid, points[i], points[later[cheap]])
        return int(cheap[pos]) if pos >= 0 else -1

    return free_and_cheaper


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


def tighten(grid: Grid, points: np.ndarray, passes: int, cost: PathCost | None = None,
            pull_tolerance: float = 0.0) -> np.ndarray:
    """
    Pull a feasible polyline taut within its homotopy class (an elastic band), keep it feasible.

    Why: string pulling keeps vertices on the grid path, at cell centres half a cell or more
    from the obstacle corners the shortest path bends at, a few per cent of length that
    IGWO's jitter seldom wins back in its iteration budget.  Each of up to
    :data:`TIGHTEN_ROUNDS` rounds splits the segments in two (spare vertices, so that one
    vertex never has to cover two corners), runs :func:`_band` and drops the vertices left
    redundant with :func:`string_pull`; the rounds stop once the value gains less than a
    hundredth of a cell or :data:`TIGHTEN_RELATIVE` of itself.  The value is J with an
    active ``cost`` (a move is kept only if it lowers J), the length otherwise; every
    segment stays collision-free, and the value never grows but for what the string
    pulls' ``pull_tolerance`` (see :func:`string_pull`; active cost only) gives back.
    """
    cost = PathCost(grid) if cost is None else cost
    pts = points
    value = cost.polyline(pts)
    for _ in range(TIGHTEN_ROUNDS):
        mids = 0.5 * (pts[:-1] + pts[1:])
        split = np.empty((2 * pts.shape[0] - 1, 2))
        split[0::2], split[1::2] = pts, mids
        pts = string_pull(grid, _band(grid, split, passes, cost), TIGHTEN_REACH, cost,
                          pull_tolerance)
        before, value = value, cost.polyline(pts)
        if before - value < max(TIGHTEN_SETTLED * grid.resolution, TIGHTEN_RELATIVE * value):
            break
    return pts


def _band(grid: Grid, pts: np.ndarray, passes: int, cost: PathCost) -> np.ndarray:
    """
    Lower the J (the length at w = 0) of every other interior vertex's two segments.

    ``passes`` times.

    Candidate moves go towards the foot of the vertex's perpendicular on the chord of its
    neighbours and towards each neighbour (which lets a vertex slide round a corner whose
    chord is blocked), by each of :data:`TIGHTEN_STEPS`; the cheapest candidate whose two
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
            value = (cost.segments(ends_a, flat) + cost.segments(flat, ends_b)).reshape(
                idx.size, per)
            # the cheapest free candidate (the first of equals): the first free one in a
            # stable ascending order of J, the rest not walked
            pick = first_free_detours(grid, a, b, cand, np.argsort(value, axis=1,
                                                                   kind='stable'))
            found = np.flatnonzero(pick >= 0)
            best = value[found, pick[found]]
            now = (cost.segments(a, v) + cost.segments(v, b))[found]
            better = best < now
            moved = found[better]
            pts[idx[moved]] = cand[moved, pick[moved]]
            if moved.size:
                gained = max(gained, float(np.max(now[better] - best[better])))
        if gained < settled:
            break
    return pts
