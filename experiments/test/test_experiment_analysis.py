"""The force-bench scoring rules on synthetic signals with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.analysis import (
    NS,
    event_stats,
    hold_stats,
    pool_holds,
    retreat_episodes,
)


def test_hold_stats_discard_band_and_peak():
    t = np.arange(0, 30 * NS, NS // 1000)                 # 1 kHz for 30 s
    rng = np.random.default_rng(0)
    f = 2.0 - 0.01 + rng.normal(0.0, 0.02, t.size)
    f[:3000] = 9.0                                        # the first 3 s are discarded
    h = hold_stats(t, f, 2.0, 0, 30 * NS)
    assert h.n == 27000
    assert h.sd_n == pytest.approx(0.02, rel=0.05)
    assert h.mean_error_n == pytest.approx(-0.01, abs=0.001)
    assert h.in_band_pct == pytest.approx(100 * 0.9710, abs=1.0)   # P(|N(-0.01, 0.02)| <= 0.05)
    assert h.peak_n < 2.1
    pooled = pool_holds([h, h])
    assert pooled.n == 2 * h.n and pooled.peak_n == h.peak_n
    with pytest.raises(ValueError, match='samples'):
        hold_stats(t, f, 2.0, 0, 2 * NS)


def test_event_stats_injection_and_withdrawal():
    t = np.arange(0, 10 * NS, NS // 500)
    ts = t / NS
    # excursion rises to 0.8 N at 2 s, then decays at 0.2 N/s
    exc = np.where(ts < 1.0, 0.0, np.where(ts < 2.0, 0.8 * (ts - 1.0), 0.8 - 0.2 * (ts - 2.0)))
    z = 0.3 - 1e-4 * np.clip(ts - 1.0, 0, None)          # 0.1 mm/s retreat from 1 s
    inj = event_stats(t, 2.0 + exc, t, z, 1 * NS, 40.0, window_s=4.0, return_s=1.5)
    assert inj.kind == 'injection'
    assert inj.peak_n == pytest.approx(0.8, abs=0.01)
    assert inj.return_rate_n_s == pytest.approx(0.2, abs=0.01)
    assert inj.travel_mm == pytest.approx(0.4, abs=0.01)
    wd = event_stats(t, 2.0 - exc, t, z, 1 * NS, -40.0)
    assert wd.kind == 'withdrawal' and wd.peak_n == pytest.approx(0.8, abs=0.01)
    assert wd.return_rate_n_s == pytest.approx(0.2, abs=0.01)


def test_retreat_episodes():
    t = np.arange(0, 6 * NS, NS // 1000)
    ts = t / NS
    # one excursion: crosses 5 N at 1.0 s, peaks 5.5 N at 1.5 s, back under 5 at 2.0 s and
    # under 4.5 at 3.0 s; a second one that never reaches 5 N
    f = np.interp(ts, [0, 1.0, 1.5, 2.0, 3.0, 4.0, 4.5, 5.0, 6.0],
                  [4.0, 5.0, 5.5, 5.0, 4.5, 4.0, 4.9, 4.0, 4.0])
    eps = retreat_episodes(t, f)
    assert len(eps) == 1
    e = eps[0]
    assert e.peak_n == pytest.approx(5.5, abs=1e-3)
    assert e.above_retreat_s == pytest.approx(1.0, abs=0.003)
    assert e.to_below_warn_s == pytest.approx(2.0, abs=0.003)
