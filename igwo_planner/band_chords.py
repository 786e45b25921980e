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
Whether chords keep clear of a polygon's boundary: the conservative chord-in-band test.

The walks of :mod:`igwo_planner.nested_polygon` ask, some hundred thousand times per map,
whether a chord between two candidate vertices lies in its band (a polygon, possibly with
holes): GEOS's exact ``covers`` on a prepared polygon takes about 2.5 us a chord with the
line string made for it, this test about 0.2 us.  A chord whose first end lies in the closed
band lies in the band when it keeps *clear* of the band's boundary: farther than ``eps``
from every boundary segment (every ring: exterior and holes).  Proof: the chord then meets
no boundary point, so it lies in one connected piece of the plane minus the boundary, each
of which is wholly inside the band or wholly outside it; its first end is within rounding
(far below ``eps``) of the closed band, so a point of the chord is in the band, and all of
it is.  The converse fails only for chords that touch the boundary or come within ``eps`` of
it, which GEOS's exact ``covers`` may accept: the test is conservative (it may say "not
clear" for a chord in the band, never "clear" for one that leaves it), so a walk built on it
can only lose edges, never take one outside the band.

The predicate, per (chord AB, boundary segment CD), after a box pre-test (boxes more than
``eps`` apart along x or y are not near): *near* when an end point of either lies within
``eps`` of the other (squared distance to the closest point of the segment <= ``eps**2``),
or when they cross strictly (each one's ends on opposite sides of the other's line, by the
signs of the four orientations).  Why the float orientations are safe: a sign can only be
wrong for a point within rounding (~1e-16 of the coordinates) of the other's line; if that
point is not within ``eps`` of the other segment, it lies on the line's extension, and two
such segments that really meet have an end point of one within about that rounding of the
other, which the distance test sees.  So a true crossing or touch is never missed as long as
``eps`` is far above the rounding: it is :data:`RELATIVE_EPS` times the largest coordinate
magnitude (at least 1 m), 1e-11 x 50 m on the warehouse map, far below the walk's 1e-6 m
inset of its candidates from the outer boundary.

