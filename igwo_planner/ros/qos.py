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
The QoS of the planner node's topics, each chosen to match the usual peer (why: below).

A peer with an incompatible QoS never exchanges a message and DDS says nothing by default;
the event callbacks here turn that into an error log line naming the topic and what this
node offers or requests, so that a silent mismatch is found in seconds.
"""

from __future__ import annotations

from typing import Any

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import (
    DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy)

# What nav2_map_server publishes: the map is latched, so a map published before this node
# started still arrives, and only the newest map matters.
MAP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
# What nav2_costmap_2d offers on `<costmap>_updates` (reliable, transient local), with a
# deeper queue: every window counts, since each changes only its part of the map.
MAP_UPDATES_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Goals and starts must not be lost (RViz's tools publish reliable, volatile); a short queue
# is enough because only the newest one counts.
POSE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
# As Nav2's planner_server publishes `plan`: reliable, volatile, depth 1 (only the newest
# plan matters, and a late joiner should not act on a stale one). plan_progress likewise:
# reliable so that RViz's default Path display (reliable) can show it.
PATH_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
DIAGNOSTICS_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
# Odometry uses sensor-data QoS (best effort): compatible with both reliable and best-effort
# publishers (MAVROS publishes best effort), and a lost sample is replaced by the next one.
ODOM_QOS = qos_profile_sensor_data


def subscription_events(logger: Any, topic: str) -> SubscriptionEventCallbacks:
    """Return callbacks that log an error when a publisher of `topic` is incompatible."""
    def incompatible(info: Any) -> None:
        logger.error(
            f"a publisher of '{topic}' offers an incompatible QoS "
            f'(policy {info.last_policy_kind}); this node requests '
            + ('reliable + transient_local, as nav2_map_server publishes'
               if topic == 'map' else 'reliable delivery'))
    return SubscriptionEventCallbacks(incompatible_qos=incompatible)


def publisher_events(logger: Any, topic: str) -> PublisherEventCallbacks:
    """Return callbacks that log an error when a subscriber of `topic` is incompatible."""
    def incompatible(info: Any) -> None:
        logger.error(
            f"a subscriber of '{topic}' requests an incompatible QoS "
            f'(policy {info.last_policy_kind}); {topic} is reliable + volatile')
    return PublisherEventCallbacks(incompatible_qos=incompatible)
