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
Command-line input and output shared by the igwo-* CLIs: the parser, argument types, errors.

The rules every command follows (docs/CONTRIBUTING.md, test/test_cli_rules.py checks them
on every subcommand):

- an error is one line on stderr, ``PROG: error: ...`` for bad input (exit
  :data:`EXIT_BAD_INPUT`), ``PROG: WHAT failed: ...`` when the operation was tried and
  failed (:data:`EXIT_FAILED`), in the CLI's own words: never a traceback, never a Python
  internal such as ``[Errno 2]`` or a codec name;
- with ``--json``, stdout is exactly one JSON object whatever the outcome: on failure
  ``success`` false, ``reason``, ``message`` and ``exit_code`` (the text line still goes to
  stderr), so that a script can parse every outcome;
- input that can be checked before any work is checked first (:func:`output_file`,
  :func:`connection_url`, the argument types here).

argparse refusals go through :class:`Parser`; input found bad after parsing is a
:class:`BadInputError`; :func:`run_command` turns both, and the failures a command names,
into the line and the JSON object.
"""

import argparse
from collections.abc import Callable, Sequence
import json
import math
import os
from pathlib import Path
import re
import sys
from typing import Any, ClassVar, NoReturn

from igwo_planner.grid_defaults import INFLATION_RADIUS, OCCUPIED_THRESHOLD

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
#: The exit-code paragraph of every --help; a command with other codes writes its own.
EXIT_CODES = ('Exit codes: 0 success, 1 the operation was tried and failed, 2 bad input '
              '(refused before any work), 130 interrupted. Errors are one line on stderr.')
_ERRNO = re.compile(r'\[Errno -?\d+\]\s*')


class BadInputError(Exception):
    """Input a CLI refuses after parsing (exit code 2)."""


def one_line(message: object) -> str:
    """
    Return ``message`` as one line in the user's terms.

    Runs of white space, newlines included, become one space; the ``[Errno N]`` prefix that
    OSError texts carry (from pymavlink or the socket layer) is dropped: the words after it
    say what happened.
    """
    return ' '.join(_ERRNO.sub('', str(message)).split())


def wants_json(words: Sequence[str]) -> bool:
    """Return whether the command line asks for ``--json`` (or an abbreviation of it)."""
    return any(len(word) > 3 and '--json'.startswith(word) for word in words)


def failure_document(reason: str, message: str, exit_code: int,
                     extra: dict[str, Any] | None = None) -> str:
    """Return the one JSON object a ``--json`` command prints when it fails."""
    return json.dumps({**(extra or {}), 'success': False, 'reason': reason,
                       'message': message, 'exit_code': exit_code})


def emit(text: str) -> None:
    """Print `text` (a result) to stdout; a closed pipe (``... | head``) is not an error."""
    try:
        print(text, flush=True)
    except BrokenPipeError:  # nobody reads: drop the rest instead of failing at exit
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


def run_command(prog: str, run: Callable[[], int], failures: tuple[type[Exception], ...] = (),
                what: str = '', json_output: bool = False,
                json_extra: dict[str, Any] | None = None,
                bad_input: tuple[type[Exception], ...] = ()) -> int:
    """
    Return ``run()``'s exit code, or report why it ended early.

    Bad input (:class:`BadInputError` or an exception of `bad_input`, such as a file
    format's error) is ``PROG: error: ...`` (:data:`EXIT_BAD_INPUT`); an exception of
    `failures` (the operation was tried and failed) ``PROG: WHAT failed: ...``
    (:data:`EXIT_FAILED`); Ctrl-C ``PROG: interrupted`` (:data:`EXIT_INTERRUPTED`). Any
    other exception is a bug, still reported in one line (``internal error``, exit 1)
    rather than as a traceback. With `json_output` the outcome is also one JSON object on
    stdout (:func:`failure_document`, with `json_extra` merged in, e.g. igwo-plan's
    ``feasible``).
    """
    _tolerate_unencodable_output()
    try:
        return run()
    except (BadInputError, *bad_input) as exc:
        reason, code, line = 'BAD_INPUT', EXIT_BAD_INPUT, f'error: {one_line(exc)}'
    except failures as exc:
        reason, code, line = 'FAILED', EXIT_FAILED, f'{what} failed: {one_line(exc)}'
    except KeyboardInterrupt:
        reason, code, line = 'INTERRUPTED', EXIT_INTERRUPTED, 'interrupted'
    except Exception as exc:  # the last resort: one line, never a traceback
        reason, code = 'INTERNAL_ERROR', EXIT_FAILED
        line = f'internal error, please report it: {type(exc).__name__}: {one_line(exc)}'
    print(f'{prog}: {line}', file=sys.stderr)
    if json_output:
        emit(failure_document(reason, line, code, json_extra))
    return code


def _tolerate_unencodable_output() -> None:
    """
    Let a file name that is not valid UTF-8 be printed instead of raising.

    argv carries such names as surrogate escapes; stdout's strict encoder would turn the
    'wrote FILE' line into a UnicodeEncodeError. Backslash escapes show the bytes instead.
    """
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, 'reconfigure', None)
        if reconfigure is not None:
            reconfigure(errors='backslashreplace')


class Parser(argparse.ArgumentParser):
    """
    An ArgumentParser whose errors are one line on stderr, exit code 2.

    With ``--json`` on the command line the refusal is also a JSON object on stdout, as
    :func:`run_command` prints it for errors found later. Every parser ends its --help with
    :data:`EXIT_CODES` unless it is given another epilog.
    """

    #: Appended to every error line (a CLI whose usage is long points to --help instead).
    hint = ''
    #: Merged into the JSON object of a refusal (igwo-plan adds ``feasible``: false).
    json_extra: ClassVar[dict[str, Any]] = {}

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Add the exit-code epilog unless the parser has its own."""
        kwargs.setdefault('epilog', EXIT_CODES)
        super().__init__(*args, **kwargs)
        self._json = False

    def parse_known_args(self, args: Sequence[str] | None = None,
                         namespace: argparse.Namespace | None = None
                         ) -> tuple[argparse.Namespace, list[str]]:
        """Remember whether ``--json`` was asked for, so that a refusal is JSON too."""
        words = sys.argv[1:] if args is None else list(args)
        self._json = wants_json(words)
        return super().parse_known_args(args, namespace)

    def error(self, message: str) -> NoReturn:
        """Print ``PROG: error: MESSAGE`` (one line, without the usage block) and exit 2."""
        line = f'error: {one_line(message)}{self.hint}'
        if self._json:
            emit(failure_document('BAD_INPUT', line, EXIT_BAD_INPUT, self.json_extra))
        self.exit(EXIT_BAD_INPUT, f'{self.prog}: {line}\n')


def finite(text: str) -> float:
    """Argument type: a finite float (NaN and infinities are refused)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'not a finite number: {text!r}')
    return value


def non_negative(text: str) -> float:
    """Argument type: a finite float >= 0."""
    value = finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be >= 0, got {value:g}')
    return value


def positive(text: str) -> float:
    """Argument type: a finite float > 0."""
    value = finite(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {value:g}')
    return value


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not an integer: {text!r}') from None


def non_negative_int(text: str) -> int:
    """Argument type: an integer >= 0 (a seed, a sequence number, a count)."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be >= 0, got {value}')
    return value


def positive_int(text: str) -> int:
    """Argument type: an integer >= 1 (agents, iterations, runs)."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f'must be >= 1, got {value}')
    return value


def at_least(low: int) -> Callable[[str], int]:
    """Argument type: an integer >= ``low`` (e.g. 3 agents: every optimizer needs three)."""
    def parse(text: str) -> int:
        value = _integer(text)
        if value < low:
            raise argparse.ArgumentTypeError(f'must be >= {low}, got {value}')
        return value
    return parse


def int_in(low: int, high: int) -> Callable[[str], int]:
    """Argument type: an integer in ``low..high`` (a threshold, an id, a baud rate)."""
    def parse(text: str) -> int:
        value = _integer(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f'must be {low}..{high}, got {value}')
        return value
    return parse


def add_grid_options(parser: argparse.ArgumentParser, inflation: str,
                     unknown_is_free: str) -> None:
    """
    Add the grid settings of the planner node, with its defaults (grid_defaults).

    ``--inflation`` (metres), ``--occupied-threshold``, ``--unknown-is-free``: one set of
    flags and defaults wherever a map becomes a grid, so the tools agree on the obstacles.
    `inflation` and `unknown_is_free` say what the flag means to this command.
    """
    parser.add_argument('--inflation', type=non_negative, default=INFLATION_RADIUS,
                        metavar='M', help=f'{inflation} (default {INFLATION_RADIUS:g} m, in '
                        'every tool and the nodes)')
    parser.add_argument('--occupied-threshold', type=int_in(1, 100),
                        default=OCCUPIED_THRESHOLD, metavar='P',
                        help='occupancy (1-100) from which a cell is an obstacle (default '
                             f'{OCCUPIED_THRESHOLD}, as the planner node)')
    parser.add_argument('--unknown-is-free', action='store_true', help=unknown_is_free)


_CONNECTION = re.compile(r'^(udpin|udpout|udp|udpbcast|tcp|tcpin):(?P<host>[^:]+):'
                         r'(?P<port>[^:]+)$')


def connection_url(text: str) -> str:
    """
    Argument type: a pymavlink connection string, checked as far as it can be offline.

    ``udpin:``/``udpout:``/``udp:``/``udpbcast:``/``tcp:``/``tcpin:`` ``HOST:PORT`` with a
    port 1..65535 (0 for the listening kinds: any port), or a serial device that exists
    (``/dev/...``, ``COMn``). pymavlink itself reads anything else as a serial port or a log
    file, so that a typo would surface later as an unrelated low-level error.
    """
    match = _CONNECTION.match(text)
    if match is not None:
        port = match['port']
        if not port.isdigit() or not (0 if text.startswith(('udpin', 'tcpin', 'udp:'))
                                      else 1) <= int(port) <= 65535:
            raise argparse.ArgumentTypeError(f'{text!r}: the port must be a number 1..65535, '
                                             f'got {port!r}')
        return text
    if text.startswith(('udpin:', 'udpout:', 'udp:', 'udpbcast:', 'tcp:', 'tcpin:')):
        raise argparse.ArgumentTypeError(f'{text!r} is not KIND:HOST:PORT (e.g. '
                                         'udpout:127.0.0.1:14540)')
    if re.fullmatch(r'COM\d+', text):
        return text
    if text.startswith('/dev/'):
        if not os.path.exists(text):
            raise argparse.ArgumentTypeError(f'no serial device {text}')
        return text
    raise argparse.ArgumentTypeError(
        f'{text!r} is not a connection: use udpin:HOST:PORT, udpout:HOST:PORT, '
        'tcp:HOST:PORT or a serial device such as /dev/ttyUSB0')


def input_file(path: Path, flag: str) -> Path:
    """Return `path` if it is a readable regular file; else BadInputError naming `flag`."""
    if not path.exists():
        raise BadInputError(f'{flag} {path}: no such file')
    if path.is_dir():
        raise BadInputError(f'{flag} {path} is a directory, not a file')
    if not os.access(path, os.R_OK):
        raise BadInputError(f'{flag} {path}: permission denied')
    return path


def output_file(path: Path, flag: str) -> Path:
    """
    Return `path` if a file can be written there; else BadInputError naming `flag`.

    Checked before the work whose result it holds, so that a typo in the output name does
    not cost a plan or a download.
    """
    if path.is_dir():
        raise BadInputError(f'{flag} {path} is a directory; give a file name')
    parent = path.resolve().parent
    if not parent.is_dir():
        raise BadInputError(f'{flag} {path}: no directory {parent}')
    if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise BadInputError(f'{flag} {path}: permission denied')
    return path


def output_directory(path: Path, flag: str) -> Path:
    """Return `path` if it is, or can be made, a directory; else BadInputError."""
    if path.exists() and not path.is_dir():
        raise BadInputError(f'{flag} {path} is a file, not a directory')
    existing = path.resolve()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir() or not os.access(existing, os.W_OK):
        raise BadInputError(f'{flag} {path}: cannot create a directory under {existing}')
    return path
