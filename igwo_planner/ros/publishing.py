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
How both nodes publish from timers and worker threads: a failure is logged, never raised.

SIGINT shuts the context down before the entry point destroys the node, so a timer or a
worker may publish in between: that publish is dropped quietly, not logged as an error
(the context may also go away during the call itself). Any other failure (a message the
publisher cannot take, a broken middleware) is one error line in the node's log, so that
it is seen, and the caller carries on, so that a node outlives it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol


class Logger(Protocol):
    """What :func:`publish` needs of a logger (an rclpy node's ``get_logger()``)."""

    def error(self, message: str) -> Any:
        """Log one error line."""


def publish(publisher: Any, msg: Any, logger: Logger,
            shutting_down: Callable[[], bool]) -> bool:
    """Publish `msg` unless `shutting_down()`; return whether it was published."""
    if shutting_down():
        return False
    try:
        publisher.publish(msg)
    except Exception as exc:  # e.g. the context shut down meanwhile
        if not shutting_down():
            logger.error(f'publish failed on {_topic(publisher)}: {exc!r}')
        return False
    return True


def _topic(publisher: Any) -> str:
    try:
        return publisher.topic_name
    except Exception:  # a destroyed publisher has no name any more
        return 'a destroyed publisher'
