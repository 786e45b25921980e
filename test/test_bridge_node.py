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
The mission_bridge node over real DDS, in its own process, against a MAVSDK autopilot.

The node is the installed ``mission_bridge`` entry point (a harness ``NodeProcess``), the
vehicle the harness's MAVSDK autopilot, also its own process; the test side is an rclpy
node in a private context. Every test has a fresh ROS domain (``ros_env``), and
all processes are stopped in teardown whatever the outcome.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
import signal
import socket
import time
from typing import Any

from conftest import ROOT
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from igwo_planner.mission.items import GeoOrigin, items_to_path, MissionItem
from igwo_planner.ros import convert
from igwo_planner.ros.bridge_node import DIAGNOSTICS_QOS, MAP_QOS, PARAMETERS, PLAN_QOS
from igwo_planner.testing.autopilot import AutopilotProcess
from igwo_planner.testing.missions import ORIGIN
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from igwo_planner.testing.vehicle import FakeVehicle, FenceVehicle, HOME
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
import yaml

pytestmark = pytest.mark.ros

STARTUP_S = 20.0  # process start + discovery on a loaded machine
PATH = np.array([[0.0, 0.0], [4.0, 1.5], [8.0, 2.0], [12.0, 9.5], [3.0, 15.0]])


class Probe(ProbeNode):
    """The bridge tests' side of the graph: the plan publisher, diagnostics, service calls."""

    def __init__(self) -> None:
        super().__init__('bridge_test_probe')
        self.plan = self.node.create_publisher(PathMsg, 'plan', PLAN_QOS)
        self.map = self.node.create_publisher(OccupancyGrid, 'map', MAP_QOS)
        self.client = self.node.create_client(Trigger, 'upload_mission')
        self.fence_client = self.node.create_client(Trigger, 'upload_fence')
        self.diagnostics: list[DiagnosticStatus] = []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag,
                                      DIAGNOSTICS_QOS)

    def _on_diag(self, msg: DiagnosticArray) -> None:
        with self._cond:
            self.diagnostics.extend(s for s in msg.status if 'mission upload' in s.name)
            self._cond.notify_all()

    def wait_up(self, bridge: Any) -> None:
        def up() -> bool:
            if not bridge.alive():
                raise AssertionError(f'mission_bridge exited:\n{bridge.log()[-2000:]}')
            return bool(self.plan.get_subscription_count()) and self.client.service_is_ready()
        self.wait_for(up, STARTUP_S, 'mission_bridge')

    def call(self, timeout: float = 30.0, client: Any = None) -> Trigger.Response:
        response = self.call_service(client or self.client, Trigger.Request(), timeout)
        assert response is not None, f'upload_mission did not answer within {timeout:g} s'
        return response

    def send_plan(self, points: np.ndarray, frame_id: str = 'map') -> None:
        self.plan.publish(convert.path_msg(points, frame_id, convert.Time()))

    def diagnostic(self, predicate: Callable[[DiagnosticStatus], bool],
                   timeout: float = 5.0) -> DiagnosticStatus:
        def find() -> DiagnosticStatus | None:
            with self._cond:
                return next((s for s in reversed(self.diagnostics) if predicate(s)), None)
        return self.wait_for(find, timeout, 'a matching /diagnostics status')


