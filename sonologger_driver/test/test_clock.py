"""Device time -> host time: unwrap, offset and drift from receive times, resets."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sonologger_driver.clock import DEVICE_TIME_MOD, HostClockMapper, Unwrapper

RATE_HZ = 200.0


@given(start=st.integers(0, DEVICE_TIME_MOD - 1), steps=st.lists(st.integers(0, 2 ** 30),
                                                                   max_size=50))
def test_unwrap_follows_forward_steps_across_the_wrap(start: int, steps) -> None:
    u = Unwrapper()
    raw, total = start, start
    assert u.unwrap(raw) == start
    for s in steps:
        raw, total = (raw + s) % DEVICE_TIME_MOD, total + s
        assert u.unwrap(raw) == total


def test_unwrap_treats_a_large_step_as_backwards() -> None:
    u = Unwrapper()
    u.unwrap(1000)
    assert u.unwrap(500) == 500
    assert u.unwrap(DEVICE_TIME_MOD - 100) == -100      # behind zero, not +4e9


def _simulate(mapper: HostClockMapper, seconds: float, *, drift_ppm: float, offset_ns: int,
              device_start_us: int, seed: int, burst: int = 4):
    """A board sampling at 200 Hz (its clock ``drift_ppm`` fast), bytes arriving in bursts of
    ``burst`` samples after 0.3..3 ms, sometimes 20 ms. Returns (true host ns, stamp ns)."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE_HZ)
    true_ns = offset_ns + (np.arange(n) * 1e9 / RATE_HZ).astype(np.int64)
    dev_us = device_start_us + np.round((true_ns - offset_ns) * 1e-3 * (1 + drift_ppm * 1e-6))
    stamps = np.empty(n, dtype=np.int64)
    for i in range(0, n, burst):
        j = min(n, i + burst)
        latency = 300_000 + rng.exponential(700_000)
        if rng.random() < 0.05:
            latency += 20e6
        t_recv = int(true_ns[j - 1] + latency)
        stamps[i:j] = mapper.map_batch([int(d) % DEVICE_TIME_MOD for d in dev_us[i:j]], t_recv)
    return true_ns, stamps


@pytest.mark.parametrize('drift_ppm', [-80.0, 0.0, 50.0])
def test_stamps_track_the_sampling_instant_with_drift_and_a_wrap(drift_ppm: float) -> None:
    m = HostClockMapper(window_s=20.0, block_s=1.0)
    true_ns, stamps = _simulate(m, 60.0, drift_ppm=drift_ppm, offset_ns=5 * 10 ** 12,
                                device_start_us=DEVICE_TIME_MOD - 10_000_000, seed=1)
    err = (stamps - true_ns)[int(5 * RATE_HZ):]          # after the first blocks
    # The smallest latency (0.3 ms) is the floor that cannot be seen; jitter stays well below
    # the 5 ms sample period (the 20 ms bursts do not pull the stamps late).
    assert np.all(np.abs(err) < 1.5e6), (err.min(), err.max())
    assert abs(np.median(err) - 0.3e6) < 0.5e6
    assert np.all(np.diff(stamps) > 0)
    assert m.drift_ppm == pytest.approx(-drift_ppm, abs=15.0)
    assert m.resets == 0


def test_stamp_never_later_than_receive_and_first_sample_is_sane() -> None:
    m = HostClockMapper()
    assert m.map(123, 10_000_000) == 10_000_000
    assert m.map(5123, 10_004_000) <= 10_004_000


def test_device_clock_restart_resets_the_estimate_and_keeps_stamps_monotonic() -> None:
    m = HostClockMapper()
    t = 10 ** 12
    stamps = []
    for k in range(400):                                   # 2 s of a board
        stamps.append(m.map(50_000_000 + 5000 * k, t + 5_000_000 * k + 500_000))
    t2 = t + 5_000_000 * 400
    for k in range(400):                                   # it powers up again at device 0
        stamps.append(m.map(5000 * k, t2 + 5_000_000 * k + 500_000))
    assert m.resets == 1
    assert np.all(np.diff(stamps) > 0)
    assert abs(stamps[-1] - (t2 + 5_000_000 * 399)) < 1_000_000


def test_persistently_late_samples_reset_after_a_block() -> None:
    m = HostClockMapper(block_s=1.0, reset_threshold_s=0.5)
    t = 10 ** 12
    for k in range(400):
        m.map(5000 * k, t + 5_000_000 * k)
    for k in range(400, 800):                              # host sees everything 2 s late
        m.map(5000 * k, t + 5_000_000 * k + 2_000_000_000)
    assert m.resets == 1
    assert m.map(5000 * 800, t + 5_000_000 * 800 + 2_000_000_000) == pytest.approx(
        t + 5_000_000 * 800 + 2_000_000_000, abs=5_000_000)


def test_bad_configuration_is_refused() -> None:
    with pytest.raises(ValueError):
        HostClockMapper(window_s=1.0, block_s=1.0)
