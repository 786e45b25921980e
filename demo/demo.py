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
End-to-end demo: the real planner node over DDS, from a map file to a nav_msgs/Path and a PNG.

Starts the installed `planner` entry point as its own process (what `ros2 run igwo_planner
planner` executes), then plays the parts of nav2_map_server and RViz: publishes the map
(reliable + transient local, before the planner has even started), a start pose and a
goal pose, waits for the `plan` topic, prints a short summary and draws map + path.

Each step is a function or a harness part (load_demo_map; the planner as a harness
NodeProcess; PlannerClient.plan; summarize; draw; upload_mission), so that further steps can
be appended. The map's geofence (:mod:`igwo_planner.fence`, the free space that holds the
start) is drawn on the PNG and written with the plan as one QGroundControl ``demo.plan``
(mission + geoFence). The mission goes through ``mission_bridge`` to the MAVSDK autopilot;
then fence + mission go in ONE ``upload_mission`` call (``fence_on_upload``) to the
harness's pymavlink FenceVehicle, since the MAVSDK autopilot stores no fences and no PyPI
package ships a real PX4 or ArduPilot SITL (dronekit-sitl downloads its binaries at run
time); both are read back. Last, the closed loop (``--no-loop`` skips it): the harness's
flying vehicle starts at the start, the goal goes to the planner with no start (it plans
from the TF the bridge publishes from the vehicle's telemetry), the bridge uploads the
plan, an obstacle is dropped on the route at 35 % of the flight, the bridge replans and
uploads the replacement, and ``demo_loop.png`` shows the first plan, the obstacle, the
replanned route and the flown track.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
from typing import Any

from igwo_planner import collision, mapfile
from igwo_planner.fence import build_fence, DEFAULT_MAX_VERTICES, Fence
from igwo_planner.grid import Grid
from igwo_planner.mission import files
from igwo_planner.mission.fence_items import fence_items, fence_to_polygons
from igwo_planner.mission.items import MissionConfig, path_to_items
from igwo_planner.ros import convert
from igwo_planner.testing.messages import load_map_msg
from igwo_planner.testing.mission_demo import run_fence_demo, run_loop_demo, run_mission_demo
from igwo_planner.testing.mission_loop import DEMO_ORIGIN
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.planner_client import PlannerClient, PlanReceived
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_MAP = ROOT / 'maps' / 'demo.yaml'
DEMO_SIZE_M = 20.0
DEMO_RESOLUTION = 0.1


class DemoError(RuntimeError):
    """A demo step failed; main prints the message as one line."""


# --------------------------------------------------------------------------- the map

def demo_mask() -> Any:
    """
    Return the demo map's obstacles: (200, 200) bool, row 0 at y = 0, 0.1 m cells.

    A 20 m x 20 m square like the paper's test maps, start lower left, goal upper right, with
    obstacles that block the straight diagonal: three blocks, a wall and a round pillar.
    """
    n = round(DEMO_SIZE_M / DEMO_RESOLUTION)
    centres = (np.arange(n) + 0.5) * DEMO_RESOLUTION
    x, y = np.meshgrid(centres, centres)
    rects = [(4.0, 8.0, 3.0, 7.0), (9.0, 11.0, 8.0, 16.0), (13.0, 17.0, 11.0, 14.0),
             (5.0, 8.0, 12.0, 17.0), (12.5, 14.5, 16.0, 20.0)]
    mask = np.zeros((n, n), dtype=bool)
    for x0, x1, y0, y1 in rects:
        mask |= (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
    mask |= np.hypot(x - 15.0, y - 5.5) < 2.0
    return mask


def write_demo_map(directory: Path) -> Path:
    """Write demo.yaml + demo.pgm in nav2_map_server's format (trinary; 0 = occupied)."""
    directory.mkdir(parents=True, exist_ok=True)
    image = np.where(demo_mask()[::-1], 0, 254).astype(np.uint8)  # image row 0 is the top
    height, width = image.shape
    (directory / 'demo.pgm').write_bytes(
        f'P5\n# igwo_planner demo map\n{width} {height}\n255\n'.encode() + image.tobytes())
    yaml_path = directory / 'demo.yaml'
    yaml_path.write_text(
        'image: demo.pgm\nmode: trinary\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\n'
        'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n')
    return yaml_path


def load_demo_map(yaml_path: Path) -> Any:
    """Return the OccupancyGrid nav2_map_server would publish for `yaml_path`."""
    try:
        return load_map_msg(yaml_path)
    except mapfile.MapFileError as exc:
        raise DemoError(f'cannot load map: {exc}') from None


# --------------------------------------------------------------------------- results

def summarize(received: PlanReceived, map_msg: Any, inflation_radius: float) -> dict[str, Any]:
    """Return length, waypoints, latency and the exact collision re-check of a path."""
    grid = Grid.from_occupancy_grid(**convert.occupancy_grid_args(map_msg),
                                    inflation_radius=inflation_radius)
    path = received.path
    length = float(np.sum(np.hypot(*np.diff(path, axis=0).T))) if len(path) > 1 else 0.0
    return {
        'frame_id': received.frame_id,
        'waypoints': len(path),
        'length_m': round(length, 3),
        'latency_s': round(received.latency_s, 4),
        'collision_free': not bool(collision.path_collides(grid, path)),
    }


def fence_of(map_msg: Any, inflation_radius: float, start: tuple[float, float]) -> Fence:
    """Return the geofence of the map at the planner's inflation, within the default budget."""
    grid = Grid.from_occupancy_grid(**convert.occupancy_grid_args(map_msg),
                                    inflation_radius=inflation_radius)
    return build_fence(grid, max_vertices=DEFAULT_MAX_VERTICES, start=start)


def write_plan_file(path: np.ndarray, fence: Fence, out: Path) -> Path:
    """Write the plan as a mission and the fence as its geoFence, in one .plan file."""
    target = out / 'demo.plan'
    files.write_plan(path_to_items(path, MissionConfig(DEMO_ORIGIN)), target,
                     fence=fence_to_polygons(fence, DEMO_ORIGIN))
    return target


def draw(map_msg: Any, path: Any, start: tuple[float, float], goal: tuple[float, float],
         summary: dict[str, Any], out_png: Path, fence: Fence | None = None) -> Path:
    """Draw map and path to a PNG with matplotlib's Agg canvas (no display needed)."""
    info = map_msg.info
    cells = np.frombuffer(map_msg.data, dtype=np.int8).reshape(info.height, info.width)
    x0, y0 = info.origin.position.x, info.origin.position.y
    extent = (x0, x0 + info.width * info.resolution, y0, y0 + info.height * info.resolution)
    shade = np.where(cells < 0, 0.5, 1.0 - cells / 100.0)
    fig = Figure(figsize=(6, 6), dpi=120)
    FigureCanvasAgg(fig)  # the Agg canvas directly: no pyplot state, no display
    ax = fig.add_subplot()
    ax.imshow(shade, cmap='gray', vmin=0.0, vmax=1.0, origin='lower', extent=extent)
    if fence is not None:
        for number, polygon in enumerate((fence.inclusion, *fence.exclusions)):
            ring = np.vstack([polygon, polygon[:1]])
            ax.plot(ring[:, 0], ring[:, 1], '-', lw=1, color='tab:green' if number == 0
                    else 'tab:orange', label={0: 'fence: inclusion',
                                              1: 'fence: exclusions'}.get(number))
    ax.plot(path[:, 0], path[:, 1], '-', color='tab:blue', lw=2, label='plan')
    ax.plot(path[:, 0], path[:, 1], '.', color='tab:blue', ms=5)
    ax.plot(*start, 'o', color='tab:green', ms=9, label='start')
    ax.plot(*goal, '*', color='tab:red', ms=13, label='goal')
    ax.set_title(f"igwo_planner: {summary['length_m']:.2f} m, {summary['waypoints']} "
                 f"waypoints, collision-free: {'yes' if summary['collision_free'] else 'NO'}")
    ax.set_xlabel(f"x [m] ({summary['frame_id']})")
    ax.set_ylabel('y [m]')
    ax.legend(loc='lower right')
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, bbox_inches='tight')
    return out_png


# --------------------------------------------------------------------------- main

def run(args: argparse.Namespace) -> dict[str, Any]:
    """Run the demo: planner process, map, start, goal, Path, summary, PNG."""
    map_msg = load_demo_map(args.map)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    parameters = {'algorithm': args.algorithm, 'seed': args.seed,
                  'inflation_radius': args.inflation_radius}
    client = PlannerClient('igwo_demo')
    process = None
    try:
        client.map_pub.publish(map_msg)  # latched: the planner gets it when it joins
        process = NodeProcess('planner', parameters, log_path=out / 'planner.log')
        client.wait_for_planner(args.timeout, process)
        received = client.plan(tuple(args.start), tuple(args.goal), args.timeout)
    finally:
        code = process.stop(grace=5.0) if process is not None else 0
        client.close()
    summary = summarize(received, map_msg, args.inflation_radius)
    summary['planner_exit_code'] = code
    fence = fence_of(map_msg, args.inflation_radius, tuple(received.path[0]))
    summary['fence'] = {'vertices': fence.vertex_count, 'exclusions': len(fence.exclusions),
                        'inclusion': fence.kind, 'lower_bound': fence.lower_bound,
                        'area_given_up_m2': round(fence.area_given_up, 3),
                        'plan_file': str(write_plan_file(received.path, fence, out))}
    summary['png'] = str(draw(map_msg, received.path, tuple(args.start), tuple(args.goal),
                              summary, out / 'demo_path.png', fence))
    if args.mission:
        summary['mission'] = upload_mission(received.path, out, args.timeout)
        summary['fence_mission'] = upload_fence_and_mission(
            received.path, map_msg, fence, args.inflation_radius, out, args.timeout)
    if args.loop:
        summary['loop'] = fly_loop(map_msg, tuple(args.start), tuple(args.goal),
                                   args.inflation_radius, out, args.timeout)
    return summary


def fly_loop(map_msg: Any, start: tuple[float, float], goal: tuple[float, float],
             inflation_radius: float, out: Path, timeout: float) -> dict[str, Any]:
    """
    Fly the closed loop: from the vehicle's own position; an obstacle appears; replan.

    run_loop_demo starts planner, ``mission_bridge`` (``replan_on_map_change``) and the
    harness's flying vehicle; the picture shows the first plan, the obstacle, the
    replacement route and the track the vehicle flew.
    """
    loop_dir = out / 'loop'
    loop_dir.mkdir(parents=True, exist_ok=True)
    outcome = run_loop_demo(map_msg, start, goal, inflation_radius, loop_dir, timeout)
    if not (outcome['avoided'] and outcome['reached']):
        raise DemoError(f"closed loop: obstacle avoided {outcome['avoided']}, goal reached "
                        f"{outcome['reached']} (logs in {loop_dir})")
    outcome['png'] = str(draw_loop(map_msg, outcome, start, goal, out / 'demo_loop.png'))
    return outcome


def draw_loop(map_msg: Any, outcome: dict[str, Any], start: tuple[float, float],
              goal: tuple[float, float], out_png: Path) -> Path:
    """Draw the map, the dropped obstacle, both routes and the flown track to a PNG."""
    info = map_msg.info
    cells = np.frombuffer(map_msg.data, dtype=np.int8).reshape(info.height, info.width)
    x0, y0 = info.origin.position.x, info.origin.position.y
    extent = (x0, x0 + info.width * info.resolution, y0, y0 + info.height * info.resolution)
    fig = Figure(figsize=(6, 6), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.imshow(np.where(cells < 0, 0.5, 1.0 - cells / 100.0), cmap='gray', vmin=0.0, vmax=1.0,
              origin='lower', extent=extent)
    bx0, bx1, by0, by1 = outcome['block']
    ax.fill([bx0, bx1, bx1, bx0], [by0, by0, by1, by1], color='tab:red', alpha=0.6,
            label='obstacle that appeared')
    first, replanned, track = outcome['first_plan'], outcome['replanned'], outcome['track']
    ax.plot(first[:, 0], first[:, 1], '--', color='tab:blue', lw=1.5, label='first plan')
    ax.plot(replanned[:, 0], replanned[:, 1], '-', color='tab:purple', lw=1.5,
            label='replanned route')
    ax.plot(track[:, 0], track[:, 1], '-', color='tab:green', lw=2.5, alpha=0.7,
            label='flown track')
    ax.plot(*start, 'o', color='tab:green', ms=9, label='vehicle start')
    ax.plot(*goal, '*', color='tab:red', ms=13, label='goal')
    ax.set_title(f"closed loop: replanned in flight, {outcome['missions']} missions "
                 f"uploaded, obstacle avoided: {'yes' if outcome['avoided'] else 'NO'}")
    ax.set_xlabel('x [m] (map)')
    ax.set_ylabel('y [m]')
    ax.legend(loc='lower right', fontsize=8)
    fig.savefig(out_png, bbox_inches='tight')
    return out_png


def upload_mission(path: np.ndarray, out: Path, timeout: float) -> dict[str, Any]:
    """
    Fly the plan, as far as a ground station can: path -> mission_bridge -> MAVSDK autopilot.

    The harness's run_mission_demo starts a MAVSDK vehicle-side autopilot and the installed
    ``mission_bridge`` node, publishes the path on ``plan`` and calls ``upload_mission``;
    the bridge answers success only when the autopilot accepted the mission and it read back
    identical.
    """
    outcome = run_mission_demo(path, log_dir=out, timeout=timeout)
    if not outcome['success']:
        raise DemoError(f"mission upload failed: {outcome['message']}")
    return outcome


def upload_fence_and_mission(path: np.ndarray, map_msg: Any, fence: Fence,
                             inflation_radius: float, out: Path, timeout: float
                             ) -> dict[str, Any]:
    """
    Fence + mission in one ``upload_mission`` call of the bridge, to a vehicle that stores both.

    The bridge builds the fence from the map it receives (same thresholds and inflation as
    the planner) and the plan's start; the vehicle must then hold exactly ``fence``'s items
    (compared here, besides the bridge's own read-back) and the mission.
    """
    outcome = run_fence_demo(path, map_msg, fence_items(fence, DEMO_ORIGIN), DEMO_ORIGIN,
                             log_dir=out, timeout=timeout,
                             params={'inflation_radius': float(inflation_radius)})
    if not outcome['success'] or not outcome['fence_identical']:
        raise DemoError(f"fence + mission upload failed: {outcome['message']} (fence stored "
                        f"identical: {outcome['fence_identical']})")
    return outcome


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(
        description='Run the igwo_planner node end to end over DDS: publish a map, a start '
                    'and a goal, receive the nav_msgs/Path, print a summary, draw a PNG.')
    parser.add_argument('--map', type=Path, default=DEFAULT_MAP,
                        help='Nav2 map_server YAML to plan on (default: maps/demo.yaml, a '
                             '20 m x 20 m map at 0.1 m)')
    parser.add_argument('--start', type=float, nargs=2, default=(1.0, 1.0),
                        metavar=('X', 'Y'), help='start position in metres (default: 1 1)')
    parser.add_argument('--goal', type=float, nargs=2, default=(19.0, 19.0),
                        metavar=('X', 'Y'), help='goal position in metres (default: 19 19)')
    parser.add_argument('--algorithm', default='igwo',
                        help='optimizer the planner uses: igwo, gwo, pso or woa (default: igwo)')
    parser.add_argument('--seed', type=int, default=1,
                        help='planner seed, -1 for a random one (default: 1, reproducible)')
    parser.add_argument('--inflation-radius', type=float, default=0.2,
                        help='obstacle inflation in metres, the UAV radius (default: 0.2)')
    parser.add_argument('--out', type=Path, default=ROOT / 'results' / 'demo',
                        help='directory for demo_path.png and planner.log '
                             '(default: results/demo)')
    parser.add_argument('--timeout', type=float, default=30.0,
                        help='seconds to wait for the planner to start and to plan '
                             '(default: 30)')
    parser.add_argument('--no-mission', dest='mission', action='store_false',
                        help='stop after the plan: do not upload it through mission_bridge '
                             'to the MAVSDK autopilot')
    parser.add_argument('--no-loop', dest='loop', action='store_false',
                        help='skip the closed loop (a flying vehicle planned for from its '
                             'position, an obstacle dropped on its route, the replan)')
    parser.add_argument('--write-map', type=Path, metavar='DIR',
                        help='only (re)write demo.yaml + demo.pgm into DIR and exit')
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Entry point; errors are one line on stderr and exit code 1."""
    args = parse_args(argv)
    if args.write_map is not None:
        print(f'wrote {write_demo_map(args.write_map)}')
        return 0
    os.environ.setdefault('ROS_LOG_DIR', str(ROOT / 'build' / 'ros_log'))
    Path(os.environ['ROS_LOG_DIR']).mkdir(parents=True, exist_ok=True)
    try:
        summary = run(args)
    except (RuntimeError, OSError, ValueError) as exc:  # DemoError, TimeoutError among them
        print(f'demo: error: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print('demo: interrupted', file=sys.stderr)
        return 130
    print(f"plan: {summary['length_m']:.2f} m, {summary['waypoints']} waypoints, "
          f"goal -> path {summary['latency_s'] * 1000:.0f} ms over DDS, frame "
          f"'{summary['frame_id']}', collision-free: "
          f"{'yes' if summary['collision_free'] else 'NO'}")
    print(f"picture: {summary['png']}; planner stopped with exit code "
          f"{summary['planner_exit_code']}")
    fence = summary['fence']
    budget = 'within' if fence['vertices'] <= DEFAULT_MAX_VERTICES else 'over'
    print(f"fence: {fence['vertices']} vertices ({budget} the default budget of "
          f'{DEFAULT_MAX_VERTICES}; no fence within the margin has fewer than '
          f"{fence['lower_bound']}), {fence['inclusion']} inclusion + {fence['exclusions']} "
          f"exclusion polygons, {fence['area_given_up_m2']:.2f} m2 of free area given up; "
          f"mission + geoFence in {fence['plan_file']}")
    if 'mission' in summary:
        mission = summary['mission']
        print(f"mission (MAVSDK autopilot): {mission['message']}; "
              f"{len(mission['waypoints'])} waypoints back in map metres, largest error "
              f"{mission['max_error_m'] * 100:.2f} cm")
        both = summary['fence_mission']
        print(f'fence + mission in one upload_mission call (pymavlink FenceVehicle of the '
              f"harness, room for {both['capacity']} fence items; the MAVSDK autopilot "
              f"stores no fences): {both['message']}; the vehicle stores "
              f"{len(both['fence_stored'])} fence items (identical to the map's fence: "
              f"{'yes' if both['fence_identical'] else 'NO'}) and "
              f"{len(both['received'])} mission items, largest error "
              f"{both['max_error_m'] * 100:.2f} cm")
    if 'loop' in summary:
        loop = summary['loop']
        print('closed loop (flying vehicle, planned from its TF): an obstacle dropped on '
              'the route at 35 % of the flight was avoided, goal reached; '
              f"{loop['missions']} missions uploaded; picture: {loop['png']}")
    return 0 if summary['collision_free'] else 1


if __name__ == '__main__':
    sys.exit(main())
