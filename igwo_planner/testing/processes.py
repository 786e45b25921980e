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
Child processes that die with their parent, and in their own process group.

A test run that is killed (SIGKILL, an OOM kill, a CI timeout) runs no teardown, so the
nodes and autopilots it started would live on and answer a later run's requests. Every
child is therefore started with ``PR_SET_PDEATHSIG`` = SIGKILL: the kernel kills it when
the thread that started it dies, whatever the reason. Each child also gets its own session
(process group), so stopping it reaches whatever it started in turn, and a Ctrl-C in the
terminal reaches only the runner, which then stops its children in order.
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
from typing import Any

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_libc = ctypes.CDLL(None, use_errno=True)


def die_with_parent(parent: int | None = None) -> None:
    """
    Ask the kernel to SIGKILL this process when its parent dies.

    ``parent`` is the pid the caller expects as its parent: if that one is already gone
    (it died between the fork and this call), the signal would never come, so this process
    kills itself at once. Linux only, as is the rest of the harness (/proc, prctl).
    """
    if _libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), 'prctl(PR_SET_PDEATHSIG) failed')
    if parent is not None and os.getppid() != parent:
        os.kill(os.getpid(), signal.SIGKILL)


def spawn(args: list[str], **popen: Any) -> subprocess.Popen:
    """
    Start ``args`` as :class:`subprocess.Popen` does, in its own session, dying with us.

    The death signal is tied to the *thread* that forks, so start children from a thread
    that lives as long as they should (the main thread, or the test's own).
    """
    parent = os.getpid()
    return subprocess.Popen(args, start_new_session=True,
                            preexec_fn=lambda: die_with_parent(parent), **popen)
