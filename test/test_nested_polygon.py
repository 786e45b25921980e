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

import math

from igwo_planner.nested_polygon import nested_polygons, vertex_lower_bound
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
