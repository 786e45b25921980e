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
A UDP relay that loses, reorders and delays datagrams, for testing MAVLink links.

    ground station --udpout--> [listen port] relay [own socket] --> vehicle (udpin)

The ground station sends to the relay's listen port; the relay forwards from a socket of
its own to the vehicle, and forwards what comes back to the last ground-station address
it heard from. Each direction drops a seeded fraction of datagrams (``loss``, or
``loss_up`` / ``loss_down``), holds a few back by ``reorder_delay`` so that later ones
overtake them (``reorder``), and can add a fixed ``latency``. One datagram is one MAVLink
packet for the endpoints used here (pymavlink and MAVSDK send one message per datagram).

The decisions come from one ``random.Random(seed)`` per direction, drawn once per
datagram, so a run is repeatable as far as the endpoints send the same datagrams.

Use from Python (tests, benches)::

    with LossyRelay(('127.0.0.1', vehicle_port), loss=0.2, seed=1) as relay:
        connection = f'udpout:127.0.0.1:{relay.port}'

or as a program:
``python -m igwo_planner.testing.lossy_relay --to 127.0.0.1:14540 --listen 14550 --loss 0.2``.
"""

from __future__ import annotations

import argparse
import contextlib
from dataclasses import dataclass
import heapq
import random
import select
import socket
import sys
import threading
import time


@dataclass
class DirectionStats:
    """Counters of one direction."""

    received: int = 0
    forwarded: int = 0
    dropped: int = 0
    reordered: int = 0


class LossyRelay:
    """
    A two-way UDP relay with seeded loss, reordering and latency (a thread).

    ``up`` is ground station -> vehicle, ``down`` vehicle -> ground station. Parameters may
    be changed while it runs (``relay.loss_up = 0.5``); ``blackhole = True`` drops all.
    """

    def __init__(self, target: tuple[str, int], loss: float = 0.0, *,
                 loss_up: float | None = None, loss_down: float | None = None,
                 reorder: float = 0.0, reorder_delay: float = 0.02, latency: float = 0.0,
                 seed: int = 0, listen: tuple[str, int] = ('127.0.0.1', 0)) -> None:
        """Bind the listen socket now (``port`` is known at once); forward on :meth:`start`."""
        for name, value in (('loss', loss), ('reorder', reorder)):
            if not 0.0 <= value <= 1.0:
                raise ValueError(f'{name} must be in [0, 1], got {value}')
        if latency < 0 or reorder_delay < 0:
            raise ValueError('latency and reorder_delay must be >= 0')
        self.target = target
        self.loss_up = loss if loss_up is None else loss_up
        self.loss_down = loss if loss_down is None else loss_down
        self.reorder = reorder
        self.reorder_delay = reorder_delay
        self.latency = latency
        self.blackhole = False
        self._rng_up = random.Random(f'{seed}-up')
        self._rng_down = random.Random(f'{seed}-down')
        self.up = DirectionStats()
        self.down = DirectionStats()
        self._gcs_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._gcs_sock.bind(listen)
        self._vehicle_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._vehicle_sock.bind((listen[0], 0))
        for sock in (self._gcs_sock, self._vehicle_sock):
            sock.setblocking(False)
        self._gcs_addr: tuple[str, int] | None = None
        self._queue: list[tuple[float, int, str, bytes]] = []
        self._counter = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def port(self) -> int:
        """Return the UDP port the ground station should send to."""
        return self._gcs_sock.getsockname()[1]

    @property
    def vehicle_side_port(self) -> int:
        """Return the port the vehicle sees the relay's packets come from."""
        return self._vehicle_sock.getsockname()[1]

    def start(self) -> LossyRelay:
        """Start forwarding in a daemon thread."""
        self._thread = threading.Thread(target=self._run, name='lossy-relay', daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop forwarding and close the sockets (idempotent)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        for sock in (self._gcs_sock, self._vehicle_sock):
            with contextlib.suppress(OSError):
                sock.close()

    def __enter__(self) -> LossyRelay:
        """Start on entering the context."""
        return self.start()

    def __exit__(self, *exc: object) -> None:
        """Stop on leaving the context."""
        self.stop()

    def stats(self) -> dict:
        """Return the counters of both directions as a dict."""
        return {'up': vars(self.up).copy(), 'down': vars(self.down).copy()}

    def _decide(self, direction: str, data: bytes, now: float) -> None:
        up = direction == 'up'
        stats = self.up if up else self.down
        rng = self._rng_up if up else self._rng_down
        stats.received += 1
        drop_draw, reorder_draw = rng.random(), rng.random()
        if self.blackhole or drop_draw < (self.loss_up if up else self.loss_down):
            stats.dropped += 1
            return
        delay = self.latency
        if reorder_draw < self.reorder:
            delay += self.reorder_delay
            stats.reordered += 1
        self._counter += 1
        heapq.heappush(self._queue, (now + delay, self._counter, direction, data))

    def _flush(self, now: float) -> None:
        while self._queue and self._queue[0][0] <= now:
            _, _, direction, data = heapq.heappop(self._queue)
            try:
                if direction == 'up':
                    self._vehicle_sock.sendto(data, self.target)
                    self.up.forwarded += 1
                elif self._gcs_addr is not None:
                    self._gcs_sock.sendto(data, self._gcs_addr)
                    self.down.forwarded += 1
            except OSError:
                pass  # e.g. the vehicle is not listening (yet): like a lost datagram

    def _run(self) -> None:
        socks = [self._gcs_sock, self._vehicle_sock]
        while not self._stop.is_set():
            now = time.monotonic()
            self._flush(now)
            wait = 0.05
            if self._queue:
                wait = max(0.0, min(wait, self._queue[0][0] - now))
            try:
                readable, _, _ = select.select(socks, [], [], wait)
            except (OSError, ValueError):
                return
            now = time.monotonic()
            for sock in readable:
                while True:
                    try:
                        data, addr = sock.recvfrom(65535)
                    except (BlockingIOError, InterruptedError):
                        break
                    except OSError:
                        break  # ICMP port unreachable reported on the socket, etc.
                    if sock is self._gcs_sock:
                        self._gcs_addr = addr
                        self._decide('up', data, now)
                    else:
                        self._decide('down', data, now)


def _address(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(':')
    return (host or '127.0.0.1', int(port))


def main(argv: list[str] | None = None) -> int:
    """Run a relay until interrupted; print its counters at the end."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--to', required=True, type=_address,
                        help='vehicle address HOST:PORT the relay forwards to')
    parser.add_argument('--listen', type=int, default=0,
                        help='UDP port on 127.0.0.1 the ground station sends to (0: any)')
    parser.add_argument('--loss', type=float, default=0.0,
                        help='fraction of datagrams dropped each way, 0..1')
    parser.add_argument('--reorder', type=float, default=0.0,
                        help='fraction held back by --reorder-delay so others overtake them')
    parser.add_argument('--reorder-delay', type=float, default=0.02, help='seconds')
    parser.add_argument('--latency', type=float, default=0.0,
                        help='seconds added to every datagram, each way')
    parser.add_argument('--seed', type=int, default=0, help='random seed')
    args = parser.parse_args(argv)
    try:
        relay = LossyRelay(args.to, args.loss, reorder=args.reorder,
                           reorder_delay=args.reorder_delay, latency=args.latency,
                           seed=args.seed, listen=('127.0.0.1', args.listen))
    except (OSError, ValueError) as exc:
        print(f'lossy_relay: {exc}', file=sys.stderr)
        return 2
    relay.start()
    print(f'relaying 127.0.0.1:{relay.port} <-> {args.to[0]}:{args.to[1]}', flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        relay.stop()
        print(relay.stats(), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
