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

"""The planner node's diagnostics status, built without a node."""

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from igwo_planner.ros.diagnostics import Status
from igwo_planner.ros.request import Outcome
import numpy as np

MAP = "5 x 5 cells at 0.1 m in 'map'"


def values(status: Status) -> dict[str, str]:
    return {v.key: v.value for v in status.array(Time()).status[0].values}


def test_before_any_map_the_status_waits_for_one() -> None:
    msg = Status('/uav1/igwo_planner').array(Time(sec=3, nanosec=4))
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (3, 4)
    [status] = msg.status
    assert (status.level, status.message) == (DiagnosticStatus.WARN, 'waiting for a map')
    assert (status.name, status.hardware_id) == ('/uav1/igwo_planner: planner',
                                                 '/uav1/igwo_planner')
    assert list(status.values) == []


def test_a_finished_plan_sets_its_values_in_order_and_is_counted() -> None:
    status = Status('/igwo_planner')
    found = Outcome('NONE', goal_xy=np.array([9.0, 1.0]), path=np.zeros((3, 2)),
                    feasible=True, length=12.3456, waypoints=3, time_s=0.12345,
                    evaluations=77, cost=20.5)
    status.plan_finished(found, 'goal_pose', True, MAP)
    [msg] = status.array(Time()).status
    assert (msg.level, msg.message) == (DiagnosticStatus.OK, 'NONE')
    assert [(v.key, v.value) for v in msg.values] == [
        ('plan', '1'), ('reason', 'NONE'), ('length', '12.346'), ('cost', '20.500'),
        ('waypoints', '3'),
        ('time_s', '0.1235'), ('evaluations', '77'), ('source', 'goal_pose'),
        ('goal', 'goal=(9.00, 1.00)'), ('published', 'true'), ('map', MAP)]
    status.plan_finished(Outcome('NO_VALID_PATH', 'goal unreachable'), 'make_plan', False,
                         MAP)
    [msg] = status.array(Time()).status
    assert (msg.level, msg.message) == (DiagnosticStatus.WARN, 'NO_VALID_PATH: goal unreachable')
    assert values(status)['plan'] == '2' and values(status)['published'] == 'false'
    assert values(status)['goal'] == 'goal=(?)'


def test_refused_input_is_an_error_and_keeps_the_last_plan() -> None:
    status = Status('/igwo_planner')
    status.plan_finished(Outcome('INVALID_POSE', 'goal position is not finite'),
                         'make_plan', False, MAP)
    assert status.array(Time()).status[0].level == DiagnosticStatus.ERROR
    last = values(status)
    status.update(DiagnosticStatus.ERROR, 'map refused: map has no cells', 'none')
    [msg] = status.array(Time()).status
    assert (msg.level, msg.message) == (DiagnosticStatus.ERROR, 'map refused: map has no cells')
    assert values(status) == {**last, 'map': 'none'}
    status.update(DiagnosticStatus.OK, 'map received', MAP)
    assert values(status) == last
