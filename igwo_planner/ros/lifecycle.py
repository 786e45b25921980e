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
*active*: before that, and after a deactivate, both actions reject goals (as Nav2's
SimpleActionServer does), a goal_pose is refused and make_plan answers at once with an
empty path, each with a message saying the node is not active
(:meth:`PlannerBase.inactive`), as a client of a Nav2 server that is not up must see a
refusal, not a hang. Everything is created at construction so that such a request gets
that answer rather than no server at all; the transitions only move the node between
planning and not planning:

- configure: SUCCESS (the parameters were checked when the node was made);
- activate: plans from now on, and starts this node's side of the bond with
  nav2_lifecycle_manager, as a Nav2 server does: topic ``bond``, id = the node's name,
  heartbeat period 0.1 s, heartbeat timeout 4 s;
- deactivate: plans nothing; the current goal_pose and every accepted action goal are
  withdrawn (the goals end aborted, saying the node was deactivated), new action goals
  are rejected, and the bond is ended cleanly (``active: false``, so the manager sees a
  deliberate end, not a crash);
- cleanup: as deactivate, and the map and the starts are forgotten (a new map_server or
  costmap publication brings them back);
- shutdown: as cleanup.

The bond is bondpy's where it is importable (a Jazzy install), else
:mod:`~igwo_planner.ros.bond_side` (the PyPI set-up); the choice is logged at start-up. A
process that dies without a transition (SIGKILL, a crash) stops its heartbeats, and the
manager sees the bond break within its ``bond_timeout``.

This module is above :mod:`~igwo_planner.ros.planner_node` (it imports the node, never the
reverse) and holds the executable's :func:`main`, which picks the node class.
"""

from __future__ import annotations

from typing import Any

from igwo_planner.ros import bond_side, entry
from igwo_planner.ros.planner_node import EXECUTOR_THREADS, NODE_NAME, PlannerBase, PlannerNode
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.node import Node

try:  # a Jazzy install
    from bondpy.bondpy import Bond
    BOND_BACKEND = 'bondpy'
except ImportError:  # the PyPI set-up: no bondpy wheel
    Bond = bond_side.Bond
    BOND_BACKEND = 'igwo_planner.ros.bond_side (bondpy is not installed)'

# A Nav2 server's side of the bond (nav2_util::LifecycleNode::createBond).
BOND_TOPIC, BOND_HEARTBEAT_PERIOD_S, BOND_HEARTBEAT_TIMEOUT_S = 'bond', 0.1, 4.0


class ManagedPlannerNode(PlannerBase, LifecycleNode):
    """The planner on an rclpy LifecycleNode (``managed:=true``); see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(active=False, **kwargs)
        self._bond: Any = None
        self.get_logger().info(f'bond: {BOND_BACKEND}')

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Nothing to set up: the node was made complete; log the transition."""
        self.get_logger().info('configured (inactive: activate to plan)')
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Plan from now on, and start the bond with the lifecycle manager."""
        self._close_bond()
        self._bond = Bond(self, BOND_TOPIC, self.get_name())
        self._bond.heartbeat_period = BOND_HEARTBEAT_PERIOD_S
        self._bond.heartbeat_timeout = BOND_HEARTBEAT_TIMEOUT_S
        self._bond.start()
        self.active = True
        self.get_logger().info(f"activated: planning; bond '{self.get_name()}' started on "
                               f"'{self.resolve_topic_name(BOND_TOPIC)}'")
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
        if self._bond is not None:
            self._bond.break_bond()  # active: false now; kept until it has died or is redone
        self.jobs.drop_goal()
        self.nav2.withdraw_all(f'the planner was {what}')
        self.get_logger().info(f'{what}: planning nothing' + (
            '; bond ended' if self._bond is not None else ''))

    def _close_bond(self) -> None:
        if self._bond is not None:
            self._bond.shutdown()
            self._bond = None

    def destroy_node(self) -> None:
        """
        End the bond, then the node.

        After SIGINT / SIGTERM the context is shut down already and nothing can be sent:
        the manager then sees the heartbeats stop, as after a crash.
        """
        if self.context.ok():
            self._close_bond()
        self._bond = None
        super().destroy_node()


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


def main(args: list[str] | None = None) -> None:
    """
    Entry point of `ros2 run igwo_planner planner`; exits cleanly on SIGINT / SIGTERM.

    ``managed:=true`` starts the lifecycle variant, otherwise the plain node.
    """
    entry.run(make_planner, NODE_NAME, num_threads=EXECUTOR_THREADS, args=args)


if __name__ == '__main__':
    main()
