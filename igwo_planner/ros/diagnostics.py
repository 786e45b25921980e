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
The planner node's ``/diagnostics`` status: one DiagnosticStatus, set from any thread.

Levels follow what a plan's :class:`~igwo_planner.ros.request.Outcome` means: a refused
input (malformed map, bad pose, a configuration the core refuses) is an ERROR, a plan that
did not succeed (no path, timeout) a WARN, a path OK. The status keeps the last plan's
values until the next plan, so a monitor polling ``/diagnostics`` after a refusal still sees
what the last plan did, and it counts the plans finished.

:func:`progress_cost` is the companion of a ``plan_progress`` Path: a nav_msgs/Path has no
field for the path's J, so its length and J go out beside it as a DiagnosticArray (the
standard message with a header and named values) under the Path's own header, which a
subscriber matches the two by.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from igwo_planner.ros.request import Outcome
from igwo_planner.ros.status import NodeStatus
from std_msgs.msg import Header


class Status(NodeStatus):
    """
    The node's one diagnostics status, set from any thread.

    `name` is the node's fully qualified name: the status is named '<name>: planner' with
    the node as hardware_id, so two planners in different namespaces never overwrite each
    other's entry in a diagnostics aggregator.
    """

    def __init__(self, name: str) -> None:
        super().__init__(name, 'planner')
        self._last_plan: dict[str, str] = {}
        self._plans = 0  # plans finished (not canceled): 'plan' in the values
        self._status = self._message(DiagnosticStatus.WARN, 'waiting for a map', {})

    def update(self, level: int, message: str, map_description: str,
               plan: dict[str, str] | None = None) -> None:
        """Set the status; `plan` values replace the last plan's, which are kept otherwise."""
        with self._lock:
            if plan:
                self._last_plan = plan
            values = {**self._last_plan, 'map': map_description}
            self._status = self._message(level, message, values)

    def plan_finished(self, outcome: Outcome, source: str, published: bool,
                      map_description: str) -> None:
        """Set the status of a finished (not canceled) plan and count it."""
        with self._lock:
            self._plans += 1
            count = self._plans
        values = {'plan': str(count), 'reason': outcome.reason,
                  'length': f'{outcome.length:.3f}', 'cost': f'{outcome.cost:.3f}',
                  'waypoints': str(outcome.waypoints), 'time_s': f'{outcome.time_s:.4f}',
                  'evaluations': str(outcome.evaluations), 'source': source,
                  'goal': outcome.goal, 'published': str(published).lower()}
        level = (DiagnosticStatus.OK if outcome.feasible else
                 DiagnosticStatus.ERROR if outcome.input_error else DiagnosticStatus.WARN)
        message = f'{outcome.reason}: {outcome.message}' if outcome.message else outcome.reason
        self.update(level, message, map_description, values)

    def _current(self) -> DiagnosticStatus:
        return self._status


def progress_cost(node: str, header: Header, length: float, cost: float,
                  waypoints: int) -> DiagnosticArray:
    """
    Return the companion of the plan_progress Path stamped `header`: its length and J.

    One OK status named '<node>: plan_progress' (`node` the fully qualified name, as the
    node's /diagnostics status) with the values ``length`` and ``cost`` (metres, 3
    decimals, as in /diagnostics) and ``waypoints``.
    """
    values = {'length': f'{length:.3f}', 'cost': f'{cost:.3f}', 'waypoints': str(waypoints)}
    status = DiagnosticStatus(
        level=DiagnosticStatus.OK, name=f'{node}: plan_progress', hardware_id=node,
        message='best path so far', values=[KeyValue(key=k, value=v) for k, v in values.items()])
    return DiagnosticArray(header=header, status=[status])
