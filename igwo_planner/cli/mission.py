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
``igwo-mission``: upload, download, clear and export MAVLink missions from the command line.

    igwo-mission upload --connection udpout:127.0.0.1:14540 --path plan.json
        --origin 47.3977 8.5456 488 --altitude 15 --takeoff --rtl
    igwo-mission download --connection udpin:0.0.0.0:14550 --out mission.plan
    igwo-mission clear --connection tcp:127.0.0.1:5760
    igwo-mission export --path plan.json --origin 47.3977 8.5456 488 --format wpl
        --out mission.waypoints
    igwo-mission fence --map maps/depot.yaml --origin 47.3977 8.5456 488 --inflation 0.2
        --start 2 2 --max-vertices 2000 (--connection udpout:127.0.0.1:14540 | --out f.plan)
    igwo-mission fence --map maps/tb3_sandbox.yaml --origin-from home_position
        --inclusion extent --max-vertices 200 --connection udpout:127.0.0.1:14540

``fence`` and ``upload`` take ``--origin-from gps_global_origin|home_position``: ask the
vehicle for the map origin instead of ``--origin`` (no answer: exit 1, never a default).

``--path`` is an ``igwo-plan --json`` output (its ``path``, map-frame metres, converted with
``--origin`` and the mission options) or a mission file (QGC WPL 110 or ``.plan``, uploaded
as it is; the path-conversion options are refused for it rather than ignored). Exit codes:
0 success, 1 the operation failed (no heartbeat, timeout, NACK, read-back differs), 2 bad
input, 130 interrupted. Errors are one line on stderr; with ``--json`` stdout is one JSON
object whatever the outcome; upload and download progress is a tqdm bar on stderr
(``--quiet`` hides it). A ``.plan`` written over an existing one keeps the sections the
command does not write (the fence of a mission export, the mission of a fence).

The upload is :mod:`igwo_planner.mission.upload`'s, which does the same from Python.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
import re
import sys
import time
from typing import Any

from igwo_planner import mapfile
from igwo_planner.cli.arguments import (
    add_grid_options, BadInputError, connection_url, emit, EXIT_OK, finite, input_file, int_in,
    non_negative, non_negative_int, output_file, Parser, positive, positive_int, run_command)
from igwo_planner.fence import (
    build_fence, DEFAULT_INCLUSION, DEFAULT_MAX_VERTICES, Fence, FenceError, INCLUSIONS,
    largest_free_point)
from igwo_planner.grid import InvalidMapError
from igwo_planner.mission.fence_items import fence_to_polygons, FencePolygon
from igwo_planner.mission.files import (
    check_plan_target, FORMATS, guess_format, MissionFileError, read_plan_home, write_mission,
    write_plan)
from igwo_planner.mission.items import (
    AUTOPILOTS, GeoOrigin, MISSION_TYPE_NAMES, MissionConfig, MissionConfigError, MissionItem)
from igwo_planner.mission.origin import fetch_origin, VEHICLE_SOURCES
from igwo_planner.mission.protocol import (
    LinkConfig, MissionClient, MissionError, parse_signing_key, UploadResult, VehicleLink)
from igwo_planner.mission.upload import (
    is_mission_file, load, OriginRequiredError, upload, upload_fence)

PROG = 'igwo-mission'
SERIAL_BAUD = 57600
#: The path-to-mission options and their defaults; None in the parser tells "not given",
#: so that one given for a mission file (which is sent as it is) is refused, not ignored.
MISSION_DEFAULTS = {'altitude': 10.0, 'acceptance_radius': 1.0, 'hold': 0.0,
                    'simplify_tolerance': 0.01}
_MISSION_FLAGS = ('origin', 'altitude', 'acceptance_radius', 'hold', 'takeoff',
                  'takeoff_altitude', 'rtl', 'land', 'no_simplify', 'simplify_tolerance')


