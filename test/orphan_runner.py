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
The runner side of test_no_orphans.py: a test run that starts nodes and is then killed.

Not collected by ``pytest test/`` (the name does not match ``test_*.py``); test_no_orphans.py
runs it as its own pytest process, so it goes through this checkout's conftest as any test
run does. It starts a planner node and a MAVSDK autopilot through the harness, waits until
the planner serves ``make_plan``, writes the pids to ``$IGWO_ORPHAN_PIDS`` and sleeps: the
outer test SIGKILLs the run there, and no teardown ever runs.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import time

from igwo_planner.testing.autopilot import AutopilotProcess
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from nav_msgs.srv import GetPlan
import pytest


def test_runner_side(ros_env: dict[str, str], tmp_path: Path) -> None:
    if 'IGWO_ORPHAN_PIDS' not in os.environ:
        pytest.skip('run by test_no_orphans.py only')
    planner = NodeProcess('planner', env=ros_env, log_path=tmp_path / 'planner.log')
    autopilot = AutopilotProcess(env=ros_env).start()
    probe = ProbeNode('orphan_runner_probe')
    client = probe.node.create_client(GetPlan, 'make_plan')
    probe.wait_for(client.service_is_ready, 60.0, 'the planner to serve make_plan')
    pids = {'runner': os.getpid(), 'planner': planner.pid, 'autopilot': autopilot.process.pid}
    Path(os.environ['IGWO_ORPHAN_PIDS']).write_text(json.dumps(pids))
    time.sleep(120.0)  # killed here; reaching the end is the outer test's failure
