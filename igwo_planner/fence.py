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
  the planned paths start from: the bridge takes its plan's, the CLI ``--start``; without
  one, a cell of the largest free component, :func:`largest_free_point`).  Walls along the
  map's border become the inclusion polygon's edges instead of an exclusion ring, and
  obstacles outside the start's free space are not fenced at all.  It fences in only the
  paths from that start's side of the map (and fills free pockets no such path can reach,
  which counts as free area given up).
- ``extent``: the map's extent grown by the margin (4 vertices; the planner never leaves
  the map, and the map's exterior is not an obstacle), every obstacle an exclusion.

The margin is measured from each obstacle's *outline*: its cells with the staircase closed
(per group of obstacles within 2 D of each other, their convex hull within D of their
cells, D = R - m - guard with R the inflation radius and m the margin), the shape the
cells stand for.  So a round obstacle's cell corners and a scanned wall's scattered cells
do not make a dent in the band per cell; D is what the inflation leaves beyond the margin.

The two promises, both checked on the result before it is returned (an exact polygon test
with shapely/GEOS, not a sampled one), with d(x) the distance from x to the nearest
occupied cell (a closed square):

- **Conservative.**  Every occupied cell lies inside an exclusion polygon or outside the
  inclusion polygon, with the ``guard`` to spare all round (the offset arcs are chords, at
  most 0.08 guard inside the true arc: 0.92 cm at the default guard), so that rounding the
  vertices to MAVLink's 1e-7 degrees (at most 0.56 cm per axis, 0.79 cm diagonally) cannot
  uncover an obstacle.
- **Flyable.**  Let P be the closed squares of the start's free cells (the planner's
  free space that holds it), and U the points farther than m - guard from every outline,
  at most 2 guard outside the map and (``free_space``) within 2 guard of P, that a path
  from the start reaches without leaving that set (``extent``: all points farther than
  m - guard from every outline).  No fence edge enters U.  The planner keeps every point
  of every path at least R (to 1e-12 relative) from every occupied square: a cell is
  blocked when its closed square is closer than R to an occupied square, and a path only
  touches the closed squares of free cells it reaches, so of P (see
  :mod:`igwo_planner.grid`); an outline lies within D of its cells, so paths lie in U.  A
  fence point b outside U is at least 2 guard from every path point p: the segment from p
  to b leaves U where d <= D + m - guard = R - 2 guard, or 2 guard outside the map, or
  2 guard from P (the offset's arcs are chords pushed out to 2 guard from their centres).
  Both are rounded to 1e-7 degrees on the way to
  the autopilot, each by at most 0.79 cm < ``guard``; so a path stays inside the inclusion
  and outside every exclusion, for every path :func:`igwo_planner.planning.plan` returns on
  that grid.  ``m <= R - guard`` (then D = 0: no closing); a larger margin is refused.
  The default margin is half the inflation radius, capped at that bound.  Every
  exclusion lies within m - guard of its outlines, so within R - 2 guard of its cells
  (``free_space`` fills the pockets they enclose too, which no path reaches).

Construction: each polygon is nested in a band between an inner and an outer boundary
(:func:`igwo_planner.nested_polygon.nested_polygons`: greedy longest-chord walks, measured
against the lower bound below), from the true grown shapes (offsets with round joins):

- inclusion (``free_space``): inner = U with its holes filled; outer = the map grown by
  the margin, within R - 3 guard of the outline of the region beyond the margin (V: the
  points farther than m - guard from every outline that the start reaches; so that the
  polygon cannot leak through a gap in a wall that V does not pass and enclose the wall),
  minus the guard outlines (mitred, so that the polygon turns round a corner in one
  vertex) of the obstacles it does not hold.  It holds the obstacles inside U's outline;
  of those that only V's outline encloses (specks the paths never pass behind, between
  them and a wall), it holds a cluster that one exclusion can hold, and passes in front
  of the others, a notch of about 4 vertices instead of 3 or more per exclusion.
  Obstacles that the outer region still encloses are cut open to its edge (the inclusion
  holds no blocked cell; :func:`_cut_open`); where a cut would cross U, an exclusion each
  instead, from their guard outline to half the band beyond it.
- exclusions: one per hole of V that holds obstacles the inclusion holds (``extent``:
  per part of the outlines grown by m - guard), inner = its obstacles grown by the guard
  (filled), outer = the hole (the part), so within the margin.  Where
  the obstacles of a hole are apart (a box and a stray cell), one polygon per piece is
  tried too, and the fewer vertices kept.  MAVLink fence polygons have no holes: an
  ``extent`` part around free space (a ring obstacle) is cut in two along a vertical line
  through the free space (the pieces overlap by 2 mm, so that no obstacle point lies only
  on the boundary of two polygons).

