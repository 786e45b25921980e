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
The map a plan runs on: one accepted OccupancyGrid, immutable, and the Grid built from it.

The node replaces its snapshot when a different map arrives and every plan keeps the
snapshot it started with, so a map update during a plan cannot change that plan. The Grid
is built when the map arrives (a map the Grid refuses is refused as a whole) and again only
when the grid parameters (threshold, unknown policy, inflation) change: rebuilding a big
inflated grid, and with it the core's per-grid caches (components, search graph), for
every plan would dominate the latency of small plans. No rclpy: the map comes as the
keyword arguments :func:`igwo_planner.ros.convert.occupancy_grid_args` returns.

A costmap update (map_msgs/OccupancyGridUpdate, what nav2_costmap_2d sends between full
maps) makes a new snapshot, :meth:`MapSnapshot.updated`: the cells with the window written
into copies of the row blocks it touches (the rest shared, read-only), so a plan running on
the previous snapshot is untouched and an update costs about its window, not the map. A window that
does not fit the map is refused whole (:class:`UpdateError`) and changes nothing.
:func:`grid_from_message` is the one way from an OccupancyGrid message to a Grid, for
every node that needs one.
"""

from __future__ import annotations

from array import array
import threading
from typing import Any

from igwo_planner import planning
from igwo_planner.grid import Grid
from igwo_planner.ros import convert
from nav_msgs.msg import OccupancyGrid
import numpy as np


BLOCK_ROWS = 64  # rows of cells per block: what a costmap update copies at least


class UpdateError(ValueError):
    """A costmap update window that cannot be applied to the current map."""


def _row_blocks(cells: np.ndarray, height: int, width: int) -> list[np.ndarray]:
    """Return read-only views of `cells` (row-major) as blocks of BLOCK_ROWS rows."""
    rows = cells.reshape(height, width).view()
    rows.flags.writeable = False
    return [rows[top:top + BLOCK_ROWS] for top in range(0, height, BLOCK_ROWS)]


def grid_from_message(msg: OccupancyGrid, options: dict[str, Any]) -> Grid:
    """
    Return the Grid of an OccupancyGrid message for grid `options` (Grid keywords).

    Raises convert.MessageError for a malformed message, InvalidMapError for a map the
    Grid refuses.
    """
    return Grid.from_occupancy_grid(**convert.occupancy_grid_args(msg), **options)


class MapSnapshot:
    """A received map (its grid arguments and frame) and its Grid for the latest options."""

    def __init__(self, args: dict[str, Any], frame_id: str, options: dict[str, Any] | None,
                 stamp_ns: int = 0) -> None:
        """
        Build the Grid for grid `options`; raises InvalidMapError for a map it refuses.

        ``options=None`` defers the Grid to the first :meth:`grid` call. `stamp_ns` is the
        map's header stamp, which an update must not be older than.
        """
        cells = np.asarray(args['data'], dtype=np.int8).reshape(-1)
        self._setup({k: v for k, v in args.items() if k != 'data'}, frame_id, stamp_ns,
                    _row_blocks(cells, args['height'], args['width']), cells)
        if options is not None:
            self._cache = (dict(options), Grid.from_occupancy_grid(**self.args, **options))

    def _setup(self, fields: dict[str, Any], frame_id: str, stamp_ns: int,
               blocks: list[np.ndarray], cells: np.ndarray | None) -> None:
        self._fields, self.frame_id, self.stamp_ns = fields, frame_id, stamp_ns
        self.description = (f"{fields['width']} x {fields['height']} cells at "
                            f"{fields['resolution']:g} m in '{frame_id}'")
        # The cells as blocks of BLOCK_ROWS rows, which an update shares but for the ones it
        # writes, and as one array once something needs it whole (the Grid, a comparison).
        self._blocks, self._cells = blocks, cells
        self._cells_lock = threading.Lock()
        self._lock = threading.Lock()
        self._cache: tuple[dict[str, Any] | None, Grid | None] = (None, None)

    @property
    def args(self) -> dict[str, Any]:
        """Return the map as ``Grid.from_occupancy_grid`` keywords (the cells whole)."""
        with self._cells_lock:
            if self._cells is None:  # an updated snapshot: join its blocks once
                self._cells = np.concatenate(self._blocks).reshape(-1)
                self._cells.flags.writeable = False
                self._blocks = _row_blocks(self._cells, self._fields['height'],
                                           self._fields['width'])
            return {**self._fields, 'data': self._cells}

    def updated(self, x: int, y: int, width: int, height: int, data: Any,
                stamp_ns: int = 0) -> MapSnapshot:
        """
        Return a new snapshot: this map with the `width` x `height` window at cell (x, y).

        `data` is the window's row-major int8 cells. Only the row blocks the window
        touches are copied; the others are shared, read-only, with this snapshot. Raises
        UpdateError, naming what does not fit, for a window outside the map, a data length
        other than width x height, or an update stamped before this map (nothing is
        changed).
        """
        map_width, map_height = self._fields['width'], self._fields['height']
        if width <= 0 or height <= 0:
            raise UpdateError(f'the update window is empty ({width} x {height} cells)')
        if x < 0 or y < 0 or x + width > map_width or y + height > map_height:
            raise UpdateError(
                f'the update window [{x}, {x + width}) x [{y}, {y + height}) does not fit '
                f'the {map_width} x {map_height} map')
        window = np.frombuffer(data, dtype=np.int8) if isinstance(
            data, (array, bytes, bytearray)) else np.asarray(data, dtype=np.int8)
        if window.size != width * height:
            raise UpdateError(f'the update has {window.size} cells but its window is '
                              f'{width} x {height} = {width * height}')
        if stamp_ns and self.stamp_ns and stamp_ns < self.stamp_ns:
            raise UpdateError(f'the update is {(self.stamp_ns - stamp_ns) / 1e9:.3f} s older '
                              'than the map it would change')
        window = window.reshape(height, width)
        with self._cells_lock:
            blocks = list(self._blocks)
        for index in range(y // BLOCK_ROWS, (y + height - 1) // BLOCK_ROWS + 1):
            top = index * BLOCK_ROWS
            first, last = max(y, top), min(y + height, top + BLOCK_ROWS)
            block = blocks[index].copy()
            block[first - top:last - top, x:x + width] = window[first - y:last - y]
            block.flags.writeable = False
            blocks[index] = block
        snapshot = MapSnapshot.__new__(MapSnapshot)
        snapshot._setup(self._fields, self.frame_id, stamp_ns or self.stamp_ns, blocks, None)
        return snapshot

    def same(self, args: dict[str, Any], frame_id: str) -> bool:
        """Return whether a newly received map is this one again (a re-publication)."""
        return frame_id == self.frame_id and all(
            self.args[k] == args[k] for k in args if k != 'data') and np.array_equal(
            self.args['data'], args['data'])

    def grid(self, options: dict[str, Any]) -> Grid:
        """Return the Grid for grid `options`, rebuilt only when they changed."""
        with self._lock:
            if self._cache[0] != options:
                self._cache = (dict(options), Grid.from_occupancy_grid(**self.args, **options))
            return self._cache[1]

    def prepare(self, options: dict[str, Any]) -> None:
        """
        Build the core's per-map caches of the Grid for `options` now (planning.prepare).

        Meant for the worker right after the map arrived, so that the first plan on it
        does not pay for the components, the search graph and the collision tables.
        """
        planning.prepare(self.grid(options))
