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
The rules every igwo-* command follows (docs/CONTRIBUTING.md), checked on every subcommand.

The commands and their options are not listed here: they are read from the parsers, so a
new subcommand or flag is checked without a change to this file. Each option gets the bad
values its own argument type refuses, each file option the bad files of its role (input,
output file, output directory), each connection option malformed and unreachable links,
and every outcome is held to the rules: exit code as --help promises, one line on stderr in
the CLI's words, no traceback or Python internal, and with --json exactly one JSON object on
stdout. Most runs call the CLIs' ``main`` in this process (argparse exits included), which
is what the console scripts run; the last tests run the installed scripts themselves.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from dataclasses import dataclass
import json
from pathlib import Path
import re
import socket
import subprocess
from typing import Any

from conftest import executable, MAPS
from igwo_planner.cli import experiments as experiments_cli
from igwo_planner.cli import mission as mission_cli
from igwo_planner.cli import plan as plan_cli
from igwo_planner.cli.arguments import connection_url
from igwo_planner.mission import files
from igwo_planner.mission.items import compare_missions
from igwo_planner.planning.polyline import interpolate
from igwo_planner.testing.vehicle import FakeVehicle
from matplotlib.path import Path as Polygon
import numpy as np
import pytest

CLIS = {'igwo-plan': plan_cli, 'igwo-mission': mission_cli,
        'igwo-experiments': experiments_cli}
#: Python's words, which a user should never have to read.
INTERNALS = re.compile(r'Traceback|invalid literal|codec|\[Errno|KeyError|NoneType|'
                       r'object has no attribute|unexpected keyword|np\.float|__\w+__|'
                       r'Exception|Error:')
ORIGIN = ('47.3977', '8.5456', '488')
INPUT_FILES = {'map', 'path', 'from_json'}
OUTPUT_FILES = {'out', 'plot'}


@dataclass
class Outcome:
    """What a command did: exit code and both streams."""

    code: int
    stdout: str
    stderr: str


def _silent_port() -> int:
    """Return a UDP port on loopback that nobody answers on."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


def _closed_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


@pytest.fixture(scope='module')
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Give a directory holding a planned path (plan.json)."""
    root = tmp_path_factory.mktemp('cli')
    (root / 'plan.json').write_text(json.dumps(
        {'feasible': True, 'reason': 'NONE', 'path': [[1.0, 1.0], [5.0, 1.0], [5.0, 6.0]]}))
    return root


def _base(work: Path, prog: str, words: list[str]) -> list[str]:
    """Return a command line of `prog words` that is valid up to the work it starts."""
    link = ['--connection', f'udpout:127.0.0.1:{_silent_port()}', '--heartbeat-timeout',
            '0.2', '--quiet']
    demo = str(MAPS / 'demo.yaml')
    table = {
        ('igwo-plan',): [demo, '--start', '1', '1', '--goal', '19', '19', '--seed', '1'],
        ('igwo-mission', 'upload'): ['--path', str(work / 'plan.json'), '--origin', *ORIGIN,
                                     *link],
        ('igwo-mission', 'download'): ['--out', str(work / 'down.plan'), *link],
        ('igwo-mission', 'clear'): link,
        ('igwo-mission', 'set-current'): ['--seq', '0', *link],
        ('igwo-mission', 'export'): ['--path', str(work / 'plan.json'), '--format', 'wpl',
                                     '--out', str(work / 'x.wpl'), '--origin', *ORIGIN],
        ('igwo-mission', 'fence'): ['--map', demo, '--origin', *ORIGIN, '--start', '1', '1',
                                    '--max-vertices', '500', '--out', str(work / 'f.plan')],
        ('igwo-experiments', 'benchmarks'): ['--out', str(work / 'results'), '--quiet'],
        ('igwo-experiments', 'maps'): ['--out', str(work / 'results'), '--quiet'],
    }
    return list(words) + table[(prog, *words)]


def _commands() -> Iterator[tuple[str, list[str], argparse.ArgumentParser]]:
    """Yield (prog, subcommand words, parser) for every command of every CLI."""
    for prog, module in CLIS.items():
        parser = module.build_parser()
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            yield prog, [], parser
        for sub in subs:
            for name, child in sub.choices.items():
                yield prog, [name], child


COMMANDS = [(prog, words) for prog, words, _ in _commands()]
PARSERS = {(prog, *words): parser for prog, words, parser in _commands()}


