"""Monotonic -> ROS stamps: one offset, monotonic per topic even when the clock reads jitter."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rus_common.stamps import ClockOffset, TopicStamps, observe_clocks

MS = 1_000_000
OFFSET = 1_750_000_000_000_000_000 - 12_345 * MS      # ROS (system) time minus monotonic


class Machine:
    """A host whose threads are preempted: a clock read pair is ``delay`` ns apart."""

    def __init__(self, offset_ns: int = OFFSET) -> None:
        self.now = 10 * 10 ** 9            # monotonic ns
        self.offset_ns = offset_ns         # the true ROS - monotonic

    def read_pair_old(self, delay_ns: int) -> tuple[int, int]:
        """The old conversion's reads: ROS now, then (``delay_ns`` later) monotonic now."""
        ros = self.now + self.offset_ns
        return ros, self.now + delay_ns

    def observe(self, off: ClockOffset, d1: int, d2: int) -> None:
        before = self.now
        ros = self.now + d1 + self.offset_ns
        off.observe(before, ros, self.now + d1 + d2)


_events = st.lists(st.one_of(
    # a batch of samples received at one instant (k frames of one recv), then time passes
    st.tuples(st.just('batch'), st.integers(1, 6), st.integers(0, 20 * MS)),
    # a clock observation with preemption between the reads (sometimes long)
    st.tuples(st.just('observe'), st.integers(0, 30 * MS), st.integers(0, 30 * MS)),
), min_size=1, max_size=80)


@settings(max_examples=300, deadline=None)
@given(first=st.tuples(st.integers(0, 5 * MS), st.integers(0, 5 * MS)), events=_events)
def test_stamps_increase_for_increasing_monotonic_inputs_whatever_the_jitter(first, events):
    m = Machine()
    off = ClockOffset()
    m.observe(off, *first)
    topic = TopicStamps(off)
    stamps: list[int] = []
    errors: list[int] = []
    for kind, a, b in events:
        if kind == 'observe':
            m.observe(off, a, b)
            continue
        for _ in range(a):
            held = topic.held
            t = topic.ros_ns(m.now)
            stamps.append(t)
            if off.bracket_ns <= off.max_bracket_ns and topic.held == held:
                errors.append(abs(t - (m.now + OFFSET)))
        m.now += b
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
    # A stamp not held back behind the previous one is accurate to half the widest trusted
    # bracket (a held one is the previous stamp + 1 ns: order first).
    assert all(e <= off.max_bracket_ns // 2 + 1 for e in errors)


def test_the_old_conversion_swaps_samples_of_one_batch_and_this_one_does_not() -> None:
    # Two frames of one recv share t_recv. The old code read ROS now, then monotonic now, for
    # each: a preemption between the second frame's reads made its stamp the earlier one.
    m = Machine()
    t_recv = m.now
    ros1, mono1 = m.read_pair_old(delay_ns=1_000)
    ros2, mono2 = m.read_pair_old(delay_ns=300_000)          # preempted 0.3 ms between reads
    old1, old2 = ros1 - (mono1 - t_recv), ros2 - (mono2 - t_recv)
    assert old2 < old1                                       # backwards, by the jitter
    off = ClockOffset()
    m.observe(off, 1_000, 1_000)
    topic = TopicStamps(off)
    new1, new2 = topic.ros_ns(t_recv), topic.ros_ns(t_recv)
    assert new2 == new1 + 1 and abs(new1 - (t_recv + OFFSET)) <= 1_000


def test_read_jitter_never_moves_the_offset_and_wide_reads_are_ignored() -> None:
    m = Machine()
    off = ClockOffset()
    m.observe(off, 2_000, 2_000)
    first = off.offset_ns
    for d in (0, 10_000, 400_000, 990_000):
        m.observe(off, d, 0)
        m.observe(off, 0, d)
    assert off.offset_ns == first and off.changes == 1
    m.observe(off, 20 * MS, 1_000)                          # preempted 20 ms mid-read
    assert off.offset_ns == first and off.ignored == 1


def test_a_first_estimate_from_a_wide_read_is_refined() -> None:
    m = Machine()
    off = ClockOffset()
    m.observe(off, 30 * MS, 0)                              # start-up under load
    assert abs(off.offset_ns - OFFSET) == 15 * MS
    m.observe(off, 2_000, 2_000)
    assert abs(off.offset_ns - OFFSET) <= 1_000


def test_real_clock_steps_are_followed_and_small_backward_ones_keep_the_order() -> None:
    m = Machine()
    off = ClockOffset()
    m.observe(off, 1_000, 1_000)
    topic = TopicStamps(off)
    t0 = topic.ros_ns(m.now)
    m.now += 8 * MS
    m.offset_ns += 10 ** 9                                 # NTP steps the system clock +1 s
    m.observe(off, 1_000, 1_000)
    t1 = topic.ros_ns(m.now)
    assert abs(t1 - (m.now + m.offset_ns)) <= 1_000 and t1 > t0
    m.now += 8 * MS
    m.offset_ns -= 5 * MS                                  # a 5 ms step back
    m.observe(off, 1_000, 1_000)
    held = [topic.ros_ns(m.now + k * MS) for k in range(8)]
    assert all(b > a for a, b in zip([t1, *held], held, strict=False))   # still in order...
    assert abs(held[-1] - (m.now + 7 * MS + m.offset_ns)) <= 1_000   # ...and back on time
    m.offset_ns -= 10 * 10 ** 9                            # sim time restarted: 10 s back
    m.observe(off, 1_000, 1_000)
    t2 = topic.ros_ns(m.now + 8 * MS)
    assert t2 < held[-1] and abs(t2 - (m.now + 8 * MS + m.offset_ns)) <= 1_000


def test_topics_are_independent_and_stamps_never_negative() -> None:
    off = ClockOffset()
    off.observe(100, 0, 100)                               # ROS time 0: no /clock yet
    a, b = TopicStamps(off), TopicStamps(off)
    assert a.ros_ns(50) == 0 and a.ros_ns(50) == 1
    assert b.ros_ns(50) == 0                              # b has its own history
    with pytest.raises(RuntimeError):
        ClockOffset().to_ros_ns(0)


def test_observe_clocks_brackets_the_ros_read() -> None:
    reads: list[str] = []
    t = iter([1_000, 3_000])

    def mono() -> int:
        reads.append('mono')
        return next(t)

    def ros() -> int:
        reads.append('ros')
        return 5_000_000
    off = ClockOffset()
    assert observe_clocks(off, ros, mono)
    assert reads == ['mono', 'ros', 'mono']
    assert off.offset_ns == 5_000_000 - 2_000 and off.bracket_ns == 2_000
