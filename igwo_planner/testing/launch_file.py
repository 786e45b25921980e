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
A launch file read as a syntax tree: the calls it makes and their arguments, not run.

launch and launch_ros have no PyPI wheels, so ``ros2 launch`` cannot run here; the tests
read what a launch file would start instead (its ``Node(...)`` and
``DeclareLaunchArgument(...)`` calls) and check each name against what it must match.
One reader for every launch file, so that they are all read by the same rules.
"""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Any


def value(node: ast.AST) -> Any:
    """
    Return an argument as data: literals as themselves, dicts and lists element by element.

    ``LaunchConfiguration('x')`` is ``('config', 'x')``; anything else (a variable, a
    substitution, ``*LIST``) is its source text.
    """
    if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == 'LaunchConfiguration':
        return ('config', ast.literal_eval(node.args[0]))
    if isinstance(node, ast.Dict):
        pairs = zip(node.keys, node.values, strict=True)
        return {ast.literal_eval(k): value(v) for k, v in pairs}
    if isinstance(node, ast.List):
        return [value(item) for item in node.elts]
    try:
        return ast.literal_eval(node)
    except ValueError:
        return ast.unparse(node)


class LaunchFile:
    """One launch file's syntax tree, and what its calls and assignments say."""

    def __init__(self, path: Path) -> None:
        self.tree = ast.parse(path.read_text())

    def calls(self, name: str) -> list[dict[str, Any]]:
        """Return the keyword (and first positional, as 'arg0') values of each `name` call."""
        found = []
        for call in ast.walk(self.tree):
            if isinstance(call, ast.Call) and getattr(call.func, 'id', '') == name:
                values = {k.arg: value(k.value) for k in call.keywords}
                if call.args:
                    values['arg0'] = value(call.args[0])
                found.append(values)
        return found

    def assignments(self) -> dict[str, str]:
        """Return the source of every ``name = expression`` in the file, by name."""
        return {target.id: ast.unparse(node.value)
                for node in ast.walk(self.tree) if isinstance(node, ast.Assign)
                for target in node.targets if isinstance(target, ast.Name)}
