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
One side of a bond (ros/bond_core's protocol), for where bondpy is not installed.

nav2_lifecycle_manager forms a bond with each node it manages and takes the whole stack down
when one breaks; bondpy has no PyPI wheel, so on the PyPI set-up the managed planner keeps
its side with this :class:`Bond`, which has bondpy's interface (``start``, ``break_bond``,
``shutdown``, ``wait_until_formed``, ``wait_until_broken``, ``is_broken``) and bond_core's
state machine (BondSM.sm):

- both sides publish ``bond/msg/Status`` (their bond id, their own ``instance_id``,
  ``active: true``) every heartbeat period; a side is *formed* once it has heard its sister
  (the first other instance_id of the same id) alive, and *broken* (dead) when it hears
  ``active: false``, when no heartbeat arrives within the heartbeat timeout once formed,
  or when none at all arrives within the connect timeout;
- :meth:`Bond.break_bond` ends it cleanly: ``active: false`` at once, then every
  ``DEAD_PUBLISH_PERIOD`` until the sister answers dead too or the disconnect timeout ends
  the wait; a sister that announces its death first is answered at once.

The QoS are bondcpp's, the implementation a Nav2 lifecycle manager uses: reliable, volatile,
a publisher of depth 5 and a subscription of depth 100.
"""

from __future__ import annotations

from collections.abc import Callable
import threading
import time
from typing import Any
import uuid

from bond.msg import Constants, Status
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

WAITING, ALIVE, DYING, DEAD = 'WaitingForSister', 'Alive', 'AwaitSisterDeath', 'Dead'
PUBLISHER_QOS = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.VOLATILE)
SUBSCRIPTION_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE)


class Bond:
    """One side of bond `bond_id` on `topic` of `node`; see the module docstring."""

    def __init__(self, node: Any, topic: str, bond_id: str,
                 on_broken: Callable[[], None] | None = None,
                 on_formed: Callable[[], None] | None = None) -> None:
        """Make the bond (not started: see :meth:`start`) with bond_core's default timeouts."""
        self.node, self.topic, self.id = node, topic, bond_id
        self.instance_id = str(uuid.uuid4())
        self.sister_instance_id: str | None = None
        self.on_broken, self.on_formed = on_broken, on_formed
        self.heartbeat_period = Constants.DEFAULT_HEARTBEAT_PERIOD
        self.heartbeat_timeout = Constants.DEFAULT_HEARTBEAT_TIMEOUT
        self.connect_timeout = Constants.DEFAULT_CONNECT_TIMEOUT
        self.disconnect_timeout = Constants.DEFAULT_DISCONNECT_TIMEOUT
        #: the sister announced its death before this side broke the bond
        self.sister_died_first = False
        self.state = WAITING
        self._deadline = 0.0  # monotonic: connect, heartbeat or disconnect timeout of `state`
        self._cond = threading.Condition()
        self._closed = False
        self._pending: list[Callable[[], None]] = []  # state-machine callbacks to run
        self._thread: threading.Thread | None = None
        self._pub = node.create_publisher(Status, topic, PUBLISHER_QOS)
        self._sub: Any = None

    def start(self) -> None:
        """Subscribe and start heartbeats; the connect timeout runs from now."""
        with self._cond:
            self._deadline = time.monotonic() + self.connect_timeout
            self._sub = self.node.create_subscription(Status, self.topic, self._on_status,
                                                      SUBSCRIPTION_QOS)
            self._thread = threading.Thread(target=self._heartbeats, daemon=True,
                                            name=f'bond {self.id}')
            self._thread.start()

    def break_bond(self) -> None:
        """End the bond cleanly: tell the sister at once, then wait for its answer."""
        with self._cond:
            if self.state == DEAD:
                return
            if self.state == WAITING:
                self._enter_dead()
            elif self.state == ALIVE:
                self.state = DYING
                self._deadline = time.monotonic() + self.disconnect_timeout
            self._publish(False)
            self._cond.notify_all()
        self._flush()

    def shutdown(self) -> None:
        """Break the bond if it is not dead, stop heartbeats and destroy the topic handles."""
        with self._cond:
            if self._closed:
                return
        if not self.is_broken():
            self.break_bond()
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)
        if self._sub is not None:
            self.node.destroy_subscription(self._sub)
        self.node.destroy_publisher(self._pub)

    def is_broken(self) -> bool:
        """Return whether the bond is dead (broken, or ended cleanly)."""
        with self._cond:
            return self.state == DEAD

    def wait_until_formed(self, timeout: float | None = None) -> bool:
        """Wait until the sister was heard (or the bond died); return whether it formed."""
        return self._wait(lambda: self.state != WAITING, timeout) and \
            self.sister_instance_id is not None

    def wait_until_broken(self, timeout: float | None = None) -> bool:
        """Wait until the bond is dead; return whether it is."""
        return self._wait(lambda: self.state == DEAD, timeout)

    # ---------------------------------------------------------------- internals

    def _wait(self, done: Callable[[], bool], timeout: float | None) -> bool:
        with self._cond:
            return self._cond.wait_for(done, timeout)

    def _on_status(self, msg: Status) -> None:
        """Take a sister's heartbeat or death notice (ours and other bonds' are ignored)."""
        if msg.id != self.id or msg.instance_id == self.instance_id:
            return
        with self._cond:
            if self.sister_instance_id is None:
                self.sister_instance_id = msg.instance_id
            if msg.instance_id != self.sister_instance_id:
                self.node.get_logger().error(
                    f"more than two instances use bond '{self.id}' on '{self.topic}'; "
                    'ignoring the third')
                return
            if msg.active:
                if self.state in (WAITING, ALIVE):
                    if self.state == WAITING and self.on_formed is not None:
                        self._pending.append(self.on_formed)
                    self.state = ALIVE
                    self._deadline = time.monotonic() + self.heartbeat_timeout
            elif self.state != DEAD:
                if self.state != DYING:
                    self.sister_died_first = True
                self._enter_dead()
                if self.sister_died_first:
                    self._publish(False)  # the immediate acknowledgement of its death
            self._cond.notify_all()
        self._flush()

    def _heartbeats(self) -> None:
        """Publish alive every heartbeat period, dead while dying; end on a timeout."""
        while True:
            with self._cond:
                if self._closed or self.state == DEAD:
                    return
                now = time.monotonic()
                if now >= self._deadline:
                    self._enter_dead()  # connect, heartbeat or disconnect timeout
                    self._cond.notify_all()
                else:
                    dying = self.state == DYING
                    self._publish(not dying)
                    period = Constants.DEAD_PUBLISH_PERIOD if dying else self.heartbeat_period
                    self._cond.wait(min(period, self._deadline - now))
            self._flush()

    def _enter_dead(self) -> None:
        """Become dead (lock held); on_broken runs after the lock is released."""
        self.state = DEAD
        if self.on_broken is not None:
            self._pending.append(self.on_broken)

    def _flush(self) -> None:
        """Run the callbacks the state machine queued, outside the lock (as bondpy does)."""
        with self._cond:
            callbacks, self._pending[:] = list(self._pending), []
        for callback in callbacks:
            callback()

    def _publish(self, active: bool) -> None:
        if self._closed or not self.node.context.ok():
            return
        msg = Status(id=self.id, instance_id=self.instance_id, active=active,
                     heartbeat_timeout=float(self.heartbeat_timeout),
                     heartbeat_period=float(self.heartbeat_period))
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self._pub.publish(msg)
