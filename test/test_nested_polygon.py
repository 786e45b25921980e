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


"""Nested polygons of few vertices: inside their band, near the known fewest, and the bound."""

from __future__ import annotations

import itertools
import math

from igwo_planner.nested_polygon import (
    _Band, annulus_lower_bound, convex_lower_bound, nested_polygons, vertex_lower_bound)
import numpy as np
import pytest
import shapely


def nest(inner: shapely.Geometry, outer: shapely.Geometry, spacing: float = 0.01,
         depth: float = 0.04) -> np.ndarray:
    (polygon,) = nested_polygons(np.array([inner], dtype=object),
                                 np.array([outer], dtype=object), spacing, depth)
    return polygon


def assert_nested(polygon: np.ndarray, inner: shapely.Geometry,
                  outer: shapely.Geometry) -> None:
    """Check with sampled points: inner's boundary inside, the polygon's inside outer."""
    made = shapely.Polygon(polygon)
    assert made.is_valid
    ring = np.asarray(shapely.get_coordinates(shapely.segmentize(
        shapely.boundary(inner), 0.005)))
    assert shapely.contains_xy(made.buffer(1e-9), ring[:, 0], ring[:, 1]).all()
    edges = np.asarray(shapely.get_coordinates(made.exterior.segmentize(0.005)))
    assert shapely.contains_xy(outer.buffer(1e-9), edges[:, 0], edges[:, 1]).all()


def test_the_lower_bound_of_a_disc_within_a_reach() -> None:
    assert vertex_lower_bound(1.5, 1.6) == 9  # the circle at a 0.1 m margin
    assert vertex_lower_bound(1.0, 2.0) == 3  # an equilateral triangle's in- and circumcircle
    assert vertex_lower_bound(1.0, 1.99) == 4
    assert vertex_lower_bound(1.0, 1.0 / math.cos(math.pi / 8)) == 8  # the regular octagon
    assert vertex_lower_bound(0.0, 1.0) == 3


@pytest.mark.parametrize('inner_radius, outer_radius', [(1.51, 1.59), (1.0, 1.2), (0.3, 0.5)])
def test_a_circular_band_needs_about_its_regular_polygon(inner_radius: float,
                                                         outer_radius: float) -> None:
    inner = shapely.Point(0.0, 0.0).buffer(inner_radius, quad_segs=64)
    outer = shapely.Point(0.0, 0.0).buffer(outer_radius, quad_segs=64)
    polygon = nest(inner, outer)
    assert_nested(polygon, inner, outer)
    fewest = vertex_lower_bound(inner_radius, outer_radius)
    assert fewest <= len(polygon) <= fewest + 1


def test_a_box_is_four_and_an_l_is_six() -> None:
    inner = shapely.box(0.0, 0.0, 2.0, 1.0)
    outer = shapely.box(-0.08, -0.08, 2.08, 1.08)
    assert len(nest(inner, outer)) == 4
    ell = shapely.union(shapely.box(0.0, 0.0, 2.0, 0.5), shapely.box(0.0, 0.0, 0.5, 2.0))
    polygon = nest(ell, ell.buffer(0.08, join_style='mitre'))
    assert_nested(polygon, ell, ell.buffer(0.08, join_style='mitre'))
    assert len(polygon) == 6


def test_every_piece_of_the_inner_region_is_held() -> None:
    # Two boxes far apart in a band shaped like a dumbbell: a chord may not pass either
    # box on the wrong side.
    pieces = shapely.union(shapely.box(0.0, 0.0, 1.0, 1.0), shapely.box(3.0, 0.0, 4.0, 1.0))
    outer = shapely.union(pieces.buffer(0.3), shapely.box(0.5, 0.3, 3.5, 0.7))
    polygon = nest(pieces, outer)
    assert_nested(polygon, pieces, outer)
    assert len(polygon) <= 12  # 3 round each box, 3 where the bar meets each


