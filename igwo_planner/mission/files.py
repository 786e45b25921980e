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
Mission files of the ground-station world: QGC WPL 110 text and QGroundControl ``.plan``.

Both formats carry latitude/longitude as float degrees, so they use the float frames
(0, 3, 10) where MISSION_ITEM_INT uses the int ones (5, 6, 11); reading maps them back and
re-encodes degrees x 1e7 by rounding, which restores the int32 exactly.

WPL is read with pymavlink's ``mavwp.MAVWPLoader``. It is written in the same layout, but
not with ``MAVWPLoader.save``: that prints every number with ``%f`` (6 decimals, about
11 cm of latitude and float32 parameters cut short), so a file it writes does not read back
as the same items. Here latitude/longitude get 8 decimals and floats 9 significant digits
(exact for float32).

In a ``.plan`` file, ArduPilot's seq 0 (home) is not an item: QGroundControl keeps it in
``plannedHomePosition`` and marks the file ``firmwareType`` 3. Such a file reads back with
the home placeholder at seq 0 again; a PX4/generic one starts at seq 0 with its first item.
NaN parameters are JSON ``null``, as QGroundControl writes them.

A ``.plan`` holds a mission, a geofence and rally points; a tool writes one of them. Writing
into an existing ``.plan`` replaces only the sections given and keeps the others, and a file
in the way that is not a ``.plan`` is refused untouched: nothing the user wrote is lost.
The new file replaces the old one in one rename, so a failed write leaves it as it was.
"""

from collections.abc import Sequence
import json
import math
import os
from pathlib import Path
import tempfile
from typing import Any

from igwo_planner.mission.fence_items import FencePolygon
from igwo_planner.mission.items import (
    FLOAT_TO_INT_FRAME, GLOBAL_INT_FRAMES, INT_TO_FLOAT_FRAME, MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL_INT, MissionItem, renumber)

os.environ.setdefault('MAVLINK20', '1')
# MAVLINK20 must be set before pymavlink loads (mavwp builds MAVLink 2 messages then).
from pymavlink import mavwp  # noqa: E402, RUF100 (flake8 only: after the MAVLINK20 line)

MAV_AUTOPILOT_GENERIC = 0
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_QUADROTOR = 2
_FIRMWARE = {'generic': MAV_AUTOPILOT_GENERIC, 'ardupilot': MAV_AUTOPILOT_ARDUPILOTMEGA,
             'px4': MAV_AUTOPILOT_PX4}
FORMATS = ('wpl', 'plan')


class MissionFileError(ValueError):
    """A mission file cannot be read or written (the message names the file and the cause)."""


def guess_format(path: str | Path) -> str | None:
    """Return 'plan' for ``*.plan``, 'wpl' for ``*.waypoints``/``*.wpl``/``*.txt``, else None."""
    suffix = Path(path).suffix.lower()
    if suffix == '.plan':
        return 'plan'
    if suffix in ('.waypoints', '.wpl', '.txt', '.mission'):
        return 'wpl'
    return None


def _to_file_xy(item: MissionItem) -> tuple[int, float, float]:
    """Return (file frame, x, y) with degrees for the global frames."""
    if item.frame in GLOBAL_INT_FRAMES:
        return INT_TO_FLOAT_FRAME[item.frame], item.x / 1e7, item.y / 1e7
    return item.frame, float(item.x), float(item.y)


def _from_file_xy(frame: int, x: float, y: float) -> tuple[int, int, int]:
    """Inverse of :func:`_to_file_xy`."""
    if frame in FLOAT_TO_INT_FRAME:
        return FLOAT_TO_INT_FRAME[frame], round(x * 1e7), round(y * 1e7)
    if frame in GLOBAL_INT_FRAMES:  # a file that already uses the int frames (and degrees)
        return frame, round(x * 1e7), round(y * 1e7)
    if not (math.isfinite(x) and math.isfinite(y)):
        return frame, 0, 0
    return frame, round(x), round(y)


def _num(value: float) -> str:
    return 'nan' if math.isnan(value) else format(value, '.9g')


def _replace_file(path: str | Path, text: str) -> None:
    """Write `text` to a temporary file beside `path`, then rename it over `path`."""
    target = Path(path)
    try:
        handle, temporary = tempfile.mkstemp(dir=target.resolve().parent,
                                             prefix=f'.{target.name}.', suffix='.tmp')
        try:
            with os.fdopen(handle, 'w', encoding='utf-8') as stream:
                stream.write(text)
            if target.exists():
                os.chmod(temporary, target.stat().st_mode & 0o7777)
            else:
                os.chmod(temporary, 0o666 & ~_UMASK)
            os.replace(temporary, target)
        except BaseException:
            os.unlink(temporary)
            raise
    except OSError as exc:
        raise MissionFileError(f'cannot write {path}: {exc.strerror or exc}') from None


def _read_umask() -> int:
    mask = os.umask(0)  # the only way to read it; done once, at import
    os.umask(mask)
    return mask


_UMASK = _read_umask()


def write_wpl(items: Sequence[MissionItem], path: str | Path) -> None:
    """Write items as a QGC WPL 110 file (tab-separated, one item per line)."""
    lines = ['QGC WPL 110']
    for item in items:
        frame, x, y = _to_file_xy(item)
        lines.append('\t'.join([
            str(item.seq), str(item.current), str(frame), str(item.command),
            _num(item.param1), _num(item.param2), _num(item.param3), _num(item.param4),
            f'{x:.8f}', f'{y:.8f}', _num(item.z), str(item.autocontinue)]))
    _replace_file(path, '\n'.join(lines) + '\n')


def read_wpl(path: str | Path) -> list[MissionItem]:
    """Read a QGC WPL 110 file with pymavlink's ``MAVWPLoader`` (seq = order in the file)."""
    loader = mavwp.MAVWPLoader()
    try:
        loader.load(str(path))
    except OSError as exc:
        raise MissionFileError(f'cannot read {path}: {exc.strerror or exc}') from None
    except UnicodeDecodeError:
        raise MissionFileError(f'{path}: not a QGC WPL 110 file (not UTF-8 text)') from None
    except (mavwp.MAVWPError, ValueError, IndexError) as exc:
        message = getattr(exc, 'message', None) or str(exc)
        raise MissionFileError(f'{path}: not a QGC WPL 110 file ({message})') from None
    items = []
    for w in loader.wpoints:
        frame, x, y = _from_file_xy(int(w.frame), float(w.x), float(w.y))
        items.append(MissionItem(
            seq=int(w.seq), command=int(w.command), frame=frame, param1=w.param1,
            param2=w.param2, param3=w.param3, param4=w.param4, x=x, y=y, z=w.z,
            current=int(w.current), autocontinue=int(w.autocontinue)))
    return items