def _ids(value: Any) -> str:
    return ' '.join(value) if isinstance(value, list) else str(value)


def _run(capsys: pytest.CaptureFixture[str], prog: str, argv: list[str]) -> Outcome:
    """Run a CLI's main in this process, as its console script does."""
    capsys.readouterr()
    try:
        code = CLIS[prog].main(argv)
    except SystemExit as stop:  # argparse: --help, refusals
        code = stop.code if isinstance(stop.code, int) else 1
    out = capsys.readouterr()
    return Outcome(code, out.out, out.err)


def _options(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in parser._actions if a.option_strings and a.dest != 'help']


def _has_json(prog: str, words: list[str]) -> bool:
    return any(a.dest == 'json' for a in _options(PARSERS[(prog, *words)]))


def _without(argv: list[str], flag: str, parser: argparse.ArgumentParser) -> list[str]:
    """Return argv without `flag` and its values (it is given again, badly, at the end)."""
    action = next((a for a in parser._actions if flag in a.option_strings), None)
    if action is None or flag not in argv:
        return argv
    i = argv.index(flag)
    width = 0 if action.nargs == 0 else action.nargs if isinstance(action.nargs, int) else 1
    return argv[:i] + argv[i + 1 + width:]


def _assert_refused(outcome: Outcome, prog: str, code: int, needle: str = '') -> str:
    """Check the rules for a command that did not succeed; return its error line."""
    assert outcome.code == code, (outcome.code, outcome.stderr)
    lines = outcome.stderr.strip().splitlines()
    assert len(lines) == 1, outcome.stderr
    assert lines[0].startswith(prog), lines[0]
    assert not INTERNALS.search(lines[0]), lines[0]
    assert needle in lines[0], (needle, lines[0])
    return lines[0]


def _assert_json_refusal(outcome: Outcome, code: int) -> dict:
    """With --json: stdout is exactly one JSON object saying what failed."""
    document = json.loads(outcome.stdout)  # one object and nothing else, or this raises
    assert isinstance(document, dict)
    assert document['success'] is False and document['exit_code'] == code == outcome.code
    assert document['reason'] and document['message']
    return document


# ------------------------------------------------------------------------------ --help

@pytest.mark.parametrize(('prog', 'words'), COMMANDS, ids=_ids)
def test_help_explains_every_flag_and_the_exit_codes(
        capsys: pytest.CaptureFixture[str], prog: str, words: list[str]) -> None:
    outcome = _run(capsys, prog, [*words, '--help'])
    assert outcome.code == 0 and outcome.stderr == ''
    text = ' '.join(outcome.stdout.split())
    assert re.search(r'Exit codes?: 0 [^.]*, 1 [^.]*, 2 bad input', text), text[-400:]
    for action in _options(PARSERS[(prog, *words)]):
        assert action.help and action.help != argparse.SUPPRESS, action.option_strings
        assert action.option_strings[-1] in outcome.stdout


def test_every_command_is_walked() -> None:
    """The walk finds each CLI's subcommands (a typo in the walk would check nothing)."""
    assert {' '.join(w) for p, w in COMMANDS if p == 'igwo-mission'} == {
        'upload', 'download', 'clear', 'set-current', 'export', 'fence'}
    assert {' '.join(w) for p, w in COMMANDS if p == 'igwo-experiments'} == {
        'benchmarks', 'maps'}


# ------------------------------------------------------------------------------ bad values

_CANDIDATES = ('abc', '', 'nan', 'inf', '-1', '0', '1e999', '300', '99999999999999999999',
               'udpout:1.2.3.4', 'tcp::5760', 'udpin:0.0.0.0:x', '/dev/no-such-tty', 'foo')


def _bad_values(action: argparse.Action) -> list[str]:
    """Return the values this option's own type or choices refuse (at most three)."""
    if action.choices is not None:
        return ['no-such-choice']
    if action.type is None or action.type is Path:
        return []
    refused = []
    for text in _CANDIDATES:
        try:
            action.type(text)
        except (argparse.ArgumentTypeError, ValueError, TypeError):
            refused.append(text)
    return refused[:3]


def _bad_value_cases() -> Iterator[tuple[str, list[str], str, str]]:
    for prog, words in COMMANDS:
        for action in _options(PARSERS[(prog, *words)]):
            for value in _bad_values(action):
                yield prog, words, action.option_strings[-1], value