Lower bound.  :func:`lower_bound` counts the vertices below which no fence within the
margin (of the outlines) exists.  The inclusion polygon must hold every free cell a path
from the start may reach (F: the start's 4-connected free cells), hence, being simple,
every region those cells enclose (F filled), and it stays within the map grown by the
margin.  Each group of obstacles inside F filled (outlines closer than 2 m share a group:
their offsets by m, the chords of its arcs pushed out to m, merge them more than needed,
never less) needs exclusions of its own that cover its cells there and stay within m of
its outlines, so in the group's region.  The
convex hull of those exclusions has no more vertices than they have together, holds the
cells and lies in the region's hull: two bounds on it, the larger counted
(:func:`igwo_planner.nested_polygon.convex_lower_bound`, the tangent walks between the two
hulls: 4 for a box or a shelf, whose band holds no triangle;
:func:`igwo_planner.nested_polygon.vertex_lower_bound`, the disc inscribed in the group's
largest obstacle within the farthest outline point plus m).  The inclusion is bounded the
same two ways from F filled and the grown map's corners, and, for ``free_space`` (walls
outside the inclusion, as the issue poses the problem: no blocked cell in it), by the link
bound of the band from F filled to the outer boundary of its own band (the map grown by
the margin, outside the walls' guard outlines, not through a gap in a wall that U does not
pass; :func:`igwo_planner.nested_polygon.annulus_lower_bound`): a wall's shelves and
bends cost the inclusion vertices that no fence of this kind avoids.  :attr:`Fence.groups`
gives the count behind the simpler bound 3 groups + 3.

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
needs, the lower bound and the polygons that cost the most.

Limits: 2-D only (altitude is not fenced), and an exclusion polygon is a promise about the
map as received: obstacles that appear later are not in it.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from igwo_planner.grid import Grid
from igwo_planner.nested_polygon import (
    annulus_lower_bound, convex_lower_bound, nested_polygons, vertex_lower_bound)
from igwo_planner.planning.seeding import free_components
import numpy as np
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

#: Segments per quarter circle of the offset arcs (chords lie inside the true offset).
_QUAD_SEGS = 4

#: Candidate vertices per band width along each outer ring (see nested_polygons).
_CANDIDATES_PER_BAND = 4

#: How deep into the band (a fraction of its width) the second ring of candidates lies:
#: where a reflex turn's vertices go (0.7 found 1-6 fewer vertices than 0.5 on the Nav2 and
#: warehouse maps, 0.85 no better).
_DEEP_RING = 0.7

#: Metres below which a closing depth is no closing (the margin at its largest).
_TINY = 1e-9

#: Gates of the inclusion's lower bound per band width along its inner boundary (more: a
#: sharper bound, slower).
_GATES_PER_BAND = 2

#: How many of the costliest polygons an over-budget message names.
_COSTLIEST = 3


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
    (:data:`INCLUSIONS`), ``start`` the point whose free space it fences in (None for
    ``extent``), ``lower_bound`` :func:`lower_bound` at this margin, start and kind, ``groups``
    the obstacle groups that bound counts (each needs an exclusion).
    """

    inclusion: np.ndarray
    exclusions: tuple[np.ndarray, ...]
    margin: float
    guard: float
    area_given_up: float
    free_area: float
    kind: str = DEFAULT_INCLUSION
    lower_bound: int = 3
    groups: int = 0
    start: tuple[float, float] | None = None

    @property
    def vertex_count(self) -> int:
        """Return the number of fence items: every vertex of every polygon."""
        return int(len(self.inclusion) + sum(len(p) for p in self.exclusions))

    @property
    def group_bound(self) -> int:
        """Return the simpler lower bound: 3 vertices per group and 3 for the inclusion."""
        return 3 + 3 * self.groups


def default_margin(grid: Grid, guard: float = GUARD) -> float:
    """Return half the inflation radius, capped at the flyable bound (see module)."""
    return max(0.0, min(0.5 * grid.inflation_radius, max_margin(grid, guard)))


def max_margin(grid: Grid, guard: float = GUARD) -> float:
    """Return the largest margin that cannot reach a planned path: R - guard (see module)."""
    return max(0.0, grid.inflation_radius - guard)


# ---------------------------------------------------------------- exact outlines
def _rings(mask: np.ndarray
           ) -> tuple[list[np.ndarray], np.ndarray, np.ndarray, np.ndarray]:
    """
    Trace the outlines of the True cells of ``mask`` on the cell-corner lattice.

    Returns (rings, component label per ring, signed area per ring, whether each ring
    touches itself: passes a saddle vertex twice, which GEOS calls invalid).  Each ring is an
    (n, 2) array of integer lattice vertices (x = column, y = row of the original mask), with
    the cells on its left: outer boundaries counter-clockwise (positive area), holes
    clockwise.  Components are 4-connected; where two cells touch only at a corner, each
    ring turns towards its own cell, so rings are simple and only touch.  Directions are
    coded 0..3 = +x, +y, -x, -y, counter-clockwise, so that a left turn is +1 (mod 4).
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
        return [], np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0, dtype=bool)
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
    labels = free_components(~padded)
    first = order[starts]
    fo, fi, fj = node_out[first], node_i[first], node_j[first]
    cell_dx = np.array([1, 0, 0, 1])[fo]  # vertex (i, j) has padded cells i, i + 1
    cell_dy = np.array([1, 1, 0, 0])[fo]
    ring_label = labels[fj + cell_dy, fi + cell_dx]
    area = np.array([_signed_area(r) for r in rings])
    pair = ii.size + 2 * np.arange(si.size)  # the two nodes of each saddle
    touches = np.zeros(len(rings), dtype=bool)
    touches[ring_of[pair[ring_of[pair] == ring_of[pair + 1]]]] = True
    return rings, ring_label, area, touches


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0].astype(float), ring[:, 1].astype(float)
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _outlines(mask: np.ndarray, grid: Grid) -> list[shapely.Geometry]:
    """Return the exact outline of each 4-connected component of ``mask``'s cells (metres)."""
    rings, ring_label, area, touches = _rings(np.asarray(mask))
    origin = np.array([grid.origin_x, grid.origin_y])
    shells: dict[int, np.ndarray] = {}
    holes: dict[int, list[np.ndarray]] = {}
    for ring, label, signed in zip(rings, ring_label.tolist(), area.tolist(), strict=True):
        world = ring * grid.resolution + origin
        if signed > 0:
            shells[label] = world
        else:
            holes.setdefault(label, []).append(world)
    labels = sorted(shells)
    polygons = np.array([shapely.Polygon(shells[label], holes.get(label, []))
                         for label in labels], dtype=object)
    # A component that touches itself at a corner traces a ring through that vertex twice;
    # make_valid re-expresses the same point set as a valid (multi)polygon.
    invalid = np.isin(labels, ring_label[touches])
    polygons[invalid] = shapely.make_valid(polygons[invalid])
    return list(polygons)


