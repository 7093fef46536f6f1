# Copyright 2026 spindle_sim_ros contributors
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

"""PublishSchedule on a fake clock: order, due times, late count."""

import time

from spindle_sim_ros.pacing import Pacer, RUN, WAIT
from spindle_sim_ros.publish_schedule import GROUP, PublishSchedule


class FakeClock:
    """A clock the test moves by hand, s."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_sends_leave_at_their_due_times_in_order():
    clock = FakeClock()
    sched = PublishSchedule(clock)
    sent = []
    sched.push([(100.0 + k * 0.001, lambda k=k: sent.append((k, clock.now)))
                for k in range(10)])
    assert sched.run_due() > 0.0  # the first is due later than GROUP
    for step in range(12):
        clock.now = 100.0 + step * 0.001
        sched.run_due()
    assert [k for k, _ in sent] == list(range(10))
    # each left within GROUP before its due time, never after it here
    for k, at in sent:
        assert 100.0 + k * 0.001 - GROUP - 1e-12 <= at <= 100.0 + k * 0.001
    assert sched.late == 0 and sched.pending() == 0


def test_an_earlier_due_time_keeps_the_order():
    # a change of pace can start before the queued end: moved to it
    clock = FakeClock()
    sched = PublishSchedule(clock)
    sent = []
    sched.push([(101.0, lambda: sent.append('a'))])
    sched.push([(100.5, lambda: sent.append('b'))])
    clock.now = 100.6
    sched.run_due()
    assert sent == []
    clock.now = 101.0
    sched.run_due()
    assert sent == ['a', 'b']


def test_late_publications_are_counted_at_publication():
    clock = FakeClock()
    sched = PublishSchedule(clock)
    sched.push([(100.0, lambda: None), (100.01, lambda: None)],
               late_limit=0.02)
    clock.now = 100.025  # the block end 15 ms late: within its limit
    sched.run_due()
    assert sched.late == 0
    sched.push([(100.03, lambda: None)], late_limit=0.02)
    clock.now = 100.06  # 30 ms late
    sched.run_due()
    assert sched.late == 1
    assert abs(sched.take_max_lateness() - 0.03) < 1e-9  # float sums
    assert sched.take_max_lateness() == 0.0


def test_a_failing_send_does_not_stop_the_rest():
    clock = FakeClock()
    errors = []
    sched = PublishSchedule(clock, errors.append)
    sent = []

    def bad():
        raise RuntimeError('boom')
    sched.push([(100.0, bad), (100.0, lambda: sent.append(1))])
    sched.run_due()
    assert sent == [1] and len(errors) == 1


def test_the_thread_publishes_and_stops():
    sched = PublishSchedule()
    sent = []
    now = time.monotonic()
    sched.push([(now + 0.01 * k, lambda k=k: sent.append(k))
                for k in range(5)])
    sched.start()
    deadline = time.monotonic() + 5.0
    while len(sent) < 5 and time.monotonic() < deadline:
        time.sleep(0.01)
    sched.stop()
    assert sent == list(range(5))


def test_look_ahead_computes_early_and_measures_against_the_due_time():
    clock = FakeClock()
    pacer = Pacer(25600.0, 1024, 1.0, 10.0, clock, look_ahead=0.11)
    pacer.begin_tick(0)
    # at start, the blocks due within the look-ahead (+ half a block)
    index, runs = 0, 0
    while pacer.next_block(index) == RUN:
        index += 1024
        runs += 1
    assert runs == 3  # due at 40, 80, 120 ms <= 110 + 20 ms
    assert pacer.next_block(index) == WAIT
    assert pacer.lag(index) == 0.0
    # 40 ms late for computing but 60 ms before its due time: no lag
    clock.now += 0.1
    assert pacer.next_block(index) == RUN
    assert pacer.overruns == 0 and pacer.lag(index) == 0.0
