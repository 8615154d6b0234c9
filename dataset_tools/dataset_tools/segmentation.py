"""Still-move-still segmentation, relative-rotation labels (Eq. 1) and 1.6 s chunks.

Stills (paper Sec. III-B): a sample is still when, in the ``window_s`` (0.30 s) window centred on
it, both

- the magnitude of the mean bias-free rate, |mean(omega - b)|, is below ``gyro_thr`` (rad/s): a
  hand rotation is coherent over 0.3 s, while the white gyro noise averages out (with 60 samples
  its floor is ~0.1 of the per-sample noise, where a mean of |omega - b| would sit at ~1.6x it),
  so slow tails of a move, which still carry rotation, are not taken for stills; and
- the accelerometer variation, the norm of the per-axis standard deviations, is below
  ``accel_thr`` (m/s^2) (it sees translations and, through gravity, rotations).

Each threshold is raised to ``noise_factor`` (``accel_noise_factor``) times the session's quiet
level (the 10th percentile of its statistic) for a noisier IMU, but never above ``gyro_max_thr``
(``accel_max_thr``): a session that is never still must not call its slowest motion a still.
Still runs shorter than ``min_still_s`` are not stills.

Moves are the gaps between consecutive stills. Their anchors ``a`` (the last still sample before)
and ``b`` (the first after) lie inside stills, so the label ``theta_ab`` (Eq. 1) is insensitive to
where exactly the motion starts. The window widens the gap by about half a window on each side,
so the move's own extent (onset, offset) is the first and last sample inside the gap whose
``onset_window_s`` (50 ms) |mean(omega - b)| exceeds ``onset_fraction`` of the gyro threshold;
a gap with no such sample (a pure translation) keeps the anchors. Accepted moves last
``min_move_s`` .. ``max_move_s`` (0.15 .. 8.0 s).

Chunks: an accepted move of duration d yields ceil(d / chunk_s) chunks covering [onset, offset];
chunk j's label is Eq. (1) over its span, with the first chunk starting at anchor ``a`` and the
last ending at anchor ``b`` (so the chunk labels compose to the move's label).

Eq. (1): theta_ab = log(R_PS R_ES(t_a)^T R_ES(t_b) R_PS^T)^vee in degrees, probe frame
(x lateral, y elevational, z beam).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.spatial.transform import Rotation

from dataset_tools.corpus import ImuArrays
from dataset_tools.latency import gyro_bias


@dataclass(frozen=True)
class SegmentParams:
    window_s: float = 0.30
    gyro_thr_rad_s: float = 0.006
    accel_thr_m_s2: float = 0.06
    noise_factor: float = 3.0
    accel_noise_factor: float = 1.5
    gyro_max_thr_rad_s: float = 0.03
    accel_max_thr_m_s2: float = 0.25
    """The accelerometer statistic's quiet level is the sensor noise itself (not ~0), so its
    threshold sits closer to it."""
    onset_window_s: float = 0.05
    onset_fraction: float = 0.5
    min_still_s: float = 0.05
    min_move_s: float = 0.15
    max_move_s: float = 8.0
    chunk_s: float = 1.6

    def __post_init__(self) -> None:
        for name, v in self.__dict__.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f'SegmentParams.{name}: must be a finite number > 0, got {v!r}')
        if self.min_move_s >= self.max_move_s:
            raise ValueError('SegmentParams: need min_move_s < max_move_s')


class Move(NamedTuple):
    """A still-to-still interval. Times are IMU stamps (int ns). ``theta_deg``: Eq. (1) between
    the anchors. ``reason``: '' if accepted, else 'short' or 'long'."""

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


def segment(imu: ImuArrays, r_ps: np.ndarray,
            params: SegmentParams = SegmentParams()) -> Segmentation:
    """Stills, moves and chunks of one session's IMU."""
    n = imu.t_ns.size
    if n < 3:
        return Segmentation(np.zeros(n, bool), [], [], [], math.nan, math.nan)
    dt = float(np.median(np.diff(imu.t_ns))) * 1e-9
    w = max(3, int(round(params.window_s / dt)))
    rate = imu.gyro - gyro_bias(imu.gyro)
    g_stat = np.linalg.norm(_moving_mean(rate, w), axis=1)
    m1 = _moving_mean(imu.accel, w)
    m2 = _moving_mean(imu.accel ** 2, w)
    a_stat = np.sqrt(np.clip(m2 - m1 ** 2, 0.0, None).sum(axis=1))
    g_thr = float(np.clip(params.noise_factor * np.quantile(g_stat, 0.1),
                          params.gyro_thr_rad_s, params.gyro_max_thr_rad_s))
    a_thr = float(np.clip(params.accel_noise_factor * np.quantile(a_stat, 0.1),
                          params.accel_thr_m_s2, params.accel_max_thr_m_s2))
    still = (g_stat < g_thr) & (a_stat < a_thr)
    min_still = max(1, int(round(params.min_still_s / dt)))
    runs = [r for r in _runs(still) if r[1] - r[0] + 1 >= min_still]
    mask = np.zeros(n, bool)
    for s, e in runs:
        mask[s:e + 1] = True
    onset_stat = np.linalg.norm(
        _moving_mean(rate, max(1, int(round(params.onset_window_s / dt)))), axis=1)
    moves: list[Move] = []
    chunks: list[Chunk] = []
    t = imu.t_ns
    for k in range(len(runs) - 1):
        ia, ib = runs[k][1], runs[k + 1][0]
        active = np.flatnonzero(onset_stat[ia + 1:ib] > params.onset_fraction * g_thr)
        if active.size:
            i_on, i_off = ia + 1 + int(active[0]), ia + 1 + int(active[-1])
        else:
            i_on, i_off = ia, ib
        dur = (int(t[i_off]) - int(t[i_on])) * 1e-9
        reason = 'short' if dur < params.min_move_s else 'long' if dur > params.max_move_s else ''
        theta = relative_rotation_deg(r_ps, imu.quat[ia], imu.quat[ib])[0]
        mv = Move(len(moves), int(t[ia]), int(t[i_on]), int(t[i_off]), int(t[ib]), dur,
                  tuple(float(v) for v in theta), reason)
        moves.append(mv)
        if reason:
            continue
        n_chunks = max(1, math.ceil(dur / params.chunk_s - 1e-9))
        bounds = [int(t[i_on]) + int(round(j * params.chunk_s * 1e9)) for j in range(n_chunks)]
        starts_ns = [int(t[ia])] + bounds[1:]
        ends_ns = bounds[1:] + [int(t[ib])]
        ia_idx = np.searchsorted(t, starts_ns, side='left').clip(0, n - 1)
        ib_idx = np.searchsorted(t, ends_ns, side='left').clip(0, n - 1)
        th = relative_rotation_deg(r_ps, imu.quat[ia_idx], imu.quat[ib_idx])
        for j in range(n_chunks):
            chunks.append(Chunk(mv.index, j, starts_ns[j], ends_ns[j],
                                tuple(float(v) for v in th[j])))
    stills = [(int(t[s]), int(t[e])) for s, e in runs]
    return Segmentation(mask, stills, moves, chunks, g_thr, a_thr)
