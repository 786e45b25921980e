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
A geofence from the planner's own map: one inclusion polygon, exclusions around obstacles.

What is fenced.  The obstacles are the grid's *occupied* cells: the same
``occupied_threshold`` and unknown policy the planner uses (unknown space counts as an
obstacle by default).  The inflated band around them is not fenced as such; it is the room
the fence is allowed to grow into.  The inclusion polygon is one of (:data:`INCLUSIONS`):

- ``free_space`` (the default): the outline of the free space that holds ``start`` (a point
  the planned paths start from: the bridge takes its plan's, the CLI ``--start``).  Walls
  along the map's border become the inclusion polygon's edges instead of an exclusion ring
  (which, having a hole, had to be cut in two), and obstacles outside the start's free
  space are not fenced at all: depot needs 726 vertices instead of 1612 at the default
  margin.  It fences in only the paths from that start's side of the map (and fills free
  pockets no such path can reach, which counts as free area given up).
- ``extent``: the map's extent grown by the margin (4 vertices; the planner never leaves
  the map, and the map's exterior is not an obstacle), every obstacle an exclusion.

The two promises, both checked on the result before it is returned (an exact polygon test
with shapely/GEOS, not a sampled one):

- **Conservative.**  Every occupied cell (a closed square) lies inside an exclusion polygon
  or outside the inclusion polygon, with ``guard`` metres to spare all round, so that
  rounding the vertices to MAVLink's 1e-7 degrees (at most 0.56 cm per axis, 0.79 cm
  diagonally) cannot uncover an obstacle.  The construction only ever offsets outward from
  the exact cell squares.
- **Flyable.**  No fence edge lies farther than ``margin - guard`` from an occupied cell
  (except the inclusion's edges on the grown extent), and (``extent``) no exclusion reaches
  farther.  The planner keeps every point of every path at least R (the inflation radius,
  to 1e-12 relative) from every occupied square: a cell is blocked when its closed square
  is closer than R to an occupied square, and a path only touches the closed squares of
  free cells (see :mod:`igwo_planner.grid`).  Both the path's waypoints and the fence's
  vertices are rounded to 1e-7 degrees on the way to the autopilot, each by at most
  0.79 cm < ``guard``; so with ``margin <= R - guard`` a fence edge (rounded) stays within
  ``R - 2 guard + 0.79 cm`` of an obstacle and a path (rounded) at least ``R - 0.79 cm``
  from it: at least 0.4 cm apart.  A path starts in the start's free region and never
  meets a fence edge, so it stays inside the inclusion and outside every exclusion, for
  every path :func:`igwo_planner.planning.plan` returns on that grid.  A larger margin is
  refused.  The default margin is half the inflation radius, capped at that bound.

Construction.  The occupied cells' exact outlines are traced on the cell-corner lattice
(rectilinear rings, vectorized: every corner vertex finds its successor with one sorted
search per direction, and rings are ordered by pointer doubling), one polygon with holes per
4-connected component.  Components closer than 2 margin are grouped (:func:`_clusters`);
each group is offset outward, closed (offset out then back in, which merges obstacles and
fills notches narrower than the margin allows) and simplified with Douglas-Peucker at a
tolerance inside the band ``[guard, margin - guard]``; its convex hull and its oriented
bounding rectangle (4 vertices: a box) are candidates too.  The candidate with the fewest
vertices that lies in the band is kept; the last resort, an offset to the middle of the
band, lies in it by construction.  MAVLink fence polygons have no holes.  ``extent``: a
hole that lies within the band is filled, any other one is removed by cutting the polygon
in two along a vertical line through the hole.  ``free_space``: the grown extent minus the
group outlines, the part that holds the start; its shell is the inclusion and its holes
(simple rings by nature) the exclusions.

Lower bound.  :func:`lower_bound` counts the vertices below which no fence within the
margin exists, whatever its construction: an exclusion stays within the margin of its
obstacles so it cannot span two groups, and the (simple) inclusion polygon must hold every
free cell a path may reach, hence every region those cells enclose, so each group in such a
region needs an exclusion of >= 3 vertices; the inclusion has >= 3.  :class:`FenceError`
gives it beside the count the map needs, so a miss says whether a better simplification
could fit the budget or no fence can (depot at 0.2 m: 726 needed, at least 108).

Vertex budget.  Autopilots store few fence points.  ArduPilot: "polygon fences with up to
70 points" (ardupilot.org/plane/docs/common-polygon_fence.html) in the fence area of its
StorageManager; AC_PolyFence_loader stores 8 bytes per vertex and a polygon's vertex count
in one byte (at most 255 per polygon), and with ``BRD_SD_FENCE`` > 0 it attaches a file of
that many kB on the microSD card (``APM/fence.stg``, AC_PolyFence_loader::init) instead,
about 127 vertices per kB.  PX4: dataman's ``DM_KEY_FENCE_POINTS_MAX`` is
``GEOFENCE_MAX_VERTICES`` = 64 (16 under ``MEMORY_CONSTRAINED_SYSTEM`` in older dataman.h);
PX4/PX4-Autopilot#18870 proposed 128 and was closed.  :data:`DEFAULT_MAX_VERTICES` is
therefore 64 items, the common floor, every polygon's vertices counted, the inclusion
polygon included; raise it for an ArduPilot with ``BRD_SD_FENCE``.  When the map cannot be
fenced within budget and margin, :class:`FenceError` says so in one line, with the count it
needs and the lower bound.

Limits: 2-D only (altitude is not fenced), and an exclusion polygon is a promise about the
map as received: obstacles that appear later are not in it.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from igwo_planner.grid import Grid, inflate
import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
import shapely

#: Fence items ArduPilot and PX4 both store (see the module docstring).
DEFAULT_MAX_VERTICES = 64

#: What the inclusion polygon follows: the free space that holds the start, or the map's
#: extent (see the module docstring).
INCLUSIONS = ('free_space', 'extent')
DEFAULT_INCLUSION = 'free_space'

#: Metres kept on both sides of the band for the rounding of vertices to 1e-7 degrees
#: (at most 0.56 cm per axis, 0.79 cm diagonally, at any latitude).
GUARD = 0.01

#: Douglas-Peucker tolerances tried, as fractions of the band width (margin - 2 guard).
_TOLERANCES = (0.45, 0.2)

#: Segments per quarter circle of the offset arcs (chords lie inside the true offset).
_QUAD_SEGS = 4

_OUT_OF_BAND = np.iinfo(np.int64).max

FOUR_CONNECTED = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)

