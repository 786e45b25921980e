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
A node's ROS parameters as one table, and the one way both nodes declare and guard them.

Each node keeps a ``PARAMETERS: dict[str, Spec]`` (its single source: the node declares
exactly these, its config/*.yaml repeats the defaults) and a rule
``refusal(current, changes) -> str`` for what rclpy's descriptor types and ranges do not
check. :func:`declare` declares the table on a node, refuses bad start-up values
(ValueError, which the entry point turns into exit code 2) and installs the rule for
every later change, so that a value the rule refuses never reaches the node.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter

Refusal = Callable[[Mapping[str, Any], Mapping[str, Any]], str]


class Spec(NamedTuple):
    """One parameter: its default (which fixes its type), description and closed bounds."""

    default: Any
    description: str
    bounds: tuple[float, float] | None = None


def int_range(low: int, high: int) -> dict[str, Any]:
    """Return the ParameterDescriptor keywords of the closed integer range [low, high]."""
    return {'integer_range': [IntegerRange(from_value=low, to_value=high, step=1)]}


def float_range(low: float, high: float) -> dict[str, Any]:
    """Return the ParameterDescriptor keywords of the closed range [low, high], any step."""
    return {'floating_point_range': [FloatingPointRange(from_value=low, to_value=high,
                                                        step=0.0)]}


def descriptor(name: str, spec: Spec) -> ParameterDescriptor:
    """Return the ParameterDescriptor of parameter `name`: description and range."""
    extra: dict[str, Any] = {}
    if spec.bounds is not None:
        low, high = spec.bounds
        extra = (int_range(low, high) if isinstance(spec.default, int)
                 else float_range(low, high))
    return ParameterDescriptor(name=name, description=spec.description, **extra)


def declare(node: Node, table: Mapping[str, Spec], refusal: Refusal
            ) -> Callable[[], dict[str, Any]]:
    """
    Declare `table` on `node` and guard it with `refusal`; return a snapshot function.

    The start-up values (defaults, overridden by the launch's parameters) must pass
    ``refusal({}, values)``, else ValueError with the reason. Every later change passes
    ``refusal(current values, changes)`` or is refused with that reason. The returned
    function reads all the table's values at once, for one plan or one upload.
    """
    for name, spec in table.items():
        node.declare_parameter(name, spec.default, descriptor(name, spec))

    def values() -> dict[str, Any]:
        return {name: node.get_parameter(name).value for name in table}

    problem = refusal({}, values())
    if problem:
        raise ValueError(problem)

    def on_set(params: list[Parameter]) -> SetParametersResult:
        problem = refusal(values(), {p.name: p.value for p in params})
        return SetParametersResult(successful=not problem, reason=problem)

    node.add_on_set_parameters_callback(on_set)
    return values
