"""The hand-held probe's trajectory: stills and moves on the phantom surface. Pure numpy.

World frame: z up, the gel surface is z = 0 (sim_phantom/world.py). Probe frame: x lateral
(+x = image right), y elevational (image-plane normal), z along the beam into the tissue;
R_WP has the probe axes as columns, p_W is the TCP (centre of the face).

A move j over [t_a, t_b] turns the probe by the probe-frame rotation vector theta_j about a pivot
on the probe axis ``pivot_height_m`` above the face (negative: below, in the tissue) and slides
the face by slide_j (world, horizontal); the face stays on the surface (z = 0):

    R(t) = R_a Exp(s(t) theta_j),   p(t) = c + R(t) (0, 0, h) + s(t) slide_j,   p_z = 0,
    c = p_a - R_a (0, 0, h) (the pivot),

with s(t) a smooth 0 -> 1 profile (raised-cosine velocity ramps, constant velocity between).
Hand tremor multiplies on the right: R_true(t) = R(t) Exp(tau(t)), tau a sum of sinusoids
(analytic, so any time can be sampled). Between moves the nominal pose is held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation


def profile(u: np.ndarray, ramp: float) -> np.ndarray:
    """s(u) for u in [0, 1] (clipped): velocity rises as a raised cosine over ``ramp``, is
    constant, falls symmetrically; s(0) = 0, s(1) = 1, velocity and acceleration continuous at
    the ends (acceleration jumps at the ramp joins only)."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    r = ramp
    vmax = 1.0 / (1.0 - r)                 # area: ramps count half each
    s = np.empty_like(u)
    a = u < r
    b = u > 1.0 - r
    m = ~(a | b)
    ua = u[a]
    s[a] = vmax * 0.5 * (ua - r / math.pi * np.sin(math.pi * ua / r))
    s[m] = vmax * (0.5 * r + (u[m] - r))
    ub = 1.0 - u[b]
    s[b] = 1.0 - vmax * 0.5 * (ub - r / math.pi * np.sin(math.pi * ub / r))
    return s


@dataclass(frozen=True)
class Move:
    """One planned move: [t_start_ns, t_end_ns] (session time), probe-frame rotation vector
    (deg), horizontal world slide of the face (m)."""

    t_start_ns: int
    t_end_ns: int
    rotvec_deg: tuple[float, float, float]
    slide_m: tuple[float, float, float]


@dataclass(frozen=True)
class Tremor:
    """tau(t) = sum_k amp_deg[k, i] sin(2 pi f_hz[k, i] t + phase[k, i]), per axis i, deg."""

    amp_deg: np.ndarray
    f_hz: np.ndarray
    phase: np.ndarray

    @staticmethod
    def draw(rng: np.random.Generator, amp_deg: float, f_range: tuple[float, float],
             n: int = 3) -> Tremor:
        return Tremor(amp_deg=np.full((n, 3), amp_deg) * rng.uniform(0.5, 1.5, (n, 3)),
                      f_hz=rng.uniform(*f_range, (n, 3)),
                      phase=rng.uniform(0.0, 2.0 * math.pi, (n, 3)))

    def rotvec_rad(self, t_ns: np.ndarray) -> np.ndarray:
        t = np.asarray(t_ns, float)[:, None, None] / 1e9
        ang = np.sin(2.0 * math.pi * self.f_hz[None] * t + self.phase[None])
        return np.radians((self.amp_deg[None] * ang).sum(axis=1))


class Trajectory:
    """Moves appended in time order; poses at any times (vectorised)."""

    def __init__(self, R0: np.ndarray, p0: np.ndarray, pivot_height_m: float, ramp: float,
                 tremor: Tremor) -> None:
        self.R0 = np.asarray(R0, float)
        self.p0 = np.asarray(p0, float)
        self.h = float(pivot_height_m)
        self.ramp = float(ramp)
        self.tremor = tremor
        self.moves: list[Move] = []
        self._Ra = [self.R0]         # pose before move j is (_Ra[j], _pa[j]); the last = now
        self._pa = [self.p0]

    @property
    def R_now(self) -> np.ndarray:
        """Nominal orientation after the last appended move."""
        return self._Ra[-1]

    @property
    def p_now(self) -> np.ndarray:
        return self._pa[-1]

    def append(self, move: Move) -> None:
        if self.moves and move.t_start_ns < self.moves[-1].t_end_ns:
            raise ValueError('Trajectory.append: moves must not overlap')
        if move.t_end_ns <= move.t_start_ns:
            raise ValueError('Trajectory.append: a move needs a positive duration')
        self.moves.append(move)
        R, p = self._in_move(len(self.moves) - 1, np.ones(1))
        self._Ra.append(R[0])
        self._pa.append(p[0])

    def _in_move(self, j: int, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = self.moves[j]
        Ra, pa = self._Ra[j], self._pa[j]
        rv = np.radians(np.asarray(m.rotvec_deg))
        R = Ra[None] @ Rotation.from_rotvec(s[:, None] * rv[None]).as_matrix()
        arm = np.array([0.0, 0.0, self.h])
        c = pa - Ra @ arm
        p = c[None] + R @ arm + s[:, None] * np.asarray(m.slide_m)[None]
        p[:, 2] = 0.0
        return R, p

    def nominal(self, t_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3, 3) R_WP and (N, 3) p_W without tremor."""
        t = np.asarray(t_ns, np.int64)
        n = t.size
        R = np.empty((n, 3, 3))
        p = np.empty((n, 3))
        starts = np.array([m.t_start_ns for m in self.moves], np.int64)
        # k = number of moves started at or before t: the pose before move k applies after the
        # end of move k - 1.
        k = np.searchsorted(starts, t, side='right')
        for j in np.unique(k):
            sel = k == j
            if j == 0:
                R[sel], p[sel] = self.R0, self.p0
                continue
            m = self.moves[j - 1]
            inside = sel & (t < m.t_end_ns)
            after = sel & ~inside
            R[after], p[after] = self._Ra[j], self._pa[j]
            if inside.any():
                u = (t[inside] - m.t_start_ns) / (m.t_end_ns - m.t_start_ns)
                R[inside], p[inside] = self._in_move(j - 1, profile(u, self.ramp))
        return R, p

    def pose(self, t_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3, 3) R_WP and (N, 3) p_W, tremor included: the true probe pose."""
        t = np.atleast_1d(np.asarray(t_ns, np.int64))
        R, p = self.nominal(t)
        return R @ Rotation.from_rotvec(self.tremor.rotvec_rad(t)).as_matrix(), p


def relative_rotvec_deg(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """log(R_a^T R_b)^vee in degrees: the rotation from a to b in the probe frame at a."""
    return np.degrees(Rotation.from_matrix(R_a.T @ R_b).as_rotvec())
