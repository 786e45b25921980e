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
``igwo-experiments``: reproduce the paper's experiments, one subcommand each.

Adding a subcommand: write ``_configure_<name>(parser)`` (its arguments) and
``_run_<name>(args) -> int`` (the work; raise BadInputError for input refused, before any
work where it can be checked), and register both in :data:`SUBCOMMANDS`. Nothing else needs
to change. Exit codes as in :mod:`igwo_planner.cli.arguments`: 0 done, 1 the report could
not be written, 2 bad input, 130 interrupted.
"""

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
import shlex
import sys

from igwo_planner.cli.arguments import (
    at_least, BadInputError, emit, non_negative_int, output_directory, Parser, positive_int,
    run_command)

#: The paper's Table I protocol: the bare command's run flags, and what --from-json refuses.
BENCHMARK_DEFAULTS = {'runs': 30, 'agents': 40, 'iterations': 200, 'dim': 30, 'seed': 0,
                      'algorithms': ('igwo', 'gwo', 'pso', 'woa'), 'shifted': False,
                      'equal_evaluations': False, 'ablation': False,
                      'options_ablation': False, 'jobs': 0}


@dataclass(frozen=True)
class Subcommand:
    """A subcommand: one-line help, argument set-up, and the function that runs it."""

    summary: str
    description: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


class _Parser(Parser):
    """The shared one-line-error parser; its usage block is long, so errors point to --help."""

    hint = ' (see --help)'


def _csv(text: str) -> tuple[str, ...]:
    items = tuple(item.strip() for item in text.split(',') if item.strip())
    if not items:
        raise argparse.ArgumentTypeError('expected a comma-separated list')
    return items


def _configure_benchmarks(parser: argparse.ArgumentParser) -> None:
    d = BENCHMARK_DEFAULTS
    run = parser.add_argument_group('the run (refused with --from-json, whose protocol is used)')
    run.add_argument('--runs', type=positive_int,
                     help=f"independent runs per function and algorithm (paper: {d['runs']})")
    run.add_argument('--agents', type=at_least(3),
                     help=f"population size of every algorithm, >= 3 (paper: {d['agents']})")
    run.add_argument('--iterations', type=positive_int,
                     help=f"iterations at the paper budget (paper: {d['iterations']}); the "
                          'equal-evaluations budget gives the baselines proportionally more')
    run.add_argument('--dim', type=positive_int,
                     help=f"dimension of F1-F13 (paper: {d['dim']}; Table I is compared only "
                          'at 30)')
    run.add_argument('--algorithms', type=_csv,
                     help='comma-separated algorithms to compare (default: '
                          f"{','.join(d['algorithms'])})")
    # Off by default so that the bare command is the paper's Table I protocol (about 25 s
    # on 2 cores); `make bench` turns every extension on (about 6 min).
    run.add_argument('--shifted', action=argparse.BooleanOptionalAction,
                     help='also run the shifted suite F1s-F13s (default: off)')
    run.add_argument('--equal-evaluations', action=argparse.BooleanOptionalAction,
                     help='also run the equal-objective-evaluations budget (default: off)')
    run.add_argument('--ablation', action=argparse.BooleanOptionalAction,
                     help='also run GWO+ACP and GWO+LOBL for the ablation (default: off)')
    run.add_argument('--options-ablation', action=argparse.BooleanOptionalAction,
                     help='also run every IGWO option alternative (default: off)')
    run.add_argument('--seed', type=non_negative_int,
                     help='run r of every algorithm uses seed SEED + r (default: 0)')
    run.add_argument('--jobs', type=non_negative_int,
                     help='worker processes (default 0: one per CPU); results do not '
                          'depend on it')
    parser.add_argument('--no-figures', action='store_true',
                        help='skip the convergence PNGs')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.add_argument('--from-json', type=Path, metavar='JSON',
                        help='do not run anything: rebuild the report from a benchmarks.json '
                             'written earlier by this command (its protocol is used; the run '
                             'flags are refused)')
    parser.add_argument('--out', type=Path, default=Path('results'),
                        help='output directory for benchmarks.json, benchmarks.md and '
                             'benchmarks_figures/ (default: results; created if missing)')


def protocol_command(protocol: object) -> str:
    """Return the shortest igwo-experiments command line that reruns ``protocol``."""
    words = ['igwo-experiments', 'benchmarks']
    for name, default in BENCHMARK_DEFAULTS.items():
        value = getattr(protocol, name)
        if value == default or name == 'jobs':
            continue
        flag = '--' + name.replace('_', '-')
        if isinstance(default, bool):
            words.append(flag if value else '--no-' + name.replace('_', '-'))
        elif isinstance(default, tuple):
            words += [flag, ','.join(value)]
        else:
            words += [flag, str(value)]
    return ' '.join(shlex.quote(w) for w in words) + ' --out DIR'


def _run_benchmarks(args: argparse.Namespace) -> int:
    from igwo_planner.experiments import benchmarks as experiment
    from igwo_planner.experiments.benchmarks_report import write_report

    given = ['--' + name.replace('_', '-') for name in BENCHMARK_DEFAULTS
             if getattr(args, name) is not None]
    output_directory(args.out, '--out')
    if args.from_json is not None:
        if given:
            raise BadInputError(f'{", ".join(given)}: not with --from-json, which rebuilds '
                                "the report of an earlier run with that run's protocol")
        results = experiment.read_json(args.from_json)
        protocol = results.protocol
        summary = (f'rebuilt the report of {len(results.records) * protocol.runs} runs from '
                   f'{args.from_json} (they ran in {results.wall_time:.1f} s; nothing was run '
                   'now)')
    else:
        settings = {name: default if getattr(args, name) is None else getattr(args, name)
                    for name, default in BENCHMARK_DEFAULTS.items()}
        try:
            protocol = experiment.Protocol(**settings)
        except ValueError as exc:
            raise BadInputError(str(exc)) from None
        results = experiment.run(protocol, progress=not args.quiet)
        summary = f'{len(results.records) * protocol.runs} runs in {results.wall_time:.1f} s'
    written = write_report(results, args.out, protocol_command(protocol),
                           figures=not args.no_figures)
    emit(f'{summary}; wrote ' + ', '.join(str(p) for p in written.values()))
    return 0


def _configure_maps(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--runs', type=positive_int, default=30,
                        help='seeded runs per map, condition and algorithm (default 30)')
    parser.add_argument('--agents', type=at_least(3), default=40,
                        help='population size, >= 3 (paper: 40)')
    parser.add_argument('--iterations', type=positive_int, default=200,
                        help='iterations per run (paper: 200)')
    parser.add_argument('--algorithms', type=_csv, default=('igwo', 'gwo', 'pso', 'woa'),
                        help='comma-separated algorithms (default: igwo,gwo,pso,woa)')
    parser.add_argument('--conditions', type=_csv,
                        default=('paper', 'default-objective', 'default'),
                        help='comma-separated conditions: paper (eq. 11, random init), '
                             'default-objective (random init), default (plan() defaults)')
    parser.add_argument('--seed', type=non_negative_int, default=0,
                        help='run r of every algorithm uses seed SEED + r (default: 0)')
    parser.add_argument('--jobs', type=non_negative_int, default=0,
                        help='worker processes (default 0: one per CPU); results do not '
                             'depend on it')
    parser.add_argument('--no-figures', action='store_true', help='skip the Fig. 2 PNGs')
    parser.add_argument('--quiet', action='store_true', help='no progress bar')
    parser.add_argument('--out', type=Path, default=Path('results'),
                        help='output directory for maps.json, maps.md and maps_figures/ '
                             '(default: results; created if missing)')


def _run_maps(args: argparse.Namespace) -> int:
    from igwo_planner.experiments import maps as experiment
    from igwo_planner.experiments.maps_report import write_report

    output_directory(args.out, '--out')
    try:
        protocol = experiment.Protocol(
            runs=args.runs, agents=args.agents, iterations=args.iterations,
            algorithms=args.algorithms, conditions=args.conditions, seed=args.seed,
            jobs=args.jobs)
    except ValueError as exc:
        raise BadInputError(str(exc)) from None
    results = experiment.run(protocol, progress=not args.quiet)
    words = ['igwo-experiments', 'maps', '--runs', str(args.runs)]
    for name, default in (('agents', 40), ('iterations', 200), ('seed', 0),
                          ('algorithms', ('igwo', 'gwo', 'pso', 'woa')),
                          ('conditions', ('paper', 'default-objective', 'default'))):
        value = getattr(args, name)
        if value != default:
            words += ['--' + name, ','.join(value) if isinstance(value, tuple) else str(value)]
    command = ' '.join(shlex.quote(w) for w in words) + ' --out DIR'
    written = write_report(results, args.out, command, figures=not args.no_figures)
    emit(f'{len(results.runs)} runs in {results.wall_time:.1f} s; wrote '
         + ', '.join(str(p) for p in written.values()))
    return 0


SUBCOMMANDS: dict[str, Subcommand] = {
    'benchmarks': Subcommand(
        summary="the paper's Table I and Fig. 3 on F1-F13, plus budgets, shift and ablations",
        description='Run IGWO, GWO, PSO and WOA on F1-F13 (and the shifted suite) with the '
                    "paper's protocol and at equal objective evaluations, the ACP/LOBL "
                    'ablation and every IGWO option alternative; write benchmarks.json, '
                    'benchmarks.md and convergence PNGs to --out.',
        configure=_configure_benchmarks, run=_run_benchmarks),
    'maps': Subcommand(
        summary="the paper's Table III and Fig. 2 on four seeded 20 m maps",
        description='Run IGWO, GWO, PSO and WOA on the four generated paper maps under the '
                    "paper's eq. (11), the default objective and plan()'s default "
                    'configuration; compare with Table III, the exact shortest paths and the '
                    "paper's 1.70 / 1.68 / 2.00 m differences; write maps.json, maps.md and "
                    'Fig. 2-style PNGs to --out.',
        configure=_configure_maps, run=_run_maps),
}


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with one subparser per entry of SUBCOMMANDS."""
    parser = _Parser(
        prog='igwo-experiments',
        description="Reproduce the IGWO paper's experiments and write reports.")
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for name, spec in SUBCOMMANDS.items():
        child = sub.add_parser(name, help=spec.summary, description=spec.description)
        spec.configure(child)
        child.set_defaults(_run=spec.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the igwo-experiments console script."""
    from igwo_planner.experiments.benchmarks import ReportFileError

    args = build_parser().parse_args(argv)
    return run_command('igwo-experiments', lambda: args._run(args),
                       (OSError,), f'writing the {args.command} report',
                       bad_input=(ReportFileError,))


if __name__ == '__main__':
    sys.exit(main())