def obstacle_polygons(grid: Grid) -> list[shapely.Geometry]:
    """Return the exact outline of each 4-connected component of occupied cells (metres)."""
    return _outlines(grid.occupied, grid)


def _parts(geometry: shapely.Geometry) -> list[shapely.Polygon]:
    return [p for p in shapely.get_parts(geometry)
            if isinstance(p, shapely.Polygon) and not p.is_empty and p.area > 0]


def _filled(geometry: shapely.Geometry) -> shapely.Geometry:
    """Return ``geometry`` with its holes filled (a polygon fence holds what it encloses)."""
    parts = _parts(geometry)
    if len(parts) == 1 and not parts[0].interiors:
        return parts[0]
    return shapely.union_all([shapely.Polygon(p.exterior) for p in parts])


def _part_covering(geometry: shapely.Geometry, point: shapely.Point) -> shapely.Polygon:
    return next(p for p in _parts(geometry) if p.covers(point))


def _members(points: np.ndarray, regions: list[shapely.Geometry]) -> np.ndarray:
    """Return the index of the region that holds each point, -1 for none."""
    out = np.full(len(points), -1, dtype=np.int64)
    if regions:
        found, region = shapely.STRtree(regions).query(points, predicate='within')
        out[found] = region
    return out


# ---------------------------------------------------------------- free components
def largest_free_point(grid: Grid, labels: np.ndarray | None = None
                       ) -> tuple[float, float] | None:
    """
    Return a free cell's centre in the largest free component (None: no free cell).

    The cell nearest the component's mean cell, so that the point is inside it; this is the
    start ``free_space`` fences in when it is given none.  ``labels``: the grid's free
    components (:func:`igwo_planner.planning.seeding.free_components`), if at hand.
    """
    if labels is None:
        labels = free_components(np.asarray(grid.blocked))
    sizes = np.bincount(labels.reshape(-1))
    sizes[0] = 0
    if sizes.max(initial=0) == 0:
        return None
    largest = labels == np.argmax(sizes)
    per_row, per_col = largest.sum(axis=1), largest.sum(axis=0)
    mean = np.array([per_col @ np.arange(per_col.size), per_row @ np.arange(per_row.size)]
                    ) / per_row.sum()
    col, row = np.rint(mean).astype(int)
    if largest[row, col] and not np.any(np.abs(mean - np.rint(mean)) == 0.5):
        pick_col, pick_row = col, row  # the nearest cell of all, so of the component
    else:
        rows, cols = np.nonzero(largest)
        pick = np.argmin((cols - mean[0]) ** 2 + (rows - mean[1]) ** 2)
        pick_col, pick_row = cols[pick], rows[pick]
    x, y = grid.cell_to_world(np.array([pick_col, pick_row]))
    return float(x), float(y)


def _paths_region(grid: Grid, labels: np.ndarray, start: tuple[float, float] | None
                  ) -> shapely.Geometry | None:
    """
    Return the closed free cells of the start's free component: where its paths run.

    The planner's paths from ``start`` touch only these squares (see the module
    docstring); None when the start's cell is blocked (it reaches nothing).
    """
    if start is None:
        return None
    col, row = grid.world_to_cell(np.asarray(start, dtype=float))
    if labels[row, col] == 0:
        return None
    return shapely.union_all(_outlines(labels == labels[row, col], grid))


