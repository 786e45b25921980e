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
Shared test fixtures: ROS isolation, the installed entry points and the tools.

Every ROS test gets its own DDS domain so that nodes left over from another test (or another
developer's run on the same machine) never answer; discovery stays on localhost and ROS logs go
under build/, which rclpy.init needs to be writable.

tools/ is a folder of scripts, not a package: it goes on ``sys.path`` here, so a test imports
a tool by its file name (``from mavsdk_autopilot import AutopilotProcess``).

The node tests share their side of the graph (:class:`ProbeNode`) and their test inputs
(:func:`make_map`, :func:`pose`); a test module imports them with ``from conftest import``.
"""

from __future__ import annotations

from collections.abc import Callable
import contextlib
import os
from pathlib import Path
import random
import sys
import threading
import time
from typing import Any

from geometry_msgs.msg import PoseStamped
from hypothesis import HealthCheck, settings
from igwo_planner.ros import convert
# `ros2 run`'s lookup of an entry point; test modules import it from here.
from igwo_planner.ros.entry import installed_executable as executable  # noqa: F401
from nav_msgs.msg import OccupancyGrid
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

ROOT = Path(__file__).resolve().parents[1]
#: Nav2 map_server maps: the bundled demo map and depot / tb3_sandbox from navigation2.
MAPS = ROOT / 'maps'
TOOLS = ROOT / 'tools'
sys.path.insert(0, str(TOOLS))

# Property-based tests: a few hundred examples in `make test`, thousands in `make bench`
# (HYPOTHESIS_PROFILE=bench). Deadlines are off because the machine is shared and slow.
settings.register_profile('test', max_examples=200, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile('bench', max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get('HYPOTHESIS_PROFILE', 'test'))
_used_domains: list[int] = []  # in the order this run used them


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
    Pick a DDS domain id no earlier test of this run used (0-101 are valid on Linux).

    Once the band is used up (a narrow ``IGWO_TEST_DOMAINS`` has fewer ids than the run has
    ROS tests), the id used longest ago: its test's processes ended long before.
    """
    choices = sorted(set(_domain_range()) - set(_used_domains))
    domain = random.SystemRandom().choice(choices) if choices else _used_domains.pop(0)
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


def make_map(blocks: list[tuple[float, float, float, float]] | None = None,
             frame_id: str = 'map') -> OccupancyGrid:
    """
    Return a 20 m x 20 m map at 0.2 m, by default with a 6 m block across the diagonal.

    ``blocks`` are (x0, x1, y0, y1) rectangles in metres, occupied (100); the rest is free.
    """
    n, res = 100, 0.2
    centres = (np.arange(n) + 0.5) * res
    x, y = np.meshgrid(centres, centres)
    occupied = np.zeros((n, n), dtype=bool)
    for x0, x1, y0, y1 in blocks if blocks is not None else [(7.0, 13.0, 7.0, 13.0)]:
        occupied |= (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
    data = np.where(occupied, 100, 0).astype(np.int8).reshape(-1)
    return convert.occupancy_grid_msg(data, n, n, res, frame_id=frame_id)


def pose(x: float, y: float, frame_id: str = 'map', yaw: float = 0.0) -> PoseStamped:
    """Return a PoseStamped at (x, y), z = 0, facing ``yaw``."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    msg.pose.orientation = convert.quaternion_from_yaw(yaw)
    return msg


class ProbeNode:
    """
    The test's side of a ROS graph: an rclpy node in a private context, spun on a thread.

    A private context is its own DDS participant, so the nodes under test see it as a peer
    process would, and a test's rclpy state never leaks into the next test. Subclasses add
    their publishers and subscriptions and notify ``self._cond`` when a message arrives, so
    that :meth:`wait_for` re-checks at once instead of at its next poll.
    """

    def __init__(self, name: str) -> None:
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._cond = threading.Condition()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        with contextlib.suppress(ExternalShutdownException):
            self.executor.spin()

    def wait_for(self, predicate: Callable[[], Any], timeout: float, what: str) -> Any:
        """
        Poll `predicate` until it returns something truthy, and return that.

        The predicate runs without the lock held: it may itself wait for the executor
        (a service call), which must stay free to deliver messages meanwhile.
        """
        deadline = time.monotonic() + timeout
        while not (value := predicate()):
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f'timed out after {timeout:g} s waiting for {what}')
            with self._cond:
                self._cond.wait(min(left, 0.05))
        return value

    def close(self) -> None:
        """Stop spinning, destroy the node and shut the private context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()
        self._thread.join(timeout=2.0)
