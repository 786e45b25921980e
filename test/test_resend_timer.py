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
The adaptive resend timers of mission/link.py (RFC 6298), on a fake clock.

Every time is passed in (``now``), so the schedule is checked to the microsecond without a
socket or a sleep: the retransmission timeout srtt + 4 rttvar from the round-trip samples
(alpha 1/8, beta 1/4, the first sample R giving srtt R and rttvar R / 2), floored at
``min_timeout`` and capped at the spec timeout, the second resend after the same interval,
then doubling, the give-up deadline counted from the last progress, and the fixed
schedule when adaptation is off. The estimator's numbers are worked out here by hand.
"""

from __future__ import annotations

import itertools

from igwo_planner.mission.link import LinkConfig, ResendTimer, VehicleLink
import pytest

BASE, GIVE_UP = 0.25, 1.5   # the spec's item timeout; (retries + 1) x the default timeout


def _link(samples: tuple[float, ...] | list[float] = (), **options: float) -> VehicleLink:
    """Return an unconnected link whose round-trip estimator has seen `samples`."""
    link = VehicleLink(LinkConfig('udpout:127.0.0.1:9', **options))
    for rtt in samples:
        link._rtt.add(rtt)
    return link


def _rfc6298(samples: list[float]) -> float:
    """Return RTO = SRTT + 4 RTTVAR after `samples`, as RFC 6298 section 2 computes it."""
    srtt, rttvar = samples[0], samples[0] / 2.0
    for r in samples[1:]:
        rttvar = (1 - 1 / 4) * rttvar + 1 / 4 * abs(srtt - r)   # RTTVAR first, old SRTT
        srtt = (1 - 1 / 8) * srtt + 1 / 8 * r
    return srtt + 4.0 * rttvar


def _resend_due(timer: ResendTimer, now: float) -> None:
    """Let the timer act on a quiet wait at `now`; it must resend exactly then."""
    sent: list[float] = []
    assert not timer.quiet(now, lambda: sent.append(now))
    assert sent == [now]


def _timer(link: VehicleLink, now: float, **options: int) -> ResendTimer:
    timer = ResendTimer(link, BASE, GIVE_UP, **options)
    timer.progress(now)
    timer.sent(now)
    return timer


def test_the_hand_computed_rto_of_a_few_samples() -> None:
    samples = [0.010, 0.014, 0.006, 0.030, 0.012]
    rto = _rfc6298(samples)
    # By hand, sample by sample (srtt, rttvar): (0.010, 0.005), (0.0105, 0.00475),
    # (0.0099375, 0.0046875), (0.0124453125, 0.00853125), (0.0123896484375, 0.006509765625).
    assert rto == pytest.approx(0.0123896484375 + 4 * 0.006509765625, abs=1e-15)
    timer = _timer(_link(samples), now=100.0)
    assert timer.next_at - 100.0 == pytest.approx(rto, abs=1e-12)


def test_without_a_sample_the_spec_timeout_is_used() -> None:
    timer = _timer(_link(), now=5.0)
    assert timer.next_at == pytest.approx(5.0 + BASE)


def test_the_rto_is_floored_at_min_timeout_and_capped_at_the_spec_timeout() -> None:
    fast = _timer(_link([0.0005] * 8, min_timeout=0.02), now=0.0)
    assert fast.next_at == pytest.approx(0.02)
    slow = _timer(_link([0.9, 1.1, 1.0]), now=0.0)
    assert slow.next_at == pytest.approx(BASE)


def test_second_resend_waits_the_same_then_the_interval_doubles_up_to_the_spec() -> None:
    link = _link([0.010] * 20)   # a steady 10 ms link: srtt 10 ms, rttvar shrinks toward 0
    first = _rfc6298([0.010] * 20)
    assert 0.010 < first < 0.011
    timer = _timer(link, now=0.0)
    times = [0.0]
    while timer.next_at < GIVE_UP and len(times) < 10:
        now = timer.next_at
        times.append(now)
        _resend_due(timer, now)
    gaps = [b - a for a, b in itertools.pairwise(times)]
    expected = [max(0.02, first) * factor for factor in (1, 1, 2, 4, 8)]   # floor: 20 ms
    assert gaps[:5] == pytest.approx(expected)
    assert gaps[5:] == pytest.approx([BASE] * len(gaps[5:]))   # capped at the spec value
    assert timer.resends == len(times) - 1


def test_fixed_timeouts_resend_exactly_at_the_timeout() -> None:
    timer = _timer(_link([0.001] * 5, adaptive_timeouts=False), now=10.0)
    for k in range(1, 4):
        assert timer.next_at == pytest.approx(10.0 + k * BASE)
        _resend_due(timer, timer.next_at)


def test_give_up_counts_from_the_last_progress() -> None:
    timer = _timer(_link(), now=0.0)
    assert not timer.expired(GIVE_UP - 0.01) and timer.expired(GIVE_UP)
    timer.progress(1.0)        # an answer that moved the transfer on
    assert not timer.expired(GIVE_UP) and timer.expired(1.0 + GIVE_UP)
    timer.sent(1.2)            # a new request resets the resend count, not the deadline
    assert timer.resends == 0 and timer.expired(1.0 + GIVE_UP)


def test_no_resend_is_scheduled_past_the_deadline_or_the_resend_limit() -> None:
    timer = _timer(_link(), now=0.0, max_resends=2)
    _resend_due(timer, timer.next_at)
    _resend_due(timer, timer.next_at)
    assert timer.resends == 2 and timer.next_at == pytest.approx(GIVE_UP)
    late = _timer(_link(), now=0.0)
    _resend_due(late, GIVE_UP - 0.1)
    assert late.next_at == pytest.approx(GIVE_UP)   # min(now + interval, deadline)
