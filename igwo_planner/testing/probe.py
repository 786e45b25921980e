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
The test's side of a ROS graph: an rclpy node in a private context, spun on a thread.

The node tests, the benches and the demo play map_server, RViz and service clients with a
subclass of :class:`ProbeNode`, adding their publishers and subscriptions.
"""

from __future__ import annotations

from collections.abc import Callable
import threading
import time
from typing import Any

from igwo_planner.ros.entry import spin_until_shutdown
from igwo_planner.ros.qos import PATH_QOS
import rclpy
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node


class ProbeNode:
    """
    An rclpy node in a private context, spun on a daemon thread until :meth:`close`.

    A private context is its own DDS participant, so the nodes under test see it as a peer
    process would, and a test's (or a library caller's) rclpy state is left alone: no
    default context, no signal handlers. ``threads`` > 1 spins on a MultiThreadedExecutor,
    so a service call can wait for its answer while messages keep arriving. Subclasses
    notify ``self._cond`` when a message arrives, so that :meth:`wait_for` re-checks at once
    instead of at its next poll.
    """

    def __init__(self, name: str, namespace: str = '', threads: int = 1) -> None:
        """Create the node and start spinning it."""
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = Node(name, namespace=namespace, context=self.context)
        self.executor = (MultiThreadedExecutor(num_threads=threads, context=self.context)
                         if threads > 1 else SingleThreadedExecutor(context=self.context))
        self.executor.add_node(self.node)
        self._cond = threading.Condition()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        spin_until_shutdown(self.executor, self.context)

    def collect(self, msg_type: Any, topic: str, qos: Any = PATH_QOS) -> list[Any]:
        """Subscribe and return the list that received messages are appended to."""
        received: list[Any] = []

        def on_msg(msg: Any) -> None:
            with self._cond:
                received.append(msg)
                self._cond.notify_all()
        self.node.create_subscription(msg_type, topic, on_msg, qos)
        return received

    def call_service(self, client: Any, request: Any, timeout: float) -> Any | None:
        """
        Call a service and return its answer, or None when none came within ``timeout``.

        Waits on an event set by the executor's thread, not by spinning here, so it works
        while :meth:`_spin` runs; an unanswered request is dropped from the client.
        """
        future = client.call_async(request)
        if not _done_within(future, timeout):
            client.remove_pending_request(future)
            return None
        return future.result()

    @staticmethod
    def wait_future(future: Any, timeout: float, what: str) -> Any:
        """Wait for a future that the spin thread resolves, and return its result."""
        if not _done_within(future, timeout):
            raise TimeoutError(f'timed out after {timeout:g} s waiting for {what}')
        return future.result()

    def on_spin_thread(self, call: Callable[..., Any], *args: Any, timeout: float = 10.0) -> Any:
        """
        Make an rclpy request (an ActionClient's) on the spin thread; return its future.

        rclpy's ActionClient is not thread-safe: a response the spin thread takes while
        another thread's ``send_goal_async`` (or ``get_result_async``, ``cancel_goal_async``)
        has not yet registered its request is dropped as unexpected (ros2/rclpy#1123), and
        the caller waits forever. Issued from the spin thread, the request is registered first.
        """
        return self.wait_future(self.executor.create_task(call, *args), timeout,
                                'the spin thread')

    def wait_for(self, predicate: Callable[[], Any], timeout: float, what: str) -> Any:
        """
        Poll `predicate` until it returns something truthy, and return that.

        The predicate runs without the lock held: it may itself wait for the executor
        (a service call), which must stay free to deliver messages meanwhile.
        """
        deadline = time.monotonic() + timeout
        while not (value := predicate()):
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f'timed out after {timeout:g} s waiting for {what}')
            with self._cond:
                self._cond.wait(min(left, 0.05))
        return value

    def close(self) -> None:
        """Stop spinning, destroy the node and shut the private context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()
        self._thread.join(timeout=2.0)


def _done_within(future: Any, timeout: float) -> bool:
    """Wait on an event the spin thread sets when `future` is done (not by spinning here)."""
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    return done.wait(timeout)
