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
A node entry point as a child process: ``ros2 run``'s executable, with ``--ros-args``.

The planner and bridge tests, the benches and the demo all start nodes through
:class:`NodeProcess`, so every one of them runs the installed executable and dies with the
process that started it (:func:`~igwo_planner.testing.processes.spawn`).
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
import signal
import subprocess
from typing import Any, IO

from igwo_planner.ros.entry import installed_executable
from igwo_planner.testing.processes import spawn


def ros_arguments(params: dict[str, Any] | None = None, namespace: str = '',
                  params_file: str | Path | None = None,
                  remap: dict[str, str] | None = None) -> list[str]:
    """
    Return the ``--ros-args`` of a node.

    Namespace, remappings (``{'map': 'global_costmap/costmap'}`` as a launch file's
    ``remappings``), parameter file, then ``-p name:=value``.
    """
    args = ['--ros-args']
    if namespace:
        args += ['-r', f'__ns:=/{namespace.strip("/")}']
    for name, target in (remap or {}).items():
        args += ['-r', f'{name}:={target}']
    if params_file is not None:
        args += ['--params-file', str(params_file)]
    for name, value in (params or {}).items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ['-p', f'{name}:={text}']
    return args


class NodeProcess:
    """
    An installed node entry point (``planner``, ``mission_bridge``) as a child process.

    Started through :func:`installed_executable`, so it runs what ``ros2 run`` runs, and
    through :func:`spawn`, so it dies with its parent. Its output goes to ``log_path``
    (or nowhere). :meth:`stop` is Ctrl-C (SIGINT, as ``ros2 launch`` sends), then SIGKILL
    after ``grace`` s; :meth:`kill` is a crash. Both are safe to call more than once.
    """

    def __init__(self, name: str, params: dict[str, Any] | None = None, *,
                 env: dict[str, str] | None = None, log_path: str | Path | None = None,
                 namespace: str = '', params_file: str | Path | None = None,
                 remap: dict[str, str] | None = None) -> None:
        """Start the node now."""
        self.name = name
        self.args = [installed_executable(name),
                     *ros_arguments(params, namespace, params_file, remap)]
        self.log_path = Path(log_path) if log_path else None
        out: IO[bytes] | int = subprocess.DEVNULL
        if self.log_path is not None:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            out = open(self.log_path, 'wb')  # noqa: SIM115 (the child keeps its own copy)
        try:
            self.process = spawn(self.args, stdout=out, stderr=subprocess.STDOUT, env=env)
        finally:
            if self.log_path is not None:
                out.close()

    @property
    def pid(self) -> int:
        """Return the node's process id."""
        return self.process.pid

    @property
    def returncode(self) -> int | None:
        """Return the exit code, None while it runs."""
        return self.process.poll()

    def alive(self) -> bool:
        """Whether the node is running."""
        return self.process.poll() is None

    def log(self) -> str:
        """Return what the node printed so far (empty without ``log_path``)."""
        if self.log_path is None or not self.log_path.exists():
            return ''
        return self.log_path.read_text(errors='replace')

    def kill(self) -> None:
        """SIGKILL the node's whole process group at once: a crash, no cleanup."""
        if self.alive():
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait(timeout=10.0)

    def stop(self, sig: int = signal.SIGINT, grace: float = 10.0) -> int:
        """Send ``sig`` to the node's group, wait, kill after ``grace`` s; return the code."""
        if self.alive():
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, sig)
            try:
                self.process.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                self.kill()
        return self.process.wait()

    def __enter__(self) -> NodeProcess:
        """Return the running node."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop the node."""
        self.stop()