def _json_float(value: float) -> float | None:
    return None if math.isnan(value) else value


def write_plan(items: Sequence[MissionItem] | None, path: str | Path, autopilot: str = 'px4',
               home: tuple[float, float, float] | None = None,
               fence: Sequence[FencePolygon] | None = None) -> None:
    """
    Write a QGroundControl ``.plan`` (JSON, mission version 2, simple items).

    ``items`` fill the ``mission`` section, ``fence`` the ``geoFence`` one (polygons of
    [lat, lon] degrees, as QGroundControl writes them; :func:`read_plan_fence` reads them
    back exactly). A section given as None is kept from an existing ``.plan`` at `path`
    (empty in a new file); a file there that is not a ``.plan`` is a MissionFileError and
    stays as it was.

    ``home`` (lat, lon, alt) is ``plannedHomePosition``; by default the ArduPilot seq 0 item,
    else the existing file's, else the first item that has a position. For 'ardupilot'
    seq 0 is not written as an item.
    """
    document = _existing_plan(path)
    mission = document.get('mission') if isinstance(document.get('mission'), dict) else {}
    if items is not None:
        mission = _mission_section(list(items), autopilot, home, mission)
    elif home is not None:
        mission = {**_mission_section([], autopilot, home, {}), **mission,
                   'plannedHomePosition': [float(v) for v in home]}
    elif not mission:
        mission = _mission_section([], autopilot, None, {})
    document.update({'fileType': 'Plan', 'groundStation': 'igwo_planner', 'mission': mission,
                     'version': 1})
    if fence is not None:
        document['geoFence'] = {'circles': [], 'polygons': [
            {'inclusion': polygon.inclusion, 'version': 1,
             'polygon': [[lat / 1e7, lon / 1e7] for lat, lon in polygon.vertices]}
            for polygon in fence], 'version': 2}
    document.setdefault('geoFence', {'circles': [], 'polygons': [], 'version': 2})
    document.setdefault('rallyPoints', {'points': [], 'version': 2})
    _replace_file(path, json.dumps(document, indent=4) + '\n')


def check_plan_target(path: str | Path) -> None:
    """Raise MissionFileError if `path` holds a file that is not a ``.plan`` (kept as it is)."""
    _existing_plan(path)