The index: per problem a uniform grid of about :data:`CELLS_PER_SEGMENT` cells per boundary
segment over the boundary's bounding box, each segment listed in every cell its
``eps``-thickened supercover touches (rows from its y-range, per row the x-range of its part
in that row), so that a chord need only test the segments of the cells it crosses (walked
the same way, thickened by ``eps`` too: either thickening alone reaches every segment within
``eps``, both make the rounding of a point to a cell harmless).  A chord with an end outside
the boundary's box is refused before any of that: it is not in the band, and the arithmetic
then only sees coordinates of the boundary's size.  Two implementations: the compiled grid
walk of :mod:`igwo_planner._band_chords` (``_band_chords.c``), which the walks use, and the
numpy reference :func:`clear_numpy`, the same predicate over every (chord, segment of its
problem) pair with no index: equal answers (tested) show the index misses no segment.
"""

from __future__ import annotations

from igwo_planner import _band_chords
from igwo_planner.ragged import ragged
import numpy as np

#: ``eps`` per metre of the largest coordinate magnitude: far above float64 rounding of the
#: orientations (~1e-16 of it), far below the candidates' inset (see the module docstring).
RELATIVE_EPS = 1e-11

#: Grid cells per boundary segment of each problem (more: fewer tests per cell, more cells
#: walked per chord).
CELLS_PER_SEGMENT = 1.0

#: Use the compiled walk (False: the numpy reference, for tests that compare them).
COMPILED = True


class BoundaryIndex:
    """
    The boundary segments of several problems' bands, and per problem a grid of them.

    Built once per set of bands; :meth:`clear` then answers any number of chords, each
    against its own problem's boundary.
    """

    def __init__(self, segments: np.ndarray, owner: np.ndarray, problems: int) -> None:
        """
        Index ``segments`` ((S, 4) float: x0, y0, x1, y1), ``owner[s]`` their problem.

        Problems without segments (an empty band) get a one-cell grid with nothing in it.
        """
        segments = np.asarray(segments, dtype=float).reshape(-1, 4)
        owner = np.asarray(owner, dtype=np.int64)
        order = np.argsort(owner, kind='stable')
        self.segments = np.ascontiguousarray(segments[order])
        owner = owner[order]
        self.problems = problems
        self.count = np.bincount(owner, minlength=problems)
        self.first = np.cumsum(self.count) - self.count
        scale = max(1.0, float(np.abs(self.segments).max(initial=0.0)))
        self.eps = RELATIVE_EPS * scale
        self._build_grids(owner)

    def _build_grids(self, owner: np.ndarray) -> None:
        """Lay a grid over each problem's boundary and list each segment in its cells."""
        low = np.zeros((self.problems, 2))
        high = np.ones((self.problems, 2))
        some = np.flatnonzero(self.count)
        ends = self.segments.reshape(-1, 2, 2)
        if some.size:
            low[some] = np.minimum.reduceat(ends.min(axis=1), self.first[some])
            high[some] = np.maximum.reduceat(ends.max(axis=1), self.first[some])
        self.box = np.full((self.problems, 4), np.inf)
        self.box[:, 2:] = -np.inf  # an empty band holds no chord
        self.box[some] = np.column_stack([low[some] - self.eps, high[some] + self.eps])
        size = high - low
        want = CELLS_PER_SEGMENT * np.maximum(self.count, 1)
        # About ``want`` square cells over the box; a flat box (a straight boundary) is cut
        # along its long side only.
        cell = np.maximum(np.sqrt(size[:, 0] * size[:, 1] / want), size.max(axis=1) / want)
        cell = np.maximum(cell, 1e3 * self.eps)
        self.frame = np.ascontiguousarray(np.column_stack([low, 1.0 / cell]))
        self.shape = (np.floor(size / cell[:, None]).astype(np.int64) + 1)
        cells = self.shape[:, 0] * self.shape[:, 1]
        self.cell_first = np.cumsum(cells) - cells
        segment, cell_index = _cells_touched(self.frame[owner], self.shape[owner],
                                             self.segments, self.eps)
        cell_index += self.cell_first[owner[segment]]
        order = np.argsort(cell_index, kind='stable')
        self.items = np.ascontiguousarray(segment[order])
        self.cell_start = np.concatenate([[0], np.cumsum(np.bincount(
            cell_index, minlength=int(cells.sum())))]).astype(np.int64)

    def clear(self, problem: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """
        Return whether each chord ``starts[k] -> ends[k]`` keeps clear of its boundary.

        ``problem[k]`` is the chord's problem.  A chord whose first end lies in its closed
        band is in the band when this says True (see the module docstring).  A chord with
        an end outside the boundary's bounding box (widened by eps), or not finite, is
        never clear: no such chord lies in the band, and every coordinate the predicate
        then sees is bounded by the boundary's (no overflow).
        """
        problem = np.ascontiguousarray(problem, dtype=np.int64)
        chords = np.ascontiguousarray(np.concatenate(
            [np.asarray(starts, dtype=float).reshape(-1, 2),
             np.asarray(ends, dtype=float).reshape(-1, 2)], axis=1))
        if not COMPILED:
            return clear_numpy(self, problem, chords)
        out = np.empty(problem.size, dtype=bool)
        _band_chords.clear(self.segments, self.box, self.frame, self.shape, self.cell_first,
                           self.cell_start, self.items, problem, chords, self.eps, out)
        return out


def _cells_touched(frame: np.ndarray, shape: np.ndarray, segments: np.ndarray, eps: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (segment, cell) pairs: the grid cells each segment, thickened by eps, touches.

    ``frame[s]`` is the segment's grid (x0, y0, 1 / cell side), ``shape[s]`` its (columns,
    rows), cells numbered row by row.  Rows from the segment's y-range widened by eps; in a
    row, the columns of the x-range of the segment's part within eps of that row, widened
    by eps (the walk of ``_band_chords.c`` for a chord, in numpy); cells clipped to the grid,
    so a point up to eps beyond it falls in its border cells.
    """
    inverse = frame[:, 2]
    u = (segments[:, 0::2] - frame[:, :1]) * inverse[:, None]
    v = (segments[:, 1::2] - frame[:, 1:2]) * inverse[:, None]
    margin = eps * inverse
    v_low, v_high = v.min(axis=1), v.max(axis=1)
    columns, rows = shape[:, 0], shape[:, 1]
    row_low = np.clip(np.floor(v_low - margin), 0, rows - 1).astype(np.int64)
    row_high = np.clip(np.floor(v_high + margin), 0, rows - 1).astype(np.int64)
    segment, rank = ragged(row_high - row_low + 1)
    row = row_low[segment] + rank
    dv = v[:, 1] - v[:, 0]
    sloped = np.abs(dv) > 1e-9  # cells: a flatter segment takes its whole x-range per row
    slope = np.divide(u[:, 1] - u[:, 0], dv, out=np.zeros_like(dv), where=sloped)
    m, lo_v, hi_v = margin[segment], v_low[segment], v_high[segment]
    below = np.clip(row - m, lo_v, hi_v)
    above = np.clip(row + 1.0 + m, lo_v, hi_v)
    at_below = u[segment, 0] + (below - v[segment, 0]) * slope[segment]
    at_above = u[segment, 0] + (above - v[segment, 0]) * slope[segment]
    flat = ~sloped[segment]
    u_low = np.where(flat, u.min(axis=1)[segment], np.minimum(at_below, at_above)) - m
    u_high = np.where(flat, u.max(axis=1)[segment], np.maximum(at_below, at_above)) + m
    last = columns[segment] - 1
    col_low = np.clip(np.floor(u_low), 0, last).astype(np.int64)
    col_high = np.clip(np.floor(u_high), 0, last).astype(np.int64)
    entry, rank = ragged(col_high - col_low + 1)
    return segment[entry], (row[entry] * columns[segment[entry]] + col_low[entry] + rank)


def near_numpy(chords: np.ndarray, segments: np.ndarray, eps: float) -> np.ndarray:
    """
    Return whether each chord comes within ``eps`` of the segment beside it (or crosses it).

    Both (n, 4) float (x0, y0, x1, y1).  The predicate of the module docstring, in the
    operation order of ``near`` in ``_band_chords.c`` (bit-identical answers), after the
    same quick rejection: boxes more than eps apart along x or y hold no near pair.
    """
    ax, ay, bx, by = chords.T
    cx, cy, dx, dy = segments.T
    apart = (np.maximum(cx, dx) < np.minimum(ax, bx) - eps) | \
        (np.maximum(cy, dy) < np.minimum(ay, by) - eps) | \
        (np.minimum(cx, dx) > np.maximum(ax, bx) + eps) | \
        (np.minimum(cy, dy) > np.maximum(ay, by) + eps)
    eps2 = eps * eps
    close = (_distance2(cx, cy, ax, ay, bx, by) <= eps2) | \
        (_distance2(dx, dy, ax, ay, bx, by) <= eps2) | \
        (_distance2(ax, ay, cx, cy, dx, dy) <= eps2) | \
        (_distance2(bx, by, cx, cy, dx, dy) <= eps2)
    c_side = _orientation(ax, ay, bx, by, cx, cy)
    d_side = _orientation(ax, ay, bx, by, dx, dy)
    a_side = _orientation(cx, cy, dx, dy, ax, ay)
    b_side = _orientation(cx, cy, dx, dy, bx, by)
    return ~apart & (close | (_opposite(c_side, d_side) & _opposite(a_side, b_side)))


def _distance2(px: np.ndarray, py: np.ndarray, ux: np.ndarray, uy: np.ndarray,
               vx: np.ndarray, vy: np.ndarray) -> np.ndarray:
    """Return the squared distance from point p to the segment u -> v (a point if u == v)."""
    ex, ey = vx - ux, vy - uy
    wx, wy = px - ux, py - uy
    length2 = ex * ex + ey * ey
    t = np.divide(wx * ex + wy * ey, length2, out=np.zeros_like(length2),
                  where=length2 > 0.0)
    t = np.minimum(np.maximum(t, 0.0), 1.0)
    rx, ry = wx - t * ex, wy - t * ey
    return rx * rx + ry * ry


def _orientation(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray,
                 px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Return twice the signed area of the triangle a, b, p (positive: p left of a -> b)."""
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


def _opposite(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    return ((first > 0.0) & (second < 0.0)) | ((first < 0.0) & (second > 0.0))


def clear_numpy(index: BoundaryIndex, problem: np.ndarray, chords: np.ndarray) -> np.ndarray:
    """
    Return what :meth:`BoundaryIndex.clear` does, testing every segment of each problem.

    ``chords`` is (n, 4).  The reference of the compiled grid walk: no grid, every (chord,
    segment of its problem) pair at once (memory grows with their product: for tests and
    small batches).
    """
    problem = np.asarray(problem, dtype=np.int64)
    if problem.size and (problem.min() < 0 or problem.max() >= index.problems):
        raise ValueError(f'problem numbers must lie in 0..{index.problems - 1}')
    box = index.box[problem]
    inside = (chords[:, 0::2] >= box[:, :1]) & (chords[:, 0::2] <= box[:, 2:3]) & \
        (chords[:, 1::2] >= box[:, 1:2]) & (chords[:, 1::2] <= box[:, 3:])
    inside = inside.all(axis=1)
    chord, rank = ragged(np.where(inside, index.count[problem], 0))
    segment = index.first[problem[chord]] + rank
    near = near_numpy(chords[chord], index.segments[segment], index.eps)
    return inside & (np.bincount(chord[near], minlength=problem.size) == 0)
