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
Polygons of few vertices nested between an inner and an outer boundary, and a lower bound.

The problem.  Given an inner region I (hole-free polygons) inside an outer polygon O (no
holes), find a simple polygon P with I inside P inside O and as few vertices as possible:
the minimum-vertex nested polygon (Aggarwal, Booth, O'Rourke, Suri and Yap, "Finding
minimal convex nested polygons", 1989, for convex I and O; for general simple ones the
minimum-link closed path around I in the annulus O minus I, Guibas, Hershberger, Mitchell
and Snoeyink, "Approximating polygons and subdivisions with minimum-link paths", 1993).
Its boundary is a closed path in the band (O minus the interior of I) that winds once
round I, and a fewest-link such path is what :func:`nested_polygons` looks for.

The method: greedy longest-chord walks on the band, the standard near-optimal approach for
minimum-link paths (measured against the lower bound below).  Candidate vertices lie on
O's boundary, pulled in by :data:`INSET` so that a chord between neighbours lies strictly
inside the band, and spaced at most ``spacing`` apart; a second ring lies deeper in the
band, where the vertices of a reflex turn round a curved outer boundary go.  From a vertex
the walk takes the farthest candidate along the ring whose chord may be an edge: it lies
in the band (it keeps clear of every ring of the band's boundary, by the compiled,
conservative test of :mod:`igwo_planner.band_chords`: a chord that only touches the
boundary is refused, never one that leaves the band accepted) and keeps the inner region
on the ring's side (an angle count round a point of I).  Visibility along the ring
flickers (a dent of the outer boundary hides near candidates but not far ones), so the
search probes far steps first (:meth:`_Band.farthest`).  The walk ends when it sees its
start; then every vertex whose neighbours see each other is removed, and in the best walk
two neighbours are replaced by one candidate between them where it sees both of theirs.
Walks from ``starts`` points spread over the ring run in lockstep, every walk of every
problem in one call of the chord test per search step, and as many again from the vertices
of the best; the walk with the fewest vertices that passes the exact checks (GEOS: a valid
polygon, covering I, covered by O) is kept.  Last, in that polygon three neighbouring
vertices are replaced by two that see each other and the triple's neighbours
(:meth:`_Band.shorten`: the farthest steps of a greedy walk leave such triples on a jagged
band, 60 vertices become 55 on the Nav2 warehouse's inclusion), alternately with the
merges of two into one, until neither goes; the result is checked again.  The inset ring
itself lies in the band by construction: it is the last resort.

Three lower bounds, each proved in its docstring and never above a polygon that nests:
:func:`vertex_lower_bound` (a disc within a reach: pi / arccos(a / b); a circle of radius
1.5 m fenced within 0.1 m needs 9 vertices), :func:`convex_lower_bound` (the convex
problem between two hulls, by the tangent walks of Aggarwal et al.: 4 for a box, whose
band holds no triangle) and :func:`annulus_lower_bound` (the link distance across the
band cut open, after Suri's link-distance argument, with visibility over-estimated by
line stabbing of chords across the band: a shelf standing on a wall costs the polygon
round it 4 vertices).

The disc bound: every polygon that contains a disc of radius a centred at c and has its
vertices within b of c has at least pi / arccos(a / b) vertices.  Its convex hull has no
more vertices and also contains the disc, so every edge line is at least a from c; an edge
whose ends are within b of c subtends at most 2 arccos(a / b) at c, and the edges of a
convex polygon round an interior point subtend 2 pi in all.  A polygon of fewer than 4
vertices (a triangle) fits only where b >= 2 a.
"""

from __future__ import annotations

import math

from igwo_planner.band_chords import BoundaryIndex
from igwo_planner.ragged import ragged
import numpy as np
from scipy.spatial import cKDTree
import shapely

#: Metres by which candidate vertices are pulled inside the outer boundary: chords between
#: neighbouring candidates then lie strictly inside the band, whatever the rounding.
INSET = 1e-6

#: The dense search after the probes reaches this many times the largest visible probe.
REACH = 4

#: Evenly spaced steps tested between the largest visible probe and REACH times it: each
#: start is walked once with each setting (the greedy is noisy: which one finds fewer
#: vertices changes from problem to problem, and the fewest is kept).
SAMPLES = (16, 48)

#: Segments per quarter circle of the inner candidate ring's arcs.
_QUAD_SEGS = 4

#: The deep ring's candidates are this many times farther apart than the edge ring's.
DEEP_SPACING = 2

#: Candidates per walk of the first round (at least one walk, at most ``starts``).
CANDIDATES_PER_START = 15

#: Candidates tried in place of two neighbouring vertices (see _Band.merge).
MERGE_SAMPLES = 12

#: Candidates tried in place of three neighbouring vertices (see _Band.shorten), and how
#: many of the first neighbour's farthest visible ones meet as many nearest that see the
#: last.
SHORTEN_SAMPLES = 128
SHORTEN_PAIRS = 16

#: Walks per problem from the vertices of the first round's best.
AGAIN = 4

#: Walks per problem, from start points spread evenly over the candidate ring.
DEFAULT_STARTS = 6

#: Starts of the tangent walks of :func:`convex_lower_bound`, evenly spaced round the outer
#: hull (more: a bound closer to the convex optimum, slower).
WALK_SAMPLES = 64

#: Steps after which a tangent walk that has not closed stops (the bound is then this many).
WALK_MOST = 64

#: Cuts tried by :func:`annulus_lower_bound` (each gives a bound; the largest is kept).
ANNULUS_CUTS = 8

#: Gates :func:`_reach` tests at most per line (evenly spaced over a longer run).
REACH_GATES = 64


def vertex_lower_bound(inscribed_radius: float, reach: float) -> int:
    """
    Return the fewest vertices of a polygon that holds a disc and stays within ``reach``.

    ``inscribed_radius`` is the radius a of a disc the polygon must contain, ``reach`` the
    distance b from the disc's centre beyond which no vertex may lie (see the module
    docstring); never less than 3.
    """
    if not inscribed_radius > 0.0 or reach <= inscribed_radius:
        return 3
    sides = math.pi / math.acos(min(1.0, inscribed_radius / reach))
    return max(3, math.ceil(sides - 1e-9))


def _padded_rings(hulls: np.ndarray) -> np.ndarray:
    """Return each convex polygon's vertices, counter-clockwise, padded by its last: (P, n, 2)."""
    rings = [np.asarray(shapely.get_coordinates(shapely.get_exterior_ring(
        shapely.orient_polygons(hull))))[:-1] for hull in hulls]
    size = max(len(ring) for ring in rings)
    return np.stack([np.concatenate([ring, np.repeat(ring[-1:], size - len(ring), axis=0)])
                     for ring in rings])


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def convex_lower_bound(inners: np.ndarray, outers: np.ndarray,
                       samples: int = WALK_SAMPLES, most: int = WALK_MOST) -> np.ndarray:
    """
    Return per problem the fewest vertices a convex polygon nested between the hulls needs.

    Polygon T with hull(inner) inside T inside hull(outer): so for any polygon whose convex
    hull must hold the inner and stay in the outer's hull (at most :data:`WALK_MOST`; 3
    where the inner is not strictly inside).  Proof.  Let I, H be the two hulls, ∂H
    parametrised by arc length s (counter-clockwise, lifted to the real line, perimeter L).
    From x on ∂H the chords x->y that keep I on their left reach the arc [x, f(x)], f(x)
    where the ray from x tangent to I (I on its left) leaves H: the chord's direction turns
    counter-clockwise with y, and past the tangent it cuts I.  f is non-decreasing: for x'
    in [x, f(x)], x' lies right of the chord x->f(x) and I left of it, so I lies left of
    x'->f(x) as well and f(x') >= f(x).  Let T = v_1 ... v_k (counter-clockwise, convex)
    hold I inside H, z_i and y_i the points where the line of edge v_i v_i+1 leaves H
    behind v_i and beyond v_i+1.  That line keeps I on its left, so f(z_i) >= y_i; and
    round v_i+1 (the angles seen from a point of I's interior grow along T and along both
    lines) z_i+1 <= y_i.  By induction with f monotone, f^k(z_1) >= y_k >= z_k+1 = z_1 + L:
    some start closes in k steps.  Conversely the bound: with starts s_q = q L / n, every
    x in [s_q-1, s_q] has f^j(x) <= f^j(s_q), so a start there closes in j steps only if
    f^j(s_q) >= s_q-1 + L; the least such j over q is at most k.  The walks are computed
    exactly at the starts (no interpolation), each step pushed 1e-9 L forward so that
    rounding errs towards a lower bound.
    """
    inner_hulls = shapely.convex_hull(np.asarray(inners, dtype=object))
    outer_hulls = shapely.convex_hull(np.asarray(outers, dtype=object))
    out = np.full(len(inner_hulls), 3, dtype=np.int64)
    fine = shapely.contains_properly(outer_hulls, inner_hulls) & \
        (shapely.get_type_id(inner_hulls) == shapely.GeometryType.POLYGON)
    if not fine.any():
        return out
    inner = _padded_rings(inner_hulls[fine])
    corner = _padded_rings(outer_hulls[fine])
    edge = np.roll(corner, -1, axis=1) - corner
    length = np.hypot(edge[..., 0], edge[..., 1])
    begin = np.cumsum(length, axis=1) - length
    perimeter = length.sum(axis=1)
    centre = inner.mean(axis=1)

    def point_at(position: np.ndarray) -> np.ndarray:
        """Return the points of ∂H at these arc positions (per problem, modulo L)."""
        wrapped = np.mod(position, perimeter[:, None])
        index = np.clip((begin[:, None, :] <= wrapped[..., None]).sum(axis=-1) - 1, 0, None)
        ahead = np.take_along_axis(length, index, axis=1)
        part = np.clip(wrapped - np.take_along_axis(begin, index, axis=1), 0.0, ahead)
        start = np.take_along_axis(corner, index[..., None], axis=1)
        unit = np.take_along_axis(edge, index[..., None], axis=1) / \
            np.maximum(ahead, 1e-300)[..., None]
        return start + part[..., None] * unit

    starts = perimeter[:, None] * np.arange(samples)[None, :] / samples
    position = starts.copy()
    steps = np.zeros(position.shape, dtype=np.int64)
    open_ = np.ones(position.shape, dtype=bool)
    for step in range(1, most + 1):
        x = point_at(position)
        toward = centre[:, None, :] - x
        offset = inner[:, None, :, :] - x[:, :, None, :]
        angle = np.arctan2(_cross(toward[:, :, None, :], offset),
                           np.sum(toward[:, :, None, :] * offset, axis=-1))
        tangent = np.take_along_axis(offset, np.argmin(angle, axis=-1)[..., None, None],
                                     axis=2)[:, :, 0, :]
        turn = _cross(edge[:, None, :, :], tangent[:, :, None, :])
        room = _cross(edge[:, None, :, :], x[:, :, None, :] - corner[:, None, :, :])
        size = np.hypot(tangent[..., 0], tangent[..., 1])
        leaving = turn < -1e-12 * length[:, None, :] * size[..., None]
        reach = np.where(leaving, room / np.where(leaving, -turn, 1.0), np.inf)
        exit_edge = np.argmin(reach, axis=-1)
        y = x + np.take_along_axis(reach, exit_edge[..., None], axis=-1) * tangent
        gone = y - np.take_along_axis(corner, exit_edge[..., None], axis=1)
        along = np.hypot(gone[..., 0], gone[..., 1])
        landed = np.take_along_axis(begin, exit_edge, axis=1) + np.minimum(
            along, np.take_along_axis(length, exit_edge, axis=1))
        advance = np.mod(landed - position, perimeter[:, None])
        position = position + advance + 1e-9 * perimeter[:, None]
        closed = open_ & (position - starts >= perimeter[:, None] * (1.0 - 1.0 / samples))
        steps[closed] = step
        open_ &= ~closed
        if (~open_).any(axis=1).all():  # each problem's first closing is its least
            break
    steps[open_] = most
    out[fine] = np.maximum(3, steps.min(axis=1))
    return out