# ---------------------------------------------------------------- lower bound
def _group_regions(shapes: np.ndarray, margin: float) -> list[shapely.Polygon]:
    """
    Return the regions of the groups no fence within ``margin`` of ``shapes`` can split.

    The parts of the shapes grown by ``margin`` (round): groups may be merged more than
    needed, never less, as a connected polygon within the margin of its shapes never spans
    two, and each such polygon lies in its group's region.  The offset's arcs are chords,
    so the radius is raised until every chord lies ``margin`` from its arc's centre.
    """
    radius = margin / math.cos(math.pi / (4 * _QUAD_SEGS))
    return _parts(shapely.union_all(shapely.buffer(shapes, radius, quad_segs=_QUAD_SEGS)))


def _polygon_bound(regions: np.ndarray, reach_points: list[np.ndarray], margin: float,
                   held: np.ndarray, rooms: np.ndarray) -> np.ndarray:
    """
    Return, per region, the fewest vertices of polygons that hold it within its reach.

    Two bounds on the convex hull of those polygons (it has no more vertices), the larger
    kept.  The disc bound: ``regions[i]`` (filled) must be held, ``reach_points[i]`` are the
    points whose convex hull, grown by ``margin``, holds every vertex; two discs are tried,
    the largest inscribed one and the one round the centroid (a box's inscribed disc may
    sit off its centre).  The walk bound
    (:func:`igwo_planner.nested_polygon.convex_lower_bound`): the hull holds ``held[i]`` and
    lies in the hull of ``rooms[i]``; it sees a box's 4 and a thin shelf's 4, where a disc
    sees a triangle's room.
    """
    circles = shapely.maximum_inscribed_circle(regions)
    centroids = shapely.centroid(regions)
    inside = shapely.contains(regions, centroids)
    discs = [(shapely.get_coordinates(shapely.get_point(circles, 0)), shapely.length(circles)),
             (shapely.get_coordinates(centroids),
              np.where(inside, shapely.distance(centroids, shapely.boundary(regions)), 0.0))]
    disc = np.array([max(vertex_lower_bound(float(radii[i]), float(np.max(np.hypot(
        *(points - centres[i]).T))) + margin) for centres, radii in discs)
        for i, points in enumerate(reach_points)], dtype=np.int64)
    return np.maximum(disc, convex_lower_bound(held, rooms))


def _bound(grid: Grid, margin: float, paths: shapely.Geometry | None,
           obstacles: np.ndarray, closed: np.ndarray,
           room: shapely.Polygon | None = None) -> tuple[int, int]:
    """
    Return (lower bound, enclosed groups) of :func:`lower_bound`.

    ``paths`` is :func:`_paths_region` of the start (None: it reaches nothing), ``room``
    the outer boundary of a ``free_space`` inclusion's band (None: an ``extent``
    inclusion, whose walls may lie inside it, in exclusions).
    """
    if paths is None:
        return 3, 0
    reached = _filled(paths)
    xmin, xmax, ymin, ymax = grid.extent
    corners = np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]]) + \
        margin * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    box = shapely.Polygon(corners)
    bound = int(_polygon_bound(np.array([reached], dtype=object), [corners], 0.0,
                               np.array([reached], dtype=object),
                               np.array([box], dtype=object))[0])
    if room is not None:  # a free_space inclusion: it runs between F and its band's outer
        bound = max(bound, annulus_lower_bound(
            reached, room, (margin - 2.0 * GUARD) / _GATES_PER_BAND))
    if obstacles.size == 0:
        return bound, 0
    regions = _group_regions(closed, margin)
    group = _members(shapely.point_on_surface(obstacles), regions)
    shape_group = _members(shapely.point_on_surface(closed), regions)
    # Only the obstacles inside the region the inclusion holds need an exclusion; a group
    # may also take in a wall outside it.
    inside = shapely.contains(reached, shapely.point_on_surface(obstacles))
    enclosed = np.unique(group[inside])
    if enclosed.size == 0:
        return bound, 0
    areas = shapely.area(obstacles)
    largest, held, reach = [], [], []
    for label in enclosed:  # per group (tens on a map), not per cell
        members = np.flatnonzero((group == label) & inside)
        largest.append(_filled(obstacles[members[np.argmax(areas[members])]]))
        held.append(shapely.union_all(obstacles[members]))
        reach.append(shapely.get_coordinates(closed[shape_group == label]))
    rooms = np.array([regions[label] for label in enclosed], dtype=object)
    per_group = _polygon_bound(np.array(largest, dtype=object), reach, margin,
                               np.array(held, dtype=object), rooms)
    return bound + int(per_group.sum()), int(enclosed.size)


