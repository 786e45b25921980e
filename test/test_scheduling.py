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
The planner node's request scheduling with plain threads: no ROS graph, no planning.

The run callback here is a stand-in plan that runs until the test releases it or the
scheduler cancels it, and records the order jobs ran in, so each test drives the worker
step by step: what runs next, what is canceled, what a service caller gets back.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
import math
import queue
import threading
import time
from typing import Any

from igwo_planner.ros.scheduling import Job, Scheduler
import pytest

WAIT_S = 5.0  # generous on a loaded 2-core machine; every wait normally ends in ms


class Worker:
    """A scheduler whose jobs run until released (by goal), their duration, or canceled."""

    def __init__(self, preempt: bool = True) -> None:
        self.started: queue.Queue[Job] = queue.Queue()
        self.durations: dict[Any, float] = {}
        self.runs = 0
        self.ended: list[tuple[Any, str, bool]] = []  # (goal, source, canceled)
        self.errors: list[Exception] = []
        self.threads: set[str] = set()
        self._released: set[Any] = set()
        self._lock = threading.Lock()
        self.scheduler = Scheduler(self._run, self.errors.append, name='test_worker',
                                   preempt=preempt)
        self.scheduler.start()

    def _run(self, job: Job) -> None:
        self.threads.add(threading.current_thread().name)
        if job.goal == 'boom':
            raise RuntimeError('a bug in the run callback')
        self.runs += 1
        self.started.put(job)
        ends = time.monotonic() + self.durations.get(job.goal, math.inf)
        while not self.scheduler.canceled(job) and time.monotonic() < ends:
            with self._lock:
                if job.goal in self._released:
                    break
            time.sleep(0.002)
        canceled = self.scheduler.canceled(job)
        if job.service:
            job.response = f'path to {job.goal}'
        self.ended.append((job.goal, job.source, canceled))

    def release(self, goal: Any) -> None:
        with self._lock:
            self._released.add(goal)

    def next_started(self) -> Job:
        return self.started.get(timeout=WAIT_S)

    def assert_idle(self, for_s: float = 0.2) -> None:
        """Assert that no job starts within `for_s`."""
        runs = self.runs
        time.sleep(for_s)
        assert self.runs == runs, 'an unexpected job started'

    def call(self, goal: Any) -> tuple[threading.Thread, list[Any]]:
        """Call the service from another thread (it blocks); return the thread and answer."""
        answer: list[Any] = []
        thread = threading.Thread(target=lambda: answer.append(self.scheduler.call(
            Job(goal=goal, source='make_plan', service=True))))
        thread.start()
        return thread, answer


@pytest.fixture
def worker() -> Iterator[Worker]:
    started = Worker()
    yield started
    started.scheduler.stop()


