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
``igwo-plan``: plan one path on a Nav2 map_server map from the command line.

Exit codes: 0 a collision-free path was found, 1 none was (the reason is printed), 2 bad
input (unreadable or malformed map, start/goal not finite numbers, invalid options, plot
file not writable or of a format matplotlib cannot write), always with a single-line error
on stderr and no traceback. With ``--json`` stdout is one JSON object in every case.

Without ``--seed`` a random seed is drawn here and reported (text and JSON), so that every
run can be repeated exactly. The grid options (occupied threshold, unknown cells, inflation)
default to the planner node's, so that the CLI plans on the grid the node would.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
import secrets
import sys
from typing import Any, ClassVar

from igwo_planner import mapfile
from igwo_planner.cli.arguments import (
    add_grid_options, BadInputError, emit, finite, int_in, non_negative, non_negative_int,
    output_file, Parser, positive_int, run_command)
from igwo_planner.grid import Grid, InvalidMapError, UNKNOWN_VALUE_MIN
from igwo_planner.planning import plan, PlanConfig
from igwo_planner.planning.config import SEED_NEIGHBOURS, SEED_REFINE_MAX
from igwo_planner.planning.seeding import REFINED_MAX_CELLS
import numpy as np

ALGORITHMS = ('igwo', 'gwo', 'pso', 'woa')
OBJECTIVES = ('default', 'paper')
EXIT_FOUND, EXIT_NOT_FOUND = 0, 1
EXIT_CODES = ('Exit codes: 0 a collision-free path was found, 1 none was (the reason is '
              'printed), 2 bad input (refused before planning), 130 interrupted. Errors are '
              'one line on stderr; with --json stdout is one JSON object in every case.')


def _waypoints(text: str) -> int:
    value = positive_int(text)
    if value < 2:
        raise argparse.ArgumentTypeError(f'must be >= 2 (start and goal), got {value}')
    return value


