"""Latency estimation on synthetic series with a known delay."""

import numpy as np
import pytest

from dataset_tools.corpus import FrameSeries, ImuArrays
from dataset_tools.latency import LatencyParams, PooledCurve, peak_lag_ms, session_curve


def _session(tau_s: float, seed: int, duration_s: float = 30.0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 0.005)
    rate = np.zeros(t.size)
    k = 0.5
    while k < duration_s - 2:                      # bursts of rotation between stills
        d = rng.uniform(0.4, 1.5)
        sel = (t >= k) & (t < k + d)
        rate[sel] = rng.uniform(0.1, 1.0) * np.sin(np.pi * (t[sel] - k) / d) ** 2
        k += d + rng.uniform(0.4, 1.2)
    gyro = np.stack([rate, 0.3 * rate, np.zeros_like(rate)], 1) + rng.normal(0, 0.003,
                                                                            (t.size, 3))
    imu = ImuArrays((t * 1e9).astype(np.int64), np.tile([0, 0, 0, 1.0], (t.size, 1)), gyro,
                    np.zeros((t.size, 3)))
    stamps = np.arange(1.0, duration_s - 0.5, 0.1)
    stamps = stamps + rng.uniform(0, 0.004, stamps.size)
    cum = np.concatenate([[0], np.cumsum(np.linalg.norm(gyro[:, :2], axis=1)) * 0.005])
    box = np.interp(stamps[1:] - tau_s, t, cum[:-1]) - np.interp(stamps[:-1] - tau_s, t,
                                                                   cum[:-1])
    change = np.concatenate([[np.nan], 40 * np.tanh(3 * box) + rng.normal(0, 0.5, box.size)])
    return imu, FrameSeries((stamps * 1e9).astype(np.int64), change)


@pytest.mark.parametrize('tau_s', [0.0, 0.08, 0.2, 0.35])
def test_pooled_peak_recovers_delay(tau_s):
    params = LatencyParams()
    pooled = PooledCurve(params.lags_ms)
    for seed in range(6):
        c = session_curve(*_session(tau_s, seed), params)
        assert c is not None and c.n > 100
        pooled.add(c)
    assert pooled.curve.peak_ms == pytest.approx(tau_s * 1e3, abs=5.0)
    assert pooled.sessions == 6


def test_too_few_frames_gives_no_curve():
    imu, fr = _session(0.1, 0)
    assert session_curve(imu, FrameSeries(fr.t_ns[:5], fr.change[:5])) is None


def test_parabolic_peak():
    lags = np.arange(0.0, 100.0, 10.0)
    r = -((lags - 43.0) ** 2)
    assert peak_lag_ms(lags, r) == pytest.approx(43.0)
    assert peak_lag_ms(lags, np.full(10, np.nan)) != peak_lag_ms(lags, np.full(10, np.nan))