BAD_VALUES = list(_bad_value_cases())


def test_bad_values_are_found_for_every_kind_of_option() -> None:
    flags = {(prog, flag) for prog, _, flag, _ in BAD_VALUES}
    for expected in [('igwo-plan', '--start'), ('igwo-plan', '--agents'),
                     ('igwo-plan', '--occupied-threshold'), ('igwo-plan', '--algorithm'),
                     ('igwo-mission', '--connection'), ('igwo-mission', '--altitude'),
                     ('igwo-mission', '--seq'), ('igwo-mission', '--target-system'),
                     ('igwo-experiments', '--runs'), ('igwo-experiments', '--jobs')]:
        assert expected in flags


@pytest.mark.parametrize(('prog', 'words', 'flag', 'value'), BAD_VALUES, ids=_ids)
def test_a_bad_value_is_one_line_exit_2_and_json_when_asked(
        capsys: pytest.CaptureFixture[str], work: Path, prog: str, words: list[str],
        flag: str, value: str) -> None:
    parser = PARSERS[(prog, *words)]
    action = next(a for a in parser._actions if flag in a.option_strings)
    width = action.nargs if isinstance(action.nargs, int) else 1
    argv = [*_without(_base(work, prog, words), flag, parser), flag, *([value] * width)]
    _assert_refused(_run(capsys, prog, argv), prog, 2, flag)
    if _has_json(prog, words):
        _assert_json_refusal(_run(capsys, prog, [*argv, '--json']), 2)


@pytest.mark.parametrize(('prog', 'words'), COMMANDS, ids=_ids)
def test_too_few_values_and_unknown_flags_are_refused(
        capsys: pytest.CaptureFixture[str], work: Path, prog: str, words: list[str]) -> None:
    parser = PARSERS[(prog, *words)]
    base = _base(work, prog, words)
    _assert_refused(_run(capsys, prog, [*base, '--no-such-flag']), prog, 2, '--no-such-flag')
    for action in _options(parser):
        if isinstance(action.nargs, int) and action.nargs > 1:
            flag = action.option_strings[-1]
            argv = [*_without(base, flag, parser), flag, '1']
            _assert_refused(_run(capsys, prog, argv), prog, 2, flag)


# ------------------------------------------------------------------------------ bad files

def _bad_inputs(root: Path) -> dict[str, Path]:
    """Files no input option accepts: missing, a directory, binary, empty, wrong content."""
    root.mkdir(exist_ok=True)
    (root / 'binary.yaml').write_bytes(b'\xff\xfe\x00\x81 not text')
    (root / 'empty.yaml').write_bytes(b'')
    (root / 'list.yaml').write_text('- a\n- list\n')
    (root / 'foreign.json').write_text('{"something": "else", "path": {"x": 1}}')
    (root / 'truncated.json').write_text('{"path": [[1, 2], [3,')
    return {'missing': root / 'nope.yaml', 'directory': root, 'binary': root / 'binary.yaml',
            'empty': root / 'empty.yaml', 'list': root / 'list.yaml',
            'foreign': root / 'foreign.json', 'truncated': root / 'truncated.json'}


def _file_options(prog: str, words: list[str]) -> Iterator[tuple[str | None, str]]:
    """Yield (flag or None for a positional, role) of every file argument."""
    for action in PARSERS[(prog, *words)]._actions:
        if action.dest in INPUT_FILES or (action.dest == 'map' and not action.option_strings):
            yield (action.option_strings[-1] if action.option_strings else None), 'input'
        elif action.dest in OUTPUT_FILES:
            role = 'directory' if prog == 'igwo-experiments' else 'output'
            yield action.option_strings[-1], role


FILE_CASES = [(prog, words, flag, role) for prog, words in COMMANDS
              for flag, role in _file_options(prog, words)]


def _with_file(argv: list[str], flag: str | None, value: Path, words: list[str],
               parser: argparse.ArgumentParser) -> list[str]:
    if flag is None:  # igwo-plan's MAP, the first word
        return [str(value), *argv[1:]]
    return [*_without(argv, flag, parser), flag, str(value)]


