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
A transform buffer and listener on tf2_msgs/TFMessage, for where tf2_ros is not installed.

tf2_ros has no PyPI wheel, so on the PyPI set-up the planner keeps its own buffer of
``/tf`` and ``/tf_static`` with the lookup interface of ``tf2_ros.Buffer``
(:meth:`TransformBuffer.lookup_transform`, :meth:`~TransformBuffer.can_transform`, the same
exception names) and tf2's semantics, so that the node behaves the same on either:

- each frame has one parent; a lookup walks both frames up to their nearest common
  ancestor (any chain, e.g. map -> odom -> base_link) and composes the links exactly
  (Hamilton products of the quaternions, rotated translations), inverting where the walk
  goes down;
- static transforms (``/tf_static``) hold at every time; dynamic ones (``/tf``) are kept
  for :data:`CACHE_S` and evaluated at the lookup time, interpolated between the two
  samples around it (translation linearly, rotation by slerp), never extrapolated;
- time zero asks for the latest time at which the whole chain is known: the oldest of its
  dynamic links' newest stamps (tf2's getLatestCommonTime); the result is stamped with the
  time used, zero when every link is static.

The buffer is a plain object (only :class:`TransformListener` touches a node), tested
against hand-computed chains.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable
from dataclasses import dataclass
import math
import threading
import time
from typing import Any

from geometry_msgs.msg import TransformStamped
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

CACHE_S = 10.0  # how long dynamic transforms are kept (tf2's default cache time)
MAX_DEPTH = 1000  # a longer walk means a loop in the tree (tf2's MAX_GRAPH_DEPTH)
Vector = tuple[float, float, float]
Rotation = tuple[float, float, float, float]  # x, y, z, w


class TransformException(Exception):  # noqa: N818 (tf2's names, the same interface)
    """Base of the lookup failures, as tf2's TransformException."""


class LookupException(TransformException):
    """A frame that no transform names."""


class ConnectivityException(TransformException):
    """Two frames that are not part of the same tree (or a loop in it)."""


class ExtrapolationException(TransformException):
    """A time outside what the buffer holds for a link of the chain."""


@dataclass(frozen=True)
class Rigid:
    """A rigid transform: p_parent = rotate(rotation, p_child) + translation."""

    translation: Vector = (0.0, 0.0, 0.0)
    rotation: Rotation = (0.0, 0.0, 0.0, 1.0)

    def __mul__(self, other: Rigid) -> Rigid:
        """Return self after other: first `other`, then `self` (frames a<-b times b<-c)."""
        return Rigid(_add(self.translation, rotate(self.rotation, other.translation)),
                     quaternion_product(self.rotation, other.rotation))

    def inverse(self) -> Rigid:
        """Return the transform back (child<-parent)."""
        conjugate = _conjugate(self.rotation)
        x, y, z = rotate(conjugate, self.translation)
        return Rigid((-x, -y, -z), conjugate)

    def apply(self, point: Vector) -> Vector:
        """Return `point` (child frame) in the parent frame."""
        return _add(rotate(self.rotation, point), self.translation)


def normalized(q: Rotation) -> Rotation:
    """Return `q` with unit norm (a zero quaternion as the identity)."""
    norm = math.sqrt(sum(c * c for c in q))
    return (0.0, 0.0, 0.0, 1.0) if norm == 0.0 else tuple(c / norm for c in q)


