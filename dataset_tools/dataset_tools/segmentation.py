"""Still-move-still segmentation, relative-rotation labels (Eq. 1) and 1.6 s chunks.

**Stills** (paper Sec. III-B). The statistic is the magnitude of the mean bias-free rate over the
``window_s`` (0.30 s) window centred on each sample, g = |mean(omega - b)| (rad/s): a hand
rotation is coherent over 0.3 s, white gyro noise averages out. A sample is a still candidate
when g < the session's threshold (``noise_factor`` x its 10th percentile, clipped to
``gyro_thr_rad_s`` .. ``gyro_max_thr_rad_s``) and the accelerometer variation (norm of the
per-axis SDs over the window) is below a generous guard (it only vetoes shocks). Candidate runs
shorter than ``min_still_s`` are dropped.

Hand tremor (1-4 Hz, ~0.05 deg) makes the 0.3 s statistic of a held probe overlap that of a slow
move, so two checks over longer spans follow, both on the integrated rate (orientation):

- **tremor is not a move**: a gap between two still runs whose bracketing orientations (each the
  mean over the run) differ by less than ``min_rotation_deg`` is no move: the runs are joined;
- **a dip is not a still**: a run whose orientation drifts over its span (extended by half a
  window each side) faster than ``drift_thr_rad_s`` (least-squares slope; tremor averages out
  over >= 0.4 s, a move does not) lies inside a slow move and is dropped.

The bias b comes in **two passes**: the median rate of the quietest samples first (slow, long
moves pull it), with a loose drift check (``first_pass_drift_rad_s``, 0.012 rad/s); then the
median rate over the stills that pass found, and everything above again with the tight drift
check (0.008 rad/s). With the first bias alone the tight check dropped true stills (a bias
error of a few mrad/s is a drift) and the loose one let slow parts of 3-4 s moves through as
stills, which split such moves (demo_flipped: 5 % of moves got a mid-move dx, +0.016 on the
dead band).

Moves are the gaps between consecutive stills, with anchors ``a`` (the last sample of the still
before) and ``b`` (the first of the still after): the label theta_ab (Eq. 1) is insensitive to
where exactly the motion starts.

**Move extent.** Hand motion starts and ends smoothly, so any threshold on rate or angle finds the
onset late and the end early (tens to hundreds of ms), which shortens moves (the chunk count
falls) and shifts chunk edges (the per-chunk labels change). The onset and offset are instead
fitted: the rotation along the move's own axis (the integrated rate projected on the direction
between the two stills' orientations) is fitted by least squares with a smooth-move profile,
velocity rising as a raised cosine over a fraction r of the move, constant, then falling
symmetrically (r = 0.5 is a bell close to minimum jerk), with onset, duration, r, amplitude and
offset free. Accepted moves last ``min_move_s`` .. ``max_move_s`` (0.15 .. 8.0 s).

**Chunks** (the rule of ``sim_datasets.demos``): 1.6 s (``chunk_s``) windows at a 0.4 s
(``chunk_stride_s``) stride over the fitted extent [onset, offset] of an accepted move of
duration d: chunk j covers [onset + j stride, min(onset + j stride + chunk_s, offset)], and there
are 1 + ceil(max(0, d - chunk_s) / stride) of them (a move <= 1.6 s is one chunk; the last window
reaches the offset). The first chunk starts at anchor ``a`` and every chunk that reaches the
offset ends at anchor ``b`` (the extra spans are still, so the labels are unchanged by where the
motion exactly starts).

Eq. (1): theta_ab = log(R_PS R_ES(t_a)^T R_ES(t_b) R_PS^T)^vee in degrees, probe frame
(x lateral, y elevational, z beam).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from dataset_tools.corpus import ImuArrays
from dataset_tools.latency import gyro_bias


@dataclass(frozen=True)
class SegmentParams:
    window_s: float = 0.30
    gyro_thr_rad_s: float = 0.012
    noise_factor: float = 2.0
    gyro_max_thr_rad_s: float = 0.03
    accel_thr_m_s2: float = 0.4
    """Guard only: the accelerometer SD of a held probe is its noise (~0.06 m/s^2)."""
    min_still_s: float = 0.05
    min_rotation_deg: float = 0.5
    drift_thr_rad_s: float = 0.008
    first_pass_drift_rad_s: float = 0.012
    """The drift check of the first pass, before the bias is re-estimated from its stills."""
    fit_rate_hz: float = 50.0
    """The move-extent fit runs on the integrated rate resampled to this rate."""
    ramp_fits: int = 5
    """Moves per session whose ramp fraction is fitted (the largest); the median is held."""
    min_move_s: float = 0.15
    max_move_s: float = 8.0
    chunk_s: float = 1.6
    chunk_stride_s: float = 0.4

    def __post_init__(self) -> None:
        for name, v in self.__dict__.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f'SegmentParams.{name}: must be a finite number > 0, got {v!r}')
        if self.min_move_s >= self.max_move_s:
            raise ValueError('SegmentParams: need min_move_s < max_move_s')


class Move(NamedTuple):
    """A still-to-still interval. Times are IMU stamps (int ns). ``onset_ns``/``offset_ns``: the
    fitted motion extent; ``theta_deg``: Eq. (1) between the anchors. ``reason``: '' if accepted,
    else 'short' or 'long'."""

    index: int
    anchor_a_ns: int
    onset_ns: int
    offset_ns: int
    anchor_b_ns: int
    duration_s: float
    theta_deg: tuple[float, float, float]
    reason: str

    @property
    def accepted(self) -> bool:
        return not self.reason


class Chunk(NamedTuple):
    move: int
    index: int
    start_ns: int
    end_ns: int
    theta_deg: tuple[float, float, float]


class Segmentation(NamedTuple):
    still_mask: np.ndarray           # (N,) bool per IMU sample
    stills: list[tuple[int, int]]    # (start_ns, end_ns)
    moves: list[Move]
    chunks: list[Chunk]
    gyro_thr: float
    accel_thr: float


def _moving_mean(x: np.ndarray, w: int) -> np.ndarray:
    """Centred moving mean along axis 0 (window w samples, shrinking at the ends)."""
    w = max(int(w), 1)
    c = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(x, axis=0)])
    n = x.shape[0]
    lo = np.clip(np.arange(n) - w // 2, 0, n)
    hi = np.clip(np.arange(n) - w // 2 + w, 0, n)
    cnt = (hi - lo).reshape((-1,) + (1,) * (x.ndim - 1))
    return (c[hi] - c[lo]) / cnt


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end] index pairs (inclusive) of True runs."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    return list(zip(starts.tolist(), ends.tolist(), strict=True))


def relative_rotation_deg(r_ps: np.ndarray, quat_a: np.ndarray, quat_b: np.ndarray) -> np.ndarray:
    """Eq. (1) for arrays of quaternions (x, y, z, w) of R_ES: (..., 3) degrees, probe frame."""
    ps = Rotation.from_matrix(r_ps)
    ra = Rotation.from_quat(np.atleast_2d(quat_a))
    rb = Rotation.from_quat(np.atleast_2d(quat_b))
    rel = ps * ra.inv() * rb * ps.inv()
    return rel.as_rotvec(degrees=True)


def smooth_profile(x: np.ndarray, r: float) -> np.ndarray:
    """Normalized travel 0 -> 1 over x in [0, 1] (clipped) of the smooth-move model: velocity a
    raised cosine over [0, r], constant, a raised cosine down over [1 - r, 1]."""
    x = np.clip(x, 0.0, 1.0)
    r = min(max(r, 1e-3), 0.5)

    def ramp(u: np.ndarray) -> np.ndarray:           # integral of the rising ramp, u in [0, r]
        return u / 2.0 - r / (2.0 * math.pi) * np.sin(math.pi * u / r)

    out = np.where(x < r, ramp(x), r / 2.0 + (x - r))
    out = np.where(x > 1.0 - r, (1.0 - r) - ramp(1.0 - x), out)
    return out / (1.0 - r)


def smooth_velocity(x: np.ndarray, r: float) -> np.ndarray:
    """d smooth_profile / dx (0 outside [0, 1])."""
    r = min(max(r, 1e-3), 0.5)
    inside = (x > 0.0) & (x < 1.0)
    u = np.minimum(x, 1.0 - x)
    v = np.where(u < r, 0.5 * (1.0 - np.cos(math.pi * np.clip(u, 0.0, r) / r)), 1.0)
    return np.where(inside, v / (1.0 - r), 0.0)


def fit_extent(t_s: np.ndarray, p: np.ndarray, on0: float, off0: float,
               ramp: float | None = None) -> tuple[float, float, float]:
    """(onset, offset, ramp fraction) in s of the smooth-move model fitted by least squares to
    travel ``p`` (rad) at ``t_s`` (with a constant and a linear drift: gyro bias error);
    initial guesses ``on0`` < ``off0``. ``ramp`` given: the ramp fraction is held at it."""
    span = max(off0 - on0, 0.05)
    tm = float(t_s.mean())
    free_r = ramp is None

    def resid(q: np.ndarray) -> np.ndarray:
        if free_r:
            on, dur, r, amp, c0, c1 = q
        else:
            on, dur, amp, c0, c1 = q
            r = ramp
        return c0 + c1 * (t_s - tm) + amp * smooth_profile((t_s - on) / max(dur, 1e-3), r) - p

    amp0 = float(p[-5:].mean() - p[:5].mean()) if p.size >= 10 else float(p[-1] - p[0])
    q0 = [on0, span, 0.2, amp0, float(p[:5].mean()), 0.0]
    lo = [t_s[0] - 0.5, 0.02, 0.02, -np.inf, -np.inf, -np.inf]
    hi = [t_s[-1], t_s[-1] - t_s[0] + 1.0, 0.5, np.inf, np.inf, np.inf]
    xs = [0.1, 0.1, 0.1, 1e-2, 1e-2, 1e-2]
    if not free_r:
        for v in (q0, lo, hi, xs):
            del v[2]
    q0a = np.clip(np.array(q0), np.array(lo) + 1e-9, np.array(hi) - 1e-9)
    dt = t_s - tm

    def jac(q: np.ndarray) -> np.ndarray:
        # Analytic in everything but r (one extra profile evaluation): 3-5x fewer model calls
        # than 2-point differences, the fit's main cost.
        if free_r:
            on, dur, r, amp = q[:4]
        else:
            on, dur, amp = q[:3]
            r = ramp
        d = max(dur, 1e-3)
        x = (t_s - on) / d
        sv = amp * smooth_velocity(x, r)
        cols = [-sv / d, -sv * x / d]
        if free_r:
            h = 1e-4 if r + 1e-4 <= 0.5 else -1e-4
            cols.append(amp * (smooth_profile(x, r + h) - smooth_profile(x, r)) / h)
        cols += [smooth_profile(x, r), np.ones_like(t_s), dt]
        return np.stack(cols, axis=1)

    try:
        sol = least_squares(resid, q0a, jac=jac, bounds=(lo, hi), x_scale=xs, max_nfev=200)
    except (ValueError, np.linalg.LinAlgError):
        return on0, off0, float(ramp or math.nan)
    on, dur = float(sol.x[0]), float(sol.x[1])
    return on, on + dur, float(sol.x[2]) if free_r else float(ramp)


def segment(imu: ImuArrays, r_ps: np.ndarray,
            params: SegmentParams = SegmentParams()) -> Segmentation:
    """Stills, moves and chunks of one session's IMU."""
    n = imu.t_ns.size
    if n < 3:
        return Segmentation(np.zeros(n, bool), [], [], [], math.nan, math.nan)
    t = imu.t_ns
    dt = float(np.median(np.diff(t))) * 1e-9
    w = max(3, int(round(params.window_s / dt)))
    t_s = (t - t[0]) * 1e-9
    half = w // 2
    m1 = _moving_mean(imu.accel, w)
    m2 = _moving_mean(imu.accel ** 2, w)
    a_stat = np.sqrt(np.clip(m2 - m1 ** 2, 0.0, None).sum(axis=1))
    a_thr = params.accel_thr_m_s2
    min_still = max(1, int(round(params.min_still_s / dt)))

    def still_runs(bias: np.ndarray, drift_thr: float
                   ) -> tuple[np.ndarray, np.ndarray, float, list[tuple[int, int]]]:
        rate = imu.gyro - bias
        g_stat = np.linalg.norm(_moving_mean(rate, w), axis=1)
        g_thr = float(np.clip(params.noise_factor * np.quantile(g_stat, 0.1),
                              params.gyro_thr_rad_s, params.gyro_max_thr_rad_s))
        still = (g_stat < g_thr) & (a_stat < a_thr)
        runs = [r for r in _runs(still) if r[1] - r[0] + 1 >= min_still]
        # Orientation (small-angle, sensor frame) by integrating the bias-free rate.
        phi = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * (rate[1:] + rate[:-1])
                                                          * np.diff(t_s)[:, None], axis=0)])
        runs = _drop_drifting(runs, t_s, phi, half, drift_thr)
        return rate, phi, g_thr, _join_tremor(runs, phi, math.radians(params.min_rotation_deg))

    # Two passes: the quietest samples give a first bias (moves bias it when they are slow and
    # long), loose drift check; the median rate over those stills is the bias of the second
    # pass, whose drift check can then be tight (a slow part of a move is no still).
    bias = gyro_bias(imu.gyro)
    _, _, _, runs = still_runs(bias, params.first_pass_drift_rad_s)
    if runs:
        bias = np.median(np.concatenate([imu.gyro[a:b + 1] for a, b in runs]), axis=0)
    rate, phi, g_thr, runs = still_runs(bias, params.drift_thr_rad_s)
    mask = np.zeros(n, bool)
    for s, e in runs:
        mask[s:e + 1] = True
    moves: list[Move] = []
    chunks: list[Chunk] = []
    step = max(1, int(round(1.0 / (params.fit_rate_hz * dt))))
    # Per gap: the travel along the move's axis, then the extent fit. The hand's ramp fraction
    # is an operator trait: a first pass fits it per move, the session's median (over moves of
    # >= 2 deg, where the ramps are visible above tremor) is then held for every move.
    gaps = []
    for k in range(len(runs) - 1):
        (sa, ia), (ib, eb) = runs[k], runs[k + 1]
        d = phi[ib:eb + 1].mean(axis=0) - phi[sa:ia + 1].mean(axis=0)
        if np.linalg.norm(d) == 0:
            gaps.append((k, None, None))
            continue
        lo, hi = max(sa, ia - 2 * w), min(eb, ib + 2 * w)
        sl = slice(lo, hi + 1, step)
        p = (phi[sl] - phi[sa:ia + 1].mean(axis=0)) @ (d / np.linalg.norm(d))
        gaps.append((k, t_s[sl], p))
    # The ramp pass uses the ``ramp_fits`` largest moves (the ramps stand out best there; the
    # fit is the segmentation's main cost).
    big = sorted((g for g in gaps if g[2] is not None and abs(g[2][-1]) > math.radians(2.0)),
                 key=lambda g: -abs(g[2][-1]))[:params.ramp_fits]
    ramps = [fit_extent(ts_, p, t_s[runs[k][1]], t_s[runs[k + 1][0]])[2] for k, ts_, p in big]
    ramp = float(np.median(ramps)) if ramps else 0.25
    for k, ts_, p in gaps:
        (sa, ia), (ib, eb) = runs[k], runs[k + 1]
        i_on, i_off = ia, ib
        if p is not None:
            on, off, _ = fit_extent(ts_, p, t_s[ia], t_s[ib], ramp)
            on = min(max(on, t_s[sa]), t_s[ib])
            off = min(max(off, on), t_s[eb])
            i_on = min(int(np.searchsorted(t_s, on)), n - 1)
            i_off = min(int(np.searchsorted(t_s, off)), n - 1)
        on_ns, off_ns = int(t[i_on]), int(t[i_off])
        dur = (off_ns - on_ns) * 1e-9
        reason = 'short' if dur < params.min_move_s else 'long' if dur > params.max_move_s else ''
        theta = relative_rotation_deg(r_ps, imu.quat[ia], imu.quat[ib])[0]
        mv = Move(len(moves), int(t[ia]), on_ns, off_ns, int(t[ib]), dur,
                  tuple(float(v) for v in theta), reason)
        moves.append(mv)
        if reason:
            continue
        n_chunks = n_chunks_for(dur, params.chunk_s, params.chunk_stride_s)
        stride_ns, chunk_ns = params.chunk_stride_s * 1e9, params.chunk_s * 1e9
        starts_ns = [on_ns + int(round(j * stride_ns)) for j in range(n_chunks)]
        ends_ns = [min(a_ + int(round(chunk_ns)), off_ns) for a_ in starts_ns]
        starts_ns[0] = min(int(t[ia]), on_ns)
        ends_ns = [max(int(t[ib]), off_ns) if e >= off_ns else e for e in ends_ns]
        ia_idx = np.searchsorted(t, starts_ns, side='left').clip(0, n - 1)
        ib_idx = np.searchsorted(t, ends_ns, side='left').clip(0, n - 1)
        th = relative_rotation_deg(r_ps, imu.quat[ia_idx], imu.quat[ib_idx])
        for j in range(n_chunks):
            chunks.append(Chunk(mv.index, j, starts_ns[j], ends_ns[j],
                                tuple(float(v) for v in th[j])))
    stills = [(int(t[s]), int(t[e])) for s, e in runs]
    return Segmentation(mask, stills, moves, chunks, g_thr, a_thr)


