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
A killed test run leaves no node or autopilot behind.

A test run started here (test/orphan_runner.py in its own pytest process, through this
checkout's conftest) starts a planner node and a MAVSDK autopilot, then is SIGKILLed: no
teardown, no atexit, no signal handler runs. Every process that carries the run's unique
marker in its environment must be gone within a few seconds, found by pid and by a scan of
/proc. Two ways to kill: the pytest process itself, and its parent while pytest runs as
under ``make test`` (a shell that waits for it stands in for make), which pytest must not
outlive either.
"""

from __future__ import annotations

import contextlib
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
import uuid

from conftest import ROOT
from igwo_planner.testing.processes import spawn
import pytest

pytestmark = pytest.mark.ros

RUNNER = Path(__file__).with_name('orphan_runner.py')
STARTUP_S = 90.0   # pytest start-up, the planner and the autopilot on a loaded machine
GONE_S = 5.0


def marked(marker: str) -> set[int]:
    """Return the pids of the live processes whose environment holds ``marker``."""
    needle = marker.encode()
    found = set()
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                if needle in (entry / 'environ').read_bytes():
                    found.add(int(entry.name))
            except OSError:  # gone meanwhile, a zombie, or another user's
                continue
    return found


@pytest.mark.parametrize('killed', ['runner', 'its parent'])
def test_a_killed_test_run_leaves_no_node_or_autopilot_behind(
        killed: str, ros_env: dict[str, str], tmp_path: Path) -> None:
    marker = f'igwo-orphan-{uuid.uuid4().hex}'
    pids_file = tmp_path / 'pids.json'
    env = dict(ros_env, IGWO_ORPHAN_MARKER=marker, IGWO_ORPHAN_PIDS=str(pids_file))
    env.pop('IGWO_TEST_PARENT_PID', None)  # this run's own parent (make), not the runner's
    command = [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
               '--basetemp', str(tmp_path / 'run'), str(RUNNER)]
    if killed == 'its parent':  # as make does: a parent that waits for pytest, gives its pid
        command = ['/bin/sh', '-c', 'IGWO_TEST_PARENT_PID=$$ "$@"; exit $?', 'sh', *command]
    with open(tmp_path / 'runner.log', 'wb') as log:
        runner = spawn(command, env=env, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + STARTUP_S
        while not pids_file.exists():
            assert runner.poll() is None, (tmp_path / 'runner.log').read_text()[-3000:]
            assert time.monotonic() < deadline, 'the runner did not start its processes'
            time.sleep(0.1)
        time.sleep(0.1)  # the file is written in one call; let it land
        pids = json.loads(pids_file.read_text())
        assert set(pids.values()) <= marked(marker), 'the processes do not carry the marker'
        assert len(marked(marker)) >= 3
        os.kill(runner.pid, signal.SIGKILL)
        killed_at = time.monotonic()
        runner.wait(timeout=10.0)
        while (left := marked(marker)) and time.monotonic() - killed_at < GONE_S:
            time.sleep(0.05)
        gone_after = time.monotonic() - killed_at
        print(f'killed {killed}: all marked processes gone after {gone_after:.2f} s')
        assert not left, f'left behind after {GONE_S:g} s: {sorted(left)} of {pids}'
    finally:
        for pid in marked(marker):  # only if the test failed: do not leak into later tests
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        if runner.poll() is None:
            runner.kill()
            runner.wait()
