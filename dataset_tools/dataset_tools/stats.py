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
- **Dead band** (``dead_band_posterior``): the |dx| at which the corrective fraction departs from
  chance. Model (a hinge with an exponential rise):

      P(corrective | |dx| = a) = 1/2                                 for a < d
                               = 1/2 + A (1 - exp(-(a - d) / s))     for a >= d

  (s = 0 is a step from chance to 1/2 + A). The dead band is the **posterior mean** of d under
  flat priors on a grid (d 0 .. 0.2 by 1e-3, A 0.01 .. 0.5, s over ``RISE_SCALES`` 0 .. 0.1,
  the step one of them), with s and A marginalised; its 90 % credible interval is the spread.
  Why not the maximum likelihood: d and s trade off (a late sharp rise and an early slow one
  fit a few hundred moves almost equally), so the joint maximum jumps between them. Bias and
  SD on labels drawn from the model at a corpus's own |dx| (README): a graded rise (s = 0.02,
  d = 0.03) 0.031 +- 0.008 at 30 sessions, 0.030 +- 0.004 at 268; a step at 0.05 0.042 +-
  0.007 at ~300 moves, 0.049 +- 0.001 at ~1,600. (A prior of 1/2 on the step, used before,
  halved the step's small-sample bias but turned a chance jump in a graded rise's data into a
  spike of posterior mass: +0.017 on the 268-session demo_flipped corpus.) The data are binned
  in |dx| at 1e-3, so a fit costs the same for any corpus size and needs no bootstrap. Chance
  is fixed at 1/2: inside the dead band the corrective axis still moves, with either sign.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
from scipy.stats import spearmanr

from dataset_tools.errors import TableError
from dataset_tools.table import read_rows

AXES = ('theta_x', 'theta_y', 'theta_z')
MIN_TARGET_CHUNKS = 10
"""Fewest target-present chunks the statistics are computed from."""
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
    """Corrective fraction far above the dead band (the model's p)."""
    ci_low: float
    ci_high: float
    log_likelihood_gain: float
    """Log-likelihood of the model over chance everywhere (nats)."""
    rise: float = 0.0
    """The model's s: |dx| over which the fraction rises by 63 % of its step."""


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


BIN_WIDTH = 1e-3


RISE_SCALES = (0.0, 0.0025, 0.005, 0.0075, 0.01, 0.015, 0.02, 0.03, 0.04, 0.06, 0.08, 0.1)
RISE_STEPS = tuple(np.linspace(0.01, 0.5, 50))


def dead_band_posterior(abs_dx: np.ndarray, corr: np.ndarray, *, max_dead_band: float = 0.2,
                        scales: tuple[float, ...] = RISE_SCALES,
                        steps: tuple[float, ...] = RISE_STEPS) -> DeadBand:
    """The hinge-exponential dead band as the posterior mean of d (module docstring), with its
    90 % credible interval, the most probable rise s and the fraction far above, 1/2 + A.
    Flat priors over d, A and the grid of s (the sharp step s = 0 is one of its shapes): at the
    paper's corpus size (~1,600 moves) this is unbiased for a step and for graded rises alike
    (+-0.001; a prior favouring the step made a chance jump in a graded rise's data a spike of
    posterior mass, +0.017 on one 268-session corpus)."""
    a = np.asarray(abs_dx, float)
    c = np.asarray(corr, bool)
    ok = np.isfinite(a)
    a, c = a[ok], c[ok]
    if a.size < 10:
        return DeadBand(float('nan'), float('nan'), float('nan'), float('nan'), float('nan'))
    nb = int(math.ceil(min(float(a.max()), 0.5) / BIN_WIDTH)) + 1
    idx = np.minimum((a / BIN_WIDTH).astype(int), nb - 1)
    n = np.bincount(idx, minlength=nb).astype(float)
    k = np.bincount(idx, weights=c.astype(float), minlength=nb)
    centre = (np.arange(nb) + 0.5) * BIN_WIDTH
    keep = n > 0
    n, k, centre = n[keep], k[keep], centre[keep]
    ds = np.arange(0.0, max_dead_band + BIN_WIDTH / 2, BIN_WIDTH)
    amp = np.asarray(steps, float)
    over = centre[None, :] - ds[:, None]                                  # (D, B)
    ll = np.empty((len(scales), ds.size, amp.size))
    for i, s in enumerate(scales):
        if s == 0.0:
            q = (over >= 0).astype(float)
        else:
            q = np.where(over >= 0, -np.expm1(-np.clip(over, 0, None) / s), 0.0)
        P = np.clip(0.5 + amp[:, None, None] * q[None], 1e-12, 1 - 1e-12)   # (A, D, B)
        ll[i] = (k * np.log(P / 0.5) + (n - k) * np.log((1 - P) / 0.5)).sum(-1).T
    best = np.unravel_index(int(np.argmax(ll)), ll.shape)
    w = np.exp(ll - ll.max())
    wd = w.sum(axis=(0, 2))
    wd /= wd.sum()
    d = float((wd * ds).sum())
    cdf = np.cumsum(wd)
    lo, hi = (float(ds[min(int(np.searchsorted(cdf, q_)), ds.size - 1)]) for q_ in (0.05, 0.95))
    return DeadBand(d, 0.5 + float(amp[best[2]]), min(lo, d), max(hi, d), float(ll.max()),
                    float(scales[best[0]]))