def lower_bound(grid: Grid, margin: float, start: tuple[float, float] | None = None,
                inclusion: str = DEFAULT_INCLUSION, guard: float = GUARD) -> int:
    """
    Return a number of vertices below which no fence within ``margin`` exists.

    For the paths from ``start`` (None: from the largest free component) and an inclusion
    of kind ``inclusion``; see the module docstring for the argument.  Never below 3 (the
    inclusion polygon alone).
    """
    obstacles = np.array(obstacle_polygons(grid), dtype=object)
    depth = _closing_depth(grid, margin, guard)
    closed = _closed(obstacles, depth)
    labels = free_components(np.asarray(grid.blocked))
    if inclusion == 'free_space':
        start = _start_point(grid, start, labels)
    elif start is None:
        start = largest_free_point(grid, labels)
    paths = _paths_region(grid, labels, start)
    room = None
    if inclusion == 'free_space' and obstacles.size and margin > 2.0 * guard:
        xmin, xmax, ymin, ymax = grid.extent
        clip = shapely.box(xmin - margin, ymin - margin, xmax + margin, ymax + margin)
        try:
            room = _free_space_bands(obstacles, closed, depth, margin, guard, clip,
                                     shapely.box(xmin, ymin, xmax, ymax), start, paths).room
        except FenceError:  # a start within the margin of an obstacle: no such inclusion
            room = None
    return _bound(grid, margin, paths, obstacles, closed, room)[0]


def _closing_depth(grid: Grid, margin: float, guard: float = GUARD) -> float:
    """Return how far an outline is closed beyond its cells: R - m - guard (see module)."""
    return max(0.0, grid.inflation_radius - margin - guard)


# ---------------------------------------------------------------- bands
def _closed(obstacles: np.ndarray, depth: float) -> np.ndarray:
    """
    Return the obstacles' outlines with their cell staircase closed, at most ``depth`` out.

    Per group of obstacles within 2 ``depth`` of each other, their convex hull within
    ``depth`` of their cells: the notches between a round obstacle's cell corners and the
    gaps between the scattered cells of a scanned one are filled, so that the margin is
    measured from the shape they stand for and the band has no dent per cell (see the
    module docstring).
    """
    if depth <= _TINY:
        return obstacles
    near = np.array(_parts(shapely.union_all(shapely.buffer(obstacles, depth,
                                                            quad_segs=_QUAD_SEGS))),
                    dtype=object)
    pieces = shapely.get_parts(obstacles)
    owner = _members(shapely.point_on_surface(pieces), list(near))
    order = np.argsort(owner, kind='stable')
    hulls = shapely.convex_hull(shapely.multipolygons(pieces[order], indices=owner[order]))
    return shapely.intersection(hulls, near)


@dataclass
class _Bands:
    """The nesting problems of one fence: per polygon, what it holds and where it may go."""

    inners: list[shapely.Geometry]
    outers: list[shapely.Polygon]
    usable: shapely.Geometry  # U: no fence edge enters it (see the module docstring)
    near: np.ndarray  # each obstacle grown by the guard
    #: (one polygon round all, one per piece) where a group's guard outline has pieces:
    #: whichever needs fewer vertices is kept.
    choices: list[tuple[int, list[int]]]
    #: The inclusion's outer boundary before obstacles in it were cut open to its edge
    #: (a free_space inclusion's; None for extent): every inclusion lies in it, so the
    #: lower bound runs to it.
    room: shapely.Polygon | None

    def add(self, held: shapely.Geometry, outer: shapely.Polygon) -> None:
        """Add the band of an exclusion that holds ``held`` within ``outer``."""
        pieces = _parts(held)
        self.inners.append(_filled(held))
        self.outers.append(outer)
        if len(pieces) > 1:
            first = len(self.inners)
            self.inners += [shapely.Polygon(p.exterior) for p in pieces]
            self.outers += [outer] * len(pieces)
            self.choices.append((first - 1, list(range(first, len(self.inners)))))

    def chosen(self, polygons: list[np.ndarray]) -> list[np.ndarray]:
        """
        Return the polygons with each choice made for the fewer vertices.

        Apart, the pieces go largest first, and a piece that a polygon already kept holds
        (a stray cell beside a box) needs none of its own.
        """
        dropped = set()
        for together, apart in self.choices:
            kept: list[int] = []
            for piece in sorted(apart, key=lambda i: -self.inners[i].area):
                if not any(shapely.Polygon(polygons[k]).covers(self.inners[piece])
                           for k in kept):
                    kept.append(piece)
            if sum(len(polygons[i]) for i in kept) < len(polygons[together]):
                dropped.add(together)
                dropped.update(set(apart) - set(kept))
            else:
                dropped.update(apart)
        return [p for i, p in enumerate(polygons) if i not in dropped]


def _allowed(grown: shapely.Geometry, inside: np.ndarray, obstacles: np.ndarray,
             guard: float, point: shapely.Point) -> shapely.Polygon:
    """
    Return where an inclusion that holds the obstacles marked ``inside`` may run.

    Within ``grown``, outside the guard outlines of the other obstacles (mitred: the
    inclusion may turn round an obstacle's corner in one vertex); the obstacles it
    encloses are its holes.
    """
    walls = shapely.buffer(obstacles[~inside], guard, join_style='mitre')
    return _part_covering(shapely.difference(grown, shapely.union_all(walls)), point)


