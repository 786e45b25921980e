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
The mission front door: a path or a mission file in, a verified upload out (no rclpy).

What ``igwo-mission upload``, the ``mission_bridge`` node and the benches do to put a
mission on a vehicle, in one place, so that they cannot drift apart:

- :func:`load`: a file becomes items. A QGroundControl ``.plan`` or QGC WPL 110 file is
  uploaded as it is; an ``igwo-plan --json`` output (or a bare ``[[x, y], ...]`` list) is
  a map-frame path, converted with a :class:`~igwo_planner.mission.items.MissionConfig`.
- :func:`upload_path`: a map-frame path (e.g. a ``nav_msgs/Path``'s points) is converted
  and uploaded.
- :func:`upload`: items are uploaded, read back and compared (``verify``), on an open
  :class:`~igwo_planner.mission.link.VehicleLink` (the bridge keeps one per vehicle) or
  on a fresh connection for a LinkConfig (the CLI: open it, wait for the vehicle's
  HEARTBEAT, upload, close).

Every failure is a :class:`~igwo_planner.mission.link.MissionError` (the vehicle did not
take it) or a ValueError (bad input, refused before anything is sent), with a one-line
message.

    from igwo_planner.mission.items import GeoOrigin, MissionConfig
    from igwo_planner.mission.protocol import LinkConfig
    from igwo_planner.mission.upload import upload_path
    result = upload_path([[0, 0], [10, 5]], MissionConfig(GeoOrigin(47.3977, 8.5456, 488)),
                         LinkConfig('udpout:127.0.0.1:14540'))
    print(result.message)  # 'mission of 2 items accepted and read back identical in ...'
"""

from collections.abc import Callable, Sequence
from pathlib import Path

from igwo_planner.mission.fence_items import FencePolygon, polygon_items
from igwo_planner.mission.files import MissionFileError, read_json, read_mission
from igwo_planner.mission.items import (
    MAV_MISSION_TYPE_FENCE, MAV_MISSION_TYPE_MISSION, MissionConfig, MissionConfigError,
    MissionItem, path_to_items)
from igwo_planner.mission.link import opened
from igwo_planner.mission.protocol import (
    LinkConfig, MissionClient, MissionRejectedError, UploadResult, VehicleLink)
import numpy as np

Progress = Callable[[str, int, int], None]
MAV_MISSION_NO_SPACE = 4  # MAV_MISSION_RESULT: the vehicle cannot store that many items


class OriginRequiredError(MissionConfigError):
    """A map-frame path was given without the geodetic origin that places it on Earth."""


def read_path_file(path: str | Path) -> np.ndarray:
    """
    Read the (k, 2) path of an ``igwo-plan --json`` file (or a bare [[x, y], ...] list).

    Raises MissionFileError for an unreadable file, one that is not JSON, an infeasible
    plan (with its reason) and a missing or non-finite path.
    """
    data = read_json(path)
    if isinstance(data, dict):
        if data.get('feasible') is False:
            reason = data.get('reason') or 'no reason given'
            raise MissionFileError(f'{path}: the plan has no feasible path ({reason})')
        data = data.get('path')
    try:
        points = np.asarray(data, dtype=float)
    except (TypeError, ValueError):
        points = np.zeros((0,))
    if points.ndim != 2 or points.shape[1] < 2 or len(points) == 0:
        raise MissionFileError(f'{path}: no path: expected "path": [[x, y], ...]')
    if not np.all(np.isfinite(points[:, :2])):
        raise MissionFileError(f'{path}: the path has NaN or infinite coordinates')
    return points[:, :2]


def is_mission_file(path: str | Path) -> bool:
    """
    Return whether ``path`` is a mission file (``.plan`` or QGC WPL), not a planned path.

    Told by the content, not the name: a ``.plan`` is JSON with a "fileType" near its
    start, a WPL file starts with ``QGC WPL``. Raises MissionFileError if it is unreadable.
    """
    try:
        with open(path, 'rb') as handle:
            head = handle.read(4096)
    except OSError as exc:
        raise MissionFileError(f'cannot read {path}: {exc.strerror or exc}') from None
    if head.startswith(b'QGC WPL'):
        return True
    text = head.decode('utf-8', errors='replace')
    return text.lstrip().startswith('{') and '"fileType"' in text


def load(path: str | Path, mission: MissionConfig | None = None,
         autopilot: str | None = None) -> tuple[list[MissionItem], str]:
    """
    Return (items, autopilot) of a mission file, or of a path file converted with `mission`.

    A mission file's autopilot is `autopilot` if given, else the file's, else 'px4'; a
    path's is ``mission.autopilot``. Raises MissionFileError for a bad file,
    OriginRequiredError for a path without `mission` (it holds the geodetic origin).
    """
    if not Path(path).exists():
        raise MissionFileError(f'{path}: no such file')
    if is_mission_file(path):
        items, file_autopilot = read_mission(path)
        return items, autopilot or file_autopilot or 'px4'
    points = read_path_file(path)
    if mission is None:
        raise OriginRequiredError(f'{path} is a map-frame path: the geodetic origin of the '
                                  'map is required to convert it')
    return path_to_items(points, mission), mission.autopilot


def upload(items: Sequence[MissionItem], link: LinkConfig | VehicleLink, *,
           autopilot: str = 'px4',
           verify: bool = True, progress: Progress | None = None,
           cancel: Callable[[], bool] | None = None,
           mission_type: int = MAV_MISSION_TYPE_MISSION) -> UploadResult:
    """
    Upload `items` and, with `verify`, read them back identical.

    On an open link (the bridge's), or on a fresh connection for a LinkConfig; waits for
    the vehicle's HEARTBEAT first (``heartbeat_timeout``). `autopilot`
    says how the read-back is compared, `progress(stage, done, total)` reports the
    stages 'upload' and 'verify', `cancel` returning True aborts (the vehicle is told),
    `mission_type` uploads a fence or rally points instead. Raises MissionError when the
    vehicle does not take the items, ValueError for bad input.
    """
    with opened(link, cancel) as vehicle:
        return MissionClient(vehicle, cancel=cancel).upload(
            items, verify=verify, autopilot=autopilot, progress=progress,
            mission_type=mission_type)


def upload_path(path_xy: Sequence[Sequence[float]] | np.ndarray, mission: MissionConfig,
                link: LinkConfig | VehicleLink, *, verify: bool = True,
                progress: Progress | None = None,
                cancel: Callable[[], bool] | None = None) -> UploadResult:
    """Convert a map-frame path with `mission` and :func:`upload` it (same errors)."""
    return upload(path_to_items(path_xy, mission), link, autopilot=mission.autopilot,
                  verify=verify, progress=progress, cancel=cancel)


def upload_fence(polygons: Sequence[FencePolygon], link: LinkConfig | VehicleLink, *,
                 verify: bool = True,
                 progress: Progress | None = None,
                 cancel: Callable[[], bool] | None = None) -> UploadResult:
    """
    :func:`upload` fence polygons as ``MAV_MISSION_TYPE_FENCE`` (the mission is untouched).

    A vehicle without room for them (MAV_MISSION_NO_SPACE) is a MissionRejectedError that
    says how many vertices were refused and what to do.
    """
    items = polygon_items(polygons)
    try:
        return upload(items, link, verify=verify, progress=progress, cancel=cancel,
                      mission_type=MAV_MISSION_TYPE_FENCE)
    except MissionRejectedError as exc:
        if exc.result != MAV_MISSION_NO_SPACE:
            raise
        raise MissionRejectedError(
            f'the vehicle has no room for a fence of {len(items)} vertices '
            f'({exc.result_name}): build it with a fence vertex budget the autopilot stores '
            f'(PX4 64, ArduPilot 70)', exc.result, exc.result_name) from None
