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
Occupancy grid model: what is lethal, what is inflated, and world <-> cell conversion.

The grid is built from the fields of a ``nav_msgs/OccupancyGrid`` (row-major int8 data, row 0
at ``origin_y``, -1 unknown, 0-100 occupancy) or from a boolean mask.  Two masks are kept:

- ``occupied``: lethal cells, ``value >= occupied_threshold`` (values above 100, which the
  message does not define, count as occupied) plus, when ``unknown_is_occupied`` (the
  default: a UAV must not fly into unmapped space), every negative value;
- ``blocked``: ``occupied`` inflated by ``inflation_radius`` metres.  A cell is blocked when
  its closed square is *closer* than the radius to the closed square of an occupied cell
  (square-to-square distance, strict).  Every collision test uses ``blocked``.

The guarantee.  A cell left free has its whole square at least ``inflation_radius`` from
every point of every occupied square.  The collision test (:mod:`igwo_planner.collision`)
treats cells as closed squares and reports any contact with a blocked one, so every point of
a path that passes it (segments, waypoints, and the densified poses, which lie on the
segments and are re-checked) lies in the closed square of a free cell, hence at least
``inflation_radius`` from every occupied cell (and every unknown one under
``unknown_is_occupied``).  Set the radius to vehicle radius + margin, nothing more.  The
comparison is exact in integers (:func:`gap_limit`: squared gaps in whole cells against the
squared radius in cells, taken 1e-12 relative below so that a radius that is a whole number
of cells does not lose a cell to rounding): the clearance is ``inflation_radius`` to within
1e-12 relative.  Radius 0 blocks nothing extra; any positive radius blocks at least the 8
neighbours of an occupied cell (they touch it).

What it costs.  The square-to-square kernel is the centre-to-centre disk grown by one cell
on every side (a disk of radius r Minkowski-summed with the 3 x 3 square): the obstacles
are about one cell thicker than with the centre rule of Nav2's inflation layer, which
blocked cells whose centre is within r of an occupied centre and so let a path come as
close as ``r - sqrt(2) * resolution`` (bench/clearance.py measured 0.177 m at 0.2 m on the
Nav2 maps at 0.05 m).  At 0.2 m that costs depot 1.8 % of its free area and tb3_sandbox
12.3 % (bench/clearance.py, README).  The narrowest passage between two walls that stays
open is ``2 * ceil(r / resolution) + 1`` cells wide.  The map's exterior is not inflated
into (as in Nav2); it is never flyable, though (see
:mod:`igwo_planner.collision`).

Inflation is a dilation by that kernel computed as a union of shifted row dilations (one
difference of per-row prefix counts per distinct half-width, then one in-place OR per row
offset), which is O(cells x radius-in-cells) in numpy alone: importing ``grid`` does not
import scipy.  Above :data:`SEPARABLE_MAX_RADIUS_CELLS` the exact EDT of the
3 x 3-dilated mask is used instead (the square-to-square distance to an occupied cell is the
centre distance to its 3 x 3 neighbourhood), being the cheaper there.  Both give the
identical mask (tested); times on a 4000 x 4000 grid are in bench/clearance.py's JSON
(docs/results/bench/clearance.json).

A non-zero origin yaw is refused (:class:`InvalidMapError`) rather than ignored: every
consumer (collision test, optimizer bounds, plots) assumes an axis-aligned grid.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

#: Above this inflation radius (in cells) the exact EDT is cheaper than the separable union
#: (4000 x 4000 cells, loaded machine: separable 0.2 / 0.6 / 1.1 / 2.4 s at 4 / 40 / 80 / 200
#: cells, the EDT 3-8 s whatever the radius).
SEPARABLE_MAX_RADIUS_CELLS = 250

#: Origin yaw below this magnitude (radians, modulo 2 pi) counts as zero.
YAW_TOLERANCE = 1e-9

#: :attr:`Grid.values` at or above this are the negative int8 values: unknown cells.
UNKNOWN_VALUE_MIN = 128

#: What :meth:`Grid.blocking_cell` finds blocking a point, the worst first.
BLOCKING_KINDS = ('unknown', 'occupied', 'inflation')