class _Parser(Parser):
    """igwo-plan's refusals, as JSON too, carry ``feasible`` like its results."""

    json_extra: ClassVar[dict[str, Any]] = {'feasible': False}


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser (kept separate so that --help is testable)."""
    p = _Parser(
        prog='igwo-plan', epilog=EXIT_CODES,
        description='Plan a collision-free path with the Improved Grey Wolf Optimizer on a '
                    'Nav2 map_server map (YAML + PGM/PNG). Coordinates are world metres in '
                    'the map frame.')
    p.add_argument('map', metavar='MAP.yaml', help='map_server YAML file (its image path is '
                   'relative to the YAML, as map_server reads it)')
    p.add_argument('--start', nargs=2, type=finite, metavar=('X', 'Y'), required=True,
                   help='start position in metres (map frame)')
    p.add_argument('--goal', nargs=2, type=finite, metavar=('X', 'Y'), required=True,
                   help='goal position in metres (map frame)')
    p.add_argument('--algorithm', choices=ALGORITHMS, default='igwo',
                   help="optimizer: igwo (the paper's IGWO, default), gwo, pso or woa")
    p.add_argument('--seed', type=non_negative_int, default=None,
                   help='random seed (>= 0) for a repeatable run; default: a fresh random '
                        'seed, which is printed')
    p.add_argument('--waypoints', type=_waypoints, default=20, metavar='M',
                   help="the optimizer's path points including start and goal (the paper's "
                        'm; default 20). A lower bound: raised to the vertex count of the '
                        'grid-search seed where that has more. A collision-free straight '
                        'segment is returned as its 2 points, without optimizing')
    p.add_argument('--agents', type=positive_int, default=40, metavar='N',
                   help='search agents (default 40, as in the paper)')
    p.add_argument('--iterations', type=positive_int, default=200, metavar='T',
                   help='optimizer iterations at most (default 200, as in the paper; the '
                        'run stops earlier once it stalls, see --stall-iterations)')
    library = PlanConfig()  # the library's defaults are the CLI's
    p.add_argument('--stall-iterations', type=non_negative_int,
                   default=library.stall_iterations, metavar='K',
                   help='stop once K iterations in a row gained less than 1e-3 cell of '
                        'length; 0 runs all --iterations, as the paper does (default '
                        f'{library.stall_iterations})')
    p.add_argument('--seed-neighbours', type=int, choices=SEED_NEIGHBOURS,
                   default=library.seed_neighbours[0],
                   help="directions of the seed's grid search: 8, 16 or 32; more keep the "
                        f'seed on the shorter side of an obstacle (default '
                        f'{library.seed_neighbours[0]})')
    p.add_argument('--seed-tighten', type=non_negative_int, default=library.seed_tighten,
                   metavar='PASSES',
                   help='elastic-band passes that pull the seed onto the obstacle corners; '
                        f'0 = off (default {library.seed_tighten})')
    p.add_argument('--seed-refine', type=int_in(1, SEED_REFINE_MAX),
                   default=library.seed_refine, metavar='K',
                   help="split each cell into at most K x K sub-cells for the seed's grid "
                        'search, K as large as keeps the split grid within '
                        f'{REFINED_MAX_CELLS} cells (so only small maps are split: the seed '
                        'then comes within 1/(2K) of a cell of the obstacle corners and takes '
                        'the shorter side of a narrow passage); 1 = whole cells, '
                        f'1..{SEED_REFINE_MAX} (default {library.seed_refine})')
    p.add_argument('--objective', choices=OBJECTIVES, default='default',
                   help='default: length plus a penalty that never ranks a colliding path '
                        'above a collision-free one; paper: Eq. (11) literally (length, or '
                        'P x number of obstacle crossings)')
    p.add_argument('--cost-weight', type=non_negative, default=library.cost_weight,
                   metavar='W',
                   help='plan the cheapest path by J = integral of (1 + W v / 100) ds, v the '
                        'map value (0-100) of the cell under the path: W = 1 makes a metre '
                        'through a cell of value 50 cost 1.5 m; 0 = the shortest path '
                        f'(default {library.cost_weight:g})')
    p.add_argument('--unknown-cost', type=non_negative, default=library.unknown_cost,
                   metavar='C',
                   help='the value v (0-100) unknown cells count as in J, when they are '
                        f'not treated as obstacles (default {library.unknown_cost:g})')
    add_grid_options(p, inflation='grow obstacles by this radius (vehicle radius + margin) '
                     'before planning; 0 plans for a point',
                     unknown_is_free='plan through unknown cells (-1); by default they are '
                                     'obstacles, as in the planner node')
    p.add_argument('--max-time', type=finite, default=5.0, metavar='S',
                   help='planning time budget in seconds; the best collision-free path '
                        'found so far is returned when it runs out; <= 0: no limit '
                        '(default 5)')
    p.add_argument('--json', action='store_true',
                   help='print one JSON object: success, feasible, reason, message, length, '
                        'cost (J), path, evaluations, iterations, time_s, setup_s, algorithm, '
                        'seed, exit_code (also when the input is refused: success and feasible '
                        'false, reason BAD_INPUT)')
    p.add_argument('--plot', metavar='FILE', type=Path, default=None,
                   help='draw the map, inflated cells, the cost field (the cell values J '
                        'charges, as a colour map), the path, start and goal into FILE; the '
                        'format is the extension (.png, .pdf, .svg, ...)')
    return p


def _known_box(data: mapfile.MapData, points: np.ndarray) -> tuple[float, float, float, float]:
    """Return (xmin, xmax, ymin, ymax) of the known cells and `points`, one cell of margin."""
    rows, cols = np.nonzero(data.array >= 0)
    res = data.resolution
    xs = [data.origin_x + cols.min() * res, data.origin_x + (cols.max() + 1) * res] \
        if len(cols) else []
    ys = [data.origin_y + rows.min() * res, data.origin_y + (rows.max() + 1) * res] \
        if len(rows) else []
    xs += points[:, 0].tolist()
    ys += points[:, 1].tolist()
    return min(xs) - res, max(xs) + res, min(ys) - res, max(ys) + res


def _plot(path: Path, grid: Any, data: mapfile.MapData, start: np.ndarray, goal: np.ndarray,
          result: Any, title: str, unknown_cost: float) -> None:
    """
    Draw map, inflated cells, cost field, path, start and goal (matplotlib Agg).

    The axes fit the known part of the map (a Nav2 map is often mostly unknown margin), the
    legend sits outside the axes and names only what is drawn.
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch
    import matplotlib.pyplot as plt

    # 0 free, 1 inflated, 2 occupied, 3 unknown
    layer = np.zeros(grid.blocked.shape, dtype=np.int8)
    layer[grid.blocked] = 1
    layer[data.array < 0] = 3
    layer[grid.occupied & (data.array >= 0)] = 2
    colours = ['#ffffff', '#f4b6b6', '#000000', '#9e9e9e']
    names = {1: 'inflated', 2: 'occupied', 3: 'unknown'}
    pts = np.asarray(result.path, dtype=float).reshape(-1, 2)
    xmin, xmax, ymin, ymax = _known_box(data, np.vstack([pts, start, goal]))
    width, height = max(xmax - xmin, 1e-9), max(ymax - ymin, 1e-9)
    fig, ax = plt.subplots(figsize=(7 + 1.6, min(7 * height / width, 14) + 0.6))
    ax.imshow(layer, origin='lower', extent=grid.extent, cmap=ListedColormap(colours),
              vmin=0, vmax=3, interpolation='nearest')
    field = _cost_layer(grid, unknown_cost)
    if field is not None:
        shown = ax.imshow(field, origin='lower', extent=grid.extent, cmap='YlOrRd', vmin=0,
                          vmax=100, interpolation='nearest')
        fig.colorbar(shown, ax=ax, orientation='horizontal', shrink=0.6, pad=0.1,
                     label='cell value v in J')
    if len(pts):
        ax.plot(pts[:, 0], pts[:, 1], '-', color='#1565c0', lw=2, label='path')
        ax.plot(pts[1:-1, 0], pts[1:-1, 1], '.', color='#1565c0', ms=5)
    ax.plot(*start, 'o', color='#2e7d32', ms=9, label='start')
    ax.plot(*goal, '*', color='#c62828', ms=13, label='goal')
    present = set(np.unique(layer).tolist())
    cells = [Patch(facecolor=colours[k], edgecolor='#555555', label=names[k])
             for k in (2, 1, 3) if k in present]
    lines, labels = ax.get_legend_handles_labels()
    ax.legend(handles=lines + cells, labels=labels + [c.get_label() for c in cells],
              loc='upper left', bbox_to_anchor=(1.02, 1.0), fontsize=8, borderaxespad=0)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect('equal')
    ax.set_xlabel('x (m, map frame)')
    ax.set_ylabel('y (m, map frame)')
    ax.set_title(title, fontsize=9)
    fig.savefig(path, dpi=120, bbox_inches='tight')
    plt.close(fig)


