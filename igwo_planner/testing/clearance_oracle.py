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
Independent clearance oracle: exact distance from a polyline to a set of closed squares.

Shares no code with ``igwo_planner`` (it takes the lethal mask and the grid geometry as plain
arrays and numbers), so that it can judge the inflation rule of ``grid.py`` rather than
restate it.  Used by test/test_clearance.py and bench/clearance.py.

Geometry: a segment and a closed axis-aligned square either intersect (distance 0, found by
Liang-Barsky clipping) or are disjoint convex sets, whose distance is attained at a vertex of
one of them: the smaller of the two end points' distances to the square and the four
corners' distances to the segment.  All in cell units (exact for the integer corners), then
scaled to metres.

Also the queries both draw (:func:`queries`): pairs of free cell centres of one connected
region, so that a plan exists.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
from scipy import ndimage


def _point_to_squares(p: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """Distance from point ``p`` (2,) to each unit square ``[lo, lo + 1]`` (n, 2)."""
    gap = np.maximum(np.maximum(lo - p, p - (lo + 1.0)), 0.0)
    return np.hypot(gap[:, 0], gap[:, 1])


def _corners_to_segment(p: np.ndarray, q: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """Smallest distance from the four corners of each square to the segment ``pq``."""
    d = q - p
    length_sq = float(d @ d)
    best = np.full(len(lo), np.inf)
    for corner in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)):
        c = lo + np.array(corner)
        along = np.zeros(len(lo)) if length_sq == 0.0 else (c - p) @ d / length_sq
        t = np.clip(along, 0.0, 1.0)
        foot = p + t[:, None] * d
        best = np.minimum(best, np.hypot(*(c - foot).T))
    return best


def _segment_meets_squares(p: np.ndarray, q: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """Whether the closed segment ``pq`` shares a point with each closed square."""
    d = q - p
    t0 = np.zeros(len(lo))
    t1 = np.ones(len(lo))
    meets = np.ones(len(lo), dtype=bool)
    for axis in range(2):
        low, high = lo[:, axis], lo[:, axis] + 1.0
        if d[axis] == 0.0:
            meets &= (p[axis] >= low) & (p[axis] <= high)
            continue
        a = (low - p[axis]) / d[axis]
        b = (high - p[axis]) / d[axis]
        t0 = np.maximum(t0, np.minimum(a, b))
        t1 = np.minimum(t1, np.maximum(a, b))
    return meets & (t0 <= t1)


def clearance(lethal: np.ndarray, resolution: float, origin: tuple[float, float],
              path: np.ndarray, reach: float) -> float:
    """
    Return the distance (m) from the polyline ``path`` to the nearest lethal cell's square.

    ``lethal`` is the (height, width) mask, row 0 at ``origin``.  Only squares within
    ``reach`` metres of a segment's bounding box are examined: the answer is exact when it is
    below ``reach`` and ``math.inf`` means "at least ``reach``".
    """
    pts = (np.asarray(path, dtype=float) - np.asarray(origin, dtype=float)) / resolution
    margin = math.ceil(reach / resolution) + 1
    height, width = lethal.shape
    best = math.inf
    for p, q in itertools.pairwise(pts):
        c0 = max(math.floor(min(p[0], q[0])) - margin, 0)
        c1 = min(math.floor(max(p[0], q[0])) + margin, width - 1)
        r0 = max(math.floor(min(p[1], q[1])) - margin, 0)
        r1 = min(math.floor(max(p[1], q[1])) + margin, height - 1)
        if c0 > c1 or r0 > r1:
            continue
        rows, cols = np.nonzero(lethal[r0:r1 + 1, c0:c1 + 1])
        if rows.size == 0:
            continue
        lo = np.stack([cols + c0, rows + r0], axis=1).astype(float)
        if np.any(_segment_meets_squares(p, q, lo)):
            return 0.0
        cells = np.minimum(np.minimum(_point_to_squares(p, lo), _point_to_squares(q, lo)),
                           _corners_to_segment(p, q, lo))
        best = min(best, float(cells.min()) * resolution)
    return best if best < reach else math.inf


def queries(grid: Any, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded start/goal cell centres in the largest 4-connected region of free cells."""
    labels, _ = ndimage.label(~np.asarray(grid.blocked))
    sizes = np.bincount(labels.ravel())[1:]
    rows, cols = np.nonzero(labels == 1 + int(np.argmax(sizes)))
    rng = np.random.default_rng(seed)
    picks = rng.choice(rows.size, size=(count, 2), replace=False)
    centres = (np.stack([cols, rows], axis=1) + 0.5) * grid.resolution + [grid.origin_x,
                                                                          grid.origin_y]
    return [(centres[a], centres[b]) for a, b in picks]
