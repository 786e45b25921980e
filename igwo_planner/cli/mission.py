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

``fence --origin-from gps_global_origin|home_position`` asks the vehicle for the map origin
instead of ``--origin`` (no answer: exit 1, never a default).

``--path`` is an ``igwo-plan --json`` output (its ``path``, map-frame metres, converted with
``--origin`` and the mission options) or a mission file (QGC WPL 110 or ``.plan``, uploaded
as it is). Exit codes: 0 success, 1 the operation failed (no heartbeat, timeout, NACK,
read-back differs), 2 bad input, 130 interrupted. Errors are one line on stderr; upload
and download progress is a tqdm bar on stderr (``--quiet`` hides it).

The upload is :mod:`igwo_planner.mission.upload`'s, which does the same from Python.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
import sys
import time
from typing import Any

from igwo_planner import mapfile
from igwo_planner.cli.arguments import (
    BadInputError, finite, non_negative, non_negative_int, Parser, positive, run_command)
from igwo_planner.fence import (
    build_fence, DEFAULT_INCLUSION, DEFAULT_MAX_VERTICES, Fence, FenceError, INCLUSIONS,
    largest_free_point)
from igwo_planner.grid import InvalidMapError
from igwo_planner.mission.fence_items import fence_to_polygons, FencePolygon
from igwo_planner.mission.files import FORMATS, MissionFileError, write_mission, write_plan
from igwo_planner.mission.items import (
    AUTOPILOTS, GeoOrigin, MISSION_TYPE_NAMES, MissionConfig, MissionConfigError, MissionItem)
from igwo_planner.mission.origin import fetch_origin, VEHICLE_SOURCES
from igwo_planner.mission.protocol import (
    LinkConfig, MissionClient, MissionError, parse_signing_key, UploadResult)
from igwo_planner.mission.upload import load, OriginRequiredError, upload, upload_fence

EXIT_OK = 0
PROG = 'igwo-mission'


def _byte(text: str) -> int:
    value = non_negative_int(text)
    if value > 255:
        raise argparse.ArgumentTypeError(f'must be 0..255: {text!r}')
    return value