def _cost_layer(grid: Any, unknown_cost: float) -> np.ma.MaskedArray | None:
    """Return the values J charges on the free cells (masked where 0 or blocked), or None."""
    if grid.values is None:
        return None
    values = grid.values.astype(float)
    values[grid.values >= UNKNOWN_VALUE_MIN] = unknown_cost
    return np.ma.masked_where(grid.blocked | (values == 0), values)


def _check_plot(path: Path) -> None:
    """Refuse before planning a plot file matplotlib cannot write (format or place)."""
    output_file(path, '--plot')
    from matplotlib.backend_bases import FigureCanvasBase
    formats = FigureCanvasBase.get_supported_filetypes()
    suffix = path.suffix.lower().lstrip('.')
    if suffix not in formats:
        raise BadInputError(f'--plot {path}: cannot tell a picture format from '
                            f'{path.suffix or "a name without extension"!r}; use one of '
                            + ', '.join('.' + name for name in sorted(formats)))


def _json_number(value: Any) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _blocked_message(which: str, point: np.ndarray, data: mapfile.MapData, grid: Grid,
                     args: argparse.Namespace) -> str:
    """Say why `point` (start or goal) is blocked, in the flags' words (Grid.blocking_cell)."""
    where = f'{which} ({point[0]:g}, {point[1]:g})'
    found = grid.blocking_cell(point)
    if found is None:
        return f'{where} {grid.what_blocks(point)}'
    kind, col, row = found
    if kind == 'unknown':
        return (f'{where} lies on an unknown cell, which counts as an obstacle '
                '(--unknown-is-free plans through unknown cells)')
    if kind == 'occupied':
        return (f'{where} lies on an occupied cell (occupancy {int(data.array[row, col])} >= '
                f'--occupied-threshold {args.occupied_threshold})')
    return (f'{where} lies within --inflation {args.inflation:g} m of an obstacle or an '
            'unknown cell')


