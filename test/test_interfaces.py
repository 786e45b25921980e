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
The interface packages the Makefile builds: all verbatim; tf2_msgs, bond, map_msgs usable.

A peer built from apt's packages only exchanges messages with the planner when the type
hashes match, and those follow from the text of the definitions: each file here must stay
byte for byte upstream's (and the team's copy in ../shared), for all four packages
(nav2_msgs's loading and round trip are in test_nav2_msgs.py). Run as a script, this file
is the child process of the round-trip test: it echoes every message it gets on
``interfaces_echo/in/<type>`` to ``interfaces_echo/out/<type>``.
"""

from __future__ import annotations

import contextlib
import hashlib
from pathlib import Path
import subprocess
import sys

from bond.msg import Constants, Status
from geometry_msgs.msg import TransformStamped
from igwo_planner.testing.probe import ProbeNode
from igwo_planner.testing.processes import spawn
from map_msgs.msg import OccupancyGridUpdate
import pytest
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

ROOT = Path(__file__).resolve().parents[1]
INTERFACES = ROOT / 'interfaces'
# sha256 of each definition upstream: tf2_msgs 0.36.4 (geometry2 jazzy, 646342c6164e), bond
# 4.0.0 (bond_core ros2, e6d0fc2cf132), map_msgs 2.4.0 (navigation_msgs rolling, ef3265c996a2),
# nav2_msgs 1.3.13 (navigation2 jazzy, f4108e5b1c2b)
UPSTREAM_SHA256 = {
    'tf2_msgs/msg/TFMessage.msg':
        'f3fca610a59b31ee4c7b740522ecdd0fd8c76002170088111409e4df513f1dfc',
    'bond/msg/Status.msg':
        'f85a28d54b4afc28807eea40f7044423dd577a7e5cfd13cd915ff35c8abe556f',
    'bond/msg/Constants.msg':
        '3538e1991e2b02f31d1b8881968df224c7f99fe11b405a19c5bcef33aef2a203',
    'map_msgs/msg/OccupancyGridUpdate.msg':
        '07fc24465284ee2762d3c96eb15a64aed7072256254d837a8bcbcc7815743b61',
    'nav2_msgs/action/ComputePathToPose.action':
        '2a1bdad4de1f0308c51f154d39a7c6aad1919bf9cfa848fe621557c7f8a33060',
    'nav2_msgs/action/ComputePathThroughPoses.action':
        'f314ad51607adde73808d1578076128579ffdc3a4d6174d9e632f130326ad426',
    'nav2_msgs/srv/IsPathValid.srv':
        'bdbdca1e6a9cb90991973bc33025b337a6eda9359376a3e69b842629e0d28165',
}
PACKAGES = sorted({name.split('/')[0] for name in UPSTREAM_SHA256})
# The team's copy: beside the clone (CI, the main checkout) or beside the folder of worktrees.
SHARED = next((folder for folder in (ROOT.parent / 'shared', ROOT.parents[1] / 'shared')
               if all((folder / package).is_dir() for package in PACKAGES)), None)
# Both ends keep the last message for a late joiner, so one publication is enough however
# long discovery takes on a loaded machine.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
TYPES = {'tf': TFMessage, 'status': Status, 'update': OccupancyGridUpdate}


@pytest.mark.parametrize('name', sorted(UPSTREAM_SHA256))
def test_definition_is_upstreams(name: str) -> None:
    digest = hashlib.sha256((INTERFACES / name).read_bytes()).hexdigest()
    assert digest == UPSTREAM_SHA256[name], f'{name} differs from upstream'


@pytest.mark.skipif(SHARED is None, reason='no ../shared with every package beside this '
                    'checkout')
@pytest.mark.parametrize('name', sorted(UPSTREAM_SHA256))
def test_definition_is_the_shared_copy(name: str) -> None:
    package, _, file = name.split('/')
    assert (INTERFACES / name).read_bytes() == (SHARED / package / file).read_bytes()


@pytest.mark.parametrize('package', PACKAGES)
def test_package_holds_exactly_its_definitions(package: str) -> None:
    folder = INTERFACES / package
    found = {f'{package}/{path.relative_to(folder)}' for path in folder.rglob('*')
             if path.suffix in ('.msg', '.srv', '.action')}
    assert found == {name for name in UPSTREAM_SHA256 if name.startswith(f'{package}/')}
    assert (folder / 'COLCON_IGNORE').is_file(), 'colcon would discover the package'


def test_bond_constants_are_upstreams() -> None:
    """The constants a bond peer's timeouts default to (read by the bond module)."""
    timeouts = (Constants.DEAD_PUBLISH_PERIOD, Constants.DEFAULT_HEARTBEAT_TIMEOUT,
                Constants.DEFAULT_HEARTBEAT_PERIOD)
    assert timeouts == pytest.approx((0.05, 4.0, 1.0))
    assert Constants.DISABLE_HEARTBEAT_TIMEOUT_PARAM == '/bond_disable_heartbeat_timeout'


def _samples() -> dict[str, object]:
    """One message of each type with every field set away from its default."""
    chain = []
    for parent, child, x in (('map', 'odom', 1.5), ('odom', 'base_link', -0.25)):
        link = TransformStamped()
        link.header.frame_id, link.child_frame_id = parent, child
        link.header.stamp.sec, link.header.stamp.nanosec = 12, 345
        link.transform.translation.x = x
        link.transform.rotation.z, link.transform.rotation.w = 0.6, 0.8
        chain.append(link)
    status = Status(id='planner_server', instance_id='4f2c-instance', active=True,
                    heartbeat_timeout=4.0, heartbeat_period=0.25)  # float32-exact
    status.header.stamp.sec = 7
    update = OccupancyGridUpdate(x=3, y=-2, width=2, height=3, data=[0, 100, -1, 50, 0, 99])
    update.header.frame_id = 'map'
    return {'tf': TFMessage(transforms=chain), 'status': status, 'update': update}


def test_messages_round_trip(ros_env: dict[str, str]) -> None:
    """Each type crosses to another process and back over DDS with every field intact."""
    echo = spawn([sys.executable, __file__], env=ros_env, cwd=ROOT,
                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    probe = ProbeNode('interfaces_probe')
    try:
        samples = _samples()
        received = {key: probe.collect(TYPES[key], f'interfaces_echo/out/{key}', LATCHED)
                    for key in TYPES}
        publishers = [probe.node.create_publisher(TYPES[key], f'interfaces_echo/in/{key}',
                                                  LATCHED) for key in TYPES]
        for publisher, key in zip(publishers, TYPES, strict=True):
            publisher.publish(samples[key])
        # A loaded 2-core machine takes seconds to start a Python rclpy process.
        probe.wait_for(lambda: all(received.values()), 60.0, 'every echoed message')
        for key, sample in samples.items():
            assert received[key][0] == sample, key
    finally:
        probe.close()
        echo.terminate()
        try:
            output = echo.communicate(timeout=10)[0]
        except subprocess.TimeoutExpired:  # a stalled DDS teardown is not this test's subject
            echo.kill()
            output = echo.communicate()[0]
    assert echo.returncode in (0, -15, -9), output


def _echo() -> None:
    """Republish every message of each type on its out topic, until terminated."""
    rclpy.init()
    node = rclpy.create_node('interfaces_echo')
    for key, msg_type in TYPES.items():
        out = node.create_publisher(msg_type, f'interfaces_echo/out/{key}', LATCHED)
        node.create_subscription(msg_type, f'interfaces_echo/in/{key}', out.publish, LATCHED)
    with contextlib.suppress(KeyboardInterrupt, ExternalShutdownException):
        rclpy.spin(node)


if __name__ == '__main__':
    _echo()
