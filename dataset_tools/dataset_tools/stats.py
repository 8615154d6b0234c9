"""Behavioural statistics of the demonstrations (paper Sec. III-D, Fig. 2g) and the DIMC
parameters they give.

Inputs per chunk: its label theta (deg, probe frame x, y, z) and the lateral offset dx of the
last valid frame before its move (target-present chunks only).

- **Axis and sign.** Spearman rho of theta_i against dx for each axis i; the corrective axis is
  the one with the largest |rho|, the sign is sign(rho): a corrective rotation has
  sign(theta_axis) = sign * sign(dx).
- **Corrective indicator.** A chunk is corrective when sign * theta_axis * dx > 0 (its rotation
  reduces |dx| under the demonstrated sign).
- **Corrective fraction** per |dx| bin (default edges 0, 0.03, 0.06, 0.10, inf) with counts.
- **Dead band** (``dead_band_step_mle``): the |dx| at which the corrective fraction departs from
  chance. Model: P(corrective | |dx| = a) = 1/2 for a < d and p for a >= d (a step from chance);
  d and p are the maximum-likelihood values. For sorted |dx| the log-likelihood of every
  candidate d is a cumulative sum, so the scan is O(n log n). Chance is fixed at 1/2: inside the
  dead band the corrective axis still moves, with either sign. A bootstrap over chunks gives its
  spread.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import spearmanr

AXES = ('theta_x', 'theta_y', 'theta_z')
DEFAULT_BINS = (0.0, 0.03, 0.06, 0.10, math.inf)


@dataclass(frozen=True)
class AxisStat:
    axis: str
    rho: float
    p_value: float
    n: int


@dataclass(frozen=True)
class BinStat:
    lo: float
    hi: float
    n: int
    corrective: int

    @property
    def fraction(self) -> float:
        return self.corrective / self.n if self.n else float('nan')


@dataclass(frozen=True)
class DeadBand:
    dead_band: float
    p_above: float
    ci_low: float
    ci_high: float
    log_likelihood_gain: float
    """Log-likelihood of the step model over chance everywhere (nats)."""


@dataclass(frozen=True)
class Behaviour:
    axes: tuple[AxisStat, ...]
    axis: str
    axis_index: int
    sign: int
    bins: tuple[BinStat, ...]
    dead_band: DeadBand
    n: int


def axis_correlations(theta: np.ndarray, dx: np.ndarray) -> tuple[AxisStat, ...]:
    out = []
    for i, name in enumerate(AXES):
        if dx.size >= 3 and np.ptp(theta[:, i]) > 0 and np.ptp(dx) > 0:
            res = spearmanr(theta[:, i], dx)
            out.append(AxisStat(name, float(res.statistic), float(res.pvalue), int(dx.size)))
        else:
            out.append(AxisStat(name, float('nan'), float('nan'), int(dx.size)))
    return tuple(out)


def corrective(theta_axis: np.ndarray, dx: np.ndarray, sign: int) -> np.ndarray:
    return sign * theta_axis * dx > 0


def bin_fractions(abs_dx: np.ndarray, corr: np.ndarray,
                  edges: tuple[float, ...] = DEFAULT_BINS) -> tuple[BinStat, ...]:
    out = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (abs_dx >= lo) & (abs_dx < hi)
        out.append(BinStat(float(lo), float(hi), int(sel.sum()), int(corr[sel].sum())))
    return tuple(out)


def _step_scan(a: np.ndarray, c: np.ndarray, max_dead_band: float) -> tuple[float, float, float]:
    """(d, p, log-likelihood gain over chance) of the step-from-chance model."""
    order = np.argsort(a, kind='stable')
    a, c = a[order], c[order].astype(float)
    n = a.size
    # Candidate i: points i..n-1 are above the step (d = a[i]); suffix sums of c.
    k = np.cumsum(c[::-1])[::-1]                 # corrective count in i..n-1
    m = n - np.arange(n)                         # points in i..n-1
    p = np.clip(k / m, 0.5, 1.0 - 1e-12)
    gain = k * np.log(p / 0.5) + (m - k) * np.log((1.0 - p) / 0.5)
    # Ties: d is the first point of a run of equal |dx|.
    first = np.ones(n, bool)
    first[1:] = a[1:] != a[:-1]
    gain = np.where(first & (a <= max_dead_band), gain, -np.inf)
    i = int(np.argmax(gain))
    # The step lies between the last point below and the first above: take the midpoint.
    d = a[i] if i == 0 else 0.5 * (a[i - 1] + a[i])
    return float(d), float(k[i] / m[i]), float(gain[i])


def dead_band_step_mle(abs_dx: np.ndarray, corr: np.ndarray, *, max_dead_band: float = 0.2,
                       bootstrap: int = 200, seed: int = 0) -> DeadBand:
    """The step-from-chance dead band (module docstring) and a 90 % bootstrap interval."""
    a = np.asarray(abs_dx, float)
    c = np.asarray(corr, bool)
    if a.size < 10:
        return DeadBand(float('nan'), float('nan'), float('nan'), float('nan'), float('nan'))
    d, p, gain = _step_scan(a, c, max_dead_band)
    rng = np.random.default_rng(seed)
    boots = []
    for _ in range(bootstrap):
        idx = rng.integers(0, a.size, a.size)
        boots.append(_step_scan(a[idx], c[idx], max_dead_band)[0])
    lo, hi = (np.quantile(boots, [0.05, 0.95]) if boots else (math.nan, math.nan))
    return DeadBand(d, p, float(lo), float(hi), gain)


def behaviour(theta: np.ndarray, dx: np.ndarray, edges: tuple[float, ...] = DEFAULT_BINS,
              bootstrap: int = 200) -> Behaviour:
    """All of Fig. 2g from per-chunk theta (n, 3) deg and dx (n,) (target-present chunks)."""
    theta = np.asarray(theta, float).reshape(-1, 3)
    dx = np.asarray(dx, float)
    axes = axis_correlations(theta, dx)
    rhos = np.array([abs(s.rho) if math.isfinite(s.rho) else -1.0 for s in axes])
    i = int(np.argmax(rhos))
    sign = -1 if axes[i].rho < 0 else 1
    corr = corrective(theta[:, i], dx, sign)
    bins = bin_fractions(np.abs(dx), corr, edges)
    db = dead_band_step_mle(np.abs(dx), corr, bootstrap=bootstrap)
    return Behaviour(axes, AXES[i], i, sign, bins, db, int(dx.size))