# Direction codes in counter-clockwise order, so that a left turn is +1 (mod 4).
_STEP = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], dtype=np.int64)


class FenceError(ValueError):
    """The map cannot be fenced as asked (budget, margin or map); the message says why."""


@dataclass(frozen=True)
class Fence:
    """
    A geofence in the map frame (metres): polygons as (k, 2) vertex arrays, not closed.

    ``area_given_up`` is the area (m^2) of the map outside occupied cells that the fence
    forbids (inside an exclusion or outside the inclusion): the free space it gives up.
    Along obstacles it is in the inflated band, which the planner does not use either;
    ``free_space`` also gives up what no path from its start reaches.  ``free_area`` is the
    map's area outside occupied cells, for scale.  ``kind`` is the inclusion's
    (:data:`INCLUSIONS`), ``lower_bound`` :func:`lower_bound` at this margin and start.
    """

    inclusion: np.ndarray
    exclusions: tuple[np.ndarray, ...]
    margin: float
    guard: float
    area_given_up: float
    free_area: float
    kind: str = 'extent'
    lower_bound: int = 4

    @property
    def vertex_count(self) -> int:
        """Return the number of fence items: every vertex of every polygon."""
        return int(len(self.inclusion) + sum(len(p) for p in self.exclusions))


def default_margin(grid: Grid, guard: float = GUARD) -> float:
    """Return half the inflation radius, capped at the flyable bound (see module)."""
    return max(0.0, min(0.5 * grid.inflation_radius, max_margin(grid, guard)))


def max_margin(grid: Grid, guard: float = GUARD) -> float:
    """Return the largest margin that cannot reach a planned path: R - guard (see module)."""
    return max(0.0, grid.inflation_radius - guard)