def _load_grid(args: argparse.Namespace) -> tuple[mapfile.MapData, Grid]:
    try:
        data = mapfile.load_map(args.map)
        grid = Grid.from_occupancy_grid(data.data, data.width, data.height, data.resolution,
                                        data.origin_x, data.origin_y, data.origin_yaw,
                                        occupied_threshold=args.occupied_threshold,
                                        unknown_is_occupied=not args.unknown_is_free,
                                        inflation_radius=args.inflation)
    except mapfile.MapFileError as exc:
        raise BadInputError(str(exc)) from None
    except InvalidMapError as exc:
        raise BadInputError(f'map {args.map}: {exc}') from None
    return data, grid


def run(args: argparse.Namespace) -> int:
    """Plan and report; return the exit code. Raises BadInputError for input errors."""
    if args.plot is not None:
        _check_plot(args.plot)
    seed = args.seed if args.seed is not None else secrets.randbelow(2**31)
    try:
        config = PlanConfig(algorithm=args.algorithm, agents=args.agents,
                            iterations=args.iterations, waypoints=args.waypoints,
                            objective=args.objective, seed=seed,
                            cost_weight=args.cost_weight, unknown_cost=args.unknown_cost,
                            max_planning_time=args.max_time,
                            stall_iterations=args.stall_iterations,
                            seed_neighbours=(args.seed_neighbours,),
                            seed_tighten=args.seed_tighten, seed_refine=args.seed_refine)
    except ValueError as exc:   # e.g. fewer agents than the algorithm needs
        raise BadInputError(str(exc)) from None
    data, grid = _load_grid(args)  # after every check that needs no map
    start, goal = np.array(args.start), np.array(args.goal)
    result = plan(grid, start, goal, config)
    reason = str(getattr(result.reason, 'value', result.reason))
    seed = result.seed if getattr(result, 'seed', None) is not None else seed
    path = np.asarray(result.path, dtype=float).reshape(-1, 2)
    message = getattr(result, 'message', '') or ''
    if reason in ('START_OCCUPIED', 'GOAL_OCCUPIED'):
        which = 'start' if reason == 'START_OCCUPIED' else 'goal'
        message = _blocked_message(which, start if which == 'start' else goal, data, grid,
                                   args)
    if reason == 'NO_VALID_PATH' and args.inflation > 0:
        cells = 2 * math.ceil(args.inflation / grid.resolution - 1e-9) + 1
        message += (f' (--inflation {args.inflation:g} m closes every passage narrower than '
                    f'{cells} cells, {cells * grid.resolution:g} m, on this map; --inflation 0 '
                    'plans for a point)')
    code = EXIT_FOUND if result.feasible else EXIT_NOT_FOUND
    failure = (f'igwo-plan: no path: {reason}' + (f': {message}' if message else '')
               + f' ({args.algorithm}, seed {seed}, {result.time_s:.3f} s)')

    if args.plot is not None:
        title = (f'{Path(args.map).name}: {args.algorithm}, seed {seed}, '
                 + (f'length {result.length:.2f} m, cost {result.cost:.2f} '
                    f'(w {args.cost_weight:g})' if result.feasible else f'no path ({reason})'))
        try:
            _plot(args.plot, grid, data, start, goal, result, title, args.unknown_cost)
        except OSError as exc:
            raise BadInputError(f'cannot write plot {args.plot}: {exc.strerror or exc}') from None
    if args.json:
        emit(json.dumps({
            'success': bool(result.feasible),
            'feasible': bool(result.feasible),
            'reason': reason,
            'message': message,
            'length': _json_number(result.length) if result.feasible else None,
            'cost': _json_number(result.cost) if result.feasible else None,
            'path': path.tolist(),
            'evaluations': int(result.evaluations),
            'iterations': int(result.iterations),
            'time_s': float(result.time_s),
            'setup_s': float(result.setup_s),
            'algorithm': args.algorithm,
            'seed': seed,
            'exit_code': code,
        }))
    elif result.feasible:
        emit('\n'.join([f'path found: length {result.length:.3f} m, cost {result.cost:.3f}, '
                        f'{len(path)} points, '
                        f'{result.iterations} iterations, {result.evaluations} evaluations, '
                        f'{result.time_s:.3f} s ({args.algorithm}, seed {seed})']
                       + [f'{x:.4f} {y:.4f}' for x, y in path]))
    if not result.feasible:
        print(failure, file=sys.stderr)
    return code


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``igwo-plan``."""
    args = build_parser().parse_args(argv)
    return run_command('igwo-plan', lambda: run(args), json_output=args.json,
                       json_extra={'feasible': False})


if __name__ == '__main__':
    sys.exit(main())
