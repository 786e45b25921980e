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
What both nodes' ``/diagnostics`` statuses share: one DiagnosticStatus per node.

A node's status is named '<fully qualified node name>: <what>', so that two nodes of
one kind in different namespaces never overwrite each other's entry in a diagnostics
aggregator. It is set from any thread (the executor's callbacks, the worker) under one
lock, and read whole by the node's publisher. Each node's own subclass decides what its
events mean (:mod:`.diagnostics` for the planner, :mod:`.bridge_diagnostics` for the
mission bridge).
"""

from __future__ import annotations

import threading

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue


class NodeStatus:
    """
    One node's diagnostics status; subclasses say what sets it.

    `name` is the node's fully qualified name, `what` the status's subject ('planner',
    'mission upload'). The hardware_id is the node's name unless a subclass passes one.
    """

    def __init__(self, name: str, what: str) -> None:
        self._name = name
        self._what = what
        self._lock = threading.Lock()  # guards the subclass's state too

    def _message(self, level: int, message: str, values: dict[str, str],
                 hardware_id: str | None = None) -> DiagnosticStatus:
        return DiagnosticStatus(
            level=level, name=f'{self._name}: {self._what}', message=message,
            hardware_id=self._name if hardware_id is None else hardware_id,
            values=[KeyValue(key=k, value=v) for k, v in values.items()])

    def _current(self) -> DiagnosticStatus:
        """Return the status to publish now (called with the lock held)."""
        raise NotImplementedError

    def array(self, stamp: Time) -> DiagnosticArray:
        """Return the DiagnosticArray to publish now."""
        with self._lock:
            msg = DiagnosticArray(status=[self._current()])
        msg.header.stamp = stamp
        return msg
