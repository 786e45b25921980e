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
Which plan request the planner node's worker thread runs next, and which it cancels.

Two kinds of request, as in ros2/examples' single-goal action server plus Nav2's
``make_plan``: a *topic goal* (``goal_pose``; the newest one wins: it replaces a pending
goal and cancels the running one cooperatively through :attr:`Job.cancel`, which the
optimizer polls once per iteration) and a *service request* (``make_plan`` and the Nav2
action goals: always answered, each caller blocks in :meth:`Scheduler.call`, and requests
run in arrival order). A service request preempts a running topic goal, which is
re-queued, but a goal is preempted at most once, so a steady stream of requests cannot
starve it. The caller of a request may withdraw it by setting its :attr:`Job.cancel` (an
action goal canceled or preempted by its client): a running one stops at the optimizer's
next iteration, a queued one is answered at once without running. A topic goal that finds
no map or no start yet is *parked* and re-queued when one arrives. Besides plans, the
worker runs *background tasks* (the node's per-map preparation): work a
plan would otherwise do first, so it runs before the next plan and on the same thread,
never twice at once.

Every plan runs on one worker thread, never in the caller's thread (for the node: never in
an executor callback). Only threading here, no rclpy: the messages a job carries are opaque,
and the node injects what running a job means, so these rules are unit-tested with plain
threads (test/test_scheduling.py).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
import threading
import time
from typing import Any


@dataclass
class Job:
    """One plan request: a topic goal (newest wins) or a service request (always answered)."""

    goal: Any                         # the goal message; opaque here
    source: str                       # for the node's log line: 'goal_pose', 'replan', ...
    service: bool = False             # a service request, answered through `response`
    start: Any = None                 # service requests only; topic goals use the current start
    tolerance: float = 0.0
    received: float = field(default_factory=time.monotonic)
    cancel: threading.Event = field(default_factory=threading.Event)
    done: threading.Event = field(default_factory=threading.Event)
    waiting: bool = False             # no map or no start yet: planned when they arrive
    preempted: bool = False           # re-queued after a service request preempted it
    preempted_by: Job | None = None   # that service request: it runs before this goal
    response: Any = None              # what a service request answers; set by the run callback
    task: Callable[[Job], None] | None = None  # runs this job instead of the scheduler's `run`

    def requeued(self, source: str | None = None, preempted_by: Job | None = None) -> Job:
        """
        Return a fresh topic job for the same goal (after preemption, a new map or start).

        `preempted_by` is the service request that preempted this goal, if that is why.
        """
        return Job(goal=self.goal, source=source or self.source, received=time.monotonic(),
                   preempted=preempted_by is not None, preempted_by=preempted_by)