def _key(text: str) -> str:
    try:
        parse_signing_key(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def _add_link_options(p: argparse.ArgumentParser, required: bool = True) -> None:
    g = p.add_argument_group('link')
    g.add_argument('--connection', required=required, metavar='URL', type=connection_url,
                   help="pymavlink connection: 'udpin:HOST:PORT' (listen), "
                        "'udpout:HOST:PORT' (send to), 'tcp:HOST:PORT', or a serial device "
                        'such as /dev/ttyUSB0 (with --baud); a string that does not parse is '
                        'bad input (exit 2), a vehicle that does not answer a failure (1)')
    g.add_argument('--baud', type=positive_int, default=None,
                   help=f'serial baud rate (default {SERIAL_BAUD}; only for a serial device)')
    g.add_argument('--target-system', type=int_in(1, 255), default=1,
                   help="the vehicle's MAVLink system id, 1..255 (default 1)")
    g.add_argument('--target-component', type=int_in(0, 255), default=1,
                   help="the autopilot's component id, 0..255 (default 1; 0 = any)")
    g.add_argument('--source-system', type=int_in(1, 255), default=255,
                   help='our system id, 1..255 (default 255)')
    g.add_argument('--source-component', type=int_in(0, 255), default=190,
                   help='our component id, 0..255 (default 190, mission planner)')
    g.add_argument('--signing-key', type=_key, default=None, metavar='HEX',
                   help='MAVLink 2 signing key, 32 bytes as 64 hex digits: sign everything '
                        'sent, drop unsigned or wrongly signed messages received')
    g.add_argument('--accept-unsigned', action='store_true',
                   help='with --signing-key, still accept unsigned / wrongly signed messages')
    g.add_argument('--heartbeat-timeout', type=positive, default=5.0, metavar='S',
                   help="seconds to wait for the vehicle's heartbeat, and after which a "
                        'silent vehicle counts as lost (default 5)')
    g.add_argument('--timeout', type=positive, default=1.5, metavar='S',
                   help='mission protocol default timeout (default 1.5, the MAVLink spec)')
    g.add_argument('--item-timeout', type=positive, default=0.25, metavar='S',
                   help='mission item timeout (default 0.25, the MAVLink spec)')
    g.add_argument('--retries', type=non_negative_int, default=5, metavar='N',
                   help='resends without progress before giving up (default 5, the spec)')
    g.add_argument('--attempts', type=positive_int, default=3, metavar='N',
                   help='whole-transfer attempts when the vehicle abandons one (default 3)')
    g.add_argument('--fixed-timeouts', action='store_true',
                   help='resend only after the full timeouts (no round-trip adaptation)')
    g.add_argument('--quiet', action='store_true', help='no progress bar')


def _add_json_option(p: argparse.ArgumentParser) -> None:
    p.add_argument('--json', action='store_true',
                   help='print one JSON object instead of a line: success, message and the '
                        "command's figures; on failure success false, reason, message and "
                        'exit_code')


def _add_mission_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group('path to mission (only for an igwo-plan JSON --path; refused '
                             'for a mission file, which is sent as it is)')
    g.add_argument('--origin', nargs=3, type=finite, metavar=('LAT', 'LON', 'ALT'),
                   help='WGS84 position of the map origin: degrees, degrees, metres (also the '
                        'plannedHomePosition of a .plan written)')
    g.add_argument('--altitude', type=positive, default=None, metavar='M',
                   help='waypoint altitude above home in metres, > 0 (default '
                        f"{MISSION_DEFAULTS['altitude']:g})")
    g.add_argument('--acceptance-radius', type=non_negative, default=None, metavar='M',
                   help='NAV_WAYPOINT acceptance radius (default '
                        f"{MISSION_DEFAULTS['acceptance_radius']:g})")
    g.add_argument('--hold', type=non_negative, default=None, metavar='S',
                   help=f"NAV_WAYPOINT hold time (default {MISSION_DEFAULTS['hold']:g})")
    g.add_argument('--takeoff', action='store_true', help='start with NAV_TAKEOFF')
    g.add_argument('--takeoff-altitude', type=positive, default=None, metavar='M',
                   help='NAV_TAKEOFF altitude above home, > 0 (default --altitude; needs '
                        '--takeoff)')
    end = g.add_mutually_exclusive_group()
    end.add_argument('--rtl', action='store_true', help='end with NAV_RETURN_TO_LAUNCH')
    end.add_argument('--land', action='store_true', help='end with NAV_LAND at the last point')
    g.add_argument('--autopilot', choices=AUTOPILOTS, default=None,
                   help="'px4' (default), 'generic', or 'ardupilot' (seq 0 is a home "
                        'placeholder; read-back compared as ArduPilot stores items)')
    g.add_argument('--no-simplify', action='store_true',
                   help='keep collinear interior waypoints')
    g.add_argument('--simplify-tolerance', type=non_negative, default=None, metavar='M',
                   help='max distance of a dropped point from the kept path (default '
                        f"{MISSION_DEFAULTS['simplify_tolerance']:g})")


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``igwo-mission``."""
    p = Parser(prog=PROG, description='Upload, download, clear and export MAVLink missions '
               'over pymavlink (MAVLink 2). Exit code 0: success, 1: the operation failed, '
               '2: bad input.')
    sub = p.add_subparsers(dest='command', required=True, metavar='COMMAND',
                           parser_class=Parser)
    up = sub.add_parser('upload', help='upload a path or mission file, then verify it',
                        description='Upload a mission (MISSION_COUNT / MISSION_REQUEST_INT / '
                        'MISSION_ACK) and, unless --no-verify, download and compare it.')
    up.add_argument('--path', required=True, type=Path, metavar='FILE',
                    help='igwo-plan --json output, or a .plan / QGC WPL 110 mission file')
    up.add_argument('--no-verify', action='store_true',
                    help='do not read the mission back (acceptance by MISSION_ACK only)')
    _add_json_option(up)
    up.add_argument('--origin-from', choices=VEHICLE_SOURCES,
                    help='ask the vehicle for the map origin instead of --origin: its EKF '
                         'origin (GPS_GLOBAL_ORIGIN) or its home (HOME_POSITION), on the '
                         'connection the upload then uses')
    _add_mission_options(up)
    _add_link_options(up)
    down = sub.add_parser('download', help="save the vehicle's mission to a file",
                          description="Download the vehicle's mission and write it.")
    down.add_argument('--out', required=True, type=Path, metavar='FILE',
                      help='file to write (.plan or .waypoints)')
    down.add_argument('--format', choices=FORMATS, default=None,
                      help='file format (default from the extension of --out)')
    down.add_argument('--autopilot', choices=AUTOPILOTS, default='px4',
                      help='firmware written into a .plan (ardupilot: seq 0 is home)')
    down.add_argument('--origin', nargs=3, type=finite, metavar=('LAT', 'LON', 'ALT'),
                      help="a .plan's plannedHomePosition (WGS84 degrees, degrees, metres); "
                           "default: the vehicle's HOME_POSITION, else the first item's "
                           'position (the output says which)')
    _add_json_option(down)
    _add_link_options(down)
    clear = sub.add_parser('clear', help="delete the vehicle's mission (or fence, rally points)",
                           description='Send MISSION_CLEAR_ALL and wait for MISSION_ACK.')
    clear.add_argument('--type', choices=tuple(MISSION_TYPE_NAMES.values()), default='mission',
                       help='what to delete: mission (default), fence or rally; the others '
                            'are left as they are')
    _add_json_option(clear)
    _add_link_options(clear)
    current = sub.add_parser('set-current', help='set the current mission item',
                             description="Read the vehicle's mission count, then send "
                             'MISSION_SET_CURRENT and wait for MISSION_CURRENT.')
    current.add_argument('--seq', required=True, type=non_negative_int,
                         help="item sequence number, 0 .. the mission's count - 1 (a seq "
                              'beyond it is refused, exit 2)')
    _add_json_option(current)
    _add_link_options(current)
    export = sub.add_parser('export', help='convert a path or mission file to WPL / .plan',
                            description='Write the mission an upload would send, without a '
                            'vehicle.')
    export.add_argument('--path', required=True, type=Path, metavar='FILE',
                        help='igwo-plan --json output, or a .plan / WPL mission file')
    export.add_argument('--format', choices=FORMATS, required=True, help='output format')
    export.add_argument('--out', required=True, type=Path, metavar='FILE',
                        help='output file (a .plan written over an existing one keeps its '
                             'geoFence and rallyPoints)')
    _add_json_option(export)
    _add_mission_options(export)
    _add_fence_parser(sub)
    return p


def _add_fence_parser(sub: Any) -> None:
    fence = sub.add_parser(
        'fence', help="fence the map's obstacles: upload (and verify) or write a .plan",
        description='Build a geofence from a Nav2 map (one inclusion polygon, exclusion '
        'polygons covering every obstacle, growing at most --margin into the inflated band '
        'so that no planned path is fenced off) and upload it as MAV_MISSION_TYPE_FENCE '
        '(--connection, read back and compared) or write it as a .plan (--out).')
    fence.add_argument('--map', required=True, type=Path, metavar='YAML',
                       help='Nav2 map_server YAML (the map the planner plans on)')
    where = fence.add_mutually_exclusive_group(required=True)
    where.add_argument('--origin', nargs=3, type=finite, metavar=('LAT', 'LON', 'ALT'),
                       help='WGS84 position of the map origin: degrees, degrees, metres')
    where.add_argument('--origin-from', choices=VEHICLE_SOURCES,
                       help='ask the vehicle (--connection) for the map origin: its EKF '
                            'origin (GPS_GLOBAL_ORIGIN) or its home (HOME_POSITION)')
    fence.add_argument('--margin', type=non_negative, default=None, metavar='M',
                       help='how far the fence may grow beyond an obstacle (default half '
                            'the inflation, at most the inflation - 0.01 m)')
    fence.add_argument('--inclusion', choices=INCLUSIONS, default=DEFAULT_INCLUSION,
                       help='the inclusion polygon: the outline of the free space that holds '
                            f"--start, or the map's extent (default {DEFAULT_INCLUSION})")
    fence.add_argument('--start', nargs=2, type=finite, metavar=('X', 'Y'),
                       help='a point the planned paths start from, in map metres: '
                            '--inclusion free_space fences in the free space that holds it '
                            '(default: the largest free component, said on stderr)')
    fence.add_argument('--max-vertices', type=non_negative_int, default=DEFAULT_MAX_VERTICES,
                       metavar='N', help='fence items the autopilot stores (default '
                       f'{DEFAULT_MAX_VERTICES}: PX4 64, ArduPilot 70)')
    add_grid_options(fence, inflation="the planner's inflation radius; the fence grows into "
                     'that band only',
                     unknown_is_free='do not fence unknown cells (the planner counts them as '
                                     'obstacles by default)')
    fence.add_argument('--out', type=Path, metavar='FILE.plan',
                       help='write a QGroundControl .plan with the geoFence section instead '
                            'of uploading (an existing .plan keeps its mission and rally '
                            'points); with --origin no link option applies, and one given is '
                            'refused')
    _add_json_option(fence)
    _add_link_options(fence, required=False)


# ------------------------------------------------------------------------------ inputs

def _mission_option(args: argparse.Namespace, name: str) -> Any:
    value = getattr(args, name)
    return MISSION_DEFAULTS[name] if value is None else value


def _origin(values: list[float], flag: str = '--origin') -> GeoOrigin:
    try:
        return GeoOrigin(*values)
    except MissionConfigError as exc:
        raise BadInputError(f'{flag}: {exc}') from None


def load_mission(args: argparse.Namespace
                 ) -> tuple[list[MissionItem], str, tuple[float, float, float] | None]:
    """
    Return (items, autopilot, home) for ``--path``: a mission file, or a path to convert.

    ``home`` is what a written ``.plan`` keeps as ``plannedHomePosition``: the origin for a
    converted path, the input's own for a ``.plan``, None for a WPL file (seq 0 then).
    """
    input_file(args.path, '--path')
    try:
        mission_file = is_mission_file(args.path)
    except MissionFileError as exc:
        raise BadInputError(str(exc)) from None
    given = ['--' + name.replace('_', '-') for name in _MISSION_FLAGS
             if getattr(args, name) not in (None, False)]
    if mission_file and given:
        raise BadInputError(f'{", ".join(given)}: only for converting an igwo-plan path; '
                            f'{args.path} is a mission file, sent as it is')
    if args.takeoff_altitude is not None and not args.takeoff:
        raise BadInputError('--takeoff-altitude needs --takeoff')
    if args.simplify_tolerance is not None and args.no_simplify:
        raise BadInputError('--simplify-tolerance: not with --no-simplify')
    mission = None if args.origin is None else MissionConfig(
        origin=_origin(args.origin), altitude=_mission_option(args, 'altitude'),
        acceptance_radius=_mission_option(args, 'acceptance_radius'),
        hold_time=_mission_option(args, 'hold'), takeoff=args.takeoff,
        takeoff_altitude=args.takeoff_altitude,
        end='rtl' if args.rtl else 'land' if args.land else 'none',
        autopilot=args.autopilot or 'px4', simplify=not args.no_simplify,
        simplify_tolerance=_mission_option(args, 'simplify_tolerance'))
    try:
        items, autopilot = load(args.path, mission, args.autopilot)
        home = (mission.origin.lat, mission.origin.lon, mission.origin.alt) \
            if mission is not None else read_plan_home(args.path)
    except OriginRequiredError:
        raise BadInputError(f'--origin LAT LON ALT is required to convert --path {args.path} '
                            '(a map-frame path)') from None
    except (MissionConfigError, MissionFileError) as exc:
        raise BadInputError(str(exc)) from None
    return items, autopilot, home


def _upload(args: argparse.Namespace, config: LinkConfig, items: list[MissionItem],
            autopilot: str, progress: Any) -> UploadResult:
    """Upload; with ``--origin-from`` on one connection that first asks for the origin."""
    if args.origin_from is None:
        return upload(items, config, autopilot=autopilot, verify=not args.no_verify,
                      progress=progress)
    with VehicleLink(config) as link:
        try:
            fetched = fetch_origin(link, args.origin_from)
        except MissionConfigError as exc:  # the vehicle's origin is not on the globe
            raise MissionError(str(exc)) from None
        origin = fetched.origin
        args.origin = [origin.lat, origin.lon, origin.alt]
        items, autopilot, _ = load_mission(args)
        result = upload(items, link, autopilot=autopilot, verify=not args.no_verify,
                        progress=progress)
    result.notes.append(f'origin {fetched.describe()}')
    return result


def link_config(args: argparse.Namespace) -> LinkConfig:
    """Build the LinkConfig of the link options; refuse the ones this link cannot use."""
    if args.baud is not None and ':' in args.connection:
        raise BadInputError(f'--baud: only for a serial device, not {args.connection}')
    if args.accept_unsigned and args.signing_key is None:
        raise BadInputError('--accept-unsigned: only with --signing-key')
    config = LinkConfig(
        connection=args.connection, baud=args.baud or SERIAL_BAUD,
        source_system=args.source_system,
        source_component=args.source_component, target_system=args.target_system,
        target_component=args.target_component, signing_key=args.signing_key,
        accept_unsigned=args.accept_unsigned, heartbeat_timeout=args.heartbeat_timeout,
        timeout=args.timeout, item_timeout=args.item_timeout, retries=args.retries,
        attempts=args.attempts, adaptive_timeouts=not args.fixed_timeouts)
    try:
        config.validate()
    except ValueError as exc:
        raise BadInputError(str(exc)) from None
    return config


class _Progress:
    """tqdm bars on stderr, one per stage ('upload', 'verify', 'download')."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self._bar: Any = None
        self._stage = ''

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        if stage != self._stage or self._bar is None:
            self.close()
            from tqdm import tqdm
            self._bar = tqdm(total=total, desc=stage, unit='item', file=sys.stderr,
                             dynamic_ncols=True)  # left on screen: it shows how it ended
            self._stage = stage
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
            self._stage = ''


# ------------------------------------------------------------------------------ commands

def _result_json(result: UploadResult) -> str:
    return json.dumps({
        'success': True, 'message': result.message, 'items': len(result.items),
        'verified': result.verified, 'attempts': result.attempts, 'ack_lost': result.ack_lost,
        'time_s': result.time_s, 'upload_s': result.upload_s, 'verify_s': result.verify_s,
        'resends': result.resends, 'rtt_ms': result.rtt_ms, 'notes': result.notes,
        'exit_code': EXIT_OK})


def build_map_fence(args: argparse.Namespace, origin: GeoOrigin
                    ) -> tuple[Fence, list[FencePolygon], float]:
    """Return (fence, its polygons on Earth, seconds to build) for ``igwo-mission fence``."""
    started = time.perf_counter()
    try:
        grid = mapfile.load_grid(args.map, occupied_threshold=args.occupied_threshold,
                                 unknown_is_occupied=not args.unknown_is_free,
                                 inflation_radius=args.inflation)
        start = args.start
        if start is None and args.inclusion == 'free_space':
            start = largest_free_point(grid)
            if start is not None:
                print(f'no --start: fencing in the largest free component (around '
                      f'{start[0]:.2f} {start[1]:.2f})', file=sys.stderr)
        fence = build_fence(grid, margin=args.margin, max_vertices=args.max_vertices,
                            inclusion=args.inclusion, start=start)
        placed = fence_to_polygons(fence, origin)
    except (mapfile.MapFileError, InvalidMapError, FenceError) as exc:
        raise BadInputError(_in_flags(str(exc))) from None
    return fence, placed, time.perf_counter() - started


#: The fence core names its settings as the bridge's parameters; the CLI says its flags.
_FENCE_FLAGS = {'fence_max_vertices': '--max-vertices', 'fence_margin': '--margin',
                'fence_inclusion': '--inclusion', 'the inflation radius': '--inflation',
                'occupied_threshold': '--occupied-threshold', 'the start of a planned '
                'path': '--start'}


def _in_flags(message: str) -> str:
    for name, flag in _FENCE_FLAGS.items():
        message = re.sub(rf'(?<![\w-]){re.escape(name)}(?![\w])', flag, message)
    return message


def _fence_summary(fence: Fence, seconds: float) -> str:
    return (f'fence of {fence.vertex_count} vertices (1 {fence.kind} inclusion + '
            f'{len(fence.exclusions)} exclusion polygons, margin {fence.margin:g} m, '
            f'{fence.area_given_up:.2f} of {fence.free_area:.2f} m2 free area given up, '
            f'built in {seconds:.2f} s)')


def _link_flags_given(args: argparse.Namespace) -> list[str]:
    """Return the link options `args` sets to other than their defaults, as flags."""
    link = argparse.ArgumentParser(add_help=False)
    _add_link_options(link, required=False)
    return ['--' + name.replace('_', '-') for name, default in vars(link.parse_args([])).items()
            if getattr(args, name) != default]


def run_fence(args: argparse.Namespace) -> int:
    """Run ``igwo-mission fence``: build, then write ``--out`` or upload and verify."""
    if args.origin_from is not None and args.connection is None:
        raise BadInputError(f'--origin-from {args.origin_from} needs --connection URL (the '
                            f'vehicle to ask)')
    if args.origin_from is None and (args.out is None) == (args.connection is None):
        raise BadInputError('give exactly one of --connection URL (upload) and --out '
                            'FILE.plan (write)')
    unused = _link_flags_given(args) if args.origin_from is None and args.out else []
    if unused:
        raise BadInputError(f'{", ".join(unused)}: only when a vehicle is asked (--connection '
                            'to upload, or --origin-from); --out with --origin talks to no '
                            'vehicle')
    input_file(args.map, '--map')
    if args.out is not None:
        output_file(args.out, '--out')
        check_plan_target(args.out)
    if args.origin_from is not None:
        try:
            fetched = fetch_origin(link_config(args), args.origin_from)
        except MissionConfigError as exc:  # the vehicle's origin is not on the globe
            raise MissionError(str(exc)) from None
        origin, where = fetched.origin, fetched.describe()
    else:
        origin = _origin(args.origin)
        where = f'lat {origin.lat:.7f} lon {origin.lon:.7f} alt {origin.alt:.2f} m (--origin)'
    fence, placed, seconds = build_map_fence(args, origin)
    summary = f'{_fence_summary(fence, seconds)} at origin {where}'
    if args.out is not None:
        try:
            write_plan(None, args.out, home=(origin.lat, origin.lon, origin.alt), fence=placed)
        except MissionFileError as exc:
            raise BadInputError(str(exc)) from None
        return _report(args, f'wrote {summary} to {args.out}')
    config = link_config(args)
    progress = _Progress(enabled=not args.quiet)
    try:
        result = upload_fence(placed, config, progress=progress)
    finally:
        progress.close()
    emit(_result_json(result) if args.json else f'{summary}: {result.message}')
    return EXIT_OK


def _report(args: argparse.Namespace, message: str, **figures: Any) -> int:
    """Print the outcome of a command that succeeded: its line, or one JSON object."""
    emit(json.dumps({'success': True, 'message': message, **figures, 'exit_code': EXIT_OK})
         if args.json else message)
    return EXIT_OK


def _download_format(args: argparse.Namespace) -> str:
    fmt = args.format or guess_format(args.out)
    if fmt is None:
        raise BadInputError(f'--out {args.out}: cannot tell the format from the extension '
                            '(.plan or .waypoints): give --format wpl|plan')
    return fmt


def _vehicle_home(args: argparse.Namespace, config: LinkConfig, items: list[MissionItem]
                  ) -> tuple[tuple[float, float, float] | None, str]:
    """Return (plannedHomePosition, where it came from) for a downloaded ``.plan``."""
    if args.origin is not None:
        origin = _origin(args.origin)
        return (origin.lat, origin.lon, origin.alt), '--origin'
    try:  # no resend: a vehicle without HOME_POSITION should not hold the download long
        home = fetch_origin(dataclasses.replace(config, retries=0), 'home_position').origin
    except (MissionError, MissionConfigError):
        kept = read_plan_home(args.out) if args.out.exists() else None
        where = (f'{args.out} as it was' if kept is not None else "the first item's position"
                 if items else 'nowhere (0, 0, 0)')
        return kept, f'{where}: the vehicle sent no HOME_POSITION'
    return (home.lat, home.lon, home.alt), "the vehicle's HOME_POSITION"


def run_download(args: argparse.Namespace) -> int:
    """Run ``igwo-mission download``: read the mission back, write it to ``--out``."""
    output_file(args.out, '--out')
    fmt = _download_format(args)
    if fmt == 'plan':
        check_plan_target(args.out)
    if args.origin is not None:
        _origin(args.origin)
    config = link_config(args)
    progress = _Progress(enabled=not args.quiet)
    try:
        with MissionClient(config) as client:
            client.wait_heartbeat()
            items = client.download(progress=progress)
    finally:
        progress.close()
    home, source = _vehicle_home(args, config, items) if fmt == 'plan' else (None, '')
    try:
        write_mission(items, args.out, fmt, autopilot=args.autopilot, home=home)
    except MissionFileError as exc:
        raise BadInputError(str(exc)) from None
    note = f'; plannedHomePosition from {source}' if fmt == 'plan' else ''
    return _report(args, f'downloaded {len(items)} items to {args.out} ({fmt}){note}',
                   items=len(items), out=str(args.out), format=fmt,
                   home=list(home) if home is not None else None)


def run_set_current(args: argparse.Namespace) -> int:
    """Run ``igwo-mission set-current``: refuse a seq the mission does not have, then set."""
    config = link_config(args)
    progress = _Progress(enabled=not args.quiet)
    try:
        with MissionClient(config) as client:
            client.wait_heartbeat()
            count = len(client.download(progress=progress))
            progress.close()
            if args.seq >= count:
                raise BadInputError(
                    f"--seq {args.seq} is beyond the vehicle's mission of {count} items"
                    + (f' (seq 0..{count - 1})' if count else ' (it has none)'))
            client.set_current(args.seq)
    finally:
        progress.close()
    return _report(args, f'current item set to {args.seq} of {count}', seq=args.seq,
                   count=count)


def run(args: argparse.Namespace) -> int:
    """Run one command; return the exit code (MissionError and BadInputError propagate)."""
    if args.command == 'fence':
        return run_fence(args)
    if args.command == 'download':
        return run_download(args)
    if args.command == 'set-current':
        return run_set_current(args)
    if args.command == 'export':
        output_file(args.out, '--out')
        if args.format == 'plan':
            check_plan_target(args.out)
        items, autopilot, home = load_mission(args)
        try:
            write_mission(items, args.out, args.format, autopilot=autopilot, home=home)
        except MissionFileError as exc:
            raise BadInputError(str(exc)) from None
        return _report(args, f'wrote {len(items)} items to {args.out} ({args.format})',
                       items=len(items), out=str(args.out), format=args.format,
                       home=list(home) if home is not None else None)
    if args.command == 'upload':
        if args.origin_from is not None and args.origin is not None:
            raise BadInputError('--origin, --origin-from: give one, not both')
        # With --origin-from the path is converted once the vehicle has said its origin
        # (the file is checked first, before the link is opened).
        if args.origin_from is None:
            items, autopilot, _ = load_mission(args)
        else:
            input_file(args.path, '--path')
            try:
                mission_file = is_mission_file(args.path)
            except MissionFileError as exc:
                raise BadInputError(str(exc)) from None
            if mission_file:
                raise BadInputError(f'--origin-from: only for converting an igwo-plan path; '
                                    f'{args.path} is a mission file, sent as it is')
            items, autopilot = [], ''
        config = link_config(args)
        progress = _Progress(enabled=not args.quiet)
        try:
            result = _upload(args, config, items, autopilot, progress)
        finally:
            progress.close()
        origin = '' if args.origin_from is None else f' at {result.notes[-1]}'
        emit(_result_json(result) if args.json else result.message + origin)
        return EXIT_OK
    config = link_config(args)  # clear
    with MissionClient(config) as client:
        client.wait_heartbeat()
        kinds = {name: kind for kind, name in MISSION_TYPE_NAMES.items()}
        client.clear(mission_type=kinds[args.type])
    return _report(args, f'{args.type} cleared', type=args.type)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``igwo-mission``."""
    args = build_parser().parse_args(argv)
    return run_command(PROG, lambda: run(args), (MissionError,), args.command,
                       json_output=args.json,
                       bad_input=(MissionFileError, MissionConfigError))


if __name__ == '__main__':
    sys.exit(main())
