"""topic hz's numbers from arrival times stepped by hand."""

from __future__ import annotations

import math

import pytest

from rus_cli.rate import RateMeter, RateStats

MS = 1_000_000


def test_a_steady_stream_reads_its_rate_with_no_spread() -> None:
    meter = RateMeter()
    for i in range(11):
        meter.add(1_000 * MS + i * 100 * MS)
    s = meter.stats()
    assert s.rate_hz == pytest.approx(10.0)
    assert s.min_s == pytest.approx(0.1) and s.max_s == pytest.approx(0.1)
    assert s.std_dev_s == pytest.approx(0.0, abs=1e-12)
    assert s.window == 11


def test_jitter_shows_in_min_max_and_std_dev() -> None:
    meter = RateMeter()
    for t_ms in (0, 90, 200, 290, 400):        # periods 90, 110, 90, 110 ms
        meter.add(t_ms * MS)
    s = meter.stats()
    assert s.rate_hz == pytest.approx(10.0)
    assert s.min_s == pytest.approx(0.09) and s.max_s == pytest.approx(0.11)
    assert s.std_dev_s == pytest.approx(0.01)
    assert s.window == 5 and meter.count == 5


def test_one_arrival_is_no_rate() -> None:
    meter = RateMeter()
    assert meter.stats() is None
    meter.add(0)
    assert meter.stats() is None


def test_the_window_keeps_the_last_messages_only() -> None:
    meter = RateMeter(window=5)
    t = 0
    for _ in range(20):                 # 20 Hz first ...
        t += 50 * MS
        meter.add(t)
    for _ in range(4):                  # ... then 4 periods at 5 Hz fill the window of 5
        t += 200 * MS
        meter.add(t)
    s = meter.stats()
    assert s.rate_hz == pytest.approx(5.0)
    assert s.window == 5
    assert meter.count == 24


def test_time_going_back_starts_a_new_window() -> None:
    meter = RateMeter()
    for t in (0, 100, 200):
        meter.add(t * MS)
    meter.add(50 * MS)
    assert meter.stats() is None
    meter.add(60 * MS)
    assert meter.stats().rate_hz == pytest.approx(100.0)


def test_simultaneous_arrivals_are_an_infinite_rate_not_a_crash() -> None:
    meter = RateMeter()
    meter.add(5)
    meter.add(5)
    assert math.isinf(meter.stats().rate_hz)


def test_a_window_below_two_messages_is_refused() -> None:
    with pytest.raises(ValueError):
        RateMeter(window=1)


def test_the_printout_is_ros2_topic_hz_layout() -> None:
    text = RateStats(rate_hz=10.0, min_s=0.099, max_s=0.101, std_dev_s=0.00047,
                     window=11).format()
    assert text == ('average rate: 10.000\n'
                    '\tmin: 0.099s max: 0.101s std dev: 0.00047s window: 11')
