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
The closed loop as a harness: flying vehicle, planner, mission bridge and a probe node.

What the loop tests, ``bench/replan.py`` and the demo share: a :class:`LoopProbe` that
plays map_server and RViz (map, goal) and watches what the bridge publishes (TF,
``vehicle_pose``, both ``/diagnostics`` statuses), the demo map with obstacles dropped on
it (:func:`map_with_blocks`), and :class:`Loop`, which starts the pieces (the vehicle a
:class:`~igwo_planner.testing.flying_vehicle.FlyingVehicle` in this process, on UDP, through
a :class:`~igwo_planner.testing.lossy_relay.LossyRelay` when there is loss, or on a pty)
and stops them all, whatever happened.
"""

from __future__ import annotations

from collections.abc import Callable
import contextlib
from dataclasses import dataclass, field
from pathlib import Path
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from igwo_planner.mission.items import GeoOrigin
from igwo_planner.ros.qos import DIAGNOSTICS_QOS, MAP_QOS, PATH_QOS, POSE_QOS
from igwo_planner.ros.vehicle_pose import TF_QOS
from igwo_planner.testing.flying_vehicle import FlightOptions, FlyingVehicle
from igwo_planner.testing.lossy_relay import LossyRelay
from igwo_planner.testing.messages import load_map_msg, pose
from igwo_planner.testing.node_process import NodeProcess
from igwo_planner.testing.probe import ProbeNode
from igwo_planner.testing.pty_cable import PtyCable
from nav_msgs.msg import OccupancyGrid, Path as PathMsg
import numpy as np
from tf2_msgs.msg import TFMessage

ROOT = Path(__file__).resolve().parents[2]
DEMO_MAP = ROOT / 'maps' / 'demo.yaml'
#: The demo's geodetic origin (PX4 SITL's default home).
DEMO_ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)
STARTUP_S = 30.0  # process start + discovery on a loaded machine


def map_with_blocks(base: OccupancyGrid, blocks: list[tuple[float, float, float, float]],
                    free: list[tuple[float, float, float, float]] | None = None
                    ) -> OccupancyGrid:
    """
    Return a copy of ``base`` with (x0, x1, y0, y1) boxes occupied (100), ``free`` cleared.

    Cells whose centre lies in a box change; the header is the base's (a new map, for a
    subscriber, is new data, not a new stamp).
    """
    info = base.info
    res, width, height = info.resolution, info.width, info.height
    xs = info.origin.position.x + (np.arange(width) + 0.5) * res
    ys = info.origin.position.y + (np.arange(height) + 0.5) * res
    x, y = np.meshgrid(xs, ys)
    data = np.array(base.data, dtype=np.int8).reshape(height, width)
    for boxes, value in ((blocks, 100), (free or [], 0)):
        for x0, x1, y0, y1 in boxes:
            data[(x >= x0) & (x < x1) & (y >= y0) & (y < y1)] = value
    msg = OccupancyGrid(header=base.header, info=info)
    msg.data = data.reshape(-1).tolist()
    return msg


class LoopProbe(ProbeNode):
    """The loop's test side: publishes map and goals, records TF, poses and diagnostics."""

    def __init__(self) -> None:
        super().__init__('mission_loop_probe', threads=2)
        self.map_pub = self.node.create_publisher(OccupancyGrid, 'map', MAP_QOS)
        self.goal_pub = self.node.create_publisher(PoseStamped, 'goal_pose', POSE_QOS)
        self.plan_pub = self.node.create_publisher(PathMsg, 'plan', PATH_QOS)
        self.transforms: list[tuple[float, Any]] = []  # (received, TransformStamped)
        self.poses = self.collect(PoseStamped, 'vehicle_pose', POSE_QOS)
        self.plans = self.collect(PathMsg, 'plan', PATH_QOS)
        self.statuses: list[tuple[float, DiagnosticStatus]] = []
        self.node.create_subscription(TFMessage, '/tf', self._on_tf, TF_QOS)
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag,
                                      DIAGNOSTICS_QOS)

    def _on_tf(self, msg: TFMessage) -> None:
        now = time.monotonic()
        with self._cond:
            self.transforms.extend((now, t) for t in msg.transforms)
            self._cond.notify_all()

    def _on_diag(self, msg: DiagnosticArray) -> None:
        now = time.monotonic()
        with self._cond:
            self.statuses.extend((now, s) for s in msg.status)
            self._cond.notify_all()

    def status(self, what: str, predicate: Callable[[dict[str, str]], bool],
               timeout: float, since: float = 0.0) -> DiagnosticStatus:
        """Wait for a status of ``what`` ('vehicle', 'mission upload') whose values match."""
        def find() -> DiagnosticStatus | None:
            with self._cond:
                return next((s for t, s in reversed(self.statuses)
                             if t >= since and s.name.endswith(f': {what}')
                             and predicate(values(s))), None)
        return self.wait_for(find, timeout, f"a '{what}' status that matches")

    def send_goal(self, x: float, y: float) -> None:
        """Publish a goal_pose with no start: the planner plans from the vehicle's TF."""
        self.goal_pub.publish(pose(x, y))


def values(status: DiagnosticStatus) -> dict[str, str]:
    """Return a status's key/values as a dict."""
    return {kv.key: kv.value for kv in status.values}