# ---------------------------------------------------------------- exact outlines
def _rings(mask: np.ndarray) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """
    Trace the outlines of the True cells of ``mask`` on the cell-corner lattice.

    Returns (rings, component label per ring, signed area per ring).  Each ring is an
    (n, 2) array of integer lattice vertices (x = column, y = row of the original mask), with
    the cells on its left: outer boundaries counter-clockwise (positive area), holes
    clockwise.  Components are 4-connected; where two cells touch only at a corner, each
    ring turns towards its own cell, so rings are simple and only touch.
    """
    padded = np.pad(mask, 1)
    # 2x2 neighbourhood of every lattice vertex (i, j) of the mask, i in 0..W, j in 0..H.
    a = padded[:-1, :-1]  # bottom-left cell of the vertex
    b = padded[:-1, 1:]   # bottom-right
    c = padded[1:, :-1]   # top-left
    d = padded[1:, 1:]    # top-right
    out = np.stack([d & ~b, c & ~d, a & ~c, b & ~a])  # +x, +y, -x, -y with cells on the left
    into = np.stack([c & ~a, a & ~b, b & ~d, d & ~c])
    count = out.sum(axis=0)
    corner = (count == 1) & ~np.any(out & into, axis=0)
    saddle = count == 2
    jj, ii = np.nonzero(corner)
    out_dir = np.argmax(out[:, jj, ii], axis=0)
    in_dir = np.argmax(into[:, jj, ii], axis=0)
    sj, si = np.nonzero(saddle)
    # A saddle is two nodes; each turns left (towards the cell it was following).
    s_in = np.stack([np.argmax(into[:, sj, si], axis=0),
                     3 - np.argmax(into[::-1, sj, si], axis=0)], axis=1).reshape(-1)
    node_i = np.concatenate([ii, np.repeat(si, 2)]).astype(np.int64)
    node_j = np.concatenate([jj, np.repeat(sj, 2)]).astype(np.int64)
    node_in = np.concatenate([in_dir, s_in])
    node_out = np.concatenate([out_dir, (s_in + 1) % 4])
    n = node_i.size
    if n == 0:
        return [], np.zeros(0, dtype=np.int64), np.zeros(0)
    succ = np.empty(n, dtype=np.int64)
    span = max(padded.shape) + 2
    for direction in range(4):
        horizontal = direction % 2 == 0
        key = node_j * span + node_i if horizontal else node_i * span + node_j
        targets = np.flatnonzero(node_in == direction)
        order = targets[np.argsort(key[targets], kind='stable')]
        sorted_keys = key[order]
        sources = np.flatnonzero(node_out == direction)
        if direction < 2:  # +x, +y: the next node along the line
            pos = np.searchsorted(sorted_keys, key[sources], side='right')
        else:
            pos = np.searchsorted(sorted_keys, key[sources], side='left') - 1
        succ[sources] = order[pos]
    # Rings are the cycles of succ; label them and order each one by list ranking.
    graph = csr_matrix((np.ones(n), (np.arange(n), succ)), shape=(n, n))
    _, ring_of = connected_components(graph, directed=True, connection='weak')
    head = np.full(ring_of.max() + 1, n, dtype=np.int64)
    np.minimum.at(head, ring_of, np.arange(n))
    is_head = head[ring_of] == np.arange(n)
    nxt = succ.copy()
    last = np.flatnonzero(is_head[succ])  # the node before each head ends its list
    nxt[last] = last
    dist = np.where(nxt == np.arange(n), 0, 1)
    for _ in range(math.ceil(math.log2(max(n, 2))) + 1):
        dist = dist + np.where(nxt != np.arange(n), dist[nxt], 0)
        nxt = nxt[nxt]
    order = np.lexsort((-dist, ring_of))
    bounds = np.flatnonzero(np.diff(ring_of[order])) + 1
    xy = np.stack([node_i[order], node_j[order]], axis=1)
    rings = np.split(xy, bounds)
    starts = np.concatenate([[0], bounds])
    # The cell on the left of each ring's first edge gives its component.
    labels, _ = ndimage.label(padded, structure=FOUR_CONNECTED)
    first = order[starts]
    fo, fi, fj = node_out[first], node_i[first], node_j[first]
    cell_dx = np.array([1, 0, 0, 1])[fo]  # vertex (i, j) has padded cells i, i + 1
    cell_dy = np.array([1, 1, 0, 0])[fo]
    ring_label = labels[fj + cell_dy, fi + cell_dx]
    area = np.array([_signed_area(r) for r in rings])
    return rings, ring_label, area


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0].astype(float), ring[:, 1].astype(float)
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def obstacle_polygons(grid: Grid) -> list[shapely.Geometry]:
    """Return the exact outline of each 4-connected component of occupied cells (metres)."""
    rings, ring_label, area = _rings(np.asarray(grid.occupied))
    origin = np.array([grid.origin_x, grid.origin_y])
    shells: dict[int, np.ndarray] = {}
    holes: dict[int, list[np.ndarray]] = {}
    for ring, label, signed in zip(rings, ring_label.tolist(), area.tolist(), strict=True):
        world = ring * grid.resolution + origin
        if signed > 0:
            shells[label] = world
        else:
            holes.setdefault(label, []).append(world)
    polygons = [shapely.Polygon(shells[label], holes.get(label, [])) for label in sorted(shells)]
    # A component that touches itself at a corner traces a shell through that vertex twice;
    # make_valid re-expresses the same point set as a valid (multi)polygon.
    return list(shapely.make_valid(np.array(polygons, dtype=object)))


