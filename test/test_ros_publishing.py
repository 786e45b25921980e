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

"""Both nodes' publish helper on a real rclpy publisher: failures logged, never raised."""

from __future__ import annotations

from collections.abc import Iterator

from conftest import ProbeNode
from diagnostic_msgs.msg import DiagnosticArray
from igwo_planner.ros.publishing import publish
from nav_msgs.msg import Path
import pytest

pytestmark = pytest.mark.ros


class Lines:
    """A logger that keeps its error lines (the helper needs only ``error``)."""

    def __init__(self) -> None:
        self.errors: list[str] = []

    def error(self, message: str) -> None:
        self.errors.append(message)


@pytest.fixture
def probe(ros_env: dict[str, str]) -> Iterator[ProbeNode]:
    node = ProbeNode('publishing_test')
    yield node
    node.close()


def test_a_failed_publish_is_one_logged_line_and_a_good_one_goes_out(probe: ProbeNode) -> None:
    publisher = probe.node.create_publisher(DiagnosticArray, '/diagnostics', 1)
    log = Lines()
    assert publish(publisher, DiagnosticArray(), log, lambda: False)
    assert log.errors == []
    assert not publish(publisher, Path(), log, lambda: False)  # a message of another type
    assert len(log.errors) == 1
    assert log.errors[0].startswith('publish failed on /diagnostics: TypeError')


def test_while_shutting_down_nothing_is_published_or_logged(probe: ProbeNode) -> None:
    publisher = probe.node.create_publisher(DiagnosticArray, '/diagnostics', 1)
    log = Lines()
    assert not publish(publisher, DiagnosticArray(), log, lambda: True)
    probe.node.destroy_publisher(publisher)  # what shutdown leaves behind
    calls = iter([False, True])  # shutdown begins during the call
    assert not publish(publisher, DiagnosticArray(), log, lambda: next(calls))
    assert log.errors == []
    # Not shutting down, the same failure is an error that names what failed.
    assert not publish(publisher, DiagnosticArray(), log, lambda: False)
    assert len(log.errors) == 1
    assert log.errors[0].startswith('publish failed on a destroyed publisher: InvalidHandle')
