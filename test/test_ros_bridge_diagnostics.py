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

"""The mission bridge's diagnostics status, built without a node."""

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from igwo_planner.mission.items import MissionItem
from igwo_planner.mission.protocol import UploadResult
from igwo_planner.ros.bridge_diagnostics import UploadStatus, VehicleStatus


def current(status: UploadStatus) -> tuple[DiagnosticStatus, dict[str, str]]:
    [msg] = status.array(Time()).status
    return msg, {v.key: v.value for v in msg.values}


def test_the_status_follows_plans_and_uploads_and_names_the_link() -> None:
    link = ['udpout:127.0.0.1:14540']
    status = UploadStatus('/uav1/mission_bridge', lambda: link[0])
    msg, values = current(status)
    assert (msg.level, msg.message) == (DiagnosticStatus.OK, 'no upload yet')
    assert (msg.name, msg.hardware_id) == ('/uav1/mission_bridge: mission upload', link[0])
    assert list(values) == ['busy', 'plan_points', 'last_items', 'last_time_s', 'rtt_ms',
                            'last_refused', 'map_cells', 'origin', 'fence_vertices',
                            'plans_received', 'plans_refused', 'uploads_ok', 'uploads_failed',
                            'paths_refused']
    status.plan_received(5)
    status.upload_started()
    assert current(status)[1]['busy'] == 'true'
    result = UploadResult([MissionItem(seq=i, command=16) for i in range(5)], True, 1, False,
                          0.1234, 0.1, 0.02, 0, 1.234)
    status.upload_succeeded(result)
    msg, values = current(status)
    assert (msg.level, msg.message) == (DiagnosticStatus.OK, result.message)
    assert values == {**values, 'busy': 'false', 'plan_points': '5', 'last_items': '5',
                      'last_time_s': '0.123', 'rtt_ms': '1.23', 'plans_received': '1',
                      'uploads_ok': '1'}
    status.plan_refused("frame_id 'odom' is not the map frame 'map' (no TF lookup)")
    msg, values = current(status)
    assert msg.level == DiagnosticStatus.WARN and msg.message.startswith('plan refused: frame')
    assert values['plans_refused'] == '1' and values['plan_points'] == '5'  # the old plan
    status.upload_failed('upload failed: ' + 'x' * 600, 2.5)
    msg, values = current(status)
    assert msg.level == DiagnosticStatus.ERROR and len(msg.message) == 500
    assert (values['last_items'], values['rtt_ms'], values['uploads_failed']) == ('0', '', '1')
    link[0] = 'tcp:127.0.0.1:5760'  # the connection parameter changed
    assert current(status)[0].hardware_id == 'tcp:127.0.0.1:5760'
    status.plan_received(3)
    assert current(status)[1]['last_refused'] == ''
    status.path_refused('path refused: pose 3 (25.00, 1.00) is off the map; nothing sent')
    msg, values = current(status)
    assert msg.level == DiagnosticStatus.ERROR and 'off the map' in msg.message
    assert (values['paths_refused'], values['uploads_failed']) == ('1', '1')


def test_the_vehicle_status_is_what_the_node_composed() -> None:
    status = VehicleStatus('/uav1/mission_bridge')
    msg, values = current(status)
    assert (msg.level, msg.message, values) == (DiagnosticStatus.OK, 'no telemetry yet', {})
    status.update(DiagnosticStatus.WARN, 'telemetry stale: no valid position',
                  {'positions_accepted': '12', 'x': ''})
    msg, values = current(status)
    assert msg.name == '/uav1/mission_bridge: vehicle' and msg.level == DiagnosticStatus.WARN
    assert values == {'positions_accepted': '12', 'x': ''}


def test_a_fence_upload_reports_its_vertices_and_the_origin_it_used() -> None:
    status = UploadStatus('/mission_bridge', lambda: 'udpout:127.0.0.1:14540')
    status.map_received(384 * 384)
    status.upload_started()
    status.fence_uploaded(122)
    where = 'lat 47.3980000 lon 8.5460000 alt 489.00 m (home_position, HOME_POSITION by ...)'
    status.upload_succeeded(None, 'fence of 122 items accepted', 0.5, where)
    msg, values = current(status)
    assert (msg.level, msg.message) == (DiagnosticStatus.OK, 'fence of 122 items accepted')
    assert (values['map_cells'], values['fence_vertices'], values['origin']) == (
        str(384 * 384), '122', where)
    assert (values['last_items'], values['rtt_ms'], values['last_time_s']) == ('0', '', '0.500')
    status.upload_failed('fence upload failed: no GPS_GLOBAL_ORIGIN', 1.0, '')
    assert current(status)[1]['origin'] == ''  # a failed upload used no origin