# ---------------------------------------------------------------- simplification
def _clusters(grid: Grid, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Label the obstacle components and the groups no fence within ``margin`` can split.

    Returns (component label per occupied cell, 4-connected, 0 elsewhere; group label per
    component 1..n, at index label - 1).  Two components whose squares are closer than
    2 margin share a group: the cells whose square is closer than the margin to an occupied
    one (:func:`igwo_planner.grid.inflate`) join them, 8-connected.  Components further apart
    can only share a group when the cells in between do (a few cells over), so groups may be
    merged more than needed, never less: a polygon within the margin of its obstacles never
    spans two groups.
    """
    occupied = np.asarray(grid.occupied)
    labels, count = ndimage.label(occupied, structure=FOUR_CONNECTED)
    near, _ = ndimage.label(inflate(occupied, margin / grid.resolution),
                            structure=np.ones((3, 3), dtype=bool))
    group = ndimage.labeled_comprehension(near, labels, np.arange(1, count + 1),
                                          lambda v: v[0], np.int64, 0)
    return labels, group


def _groups(grid: Grid, margin: float) -> list[np.ndarray]:
    """Return the indices of obstacle polygons close enough (2 margin) to share a polygon."""
    _, group = _clusters(grid, margin)
    # obstacle_polygons() is sorted by component label 1..n: map each to its group.
    order = np.argsort(group, kind='stable')
    return np.split(order, np.flatnonzero(np.diff(group[order])) + 1)


def lower_bound(grid: Grid, margin: float, start: tuple[float, float] | None = None) -> int:
    """
    Return a number of vertices below which no fence within ``margin`` exists.

    Any fence polygon is simple and stays within ``margin`` of an obstacle, so no exclusion
    spans two groups of :func:`_clusters`.  The inclusion polygon must hold every free cell
    the planner may reach (from ``start``, or anywhere when it is None), hence, being
    simple, every bounded region those cells enclose: each group inside one needs an
    exclusion of its own (>= 3 vertices), and the inclusion has >= 3.  Groups that touch
    the unbounded outside (walls along the map's border) may be left outside it.
    """
    occupied = np.asarray(grid.occupied)
    if not occupied.any():
        return 3
    free = ~np.asarray(grid.blocked)
    if start is not None:
        cell = grid.world_to_cell(np.asarray(start, dtype=float))
        reached, _ = ndimage.label(free, structure=FOUR_CONNECTED)
        free &= reached == reached[cell[1], cell[0]]  # nothing when its cell is blocked
    outside, _ = ndimage.label(np.pad(~free, 1, constant_values=True),
                               structure=np.ones((3, 3), dtype=bool))
    enclosed = outside[1:-1, 1:-1] != outside[0, 0]
    labels, group = _clusters(grid, margin)
    inside = np.unique(labels[occupied & enclosed])
    return 3 + 3 * int(np.unique(group[inside - 1]).size)


def _without_holes(part: shapely.Polygon, outer: shapely.Geometry) -> list[shapely.Polygon]:
    """Fill the holes that lie within ``outer``; cut the polygon through the others."""
    kept = [h for h in part.interiors if not outer.covers(shapely.Polygon(h))]
    part = shapely.Polygon(part.exterior, kept)
    if not kept:
        return [part]
    # Cut along x = x0 through a point inside the hole; the two pieces overlap by 2 eps
    # (both lines x0 +- eps still cross the hole), so that no point of the obstacle lies
    # only on the boundary of two polygons, where a point-in-polygon test may say neither.
    hole = shapely.Polygon(kept[0])
    point = hole.representative_point()
    eps = min(1e-3, 0.5 * hole.exterior.distance(point))
    xmin, ymin, xmax, ymax = part.bounds
    pieces = []
    for box in (shapely.box(xmin - 1.0, ymin - 1.0, point.x + eps, ymax + 1.0),
                shapely.box(point.x - eps, ymin - 1.0, xmax + 1.0, ymax + 1.0)):
        for piece in shapely.get_parts(part.intersection(box)):
            if isinstance(piece, shapely.Polygon) and piece.area > 0:
                pieces.extend(_without_holes(piece, outer))
    return pieces


def _polygon_parts(geometry: shapely.Geometry) -> list[shapely.Polygon]:
    return [p for p in shapely.get_parts(geometry)
            if isinstance(p, shapely.Polygon) and not p.is_empty and p.area > 0]


def _outlines(obstacles: np.ndarray, margin: float, guard: float, clip: shapely.Polygon
              ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return each group's outline (holes kept) and its outer limit (the group grown by the band).

    All groups go through each shapely operation in one vectorized call; per group, the
    candidate with the fewest vertices that passes the band check is kept.
    """
    inner = shapely.intersection(shapely.buffer(obstacles, guard, quad_segs=_QUAD_SEGS), clip)
    outer = shapely.buffer(obstacles, margin - guard, quad_segs=_QUAD_SEGS)
    band = margin - 2.0 * guard
    # The last resort: a single offset to the middle of the band, inside it by construction.
    best = shapely.intersection(shapely.buffer(obstacles, 0.5 * margin, quad_segs=_QUAD_SEGS),
                                clip)
    best_count = _count_in_band(best, inner, outer)
    for fraction in _TOLERANCES:
        tolerance = fraction * band
        low, high = guard + 1.05 * tolerance, margin - guard - 1.05 * tolerance
        closed = shapely.buffer(shapely.buffer(obstacles, high, quad_segs=_QUAD_SEGS),
                                low - high, quad_segs=_QUAD_SEGS)
        simplified = shapely.simplify(closed, tolerance, preserve_topology=True)
        # A convex obstacle's hull is a polygon of few vertices within the band.
        for candidate in (simplified, shapely.simplify(shapely.convex_hull(simplified),
                                                       tolerance)):
            candidate = shapely.intersection(candidate, clip)
            count = _count_in_band(candidate, inner, outer)
            better = count < best_count
            best = np.where(better, candidate, best)
            best_count = np.where(better, count, best_count)
    # A box (the commonest obstacle) fits its oriented bounding rectangle: 4 vertices (grown
    # by a micrometre, mitred, as the rectangle through inner's own vertices may not cover
    # them in floating point).
    candidate = shapely.intersection(shapely.buffer(shapely.oriented_envelope(inner), 1e-6,
                                                    join_style='mitre'), clip)
    count = _count_in_band(candidate, inner, outer)
    better = count < best_count
    best = np.where(better, candidate, best)
    best_count = np.where(better, count, best_count)
    if np.any(best_count == _OUT_OF_BAND):
        raise RuntimeError('fence: an offset outline left the band it was built in (a bug)')
    return best, outer


def _extent_fence(best: np.ndarray, outer: np.ndarray, clip: shapely.Polygon
                  ) -> tuple[np.ndarray, list[shapely.Polygon]]:
    """Return the map's extent (grown by the margin) and every outline, holes cut away."""
    exclusions = [q for geometry, keep in zip(best, outer, strict=True)
                  for p in _polygon_parts(geometry) for q in _without_holes(p, keep)]
    return np.asarray(clip.exterior.coords)[:-1], exclusions


def _free_space_fence(best: np.ndarray, outer: np.ndarray, obstacles: np.ndarray,
                      guard: float, clip: shapely.Polygon, box: shapely.Polygon,
                      start: tuple[float, float]) -> tuple[np.ndarray, list[shapely.Polygon]]:
    """
    Return the outline of the free space that holds ``start``, and the outlines inside it.

    The free space is the grown extent minus every group's outline; the part that holds the
    start is one polygon whose shell is the inclusion and whose holes are the exclusions
    (hole-free by nature: a hole's ring is one simple ring, whatever it encloses).  Outlines
    outside the shell are dropped: the shell already fences them off.  Both promises are
    checked here on the result, independently of how it was built.
    """
    point = shapely.Point(start)
    reach = shapely.union_all(outer)
    if reach.covers(point):
        raise FenceError(f'the start ({start[0]:g}, {start[1]:g}) is within fence_margin of '
                         f'an obstacle: no planned path starts there')
    if not box.covers(point):
        raise FenceError(f'the start ({start[0]:g}, {start[1]:g}) is outside the map')
    free = shapely.difference(clip, shapely.union_all(
        [p for g in best for p in _polygon_parts(g)]))
    part = next(p for p in _polygon_parts(free) if p.covers(point))
    shell = shapely.Polygon(part.exterior)
    exclusions = [shapely.Polygon(ring) for ring in part.interiors]
    # Flyable: the points a path from the start can reach without coming within the band of
    # an obstacle lie inside the shell and outside every hole.
    usable = next(p for p in _polygon_parts(shapely.difference(box, reach)) if p.covers(point))
    fenced = shapely.union_all(exclusions)
    # Conservative: an obstacle grown by the guard is inside an exclusion or outside the shell.
    naked = shapely.difference(shapely.union_all(shapely.buffer(obstacles, guard,
                                                                quad_segs=_QUAD_SEGS)), fenced)
    if not shell.covers(usable) or shapely.relate_pattern(fenced, usable, 'T********') or \
            shapely.relate_pattern(naked, shell, 'T********'):
        raise RuntimeError('fence: the free-space fence broke a promise it was built to keep '
                           '(a bug)')
    return np.asarray(part.exterior.coords)[:-1], exclusions


def _count_in_band(candidate: np.ndarray, inner: np.ndarray, outer: np.ndarray) -> np.ndarray:
    """
    Return each candidate's vertex count, or :data:`_OUT_OF_BAND` when it leaves the band.

    In the band: it covers its obstacle grown by the guard and stays within the margin.
    """
    ok = shapely.covers(candidate, inner) & shapely.covers(outer, candidate)
    return np.where(ok, shapely.get_num_coordinates(candidate).astype(np.int64), _OUT_OF_BAND)


def _count(parts: list[shapely.Polygon]) -> int:
    return sum(len(p.exterior.coords) - 1 for p in parts)


def build_fence(grid: Grid, margin: float | None = None,
                max_vertices: int = DEFAULT_MAX_VERTICES, guard: float = GUARD, *,
                inclusion: str = DEFAULT_INCLUSION,
                start: tuple[float, float] | None = None) -> Fence:
    """
    Build the fence of ``grid`` (see the module docstring for what it promises).

    ``margin`` defaults to :func:`default_margin`.  ``inclusion`` is one of
    :data:`INCLUSIONS`; 'free_space' needs ``start``, a point a planned path starts from
    (or passes).  Raises :class:`FenceError` when the margin is outside
    ``(2 guard, max_margin]`` (when there are obstacles to fence), when the start is not
    free, or when the fence needs more than ``max_vertices`` items.
    """
    if not isinstance(grid, Grid):
        raise FenceError(f'grid must be an igwo_planner.grid.Grid, got {type(grid).__name__}')
    if isinstance(max_vertices, bool) or not isinstance(max_vertices, (int, np.integer)) \
            or max_vertices < 4:
        raise FenceError(f'fence_max_vertices must be an integer >= 4 (the inclusion '
                         f'polygon alone has 4), got {max_vertices!r}')
    if inclusion not in INCLUSIONS:
        raise FenceError(f'fence_inclusion must be one of {", ".join(INCLUSIONS)}, got '
                         f'{inclusion!r}')
    if inclusion == 'free_space':
        start = _start_point(grid, start)
    margin = default_margin(grid, guard) if margin is None else float(margin)
    if not math.isfinite(margin) or margin < 0.0:
        raise FenceError(f'fence_margin must be a finite number >= 0 m, got {margin}')
    occupied_area = float(np.count_nonzero(grid.occupied)) * grid.resolution ** 2
    xmin, xmax, ymin, ymax = grid.extent
    box = shapely.box(xmin, ymin, xmax, ymax)
    free_area = float(box.area) - occupied_area
    clip = shapely.box(xmin - margin, ymin - margin, xmax + margin, ymax + margin)
    polygons = obstacle_polygons(grid) if occupied_area > 0 else []
    if not polygons:  # nothing to fence: the grown extent is the whole fence
        return Fence(np.asarray(clip.exterior.coords)[:-1], (), margin, guard, 0.0, free_area,
                     inclusion, 4)
    limit = max_margin(grid, guard)
    if margin > limit + 1e-12:
        raise FenceError(
            f'fence_margin {margin:g} m could reach planned paths: the planner keeps paths '
            f'{grid.inflation_radius:g} m (the inflation radius) from obstacles, and rounding '
            f'a path and the fence to 1e-7 degrees takes {guard:g} m, so at most {limit:g} m')
    if margin <= 2.0 * guard:
        raise FenceError(
            f'fence_margin {margin:g} m leaves no room to fence: it must exceed twice '
            f'the {guard:g} m rounding guard (inflation {grid.inflation_radius:g} m '
            f'gives at most {limit:g} m)')
    groups = np.array([polygons[m[0]] if len(m) == 1 else
                       shapely.union_all([polygons[i] for i in m])
                       for m in _groups(grid, margin)], dtype=object)
    best, outer = _outlines(groups, margin, guard, clip)
    if inclusion == 'extent':
        shell, exclusions = _extent_fence(best, outer, clip)
    else:
        shell, exclusions = _free_space_fence(best, outer, groups, guard, clip, box, start)
    needed = len(shell) + _count(exclusions)
    if needed > max_vertices:
        floor = lower_bound(grid, margin, start)
        raise FenceError(
            f'the map needs {needed} fence vertices at fence_margin {margin:g} m '
            f'(inclusion {inclusion}: {len(shell)} + {len(exclusions)} exclusion polygons), '
            f'{needed - max_vertices} more than fence_max_vertices {max_vertices}, and no '
            f'fence within this margin has fewer than {floor} ({(floor - 3) // 3} obstacle '
            f'groups the margin cannot join, 3 each, + 3); raise fence_max_vertices if the '
            f'autopilot stores more, or the inflation radius to allow a larger margin')
    allowed = shapely.difference(shapely.Polygon(shell), shapely.union_all(exclusions))
    return Fence(
        inclusion=shell,
        exclusions=tuple(np.asarray(p.exterior.coords)[:-1] for p in exclusions),
        margin=margin, guard=guard,
        area_given_up=max(0.0, free_area - float(shapely.intersection(allowed, box).area)),
        free_area=free_area, kind=inclusion, lower_bound=lower_bound(grid, margin, start))


def _start_point(grid: Grid, start: tuple[float, float] | None) -> tuple[float, float]:
    """Return ``start`` as two floats, or raise FenceError: free_space needs a free point."""
    if start is None:
        raise FenceError("fence_inclusion 'free_space' needs the start of a planned path (the "
                         "free space that holds it is fenced in); or use 'extent'")
    try:
        x, y = (float(v) for v in start)
    except (TypeError, ValueError):
        raise FenceError(f'the start must be two numbers (x, y in metres), got {start!r}') \
            from None
    if not (math.isfinite(x) and math.isfinite(y)) or not bool(grid.contains((x, y))):
        raise FenceError(f'the start ({x:g}, {y:g}) is not a point of the map')
    return x, y