def _held_obstacles(obstacles: np.ndarray, spots: np.ndarray, by_paths: np.ndarray,
                    by_margin: np.ndarray, owner: np.ndarray, apart: float) -> np.ndarray:
    """
    Return which obstacles the inclusion holds (each then in an exclusion); others it avoids.

    It holds those U's outline encloses (``by_paths``), and of those that only V's outline
    encloses (``by_margin``: specks between the paths and a wall), each cluster (obstacles
    within 2 ``apart`` of each other) that one exclusion can hold: all in one hole of V
    (``owner``: each obstacle's; ``spots``: a point of each obstacle).  A cluster that
    needs two exclusions or more (3 vertices
    each at least) is left outside the inclusion, which passes in front of it in a notch
    of about 4.
    """
    between = np.flatnonzero(by_margin & ~by_paths)
    inside = by_paths.copy()
    if between.size == 0:
        return inside
    clusters = _parts(shapely.union_all(shapely.buffer(obstacles[between], apart)))
    cluster = _members(spots[between], clusters)
    for label in np.unique(cluster):
        members = between[cluster == label]
        if np.unique(owner[members]).size == 1:
            inside[members] = True
    return inside


def _free_space_bands(obstacles: np.ndarray, closed: np.ndarray, depth: float,
                      margin: float, guard: float, clip: shapely.Polygon,
                      box: shapely.Polygon, start: tuple[float, float],
                      paths: shapely.Geometry | None) -> _Bands:
    """Return the inclusion's band (first) and the exclusions' (see the module docstring)."""
    point = shapely.Point(start)
    reach = shapely.union_all(shapely.buffer(closed, margin - guard, quad_segs=_QUAD_SEGS))
    if reach.covers(point):
        raise FenceError(f'the start ({start[0]:g}, {start[1]:g}) is within fence_margin of '
                         f'an obstacle: no planned path starts there')
    room = shapely.buffer(box, 2.0 * guard, join_style='mitre')
    beyond_margin = _part_covering(shapely.difference(room, reach), point)  # V
    usable = beyond_margin
    if paths is not None:  # U: only as far as 2 guard round the paths' cells
        near_paths = shapely.buffer(paths, 2.0 * guard / math.cos(math.pi / (4 * _QUAD_SEGS)),
                                    quad_segs=_QUAD_SEGS)
        usable = _part_covering(shapely.intersection(beyond_margin, near_paths), point)
    held = shapely.Polygon(usable.exterior)
    near = shapely.buffer(obstacles, guard, quad_segs=_QUAD_SEGS)
    # The outer limit: no farther from V's outline than an occupied cell's guard outline
    # can be, so that it cannot leak through a gap in a wall too narrow for V (closed over)
    # and enclose the wall.
    beyond = shapely.Polygon(beyond_margin.exterior)
    grown = shapely.intersection(shapely.buffer(beyond, depth + margin - 2.0 * guard,
                                                quad_segs=_QUAD_SEGS), clip)
    spots = shapely.point_on_surface(obstacles)
    by_margin = shapely.contains(beyond, spots)
    holes = [shapely.Polygon(ring) for ring in beyond_margin.interiors]
    owner = _members(spots, holes)
    inside = _held_obstacles(obstacles, spots, shapely.contains(held, spots), by_margin,
                             owner, depth + margin)
    allowed = _cut_open(_allowed(grown, inside, obstacles, guard, point), held, guard)
    # The lower bound's outer boundary: round the obstacles outside V's outline (a superset
    # of where any inclusion runs, as its proof needs).
    wide = _allowed(grown, by_margin, obstacles, guard, point)
    bands = _Bands([held], [shapely.Polygon(allowed.exterior)], usable, near, [],
                   shapely.Polygon(wide.exterior))
    for index, hole in enumerate(holes):  # exclusions within the margin, per hole of V
        members = near[inside & (owner == index)]
        if members.size:
            bands.add(members[0] if members.size == 1 else shapely.union_all(members), hole)
    # Obstacles the allowed region still encloses (no cut reached its edge) lie in no hole
    # of V: an exclusion each, from their guard outline to half the band beyond it (within
    # m - guard of them; filled, as growing a hooked outline closes its mouth, which V,
    # needing a wider gap, never enters).
    for ring in allowed.interiors:
        walled = shapely.Polygon(ring)
        bands.add(walled, _filled(shapely.buffer(walled, 0.5 * (margin - 2.0 * guard),
                                                 quad_segs=_QUAD_SEGS)))
    return bands