@dataclass
class Loop:
    """
    One closed-loop set-up; :meth:`start` it, :meth:`stop` it (a context manager does both).

    ``bridge_params`` are added to the held-out judge's set (connection, origin,
    ``autopilot: generic``, ``auto_upload``, ``altitude``, ``replan_on_map_change``);
    ``loss`` puts a LossyRelay with that loss each way between bridge and vehicle,
    ``pty`` runs the link over a pty pair instead of UDP; ``vehicle_type`` is the vehicle
    (a FlyingVehicle subclass that misbehaves, say); ``planner_remap`` remaps the planner's
    names (its ``plan`` away from the bridge's, say).
    """

    env: dict[str, str]
    log_dir: Path
    flight: FlightOptions = field(default_factory=FlightOptions)
    bridge_params: dict[str, Any] = field(default_factory=dict)
    planner_params: dict[str, Any] = field(default_factory=dict)
    planner_remap: dict[str, str] = field(default_factory=dict)
    loss: float = 0.0
    pty: bool = False
    seed: int = 0
    vehicle_type: type[FlyingVehicle] = FlyingVehicle

    def start(self) -> Loop:
        """Start vehicle, relay or pty, planner, bridge and probe; wait until all are up."""
        self._stack = contextlib.ExitStack()
        try:
            self._start()
        except BaseException:
            self.stop()
            raise
        return self

    def _start(self) -> None:
        stack = self._stack
        if self.pty:
            cable = stack.enter_context(PtyCable())
            self.vehicle = stack.enter_context(self.vehicle_type(
                self.flight, device=cable.vehicle_path, baud=115200))
            connection = cable.ground_path
        else:
            self.vehicle = stack.enter_context(self.vehicle_type(self.flight))
            connection = self.vehicle.connection
            if self.loss > 0:
                port = int(connection.rsplit(':', 1)[1])
                relay = stack.enter_context(LossyRelay(('127.0.0.1', port), self.loss,
                                                       seed=self.seed))
                connection = f'udpout:127.0.0.1:{relay.port}'
        origin = self.flight.origin
        params = {'connection': connection, 'origin_lat': origin.lat,
                  'origin_lon': origin.lon, 'origin_alt': origin.alt, 'autopilot': 'generic',
                  'auto_upload': True, 'altitude': 10.0, 'replan_on_map_change': True,
                  **({'baud': 115200} if self.pty else {}), **self.bridge_params}
        self.planner = NodeProcess('planner', self.planner_params, env=self.env,
                                   log_path=self.log_dir / 'planner.log',
                                   remap=self.planner_remap)
        self.bridge = NodeProcess('mission_bridge', params, env=self.env,
                                  log_path=self.log_dir / 'bridge.log')
        for process in (self.planner, self.bridge):
            stack.callback(process.stop)
        self.probe = LoopProbe()
        stack.callback(self.probe.close)
        self.probe.wait_for(self._up, STARTUP_S, 'planner and mission_bridge')

    def _up(self) -> bool:
        for process in (self.planner, self.bridge):
            if not process.alive():
                raise AssertionError(f'{process.name} exited:\n{process.log()[-3000:]}')
        return bool(self.probe.map_pub.get_subscription_count() >= 2
                    and self.probe.goal_pub.get_subscription_count()
                    and self.probe.plan_pub.get_subscription_count())

    def stop(self) -> None:
        """Stop everything that was started (idempotent)."""
        stack, self._stack = getattr(self, '_stack', None), None
        if stack is not None:
            stack.close()

    def __enter__(self) -> Loop:
        """Start on entering the context."""
        return self.start()

    def __exit__(self, *exc: object) -> None:
        """Stop on leaving it."""
        self.stop()

    def logs(self) -> str:
        """Return the tail of each node log, to print when a test failed."""
        return '\n'.join(f'--- {p.log_path.name} ---\n{p.log()[-4000:]}'
                         for p in (self.planner, self.bridge))


def demo_map() -> OccupancyGrid:
    """Return the demo map as nav2_map_server publishes it."""
    return load_map_msg(DEMO_MAP)


def wait_until(predicate: Callable[[], Any], timeout: float, what: str,
               period: float = 0.02) -> Any:
    """Poll ``predicate`` until truthy (returned) or raise AssertionError after ``timeout``."""
    deadline = time.monotonic() + timeout
    while not (value := predicate()):
        if time.monotonic() > deadline:
            raise AssertionError(f'timed out after {timeout:g} s waiting for {what}')
        threading.Event().wait(period)
    return value


def path_length(xy: np.ndarray) -> float:
    """Return the length of a polyline (k, 2), m (a flown track's, or a plan's)."""
    return float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0


def point_along(path: np.ndarray, distance: float) -> np.ndarray:
    """Return the point ``distance`` metres along ``path`` from its start (clamped)."""
    steps = np.hypot(*np.diff(path, axis=0).T)
    ends = np.cumsum(steps)
    i = min(int(np.searchsorted(ends, distance)), len(steps) - 1)
    t = np.clip(1.0 - (ends[i] - distance) / max(steps[i], 1e-12), 0.0, 1.0)
    return path[i] + t * (path[i + 1] - path[i])


def distance_along(path: np.ndarray, xy: np.ndarray) -> float:
    """Return how far along ``path`` the point of it nearest to ``xy`` is, m."""
    starts, steps = path[:-1], np.diff(path, axis=0)
    lengths = np.maximum(np.hypot(*steps.T), 1e-12)
    along = np.clip(np.einsum('ij,ij->i', xy - starts, steps) / lengths ** 2, 0.0, 1.0)
    nearest = int(np.argmin(np.hypot(*(starts + along[:, None] * steps - xy).T)))
    return float(np.sum(lengths[:nearest]) + along[nearest] * lengths[nearest])
