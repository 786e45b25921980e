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
spin_until_shutdown against the shutdown race of rclpy's executor, made to happen every time.

A signal handler shutting the context down between the executor's ``context.ok()`` check
and its wait-set creation made a node exit 1 on SIGTERM once in CI. Here the wait set's
constructor is wrapped so that the shutdown lands exactly in that window; rcl's own
refusal follows.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from igwo_planner.ros.entry import spin_until_shutdown
import pytest
import rclpy
from rclpy.context import Context
import rclpy.executors
from rclpy.executors import SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node


class _WaitSetHook:
    """rclpy's implementation module with WaitSet replaced by `make_wait_set`."""

    def __init__(self, make_wait_set: Any) -> None:
        self.WaitSet = make_wait_set

    def __getattr__(self, name: str) -> Any:
        return getattr(rclpy_implementation, name)


@pytest.fixture
def spinning(ros_env: dict[str, str]) -> Iterator[tuple[Context, SingleThreadedExecutor]]:
    """Yield a private context with one node on a single-threaded executor."""
    context = Context()
    rclpy.init(context=context)
    node = Node('entry_probe', context=context)
    node.create_timer(0.01, lambda: None)  # something to wait for
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    yield context, executor
    executor.shutdown()
    node.destroy_node()
    context.try_shutdown()


def test_a_shutdown_between_the_ok_check_and_the_wait_set_is_a_clean_return(
        spinning: tuple[Context, SingleThreadedExecutor],
        monkeypatch: pytest.MonkeyPatch) -> None:
    context, executor = spinning
    refused: list[Exception] = []

    def shut_down_then_create(*args: Any) -> Any:
        context.try_shutdown()  # what rclpy's SIGTERM handler does, from its thread
        try:
            return rclpy_implementation.WaitSet(*args)
        except rclpy_implementation.RCLError as exc:
            refused.append(exc)
            raise

    monkeypatch.setattr(rclpy.executors, '_rclpy', _WaitSetHook(shut_down_then_create))
    spin_until_shutdown(executor, context)
    assert refused and 'context is not valid' in str(refused[0])  # the race did happen
    assert not context.ok()


def test_the_same_error_on_a_live_context_is_raised(
        spinning: tuple[Context, SingleThreadedExecutor],
        monkeypatch: pytest.MonkeyPatch) -> None:
    context, executor = spinning

    def refuse(*args: Any) -> Any:
        raise rclpy_implementation.RCLError('failed to initialize wait set: out of memory')

    monkeypatch.setattr(rclpy.executors, '_rclpy', _WaitSetHook(refuse))
    with pytest.raises(rclpy_implementation.RCLError, match='out of memory'):
        spin_until_shutdown(executor, context)
    assert context.ok()