def _cut_open(allowed: shapely.Polygon, held: shapely.Polygon, guard: float) -> shapely.Polygon:
    """
    Return ``allowed`` with each hole joined to its outer edge by a cut that misses ``held``.

    A hole is an obstacle the inclusion may not hold: the issue's inclusion holds no blocked
    cell.  Cut open, the inclusion's outer boundary has no hole, and the polygon passes
    between the obstacle and the free space it fences, so a row of specks along a wall
    costs a notch of a few vertices instead of a triangle each.  The cut is the shortest
    segment from the hole to the outer edge, ``guard`` / 4 wide; a hole whose cut would
    enter ``held`` (or leave another hole enclosed) stays, and gets an exclusion.
    """
    if not allowed.interiors:
        return allowed
    edge = allowed.exterior
    lines = shapely.shortest_line(np.array([shapely.LinearRing(r) for r in allowed.interiors],
                                           dtype=object), edge)
    # Each end reaches guard beyond the line, into the hole and out of the edge.
    ends = shapely.get_coordinates(lines).reshape(-1, 2, 2)
    along = ends[:, 1] - ends[:, 0]
    along *= (guard / np.maximum(np.hypot(*along.T), _TINY))[:, None]
    cuts = shapely.buffer(shapely.linestrings(np.stack([ends[:, 0] - along, ends[:, 1] + along],
                                                       axis=1)), 0.25 * guard, cap_style='flat')
    cuts = cuts[~shapely.intersects(cuts, held)]
    if cuts.size == 0:
        return allowed
    return _part_covering(shapely.difference(allowed, shapely.union_all(cuts)),
                          held.representative_point())


def _extent_bands(obstacles: np.ndarray, closed: np.ndarray, margin: float, guard: float,
                  box: shapely.Polygon) -> _Bands:
    """Return one band per part of the obstacles grown by m - guard, ring parts cut."""
    parts = _parts(shapely.union_all(shapely.buffer(closed, margin - guard,
                                                    quad_segs=_QUAD_SEGS)))
    near = shapely.buffer(obstacles, guard, quad_segs=_QUAD_SEGS)
    owner = _members(shapely.point_on_surface(obstacles), parts)
    room = shapely.buffer(box, 2.0 * guard, join_style='mitre')
    bands = _Bands([], [], shapely.difference(room, shapely.union_all(parts)), near, [],
                   None)
    for index, part in enumerate(parts):  # per obstacle group, not per cell
        for outer, inner in _without_holes(part, shapely.union_all(near[owner == index])):
            bands.add(inner, outer)
    return bands


def _without_holes(outer: shapely.Polygon, inner: shapely.Geometry
                   ) -> list[tuple[shapely.Polygon, shapely.Geometry]]:
    """
    Cut a band whose outer polygon has holes into bands without: (outer, filled inner) pairs.

    Along x = x0 through a point of the first hole; the outer pieces reach eps across the
    line (both lines x0 +- eps still cross the hole), the inner pieces stop at it, so the
    pieces together hold the whole inner region and overlap by 2 eps.
    """
    if not outer.interiors:
        return [(outer, inner)]
    hole = shapely.Polygon(outer.interiors[0])
    point = hole.representative_point()
    eps = min(1e-3, 0.5 * hole.exterior.distance(point))
    xmin, ymin, xmax, ymax = outer.bounds
    pieces = []
    x0 = point.x
    for low, high, held_low, held_high in ((xmin - 1.0, x0 + eps, xmin - 1.0, x0),
                                           (x0 - eps, xmax + 1.0, x0, xmax + 1.0)):
        held = shapely.intersection(inner, shapely.box(held_low, ymin - 1.0, held_high,
                                                       ymax + 1.0))
        for piece in _parts(shapely.intersection(outer, shapely.box(low, ymin - 1.0, high,
                                                                    ymax + 1.0))):
            mine = shapely.intersection(held, piece)
            if _parts(mine):
                pieces.extend(_without_holes(piece, mine))
    return pieces


def _check_promises(shell: shapely.Polygon, exclusions: list[shapely.Polygon],
                    bands: _Bands) -> None:
    """Raise RuntimeError unless the fence is conservative and flyable (module docstring)."""
    fenced = shapely.union_all(exclusions)
    naked = shapely.difference(bands.near, fenced)  # per obstacle: what no exclusion holds
    if not shell.covers(bands.usable) or \
            shapely.relate_pattern(fenced, bands.usable, 'T********') or \
            shapely.relate_pattern(naked, shell, 'T********').any():
        raise RuntimeError('fence: the fence broke a promise it was built to keep (a bug)')


def _over_budget(needed: int, shell: np.ndarray, exclusions: list[np.ndarray], margin: float,
                 inclusion: str, max_vertices: int, bound: int, groups: int) -> FenceError:
    costs = sorted([(len(shell), f'the {inclusion} inclusion {len(shell)}')] + [
        (len(p), f'the exclusion at ({p[:, 0].mean():.1f}, {p[:, 1].mean():.1f}) {len(p)}')
        for p in exclusions], key=lambda cost: -cost[0])
    costliest = ', '.join(text for _, text in costs[:_COSTLIEST])
    return FenceError(
        f'the map needs {needed} fence vertices at fence_margin {margin:g} m '
        f'(inclusion {inclusion}: {len(shell)} + {len(exclusions)} exclusion polygons; '
        f'costliest: {costliest}), {needed - max_vertices} more than fence_max_vertices '
        f'{max_vertices}, and no {inclusion} fence within this margin has fewer than {bound} '
        f'({groups} obstacle groups the margin cannot join); raise fence_max_vertices if '
        f'the autopilot stores more, or the inflation radius to allow a larger margin')