def _existing_plan(path: str | Path) -> dict:
    """Return the document of the ``.plan`` at `path` ({} if there is no file)."""
    if not Path(path).exists():
        return {}
    try:
        return _read_plan_document(path)
    except MissionFileError as exc:
        raise MissionFileError(f'{exc}; {path} exists and is not a .plan, so it is not '
                               'overwritten (remove it or write elsewhere)') from None


def _mission_section(items: list[MissionItem], autopilot: str,
                     home: tuple[float, float, float] | None, existing: dict) -> dict:
    ardupilot = autopilot == 'ardupilot'
    if ardupilot and items:
        first = items[0]
        if home is None:
            home = (first.x / 1e7, first.y / 1e7, first.z)
        items = items[1:]
    if home is None:
        home = _plan_home(existing)
    if home is None:
        located = [item for item in items if item.frame in GLOBAL_INT_FRAMES]
        home = ((located[0].x / 1e7, located[0].y / 1e7, 0.0) if located else (0.0, 0.0, 0.0))
    plan_items = []
    for number, item in enumerate(items, start=1):
        frame, x, y = _to_file_xy(item)
        entry = {
            'autoContinue': bool(item.autocontinue),
            'command': item.command,
            'doJumpId': number,
            'frame': frame,
            'params': [_json_float(item.param1), _json_float(item.param2),
                       _json_float(item.param3), _json_float(item.param4),
                       x, y, _json_float(item.z)],
            'type': 'SimpleItem',
        }
        if frame == 3:
            entry.update({'AMSLAltAboveTerrain': None, 'Altitude': _json_float(item.z),
                          'AltitudeMode': 1})
        plan_items.append(entry)
    return {
        'cruiseSpeed': 15,
        'firmwareType': _FIRMWARE.get(autopilot, MAV_AUTOPILOT_GENERIC),
        'globalPlanAltitudeMode': 1,
        'hoverSpeed': 5,
        'items': plan_items,
        'plannedHomePosition': [float(home[0]), float(home[1]), float(home[2])],
        'vehicleType': MAV_TYPE_QUADROTOR,
        'version': 2,
    }


def _plan_home(mission: dict) -> tuple[float, float, float] | None:
    home = mission.get('plannedHomePosition') if isinstance(mission, dict) else None
    if not isinstance(home, list) or len(home) < 3 or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in home[:3]):
        return None
    return float(home[0]), float(home[1]), float(home[2])


def read_plan_home(path: str | Path) -> tuple[float, float, float] | None:
    """Return a ``.plan``'s plannedHomePosition (lat, lon, alt); None for a WPL file."""
    try:
        with open(path, 'rb') as handle:
            if handle.read(16).lstrip().startswith(b'QGC WPL'):
                return None
    except OSError as exc:
        raise MissionFileError(f'cannot read {path}: {exc.strerror or exc}') from None
    return _plan_home(_read_plan_document(path).get('mission', {}))


def _plan_float(value: object, what: str) -> float:
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MissionFileError(f'{what} is not a number: {value!r}')
    return float(value)


def read_json(path: str | Path) -> Any:
    """Return the JSON document of a file; MissionFileError if unreadable or not JSON."""
    try:
        return json.loads(Path(path).read_text(encoding='utf-8'))
    except OSError as exc:
        raise MissionFileError(f'cannot read {path}: {exc.strerror or exc}') from None
    except UnicodeDecodeError:
        raise MissionFileError(f'{path}: not JSON (not UTF-8 text)') from None
    except json.JSONDecodeError as exc:
        raise MissionFileError(f'{path}: not JSON ({exc.msg} at line {exc.lineno} column '
                               f'{exc.colno})') from None


def _malformed(exc: Exception) -> str:
    """Say what a KeyError/TypeError/ValueError from reading a JSON document means."""
    if isinstance(exc, KeyError):
        return f'no {exc.args[0]!r} entry'
    return 'an entry has the wrong type or shape'


def _read_plan_document(path: str | Path) -> dict:
    document = read_json(path)
    if not isinstance(document, dict) or document.get('fileType') != 'Plan':
        raise MissionFileError(f'{path}: fileType is not "Plan"')
    return document


