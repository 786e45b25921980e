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
Command-line input shared by the igwo-* CLIs: the parser, the argument types, bad input.

Every CLI reports bad input the same way: one line on stderr, no traceback, exit code
:data:`EXIT_BAD_INPUT`. argparse refusals go through :class:`Parser`; input found bad
after parsing (an unreadable file, an option the core refuses) is a :class:`BadInputError`
that the CLI's ``main`` prints with :func:`one_line`.
"""

import argparse
from collections.abc import Callable
import math
import sys
from typing import NoReturn

EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 1, 2, 130


class BadInputError(Exception):
    """Input a CLI refuses after parsing (exit code 2)."""


def one_line(message: object) -> str:
    """Return ``message`` as one line: runs of white space, newlines included, become one."""
    return ' '.join(str(message).split())


def run_command(prog: str, run: Callable[[], int],
                failures: tuple[type[Exception], ...] = (), what: str = '') -> int:
    """
    Return ``run()``'s exit code, or report why it ended early as one line on stderr.

    Bad input is ``PROG: error: ...`` (:data:`EXIT_BAD_INPUT`); an exception of
    `failures` (the operation was tried and failed) ``PROG: WHAT failed: ...``
    (:data:`EXIT_FAILED`); Ctrl-C ``PROG: interrupted`` (:data:`EXIT_INTERRUPTED`).
    """
    try:
        return run()
    except BadInputError as exc:
        print(f'{prog}: error: {one_line(exc)}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except failures as exc:
        print(f'{prog}: {what} failed: {one_line(exc)}', file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print(f'{prog}: interrupted', file=sys.stderr)
        return EXIT_INTERRUPTED


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr, exit code 2."""

    #: Appended to every error line (a CLI whose usage is long points to --help instead).
    hint = ''

    def error(self, message: str) -> NoReturn:
        """Print ``PROG: error: MESSAGE`` (one line, without the usage block) and exit 2."""
        self.exit(EXIT_BAD_INPUT, f'{self.prog}: error: {one_line(message)}{self.hint}\n')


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
