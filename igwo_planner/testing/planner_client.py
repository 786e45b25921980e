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
The planner's peers in one node: map_server, RViz and a ``make_plan`` client.

The demo and the latency bench drive a planner process the way a Nav2 system does:
publish the latched map, a start and a goal, and wait for the ``plan`` that ends at the
goal, timing goal -> path over DDS.
"""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Any

from geometry_msgs.msg import PoseStamped
from igwo_planner.ros import convert
from igwo_planner.ros.qos import MAP_QOS, PATH_QOS, POSE_QOS
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
from nav_msgs.srv import GetPlan
import numpy as np


@dataclass
class PlanReceived:
    """A ``plan`` message as the client received it."""

    path: Any            # (k, 2) ndarray
    frame_id: str
    latency_s: float     # goal published -> path received


class PlannerClient(ProbeNode):
    """
    A probe node with the planner's inputs (``map``, ``start_pose``, ``goal_pose``).

    It records every ``plan`` with its arrival time. Failures are exceptions with a one-line
    message: TimeoutError when the planner does not come up or does not answer in time,
    RuntimeError when its process exited.
    """

    def __init__(self, name: str = 'igwo_planner_client', namespace: str = '') -> None:
        """Create the node, its publishers, the ``plan`` subscription and the client."""
        super().__init__(name, namespace)
        self._plans: list[tuple[float, Any]] = []
        self.map_pub = self.node.create_publisher(OccupancyGrid, 'map', MAP_QOS)
        self.start_pub = self.node.create_publisher(PoseStamped, 'start_pose', POSE_QOS)
        self.goal_pub = self.node.create_publisher(PoseStamped, 'goal_pose', POSE_QOS)
        self.node.create_subscription(PathMsg, 'plan', self._on_plan, PATH_QOS)
        self.make_plan = self.node.create_client(GetPlan, 'make_plan')

    def _on_plan(self, msg: Any) -> None:
        with self._cond:
            self._plans.append((time.monotonic(), msg))
            self._cond.notify_all()

    def pose(self, x: float, y: float, frame_id: str = 'map') -> PoseStamped:
        """Return a pose at (x, y) with identity orientation, stamped now."""
        msg = PoseStamped()
        msg.header.frame_id = frame_id
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y = float(x), float(y)
        return msg

    def wait_for_planner(self, timeout: float, process: NodeProcess | None = None) -> None:
        """Wait until the planner's subscriptions, publisher and service match ours."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if process is not None and not process.alive():
                raise RuntimeError(f'the planner exited with code {process.returncode} '
                                   'before it came up (see its log)')
            if (self.goal_pub.get_subscription_count() and self.start_pub.get_subscription_count()
                    and self.node.count_publishers(self.node.resolve_topic_name('plan'))
                    and self.make_plan.service_is_ready()):
                return
            time.sleep(0.05)
        raise TimeoutError(f'the planner node did not come up within {timeout:g} s')

    def send_goal(self, goal: tuple[float, float]) -> float:
        """Publish a goal pose; return the monotonic time it was sent."""
        sent = time.monotonic()
        self.goal_pub.publish(self.pose(*goal))
        return sent

    def wait_plan(self, goal: tuple[float, float], sent: float,
                  timeout: float) -> PlanReceived:
        """Return the first ``plan`` received after ``sent`` that ends at ``goal``."""
        deadline = sent + timeout
        with self._cond:
            while True:
                for received, msg in self._plans:
                    path = convert.path_to_array(msg)
                    if received >= sent and len(path) and np.allclose(path[-1], goal,
                                                                      atol=1e-6):
                        return PlanReceived(path, msg.header.frame_id, received - sent)
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f'no plan to ({goal[0]:g}, {goal[1]:g}) within '
                                       f'{timeout:g} s (see the planner log)')
                self._cond.wait(left)

    def plan(self, start: tuple[float, float], goal: tuple[float, float],
             timeout: float) -> PlanReceived:
        """Publish start then goal and return the ``plan`` for that goal."""
        self.start_pub.publish(self.pose(*start))
        time.sleep(0.05)  # two topics: let the start arrive before the goal
        return self.wait_plan(goal, self.send_goal(goal), timeout)
