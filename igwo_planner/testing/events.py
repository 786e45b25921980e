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
What a harness vehicle reports: events (dicts) that a test waits for in order.

A test asserts on the order of events ("reached 1 before reached 2", "paused, then no
movement"), never on wall-clock bounds, so every vehicle of the harness reports the same
way: an :class:`EventLog` that keeps every event (``events``) and hands them out in order
to :meth:`EventLog.wait`, which skips the ones of other kinds. A vehicle in a thread writes
to its log directly; a vehicle in a child process writes one JSON object per line on
stdout, and :class:`EventProcess` reads them into its log, so a test reads both alike.
"""

from __future__ import annotations

from collections.abc import Callable
import contextlib
import json
import os
from pathlib import Path
import queue
import signal
import subprocess
import sys
import threading
import time

from igwo_planner.testing.processes import spawn

#: The event an EventLog hands out once it is closed (the child exited).
EXIT = 'exit'


class EventLog:
    """
    Every event so far (``events``) and a cursor that :meth:`wait` moves forward.

    Thread-safe: the writer (a vehicle's thread, or a child's stdout reader) and the test's
    thread share it.
    """

    def __init__(self, source: str = 'vehicle') -> None:
        """``source`` names the writer in the timeout messages."""
        self.source = source
        self.events: list[dict] = []
        self._queue: queue.Queue = queue.Queue()
        self._lock = threading.Lock()

    def append(self, record: dict) -> None:
        """Add one event."""
        with self._lock:
            self.events.append(record)
        self._queue.put(record)

    def close(self) -> None:
        """Mark the end: waits from now on fail at once instead of running out their time."""
        self._queue.put({'event': EXIT})

    def of(self, kind: str) -> list[dict]:
        """Return every event of ``kind`` so far, whether waited for or not."""
        with self._lock:
            return [record for record in self.events if record.get('event') == kind]

    def wait(self, kind: str, timeout: float = 10.0,
             predicate: Callable[[dict], bool] | None = None) -> dict:
        """Return the next event of ``kind`` (after those already taken); TimeoutError if none."""
        deadline = time.monotonic() + timeout
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError(f'no {kind!r} event from the {self.source} in {timeout} s')
            try:
                record = self._queue.get(timeout=remaining)
            except queue.Empty:
                continue
            if record.get('event') == EXIT:
                self._queue.put(record)
                raise TimeoutError(f'the {self.source} exited before a {kind!r} event')
            if record.get('event') == kind and (predicate is None or predicate(record)):
                return record


class EventProcess:
    """
    A harness program (``python -m MODULE``) as a child process, its JSON lines in ``log``.

    Started with :func:`~igwo_planner.testing.processes.spawn`: it dies with its parent.
    The program prints ``{"event": "ready", ...}`` once it serves; :meth:`start` waits for
    it and hands it to :meth:`on_ready`. ``stop()`` (also on leaving ``with``) sends SIGTERM
    and kills after ``grace`` seconds; it is safe to call more than once. A subclass names
    ``module`` and builds its flags in :meth:`arguments`.
    """

    module = ''
    #: What the program is called in errors.
    source = 'process'

    def __init__(self, log_path: str | Path | None = None, env: dict | None = None) -> None:
        """Remember where its stderr goes (``log_path``, else nowhere) and its environment."""
        self.log_path = Path(log_path) if log_path else None
        self.env = env
        self.process: subprocess.Popen | None = None
        self.log = EventLog(self.source)
        self._reader: threading.Thread | None = None
        self._stderr = None

    @property
    def events(self) -> list[dict]:
        """Return every event so far."""
        return self.log.events

    def arguments(self) -> list[str]:
        """Return the program's command-line flags."""
        return []

    def on_ready(self, record: dict) -> None:
        """Take what the program said when ready (its port, its device)."""

    def start(self, timeout: float = 15.0) -> EventProcess:
        """Launch and wait for the 'ready' line; raise RuntimeError if it does not come."""
        cmd = [sys.executable, '-m', self.module, *self.arguments()]
        if self.log_path is not None:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            self._stderr = open(self.log_path, 'a', encoding='utf-8')  # noqa: SIM115
        self.process = spawn(
            cmd, stdout=subprocess.PIPE, stderr=self._stderr or subprocess.DEVNULL, text=True,
            env=self.env)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        try:
            ready = self.wait_event('ready', timeout=timeout)
        except TimeoutError:
            self.stop()
            raise RuntimeError(f'the {self.source} did not start') from None
        self.on_ready(ready)
        return self

    def _read(self) -> None:
        assert self.process is not None and self.process.stdout is not None
        for line in self.process.stdout:
            line = line.strip()
            if not line.startswith('{'):
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                continue
            self.log.append(record)
        self.log.close()

    def wait_event(self, kind: str, timeout: float = 10.0,
                   predicate: Callable[[dict], bool] | None = None) -> dict:
        """Return the next event of ``kind`` (after those already taken); TimeoutError if none."""
        return self.log.wait(kind, timeout, predicate)

    def alive(self) -> bool:
        """Whether the process is running."""
        return self.process is not None and self.process.poll() is None

    def kill(self) -> None:
        """SIGKILL the process group at once (a crash, for fault tests)."""
        if self.alive():
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(timeout=5)

    def stop(self, grace: float = 3.0) -> int | None:
        """SIGTERM, then SIGKILL after ``grace`` s; return the exit code."""
        if self.process is None:
            return None
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, signal.SIGTERM)
                self.process.wait(timeout=grace)
            except (subprocess.TimeoutExpired, ProcessLookupError):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=5)
        if self._reader is not None:
            self._reader.join(timeout=2)
        if self.process.stdout is not None:
            self.process.stdout.close()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None
        return self.process.returncode

    def __enter__(self) -> EventProcess:
        """Start unless started."""
        return self if self.process is not None else self.start()

    def __exit__(self, *exc: object) -> None:
        """Stop."""
        self.stop()


def run_until_signalled(serve: Callable[[threading.Event], int]) -> int:
    """Run ``serve(stop)`` with SIGINT and SIGTERM setting ``stop``: a clean end on either."""
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    return serve(stop)
