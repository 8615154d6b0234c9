"""Axis, sign, bins and the dead-band estimator on simulated behaviour."""

import numpy as np
import pytest

from dataset_tools.splits import split_of
from dataset_tools.stats import behaviour, bin_fractions, dead_band_posterior


def _behaviour(n, axis, sign, dead_band, p_hi, seed, scale=0.0):
    rng = np.random.default_rng(seed)
    dx = rng.uniform(-0.2, 0.2, n)
    theta = rng.normal(0, 3, (n, 3))
    over = np.clip(np.abs(dx) - dead_band, 0, None)
    p = p_hi * (1 - np.exp(-over / scale)) if scale else np.full(n, p_hi)
    corr = (np.abs(dx) >= dead_band) & (rng.random(n) < p)
    mag = np.abs(dx) / 0.01 * rng.uniform(0.5, 1.1, n)
    theta[corr, axis] = sign * np.sign(dx[corr]) * mag[corr]
    dx_meas = dx + rng.normal(0, 0.003, n)            # segmentation noise
    return theta, dx_meas


@pytest.mark.parametrize('axis,sign,dead_band,p_hi,scale', [
    (1, -1, 0.03, 0.92, 0.0), (0, 1, 0.05, 0.85, 0.0), (2, -1, 0.02, 0.9, 0.01),
    (1, 1, 0.07, 0.8, 0.0), (1, -1, 0.03, 0.84, 0.02), (0, -1, 0.05, 0.9, 0.02)])
def test_blind_axis_sign_dead_band(axis, sign, dead_band, p_hi, scale):
    theta, dx = _behaviour(3000, axis, sign, dead_band, p_hi, scale=scale,
                           seed=axis * 10 + int(dead_band * 100))
    b = behaviour(theta, dx)
    assert b.axis_index == axis and b.sign == sign
    assert b.dead_band.dead_band == pytest.approx(dead_band, abs=0.01)
    assert b.dead_band.ci_low <= b.dead_band.dead_band <= b.dead_band.ci_high
    inside = b.bins[0]
    assert inside.n > 0
    assert sum(x.n for x in b.bins) == 3000


def test_no_dead_band_and_no_behaviour():
    rng = np.random.default_rng(1)
    a = rng.uniform(0, 0.2, 2000)
    assert dead_band_posterior(a, rng.random(2000) < 0.9).dead_band < 0.01
    db = dead_band_posterior(a[:5], np.ones(5, bool))
    assert db.dead_band != db.dead_band          # NaN: too few


def test_bins_count_and_fraction():
    a = np.array([0.0, 0.01, 0.04, 0.05, 0.2, 0.3])
    c = np.array([True, False, True, True, True, False])
    bins = bin_fractions(a, c)
    assert [x.n for x in bins] == [2, 2, 0, 2]
    assert [x.corrective for x in bins] == [1, 2, 0, 1]
    assert bins[2].fraction != bins[2].fraction


def test_splits_deterministic_and_balanced():
    ids = [f'session_{i:04d}' for i in range(2000)]
    s = [split_of(i) for i in ids]
    assert s == [split_of(i) for i in ids]
    frac = {k: s.count(k) / len(s) for k in ('train', 'val', 'test')}
    assert frac['train'] == pytest.approx(0.7, abs=0.04)
    assert frac['val'] == pytest.approx(0.15, abs=0.03)
    with pytest.raises(ValueError):
        split_of('x', 0.9, 0.2)