def test_a_long_thin_inner_keeps_the_ring_s_side() -> None:
    wall = shapely.box(0.0, 0.0, 3.0, 0.05)
    outer = wall.buffer(0.5)  # chords across the caps could leave the wall outside
    polygon = nest(wall, outer, depth=0.2)
    assert_nested(polygon, wall, outer)
    assert len(polygon) <= 4


def test_shortening_removes_vertices_the_walks_and_merges_leave(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # A jagged blob: the greedy walks leave triples of vertices where two would do.
    rng = np.random.default_rng(0)
    angle = np.sort(rng.uniform(0.0, 2.0 * np.pi, 40))
    radius = 1.0 + 0.3 * rng.random(40)
    inner = shapely.Polygon(np.c_[radius * np.cos(angle), radius * np.sin(angle)]).buffer(0)
    outer = inner.buffer(0.1)
    refined = nest(inner, outer)
    assert_nested(refined, inner, outer)
    monkeypatch.setattr(_Band, 'refined', lambda self, inners, outers, found: found)
    assert len(refined) < len(nest(inner, outer))


def walk_bound(inner: shapely.Geometry, outer: shapely.Geometry) -> int:
    return int(convex_lower_bound(np.array([inner], dtype=object),
                                  np.array([outer], dtype=object))[0])


def test_the_walk_bound_sees_a_box_s_four_and_a_circle_s_nine() -> None:
    for box in (shapely.box(0.0, 0.0, 1.0, 1.0), shapely.box(0.0, 0.0, 0.15, 2.0)):
        assert walk_bound(box, box.buffer(0.1, join_style='mitre')) == 4  # no triangle
    circle = shapely.Point(0.0, 0.0).buffer(1.5, quad_segs=64)
    assert walk_bound(circle, shapely.Point(0.0, 0.0).buffer(1.6, quad_segs=64)) == 9
    room = shapely.Point(0.0, 0.0).buffer(1.0, quad_segs=64)
    assert walk_bound(room, shapely.Point(0.0, 0.0).buffer(2.05, quad_segs=64)) == 3
    assert walk_bound(room, room) == 3  # no room between the two: nothing to say


def fewest_convex_by_brute_force(inner: np.ndarray, ring: np.ndarray, most: int) -> int:
    """
    Return the fewest vertices of a polygon on the ring's points that holds the inner ones.

    Up to ``most`` (else most + 1); ``ring`` are counter-clockwise points of the outer
    boundary.  Every choice of vertices in ring order; a polygon holds the inner points
    when each lies left of (or on) every edge.
    """
    for k in range(3, most + 1):
        for chosen in itertools.combinations(range(len(ring)), k):
            corner = ring[list(chosen)]
            edge = np.roll(corner, -1, axis=0) - corner
            offset = inner[None, :, :] - corner[:, None, :]
            if np.all(edge[:, None, 0] * offset[..., 1] - edge[:, None, 1] * offset[..., 0]
                      >= -1e-12):
                return k
    return most + 1


@pytest.mark.parametrize('seed', range(12))
def test_the_walk_bound_is_never_above_a_brute_force_polygon(seed: int) -> None:
    rng = np.random.default_rng(seed)
    inner = shapely.MultiPoint(rng.normal(size=(6, 2)) * rng.uniform(0.2, 1.0, 2)
                               ).convex_hull
    outer = inner.buffer(rng.uniform(0.01, 0.15), join_style='mitre')
    ring = shapely.get_coordinates(shapely.segmentize(shapely.orient_polygons(
        outer).exterior, outer.length / 28))[:-1]
    corners = shapely.get_coordinates(inner.exterior)[:-1]
    found = fewest_convex_by_brute_force(corners, ring, 5)
    bound = walk_bound(inner, outer)
    assert bound <= found
    polygon = nest(inner, outer, spacing=outer.length / 400, depth=0.02)
    assert bound <= len(polygon)


def comb_room(fingers: int) -> tuple[shapely.Polygon, shapely.Polygon]:
    """Return (inner, outer) of a 10 x 4 m room with thin shelves standing on one wall."""
    room = shapely.box(0.0, 0.0, 10.0, 4.0)
    shelves = shapely.union_all([shapely.box(x, 0.0, x + 0.15, 2.0)
                                 for x in np.linspace(2.0, 8.0, fingers)])
    outer = shapely.difference(room, shelves)
    inner = shapely.difference(room.buffer(-0.2, join_style='mitre'),
                               shelves.buffer(0.2, join_style='mitre'))
    return max(shapely.get_parts(inner), key=lambda p: p.area), outer


def test_the_link_bound_of_a_thin_ring_and_of_a_comb_is_their_fewest() -> None:
    square = shapely.box(0.0, 0.0, 1.0, 1.0)
    assert annulus_lower_bound(square, square.buffer(0.05, join_style='mitre'), 0.01) == 4
    # Two squares touching at a corner: the bound of the larger piece (any polygon holds it).
    pinched = shapely.union(square, shapely.box(1.0, 1.0, 2.0, 2.0))
    assert annulus_lower_bound(pinched, pinched.buffer(0.05, join_style='mitre'), 0.01) == 4
    # Round each shelf 2 vertices at its top and 2 at the foot of each gap between them:
    # 4 per shelf and the room's 4 corners.
    inner, outer = comb_room(4)
    bound = annulus_lower_bound(inner, outer, 0.02)
    assert bound == 4 * 4 + 4
    polygon = nest(inner, outer, spacing=0.02, depth=0.05)
    assert_nested(polygon, inner, outer)
    assert len(polygon) == bound  # the walk finds the fewest here


def nested_by_brute_force(inner: shapely.Polygon, outer: shapely.Polygon,
                          candidates: np.ndarray, fewest: int, most: int) -> int | None:
    """
    Return the fewest vertices of a polygon on the candidates that nests (None: none).

    Between ``fewest`` and ``most`` vertices, holding ``inner`` inside ``outer`` (GEOS's
    exact predicates).  Every choice of k candidates, in the order of their nearest points
    along the inner ring.
    """
    order = np.argsort(shapely.line_locate_point(inner.exterior, shapely.points(candidates)))
    candidates = candidates[order]
    for k in range(fewest, most + 1):
        chosen = np.array(list(itertools.combinations(range(len(candidates)), k)))
        polygons = shapely.polygons(candidates[chosen])
        if np.any(shapely.is_valid(polygons) & shapely.covers(polygons, inner) &
                  shapely.covers(outer, polygons)):
            return k
    return None


@pytest.mark.parametrize('seed', range(8))
def test_the_link_bound_is_never_above_a_brute_force_polygon(seed: int) -> None:
    rng = np.random.default_rng(seed)
    # A room of two overlapping boxes (an L, a T, a cross), its band of random width.
    boxes = [shapely.box(*sorted(rng.uniform(0, 3, 2)), *sorted(rng.uniform(0, 3, 2)))
             for _ in range(2)]
    outer = shapely.union_all(boxes).buffer(0.3, join_style='mitre')
    outer = shapely.Polygon(max(shapely.get_parts(outer), key=lambda p: p.area).exterior)
    width = rng.uniform(0.05, 0.25)
    inner = shapely.Polygon(max(shapely.get_parts(outer.buffer(-width, join_style='mitre')),
                                key=lambda p: p.area).exterior)
    bound = annulus_lower_bound(inner, outer, 0.01)
    # Candidates: the outer corners pulled in a little, and the inner corners pushed out.
    candidates = np.concatenate([
        shapely.get_coordinates(outer.buffer(-1e-4, join_style='mitre').exterior)[:-1],
        shapely.get_coordinates(inner.buffer(0.5 * width, join_style='mitre').exterior)[:-1]])
    assert bound >= 3
    assert nested_by_brute_force(inner, outer, candidates, 3, bound - 1) is None
    polygon = nest(inner, outer, spacing=0.01, depth=0.5 * width)
    assert bound <= len(polygon)
