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
Exact segment-versus-grid collision test, vectorized over any number of segments.

Semantics (what "touch" and nO mean):

- Every cell is a *closed* square ``[c, c+1] x [r, r+1]`` (cell units).  A segment touches a
  cell when they share at least one point, so a segment that only grazes a cell's corner or
  runs along its edge touches it: a path through the exact corner between two diagonally
  placed blocked cells collides, and so does one sliding along a wall's face.  That is the
  supercover of the closed segment, conservative by construction: a path that is reported
  free keeps a strictly positive distance from every blocked cell.
- Decisions on grid lines use a tolerance of :data:`EPS` cells on the safe side: a point
  within 1e-9 cells of a grid line touches both neighbours.  float64 world -> cell rounding
  is far below that for any map smaller than 10^5 cells a side.
- ``nO`` (the paper's "number of times the path intersects with obstacles", for eq. 11) is
  the number of (segment, blocked cell) pairs that touch: each segment counts each distinct
  blocked cell it touches once; a cell touched by two consecutive segments (e.g. at a
  waypoint) counts for both.  It is a count of obstacle cells, not of connected obstacles.
- Only the *blocked* mask (occupied + inflation) is tested.  Cells outside the map are not
  blocked cells, but the map's exterior is not flyable: a segment with an end point outside
  the closed extent (or not finite) collides and counts one extra contact.  A segment lying
  on the map's border line is allowed (it touches only cells inside).

Method.  For each segment pick the axis along which it is *longer* (x for a mostly
horizontal segment: "row mode").  The segment crosses a few bands (rows, in row mode); in
each band its closed extent along the long axis is an interval ``[lo, hi]`` obtained from
the segment's value at the band's two boundary lines (or at its end points), and the cells
it touches in that band are exactly the columns ``floor(lo - eps) .. floor(hi + eps)``.  A
per-row (per-column) prefix sum of the blocked mask turns each interval into a count in two
lookups.  The work per segment is ``min(|dx|, |dy|) + 2`` bands, not its cell count: an
axis-aligned segment costs the same whatever its length, a diagonal one about half as many
steps as an Amanatides-Woo traversal, and counts come out distinct with no deduplication.
All segments of all agents are processed in one flat (ragged) batch: no Python loop over
agents, segments, bands or cells.

Two implementations of that arithmetic, bit-identical (tested): numpy (~45 whole-batch
calls per batch), the reference, and the same operations as compiled loops in the C
extension :mod:`igwo_planner._collision` (``_collision.c``), which the planner uses.  The
compiled loop also skips, exactly, every run of bands whose bounding box holds no blocked
cell (a summed-area table of 8 x 8 block counts answers that in four lookups; chunks of 32
bands, then 8): on large maps a long segment in open space costs its chunks instead of its
bands, and the band walk is left to the stretches near obstacles (bench/planning.py's
large4000 section).  The paper's setting is bound by numpy's per-call overhead (600
batches of a few thousand bands per plan), so the compiled loops plan it several times as
fast: the figures are bench/planning.py's, in docs/results/bench/planning.json and the
README's performance table (why compiled loops are a C extension: docs/architecture.md).
Maps wider or taller than 32 000 cells (int32 tables) run the numpy form.  The tables are
prefix sums rather than bit rows of the mask (16 times smaller) because counting a band
on bit rows takes about twice as long, on small and 4000 x 4000 maps alike.
"""

from __future__ import annotations

from typing import Any

from igwo_planner import _collision
from igwo_planner.grid import EPS, Grid
from igwo_planner.per_grid import PerGrid
import numpy as np

_BAND_EPS = np.array([[-EPS], [EPS]])


class _Tables:
    """
    Per-grid prefix sums of the blocked mask, padded so that no lookup needs a clip.

    ``flat`` holds two tables back to back, both with ``stride = max(W, H) + 3`` entries per
    band: rows (``height + 2`` bands: -1 .. height) and columns (``width + 2`` bands), then
    a zero tail.  Entry ``[band + 1, c + 2]`` is the number of blocked cells of that band up
    to and including cell ``c`` (entries past the band's end repeat its total).  int16 (a
    band's count is at most its length) for maps up to 32 000 cells a side: half the
    memory traffic of int32 on a large map, and the one type the compiled loops take.
    """

    def __init__(self, grid: Grid) -> None:
        blocked = grid.blocked
        height, width = blocked.shape
        stride = max(height, width) + 3
        dtype = np.int16 if stride <= np.iinfo(np.int16).max else np.int32
        # Both tables are views into one zeroed buffer (no concatenating copy, which costs
        # about a fifth of the build on a 4000 x 4000 map).  Zero tail: the junk pair
        # between two segments may index up to one band row plus one row length past the
        # column table; it is discarded, but must stay in bounds.
        n_rows, n_cols = (height + 2) * stride, (width + 2) * stride
        self.flat = np.zeros(n_rows + n_cols + 2 * stride + 8, dtype=dtype)
        rows = self.flat[:n_rows].reshape(height + 2, stride)
        # Row prefix sums by strips of rows too: into the strided rows of the table, a
        # whole-map cumsum goes through a whole-map temporary (2 bytes a cell).
        for r0 in range(0, height, _STRIP_ROWS):
            r1 = min(r0 + _STRIP_ROWS, height)
            np.cumsum(blocked[r0:r1], axis=1, dtype=dtype, out=rows[1 + r0:1 + r1, 2:width + 2])
        rows[1:-1, width + 2:] = rows[1:-1, width + 1:width + 2]
        cols = self.flat[n_rows:n_rows + n_cols].reshape(width + 2, stride)
        # Column prefix sums down strips of _STRIP columns: the transposed write of one
        # strip stays in cache, where a whole-map transposed cumsum runs ~3x slower.
        for c0 in range(0, width, _STRIP):
            c1 = min(c0 + _STRIP, width)
            np.cumsum(blocked[:, c0:c1], axis=0, dtype=dtype,
                      out=cols[1 + c0:1 + c1, 2:height + 2].T)
        cols[1:-1, height + 2:] = cols[1:-1, height + 1:height + 2]
        self.stride = stride
        self.blocks = _block_table(rows, height, width)
        self.column_shift = np.array([[1.0 - EPS + stride], [2.0 + EPS + stride]])
        self.col_offset = rows.size
        self.width = width
        self.height = height
        # world -> cell transform and closed extent, for the compiled world-coordinate entry
        self.frame = np.array([grid.origin_x, grid.origin_y, grid.resolution, *grid.extent],
                              dtype=float)


#: Columns per strip of the column table's build, rows per strip of the row table's (see
#: :class:`_Tables`).
_STRIP = 32
_STRIP_ROWS = 256
#: log2 of the side (cells) of the blocks of :func:`_block_table`, and the bands per box
#: test of the compiled walk: chunks, then sub-chunks of blocked chunks (32 / 8 measured
#: fastest of 8..64 / 4..16 at 4000 x 4000).  Defined in _collision.c.
BLOCK_SHIFT = _collision.BLOCK_SHIFT
CHUNK_BANDS = _collision.CHUNK_BANDS
INNER_BANDS = _collision.INNER_BANDS
#: Use the compiled loops (False: the numpy form everywhere, for tests that compare them).
COMPILED = True


def _block_table(row_prefix: np.ndarray, height: int, width: int) -> np.ndarray:
    """
    Return the summed-area table of the blocked-cell counts of 8 x 8 blocks (int32).

    Entry ``[i, j]`` is the number of blocked cells in block rows < i and block columns
    < j, so any rectangle of blocks is counted in four lookups.  The compiled kernel uses
    it to skip, exactly, every run of bands whose bounding box holds no blocked cell: the
    work of a long segment in open space is then its number of chunks, not of bands.  A
    1/64-size table (about 1 MB on a 4000 x 4000 map) stays in cache, unlike a full-size
    one.  Read off the row table's prefix sums (``row_prefix``, laid out as in
    :class:`_Tables`) at the block edges, so the blocked mask is not scanned again.
    """
    side = 1 << BLOCK_SHIFT
    rows, cols = -(-height // side), -(-width // side)
    # Entry c + 2 of a row counts its cells up to column c: block j starts after entry
    # j * side + 1; past the row's end the entries repeat its total.
    edges = np.minimum(np.arange(cols + 1) * side + 1, width + 1)
    per_row = np.zeros((rows * side, cols), dtype=np.int32)
    per_row[:height] = np.diff(row_prefix[1:height + 1, edges], axis=1)
    counts = per_row.reshape(rows, side, cols).sum(axis=1, dtype=np.int32)
    table = np.zeros((rows + 1, cols + 1), dtype=np.int32)
    np.cumsum(np.cumsum(counts, axis=0, dtype=np.int32), axis=1, dtype=np.int32,
              out=table[1:, 1:])
    return table


_tables: PerGrid[_Tables] = PerGrid(_Tables)


def _to_cells(grid: Grid, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return cell-unit coordinates clipped to the extent, and the outside mask."""
    u = (xy[..., 0] - grid.origin_x) / grid.resolution
    v = (xy[..., 1] - grid.origin_y) / grid.resolution
    width, height = grid.width, grid.height
    with np.errstate(invalid='ignore'):
        outside = ~((u >= 0.0) & (u <= width) & (v >= 0.0) & (v <= height))
    if outside.any():
        u = np.clip(np.nan_to_num(u), 0.0, width)
        v = np.clip(np.nan_to_num(v), 0.0, height)
    return u, v


def segment_obstacle_counts(grid: Grid, p0: Any, p1: Any, *,
                            any_hit: bool = False) -> np.ndarray:
    """
    Return, for each segment ``p0[i] -> p1[i]`` (world metres), its nO (see module doc).

    ``p0`` and ``p1`` are (..., 2); the result has shape (...) and dtype int64.  With
    ``any_hit`` the compiled walk of a segment stops at its first blocked cell: the result
    is positive exactly where nO is, but no longer nO (what a yes/no test needs, at a
    fraction of the cost for long segments that collide early).
    """
    a = np.asarray(p0, dtype=float)
    b = np.asarray(p1, dtype=float)
    shape = np.broadcast_shapes(a.shape, b.shape)[:-1]
    a = np.broadcast_to(a, (*shape, 2)).reshape(-1, 2)
    b = np.broadcast_to(b, (*shape, 2)).reshape(-1, 2)
    tables = _tables(grid)
    if _compiled(tables):  # the conversion too in one compiled call (no numpy overhead)
        out = np.empty(a.shape[0], dtype=np.int64)
        _collision.world_segment_counts(
            tables.flat, tables.blocks, float(tables.stride), float(tables.col_offset),
            float(tables.width), float(tables.height), tables.frame,
            np.ascontiguousarray(a), np.ascontiguousarray(b), out, any_hit)
        return out.reshape(shape)
    u0, v0 = _to_cells(grid, a)
    u1, v1 = _to_cells(grid, b)
    counts = _band_counts_numpy(tables, np.stack([u0, v0, u1, v1]))
    outside = ~(grid.contains(a) & grid.contains(b))
    return (counts + outside).reshape(shape)


def _compiled(tables: _Tables) -> bool:
    """Whether the compiled loops take this grid (int16 tables: up to 32 000 cells a side)."""
    return COMPILED and tables.flat.dtype == np.int16


def _band_counts_numpy(tables: _Tables, pts: np.ndarray,
                       lengths: np.ndarray | None = None) -> np.ndarray:
    """
    Count distinct blocked cells touched by each segment.

    ``pts`` is (4, S): rows u0, v0, u1, v1 in cell units, inside ``[0, W] x [0, H]``.
    Written for few numpy calls (about 40 whatever the number of segments): the optimizer
    calls it three times per iteration with a few thousand bands, where per-call overhead
    dominates.  Per-segment quantities are stacked and repeated together.
    """
    nseg = pts.shape[1]
    if nseg == 0:
        return np.zeros(0, dtype=np.int64)
    delta = pts[2:] - pts[:2]
    if lengths is not None:  # the objective's segment lengths (cell units), for free
        np.hypot(delta[0], delta[1], out=lengths)
    size = np.abs(delta)
    row_mode = size[1] <= size[0]
    # 'a' is the long axis (searched by prefix sums), 'b' the banded one; (2, S) = ends.
    band = np.where(row_mode, pts[1::2], pts[0::2])
    along = np.where(row_mode, pts[0::2], pts[1::2])
    # Orient every segment so that b increases: the first breakpoint is then its start.
    span = np.empty((2, nseg))
    np.minimum(band[0], band[1], out=span[0])
    np.maximum(band[0], band[1], out=span[1])
    a0 = np.where(band[1] < band[0], along[1], along[0])
    b0 = span[0]
    db = span[1] - b0
    bands = np.floor(span + _BAND_EPS)
    band_lo = bands[0]
    npts = (bands[1] - band_lo).astype(np.intp)
    npts += 2  # breakpoints = bands + 1
    # slope = d(long) / d(band), the same whichever way the segment runs.
    ratio = np.where(row_mode, delta, delta[::-1])
    # Within EPS of parallel to the bands counts as parallel (safe side, as on grid lines):
    # it also keeps the slope finite (a subnormal db would overflow it).
    flat = db < EPS
    slope = ratio[0] / np.where(flat, 1.0, ratio[1])  # unused for flat segments (see below)
    ends = np.add.accumulate(npts)
    starts = ends - npts
    total = int(ends[-1])
    # Breakpoint k of the flat batch (segment s, local index j = k - starts[s]) is the
    # long-axis value at band line band_lo + j, clamped to the segment:
    #   a0 + clip(band_lo + j - b0, 0, db) * slope,
    # so j = 0 gives a0, the last j gives a1, and lines a rounding away from [b0, b1] stay
    # on the segment.  The offset never exceeds |db|, so the product never exceeds |da|.
    # Per-segment constants are repeated in blocks of <= 4 columns (numpy's repeat has a
    # fast path for rows of <= 32 bytes).  The offset is computed as (band_lo + j) - b0: an
    # integer line minus a nearby coordinate, which is exact (Sterbenz) exactly where it
    # matters, for a segment almost parallel to the bands whose slope is huge.
    line = np.empty((nseg, 4))  # 4 columns: numpy's repeat is fastest for 32-byte rows
    line[:, 0] = db
    line[:, 1] = slope
    line[:, 2] = a0
    line[:, 3] = np.where(row_mode, 0.0, float(tables.col_offset))  # which table
    index = np.empty((nseg, 2))
    index[:, 0] = band_lo - starts
    index[:, 1] = b0
    line = line.repeat(npts, axis=0).T
    index = index.repeat(npts, axis=0).T
    band_line = np.arange(total, dtype=float)
    band_line += index[0]  # band_lo + j: an integer, exact
    bp = band_line - index[1]
    np.maximum(bp, 0.0, out=bp)
    np.minimum(bp, line[0], out=bp)
    bp *= line[1]
    bp += line[2]
    pairs = np.empty((2, total - 1))
    np.minimum(bp[:-1], bp[1:], out=pairs[0])
    np.maximum(bp[:-1], bp[1:], out=pairs[1])
    if np.logical_or.reduce(flat):
        # A segment along a band (e.g. horizontal in row mode) covers its whole interval in
        # each band it touches (one, or two when it lies on a grid line or within EPS of
        # one, where it is taken to touch both over its whole length).
        idx = np.flatnonzero(flat)
        count = npts[idx] - 1
        pos = np.repeat(starts[idx] - (np.cumsum(count) - count), count) + np.arange(
            int(count.sum()))
        pairs[0, pos] = np.repeat(np.minimum(along[0, idx], along[1, idx]), count)
        pairs[1, pos] = np.repeat(np.maximum(along[0, idx], along[1, idx]), count)
    # Table entries: band k's row is k + 1, and "cells up to column c" is entry c + 2 of
    # it (two pad entries on the left), so cells lo..hi are entries hi + 2 minus lo + 1:
    #   offset + (band + 1) * stride + floor(lo - EPS) + 1   (and hi + EPS, + 2).
    # The "+ stride" of the row is folded into the shift (an integer: floors are kept).
    pairs += tables.column_shift
    np.floor(pairs, out=pairs)
    band_line *= tables.stride
    band_line += line[3]
    pairs += band_line[:-1]
    looked_up = tables.flat.take(pairs.astype(np.intp))
    counts = looked_up[1] - looked_up[0]
    # The pair straddling two segments (last breakpoint of one, first of the next) is
    # junk (its lookups land in the table's zero tail at worst): drop it.
    counts[ends[:-1] - 1] = 0
    return np.add.reduceat(counts, starts, dtype=np.int64)


#: The largest count limit (:func:`count_limits`); _collision.c's COUNT_LIMIT_MAX.
COUNT_LIMIT_MAX = 2.0 ** 62


def count_limits(base: np.ndarray, per_cell: float, length: np.ndarray) -> np.ndarray:
    """
    Return the count limits ``floor(base - per_cell * length)``, within [0, 2^62], int64.

    What :func:`cell_path_counts` derives from its ``count_limits`` and ``limit_per_cell``
    for paths of these lengths (cells), in the same double arithmetic as the compiled walk
    (``count_limit`` in _collision.c), so that a caller can tell which counts may have
    been cut short.
    """
    cap = np.asarray(base, dtype=float) - per_cell * np.asarray(length, dtype=float)
    return np.floor(np.clip(cap, 0.0, COUNT_LIMIT_MAX)).astype(np.int64)


def cell_path_counts(grid: Grid, interior: np.ndarray, start: np.ndarray,
                     goal: np.ndarray, count_limits: np.ndarray | None = None,
                     limit_per_cell: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """
    Return (length in cells, nO) of the paths start -> interior points -> goal.

    The objective's batch: ``interior`` is (n, 2 k) cell-unit coordinates (x, y, x, y, ...)
    of each path's k interior points; ``start`` and ``goal`` (2,) are inside the map.  A
    path with an interior point off the map (or NaN) counts one extra contact, computed
    with that point clipped onto the map.  With ``count_limits`` ((n,) float, not NaN) a
    path whose nO exceeds its limit, :func:`count_limits` of it, ``limit_per_cell`` and
    the path's length, may come back with any count above the limit instead (the compiled
    walk stops there; the numpy form counts on): what a caller needs that only ranks such
    paths below a known value, a value that grows with the length and the count
    (:meth:`igwo_planner.objective.PathObjective.__call__`).  Lengths are exact either way.
    """
    tables = _tables(grid)
    limits = np.array([grid.width, grid.height], dtype=float)
    n, dim = interior.shape
    if _compiled(tables):
        lengths = np.empty(n)
        counts = np.empty(n, dtype=np.int64)
        caps = None if count_limits is None else np.ascontiguousarray(count_limits,
                                                                      dtype=float)
        _collision.path_counts(tables.flat, tables.blocks, float(tables.stride),
                               float(tables.col_offset),
                               np.ascontiguousarray(interior, dtype=float),
                               np.ascontiguousarray(start, dtype=float),
                               np.ascontiguousarray(goal, dtype=float), limits, lengths,
                               counts, caps, float(limit_per_cell))
        return lengths, counts
    m = dim // 2 + 2
    pts = np.empty((4, n, m - 1))
    points = interior.reshape(n, m - 2, 2).transpose(2, 0, 1)
    pts[:2, :, 1:] = points
    pts[2:, :, :-1] = points
    pts[:2, :, 0] = np.asarray(start, dtype=float)[:, None]
    pts[2:, :, -1] = np.asarray(goal, dtype=float)[:, None]
    # Off the map (or NaN): only looked at per path when the batch is not all inside.
    # (ufunc reductions directly: the ndarray methods and np.all cost microseconds of
    # Python overhead each, which adds up over 600 calls per plan)
    upper = np.tile(limits, m - 2)
    outside = None
    if not (np.minimum.reduce(interior, axis=None) >= 0.0
            and np.maximum.reduce(interior - upper, axis=None) <= 0.0):
        outside = ~((interior >= 0.0) & (interior <= upper)).all(axis=1)
        pts = np.clip(np.nan_to_num(pts), 0.0, np.tile(limits, 2)[:, None, None])
    segment = np.empty((n, m - 1))
    counts = _band_counts_numpy(tables, pts.reshape(4, -1), segment.reshape(-1))
    n_obstacles = np.add.reduce(counts.reshape(n, m - 1), axis=1)
    if outside is not None:
        n_obstacles += outside
    return np.add.reduce(segment, axis=1), n_obstacles


def segments_collide(grid: Grid, p0: Any, p1: Any) -> np.ndarray:
    """Return whether each segment touches a blocked cell or leaves the map (bool (...))."""
    return segment_obstacle_counts(grid, p0, p1, any_hit=True) > 0


def first_free_detours(grid: Grid, a: np.ndarray, b: np.ndarray, via: np.ndarray,
                       order: np.ndarray) -> np.ndarray:
    """
    Return, per vertex i, the first candidate of ``order[i]`` whose detour is collision-free.

    The detour is ``a[i] -> via[i, j]`` and ``b[i] -> via[i, j]`` (world metres; ``a``, ``b``
    (k, 2), ``via`` (k, c, 2), ``order`` (k, c) candidate numbers); -1 where none is free.
    What :func:`segments_collide` on all k c pairs and a pick of the first free in that
    order give, but the compiled form stops at the first free candidate: a caller trying
    candidates best first (the seed's elastic band) walks the segments of one free
    candidate per vertex instead of all of them.
    """
    k, c = order.shape
    flat = np.ascontiguousarray(via, dtype=float).reshape(k * c, 2)
    order = np.ascontiguousarray(order, dtype=np.int64)
    tables = _tables(grid)
    if _compiled(tables):
        out = np.empty(k, dtype=np.int64)
        _collision.first_free_detours(
            tables.flat, tables.blocks, float(tables.stride), float(tables.col_offset),
            float(tables.width), float(tables.height), tables.frame,
            np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float), flat,
            order, out)
        return out
    bad = segments_collide(grid, np.vstack([np.repeat(a, c, axis=0), np.repeat(b, c, axis=0)]),
                           np.vstack([flat, flat]))
    bad = (bad[:k * c] | bad[k * c:]).reshape(k, c)
    free = ~np.take_along_axis(bad, order, axis=1)
    first = np.take_along_axis(order, np.argmax(free, axis=1)[:, None], axis=1)[:, 0]
    return np.where(free.any(axis=1), first, -1)


def last_free(grid: Grid, origin: np.ndarray, targets: np.ndarray) -> int:
    """
    Return the largest s whose segment ``origin -> targets[s]`` is collision-free, or -1.

    (world metres, ``targets`` (S, 2)).  The farthest-visible question of string pulling:
    the compiled form walks the targets from the last one down and stops at the first free
    one, instead of walking every target's segment.
    """
    origin = np.ascontiguousarray(origin, dtype=float).reshape(2)
    targets = np.ascontiguousarray(targets, dtype=float).reshape(-1, 2)
    tables = _tables(grid)
    if _compiled(tables):
        return _collision.last_free(tables.flat, tables.blocks, float(tables.stride),
                                    float(tables.col_offset), float(tables.width),
                                    float(tables.height), tables.frame, origin, targets)
    free = np.flatnonzero(~segments_collide(grid, np.broadcast_to(origin, targets.shape),
                                            targets))
    return int(free[-1]) if free.size else -1


def points_collide(grid: Grid, xy: Any) -> np.ndarray:
    """
    Return whether each point touches a blocked cell (closed cells) or is off the map.

    Stricter than :meth:`Grid.is_free` on cell borders: a point on the edge between a free
    and a blocked cell collides here, since every path through it does.
    """
    pts = np.asarray(xy, dtype=float)
    return segments_collide(grid, pts, pts)


def path_obstacle_counts(grid: Grid, paths: Any) -> np.ndarray:
    """Return nO for each path: (n, m, 2) -> (n,), or (m, 2) -> scalar int."""
    arr = np.asarray(paths, dtype=float)
    if arr.ndim < 2 or arr.shape[-1] != 2:
        raise ValueError(f'paths must be (..., m, 2), got shape {arr.shape}')
    if arr.shape[-2] < 2:
        return segment_obstacle_counts(grid, arr[..., 0, :], arr[..., 0, :])
    counts = segment_obstacle_counts(grid, arr[..., :-1, :], arr[..., 1:, :])
    return counts.sum(axis=-1)


def path_collides(grid: Grid, path: Any) -> bool:
    """
    Return whether a (k, 2) world path touches any blocked cell or leaves the map.

    The final re-check before a plan is reported feasible.  An empty path collides.
    """
    arr = np.asarray(path, dtype=float)
    if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] != 2:
        return True
    return bool(path_obstacle_counts(grid, arr) > 0)


def invalid_pose_indices(grid: Grid, path: Any) -> np.ndarray:
    """
    Return the indices of the poses of a (k, 2) path that make it invalid, ascending.

    A pose is listed when it touches a blocked cell (or is off the map, or not finite), or
    when the segment from it to the next pose does: the exact test a plan is checked with
    (:func:`path_collides` is True exactly when this is not empty, for k >= 1). Nav2's
    ``is_path_valid`` answers with these indices, so a caller can see where the map
    changed under its path. One batch for all poses and segments.
    """
    pts = np.asarray(path, dtype=float).reshape(-1, 2)
    bad = points_collide(grid, pts)
    if len(pts) > 1:
        bad[:-1] |= segments_collide(grid, pts[:-1], pts[1:])
    return np.flatnonzero(bad)
