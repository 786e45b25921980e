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
Load Nav2 map_server maps (YAML + PGM/PNG) into the int8 data map_server would publish.

The conversion follows nav2_map_server's ``map_io.cpp`` (``loadMapYaml`` and
``loadMapFromFile``) value for value, so that a map loaded here and the ``/map`` topic that
map_server publishes from the same file hold the same cells:

- every pixel's channels are read as GraphicsMagick/ImageMagick quanta (Q16: an 8-bit value v
  is v * 257, a 16-bit value is itself) and averaged: red, green, blue, plus (in trinary mode
  only, when the image has an alpha channel) the alpha value, a quirk map_server keeps "to
  preserve existing behaviour"; ``shade = mean / 65535``;
- ``occ = shade`` if ``negate`` else ``1 - shade``;
- trinary: 100 if ``occupied_thresh < occ``, 0 if ``occ < free_thresh``, else -1 (both
  comparisons strict: tb3_sandbox's grey 205 gives occ = 0.19608, just above its
  free_thresh 0.196, so it is unknown; depot's free_thresh 0.25 makes the same grey free);
- scale: -1 if the pixel is not fully opaque, else 100 / 0 as trinary, else
  ``rint((occ - free) / (occupied - free) * 100)`` (round half to even, as ``std::rint``);
- raw: ``round(shade * 255)`` (half away from zero, as ``std::round``) if in 0..100, else -1.
  Raw mode ignores ``negate``, as map_server does;
- image row 0 is the top of the picture, but OccupancyGrid row 0 lies at the origin, so rows
  are flipped: ``data[width * (height - y - 1) + x] = cell(x, y)``.

Images are decoded with Pillow (pinned in requirements.txt, and matplotlib needs it anyway)
rather than a small numpy PGM parser: map_server accepts any format its image library reads,
and real maps come as PNG (with palettes, alpha, 16 bits) as often as PGM; Pillow decodes
all of them, binary and ASCII PGM included, with no Python loop over pixels. (One limit:
Pillow reduces 16-bit colour PNGs to 8 bits per channel; 16-bit grey PGM/PNG stay exact.)

Departures from map_server, all refusals of input it would turn into a meaningless map:
a non-positive or non-finite resolution, non-finite origin or thresholds, and (scale mode)
``occupied_thresh <= free_thresh`` (map_server divides by zero there) raise
:class:`MapFileError`. A non-zero origin yaw is loaded as map_server does (it only sets the
orientation); whether it is usable is :class:`igwo_planner.grid.Grid`'s decision.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import os
from pathlib import Path
from typing import Any, TYPE_CHECKING

import numpy as np
from PIL import Image, UnidentifiedImageError
import yaml

if TYPE_CHECKING:
    from igwo_planner.grid import Grid

MODES = ('trinary', 'scale', 'raw')
OCCUPIED = 100
FREE = 0
UNKNOWN = -1
_QUANTUM_MAX = 65535.0  # MaxRGB of the Q16 GraphicsMagick/ImageMagick build ROS links


class MapFileError(ValueError):
    """A map YAML or its image cannot be read or does not describe a map."""


@dataclass(frozen=True)
class MapData:
    """
    The fields of the nav_msgs/OccupancyGrid that map_server publishes for a map file.

    ``data`` is the flat row-major int8 array of ``OccupancyGrid.data``: row 0 (the first
    ``width`` values) is the bottom row of the picture, at ``origin_y``.
    """

    data: np.ndarray
    width: int
    height: int
    resolution: float
    origin_x: float
    origin_y: float
    origin_yaw: float = 0.0
    frame_id: str = 'map'
    image_path: str = ''
    mode: str = 'trinary'

    @property
    def array(self) -> np.ndarray:
        """Return ``data`` as a (height, width) view, row 0 at the origin."""
        return self.data.reshape(self.height, self.width)


def _number(doc: dict[str, Any], key: str, path: Path) -> float:
    """Read a required float tag as yaml-cpp's ``as<double>`` would accept it."""
    if key not in doc:
        raise MapFileError(f'{path}: missing required tag {key!r}')
    value = doc[key]
    if isinstance(value, bool):
        raise MapFileError(f'{path}: tag {key!r} must be a number, not {value!r}')
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise MapFileError(f'{path}: tag {key!r} must be a number, not {value!r}') from None
    if not math.isfinite(number):
        raise MapFileError(f'{path}: tag {key!r} must be finite, not {value!r}')
    return number


def _negate(doc: dict[str, Any], path: Path) -> bool:
    """Read ``negate``: an integer (non-zero = true) or a boolean, as map_server does."""
    if 'negate' not in doc:
        raise MapFileError(f"{path}: missing required tag 'negate'")
    value = doc['negate']
    if isinstance(value, str) and value.strip().lstrip('+-').isdigit():
        value = int(value)
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        return value != 0
    raise MapFileError(f"{path}: tag 'negate' must be 0/1 or true/false, not {value!r}")


@dataclass(frozen=True)
class _Params:
    image: Path
    resolution: float
    origin: tuple[float, float, float]
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str


def _read_yaml(path: Path) -> _Params:
    """Parse and check the map YAML (``loadMapYaml``)."""
    try:
        text = path.read_text(encoding='utf-8')
    except UnicodeDecodeError as exc:
        raise MapFileError(f'cannot read map file {path}: not a text YAML file (byte '
                           f'0x{exc.object[exc.start]:02x} at offset {exc.start} is not '
                           'UTF-8)') from None
    except OSError as exc:
        raise MapFileError(f'cannot read map file {path}: {exc.strerror or exc}') from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        where = getattr(exc, 'problem_mark', None)
        pos = f' at line {where.line + 1}' if where is not None else ''
        raise MapFileError(f'{path}: malformed YAML{pos}') from None
    if not isinstance(doc, dict):
        raise MapFileError(f'{path}: not a map YAML (expected a mapping of tags)')

    image = doc.get('image')
    if not isinstance(image, str) or not image:
        raise MapFileError(f"{path}: tag 'image' missing or empty")
    image_path = Path(image)  # relative to the YAML's directory; '~' is not expanded here
    if not image_path.is_absolute():
        image_path = Path(os.path.abspath(path.parent / image_path))

    resolution = _number(doc, 'resolution', path)
    if resolution <= 0.0:
        raise MapFileError(f'{path}: resolution must be > 0, not {resolution}')

    origin = doc.get('origin')
    if not isinstance(origin, (list, tuple)) or len(origin) != 3:
        raise MapFileError(f"{path}: tag 'origin' must be a list of 3 numbers [x, y, yaw]")
    origin_values = tuple(_number({'origin': v}, 'origin', path) for v in origin)

    free = _number(doc, 'free_thresh', path)
    occupied = _number(doc, 'occupied_thresh', path)
    mode = doc.get('mode', 'trinary')
    if not isinstance(mode, str) or mode.lower() not in MODES:
        raise MapFileError(f'{path}: mode must be one of {", ".join(MODES)}, not {mode!r}')
    mode = mode.lower()
    if mode == 'scale' and occupied <= free:
        raise MapFileError(f'{path}: scale mode needs free_thresh < occupied_thresh, got '
                           f'{free} and {occupied}')
    return _Params(image_path, resolution, origin_values, _negate(doc, path), occupied, free,
                   mode)


#: Pixels converted at a time (whole rows, at least one): the float64 quanta of a strip
#: and their temporaries (about 50 bytes a pixel) stay near 10 MB, where those of a whole
#: 4000 x 4000 image took 0.8 GB.  Every pixel is converted on its own, so strips change
#: no value.
STRIP_PIXELS = 1 << 18


def _read_cells(yaml_path: Path, params: _Params) -> np.ndarray:
    """
    Decode the image and convert it into OccupancyGrid values, (height, width).

    Pixels are read as Q16 quanta (colour and, when the image has one (``img.matte()``),
    alpha) strip by strip (:data:`STRIP_PIXELS`), each strip through :func:`_convert` and
    written rows flipped: row 0 of the grid is the bottom row of the picture. Every error
    names the YAML and the image path it resolved to: a relative ``image`` tag is the usual
    cause, and the resolved path shows where it was looked for.
    """
    image_path = params.image
    where = f'{yaml_path}: image {image_path}'
    if image_path.is_dir():
        raise MapFileError(f'{where} is a directory, not an image')
    try:
        with Image.open(image_path) as img:
            img.load()
            width, height = img.size
            if width == 0 or height == 0:
                raise MapFileError(f'{where}: empty image')
            if img.mode == 'F':
                raise MapFileError(f'{where}: floating-point images are not maps')
            cells = np.empty((height, width), dtype=np.int8)
            rows = max(1, STRIP_PIXELS // width)
            for top in range(0, height, rows):
                bottom = min(top + rows, height)
                colour, alpha = _channels(img.crop((0, top, width, bottom)), where)
                cells[height - bottom:height - top] = _convert(params, colour, alpha)[::-1]
    except MapFileError:
        raise
    except FileNotFoundError:
        raise MapFileError(f'{where}: image file not found') from None
    except UnidentifiedImageError:
        raise MapFileError(f'{where}: cannot read image: not a picture format Pillow '
                           'reads (PGM, PNG, ...)') from None
    except OSError as exc:
        raise MapFileError(f'{where}: cannot read image: {exc.strerror or exc}') from None
    except (ValueError, SyntaxError) as exc:
        raise MapFileError(f'{where}: cannot read image: malformed picture ({exc})') from None
    return cells


def _channels(img: Image.Image, where: str) -> tuple[np.ndarray, np.ndarray | None]:
    """Return the Q16 quanta of (a strip of) an image: colour (h, w, 3), alpha or None."""
    mode = img.mode
    has_alpha = mode in ('RGBA', 'LA', 'PA', 'La', 'RGBa') or 'transparency' in img.info
    if mode.startswith('I;16') or mode == 'I':
        # 16-bit grey (PGM maxval > 255, 16-bit PNG): already on the Q16 scale.
        grey = np.asarray(img, dtype=np.float64)
        if mode == 'I' and grey.size and grey.max() > _QUANTUM_MAX:
            raise MapFileError(f'{where}: values exceed 16 bits')
        return np.repeat(grey[..., None], 3, axis=2), None
    target = 'RGBA' if has_alpha else 'RGB'
    pixels = np.asarray(img.convert(target), dtype=np.float64) * 257.0
    return pixels[..., :3], (pixels[..., 3] if has_alpha else None)


def _convert(params: _Params, colour: np.ndarray, alpha: np.ndarray | None) -> np.ndarray:
    """Turn quanta into OccupancyGrid values, rows still top-down (``loadMapFromFile``)."""
    if params.mode == 'trinary' and alpha is not None:
        total = colour[..., 0] + colour[..., 1] + colour[..., 2] + alpha
        shade = (total / 4.0) / _QUANTUM_MAX
    else:
        total = colour[..., 0] + colour[..., 1] + colour[..., 2]
        shade = (total / 3.0) / _QUANTUM_MAX
    occ = shade if params.negate else 1.0 - shade

    if params.mode == 'raw':
        percent = np.floor(shade * 255.0 + 0.5)  # std::round, values are >= 0
        inside = (percent >= FREE) & (percent <= OCCUPIED)
        return np.where(inside, percent, UNKNOWN).astype(np.int8)

    cells = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if params.mode == 'scale':
        span = params.occupied_thresh - params.free_thresh
        scaled = np.rint((occ - params.free_thresh) / span * 100.0)
        cells[:] = np.clip(scaled, -128, 127).astype(np.int8)
    cells[occ < params.free_thresh] = FREE
    cells[params.occupied_thresh < occ] = OCCUPIED
    if params.mode == 'scale' and alpha is not None:
        cells[alpha != _QUANTUM_MAX] = UNKNOWN
    return cells


def load_map(yaml_path: str | os.PathLike[str]) -> MapData:
    """
    Load a map_server YAML and its image; return what map_server would publish.

    Raises MapFileError when the YAML or the image is missing, unreadable or malformed.
    """
    text = os.fspath(yaml_path)
    if not text:
        raise MapFileError('map file name is empty')
    path = Path(os.path.expanduser(text)) if text.startswith('~/') else Path(text)
    if path.is_dir():
        raise MapFileError(f'{path} is a directory, not a map YAML')
    params = _read_yaml(path)
    cells = _read_cells(path, params)
    height, width = cells.shape
    data = cells.reshape(-1)
    data.setflags(write=False)
    return MapData(data=data, width=int(width), height=int(height),
                   resolution=params.resolution, origin_x=params.origin[0],
                   origin_y=params.origin[1], origin_yaw=params.origin[2],
                   image_path=str(params.image), mode=params.mode)


def load_grid(yaml_path: str | os.PathLike[str], **grid_options: Any) -> Grid:
    """
    Load a map file straight into a :class:`igwo_planner.grid.Grid`.

    ``grid_options`` go to ``Grid.from_occupancy_grid`` (``occupied_threshold``,
    ``unknown_is_occupied``, ``inflation_radius``). Raises MapFileError for the file and
    ``grid.InvalidMapError`` (also a ValueError) for a map the grid refuses.
    """
    from igwo_planner.grid import Grid as _Grid  # late: map loading works without grid.py

    m = load_map(yaml_path)
    return _Grid.from_occupancy_grid(m.data, m.width, m.height, m.resolution, m.origin_x,
                                     m.origin_y, m.origin_yaw, **grid_options)