class Scheduler:
    """
    The request queue and the worker thread that runs it, one job at a time.

    `run(job)` plans one job (for a service request it sets ``job.response``), unless the
    job brings its own :attr:`Job.task`; an exception either raises goes to `on_error` and
    the worker carries on. One condition variable guards
    the queue; the callbacks run without it held. With `preempt` off, a service request
    neither preempts a running topic goal nor goes before a pending one: the jobs run in
    the order they arrived (the mission bridge: a service upload is not redone, while a
    newer route, a topic goal, cancels a running one, so the newest route wins).
    """

    def __init__(self, run: Callable[[Job], None], on_error: Callable[[Exception], None],
                 name: str = 'scheduler', preempt: bool = True) -> None:
        self._run, self._on_error = run, on_error
        self._preempt = preempt
        self._cond = threading.Condition()  # guards everything below up to the worker
        self._stopping = False
        self._current_goal: Job | None = None   # newest topic goal (pending or running)
        self._pending_goal: Job | None = None
        self._services: deque[Job] = deque()   # service requests, in arrival order
        self._running: Job | None = None
        self._tasks: dict[str, Callable[[], None]] = {}  # background tasks, in arrival order
        self._worker = threading.Thread(target=self._work, name=name, daemon=True)

    def start(self) -> None:
        """Start the worker thread."""
        self._worker.start()

    @property
    def stopping(self) -> bool:
        """Whether :meth:`stop` was called: no new job runs, the running one is canceled."""
        return self._stopping

    def canceled(self, job: Job) -> bool:
        """Return whether `job` should stop: superseded, preempted or shutting down."""
        return self._stopping or job.cancel.is_set()

    # ---------------------------------------------------------------- topic goals

    def submit(self, goal: Any, source: str, cancel_service: bool = False) -> None:
        """
        Make `goal` the current topic goal: it replaces a pending one, cancels a running one.

        With `cancel_service` a running service request is canceled too (its caller gets
        whatever the canceled run answers): the mission bridge's replan, which must not
        wait for an upload of a route that the newest map blocks.
        """
        with self._cond:
            if cancel_service and self._running is not None and self._running.service:
                self._running.cancel.set()
            self._queue_goal(Job(goal=goal, source=source))

    def replan(self, source: str, always: bool) -> bool:
        """
        Re-queue the current goal after new input (a map) if it waits for it, or `always`.

        Return whether it was re-queued; a running plan of it is canceled.
        """
        with self._cond:
            goal = self._current_goal
            if goal is None or not (goal.waiting or always):
                return False
            self._queue_goal(goal.requeued(source))
            return True

    def wake_waiting(self) -> None:
        """Re-queue the current goal if it waits for input (a start arrived) and is not queued."""
        with self._cond:
            self._wake_waiting()

    def park(self, job: Job, ready: Callable[[], bool]) -> None:
        """
        Keep topic goal `job` until its input arrives (:meth:`replan`, :meth:`wake_waiting`).

        `ready` says whether the input is there by now; it is asked under the lock, so input
        that arrived while `job` was being set up, before this call, is not missed: the
        input's setter stores it first and calls :meth:`wake_waiting` (or :meth:`replan`)
        after, which then sees ``job.waiting``.
        """
        with self._cond:
            job.waiting = True
            if ready():
                self._wake_waiting()

    def drop_goal(self) -> None:
        """Forget the current topic goal, pending or parked; a running one is canceled."""
        with self._cond:
            if self._running is not None and not self._running.service:
                self._running.cancel.set()
            self._current_goal = self._pending_goal = None

    def _queue_goal(self, job: Job) -> None:
        """Make `job` the current goal and cancel the running one (lock held)."""
        self._current_goal = job
        self._pending_goal = job
        if self._running is not None and not self._running.service:
            self._running.cancel.set()
        self._cond.notify_all()

    def _wake_waiting(self) -> None:
        goal = self._current_goal
        if goal is not None and goal.waiting and self._pending_goal is None:
            self._queue_goal(goal.requeued())

    # ---------------------------------------------------------------- background tasks

    def background(self, key: str, task: Callable[[], None]) -> None:
        """
        Run `task` on the worker before the next job; it replaces a pending task of `key`.

        For work a plan would do first anyway (the per-map caches): running
        it now, on the worker, takes it off the first plan's latency without doing it twice
        or in parallel with a plan on a small machine. Only the newest task per key runs
        (a map replaced before its preparation ran needs none); an exception it raises goes
        to `on_error`. A task does not run after :meth:`stop`.
        """
        with self._cond:
            if self._stopping:
                return
            self._tasks.pop(key, None)
            self._tasks[key] = task
            self._cond.notify_all()

    # ---------------------------------------------------------------- service requests

    def call(self, job: Job) -> Any:
        """
        Queue service request `job`, wait until it ran and return its response.

        Return None when stopping, or when `job` was withdrawn (its cancel set) before it ran.
        Several callers may wait at once (make_plan and the two actions); their requests run
        in arrival order.
        """
        with self._cond:
            if self._stopping:
                return None
            self._services.append(job)
            running = self._running
            # Preempt a topic goal once; a goal preempted before runs to its end, so
            # that a steady stream of requests cannot starve the topic goals.
            if self._preempt and running is not None and not running.service and (
                    not running.preempted and running is self._current_goal
                    and self._pending_goal is None):
                self._queue_goal(running.requeued(preempted_by=job))
            self._cond.notify_all()
        while not job.done.wait(0.1):
            if self._stopping:
                break
            if job.cancel.is_set():
                with self._cond:
                    if job in self._services:  # withdrawn before it ran: answer it now,
                        self._services.remove(job)  # not when the worker gets to it
                        job.done.set()
        return job.response

    # ---------------------------------------------------------------- results

    def if_current(self, job: Job, deliver: Callable[[], bool]) -> tuple[bool, bool]:
        """
        Call `deliver` unless a newer topic goal superseded `job`, atomically with submission.

        Return (current, what `deliver` returned, or False when superseded). A service
        request is always current.
        """
        with self._cond:
            current = job.service or job is self._current_goal
            return current, current and deliver()

    # ---------------------------------------------------------------- worker

    def _work(self) -> None:
        """
        Run background tasks and queued jobs one at a time, tasks first.

        A service request goes before a pending topic goal, except a goal that was
        preempted by an earlier request: the request that preempted a goal runs first,
        then the goal, and only then any later request. So a service caller waits for at
        most one plan besides its own, and a goal is delayed by at most one request.
        """
        while True:
            with self._cond:
                while not (self._stopping or self._tasks or self._services
                           or self._pending_goal):
                    self._cond.wait()
                if self._stopping:
                    return
                if self._tasks:
                    task = self._tasks.pop(next(iter(self._tasks)))
                else:
                    task = None
                    pending = self._pending_goal
                    goal_first = (pending is not None and pending.preempted and all(
                        queued is not pending.preempted_by for queued in self._services))
                    if not self._preempt and pending and self._services:
                        goal_first = pending.received < self._services[0].received
                    if self._services and not goal_first:
                        job = self._services.popleft()
                    else:
                        job, self._pending_goal = self._pending_goal, None
                    if job.service and job.cancel.is_set():  # withdrawn while it waited
                        job.done.set()
                        continue
                    self._running = job
            if task is not None:
                try:
                    task()
                except Exception as exc:  # the worker must outlive any bug
                    self._on_error(exc)
                continue
            try:
                (job.task or self._run)(job)
            except Exception as exc:  # the worker must outlive any bug
                self._on_error(exc)
            finally:
                with self._cond:
                    self._running = None
                job.done.set()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the worker: the running job is canceled, and joined unless called from it."""
        with self._cond:
            self._stopping = True
            self._tasks.clear()
            for job in (self._running, self._pending_goal, *self._services):
                if job is not None:
                    job.cancel.set()
            self._cond.notify_all()
        if self._worker.is_alive() and threading.current_thread() is not self._worker:
            self._worker.join(timeout=timeout)