def _gates(inner: shapely.Polygon, outer: shapely.Polygon, spacing: float
           ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the (inner end, outer end) points of chords across the band, in ring order.

    From points at most ``spacing`` apart along the inner boundary (counter-clockwise) to
    their nearest point of the outer boundary: such a segment lies in the outer region and
    meets its boundary at that point only (the open disc round its inner end up to there
    holds no outer boundary point), and two never cross (for crossing segments q1 a1, q2 a2,
    |q1 a2| + |q2 a1| < |q1 a1| + |q2 a2| would make one end not nearest).  Those that meet
    the inner region anywhere but at their inner end are dropped, so two meet at most at a
    shared outer end.
    """
    ring = shapely.get_exterior_ring(shapely.orient_polygons(inner))
    ends, _ = _ring_points(np.array([ring], dtype=object), spacing)
    corners = shapely.get_coordinates(outer.exterior)
    sides = shapely.linestrings(np.stack([corners[:-1], corners[1:]], axis=1))
    points = shapely.points(ends)
    which, side = shapely.STRtree(sides).query_nearest(points, all_matches=False)
    lines = shapely.shortest_line(points[which], sides[side])
    near, far = ends[which], shapely.get_coordinates(lines).reshape(-1, 2, 2)[:, 1]
    # A chord meets the inner region at its inner end only (so two chords meet at most at a
    # shared outer end): the rest of it misses the inner region.
    rest = shapely.linestrings(np.stack([near + 1e-7 * (far - near), far], axis=1))
    shapely.prepare(inner)
    alone = np.all(near == far, axis=1) | shapely.disjoint(inner, rest)
    return near[alone], far[alone]


def _reach(inside: np.ndarray, outside: np.ndarray, first: int) -> int:
    """
    Return the last gate a straight line crossing gates ``first``, first + 1, ... may reach.

    Gate indices run on round the ring (modulo its size, up to one turn).  A line crossing
    gates a..b forward has every inner end on its left and every outer end on its right, so
    the vectors inner_i - outer_j (i, j in a..b) lie in a closed half-plane: their angles,
    taken round one of them, spread over at most pi.  Over a long run only
    :data:`REACH_GATES` evenly spaced gates are tested, and near-opposite vectors (whose side
    rounding could flip) are left out: fewer conditions, so the answer errs long.
    """
    count = len(inside)
    window = REACH_GATES
    while True:
        span = min(window, count)
        stride = max(1, span // REACH_GATES)
        steps = np.arange(0, span, stride)
        index = (first + steps) % count
        vectors = inside[index][:, None, :] - outside[index][None, :, :]
        angle = np.arctan2(vectors[..., 1], vectors[..., 0])
        pick = 0 if np.any(vectors[0, 0] != 0.0) else min(1, len(index) - 1)
        relative = _wrap(angle - angle[0, pick])
        relative[(np.abs(relative) > math.pi - 1e-6) |
                 np.all(vectors == 0.0, axis=-1)] = np.nan
        with np.errstate(invalid='ignore'):
            high = np.fmax.accumulate(np.fmax.accumulate(relative, axis=1), axis=0)
            low = np.fmin.accumulate(np.fmin.accumulate(relative, axis=1), axis=0)
            spread = np.diagonal(high) - np.diagonal(low)
        wide = np.flatnonzero(spread > math.pi + 1e-9)
        if wide.size:  # gates first..steps[wide[0]] admit no line: it stops before
            return first + int(steps[wide[0]]) - 1
        if span == count:
            return first + count
        window *= 2


def annulus_lower_bound(inner: shapely.Polygon, outer: shapely.Polygon, spacing: float,
                        cuts: int = ANNULUS_CUTS) -> int:
    """
    Return a number of vertices below which no polygon holds ``inner`` inside ``outer``.

    Both hole-free, ``inner`` inside ``outer``: any simple polygon P with inner inside P
    inside outer (at least 3).  Proof.  P's boundary is a closed polygonal path in the band
    B (outer minus the interior of inner) that winds once round the inner region,
    counter-clockwise.  Take chords g_0, ..., g_n-1 of B from the inner to the outer
    boundary that meet at most at a shared outer end, in ring order (:func:`_gates`), and
    cut B along g_0: a disc S whose boundary holds g_0 twice, g_0- and g_0+ = g_n, and in
    which every g_i separates g_0- from g_n.  P's boundary crosses g_0; between its last
    touch of g_0- and its first touch of g_n after it, it runs in S, on at most k + 1
    pieces of its k edges.  A straight piece of S crosses the gates between its ends
    forward, each once (each separates), so one that starts at or behind gate a reaches
    no gate beyond R(a), the last one a line crossing gates a, a + 1, ... forward can reach
    (:func:`_reach`, an over-estimate, and non-decreasing in a).  So the pieces reach at
    most R(0), R(R(0) + 1), ...: if j of them are needed to reach g_n, k + 1 >= j.  Each
    of ``cuts`` gates, spread round the ring, serves as g_0; the largest j - 1 is
    returned.  ``spacing`` is the gates' largest distance apart along the inner boundary:
    smaller, a sharper bound, slower.  An inner region of several pieces (touching at a
    corner) is bounded by its largest: P holds that one too.
    """
    pieces = shapely.get_parts(inner)
    inner = pieces[np.argmax(shapely.area(pieces))]
    inside, outside = _gates(inner, outer, spacing)
    count = len(inside)
    best = 3
    if count < 3:
        return best
    reach: dict[int, int] = {}
    for cut in (np.arange(cuts) * count // cuts + count // (2 * cuts)) % count:
        pieces, last = 1, _reach(inside, outside, int(cut))
        while last < cut + count:
            start = last + 1
            if start % count not in reach:
                reach[start % count] = _reach(inside, outside, start % count) - \
                    start % count
            last = start + reach[start % count]
            pieces += 1
        best = max(best, pieces - 1)
    return best


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Return angles wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _ring_points(rings: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the points of each ring (not repeating its first) at most ``spacing`` apart."""
    points, ring = shapely.get_coordinates(shapely.segmentize(rings, spacing),
                                           return_index=True)
    last = np.flatnonzero(np.diff(ring, append=-1) != 0)
    keep = np.ones(len(points), dtype=bool)
    keep[last] = False
    return points[keep], ring[keep]


def _insets(outers: np.ndarray, inners: np.ndarray) -> np.ndarray:
    """Return each outer pulled in by INSET where that still holds the inner (else itself)."""
    inset = shapely.buffer(outers, -INSET, join_style='mitre')
    usable = (shapely.get_type_id(inset) == shapely.GeometryType.POLYGON) & \
        shapely.covers(inset, inners)
    return np.where(usable, inset, outers)


def _candidates(inners: np.ndarray, outers: np.ndarray, bands: np.ndarray,
                boundary: BoundaryIndex, spacing: float, depth: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return (candidate points, first index per problem, count per problem).

    Two rings per problem: the outer boundary pulled in by :data:`INSET` (vertices of a
    convex turn lie there) and pulled in by ``depth`` (those of a reflex turn round a
    curved outer boundary lie inside the band), merged in the order of their projections
    on the outer ring; points of the second that are not in the band are dropped.  So
    every candidate lies in the closed band (what the chord test needs of a chord's first
    end): the inset ring in O and outside I's interior (it covers I), or O's own ring.
    """
    edge, edge_of = _ring_points(shapely.get_exterior_ring(_insets(outers, inners)), spacing)
    deep = shapely.buffer(outers, -depth, quad_segs=_QUAD_SEGS)
    parts, part_of = shapely.get_parts(deep, return_index=True)
    inside, ring = _ring_points(shapely.get_exterior_ring(parts), DEEP_SPACING * spacing)
    inside_of = part_of[ring]
    kept = shapely.covers(bands[inside_of], shapely.points(inside))
    # Along the ring: the edge ring's own arc length; a deep point takes its nearest edge
    # point's (a third coordinate keeps each problem's points apart).
    step = np.hypot(*np.diff(edge, axis=0, prepend=edge[:1]).T)
    step[np.flatnonzero(np.diff(edge_of, prepend=-1) != 0)] = 0.0
    along_edge = np.cumsum(step)
    inside, inside_of = inside[kept], inside_of[kept]
    apart = 10.0 * (np.ptp(edge, axis=0).max() + 1.0)
    tree = cKDTree(np.column_stack([edge, edge_of * apart]))
    _, nearest = tree.query(np.column_stack([inside, inside_of * apart]))
    points = np.concatenate([edge, inside])
    problem = np.concatenate([edge_of, inside_of])
    along = np.concatenate([along_edge, along_edge[nearest] + 0.5 * spacing])
    order = np.lexsort((along, problem))
    points, problem = points[order], problem[order]
    deep = order >= len(edge)
    # A walk steps at least to the next candidate: drop the deep ones their neighbours in
    # that order do not see (the pairs of the edge ring lie in the band by construction).
    # Only the chords into a dropped point change: those are tested again.
    first, count, after, wrap = _successors(problem, len(outers))
    blind = ~_in_band(boundary, problem, points, after, np.arange(len(points)))
    while True:
        drop = deep & (blind | np.roll(blind, 1) & ~np.roll(wrap, 1))
        drop |= deep & np.isin(np.arange(len(points)), after[blind & wrap])
        if not drop.any():
            return points, first, count
        stale = drop[after][~drop]
        points, problem, deep, blind = (a[~drop] for a in (points, problem, deep, blind))
        first, count, after, wrap = _successors(problem, len(outers))
        again = np.flatnonzero(stale)
        blind[again] = ~_in_band(boundary, problem, points, after, again)


def _successors(problem: np.ndarray, problems: int
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return (first index, count per problem; each point's successor on its ring, wraps)."""
    count = np.bincount(problem, minlength=problems)
    first = np.cumsum(count) - count
    after = np.arange(len(problem)) + 1
    wrap = after == (first + count)[problem]
    after[wrap] = first[problem[wrap]]
    return first, count, after, wrap


def _in_band(boundary: BoundaryIndex, problem: np.ndarray, points: np.ndarray,
             after: np.ndarray, which: np.ndarray) -> np.ndarray:
    """Return whether the chord from each point ``which`` to its successor is in its band."""
    return boundary.clear(problem[which], points[which], points[after[which]])


def _boundary_index(bands: np.ndarray) -> BoundaryIndex:
    """Return the index of every boundary segment of the bands (exteriors and holes)."""
    parts, band_of = shapely.get_parts(bands, return_index=True)
    rings, part_of = shapely.get_rings(parts, return_index=True)
    corners, ring_of = shapely.get_coordinates(rings, return_index=True)
    same = np.flatnonzero(ring_of[1:] == ring_of[:-1])  # closed rings: n corners, n - 1 sides
    segments = np.concatenate([corners[same], corners[same + 1]], axis=1)
    return BoundaryIndex(segments, band_of[part_of[ring_of[same]]], len(bands))


def _put_back(rings: list[np.ndarray], lengths: np.ndarray, walk: np.ndarray,
              flat: np.ndarray, keep: np.ndarray) -> None:
    """
    Store the ``keep`` vertices of the flat walks (see _Band._flat_walks) in their rings.

    In place; the rings left out of the flat array (length 0) stay as they are.
    """
    pieces = np.split(flat[keep], np.cumsum(np.bincount(walk[keep],
                                                        minlength=lengths.size))[:-1])
    for w in np.flatnonzero(lengths):
        rings[w] = pieces[w]


def _ends(row: np.ndarray, sample: np.ndarray, seen: np.ndarray, rows: int, last: bool
          ) -> np.ndarray:
    """
    Return per row the :data:`SHORTEN_PAIRS` last (or first) seen samples, -1 padded.

    ``row`` ascending, and the samples of a row ascending.
    """
    out = np.full((rows, SHORTEN_PAIRS), -1, dtype=np.int64)
    hit = np.flatnonzero(seen)
    if hit.size == 0:
        return out
    counts = np.bincount(row[hit], minlength=rows)
    _, rank = ragged(counts)
    if last:
        rank = np.repeat(counts, counts) - 1 - rank
    keep = rank < SHORTEN_PAIRS
    out[row[hit][keep], rank[keep]] = sample[hit][keep]
    return out


class _Band:
    """The candidates of several problems and the test of a chord between two."""

    def __init__(self, boundary: BoundaryIndex, inners: np.ndarray, points: np.ndarray,
                 first: np.ndarray, count: np.ndarray) -> None:
        self.boundary, self.points, self.first, self.count = boundary, points, first, count
        # Per piece of each inner region: the angle of each candidate of its problem round
        # a point of the piece, unwrapped along the ring, and the ring's whole turn (+-2 pi
        # or 0): how a chord winds round that piece.
        pieces, owner = shapely.get_parts(inners, return_index=True)
        self.pieces = np.bincount(owner, minlength=len(count))
        self.piece_first = np.cumsum(self.pieces) - self.pieces
        self.centre = shapely.get_coordinates(shapely.point_on_surface(pieces))
        piece, rank = ragged(count[owner])
        offset = points[first[owner[piece]] + rank] - self.centre[piece]
        angle = np.arctan2(offset[:, 1], offset[:, 0])
        self.angle_first = np.cumsum(count[owner]) - count[owner]
        last = self.angle_first + count[owner] - 1
        turn = _wrap(np.diff(angle, append=angle[:1]))
        turn[last] = _wrap(angle[self.angle_first] - angle[last])
        total = np.cumsum(turn)
        before = np.concatenate([[0.0], total])[self.angle_first]
        self.angle = angle[self.angle_first][piece] + np.concatenate([[0.0], total[:-1]]) - \
            before[piece]
        self.turn = total[last] - before

    def visible(self, problem: np.ndarray, frm: np.ndarray, to: np.ndarray) -> np.ndarray:
        """
        Whether each chord from ring index ``frm`` to ``to`` (unwrapped) may be an edge.

        It may when it lies in the band (it starts on a candidate, in the closed band by
        construction, and keeps clear of the boundary: :mod:`igwo_planner.band_chords`)
        and keeps the inner region on the side the ring does: the ring from ``frm`` to
        ``to`` and the chord back wind zero times round every piece of it.
        """
        size = self.count[problem]
        i, j = self.first[problem] + frm % size, self.first[problem] + to % size
        row, rank = ragged(self.pieces[problem])
        piece = self.piece_first[problem[row]] + rank
        base = self.angle_first[piece]
        swept = self.angle[base + (frm % size)[row]] - self.angle[base + (to % size)[row]]
        swept = -swept + ((to // size) - (frm // size))[row] * self.turn[piece]
        back = self.points[i[row]] - self.centre[piece], self.points[j[row]] - self.centre[piece]
        chord = _wrap(np.arctan2(back[0][:, 1], back[0][:, 0]) -
                      np.arctan2(back[1][:, 1], back[1][:, 0]))
        out = np.logical_and.reduceat(np.abs(swept + chord) < math.pi,
                                      np.cumsum(self.pieces[problem]) - self.pieces[problem])
        sel = np.flatnonzero(out)
        out[sel] = self.boundary.clear(problem[sel], self.points[i[sel]], self.points[j[sel]])
        return out

    def farthest(self, problem: np.ndarray, current: np.ndarray, most: np.ndarray,
                 samples: np.ndarray) -> np.ndarray:
        """
        Return a far visible step d <= ``most`` from ``current`` (0: none found).

        Probes the steps 1, 2, 4, ... and ``most`` together and takes the largest visible
        one, p (not the first failure: a dent of the outer ring hides near candidates but
        not far ones); then ``samples`` steps spread up to :data:`REACH` p, and every
        step from the largest visible one to the next sample, as the dents make
        visibility along the ring flicker at the scale of a cell.
        """
        low = np.zeros(problem.size, dtype=np.int64)
        probes = np.floor(np.log2(np.maximum(most, 1))).astype(np.int64) + 2
        row, rank = ragged(probes)
        step = np.minimum(2 ** rank, most[row])
        seen = self.visible(problem[row], current[row], current[row] + step)
        np.maximum.at(low, row[seen], step[seen])
        reach = np.minimum(np.maximum(REACH * low, low + REACH), most)
        gap = np.maximum((reach - low) // samples, 1)
        row, rank = ragged(np.minimum(samples, reach - low))
        step = low[row] + gap[row] * (rank + 1)
        seen = self.visible(problem[row], current[row], current[row] + step)
        np.maximum.at(low, row[seen], step[seen])
        row, rank = ragged(np.maximum(np.minimum(gap, most - low) - 1, 0))
        step = low[row] + 1 + rank
        seen = self.visible(problem[row], current[row], current[row] + step)
        np.maximum.at(low, row[seen], step[seen])
        return low

    def walk(self, problem: np.ndarray, start: np.ndarray, samples: np.ndarray
             ) -> tuple[list[np.ndarray], np.ndarray]:
        """
        Walk from each start until it sees it again: (ring indices per walk, failed).

        ``samples`` per walk: its dense search's steps (see :meth:`farthest`).
        """
        size = problem.size
        current = start.copy()
        count = self.count[problem]
        taken = [current.copy()]
        length = np.ones(size, dtype=np.int64)
        active = np.ones(size, dtype=bool)
        failed = np.zeros(size, dtype=bool)
        while active.any():
            sel = np.flatnonzero(active)
            remaining = start[sel] + count[sel] - current[sel]
            most = np.where(length[sel] >= 3, remaining, remaining - 1)  # >= 3 vertices
            step = self.farthest(problem[sel], current[sel], np.maximum(most, 1), samples[sel])
            stuck = (step == 0) | (most < 1)
            failed[sel[stuck]] = True
            active[sel[stuck]] = False
            current[sel] += step
            closed = current[sel] == start[sel] + count[sel]
            active[sel[closed]] = False
            length[sel[~closed & ~stuck]] += 1
            taken.append(np.where(active, current, -1))
        steps = np.stack(taken, axis=1)
        return [row[row >= 0] for row in steps], failed

    def prune(self, problem: np.ndarray, rings: list[np.ndarray], failed: np.ndarray
              ) -> list[np.ndarray]:
        """
        Remove the vertices whose neighbours see each other, until none is left.

        Even then odd positions in turn, every walk at once: vertices removed together are
        never neighbours, so each new edge is a chord just checked (the walk's start is
        arbitrary, and a later vertex may let an earlier one go).
        """
        rings = list(rings)
        removed = True
        while removed:
            removed = False
            for parity in (0, 1):
                walks = self._flat_walks(problem, rings, failed, 4)
                if walks is None:
                    return rings
                lengths, walk, position, flat, size, offset, count = walks
                chosen = np.flatnonzero((position % 2 == parity) &
                                        ~((size % 2 == 1) & (position == size - 1)))
                at, length = position[chosen], size[chosen]
                before = flat[offset[chosen] + (at - 1) % length] - \
                    np.where(at == 0, count[chosen], 0)
                after = flat[offset[chosen] + (at + 1) % length] + \
                    np.where(at == length - 1, count[chosen], 0)
                drop = chosen[self.visible(problem[walk[chosen]], before, after)]
                if drop.size == 0:
                    continue
                removed = True
                keep = np.ones(flat.size, dtype=bool)
                keep[drop] = False
                _put_back(rings, lengths, walk, flat, keep)
        return rings

    def _flat_walks(self, problem: np.ndarray, rings: list[np.ndarray], failed: np.ndarray,
                    min_vertices: int) -> tuple[np.ndarray, ...] | None:
        """
        Return the rings of at least `min_vertices` (not failed) as one flat vertex array.

        (lengths per ring, 0 where left out; each vertex's ring and position; the flat
        vertices; each vertex's ring size, ring offset and its problem's candidate count),
        or None when no ring qualifies: what :meth:`prune` and :meth:`merge` walk at once.
        """
        lengths = np.array([len(r) if len(r) >= min_vertices and not bad else 0
                            for r, bad in zip(rings, failed, strict=True)])
        if not lengths.any():
            return None
        walk, position = ragged(lengths)
        flat = np.concatenate([r for r, n in zip(rings, lengths, strict=True) if n])
        size, offset = lengths[walk], (np.cumsum(lengths) - lengths)[walk]
        return lengths, walk, position, flat, size, offset, self.count[problem[walk]]

    def merge(self, problem: np.ndarray, rings: list[np.ndarray], failed: np.ndarray
              ) -> list[np.ndarray]:
        """
        Replace two neighbouring vertices by one between them that sees both neighbours.

        Until no pair merges.  Pairs at positions 3k + phase, phase 0, 1, 2 in turn, every
        walk at once: the outer neighbours of a pair are never in another pair merged with
        it.  Up to :data:`MERGE_SAMPLES` candidates from the first vertex to the second are
        tried.
        """
        rings = list(rings)
        merged = True
        while merged:
            merged = False
            for phase in range(3):
                walks = self._flat_walks(problem, rings, failed, 5)
                if walks is None:
                    return rings
                lengths, walk, position, flat, size, offset, count = walks
                chosen = np.flatnonzero((position % 3 == phase) & (position + 2 < size))
                at, base, ring_size = position[chosen], offset[chosen], count[chosen]
                before = flat[base + (at - 1) % size[chosen]] - np.where(at == 0, ring_size, 0)
                first, second = flat[base + at], flat[base + at + 1]
                after = flat[base + (at + 2) % size[chosen]] + \
                    np.where(at + 2 == size[chosen], ring_size, 0)
                tries = np.minimum(second - first + 1, MERGE_SAMPLES)
                row, rank = ragged(tries)
                middle = first[row] + rank * (second - first)[row] // np.maximum(
                    tries[row] - 1, 1)
                pair_problem = problem[walk[chosen]][row]
                seen = self.visible(pair_problem, before[row], middle)
                sel = np.flatnonzero(seen)
                seen[sel] = self.visible(pair_problem[sel], middle[sel], after[row][sel])
                if not seen.any():
                    continue
                pick = np.full(chosen.size, -1, dtype=np.int64)
                pick[row[seen]] = middle[seen]
                done = np.flatnonzero(pick >= 0)
                merged = True
                keep = np.ones(flat.size, dtype=bool)
                flat[base[done] + at[done]] = pick[done]
                keep[base[done] + at[done] + 1] = False
                _put_back(rings, lengths, walk, flat, keep)
        return rings

    def shorten(self, problem: np.ndarray, rings: list[np.ndarray], failed: np.ndarray
                ) -> list[np.ndarray]:
        """
        Replace three neighbouring vertices by two that see each other and the neighbours.

        Until none is replaced, then once more with the rings turned half round (a triple
        never spans a ring's last vertex).  Triples at positions 4k + phase, phase 0..3 in
        turn, every walk at once: the neighbours of a triple are never in another triple
        replaced with it.  :data:`SHORTEN_SAMPLES` candidates spread from the vertex before
        the triple to the one after it are tried: of those the first neighbour sees, the
        :data:`SHORTEN_PAIRS` farthest, against the as many nearest that see the last.  A
        greedy walk takes the farthest step each time, and merge moves one vertex; neither
        finds two vertices that together span what three did.
        """
        rings = list(rings)
        for turn in (False, True):
            if turn:
                rings = [np.concatenate([r[len(r) // 2:], r[:len(r) // 2] + self.count[p]])
                         if len(r) else r for r, p in zip(rings, problem, strict=True)]
            changed = True
            while changed:
                changed = False
                for phase in range(4):
                    changed |= self._shorten_phase(problem, rings, failed, phase)
        return rings

    def _shorten_phase(self, problem: np.ndarray, rings: list[np.ndarray],
                       failed: np.ndarray, phase: int) -> bool:
        """Replace, in place, the triples at 4k + ``phase`` that can go; whether any did."""
        walks = self._flat_walks(problem, rings, failed, 5)
        if walks is None:
            return False
        lengths, walk, position, flat, size, offset, count = walks
        chosen = np.flatnonzero((position % 4 == phase) & (position + 3 < size))
        if chosen.size == 0:
            return False
        at, base = position[chosen], offset[chosen]
        before = flat[base + (at - 1) % size[chosen]] - np.where(at == 0, count[chosen], 0)
        after = flat[base + at + 3]
        tries = np.minimum(after - before - 1, SHORTEN_SAMPLES)
        row, rank = ragged(tries)
        sample = before[row] + 1 + rank * (after - before - 2)[row] // np.maximum(
            tries[row] - 1, 1)
        triple_problem = problem[walk[chosen]]
        from_before = self.visible(triple_problem[row], before[row], sample)
        to_after = self.visible(triple_problem[row], sample, after[row])
        # Per triple the farthest samples the first neighbour sees and the nearest that see
        # the last, SHORTEN_PAIRS each; every pair of them in order is tried.
        firsts = _ends(row, sample, from_before, chosen.size, last=True)
        lasts = _ends(row, sample, to_after, chosen.size, last=False)
        pair_row = np.repeat(np.arange(chosen.size), SHORTEN_PAIRS * SHORTEN_PAIRS)
        x = np.repeat(firsts, SHORTEN_PAIRS, axis=1).reshape(-1)
        y = np.tile(lasts, (1, SHORTEN_PAIRS)).reshape(-1)
        sel = np.flatnonzero((x >= 0) & (y > x))
        seen = self.visible(triple_problem[pair_row[sel]], x[sel], y[sel])
        sel = sel[seen]
        if sel.size == 0:
            return False
        pick = np.full((chosen.size, 2), -1, dtype=np.int64)
        pick[pair_row[sel[::-1]]] = np.stack([x[sel[::-1]], y[sel[::-1]]], axis=1)
        done = np.flatnonzero(pick[:, 0] >= 0)
        keep = np.ones(flat.size, dtype=bool)
        flat[base[done] + at[done]] = pick[done, 0]
        flat[base[done] + at[done] + 1] = pick[done, 1]
        keep[base[done] + at[done] + 2] = False
        _put_back(rings, lengths, walk, flat, keep)
        return True

    def checked(self, inners: np.ndarray, outers: np.ndarray, problem: np.ndarray,
                rings: list[np.ndarray], failed: np.ndarray) -> np.ndarray:
        """Return whether each walk's polygon is valid, holds its inner, stays in its outer."""
        sizes = np.array([len(r) for r in rings])
        shaped = [self.points[self.first[p] + r % self.count[p]] if len(r) >= 3
                  else np.zeros((3, 2)) for p, r in zip(problem, rings, strict=True)]
        polygons = shapely.polygons(shapely.linearrings(
            np.concatenate(shaped), indices=np.repeat(np.arange(len(shaped)),
                                                      [len(v) for v in shaped])))
        return ~failed & (sizes >= 3) & shapely.is_valid(polygons) & \
            shapely.covers(polygons, inners[problem]) & shapely.covers(outers[problem], polygons)

    def best(self, inners: np.ndarray, outers: np.ndarray, problem: np.ndarray,
             start: np.ndarray) -> list[np.ndarray | None]:
        """
        Return per problem the ring indices of its fewest-vertex walk that checks out.

        From each start one walk per :data:`SAMPLES` setting.  The best walk of each
        problem then has its neighbouring vertices merged (and is checked again).
        """
        settings = np.asarray(SAMPLES, dtype=np.int64)
        problem, start = np.repeat(problem, settings.size), np.repeat(start, settings.size)
        rings, failed = self.walk(problem, start, np.tile(settings, start.size // settings.size))
        rings = self.prune(problem, rings, failed)
        ok = self.checked(inners, outers, problem, rings, failed)
        sizes = np.array([len(r) for r in rings])
        picked: dict[int, int] = {}
        for walk in np.flatnonzero(ok)[np.argsort(-sizes[ok], kind='stable')]:
            picked[int(problem[walk])] = int(walk)  # fewest last
        out: list[np.ndarray | None] = [None] * len(self.count)
        if not picked:
            return out
        chosen = np.array(sorted(picked))
        walks = [rings[picked[p]] for p in chosen]
        fine = np.zeros(chosen.size, dtype=bool)
        merged = self.merge(chosen, walks, fine)
        better = self.checked(inners, outers, chosen, merged, fine)
        for index, p in enumerate(chosen):
            ring = merged[index] if better[index] else walks[index]
            out[p] = ring % self.count[p]
        return out

    def refined(self, inners: np.ndarray, outers: np.ndarray,
                found: list[np.ndarray | None]) -> list[np.ndarray | None]:
        """
        Return the found rings with triples shortened and pairs merged until neither goes.

        Each may open a move for the other.  A ring that then fails the exact checks is
        kept as it was.
        """
        chosen = np.array([p for p, ring in enumerate(found)
                           if ring is not None and len(ring) >= 5], dtype=np.int64)
        if chosen.size == 0:
            return found
        # Unwrapped: a found ring runs once round in index order, so from its smallest index
        # it increases.
        walks = [np.roll(found[p], -int(np.argmin(found[p]))) for p in chosen]
        fine = np.zeros(chosen.size, dtype=bool)
        rings = walks
        while True:
            shorter = self.merge(chosen, self.shorten(chosen, rings, fine), fine)
            if sum(map(len, shorter)) == sum(map(len, rings)):
                break
            rings = shorter
        better = self.checked(inners, outers, chosen, rings, fine)
        out = list(found)
        for index, p in enumerate(chosen):
            if better[index]:
                out[p] = rings[index] % self.count[p]
        return out


def nested_polygons(inners: np.ndarray, outers: np.ndarray, spacing: float, depth: float,
                    starts: int = DEFAULT_STARTS) -> list[np.ndarray]:
    """
    Return, per problem, the vertices ((k, 2), not closed) of a polygon between its bounds.

    ``inners[i]`` (a polygon or multipolygon without holes) must lie inside ``outers[i]``
    (a polygon without holes) at some distance everywhere: the band between them is where
    the polygon's boundary runs.  ``spacing`` is the largest gap between candidate vertices
    along the outer ring (smaller finds fewer vertices, slower), ``depth`` how far inside
    the outer boundary the second ring of candidates lies (about half the band's width).
    Up to ``starts`` walks per problem spread over the ring (one per
    :data:`CANDIDATES_PER_START` candidates), then :data:`AGAIN` from the vertices of the
    best one where it has more than 3; the best is then shortened (:meth:`_Band.refined`).
    See the module docstring.
    """
    inners = np.asarray(inners, dtype=object)
    outers = np.asarray(outers, dtype=object)
    if outers.size == 0:
        return []
    bands = shapely.difference(outers, inners)
    shapely.prepare(bands)
    boundary = _boundary_index(bands)
    points, first, count = _candidates(inners, outers, bands, boundary, spacing, depth)
    band = _Band(boundary, inners, points, first, count)
    # Small rings (a post, a box) need few starts: one per CANDIDATES_PER_START candidates.
    per = np.clip(count // CANDIDATES_PER_START, 1, starts)
    problem, rank = ragged(per)
    found = band.best(inners, outers, problem, rank * count[problem] // per[problem])
    # Again from the best walk's vertices: a vertex of a good polygon is a good start.
    again = [(p, ring[np.linspace(0, len(ring) - 1, min(AGAIN, len(ring))).astype(int)])
             for p, ring in enumerate(found) if ring is not None and len(ring) > 3]
    if again:
        problem = np.concatenate([np.full(len(s), p) for p, s in again])
        second = band.best(inners, outers, problem, np.concatenate([s for _, s in again]))
        found = [b if a is None or (b is not None and len(b) < len(a)) else a
                 for a, b in zip(found, second, strict=True)]
    found = band.refined(inners, outers, found)
    fallback = _ring_points(shapely.get_exterior_ring(_insets(outers, inners)), math.inf)
    out = []
    for index, ring in enumerate(found):
        if ring is None:  # the inset ring lies in the band by construction
            out.append(fallback[0][fallback[1] == index])
        else:
            out.append(points[first[index] + ring])
    return out
