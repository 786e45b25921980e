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
Shared test fixtures: ROS isolation, the installed entry points, the maps, hypothesis.

Every ROS test gets its own DDS domain so that nodes left over from another test (or another
developer's run on the same machine) never answer; discovery stays on localhost and ROS logs go
under build/, which rclpy.init needs to be writable.

The harness itself (the MAVSDK autopilot, the lossy relay, the fake vehicle, node processes,
the probe node, test messages) is the package :mod:`igwo_planner.testing`; test modules import
it by name. ``ProbeNode``, ``make_map`` and ``pose`` are re-exported here for the tests that
import them ``from conftest``.

``make test`` passes its own pid as ``IGWO_TEST_PARENT_PID``: pytest then dies with make (or
at once, if make died before this file was imported), as every child it starts dies with
pytest, so a killed ``make test`` leaves nothing running. A pytest started by hand
(``nohup pytest &``) does not opt in and outlives its shell as usual.
"""

from __future__ import annotations

import os
from pathlib import Path
import random

from hypothesis import HealthCheck, settings
# `ros2 run`'s lookup of an entry point; test modules import it from here.
from igwo_planner.ros.entry import installed_executable as executable  # noqa: F401
from igwo_planner.testing.messages import make_map, pose  # noqa: F401
from igwo_planner.testing.probe import ProbeNode  # noqa: F401
from igwo_planner.testing.processes import die_with_parent
import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Nav2 map_server maps: the bundled demo map and depot / tb3_sandbox from navigation2.
MAPS = ROOT / 'maps'
if 'IGWO_TEST_PARENT_PID' in os.environ:
    die_with_parent(int(os.environ['IGWO_TEST_PARENT_PID']))

# Property-based tests: a few hundred examples in `make test`, thousands in `make bench`
# (HYPOTHESIS_PROFILE=bench). Deadlines are off because the machine is shared and slow.
settings.register_profile('test', max_examples=200, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile('bench', max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get('HYPOTHESIS_PROFILE', 'test'))
_used_domains: list[int] = []


def _domain_range() -> range:
    """
    Return the DDS domain ids this run may use: ``IGWO_TEST_DOMAINS=LO-HI``, else 1-100.

    Two test runs on one machine (two checkouts, or CI beside a developer) must not share a
    domain: give each its own band, e.g. ``IGWO_TEST_DOMAINS=1-50`` and ``51-100``.
    """
    text = os.environ.get('IGWO_TEST_DOMAINS', '1-100')
    low, _, high = text.partition('-')
    domains = range(int(low), int(high or low) + 1)
    if not domains or domains.start < 0 or domains.stop > 102:
        raise ValueError(f'IGWO_TEST_DOMAINS must be LO-HI within 0-101, got {text!r}')
    return domains


def _fresh_domain() -> int:
    """
    Pick a DDS domain id of this run's band that no recent test of this run used.

    Every id of the band is used once before any is used again; a band smaller than the
    run's ROS tests then starts over, never with the id the previous test had. Reuse is
    safe by then: each test stops its nodes in teardown, and nodes die with a killed run.
    """
    band = set(_domain_range())
    if not band - set(_used_domains):
        del _used_domains[:-1]
    choices = sorted(band - set(_used_domains)) or sorted(band)
    domain = random.SystemRandom().choice(choices)
    _used_domains.append(domain)
    return domain


@pytest.fixture
def ros_env(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """
    Isolate one test's ROS graph and return the environment for its child processes.

    The same variables are set in this process, so an rclpy context created by the test
    joins the same domain as the nodes it starts.
    """
    log_dir = ROOT / 'build' / 'ros_log'
    log_dir.mkdir(parents=True, exist_ok=True)
    settings = {
        'ROS_DOMAIN_ID': str(_fresh_domain()),
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'ROS_LOG_DIR': str(log_dir),
        'PYTHONUNBUFFERED': '1',
    }
    for key, value in settings.items():
        monkeypatch.setenv(key, value)
    return dict(os.environ)