def test_every_file_option_is_found() -> None:
    found = {(prog, *words, flag) for prog, words, flag, _ in FILE_CASES}
    assert {('igwo-plan', None), ('igwo-plan', '--plot'), ('igwo-mission', 'upload', '--path'),
            ('igwo-mission', 'export', '--out'), ('igwo-mission', 'download', '--out'),
            ('igwo-mission', 'fence', '--map'), ('igwo-experiments', 'benchmarks',
                                                 '--from-json')} <= found


@pytest.mark.parametrize(('prog', 'words', 'flag', 'role'), FILE_CASES, ids=_ids)
def test_bad_files_are_one_line_exit_2_before_any_work(
        capsys: pytest.CaptureFixture[str], work: Path, prog: str, words: list[str],
        flag: str | None, role: str) -> None:
    parser = PARSERS[(prog, *words)]
    base = _base(work, prog, words)
    if role == 'input':
        cases = _bad_inputs(work / 'bad')
    elif role == 'output':
        cases = {'directory': work, 'no parent': work / 'no' / 'such' / 'dir' / 'x.plan'}
        if flag == '--plot':
            cases['no picture format'] = work / 'plot.yaml'
    else:
        (work / 'a-file').write_text('')
        cases = {'a file': work / 'a-file'}
    for what, value in cases.items():
        argv = _with_file(base, flag, value, words, parser)
        # A vehicle command must refuse before the link: its silent port would make it exit 1.
        outcome = _run(capsys, prog, argv)
        _assert_refused(outcome, prog, 2)
        assert str(value) in outcome.stderr or str(value.name) in outcome.stderr, what
        if _has_json(prog, words):
            _assert_json_refusal(_run(capsys, prog, [*argv, '--json']), 2)


