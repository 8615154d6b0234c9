"""Scoring of the force-bench experiments (paper Sec. IV-B), pure functions over sampled signals.

Signals are numpy arrays of integer nanosecond stamps and values; nothing here knows about ROS.
Definitions (the paper names the metrics, these are the exact rules used):

- **Hold** (Table I): samples of |F| from ``discard_s`` after the hold starts to its end. SD is
  the sample standard deviation, mean error = mean(|F|) - F*, in band = share of samples with
  ||F| - F*| <= band, peak = max |F|.
- **Event** (injection or withdrawal): baseline = mean |F| over the ``baseline_s`` before the
  event starts; peak = the largest |F| - baseline (injection) or baseline - |F| (withdrawal) from
  the event start to ``window_s`` after it; probe travel = |TCP z at the end of the window - TCP z
  at the start| along the beam; post-peak return rate = the excursion's decrease per second over
  the ``return_s`` after the peak (N/s, positive = back toward the baseline).
- **Retreat episode** (safety run): from the first sample >= the retreat threshold; time above it
  = total time with |F| >= threshold until the force is back under the warning threshold; time to
  warning = from the first crossing to the first sample under the warning threshold.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

NS = 1_000_000_000


@dataclass(frozen=True)
class HoldStats:
    target_n: float
    n: int
    sd_n: float
    mean_error_n: float
    in_band_pct: float
    peak_n: float


@dataclass(frozen=True)
class EventStats:
    kind: str               # 'injection' | 'withdrawal'
    peak_n: float           # excursion from the baseline [N], >= 0 unless the force moved away
    travel_mm: float        # probe travel along the beam during the window [mm]
    return_rate_n_s: float  # excursion decrease per second after the peak [N/s]


@dataclass(frozen=True)
class RetreatEpisode:
    peak_n: float
    above_retreat_s: float
    to_below_warn_s: float


def _window(t_ns: np.ndarray, start_ns: int, end_ns: int) -> np.ndarray:
    return (t_ns >= start_ns) & (t_ns < end_ns)


def hold_stats(t_ns: np.ndarray, force_n: np.ndarray, target_n: float, start_ns: int,
               end_ns: int, discard_s: float = 3.0, band_n: float = 0.05) -> HoldStats:
    sel = _window(t_ns, start_ns + int(discard_s * NS), end_ns)
    f = force_n[sel]
    if f.size < 2:
        raise ValueError(f'hold at {target_n} N has {f.size} samples after the discard')
    err = f - target_n
    return HoldStats(target_n, int(f.size), float(f.std(ddof=1)), float(err.mean()),
                     float(100.0 * np.mean(np.abs(err) <= band_n)), float(f.max()))


def pool_holds(holds: Sequence[HoldStats]) -> HoldStats:
    """Pool holds of one target across sessions: mean of SD, error and band; max of peaks."""
    if not holds:
        raise ValueError('no holds to pool')
    return HoldStats(holds[0].target_n, sum(h.n for h in holds),
                     float(np.mean([h.sd_n for h in holds])),
                     float(np.mean([h.mean_error_n for h in holds])),
                     float(np.mean([h.in_band_pct for h in holds])),
                     float(max(h.peak_n for h in holds)))


def event_stats(t_ns: np.ndarray, force_n: np.ndarray, tcp_t_ns: np.ndarray,
                tcp_z_m: np.ndarray, start_ns: int, volume_ml: float, *,
                baseline_s: float = 0.5, window_s: float = 4.0,
                return_s: float = 1.5) -> EventStats:
    kind = 'injection' if volume_ml > 0 else 'withdrawal'
    sign = 1.0 if volume_ml > 0 else -1.0
    base_sel = _window(t_ns, start_ns - int(baseline_s * NS), start_ns)
    win_sel = _window(t_ns, start_ns, start_ns + int(window_s * NS))
    if base_sel.sum() < 2 or win_sel.sum() < 2:
        raise ValueError(f'event at {start_ns} ns: too few force samples')
    baseline = float(force_n[base_sel].mean())
    excursion = sign * (force_n - baseline)
    idx = np.flatnonzero(win_sel)
    i_peak = idx[int(np.argmax(excursion[idx]))]
    peak = float(excursion[i_peak])
    t_peak = int(t_ns[i_peak])
    ret_sel = _window(t_ns, t_peak, t_peak + int(return_s * NS))
    if ret_sel.sum() >= 2:
        # least-squares slope of the excursion after the peak, sign flipped: decay is positive
        tt = (t_ns[ret_sel] - t_peak) / NS
        slope = float(np.polyfit(tt, excursion[ret_sel], 1)[0])
        rate = -slope
    else:
        rate = float('nan')
    z_sel_start = np.flatnonzero(tcp_t_ns >= start_ns)
    z_sel_end = np.flatnonzero(tcp_t_ns < start_ns + int(window_s * NS))
    if z_sel_start.size and z_sel_end.size:
        travel = abs(float(tcp_z_m[z_sel_end[-1]] - tcp_z_m[z_sel_start[0]])) * 1000.0
    else:
        travel = float('nan')
    return EventStats(kind, peak, travel, rate)


def retreat_episodes(t_ns: np.ndarray, force_n: np.ndarray, retreat_n: float = 5.0,
                     warn_n: float = 4.5) -> list[RetreatEpisode]:
    """Every excursion to >= retreat_n, until the force is back under warn_n."""
    out: list[RetreatEpisode] = []
    i, n = 0, len(force_n)
    while i < n:
        if force_n[i] < retreat_n:
            i += 1
            continue
        start = i
        j = i
        while j < n and force_n[j] >= warn_n:
            j += 1
        seg = slice(start, j)
        dt = np.diff(t_ns[start:j + 1]) / NS if j < n else np.diff(t_ns[start:j]) / NS
        above = force_n[seg][:len(dt)] >= retreat_n
        end_t = t_ns[j] if j < n else t_ns[-1]
        out.append(RetreatEpisode(float(force_n[seg].max()), float(np.sum(dt[above])),
                                  float((end_t - t_ns[start]) / NS)))
        i = j
    return out
