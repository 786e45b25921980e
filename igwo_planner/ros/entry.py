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
The console-script entry shared by the nodes: init, spin, clean exit.

``rclpy.init`` installs rclpy's SIGINT and SIGTERM handlers, which shut the context down;
``spin`` then ends with ExternalShutdownException (or KeyboardInterrupt), and both are a
clean exit with code 0 after the node was destroyed. The handler shuts the context down
from another thread, so it can land between the executor's ``context.ok()`` check and its
wait-set creation; rcl then refuses the wait set with RCLError ("the given context is not
valid", a known rclpy race: ros2/rclpy#402, ros2/ros2cli#854). :func:`spin_until_shutdown`
treats that error as the same shutdown when the context is no longer ok. A node whose
constructor refuses its parameters (ValueError, or rclpy's ParameterException for a wrong
type) is a fatal log line and exit code 2, with no traceback: a start-up error of the
configuration, not a crash.
"""

from __future__ import annotations

from collections.abc import Callable
import os
from pathlib import Path
import sys

import rclpy
from rclpy.context import Context
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, MultiThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.node import Node


def installed_executable(name: str) -> str:
    """
    Return the path of an installed entry point, as `ros2 run igwo_planner NAME` finds it.

    With IGWO_PREFIX set (a colcon install prefix), `<prefix>/lib/igwo_planner/NAME`, exactly
    what `ros2 run` executes; otherwise the console script of the running Python's
    environment, which has the same entry point. Tests, the demo and the benches start the
    nodes through this, so they run what a user runs.
    """
    prefix = os.environ.get('IGWO_PREFIX')
    path = Path(prefix) / 'lib' / 'igwo_planner' / name if prefix else (
        Path(sys.prefix) / 'bin' / name)
    if not path.exists():
        raise FileNotFoundError(f'entry point {name!r} not installed at {path}')
    return str(path)


def spin_until_shutdown(executor: Executor, context: Context) -> None:
    """
    Spin `executor` until `context` is shut down, and return quietly when it is.

    The RCLError of a wait set created on a context shut down a moment earlier is that
    shutdown, not a failure; the same error on a context that is still ok is re-raised.
    """
    try:
        executor.spin()
    except ExternalShutdownException:
        pass
    except rclpy_implementation.RCLError:
        if context.ok():
            raise


def run(make_node: Callable[[], Node], name: str, num_threads: int,
        args: list[str] | None = None) -> None:
    """
    Create the node with `make_node`, spin it on a MultiThreadedExecutor until shut down.

    `name` names the logger of the start-up error; `num_threads` is the executor's size.
    The node is destroyed (its destroy_node stops its worker) before the context goes.
    """
    rclpy.init(args=args)
    node = None
    executor = MultiThreadedExecutor(num_threads=num_threads)
    try:
        try:
            node = make_node()
        except (ValueError, ParameterException) as exc:  # an invalid parameter at start-up
            rclpy.logging.get_logger(name).fatal(str(exc))
            raise SystemExit(2) from None
        executor.add_node(node)
        spin_until_shutdown(executor, executor.context)
    except KeyboardInterrupt:
        pass
    finally:
        if node is not None:
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