def wait_until(predicate: Callable[[], bool], what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while not predicate():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        time.sleep(0.002)


def test_a_goal_runs_on_the_worker_thread_not_the_submitter(worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    job = worker.next_started()
    assert (job.goal, job.source, job.service) == ('A', 'goal_pose', False)
    worker.release('A')
    wait_until(lambda: worker.ended, 'the goal to end')
    assert worker.ended == [('A', 'goal_pose', False)]
    assert worker.threads == {'test_worker'}
    assert job.done.wait(WAIT_S)
    worker.assert_idle()


def test_the_newest_goal_wins_cancels_the_running_one_and_replaces_a_pending_one(
        worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    first = worker.next_started()
    for goal in ('B', 'C', 'D'):
        worker.scheduler.submit(goal, 'goal_pose')
    assert first.cancel.wait(WAIT_S), 'the running goal was not canceled'
    assert worker.next_started().goal == 'D'
    worker.release('D')
    worker.assert_idle()
    assert worker.ended == [('A', 'goal_pose', True), ('D', 'goal_pose', False)]


def test_a_result_is_delivered_only_for_the_current_goal(worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    first = worker.next_started()
    assert worker.scheduler.if_current(first, lambda: True) == (True, True)
    worker.scheduler.submit('B', 'goal_pose')
    delivered: list[str] = []
    assert worker.scheduler.if_current(first, lambda: delivered.append('A') or True) == (
        False, False)
    assert not delivered, 'a superseded goal was delivered'
    service = Job(goal='S', source='make_plan', service=True)
    assert worker.scheduler.if_current(service, lambda: False) == (True, False)


def test_a_service_request_is_answered_and_never_canceled_by_goals(worker: Worker) -> None:
    thread, answer = worker.call('S')
    job = worker.next_started()
    assert job.service and job.goal == 'S'
    worker.scheduler.submit('A', 'goal_pose')  # queued behind the request, not cancelling it
    time.sleep(0.05)
    assert not job.cancel.is_set()
    worker.release('S')
    thread.join(WAIT_S)
    assert answer == ['path to S']
    assert worker.next_started().goal == 'A'
    worker.release('A')
    wait_until(lambda: len(worker.ended) == 2, 'the goal to end')
    assert worker.ended == [('S', 'make_plan', False), ('A', 'goal_pose', False)]


def test_a_service_request_preempts_a_running_goal_which_is_planned_again(
        worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    first = worker.next_started()
    thread, answer = worker.call('S')
    assert first.cancel.wait(WAIT_S), 'the running goal was not preempted'
    worker.release('A')
    worker.release('S')
    thread.join(WAIT_S)
    assert answer == ['path to S']
    wait_until(lambda: len(worker.ended) == 3, 'all three runs to end')
    assert worker.ended[0] == ('A', 'goal_pose', True)
    assert sorted(worker.ended[1:]) == [('A', 'goal_pose', False), ('S', 'make_plan', False)]
    worker.assert_idle()


def test_the_preempting_request_runs_before_the_preempted_goal(worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    first = worker.next_started()
    worker.call('S')
    assert first.cancel.wait(WAIT_S)
    assert worker.next_started().goal == 'S'


def test_a_stream_of_requests_preempts_a_goal_once_and_cannot_starve_it(
        worker: Worker) -> None:
    worker.durations.update({'A': 0.3, **{f'S{i}': 0.01 for i in range(8)}})
    worker.scheduler.submit('A', 'goal_pose')
    first = worker.next_started()
    for i in range(8):  # one caller at a time, as the node's service callback group
        thread, answer = worker.call(f'S{i}')
        thread.join(WAIT_S)
        assert answer == [f'path to S{i}']
    wait_until(lambda: ('A', 'goal_pose', False) in worker.ended, 'the goal to be planned')
    assert first.cancel.is_set()
    assert [end for end in worker.ended if end[0] == 'A'] == [
        ('A', 'goal_pose', True), ('A', 'goal_pose', False)]


def test_a_request_arriving_while_the_preempted_goal_runs_again_does_not_preempt_it(
        worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    first = worker.next_started()
    worker.release('S1')  # the preempting request ends as soon as it runs
    thread, _ = worker.call('S1')
    assert first.cancel.wait(WAIT_S)
    thread.join(WAIT_S)  # the preempted goal is never released: waiting for it would hang
    assert not thread.is_alive(), 'the preempting request waited for the preempted goal'
    again = next(job for job in iter(worker.next_started, None) if job.goal == 'A')
    worker.call('S2')
    time.sleep(0.1)
    assert again.preempted and not again.cancel.is_set(), 'a goal was preempted twice'


def test_a_parked_goal_is_planned_again_when_its_input_arrives(worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    job = worker.next_started()
    worker.scheduler.park(job, lambda: False)  # no map yet
    worker.release('A')
    worker.assert_idle()
    worker.scheduler.wake_waiting()  # a start arrived
    again = worker.next_started()
    assert (again.goal, again.source, again.waiting) == ('A', 'goal_pose', False)
    assert again is not job and again.received >= job.received


def test_input_that_arrived_while_a_goal_was_being_parked_is_not_missed(
        worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    job = worker.next_started()
    worker.scheduler.park(job, lambda: True)  # the map arrived before park() took the lock
    assert worker.next_started().goal == 'A'


def test_a_new_map_replans_a_parked_goal_always_or_a_running_one_when_asked(
        worker: Worker) -> None:
    assert not worker.scheduler.replan('replan', always=True), 'no goal yet'
    worker.scheduler.submit('A', 'goal_pose')
    running = worker.next_started()
    assert not worker.scheduler.replan('replan', always=False)
    assert not running.cancel.is_set()
    assert worker.scheduler.replan('replan', always=True)
    assert running.cancel.wait(WAIT_S)
    replanned = worker.next_started()
    assert (replanned.goal, replanned.source) == ('A', 'replan')
    worker.scheduler.park(replanned, lambda: False)
    worker.release('A')
    assert worker.scheduler.replan('replan', always=False), 'a parked goal waits for a map'
    assert worker.next_started().source == 'replan'


def test_wake_waiting_ignores_a_goal_that_is_not_parked(worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    worker.next_started()
    worker.scheduler.wake_waiting()
    worker.release('A')
    worker.assert_idle()
    assert worker.ended == [('A', 'goal_pose', False)]


def test_an_exception_in_a_run_is_reported_and_the_worker_carries_on(
        worker: Worker) -> None:
    worker.scheduler.submit('boom', 'goal_pose')
    wait_until(lambda: worker.errors, 'the error to be reported')
    assert isinstance(worker.errors[0], RuntimeError)
    thread, answer = worker.call('S')
    worker.release('S')
    thread.join(WAIT_S)
    assert answer == ['path to S']


def test_stop_cancels_the_running_job_ends_the_worker_and_answers_callers(
        worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    running = worker.next_started()
    thread, answer = worker.call('S')  # pending behind the preempted goal
    assert running.cancel.wait(WAIT_S)
    worker.scheduler.stop()   # the running job is never released: only a cancel ends it
    thread.join(WAIT_S)
    assert not thread.is_alive()
    assert worker.scheduler.stopping
    assert not any(t.name == 'test_worker' for t in threading.enumerate())
    assert worker.scheduler.call(Job(goal='late', source='make_plan', service=True)) is None
    worker.scheduler.submit('late', 'goal_pose')
    worker.assert_idle()
    assert all(goal != 'late' for goal, _, _ in worker.ended)
    assert len(answer) == 1


def test_background_tasks_run_on_the_worker_before_the_next_job_newest_per_key(
        worker: Worker) -> None:
    ran: list[tuple[str, str]] = []
    worker.scheduler.submit('A', 'goal_pose')
    running = worker.next_started()
    for name in ('status', 'map 1', 'map 2'):
        key = 'status' if name == 'status' else 'prepare'
        worker.scheduler.background(key, lambda name=name: ran.append(
            (name, threading.current_thread().name)))
    worker.scheduler.submit('B', 'goal_pose')  # cancels A; B waits for the tasks
    assert running.cancel.wait(WAIT_S)
    assert worker.next_started().goal == 'B'
    assert ran == [('status', 'test_worker'), ('map 2', 'test_worker')], \
        'not on the worker, not before the next job, or a replaced task ran'
    assert worker.ended[0] == ('A', 'goal_pose', True)


def test_a_failing_background_task_is_reported_and_none_runs_after_stop(
        worker: Worker) -> None:
    def broken() -> None:
        raise RuntimeError('a bug in a task')
    worker.scheduler.background('prepare', broken)
    wait_until(lambda: worker.errors, 'the error to be reported')
    assert isinstance(worker.errors[0], RuntimeError)
    thread, answer = worker.call('S')
    worker.release('S')
    thread.join(WAIT_S)
    assert answer == ['path to S']
    worker.scheduler.stop()
    ran: list[str] = []
    worker.scheduler.background('prepare', lambda: ran.append('late'))
    time.sleep(0.1)
    assert not ran


def test_several_waiting_callers_are_answered_in_arrival_order(worker: Worker) -> None:
    calls = [worker.call('S0')]  # keeps the worker busy while the others queue
    assert worker.next_started().goal == 'S0'
    for queued, goal in enumerate(('S1', 'S2', 'S3'), 1):  # make_plan and the two actions
        calls.append(worker.call(goal))
        wait_until(lambda n=queued: len(worker.scheduler._services) == n, 'the queue')
    worker.release('S0')
    for goal in ('S1', 'S2', 'S3'):
        assert worker.next_started().goal == goal
        worker.release(goal)
    for (thread, answer), goal in zip(calls, ('S0', 'S1', 'S2', 'S3'), strict=True):
        thread.join(WAIT_S)
        assert answer == [f'path to {goal}']


def test_a_withdrawn_request_is_answered_at_once_without_running() -> None:
    # Without preemption the running goal holds the worker, so the request stays queued
    # until it is withdrawn (with preemption the worker could take it first).
    worker = Worker(preempt=False)
    try:
        worker.scheduler.submit('A', 'goal_pose')
        worker.next_started()
        withdrawn = Job(goal='W', source='compute_path_to_pose', service=True)
        answer: list[Any] = []
        thread = threading.Thread(
            target=lambda: answer.append(worker.scheduler.call(withdrawn)))
        thread.start()
        wait_until(lambda: worker.scheduler._services, 'the request to queue')
        withdrawn.cancel.set()  # a client's cancel, or a newer goal of the same action
        thread.join(WAIT_S)
        assert answer == [None]
        worker.release('A')
        wait_until(lambda: worker.ended, 'the goal to end')
        worker.assert_idle()
        assert worker.ended == [('A', 'goal_pose', False)], 'a withdrawn request ran'
    finally:
        worker.scheduler.stop()


def test_a_running_request_is_withdrawn_through_its_cancel(worker: Worker) -> None:
    thread, answer = worker.call('S')
    job = worker.next_started()
    job.cancel.set()
    thread.join(WAIT_S)
    assert answer == ['path to S']  # what the run left (the node's: a canceled outcome)
    assert worker.ended == [('S', 'make_plan', True)]


def test_a_job_with_its_own_task_runs_that_on_the_worker(worker: Worker) -> None:
    ran: list[str] = []

    def task(job: Job) -> None:
        ran.append(threading.current_thread().name)
        job.response = 'from the task'
    assert worker.scheduler.call(Job(goal='T', source='action', service=True,
                                     task=task)) == 'from the task'
    assert ran == ['test_worker'] and worker.runs == 0


def test_drop_goal_cancels_the_running_goal_and_forgets_it(worker: Worker) -> None:
    worker.scheduler.submit('A', 'goal_pose')
    first = worker.next_started()
    worker.scheduler.drop_goal()
    assert first.cancel.wait(WAIT_S)
    assert not worker.scheduler.replan('map', always=True), 'a dropped goal was re-planned'
    worker.assert_idle()


def test_without_preemption_a_request_waits_for_the_running_goal_which_runs_once() -> None:
    worker = Worker(preempt=False)  # the mission bridge's: an upload is never redone
    try:
        worker.scheduler.submit('A', 'auto_upload')
        first = worker.next_started()
        thread, answer = worker.call('S')
        worker.assert_idle()
        assert not first.cancel.is_set(), 'the running goal was preempted'
        worker.release('A')
        assert worker.next_started().goal == 'S'
        worker.release('S')
        thread.join(WAIT_S)
        assert answer == ['path to S']
        worker.assert_idle()
        assert worker.ended == [('A', 'auto_upload', False), ('S', 'make_plan', False)]
    finally:
        worker.scheduler.stop()


@pytest.mark.parametrize('goal_first', [True, False])
def test_without_preemption_pending_jobs_run_in_the_order_they_arrived(
        goal_first: bool) -> None:
    worker = Worker(preempt=False)
    try:
        busy, _ = worker.call('S1')
        assert worker.next_started().goal == 'S1'
        if goal_first:
            worker.scheduler.submit('A', 'auto_upload')
            time.sleep(0.01)  # arrival times a clock tick apart
            later, answer = worker.call('S2')
        else:
            later, answer = worker.call('S2')
            wait_until(lambda: worker.scheduler._services, 'S2 queued')
            time.sleep(0.01)
            worker.scheduler.submit('A', 'auto_upload')
        worker.release('S1')
        busy.join(WAIT_S)
        order = [worker.next_started().goal]
        worker.release(order[0])
        order.append(worker.next_started().goal)
        worker.release(order[1])
        later.join(WAIT_S)
        assert order == (['A', 'S2'] if goal_first else ['S2', 'A'])
        assert answer == ['path to S2']
    finally:
        worker.scheduler.stop()


def test_a_newer_route_with_cancel_service_cancels_a_running_service_request() -> None:
    """The mission bridge's replan must not wait for an upload of a route the map blocks."""
    worker = Worker(preempt=False)
    try:
        thread, answer = worker.call('upload')
        assert worker.next_started().goal == 'upload'
        worker.scheduler.submit('plain', 'auto_upload')  # a newer route waits its turn
        worker.assert_idle()
        worker.scheduler.submit('replan', 'replan', cancel_service=True)
        thread.join(WAIT_S)
        assert answer == ['path to upload']
        assert worker.next_started().goal == 'replan'
        worker.release('replan')
        wait_until(lambda: len(worker.ended) == 2, 'the replan to end')
        assert worker.ended == [('upload', 'make_plan', True), ('replan', 'replan', False)]
    finally:
        worker.scheduler.stop()