def values(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


class Harness:
    """Processes of one test: autopilots and bridges, all stopped in teardown."""

    def __init__(self, env: dict[str, str], log_dir: Path) -> None:
        self.env, self.log_dir = env, log_dir
        self.autopilots: list[Any] = []
        self.bridges: list[Any] = []

    def autopilot(self, home: tuple[float, float, float] | None = None) -> Any:
        autopilot = AutopilotProcess(log_path=self.log_dir / 'autopilot.log', home=home)
        self.autopilots.append(autopilot)
        return autopilot.start()

    def bridge(self, **params: Any) -> Any:
        settings = {'origin_lat': ORIGIN.lat, 'origin_lon': ORIGIN.lon, 'origin_alt': ORIGIN.alt}
        settings.update(params)
        bridge = NodeProcess(
            'mission_bridge', settings, env=self.env,
            log_path=self.log_dir / f'bridge{len(self.bridges)}.log')
        self.bridges.append(bridge)
        return bridge

    def stop_all(self) -> None:
        for bridge in self.bridges:
            code = bridge.stop()
            print(f'--- {bridge.log_path.name} (exit {code}) ---\n{bridge.log()[-3000:]}')
        for autopilot in self.autopilots:
            autopilot.stop()


@pytest.fixture
def probe(ros_env: dict[str, str]) -> Iterator[Probe]:
    test_probe = Probe()
    yield test_probe
    test_probe.close()


@pytest.fixture
def harness(ros_env: dict[str, str], tmp_path: Path) -> Iterator[Harness]:
    started = Harness(ros_env, tmp_path)
    try:
        yield started
    finally:
        started.stop_all()


def received_path(autopilot: Any, autopilot_kind: str = 'px4') -> np.ndarray:
    items = [MissionItem.from_dict(item) for item in autopilot.wait_for_mission(10.0)]
    return items_to_path(items, ORIGIN, autopilot_kind)


def test_plan_uploads_on_service_call_and_wrong_frames_are_refused(
        probe: Probe, harness: Harness) -> None:
    autopilot = harness.autopilot()
    bridge = harness.bridge(connection=autopilot.connection, altitude=25.0)
    probe.wait_up(bridge)
    response = probe.call()
    assert not response.success and 'no plan received yet' in response.message
    probe.send_plan(PATH, frame_id='odom')
    refused = probe.diagnostic(lambda s: "frame_id 'odom'" in s.message)
    assert refused.level == DiagnosticStatus.WARN and values(refused)['plans_refused'] == '1'
    response = probe.call()
    assert not response.success  # the refused plan was not taken
    probe.send_plan(PATH)
    probe.diagnostic(lambda s: values(s)['plan_points'] == str(len(PATH)))
    response = probe.call()
    assert response.success, response.message
    assert 'accepted and read back identical' in response.message
    back = received_path(autopilot)
    assert back.shape == PATH.shape and np.abs(back - PATH).max() < 0.01
    ok = probe.diagnostic(lambda s: values(s)['uploads_ok'] == '1')
    assert ok.level == DiagnosticStatus.OK and ok.hardware_id == autopilot.connection
    assert bridge.stop(signal.SIGTERM) == 0


def test_the_origin_from_the_mavsdk_autopilot_s_home(probe: Probe, harness: Harness) -> None:
    # MAVSDK's TelemetryServer answers MAV_CMD_REQUEST_MESSAGE for HOME_POSITION; it sends
    # the altitude in the wrong unit (489 m arrives as 0 mm, see testing.autopilot).
    autopilot = harness.autopilot(home=(47.398, 8.546, 489.0))
    bridge = harness.bridge(connection=autopilot.connection, origin_source='home_position')
    probe.wait_up(bridge)
    probe.send_plan(PATH)
    probe.diagnostic(lambda s: values(s)['plan_points'] == str(len(PATH)))
    response = probe.call()
    assert response.success, response.message
    where = ('lat 47.3980000 lon 8.5460000 alt 0.00 m (home_position, HOME_POSITION by '
             'MAV_CMD_REQUEST_MESSAGE)')
    assert f'(origin {where})' in response.message
    items = [MissionItem.from_dict(item) for item in autopilot.wait_for_mission(10.0)]
    back = items_to_path(items, GeoOrigin(47.398, 8.546, 0.0), 'px4')
    assert np.abs(back - PATH).max() < 0.01  # placed at the vehicle's home, not ORIGIN
    status = probe.diagnostic(lambda s: values(s).get('uploads_ok') == '1')
    assert where in values(status)['origin']
    assert 'upload_mission: ' in bridge.log() and where in bridge.log()


def test_auto_upload_and_mission_options(probe: Probe, harness: Harness) -> None:
    autopilot = harness.autopilot()
    bridge = harness.bridge(connection=autopilot.connection, auto_upload=True,
                            autopilot='ardupilot', takeoff=True, end_action='land')
    probe.wait_up(bridge)
    dense = np.column_stack([np.linspace(0.0, 10.0, 21), np.zeros(21)])
    probe.send_plan(np.vstack([dense, [[10.0, 10.0]]]))
    items = [MissionItem.from_dict(item) for item in autopilot.wait_for_mission(STARTUP_S)]
    assert [item.command for item in items] == [16, 22, 16, 16, 16, 21]  # home, takeoff, ...
    back = items_to_path(items, ORIGIN, 'ardupilot')
    assert np.abs(back - [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]).max() < 0.01  # simplified
    probe.diagnostic(lambda s: values(s)['uploads_ok'] == '1')


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


def set_parameters(probe: Probe, **params: Any) -> None:
    client = probe.node.create_client(SetParameters, '/mission_bridge/set_parameters')
    assert client.wait_for_service(timeout_sec=STARTUP_S)
    request = SetParameters.Request(
        parameters=[Parameter(name, value=value).to_parameter_msg()
                    for name, value in params.items()])
    future = client.call_async(request)
    probe.wait_for(future.done, 10.0, 'set_parameters')
    assert all(result.successful for result in future.result().results), future.result()


def test_failures_answer_clearly_and_sigint_ends_a_running_upload(
        probe: Probe, harness: Harness) -> None:
    bridge = harness.bridge(connection=f'udpout:127.0.0.1:{_free_udp_port()}',
                            origin_lat='.nan', heartbeat_timeout=0.5)
    probe.wait_up(bridge)
    probe.send_plan(PATH)
    probe.diagnostic(lambda s: values(s)['plan_points'] == str(len(PATH)))
    response = probe.call()
    assert not response.success and 'origin_lat and origin_lon are not set' in response.message
    # Parameters apply to the next upload; a bad value is refused.
    set_parameters(probe, origin_lat=ORIGIN.lat)
    response = probe.call()
    assert not response.success and 'no HEARTBEAT from system 1 component 1' in response.message
    failed = probe.diagnostic(lambda s: s.level == DiagnosticStatus.ERROR)
    assert 'no HEARTBEAT' in failed.message and values(failed)['uploads_failed'] == '2'
    with pytest.raises(AssertionError):
        set_parameters(probe, autopilot='inav')
    # SIGINT while an upload waits for a vehicle: a prompt, clean exit.
    set_parameters(probe, heartbeat_timeout=60.0)
    future = probe.client.call_async(Trigger.Request())
    probe.diagnostic(lambda s: values(s)['busy'] == 'true')
    started = time.monotonic()
    assert bridge.stop(signal.SIGINT) == 0
    assert time.monotonic() - started < 5.0
    # The waiting upload was canceled, not abandoned: answered as failed, or (when the
    # node went before the answer) logged so.
    assert (future.done() and not future.result().success) or (
        'upload failed: operation cancelled' in bridge.log()), bridge.log()[-2000:]


def test_invalid_parameter_at_start_up_exits_2(harness: Harness) -> None:
    bridge = harness.bridge(autopilot='inav')
    assert bridge.process.wait(timeout=STARTUP_S) == 2
    assert 'autopilot must be one of' in bridge.log()


def test_defaults_file_matches_the_declared_parameters() -> None:
    document = yaml.safe_load((ROOT / 'config' / 'mission_bridge.yaml').read_text())
    params = document['/**/mission_bridge']['ros__parameters']
    assert set(params) == set(PARAMETERS)
    for name, (default, _, _) in PARAMETERS.items():
        if isinstance(default, float) and default != default:
            assert params[name] != params[name], name  # NaN: origin must be configured
        else:
            assert params[name] == default, name


def test_a_parameter_of_the_wrong_type_at_start_up_exits_2_without_a_traceback(
        harness: Harness) -> None:
    bridge = harness.bridge(baud='fast')  # an int parameter given a string
    assert bridge.process.wait(timeout=STARTUP_S) == 2
    assert 'baud' in bridge.log() and 'Traceback' not in bridge.log()


def test_fence_and_mission_in_one_upload_with_the_vehicle_s_home_as_origin(
        probe: Probe, harness: Harness) -> None:
    # The pymavlink vehicle of test_mission_protocol stores fences (MAVSDK's does not).
    from igwo_planner import mapfile
    from igwo_planner.fence import build_fence
    from igwo_planner.mission.fence_items import fence_to_polygons, polygon_items
    from igwo_planner.mission.items import compare_missions
    data = mapfile.load_map(ROOT / 'maps' / 'tb3_sandbox.yaml')
    home = GeoOrigin(HOME[0] / 1e7, HOME[1] / 1e7, HOME[2] / 1e3)
    with FenceVehicle(home=HOME) as vehicle:
        bridge = harness.bridge(connection=vehicle.connection, origin_source='home_position',
                                fence_on_upload=True, fence_max_vertices=400,
                                inflation_radius=0.2, heartbeat_timeout=3.0)
        probe.wait_up(bridge)
        probe.wait_for(probe.fence_client.service_is_ready, STARTUP_S, 'upload_fence')
        response = probe.call(client=probe.fence_client)
        assert not response.success
        assert "no map received yet on 'map'" in response.message
        assert '(home_position, HOME_POSITION by MAV_CMD_REQUEST_MESSAGE)' in response.message
        probe.map.publish(convert.occupancy_grid_msg(
            data.data, data.width, data.height, data.resolution, data.origin_x,
            data.origin_y))
        probe.diagnostic(lambda s: values(s).get('map_cells') == str(data.data.size), 10.0)
        # In tb3_sandbox's free space: the bridge refuses a path that leaves it.
        path = np.array([[-2.0, -0.5], [0.0, -0.5], [1.5, -0.75], [2.0, -0.5], [0.5, -0.5]])
        probe.send_plan(path)
        probe.diagnostic(lambda s: values(s).get('plan_points') == str(len(path)), 10.0)
        response = probe.call()
        assert response.success, response.message
        fence = build_fence(mapfile.load_grid(ROOT / 'maps' / 'tb3_sandbox.yaml',
                                              inflation_radius=0.2), max_vertices=400,
                            start=tuple(path[0]))
        expected = polygon_items(fence_to_polygons(fence, home))
        assert response.message.startswith(f'fence of {len(expected)} items accepted and '
                                           f'read back identical')
        assert '; mission of ' in response.message
        assert 'origin lat 47.3980000 lon 8.5460000 alt 489.00 m (home_position' \
            in response.message
        assert compare_missions(expected, vehicle.stored[1]) == []
        mission = vehicle.stored[0]
        assert np.allclose(items_to_path(mission, home), path, atol=0.02)
        status = probe.diagnostic(lambda s: values(s).get('fence_vertices') == str(
            fence.vertex_count))
        assert '(home_position, HOME_POSITION by MAV_CMD_REQUEST_MESSAGE)' in values(status)[
            'origin']


class SlowVehicle(FakeVehicle):
    """A vehicle that takes 40 ms to ask for each item: an upload that can be overtaken."""

    def request(self, seq: int) -> None:
        time.sleep(0.04)
        super().request(seq)


def test_a_newer_plan_cancels_the_running_upload_and_is_the_one_on_the_vehicle(
        probe: Probe, harness: Harness) -> None:
    zigzag = np.column_stack([np.arange(60) * 1.0, (np.arange(60) % 2) * 2.0])  # 60 items
    newer = np.array([[0.0, 0.0], [5.0, 5.0], [10.0, 0.0]])
    with SlowVehicle() as vehicle:
        bridge = harness.bridge(connection=vehicle.connection, auto_upload=True)
        probe.wait_up(bridge)
        probe.send_plan(zigzag)
        probe.wait_for(lambda: vehicle.counts == 1, STARTUP_S, 'the first upload to start')
        probe.send_plan(newer)
        probe.diagnostic(lambda s: values(s)['uploads_ok'] == '1', 30.0)
        assert np.allclose(items_to_path(vehicle.mission, ORIGIN), newer, atol=0.02)
        acks = [m.type for m in vehicle.received if m.get_type() == 'MISSION_ACK']
        assert 15 in acks  # MAV_MISSION_OPERATION_CANCELLED: the old transfer was ended
        probe.diagnostic(lambda s: values(s)['uploads_failed'] == '1')
        assert 'auto_upload: upload failed: superseded by a newer route' in bridge.log()