def build_fence(grid: Grid, margin: float | None = None,
                max_vertices: int = DEFAULT_MAX_VERTICES, guard: float = GUARD, *,
                inclusion: str = DEFAULT_INCLUSION,
                start: tuple[float, float] | None = None) -> Fence:
    """
    Build the fence of ``grid`` (see the module docstring for what it promises).

    ``margin`` defaults to :func:`default_margin`.  ``inclusion`` is one of
    :data:`INCLUSIONS`; 'free_space' fences in the free space that holds ``start``, a point
    a planned path starts from (or passes), by default :func:`largest_free_point`.  Raises
    :class:`FenceError` when the margin is outside ``(2 guard, max_margin]`` (when there
    are obstacles to fence), when the start is not free, or when the fence needs more than
    ``max_vertices`` items.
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
    labels = free_components(np.asarray(grid.blocked))
    if inclusion == 'free_space':
        start = _start_point(grid, start, labels)
    paths = _paths_region(grid, labels, start if start is not None else
                          largest_free_point(grid, labels))
    margin = default_margin(grid, guard) if margin is None else float(margin)
    if not math.isfinite(margin) or margin < 0.0:
        raise FenceError(f'fence_margin must be a finite number >= 0 m, got {margin}')
    occupied_area = float(np.count_nonzero(grid.occupied)) * grid.resolution ** 2
    xmin, xmax, ymin, ymax = grid.extent
    box = shapely.box(xmin, ymin, xmax, ymax)
    free_area = float(box.area) - occupied_area
    clip = shapely.box(xmin - margin, ymin - margin, xmax + margin, ymax + margin)
    obstacles = np.array(obstacle_polygons(grid) if occupied_area > 0 else [], dtype=object)
    if obstacles.size == 0:  # nothing to fence: the grown extent is the whole fence
        bound, groups = _bound(grid, margin, paths, obstacles, obstacles)
        return Fence(np.asarray(clip.exterior.coords)[:-1], (), margin, guard, 0.0, free_area,
                     inclusion, bound, groups, start)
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
    depth = _closing_depth(grid, margin, guard)
    closed = _closed(obstacles, depth)
    if inclusion == 'extent':
        bands = _extent_bands(obstacles, closed, margin, guard, box)
    else:
        bands = _free_space_bands(obstacles, closed, depth, margin, guard, clip, box, start,
                                  paths)
    spacing = (margin - 2.0 * guard) / _CANDIDATES_PER_BAND
    polygons = nested_polygons(np.array(bands.inners, dtype=object),
                               np.array(bands.outers, dtype=object), spacing,
                               _DEEP_RING * (margin - 2.0 * guard))
    polygons = bands.chosen(polygons)
    if inclusion == 'extent':
        shell, exclusions = np.asarray(clip.exterior.coords)[:-1], polygons
    else:
        shell, exclusions = polygons[0], polygons[1:]
    shell_polygon = shapely.Polygon(shell)
    exclusion_polygons = [shapely.Polygon(p) for p in exclusions]
    _check_promises(shell_polygon, exclusion_polygons, bands)
    bound, groups = _bound(grid, margin, paths, obstacles, closed, bands.room)
    needed = len(shell) + sum(len(p) for p in exclusions)
    if needed > max_vertices:
        raise _over_budget(needed, shell, exclusions, margin, inclusion, max_vertices, bound,
                           groups)
    allowed = shapely.difference(shell_polygon, shapely.union_all(exclusion_polygons))
    return Fence(
        inclusion=shell, exclusions=tuple(exclusions), margin=margin, guard=guard,
        area_given_up=max(0.0, free_area - float(shapely.intersection(allowed, box).area)),
        free_area=free_area, kind=inclusion, lower_bound=bound, groups=groups,
        start=start if inclusion == 'free_space' else None)


def _start_point(grid: Grid, start: tuple[float, float] | None, labels: np.ndarray
                 ) -> tuple[float, float]:
    """Return ``start`` (or the largest free component's point) as two floats, or raise."""
    if start is None:
        chosen = largest_free_point(grid, labels)
        if chosen is None:
            raise FenceError("fence_inclusion 'free_space' found no free cell to fence in "
                             "(every cell is blocked); use 'extent'")
        return chosen
    try:
        point = np.asarray(start, dtype=float)
    except (TypeError, ValueError):
        point = None
    if point is None or point.shape != (2,):
        raise FenceError(f'the start must be two numbers (x, y in metres), got {start!r}')
    if not bool(grid.contains(point)):  # NaN and infinities included
        raise FenceError(f'the start ({point[0]:g}, {point[1]:g}) is not a point of the map')
    return float(point[0]), float(point[1])