def test_a_map_error_names_the_yaml_and_the_resolved_image(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    (tmp_path / 'sub').mkdir()
    yaml_path = tmp_path / 'sub' / 'm.yaml'
    yaml_path.write_text('image: ../pictures/m.pgm\nresolution: 1\norigin: [0, 0, 0]\n'
                         'negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n')
    for prog, argv in [('igwo-plan', [str(yaml_path), '--start', '0', '0', '--goal', '1', '1']),
                       ('igwo-mission', ['fence', '--map', str(yaml_path), '--origin', *ORIGIN,
                                         '--start', '0', '0', '--out', str(tmp_path / 'f.plan')])]:
        line = _assert_refused(_run(capsys, prog, argv), prog, 2)
        assert str(yaml_path) in line and str(tmp_path / 'pictures' / 'm.pgm') in line


# ------------------------------------------------------------------------------ links

MALFORMED_LINKS = ['udpout:127.0.0.1', 'udpout:127.0.0.1:70000', 'tcp:localhost:port',
                   'serial', '/dev/no-such-device', 'http://127.0.0.1:14540']
VEHICLE_COMMANDS = [(p, w) for p, w in COMMANDS if p == 'igwo-mission'
                    and any(a.dest == 'connection' for a in PARSERS[(p, *w)]._actions)
                    and w != ['export']]


@pytest.mark.parametrize(('prog', 'words'), VEHICLE_COMMANDS, ids=_ids)
def test_connections_malformed_exit_2_unreachable_exit_1(
        capsys: pytest.CaptureFixture[str], work: Path, prog: str, words: list[str]) -> None:
    parser = PARSERS[(prog, *words)]
    base = _without(_base(work, prog, words), '--connection', parser)
    if words == ['fence']:
        base = _without(base, '--out', parser)
    for url in MALFORMED_LINKS:
        outcome = _run(capsys, prog, [*base, '--connection', url, '--json'])
        _assert_refused(outcome, prog, 2, '--connection')
        _assert_json_refusal(outcome, 2)
    for url in (f'udpout:127.0.0.1:{_silent_port()}', f'tcp:127.0.0.1:{_closed_tcp_port()}'):
        outcome = _run(capsys, prog, [*base, '--connection', url, '--json'])
        line = _assert_refused(outcome, prog, 1)
        assert 'failed' in line and ('HEARTBEAT' in line or 'refused' in line), line
        _assert_json_refusal(outcome, 1)


def test_connection_strings_that_parse() -> None:
    for url in ('udpin:0.0.0.0:14550', 'udpout:127.0.0.1:14540', 'tcp:localhost:5760',
                'udp:0.0.0.0:0', 'COM3'):
        assert connection_url(url) == url


# ------------------------------------------------------------------------------ success, JSON

def _one_json(outcome: Outcome) -> dict:
    assert outcome.code == 0, outcome.stderr
    document = json.loads(outcome.stdout)
    assert document['success'] is True and document['exit_code'] == 0
    return document


def test_offline_commands_print_one_json_object(
        capsys: pytest.CaptureFixture[str], work: Path, tmp_path: Path) -> None:
    plan = _one_json(_run(capsys, 'igwo-plan', [*_base(work, 'igwo-plan', []), '--json']))
    assert plan['feasible'] is True and len(plan['path']) >= 2
    export = _one_json(_run(capsys, 'igwo-mission', [
        'export', '--path', str(work / 'plan.json'), '--format', 'plan', '--out',
        str(tmp_path / 'm.plan'), '--origin', *ORIGIN, '--json']))
    assert export['items'] == 3 and export['home'] == [float(v) for v in ORIGIN]
    fence = _one_json(_run(capsys, 'igwo-mission', [
        *_base(work, 'igwo-mission', ['fence']), '--json']))
    assert 'fence of' in fence['message']


def test_vehicle_commands_print_one_json_object_and_set_current_checks_the_count(
        capsys: pytest.CaptureFixture[str], work: Path, tmp_path: Path) -> None:
    quick = ['--quiet', '--timeout', '0.3', '--json']
    with FakeVehicle() as vehicle:
        link = ['--connection', vehicle.connection, *quick]
        upload = _one_json(_run(capsys, 'igwo-mission', [
            'upload', '--path', str(work / 'plan.json'), '--origin', *ORIGIN, *link]))
        assert upload['items'] == len(vehicle.mission) == 3 and upload['verified']
        down = tmp_path / 'down.plan'
        result = _one_json(_run(capsys, 'igwo-mission', [
            'download', '--out', str(down), '--origin', *ORIGIN, *link]))
        assert result['items'] == 3 and result['home'] == [float(v) for v in ORIGIN]
        assert compare_missions(files.read_plan(down)[0], vehicle.mission) == []
        # Without --origin: the vehicle's HOME_POSITION; this one sends none, and says so.
        result = _one_json(_run(capsys, 'igwo-mission', ['download', '--out', str(down),
                                                         *link]))
        assert result['message'].endswith(f'{down} as it was: the vehicle sent no '
                                          'HOME_POSITION') and result['home'][2] == 488.0
        fresh = tmp_path / 'fresh.plan'
        result = _one_json(_run(capsys, 'igwo-mission', ['download', '--out', str(fresh),
                                                         *link]))
        assert "the first item's position: the vehicle sent no HOME_POSITION" in (
            result['message'])
        first = vehicle.mission[0]
        assert json.loads(fresh.read_text())['mission']['plannedHomePosition'][:2] == [
            first.x / 1e7, first.y / 1e7]
        current = _one_json(_run(capsys, 'igwo-mission', ['set-current', '--seq', '2', *link]))
        assert current['count'] == 3
        assert any(m.get_type() == 'MISSION_SET_CURRENT' and m.seq == 2
                   for m in vehicle.received)
        beyond = _run(capsys, 'igwo-mission', ['set-current', '--seq', '3', *link])
        _assert_refused(beyond, 'igwo-mission', 2, "beyond the vehicle's mission of 3 items")
        _assert_json_refusal(beyond, 2)
        assert sum(m.get_type() == 'MISSION_SET_CURRENT' for m in vehicle.received) == 1
        cleared = _one_json(_run(capsys, 'igwo-mission', ['clear', *link]))
        assert cleared['type'] == 'mission' and vehicle.mission == []


# ------------------------------------------------------------------------------ up front

def test_options_a_command_cannot_apply_are_refused(
        capsys: pytest.CaptureFixture[str], work: Path, tmp_path: Path) -> None:
    mission = tmp_path / 'm.plan'
    _one_json(_run(capsys, 'igwo-mission', [
        'export', '--path', str(work / 'plan.json'), '--format', 'plan', '--out', str(mission),
        '--origin', *ORIGIN, '--json']))
    for extra in (['--altitude', '30'], ['--origin', *ORIGIN], ['--takeoff'], ['--rtl'],
                  ['--hold', '2'], ['--no-simplify']):
        out = tmp_path / 'x.waypoints'
        outcome = _run(capsys, 'igwo-mission', ['export', '--path', str(mission), '--format',
                                                'wpl', '--out', str(out), *extra])
        _assert_refused(outcome, 'igwo-mission', 2, extra[0])
        assert not out.exists()
    outcome = _run(capsys, 'igwo-mission', ['export', '--path', str(work / 'plan.json'),
                                            '--format', 'wpl', '--out', str(tmp_path / 'y'),
                                            '--origin', *ORIGIN, '--takeoff-altitude', '5'])
    _assert_refused(outcome, 'igwo-mission', 2, '--takeoff')
    outcome = _run(capsys, 'igwo-experiments', ['benchmarks', '--from-json',
                                                str(work / 'plan.json'), '--runs', '3'])
    _assert_refused(outcome, 'igwo-experiments', 2, '--runs')
    upload = _base(work, 'igwo-mission', ['upload'])
    for extra, flag in ((['--baud', '115200'], '--baud'), (['--accept-unsigned'],
                                                           '--accept-unsigned'),
                        (['--no-simplify', '--simplify-tolerance', '0.5'],
                         '--simplify-tolerance')):
        # Refused before the link: the silent port of the base line would make it exit 1.
        _assert_refused(_run(capsys, 'igwo-mission', [*upload, *extra]), 'igwo-mission', 2,
                        flag)


def _a_good_value(action: argparse.Action) -> list[str]:
    """Return the words of a value other than the default that the option's type accepts."""
    if action.nargs == 0:
        return []
    for text in ('2', 'udpout:127.0.0.1:14550', 'ab' * 32):
        try:
            if action.type(text) != action.default:
                return [text]
        except (argparse.ArgumentTypeError, ValueError):
            pass
    raise AssertionError(f'no good value for {action.option_strings}')


def test_a_fence_written_with_its_origin_refuses_every_link_option(
        capsys: pytest.CaptureFixture[str], work: Path, tmp_path: Path) -> None:
    """A fence --out with --origin asks no vehicle: a link option would go unused."""
    parser = PARSERS[('igwo-mission', 'fence')]
    [link] = [g for g in parser._action_groups if g.title == 'link']
    out = tmp_path / 'f.plan'
    base = [*_base(work, 'igwo-mission', ['fence'])[:-1], str(out)]
    assert len(link._group_actions) > 10   # the walk found the link options
    for action in link._group_actions:
        flag = action.option_strings[0]
        outcome = _run(capsys, 'igwo-mission', [*base, flag, *_a_good_value(action)])
        _assert_refused(outcome, 'igwo-mission', 2, flag)
        assert not out.exists()
    _assert_json_refusal(_run(capsys, 'igwo-mission', [*base, '--retries', '2', '--json']), 2)
    assert _run(capsys, 'igwo-mission', base).code == 0 and out.exists()


def test_a_foreign_report_json_is_one_line(
        capsys: pytest.CaptureFixture[str], work: Path) -> None:
    for content in ('{"protocol": {"runs": 1}, "records": [], "wall_time_s": 0}', '[1, 2]',
                    '{"protocol": 3, "records": 4, "wall_time_s": "x"}'):
        (work / 'report.json').write_text(content)
        outcome = _run(capsys, 'igwo-experiments', ['benchmarks', '--from-json',
                                                    str(work / 'report.json'), '--out',
                                                    str(work / 'results')])
        _assert_refused(outcome, 'igwo-experiments', 2, 'not a benchmarks.json')


# ------------------------------------------------------------------------------ user files

def test_nothing_the_user_wrote_is_destroyed(capsys: pytest.CaptureFixture[str], work: Path,
                                             tmp_path: Path) -> None:
    both = tmp_path / 'both.plan'
    mission = ['export', '--path', str(work / 'plan.json'), '--format', 'plan', '--out',
               str(both), '--origin', *ORIGIN]
    fence = [*_base(work, 'igwo-mission', ['fence'])[:-1], str(both)]
    assert _run(capsys, 'igwo-mission', mission).code == 0
    items = files.read_plan(both)[0]
    assert _run(capsys, 'igwo-mission', fence).code == 0   # the fence joins the mission
    polygons = files.read_plan_fence(both)
    assert polygons and compare_missions(files.read_plan(both)[0], items) == []
    assert _run(capsys, 'igwo-mission', [*mission, '--altitude', '25']).code == 0
    assert files.read_plan_fence(both) == polygons          # and stays with a new mission
    assert [item.z for item in files.read_plan(both)[0]] == [25.0] * len(items)
    document = json.loads(both.read_text())
    assert document['mission']['plannedHomePosition'] == [float(v) for v in ORIGIN]
    for name, content in (('notes.plan', b'my notes\n'), ('broken.plan', b'{"fileType": '),
                          ('other.plan', b'{"fileType": "Layout"}')):
        target = tmp_path / name
        target.write_bytes(content)
        for argv in ([*mission[:-5], str(target), *mission[-4:]], [*fence[:-1], str(target)]):
            _assert_refused(_run(capsys, 'igwo-mission', argv), 'igwo-mission', 2, 'not a .plan')
            assert target.read_bytes() == content


# ------------------------------------------------------------------------------ defaults

def _inside(points: np.ndarray, polygon: list[list[float]]) -> np.ndarray:
    return Polygon(np.asarray(polygon)).contains_points(points)


@pytest.mark.parametrize(('name', 'start', 'goal'), [
    ('demo', (1.0, 1.0), (19.0, 19.0)), ('depot', (2.0, 2.0), (27.0, 13.0))])
def test_a_default_path_lies_inside_the_default_fence(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, name: str,
        start: tuple[float, float], goal: tuple[float, float]) -> None:
    """igwo-plan's defaults and igwo-mission fence's defaults agree on the same map."""
    yaml_path = str(MAPS / f'{name}.yaml')
    xy = [str(v) for v in start]
    plan = _one_json(_run(capsys, 'igwo-plan', [
        yaml_path, '--start', *xy, '--goal', *map(str, goal), '--seed', '2', '--json']))
    (tmp_path / 'plan.json').write_text(json.dumps(plan))
    out = tmp_path / 'both.plan'
    assert _run(capsys, 'igwo-mission', ['fence', '--map', yaml_path, '--origin', *ORIGIN,
                                         '--start', *xy, '--max-vertices', '5000', '--out',
                                         str(out)]).code == 0
    assert _run(capsys, 'igwo-mission', ['export', '--path', str(tmp_path / 'plan.json'),
                                         '--format', 'plan', '--out', str(out), '--origin',
                                         *ORIGIN, '--no-simplify']).code == 0
    items = files.read_plan(out)[0]
    corners = np.array([[item.x / 1e7, item.y / 1e7] for item in items])
    assert len(corners) == len(plan['path'])
    points = interpolate(corners, 1e-7)  # about 1 cm; a tangent plane: straight in degrees
    fence = json.loads(out.read_text())['geoFence']['polygons']
    inclusions = [p['polygon'] for p in fence if p['inclusion']]
    exclusions = [p['polygon'] for p in fence if not p['inclusion']]
    assert len(inclusions) == 1 and exclusions
    assert _inside(points, inclusions[0]).all()
    for polygon in exclusions:
        assert not _inside(points, polygon).any()


# ------------------------------------------------------------------------------ scripts

@pytest.mark.parametrize('prog', list(CLIS))
def test_the_installed_scripts_follow_the_rules(prog: str, tmp_path: Path) -> None:
    """The console scripts behave as ``main`` does: help, a refusal, a non-UTF-8 name."""
    done = subprocess.run([executable(prog), '--help'], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0 and 'Exit code' in done.stdout
    odd = tmp_path / 'caf\udce9'   # a name that is not UTF-8 (byte 0xe9), as argv gives it
    argv = {'igwo-plan': [str(odd), '--start', '0', '0', '--goal', '1', '1', '--json'],
            'igwo-mission': ['export', '--path', str(odd), '--format', 'wpl', '--out',
                             str(tmp_path / 'x'), '--json'],
            'igwo-experiments': ['benchmarks', '--from-json', str(odd)]}[prog]
    done = subprocess.run([executable(prog), *argv], capture_output=True, timeout=60,
                          env={'PATH': '/usr/bin:/bin', 'MPLBACKEND': 'Agg'})
    stderr = done.stderr.decode('utf-8', errors='replace')
    assert done.returncode == 2, stderr
    assert len(stderr.strip().splitlines()) == 1 and not INTERNALS.search(stderr), stderr
    if '--json' in argv:
        assert json.loads(done.stdout)['exit_code'] == 2