def behaviour(theta: np.ndarray, dx: np.ndarray, edges: tuple[float, ...] = DEFAULT_BINS,
              *, move_theta: np.ndarray | None = None,
              move_dx: np.ndarray | None = None) -> Behaviour:
    """All of Fig. 2g. rho, axis and sign from per-chunk theta (n, 3) deg and dx (n,)
    (target-present, gate-valid chunks); the corrective fraction per bin and the dead band from
    per-move theta and dx when given (a move is one decision: its chunks share its dx, and its
    whole rotation carries its sign far better than a short tail chunk), else from the chunks."""
    theta = np.asarray(theta, float).reshape(-1, 3)
    dx = np.asarray(dx, float)
    axes = axis_correlations(theta, dx)
    rhos = np.array([abs(s.rho) if math.isfinite(s.rho) else -1.0 for s in axes])
    i = int(np.argmax(rhos))
    sign = -1 if axes[i].rho < 0 else 1
    if move_theta is not None and move_dx is not None and np.asarray(move_dx).size >= 10:
        th_u = np.asarray(move_theta, float).reshape(-1, 3)
        dx_u = np.asarray(move_dx, float)
    else:
        th_u, dx_u = theta, dx
    corr = corrective(th_u[:, i], dx_u, sign)
    bins = bin_fractions(np.abs(dx_u), corr, edges)
    db = dead_band_posterior(np.abs(dx_u), corr)
    return Behaviour(axes, AXES[i], i, sign, bins, db, int(dx.size))


CHUNK_TABLE_COLUMNS = ('theta_x', 'theta_y', 'theta_z', 'dx', 'valid')
"""The columns of ``chunks.csv`` (``rus_dataset analyze``) the statistics read."""


def load_chunk_table(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """theta (N, 3) deg and dx (N,) of the target-present chunks of a ``chunks.csv``: the rows
    with ``valid`` 1 (or True) and a dx (empty or ``nan``: no target). Raises
    :class:`TableError` naming the path, and for a bad cell its row (1 = the first after the
    header) and column."""
    theta: list[tuple[float, float, float]] = []
    dx: list[float] = []
    for r in read_rows(path, CHUNK_TABLE_COLUMNS, TableError):
        if r.text('valid') not in ('1', 'True') or r.text('dx') in ('', 'nan'):
            continue
        theta.append((r.number('theta_x', finite=True), r.number('theta_y', finite=True),
                      r.number('theta_z', finite=True)))
        dx.append(r.number('dx', finite=True))
    return np.asarray(theta, float).reshape(-1, 3), np.asarray(dx, float)