def _key(text: str) -> str:
    try:
        parse_signing_key(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def _add_link_options(p: argparse.ArgumentParser, required: bool = True) -> None:
    g = p.add_argument_group('link')
    g.add_argument('--connection', required=required, metavar='URL',
                   help="pymavlink connection: 'udpin:HOST:PORT' (listen), "
                        "'udpout:HOST:PORT' (send to), 'tcp:HOST:PORT', or a serial device "
                        'such as /dev/ttyUSB0 (with --baud)')
    g.add_argument('--baud', type=int, default=57600, help='serial baud rate (default 57600)')
    g.add_argument('--target-system', type=_byte, default=1,
                   help="the vehicle's MAVLink system id (default 1)")
    g.add_argument('--target-component', type=_byte, default=1,
                   help="the autopilot's component id (default 1; 0 = any)")
    g.add_argument('--source-system', type=_byte, default=255,
                   help='our system id (default 255)')
    g.add_argument('--source-component', type=_byte, default=190,
                   help='our component id (default 190, mission planner)')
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
    g.add_argument('--attempts', type=int, default=3, metavar='N',
                   help='whole-transfer attempts when the vehicle abandons one (default 3)')
    g.add_argument('--fixed-timeouts', action='store_true',
                   help='resend only after the full timeouts (no round-trip adaptation)')
    g.add_argument('--quiet', action='store_true', help='no progress bar')


def _add_mission_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group('path to mission (for an igwo-plan JSON --path)')
    g.add_argument('--origin', nargs=3, type=finite, metavar=('LAT', 'LON', 'ALT'),
                   help='WGS84 position of the map origin: degrees, degrees, metres')
    g.add_argument('--altitude', type=finite, default=10.0, metavar='M',
                   help='waypoint altitude above home in metres (default 10)')
    g.add_argument('--acceptance-radius', type=non_negative, default=1.0, metavar='M',
                   help='NAV_WAYPOINT acceptance radius (default 1)')
    g.add_argument('--hold', type=non_negative, default=0.0, metavar='S',
                   help='NAV_WAYPOINT hold time (default 0)')
    g.add_argument('--takeoff', action='store_true', help='start with NAV_TAKEOFF')
    g.add_argument('--takeoff-altitude', type=finite, default=None, metavar='M',
                   help='NAV_TAKEOFF altitude above home (default --altitude)')
    end = g.add_mutually_exclusive_group()
    end.add_argument('--rtl', action='store_true', help='end with NAV_RETURN_TO_LAUNCH')
    end.add_argument('--land', action='store_true', help='end with NAV_LAND at the last point')
    g.add_argument('--autopilot', choices=AUTOPILOTS, default=None,
                   help="'px4' (default), 'generic', or 'ardupilot' (seq 0 is a home "
                        'placeholder; read-back compared as ArduPilot stores items)')
    g.add_argument('--no-simplify', action='store_true',
                   help='keep collinear interior waypoints')
    g.add_argument('--simplify-tolerance', type=non_negative, default=0.01, metavar='M',
                   help='max distance of a dropped point from the kept path (default 0.01)')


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
    up.add_argument('--json', action='store_true',
                    help='print the result as one JSON object instead of a line')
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
    _add_link_options(down)
    clear = sub.add_parser('clear', help="delete the vehicle's mission (or fence, rally points)",
                           description='Send MISSION_CLEAR_ALL and wait for MISSION_ACK.')
    clear.add_argument('--type', choices=tuple(MISSION_TYPE_NAMES.values()), default='mission',
                       help='what to delete: mission (default), fence or rally; the others '
                            'are left as they are')
    _add_link_options(clear)
    current = sub.add_parser('set-current', help='set the current mission item',
                             description='Send MISSION_SET_CURRENT, wait for MISSION_CURRENT.')
    current.add_argument('--seq', required=True, type=non_negative_int,
                         help='item sequence number')
    _add_link_options(current)
    export = sub.add_parser('export', help='convert a path or mission file to WPL / .plan',
                            description='Write the mission an upload would send, without a '
                            'vehicle.')
    export.add_argument('--path', required=True, type=Path, metavar='FILE',
                        help='igwo-plan --json output, or a .plan / WPL mission file')
    export.add_argument('--format', choices=FORMATS, required=True, help='output format')
    export.add_argument('--out', required=True, type=Path, metavar='FILE', help='output file')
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
    fence.add_argument('--inflation', type=non_negative, default=0.2, metavar='M',
                       help="the planner's inflation radius (default 0.2); the fence grows "
                            'into that band only')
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
    fence.add_argument('--occupied-threshold', type=non_negative_int, default=65,
                       metavar='P', help='occupancy (1-100) from which a cell is an obstacle '
                       '(default 65, as the planner)')
    fence.add_argument('--unknown-is-free', action='store_true',
                       help='do not fence unknown cells (the planner counts them as '
                            'obstacles by default)')
    fence.add_argument('--out', type=Path, metavar='FILE.plan',
                       help='write a QGroundControl .plan with the geoFence section instead '
                            'of uploading')
    fence.add_argument('--json', action='store_true',
                       help='print the result as one JSON object instead of a line')
    _add_link_options(fence, required=False)


# ------------------------------------------------------------------------------ inputs

def load_mission(args: argparse.Namespace) -> tuple[list[MissionItem], str]:
    """Return (items, autopilot) for ``--path``: a mission file, or a path to convert."""
    try:
        mission = None if args.origin is None else MissionConfig(
            origin=GeoOrigin(*args.origin), altitude=args.altitude,
            acceptance_radius=args.acceptance_radius, hold_time=args.hold,
            takeoff=args.takeoff, takeoff_altitude=args.takeoff_altitude,
            end='rtl' if args.rtl else 'land' if args.land else 'none',
            autopilot=args.autopilot or 'px4', simplify=not args.no_simplify,
            simplify_tolerance=args.simplify_tolerance)
        return load(args.path, mission, args.autopilot)
    except OriginRequiredError:
        raise BadInputError('--origin LAT LON ALT is required to convert a path') from None
    except (MissionConfigError, MissionFileError) as exc:
        raise BadInputError(str(exc)) from None


def link_config(args: argparse.Namespace) -> LinkConfig:
    """Build the LinkConfig of the link options."""
    config = LinkConfig(
        connection=args.connection, baud=args.baud, source_system=args.source_system,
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
                             leave=False, dynamic_ncols=True)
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
        'resends': result.resends, 'rtt_ms': result.rtt_ms, 'notes': result.notes})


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
        raise BadInputError(str(exc)) from None
    return fence, placed, time.perf_counter() - started