def read_plan_fence(path: str | Path) -> list[FencePolygon]:
    """Read the polygons of a ``.plan``'s ``geoFence`` section (degrees re-encoded x 1e7)."""
    document = _read_plan_document(path)
    try:
        out = []
        for number, entry in enumerate(document.get('geoFence', {}).get('polygons', []), 1):
            vertices = tuple((round(_plan_float(lat, f'{path}: fence polygon {number}') * 1e7),
                              round(_plan_float(lon, f'{path}: fence polygon {number}') * 1e7))
                             for lat, lon in entry['polygon'])
            if len(vertices) < 3:
                raise MissionFileError(f'{path}: fence polygon {number} has '
                                       f'{len(vertices)} vertices, fewer than 3')
            out.append(FencePolygon(bool(entry.get('inclusion', True)), vertices))
    except MissionFileError:
        raise
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise MissionFileError(f'{path}: malformed geoFence ({_malformed(exc)})') from None
    return out


def read_plan(path: str | Path) -> tuple[list[MissionItem], str]:
    """
    Read a QGroundControl ``.plan``; return (items, autopilot) with seq renumbered from 0.

    Only ``SimpleItem`` entries are supported (a survey or other ``ComplexItem`` must be
    converted to simple items in QGroundControl first). The autopilot is 'ardupilot' for
    ``firmwareType`` 3, 'px4' for 12, else 'generic'.
    """
    document = _read_plan_document(path)
    try:
        mission = document['mission']
        firmware = mission.get('firmwareType', MAV_AUTOPILOT_GENERIC)
        autopilot = {MAV_AUTOPILOT_ARDUPILOTMEGA: 'ardupilot',
                     MAV_AUTOPILOT_PX4: 'px4'}.get(firmware, 'generic')
        items: list[MissionItem] = []
        if autopilot == 'ardupilot':
            home = mission.get('plannedHomePosition') or [0.0, 0.0, 0.0]
            lat, lon, alt = (_plan_float(v, f'{path}: plannedHomePosition') for v in home[:3])
            items.append(MissionItem(seq=0, command=MAV_CMD_NAV_WAYPOINT,
                                     frame=MAV_FRAME_GLOBAL_INT, x=round(lat * 1e7),
                                     y=round(lon * 1e7), z=alt))
        for number, entry in enumerate(mission['items'], start=1):
            kind = entry.get('type')
            if kind != 'SimpleItem':
                raise MissionFileError(
                    f'{path}: item {number} is a {kind!r}; only SimpleItem is supported')
            params = [_plan_float(v, f'{path}: item {number} params') for v in entry['params']]
            if len(params) != 7:
                raise MissionFileError(f'{path}: item {number} has {len(params)} params, not 7')
            frame, x, y = _from_file_xy(int(entry['frame']), params[4], params[5])
            items.append(MissionItem(
                seq=0, command=int(entry['command']), frame=frame, param1=params[0],
                param2=params[1], param3=params[2], param4=params[3], x=x, y=y, z=params[6],
                autocontinue=int(bool(entry.get('autoContinue', True)))))
    except MissionFileError:
        raise
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise MissionFileError(f'{path}: malformed .plan ({_malformed(exc)})') from None
    return renumber(items), autopilot


def write_mission(items: Sequence[MissionItem], path: str | Path, fmt: str | None = None,
                  autopilot: str = 'px4', home: tuple[float, float, float] | None = None) -> str:
    """
    Write in ``fmt`` ('wpl' or 'plan', default from the extension); return the format.

    ``home`` is a ``.plan``'s plannedHomePosition (see :func:`write_plan`; an existing
    ``.plan`` keeps its fence and rally points).
    """
    fmt = fmt or guess_format(path)
    if fmt == 'wpl':
        write_wpl(items, path)
    elif fmt == 'plan':
        write_plan(items, path, autopilot=autopilot, home=home)
    else:
        raise MissionFileError(
            f'cannot tell the format of {path}: use .plan or .waypoints, or give wpl|plan')
    return fmt


def read_mission(path: str | Path, fmt: str | None = None) -> tuple[list[MissionItem], str | None]:
    """
    Read a WPL or ``.plan`` file; return (items, autopilot or None if the file has none).

    Without ``fmt`` the format is taken from the content (``QGC WPL`` first line or JSON).
    """
    if fmt is None:
        try:
            with open(path, 'rb') as handle:
                head = handle.read(16).lstrip()
        except OSError as exc:
            raise MissionFileError(f'cannot read {path}: {exc.strerror or exc}') from None
        fmt = 'wpl' if head.startswith(b'QGC WPL') else 'plan' if head.startswith(b'{') else (
            guess_format(path))
    if fmt == 'wpl':
        return read_wpl(path), None
    if fmt == 'plan':
        return read_plan(path)
    raise MissionFileError(f'{path}: neither a QGC WPL 110 file nor a .plan')