#: Safe-side tolerance (cells) for a point lying on a grid line: a point within it of a
#: line touches the cells on both sides (see :mod:`igwo_planner.collision`).
EPS = 1e-9


class InvalidMapError(ValueError):
    """The map cannot be used: malformed fields, unsupported geometry or bad options."""


def _finite_float(value: Any, name: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InvalidMapError(f'{name} must be a number, got {value!r}') from None
    if not math.isfinite(out):
        raise InvalidMapError(f'{name} must be finite, got {out}')
    return out


def _positive_int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        try:
            as_float = float(value)
        except (TypeError, ValueError):
            raise InvalidMapError(f'{name} must be an integer, got {value!r}') from None
        if not as_float.is_integer():
            raise InvalidMapError(f'{name} must be an integer, got {value!r}')
        value = int(as_float)
    if int(value) <= 0:
        raise InvalidMapError(f'{name} must be positive, got {int(value)}')
    return int(value)


def _check_resolution(resolution: Any) -> float:
    try:
        res = float(resolution)
    except (TypeError, ValueError):
        raise InvalidMapError(f'resolution must be a number, got {resolution!r}') from None
    if not math.isfinite(res) or res <= 0.0:
        raise InvalidMapError(f'resolution must be a finite positive number of metres, '
                              f'got {res}')
    return res


def _check_radius(inflation_radius: Any) -> float:
    radius = _finite_float(inflation_radius, 'inflation_radius')
    if radius < 0.0:
        raise InvalidMapError(f'inflation_radius must be >= 0 metres, got {radius}')
    return radius


def _as_int8(data: Any) -> np.ndarray:
    """
    View the message data as int8 without a copy when it supports the buffer protocol.

    rclpy delivers ``OccupancyGrid.data`` as ``array.array('b')``; ``np.frombuffer`` on it is
    free, whereas ``np.asarray`` on a Python list of 16 M ints costs about a second.
    """
    if isinstance(data, np.ndarray):
        arr = data
    elif isinstance(data, (bytes, bytearray, memoryview)) or (
            getattr(data, 'typecode', None) in ('b', 'B')):
        arr = np.frombuffer(data, dtype=np.int8)
    else:
        try:
            arr = np.asarray(data)
        except (TypeError, ValueError) as exc:
            raise InvalidMapError(f'data is not a sequence of occupancy values: {exc}') from None
    if arr.dtype == np.int8:
        return arr.reshape(-1)
    if arr.dtype == np.uint8:
        return arr.reshape(-1).view(np.int8)
    if arr.dtype.kind not in 'iu' and arr.dtype.kind != 'f':
        raise InvalidMapError(f'data must hold integers, got dtype {arr.dtype}')
    flat = arr.reshape(-1)
    if arr.dtype.kind == 'f' and not np.all(np.isfinite(flat) & (flat == np.round(flat))):
        raise InvalidMapError('data holds values that are not integers (NaN, inf or '
                              'fractional)')
    if flat.size and (flat.min() < -128 or flat.max() > 127):
        raise InvalidMapError('data values must fit int8 (-1 unknown, 0-100 occupancy)')
    return flat.astype(np.int8)


def gap_limit(radius_cells: float) -> int:
    """
    Return the largest squared gap (cells, an integer) that is closer than ``radius_cells``.

    A gap of (a, b) whole cells between two squares is a distance of sqrt(a^2 + b^2) cells,
    blocked when that is below the radius: a^2 + b^2 <= ceil(r^2) - 1.  The square is taken
    1e-12 relative below so that r = 4 computed as 4.000000000000001 keeps gap 4 free.  -1
    (nothing) for a radius of 0.
    """
    return math.ceil(radius_cells * radius_cells * (1.0 - 1e-12)) - 1


def kernel_half_widths(limit: int) -> list[int]:
    """
    Return, for row offset dy = 0..k, the largest dx that the square-to-square kernel holds.

    Offset (dx, dy) is in the kernel when the gap ``max(|dx| - 1, 0)^2 + max(|dy| - 1, 0)^2``
    is at most ``limit`` (:func:`gap_limit`); integer ``isqrt`` keeps it exact.
    """
    if limit < 0:
        return []
    k = math.isqrt(limit) + 1
    return [math.isqrt(limit - max(dy - 1, 0) ** 2) + 1 for dy in range(k + 1)]


def _row_counts(occupied: np.ndarray, pad: int) -> np.ndarray:
    """
    Return per-row prefix counts of ``occupied``, edge-padded by ``pad`` columns each side.

    Entry ``[r, pad + 1 + c]`` is the number of occupied cells of row r up to column c; the
    left pad holds 0 and the right pad the row's total, so that a window clipped at the map's
    border needs no index clipping.  uint16 when a row's count fits (half the memory and
    bandwidth of int32).
    """
    height, width = occupied.shape
    dtype = np.uint16 if width < 2 ** 16 else np.int64
    out = np.empty((height, width + 1 + 2 * pad), dtype=dtype)
    out[:, :pad + 1] = 0
    np.cumsum(occupied, axis=1, dtype=dtype, out=out[:, pad + 1:pad + 1 + width])
    out[:, pad + 1 + width:] = out[:, pad + width:pad + 1 + width]
    return out


def inflate(occupied: np.ndarray, radius_cells: float) -> np.ndarray:
    """
    Block the cells whose square is closer than ``radius_cells`` to an occupied cell's square.

    The square-to-square rule of the module docstring (strict, exact in integers).  Each row
    offset dy of the kernel is a row dilation by its half-width (a difference of the prefix
    counts: two slices, no filter), OR-ed in shifted by +dy and -dy; the half-widths do not
    grow with dy, so one dilated copy is alive at a time.
    """
    occupied = np.ascontiguousarray(occupied, dtype=bool)
    limit = gap_limit(radius_cells)
    if limit < 0 or not occupied.any():
        return occupied.copy()
    if radius_cells > SEPARABLE_MAX_RADIUS_CELLS:
        from scipy import ndimage  # only here: importing scipy.ndimage costs ~0.2 s

        near = ndimage.maximum_filter(occupied.view(np.uint8), size=3, mode='constant',
                                      cval=0).view(bool)
        dist = ndimage.distance_transform_edt(~near)
        return np.rint(dist * dist) <= limit
    height, width = occupied.shape
    half = kernel_half_widths(limit)
    pad = half[0]
    counts = _row_counts(occupied, pad)
    out = np.zeros_like(occupied)
    dilated, current = occupied, -1
    for dy, w in enumerate(half):
        if w != current:
            dilated = counts[:, pad + w + 1:pad + w + 1 + width] > \
                counts[:, pad - w:pad - w + width]
            current = w
        if dy == 0:
            out |= dilated
        elif dy < height:
            out[dy:] |= dilated[:height - dy]
            out[:height - dy] |= dilated[dy:]
    return out


@dataclass(frozen=True, eq=False)
class Grid:
    """
    An axis-aligned occupancy grid in world metres (row 0 at ``origin_y``).

    Identity semantics (``eq=False``): two grids are the same grid only if they are the same
    object, which lets planners cache per-grid preprocessing (connected components, search
    graphs) keyed on the grid.  Both masks are read-only.

    ``values`` (read-only uint8, or None) are the message's cell values as unsigned bytes
    (-1 unknown reads 255), kept for the cost-aware objective
    (:mod:`igwo_planner.path_cost`) and only when a traversable cell holds a non-zero value
    or is unknown: a map of 0 and 100 pays nothing for it, a cost map one byte a cell.

    ``unknown`` (read-only, or None) marks the unknown cells that count as obstacles, one
    bit a cell (``np.packbits`` of each row), kept only when there are any: ``occupied``
    alone cannot tell them from lethal cells, and a start or goal refused on one should be
    called unknown (:meth:`blocking_cell`).
    """

    occupied: np.ndarray
    blocked: np.ndarray
    resolution: float
    origin_x: float = 0.0
    origin_y: float = 0.0
    inflation_radius: float = 0.0
    values: np.ndarray | None = None
    unknown: np.ndarray | None = None

    def __post_init__(self) -> None:
        """Validate the fields and freeze the masks."""
        occupied = np.asarray(self.occupied)
        blocked = np.asarray(self.blocked)
        if occupied.ndim != 2 or occupied.shape[0] == 0 or occupied.shape[1] == 0:
            raise InvalidMapError(f'occupied must be a non-empty 2-D mask, got shape '
                                  f'{occupied.shape}')
        if blocked.shape != occupied.shape:
            raise InvalidMapError(f'blocked shape {blocked.shape} differs from occupied '
                                  f'shape {occupied.shape}')
        for name, arr in (('occupied', occupied), ('blocked', blocked)):
            if arr.dtype != bool:
                raise InvalidMapError(f'{name} must be a boolean mask, got dtype {arr.dtype}')
        occupied = np.ascontiguousarray(occupied)
        blocked = np.ascontiguousarray(blocked)
        if np.any(occupied & ~blocked):
            raise InvalidMapError('every occupied cell must also be blocked')
        if occupied.flags.writeable:
            occupied = occupied.copy()
            occupied.flags.writeable = False
        if blocked.flags.writeable:
            blocked = blocked.copy()
            blocked.flags.writeable = False
        object.__setattr__(self, 'occupied', occupied)
        object.__setattr__(self, 'blocked', blocked)
        object.__setattr__(self, 'resolution', _check_resolution(self.resolution))
        object.__setattr__(self, 'origin_x', _finite_float(self.origin_x, 'origin_x'))
        object.__setattr__(self, 'origin_y', _finite_float(self.origin_y, 'origin_y'))
        object.__setattr__(self, 'inflation_radius', _check_radius(self.inflation_radius))
        if self.values is not None:
            values = np.asarray(self.values)
            if values.dtype != np.uint8 or values.shape != occupied.shape:
                raise InvalidMapError(f'values must be a uint8 array of shape {occupied.shape}, '
                                      f'got {values.dtype} {values.shape}')
            if values.flags.writeable or not values.flags.c_contiguous:
                values = np.array(values, order='C')
                values.flags.writeable = False
            object.__setattr__(self, 'values', values)
        if self.unknown is not None:
            unknown = np.asarray(self.unknown)
            packed = (occupied.shape[0], (occupied.shape[1] + 7) // 8)
            if unknown.dtype != np.uint8 or unknown.shape != packed:
                raise InvalidMapError(f'unknown must be a packed uint8 array of shape {packed}, '
                                      f'got {unknown.dtype} {unknown.shape}')
            if unknown.flags.writeable:
                unknown = unknown.copy()
                unknown.flags.writeable = False
            object.__setattr__(self, 'unknown', unknown)

    # ----------------------------------------------------------------- construction
    @classmethod
    def from_occupancy_grid(cls, data: Any, width: int, height: int, resolution: float,
                            origin_x: float, origin_y: float, origin_yaw: float = 0.0, *,
                            occupied_threshold: int = 65, unknown_is_occupied: bool = True,
                            inflation_radius: float = 0.0) -> Grid:
        """
        Build a grid from the fields of a ``nav_msgs/OccupancyGrid``.

        ``data`` is the row-major int8 sequence of the message (numpy array, ``array('b')``,
        bytes or list).  Raises :class:`InvalidMapError` for a data length other than
        width x height, a zero width or height, a resolution that is not a finite positive
        number, a non-finite origin, a non-zero origin yaw (not supported: refused rather
        than silently ignored), or an occupied_threshold outside 1-100.
        """
        width = _positive_int(width, 'width')
        height = _positive_int(height, 'height')
        resolution = _check_resolution(resolution)
        origin_x = _finite_float(origin_x, 'origin_x')
        origin_y = _finite_float(origin_y, 'origin_y')
        yaw = _finite_float(origin_yaw, 'origin_yaw')
        wrapped = math.remainder(yaw, 2.0 * math.pi)
        if abs(wrapped) > YAW_TOLERANCE:
            raise InvalidMapError(
                f'origin yaw {yaw:g} rad is not supported: the planner needs an axis-aligned '
                f'map (rotate the map so that its origin yaw is 0)')
        radius = _check_radius(inflation_radius)
        if isinstance(occupied_threshold, bool) or not float(occupied_threshold).is_integer() \
                or not 1 <= int(occupied_threshold) <= 100:
            raise InvalidMapError(f'occupied_threshold must be an integer in 1-100, got '
                                  f'{occupied_threshold!r}')
        values = _as_int8(data)
        if values.size != width * height:
            raise InvalidMapError(f'data has {values.size} values but width x height is '
                                  f'{width} x {height} = {width * height}')
        cells = values.reshape(height, width)
        occupied = cells >= np.int8(occupied_threshold)
        unknown = None
        if unknown_is_occupied:
            negative = cells < 0
            occupied |= negative
            if negative.any():
                unknown = np.packbits(negative, axis=1)
                unknown.flags.writeable = False
        kept = None
        if ((cells != 0) & ~occupied).any():
            kept = cells.view(np.uint8).copy()
            kept.flags.writeable = False
        return cls._with_inflation(occupied, resolution, origin_x, origin_y, radius, kept,
                                   unknown)

    @classmethod
    def from_mask(cls, occupied: np.ndarray, resolution: float, origin_x: float = 0.0,
                  origin_y: float = 0.0, inflation_radius: float = 0.0) -> Grid:
        """Build a grid from a boolean (height, width) mask of lethal cells (row 0 at origin)."""
        mask = np.asarray(occupied)
        if mask.dtype != bool:
            raise InvalidMapError(f'occupied must be a boolean mask, got dtype {mask.dtype}')
        if mask.ndim != 2 or mask.shape[0] == 0 or mask.shape[1] == 0:
            raise InvalidMapError(f'occupied must be a non-empty 2-D mask, got shape '
                                  f'{mask.shape}')
        return cls._with_inflation(np.array(mask, dtype=bool), _check_resolution(resolution),
                                   origin_x, origin_y, _check_radius(inflation_radius))

    @classmethod
    def _with_inflation(cls, occupied: np.ndarray, resolution: float, origin_x: float,
                        origin_y: float, radius: float, values: np.ndarray | None = None,
                        unknown: np.ndarray | None = None) -> Grid:
        blocked = inflate(occupied, radius / resolution)
        occupied = np.ascontiguousarray(occupied)
        if blocked is occupied or np.shares_memory(blocked, occupied):
            blocked = blocked.copy()
        occupied.flags.writeable = False  # fresh arrays: freeze instead of copying
        blocked.flags.writeable = False
        return cls(occupied, blocked, resolution, origin_x, origin_y, radius, values, unknown)

    # ----------------------------------------------------------------- geometry
    @property
    def width(self) -> int:
        """Return the number of columns (cells along x)."""
        return int(self.occupied.shape[1])

    @property
    def height(self) -> int:
        """Return the number of rows (cells along y)."""
        return int(self.occupied.shape[0])

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """Return the world bounds ``(xmin, xmax, ymin, ymax)`` in metres."""
        return (self.origin_x, self.origin_x + self.width * self.resolution,
                self.origin_y, self.origin_y + self.height * self.resolution)

    def world_to_cell(self, xy: Any) -> np.ndarray:
        """
        Return the (col, row) int cell of each point, shape (..., 2).

        Cells are half-open except on the far border: x == xmax maps to the last column
        (y == ymax to the last row), so that every point of the closed extent has a cell.
        Points outside give out-of-range indices; NaN gives an undefined index (check
        :meth:`contains`).
        """
        pts = np.asarray(xy, dtype=float)
        scaled = (pts - np.array([self.origin_x, self.origin_y])) / self.resolution
        with np.errstate(invalid='ignore'):
            cells = np.floor(np.nan_to_num(scaled, nan=-1.0, posinf=-1.0, neginf=-1.0))
        cells = cells.astype(np.int64)
        size = np.array([self.width, self.height])
        # Points of the closed extent always get a cell, even when rounding puts a point on
        # the far border (x == xmax) one cell beyond.
        inside = self.contains(pts)[..., None]
        return np.where(inside, np.clip(cells, 0, size - 1), cells)

    def cell_to_world(self, cells: Any) -> np.ndarray:
        """Return the world centre of each (col, row) cell, shape (..., 2)."""
        idx = np.asarray(cells, dtype=float)
        return (idx + 0.5) * self.resolution + np.array([self.origin_x, self.origin_y])

    def contains(self, xy: Any) -> np.ndarray:
        """Return whether each point lies in the closed extent (NaN -> False)."""
        pts = np.asarray(xy, dtype=float)
        xmin, xmax, ymin, ymax = self.extent
        x, y = pts[..., 0], pts[..., 1]
        return (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)

    def is_free(self, xy: Any) -> np.ndarray:
        """
        Return whether each point is inside the map and its cell is not blocked.

        This is the cell-lookup rule Nav2 uses for poses.  A point exactly on a cell border
        also touches the neighbouring cell; the collision test counts that contact (see
        :func:`igwo_planner.collision.points_collide`).
        """
        pts = np.asarray(xy, dtype=float)
        inside = self.contains(pts)
        cells = self.world_to_cell(pts)
        col = np.clip(cells[..., 0], 0, self.width - 1)
        row = np.clip(cells[..., 1], 0, self.height - 1)
        return inside & ~self.blocked[row, col]

    def nearest_free(self, xy: Any, tolerance: float) -> np.ndarray | None:
        """
        Return ``xy`` if free, else the nearest free cell centre within ``tolerance`` m.

        Returns None when there is none (or ``xy`` is not finite).  The search only looks at
        the cells within the tolerance window, so its cost does not depend on the map size.
        """
        point = np.asarray(xy, dtype=float).reshape(-1)
        if point.shape != (2,) or not np.all(np.isfinite(point)):
            return None
        if bool(self.is_free(point)):
            return point.copy()
        tol = float(tolerance)
        if not math.isfinite(tol) or tol <= 0.0:
            return None
        low = self.world_to_cell(point - tol)
        high = self.world_to_cell(point + tol)
        c0, r0 = max(int(low[0]), 0), max(int(low[1]), 0)
        c1, r1 = min(int(high[0]), self.width - 1), min(int(high[1]), self.height - 1)
        if c0 > c1 or r0 > r1:
            return None
        window = ~self.blocked[r0:r1 + 1, c0:c1 + 1]
        rows, cols = np.nonzero(window)
        if rows.size == 0:
            return None
        centres = self.cell_to_world(np.stack([cols + c0, rows + r0], axis=-1))
        dist = np.hypot(*(centres - point).T)
        best = int(np.argmin(dist))
        if dist[best] > tol:
            return None
        return centres[best]

    def blocking_cell(self, xy: Any) -> tuple[str, int, int] | None:
        """
        Return what blocks point `xy` and where: (kind, col, row), or None if nothing does.

        The cells are closed squares, as the collision test takes them, so a point on an
        edge or a corner touches every cell sharing it. `kind` is the worst the point
        touches: 'unknown' (an unknown cell counted as an obstacle), 'occupied' (a lethal
        cell), else 'inflation' (a cell blocked only by the inflation radius). Why: a plan
        refused at its start or goal should say which of the three to change (map,
        threshold or unknown policy, radius).
        """
        point = np.asarray(xy, dtype=float).reshape(-1)
        if point.shape != (2,) or not bool(self.contains(point)):
            return None
        scaled = (point - np.array([self.origin_x, self.origin_y])) / self.resolution
        # The cells [c, c + 1] within EPS of the point, as the collision test takes them.
        near = [range(max(math.ceil(v - 1.0 - EPS), 0), min(math.floor(v + EPS), size - 1) + 1)
                for v, size in zip(scaled, (self.width, self.height), strict=True)]
        cells = [(c, r) for r in near[1] for c in near[0] if self.blocked[r, c]]
        if not cells:
            return None

        def rank(cell: tuple[int, int]) -> int:
            col, row = cell
            if not self.occupied[row, col]:
                return 2
            unknown = self.unknown is not None and bool(
                (self.unknown[row, col >> 3] >> (7 - (col & 7))) & 1)
            return 0 if unknown else 1
        col, row = min(cells, key=rank)
        return BLOCKING_KINDS[rank((col, row))], col, row

    def what_blocks(self, xy: Any) -> str:
        """Return how a refused start or goal at `xy` is described (see blocking_cell)."""
        found = self.blocking_cell(xy)
        kind = found[0] if found is not None else None
        if kind == 'unknown':
            return 'touches an unknown cell, which counts as an obstacle'
        if kind == 'occupied':
            return 'touches an occupied cell'
        if kind == 'inflation':
            return (f'lies within the inflation radius ({self.inflation_radius:g} m) of an '
                    'obstacle')
        return 'touches a blocked cell'  # a point the collision test rounds onto a blocked cell