def _fence_summary(fence: Fence, seconds: float) -> str:
    return (f'fence of {fence.vertex_count} vertices (1 {fence.kind} inclusion + '
            f'{len(fence.exclusions)} exclusion polygons, margin {fence.margin:g} m, '
            f'{fence.area_given_up:.2f} of {fence.free_area:.2f} m2 free area given up, '
            f'built in {seconds:.2f} s)')


def run_fence(args: argparse.Namespace) -> int:
    """Run ``igwo-mission fence``: build, then write ``--out`` or upload and verify."""
    if args.origin_from is not None and args.connection is None:
        raise BadInputError(f'--origin-from {args.origin_from} needs --connection URL (the '
                            f'vehicle to ask)')
    if args.origin_from is None and (args.out is None) == (args.connection is None):
        raise BadInputError('give exactly one of --connection URL (upload) and --out '
                            'FILE.plan (write)')
    if args.origin_from is not None:
        try:
            fetched = fetch_origin(link_config(args), args.origin_from)
        except MissionConfigError as exc:  # the vehicle's origin is not on the globe
            raise MissionError(str(exc)) from None
        origin, where = fetched.origin, fetched.describe()
    else:
        try:
            origin = GeoOrigin(*args.origin)
        except MissionConfigError as exc:
            raise BadInputError(str(exc)) from None
        where = f'lat {origin.lat:.7f} lon {origin.lon:.7f} alt {origin.alt:.2f} m (--origin)'
    fence, placed, seconds = build_map_fence(args, origin)
    summary = f'{_fence_summary(fence, seconds)} at origin {where}'
    if args.out is not None:
        try:
            write_plan([], args.out, home=(origin.lat, origin.lon, origin.alt), fence=placed)
        except MissionFileError as exc:
            raise BadInputError(str(exc)) from None
        print(json.dumps({'success': True, 'message': f'wrote {summary} to {args.out}'})
              if args.json else f'wrote {summary} to {args.out}')
        return EXIT_OK
    config = link_config(args)
    progress = _Progress(enabled=not args.quiet)
    try:
        result = upload_fence(placed, config, progress=progress)
    finally:
        progress.close()
    print(_result_json(result) if args.json else f'{summary}: {result.message}')
    return EXIT_OK


def run(args: argparse.Namespace) -> int:
    """Run one command; return the exit code (MissionError and BadInputError propagate)."""
    if args.command == 'fence':
        return run_fence(args)
    if args.command == 'export':
        items, autopilot = load_mission(args)
        try:
            write_mission(items, args.out, args.format, autopilot=autopilot)
        except MissionFileError as exc:
            raise BadInputError(str(exc)) from None
        print(f'wrote {len(items)} items to {args.out} ({args.format})')
        return EXIT_OK
    if args.command == 'upload':
        items, autopilot = load_mission(args)
    elif args.command == 'download':
        fmt = args.format or ('plan' if args.out.suffix.lower() == '.plan' else (
            'wpl' if args.out.suffix.lower() in ('.waypoints', '.wpl', '.txt') else None))
        if fmt is None:
            raise BadInputError(f'cannot tell the format of {args.out}: give --format')
        args.format = fmt
    config = link_config(args)
    progress = _Progress(enabled=not args.quiet)
    try:
        if args.command == 'upload':
            result = upload(items, config, autopilot=autopilot, verify=not args.no_verify,
                            progress=progress)
            progress.close()
            print(_result_json(result) if args.json else result.message)
            return EXIT_OK
        with MissionClient(config) as client:
            client.wait_heartbeat()
            if args.command == 'download':
                items = client.download(progress=progress)
                progress.close()
                try:
                    write_mission(items, args.out, args.format, autopilot=args.autopilot)
                except MissionFileError as exc:
                    raise BadInputError(str(exc)) from None
                print(f'downloaded {len(items)} items to {args.out}')
            elif args.command == 'clear':
                kinds = {name: kind for kind, name in MISSION_TYPE_NAMES.items()}
                client.clear(mission_type=kinds[args.type])
                print(f'{args.type} cleared')
            elif args.command == 'set-current':
                client.set_current(args.seq)
                print(f'current item set to {args.seq}')
    finally:
        progress.close()
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``igwo-mission``."""
    args = build_parser().parse_args(argv)
    return run_command(PROG, lambda: run(args), (MissionError,), args.command)


if __name__ == '__main__':
    sys.exit(main())