def quaternion_product(a: Rotation, b: Rotation) -> Rotation:
    """Return the Hamilton product a b: rotation `b`, then `a`."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def _conjugate(q: Rotation) -> Rotation:
    return (-q[0], -q[1], -q[2], q[3])


def _add(a: Vector, b: Vector) -> Vector:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def rotate(q: Rotation, v: Vector) -> Vector:
    """Return vector `v` rotated by unit quaternion `q` (q v q*)."""
    x, y, z, _ = quaternion_product(quaternion_product(q, (v[0], v[1], v[2], 0.0)), _conjugate(q))
    return (x, y, z)


def slerp(a: Rotation, b: Rotation, ratio: float) -> Rotation:
    """Return the rotation `ratio` of the way from `a` to `b` along the shorter arc."""
    dot = sum(p * q for p, q in zip(a, b, strict=True))
    if dot < 0.0:
        b, dot = tuple(-c for c in b), -dot
    if dot > 0.9995:  # nearly equal: the linear blend is exact to float precision
        return normalized(tuple(p + ratio * (q - p) for p, q in zip(a, b, strict=True)))
    theta = math.acos(dot)
    wa, wb = math.sin((1.0 - ratio) * theta), math.sin(ratio * theta)
    return normalized(tuple(wa * p + wb * q for p, q in zip(a, b, strict=True)))


def rigid_of(msg: TransformStamped) -> Rigid:
    """Return the Rigid of a TransformStamped (its rotation normalised)."""
    t, r = msg.transform.translation, msg.transform.rotation
    return Rigid((t.x, t.y, t.z), normalized((r.x, r.y, r.z, r.w)))


def stamp_ns(stamp: Any) -> int:
    """Return nanoseconds of a builtin_interfaces Time or an rclpy Time (0 = latest)."""
    if hasattr(stamp, 'nanoseconds'):
        return int(stamp.nanoseconds)
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _seconds(ns: int) -> str:
    return f'{ns / 1e9:.3f}'


class _History:
    """The samples of one dynamic frame: (stamp ns, parent, Rigid), oldest first."""

    def __init__(self) -> None:
        self.stamps: list[int] = []
        self.samples: list[tuple[str, Rigid]] = []

    def insert(self, stamp: int, parent: str, rigid: Rigid) -> None:
        index = bisect.bisect_left(self.stamps, stamp)
        if index < len(self.stamps) and self.stamps[index] == stamp:
            self.samples[index] = (parent, rigid)  # a re-sent sample replaces the old one
        else:
            self.stamps.insert(index, stamp)
            self.samples.insert(index, (parent, rigid))
        cutoff = bisect.bisect_left(self.stamps, self.stamps[-1] - int(CACHE_S * 1e9))
        del self.stamps[:cutoff], self.samples[:cutoff]

    @property
    def parent(self) -> str:
        return self.samples[-1][0]

    def at(self, stamp: int, child: str) -> Rigid:
        """Return the transform at `stamp`, interpolated; ExtrapolationException outside."""
        first, last = self.stamps[0], self.stamps[-1]
        if not first <= stamp <= last:
            future = stamp > last
            raise ExtrapolationException(
                'Lookup would require extrapolation into the '
                f"{'future' if future else 'past'}. Requested time {_seconds(stamp)} but "
                f"the {'latest' if future else 'earliest'} data is at time "
                f'{_seconds(last if future else first)}, when looking up transform from '
                f'frame [{child}] to frame [{self.parent}]')
        index = bisect.bisect_left(self.stamps, stamp)
        if self.stamps[index] == stamp:
            return self.samples[index][1]
        (parent_a, a), (parent_b, b) = self.samples[index - 1], self.samples[index]
        if parent_a != parent_b:  # the parent changed: no interpolation across it
            return a
        ratio = (stamp - self.stamps[index - 1]) / (self.stamps[index] - self.stamps[index - 1])
        translation = tuple(p + ratio * (q - p) for p, q in zip(
            a.translation, b.translation, strict=True))
        return Rigid(translation, slerp(a.rotation, b.rotation, ratio))


class TransformBuffer:
    """
    Transforms received on /tf and /tf_static, looked up as ``tf2_ros.Buffer`` does.

    Thread-safe: the listener's callbacks add transforms while the planner's worker looks
    them up; a lookup with a timeout waits for new transforms until it succeeds or times out.
    """

    def __init__(self) -> None:
        self._static: dict[str, tuple[str, Rigid]] = {}
        self._dynamic: dict[str, _History] = {}
        self._cond = threading.Condition()

    def set_transforms(self, transforms: Iterable[TransformStamped], static: bool) -> None:
        """Add transforms (a TFMessage's); frames are stored without a leading '/'."""
        with self._cond:
            for msg in transforms:
                child, parent = _name(msg.child_frame_id), _name(msg.header.frame_id)
                if not child or not parent or child == parent:
                    continue  # tf2 refuses these with an error of its own; nothing to keep
                if static:
                    self._static[child] = (parent, rigid_of(msg))
                else:
                    self._dynamic.setdefault(child, _History()).insert(
                        stamp_ns(msg.header.stamp), parent, rigid_of(msg))
            self._cond.notify_all()

    def frame_exists(self, frame: str) -> bool:
        """Return whether any transform names `frame` (as child or parent)."""
        frame = _name(frame)
        with self._cond:
            parents = self._parents()
            return frame in parents or frame in parents.values()

    def can_transform(self, target_frame: str, source_frame: str, time: Any,
                      timeout: Any = None) -> bool:
        """Return whether :meth:`lookup_transform` would succeed (waiting up to `timeout`)."""
        try:
            self.lookup_transform(target_frame, source_frame, time, timeout)
        except TransformException:
            return False
        return True

    def lookup_transform(self, target_frame: str, source_frame: str, time: Any,
                         timeout: Any = None) -> TransformStamped:
        """
        Return the transform that takes `source_frame` coordinates into `target_frame`.

        `time` is a builtin_interfaces/rclpy Time, zero for the latest common time;
        `timeout` an rclpy Duration (or seconds) to wait for the transform to become
        available. Raises a :class:`TransformException` subclass with tf2's wording.
        """
        wait = _timeout_s(timeout)
        deadline = _monotonic() + wait
        with self._cond:
            while True:
                try:
                    return self._lookup(_name(target_frame), _name(source_frame),
                                        stamp_ns(time))
                except TransformException:
                    left = deadline - _monotonic()
                    if left <= 0.0:
                        raise
                    self._cond.wait(left)

    # ---------------------------------------------------------------- lookup (lock held)

    def _parents(self) -> dict[str, str]:
        parents = {child: history.parent for child, history in self._dynamic.items()}
        parents.update({child: parent for child, (parent, _) in self._static.items()})
        return parents

    def _lookup(self, target: str, source: str, stamp: int) -> TransformStamped:
        parents = self._parents()
        known = set(parents) | set(parents.values())
        for frame, argument in ((target, 'target_frame'), (source, 'source_frame')):
            if frame not in known:
                raise LookupException(f'"{frame}" passed to lookupTransform argument '
                                      f'{argument} does not exist. ')
        up_source, up_target = _walk(source, parents), _walk(target, parents)
        common = next((frame for frame in up_source if frame in set(up_target)), None)
        if common is None:
            raise ConnectivityException(
                f"Could not find a connection between '{target}' and '{source}' because "
                'they are not part of the same tree. Tf has two or more unconnected trees.')
        source_links = up_source[:up_source.index(common)]
        target_links = up_target[:up_target.index(common)]
        dynamic = [frame for frame in source_links + target_links if frame not in self._static]
        if stamp == 0 and dynamic:
            stamp = min(self._dynamic[frame].stamps[-1] for frame in dynamic)
        root_from_source = self._chain(source_links, stamp)
        root_from_target = self._chain(target_links, stamp)
        rigid = root_from_target.inverse() * root_from_source
        msg = TransformStamped()
        msg.header.frame_id, msg.child_frame_id = target, source
        if dynamic:
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        (msg.transform.translation.x, msg.transform.translation.y,
         msg.transform.translation.z) = rigid.translation
        (msg.transform.rotation.x, msg.transform.rotation.y, msg.transform.rotation.z,
         msg.transform.rotation.w) = rigid.rotation
        return msg

    def _chain(self, frames: list[str], stamp: int) -> Rigid:
        """Return ancestor<-frames[0] through each link of `frames` (child first)."""
        rigid = Rigid()
        for frame in frames:
            link = (self._static[frame][1] if frame in self._static
                    else self._dynamic[frame].at(stamp, frame))
            rigid = link * rigid
        return rigid


def _walk(frame: str, parents: dict[str, str]) -> list[str]:
    """Return `frame` and its ancestors up to the root; ConnectivityException on a loop."""
    path = [frame]
    while path[-1] in parents:
        path.append(parents[path[-1]])
        if len(path) > MAX_DEPTH:
            raise ConnectivityException('The tf tree is invalid because it contains a loop.')
    return path


def _name(frame: str) -> str:
    return frame[1:] if frame.startswith('/') else frame


def _timeout_s(timeout: Any) -> float:
    if timeout is None:
        return 0.0
    if hasattr(timeout, 'nanoseconds'):
        return timeout.nanoseconds / 1e9
    return float(timeout)


def _monotonic() -> float:
    return time.monotonic()


class TransformListener:
    """
    Fill a :class:`TransformBuffer` from ``/tf`` and ``/tf_static`` of `node`.

    The QoS are tf2_ros's: ``/tf`` reliable, volatile, depth 100; ``/tf_static`` reliable,
    transient local, depth 1, so a node that starts after the static broadcaster still
    gets its transforms.
    """

    def __init__(self, buffer: TransformBuffer, node: Any) -> None:
        group = MutuallyExclusiveCallbackGroup()
        dynamic = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
        static = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(
            TFMessage, '/tf', lambda msg: buffer.set_transforms(msg.transforms, False),
            dynamic, callback_group=group)
        node.create_subscription(
            TFMessage, '/tf_static', lambda msg: buffer.set_transforms(msg.transforms, True),
            static, callback_group=group)