def n_chunks_for(duration_s: float, chunk_s: float = 1.6, stride_s: float = 0.4) -> int:
    """Chunks of a move of ``duration_s``: 1 + ceil(max(0, d - chunk_s) / stride_s)."""
    over = duration_s - chunk_s
    return 1 if over <= 1e-9 else 1 + math.ceil(over / stride_s - 1e-9)


def _drop_drifting(runs: list[tuple[int, int]], t_s: np.ndarray, phi: np.ndarray, half: int,
                   thr: float) -> list[tuple[int, int]]:
    """Runs whose orientation drifts faster than ``thr`` (rad/s, least-squares slope over the
    run widened by ``half`` samples each side) lie inside a slow move: dropped."""
    out = []
    n = t_s.size
    for s, e in runs:
        lo, hi = max(0, s - half), min(n - 1, e + half)
        tt = t_s[lo:hi + 1] - t_s[lo:hi + 1].mean()
        den = float((tt ** 2).sum())
        if den <= 0:
            out.append((s, e))
            continue
        slope = (tt[:, None] * (phi[lo:hi + 1] - phi[lo:hi + 1].mean(axis=0))).sum(0) / den
        if float(np.linalg.norm(slope)) <= thr:
            out.append((s, e))
    return out


def _join_tremor(runs: list[tuple[int, int]], phi: np.ndarray,
                 min_rot_rad: float) -> list[tuple[int, int]]:
    """Join consecutive runs whose mean orientations differ by less than ``min_rot_rad``."""
    out: list[tuple[int, int]] = []
    for s, e in runs:
        if out:
            ps, pe = out[-1]
            ref = phi[ps:pe + 1].mean(axis=0)
            if np.linalg.norm(phi[s:e + 1].mean(axis=0) - ref) < min_rot_rad:
                out[-1] = (ps, e)
                continue
        out.append((s, e))
    return out
