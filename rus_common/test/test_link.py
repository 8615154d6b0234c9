"""The one link monitor: states, exponential back-off with min/max, reported changes."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rus_common.link import (
    CONNECTED,
    CONNECTING,
    DISCONNECTED,
    RECONNECTED,
    WAITING,
    Backoff,
    LinkMonitor,
)

MS = 1_000_000


def test_backoff_doubles_to_the_maximum_and_resets() -> None:
    b = Backoff(0.1, 0.5)
    assert b.ready(0)
    waits = [b.failed(0) // MS for _ in range(5)]
    assert waits == [100, 200, 400, 500, 500]
    assert not b.ready(499 * MS) and b.ready(500 * MS)
    assert b.wait_s(300 * MS) == pytest.approx(0.2)
    b.reset()
    assert b.failed(1000 * MS) == 100 * MS and b.next_ns == 1100 * MS


@pytest.mark.parametrize(('lo', 'hi'), [(0.0, 1.0), (2.0, 1.0), (-1.0, 1.0)])
def test_bad_bounds_are_refused(lo: float, hi: float) -> None:
    with pytest.raises(ValueError):
        Backoff(lo, hi)
    with pytest.raises(ValueError):
        LinkMonitor(0.5, lo, hi)


def test_a_session_start_to_reconnect_reports_each_change_once() -> None:
    m = LinkMonitor(data_timeout_s=0.5, backoff_min_s=0.1, backoff_max_s=2.0)
    assert m.state == CONNECTING and m.should_open(0)
    assert m.open_failed(0, 'refused') is None                 # no change: still connecting
    assert m.failures_in_row == 1 and not m.should_open(50 * MS) and m.should_open(100 * MS)
    assert m.open_failed(100 * MS, 'refused') is None
    assert not m.should_open(250 * MS) and m.should_open(300 * MS)   # 200 ms the second time
    assert m.opened(300 * MS) == WAITING and m.failures_in_row == 0 and m.opens == 1
    assert m.data(310 * MS) == CONNECTED
    assert m.data(320 * MS) is None                             # streaming: no news
    assert not m.timed_out(820 * MS) and m.timed_out(821 * MS)
    assert m.lost(821 * MS, 'no data') == f'{DISCONNECTED}: no data'
    assert m.lost(822 * MS, 'again') is None                    # already closed
    # After a session that streamed, the first retry waits only the minimum.
    assert not m.should_open(900 * MS) and m.should_open(921 * MS)
    m.opened(921 * MS)
    line = m.data(1021 * MS)
    assert line.startswith(RECONNECTED) and 'after 0.2 s' in line and m.reconnects == 1
    assert m.disconnects == 1 and m.open_failures == 2


def test_a_session_without_data_keeps_backing_off() -> None:
    m = LinkMonitor(data_timeout_s=0.05, backoff_min_s=0.1, backoff_max_s=0.4)
    t = 0
    delays = []
    for _ in range(4):
        while not m.should_open(t):
            t += MS
        m.opened(t)
        t += 60 * MS
        assert m.timed_out(t)
        m.lost(t, 'silent')
        lost_at = t
        while not m.should_open(t):
            t += MS
        delays.append((t - lost_at) // MS)
    assert delays == [100, 200, 400, 400]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from(['fail', 'open', 'data', 'lose']), max_size=60))
def test_retry_delay_stays_within_bounds(events: list[str]) -> None:
    m = LinkMonitor(data_timeout_s=0.5, backoff_min_s=0.1, backoff_max_s=2.0)
    t = 0
    for e in events:
        t += 10 * MS
        if e == 'fail' and not m.is_open:
            m.open_failed(t, 'x')
        elif e == 'open' and not m.is_open:
            m.opened(t)
        elif e == 'data' and m.is_open:
            m.data(t)
        elif e == 'lose':
            m.lost(t, 'x')
        assert 0.1 <= m.retry_in_s <= 2.0
        assert m.backoff.next_ns - t <= 2 * 10 ** 9
