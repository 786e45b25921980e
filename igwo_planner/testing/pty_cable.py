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
A serial cable between two pseudo-terminals: two device paths that talk to each other.

On a companion computer the autopilot is a serial device that one process opens, and
everything (telemetry, missions, commands) shares that one link. A test plays that with
two pty pairs (``os.openpty``) whose master ends a thread joins byte for byte, as
``socat pty pty`` does: each side opens its own slave path with pymavlink's
``mavlink_connection(path, baud=...)``, exactly as it would open ``/dev/ttyACM0``. One pty
pair is not enough: only its slave end has a path, and a pymavlink program opens paths.

The slaves are put in raw mode at once (no echo, no line editing), so bytes written before
a side opens its end are not echoed back to the other; the cable keeps both slaves open
itself, so a side may close and reopen its end (a reconnect) without the masters failing.
As on a real serial line, bytes nobody reads are lost: when a side's input buffer is full
(it has not opened its end, or stopped reading), what does not fit is dropped and counted
in ``bytes_dropped``, and the other direction flows on.
"""

from __future__ import annotations

import os
import select
import threading
import tty


class PtyCable:
    """
    Two device paths (``vehicle_path``, ``ground_path``) joined by a relay thread.

    ``bytes_up`` and ``bytes_down`` count what crossed ground -> vehicle and back,
    ``bytes_dropped`` what did not fit into a full input buffer.
    """

    def __init__(self) -> None:
        """Open both pty pairs now (the paths are known at once); relay on enter."""
        self._vehicle_master, self._vehicle_slave = os.openpty()
        self._ground_master, self._ground_slave = os.openpty()
        for fd in (self._vehicle_slave, self._ground_slave):
            tty.setraw(fd)
        for fd in (self._vehicle_master, self._ground_master):
            os.set_blocking(fd, False)
        self.vehicle_path = os.ttyname(self._vehicle_slave)
        self.ground_path = os.ttyname(self._ground_slave)
        self.bytes_up = 0
        self.bytes_down = 0
        self.bytes_dropped = 0
        self._wake_read, self._wake_write = os.pipe()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> PtyCable:
        """Start relaying."""
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop relaying and close every end."""
        os.write(self._wake_write, b'x')
        self._thread.join(timeout=2.0)
        for fd in (self._vehicle_master, self._vehicle_slave, self._ground_master,
                   self._ground_slave, self._wake_read, self._wake_write):
            os.close(fd)

    def _run(self) -> None:
        peer = {self._vehicle_master: self._ground_master,
                self._ground_master: self._vehicle_master}
        while True:
            ready, _, _ = select.select([*peer, self._wake_read], [], [])
            if self._wake_read in ready:
                return
            for fd in ready:
                try:
                    data = os.read(fd, 65536)
                except OSError:  # nothing after all (EAGAIN), or a side hung up (EIO)
                    continue
                try:
                    sent = os.write(peer[fd], data)
                except BlockingIOError:
                    sent = 0
                self.bytes_dropped += len(data) - sent
                if fd == self._ground_master:
                    self.bytes_up += sent
                else:
                    self.bytes_down += sent
