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
The managed planner: the same node as a LifecycleNode, for ``nav2_lifecycle_manager``.

``planner --ros-args -p managed:=true`` starts :class:`ManagedPlannerNode`: same name,
parameters, topics, services and actions, plus the standard ``<node>/change_state``,
``<node>/get_state`` (and the other lifecycle_msgs) services. It plans only while
*active*: before that, and after a deactivate, a goal_pose is refused, and make_plan and
both actions answer at once with a failure whose message says the node is not active
(:meth:`PlannerBase.inactive`), as a client of a Nav2 server that is not up must see a
failure, not a hang. Everything is created at construction so that such a request gets
that answer rather than no server at all; the transitions only move the node between
planning and not planning:

- configure: SUCCESS (the parameters were checked when the node was made);
- activate: plans from now on;
- deactivate: plans nothing; the current goal_pose and every accepted action goal are
  withdrawn (the goals end aborted, saying the node was deactivated);
- cleanup: as deactivate, and the map and the starts are forgotten (a new map_server or
  costmap publication brings them back);
- shutdown: as cleanup.

Bond is not available on PyPI, so a lifecycle manager must run with ``bond_timeout: 0.0``.
"""

from __future__ import annotations

from typing import Any

from igwo_planner.ros.planner_node import NODE_NAME, PlannerBase, PlannerNode
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node


class ManagedPlannerNode(PlannerBase, LifecycleNode):
    """The planner on an rclpy LifecycleNode (``managed:=true``); see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(active=False, **kwargs)

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Nothing to set up: the node was made complete; log the transition."""
        self.get_logger().info('configured (inactive: activate to plan)')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Plan from now on."""
        self.active = True
        self.get_logger().info('activated: planning')
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop planning: withdraw the current goal and every action goal."""
        self._stop_planning('deactivated')
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop planning and forget the map and the starts."""
        self._stop_planning('cleaned up')
        self._map = self._start = self._odom = None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop planning (the process keeps running until it is signalled)."""
        self._stop_planning('shut down')
        return TransitionCallbackReturn.SUCCESS

    def _stop_planning(self, what: str) -> None:
        self.active = False
        self.jobs.drop_goal()
        self.nav2.withdraw_all(f'the planner was {what}')
        self.get_logger().info(f'{what}: planning nothing')


def managed_requested() -> bool:
    """
    Return the ``managed`` parameter the planner node will get, before the node exists.

    It decides the node's class, so it is read from the same overrides the node will see
    (``-p``, ``--params-file``, node-specific or not, after remapping) by a short-lived node
    of the same name with no services and no rosout, destroyed before the planner is made.
    A wrong type raises rclpy's ParameterException, which :func:`entry.run` reports.
    """
    probe = Node(NODE_NAME, start_parameter_services=False, enable_rosout=False)
    try:
        return bool(probe.declare_parameter('managed', False).value)
    finally:
        probe.destroy_node()


def make_planner() -> PlannerBase:
    """Return the planner node ``managed`` asks for: the lifecycle one, or the plain one."""
    return ManagedPlannerNode() if managed_requested() else PlannerNode()
