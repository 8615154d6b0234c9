"""A probe-clamped six/nine-axis IMU, simulated from a sampled rigid-body trajectory.

Pure numpy + scipy; time is an argument. The trajectory gives, at uniform sample times, the
sensor's orientation in the world R_WS (sensor axes in world coordinates) and its position p_W.
The model returns what a MEMS IMU on that body measures, in the sensor frame:

- gyroscope: the body rate, omega_S = log(R_WS(k)^T R_WS(k+1))^vee / dt (the rate over the sample
  interval, assigned to sample k), plus a per-session constant bias, a random-walk bias drift and
  white noise;
- accelerometer: the specific force f_S = R_WS^T (a_W - g_W) with g_W = (0, 0, -9.81) m/s^2 and
  a_W the second difference of p_W, plus bias and white noise;
- magnetometer (optional): R_WS^T (B_earth + B_dist(p_W)) plus noise, where B_dist models the
  steel arm near the probe: a dipole field that a caller places (``MagneticDistortion``), which is
  what makes nine-axis (magnetometer-aided) fusion fail near the robot.

Units: rad/s, m/s^2, microtesla. World frame: z up (the phantom's frame, sim_phantom/world.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

GRAVITY_W = np.array([0.0, 0.0, -9.81])
EARTH_FIELD_UT = np.array([20.0, 0.0, -45.0])     # mid-latitude: 20 uT north, 45 uT down


@dataclass(frozen=True)
class ImuNoise:
    """Per-axis error model (defaults: a consumer MEMS part such as the BNO085 at 200 Hz)."""

    gyro_noise_rad_s: float = 0.003          # white noise SD per sample (~0.012 deg/s/sqrt(Hz))
    gyro_bias_rad_s: float = 0.005           # SD of the per-session constant bias
    gyro_bias_walk_rad_s_sqrt_s: float = 2e-5  # bias random walk
    accel_noise_m_s2: float = 0.02
    accel_bias_m_s2: float = 0.05
    mag_noise_ut: float = 0.5

    def __post_init__(self) -> None:
        for name, v in self.__dict__.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise ValueError(f'ImuNoise.{name}: must be a finite number >= 0, got {v!r}')


@dataclass(frozen=True)
class MagneticDistortion:
    """Soft field of the steel arm: a magnetic dipole of moment ``moment_ut_m3`` (uT m^3, i.e.
    mu0 m / 4 pi) at ``centre_m`` (world), B = (3 (m . r^) r^ - m) / |r|^3."""

    centre_m: tuple[float, float, float]
    moment_ut_m3: tuple[float, float, float]

    def field_ut(self, p_w: np.ndarray) -> np.ndarray:
        r = np.asarray(p_w, float) - np.asarray(self.centre_m)
        d = np.linalg.norm(r, axis=-1, keepdims=True)
        u = r / d
        m = np.asarray(self.moment_ut_m3)
        return (3.0 * (u @ m)[..., None] * u - m) / d ** 3


@dataclass(frozen=True)
class ImuSamples:
    """(N,) times and (N, 3) readings in the sensor frame; ``mag_ut`` is None without one."""

    t_ns: np.ndarray
    gyro_rad_s: np.ndarray
    accel_m_s2: np.ndarray
    mag_ut: np.ndarray | None


def simulate(t_ns: np.ndarray, R_ws: np.ndarray, p_w: np.ndarray, noise: ImuNoise,
             rng: np.random.Generator, *, magnetometer: bool = False,
             distortion: MagneticDistortion | None = None) -> ImuSamples:
    """Readings at the trajectory's samples. ``t_ns`` (N,) uniformly spaced int ns, ``R_ws``
    (N, 3, 3), ``p_w`` (N, 3) m. The last sample's rate repeats the one before it."""
    t_ns = np.asarray(t_ns, np.int64)
    n = t_ns.size
    if n < 3 or R_ws.shape != (n, 3, 3) or p_w.shape != (n, 3):
        raise ValueError('simulate: need N >= 3 samples with R_ws (N, 3, 3) and p_w (N, 3)')
    dt = np.diff(t_ns) / 1e9
    if dt[0] <= 0.0 or np.any(np.abs(dt - dt[0]) > 1e-6 * dt[0]):
        raise ValueError('simulate: sample times must be uniformly spaced and increasing')
    h = float(dt[0])
    rot = Rotation.from_matrix(R_ws)
    rel = (rot[:-1].inv() * rot[1:]).as_rotvec() / h
    omega = np.vstack([rel, rel[-1:]])
    acc_w = np.zeros_like(p_w)
    acc_w[1:-1] = (p_w[2:] - 2.0 * p_w[1:-1] + p_w[:-2]) / (h * h)
    acc_w[0], acc_w[-1] = acc_w[1], acc_w[-2]
    f_s = rot.inv().apply(acc_w - GRAVITY_W)
    gyro_bias = rng.normal(0.0, noise.gyro_bias_rad_s, 3) + np.cumsum(
        rng.normal(0.0, noise.gyro_bias_walk_rad_s_sqrt_s * math.sqrt(h), (n, 3)), axis=0)
    gyro = omega + gyro_bias + rng.normal(0.0, noise.gyro_noise_rad_s, (n, 3))
    accel = f_s + rng.normal(0.0, noise.accel_bias_m_s2, 3) \
        + rng.normal(0.0, noise.accel_noise_m_s2, (n, 3))
    mag = None
    if magnetometer:
        b_w = np.broadcast_to(EARTH_FIELD_UT, (n, 3)).copy()
        if distortion is not None:
            b_w += distortion.field_ut(p_w)
        mag = rot.inv().apply(b_w) + rng.normal(0.0, noise.mag_noise_ut, (n, 3))
    return ImuSamples(t_ns=t_ns, gyro_rad_s=gyro, accel_m_s2=accel, mag_ut=mag)
