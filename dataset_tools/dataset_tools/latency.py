"""Effective image latency (paper Sec. III-B, Fig. 2e).

A frame stamped ``t_k`` (host arrival) shows the probe as it was at ``t_k - tau``. The change
between consecutive frames, ``c_k = mean |f_k - f_{k-1}|`` of a decimated frame, then follows
the rotation accumulated between their content times: the box integral of the gyro magnitude

    G_k(tau) = integral_{t_{k-1} - tau}^{t_k - tau} |omega(t) - b| dt,

with ``b`` the session's gyro bias. ``tau`` is the lag that maximizes the correlation of ``c``
with ``G(tau)``.

**Edge-keyed variant (the pipeline's).** Tissue-fixed speckle makes image change step-shaped: a
frame changes as a whole when the probe moved since the last one and barely otherwise, whatever
the speed. Against a smooth gyro box integral such a step correlates over a broad plateau, and
the slow ramps at move ends bias the peak. The pipeline therefore replaces |omega - b| by the
indicator of the segmented moves (1 between a move's fitted onset and offset, 0 elsewhere):
``G_k(tau)`` is then the fraction of frame k's content interval spent moving, a step series
whose edges are the move onsets and ends, and the correlation peaks sharply where the image
steps line up with them. The onset and end of image change lag the fitted edges by the same
amount (the model's ramps are symmetric), so the peak is not biased by it.

The correlation is Pearson's. (A rank correlation was tried: it is indifferent
to the saturation of image change at large motion, but it weights the many still-frame pairs,
whose order is noise, like the few that carry the motion, and its per-session peaks scattered
~10x more on synthetic sessions: SD 20-26 ms against 2 ms.)

Per session the curve ``r_s(tau)`` on a lag grid is kept with its sample count ``n_s``; the pooled
curve is ``sum n_s r_s / sum n_s`` (the correlation of the per-session standardized series), so
the reduction needs only the curves, never the series. The estimate is the pooled curve's peak,
refined by a parabola through the grid's three best points. It is removed once, for all
sessions, when frames are matched to IMU time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dataset_tools.corpus import FrameSeries, ImuArrays


@dataclass(frozen=True)
class LatencyParams:
    min_lag_ms: float = -200.0
    max_lag_ms: float = 600.0
    step_ms: float = 2.0
    min_pairs: int = 20
    """A session with fewer frame pairs contributes no curve."""

    def __post_init__(self) -> None:
        if not (self.step_ms > 0 and self.max_lag_ms > self.min_lag_ms):
            raise ValueError('LatencyParams: need step_ms > 0 and max_lag_ms > min_lag_ms')

    @property
    def lags_ms(self) -> np.ndarray:
        n = int(round((self.max_lag_ms - self.min_lag_ms) / self.step_ms)) + 1
        return self.min_lag_ms + self.step_ms * np.arange(n)


@dataclass(frozen=True)
class LatencyCurve:
    """Correlation against lag (ms) from ``n`` frame pairs."""

    lags_ms: np.ndarray
    r: np.ndarray
    n: int

    @property
    def peak_ms(self) -> float:
        return peak_lag_ms(self.lags_ms, self.r)


def gyro_bias(gyro: np.ndarray, quantile: float = 0.3) -> np.ndarray:
    """Median gyro over the quietest ``quantile`` of samples (rad/s): the still-time bias."""
    mag = np.linalg.norm(gyro, axis=1)
    if mag.size == 0:
        return np.zeros(3)
    quiet = mag <= np.quantile(mag, quantile)
    return np.median(gyro[quiet], axis=0)


def session_curve(imu: ImuArrays, frames: FrameSeries,
                  params: LatencyParams = LatencyParams(),
                  moves: list[tuple[int, int]] | None = None) -> LatencyCurve | None:
    """The correlation curve of one session, or None if it has too few usable frame pairs.

    With ``moves`` ((onset_ns, offset_ns) of the segmented moves), the motion series is the
    fraction of each frame pair's content interval that lies inside a move (the edge-keyed
    estimator, module docstring); without, the box integral of the gyro magnitude."""
    lags = params.lags_ms
    if imu.t_ns.size < 2 or frames.t_ns.size < 2:
        return None
    t_imu = (imu.t_ns - imu.t_ns[0]) * 1e-9
    if moves is None:
        mag = np.linalg.norm(imu.gyro - gyro_bias(imu.gyro), axis=1)
    else:
        mag = np.zeros(t_imu.size)
        for on, off in moves:
            mag[(imu.t_ns >= on) & (imu.t_ns <= off)] = 1.0
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (mag[1:] + mag[:-1]) * np.diff(t_imu))])
    t_fr = (frames.t_ns - imu.t_ns[0]) * 1e-9
    c = frames.change[1:]
    t0, t1 = t_fr[:-1], t_fr[1:]
    shift = lags[:, None] * 1e-3
    a, b = t0[None, :] - shift, t1[None, :] - shift
    # Pairs whose box lies inside the IMU record at every lag.
    ok = np.isfinite(c) & (t0 - lags.max() * 1e-3 >= t_imu[0]) \
        & (t1 - lags.min() * 1e-3 <= t_imu[-1])
    if ok.sum() < params.min_pairs:
        return None
    g = np.interp(b[:, ok], t_imu, cum) - np.interp(a[:, ok], t_imu, cum)
    rc = c[ok] - c[ok].mean()
    rg = g - g.mean(axis=1, keepdims=True)
    den = np.sqrt((rc ** 2).sum() * (rg ** 2).sum(axis=1))
    r = np.where(den > 0, (rg * rc[None, :]).sum(axis=1) / np.where(den > 0, den, 1.0), 0.0)
    return LatencyCurve(lags, r, int(ok.sum()))


class PooledCurve:
    """Running pooled curve: ``add`` per-session curves, read ``curve``."""

    def __init__(self, lags_ms: np.ndarray) -> None:
        self.lags_ms = lags_ms
        self._sum = np.zeros(lags_ms.size)
        self.n = 0
        self.sessions = 0

    def add(self, curve: LatencyCurve) -> None:
        self._sum += curve.n * curve.r
        self.n += curve.n
        self.sessions += 1

    @property
    def curve(self) -> LatencyCurve:
        r = self._sum / self.n if self.n else np.full(self.lags_ms.size, np.nan)
        return LatencyCurve(self.lags_ms, r, self.n)


def peak_lag_ms(lags_ms: np.ndarray, r: np.ndarray) -> float:
    """Lag of the curve's maximum, refined by a parabola through the best three grid points."""
    if not np.any(np.isfinite(r)):
        return float('nan')
    i = int(np.nanargmax(r))
    if 0 < i < r.size - 1:
        y0, y1, y2 = r[i - 1], r[i], r[i + 1]
        den = y0 - 2.0 * y1 + y2
        if den < 0:
            off = 0.5 * (y0 - y2) / den
            return float(lags_ms[i] + off * (lags_ms[1] - lags_ms[0]))
    return float(lags_ms[i])
