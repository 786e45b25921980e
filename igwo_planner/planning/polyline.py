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
Polyline helpers of the pipeline: length, resampling to m points, interpolated poses.

Each keeps the polyline's vertices and puts new points on its segments, so a
collision-free polyline stays collision-free (the geometry does not change).
"""

from __future__ import annotations

import numpy as np


def resample(vertices: np.ndarray, m: int) -> np.ndarray:
    """
    Return m points on the polyline, keeping its vertices.

    The extra points are spread over the segments in proportion to their length (largest
    remainder), on the segments themselves, so feasibility is kept.
    """
    seg = np.diff(vertices, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    extra = m - vertices.shape[0]
    pieces = np.ones(lengths.size, dtype=np.int64)
    if extra > 0:
        share = extra * lengths / lengths.sum() if lengths.sum() > 0 else np.full(
            lengths.size, extra / lengths.size)
        add = np.floor(share).astype(np.int64)
        rest = extra - int(add.sum())
        if rest > 0:
            add[np.argsort(-(share - add), kind='stable')[:rest]] += 1
        pieces += add
    owner = np.repeat(np.arange(lengths.size), pieces)
    frac = (np.arange(owner.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)) / \
        pieces[owner]
    pts = vertices[owner] + frac[:, None] * seg[owner]
    return np.vstack([pts, vertices[-1:]])


def interpolate(path: np.ndarray, spacing: float) -> np.ndarray:
    """Poses every ``spacing`` metres (at most) along the path, vertices kept."""
    seg = np.diff(path, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    pieces = np.maximum(np.ceil(lengths / spacing).astype(np.int64), 1)
    owner = np.repeat(np.arange(lengths.size), pieces)
    frac = (np.arange(owner.size) - np.repeat(np.cumsum(pieces) - pieces, pieces)) / \
        pieces[owner]
    pts = path[owner] + frac[:, None] * seg[owner]
    return np.vstack([pts, path[-1:]])


def path_length(path: np.ndarray) -> float:
    """Return the Euclidean length of a (k, 2) polyline (0 for a single point)."""
    seg = np.diff(path, axis=0)
    return float(np.hypot(seg[:, 0], seg[:, 1]).sum())
