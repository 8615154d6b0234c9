"""Magnetometer-free 6-axis orientation fusion: a thin wrapper of imufusion (x-io Fusion). Pure.

:class:`Fusion6` feeds imufusion's ``Ahrs.update_no_magnetometer`` (a revised Madgwick
gradient-descent / complementary filter, the paper's magnetometer-free filter) one sample at a
time with the sample's own period. It converts the units imufusion wants: the gyroscope from rad/s
to deg/s, the accelerometer from m/s^2 to g (``STANDARD_GRAVITY_M_S2``). The quaternion is
(w, x, y, z), the orientation of the sensor frame in imufusion's earth frame (NWU: z up), i.e. it
rotates sensor-frame vectors into the earth frame. Without a magnetometer the heading (rotation
about earth z) is unobservable: it starts at 0 and drifts with the gyro bias, which is why the
project uses only short relative rotations.

imufusion's own start-up phase holds the heading and ignores the gyroscope for its first 3 s. With
``init_from_accel`` (the default) the first sample after a reset sets the tilt from the
accelerometer (the shortest rotation taking the measured gravity to earth +z, heading 0) and skips
that phase, so rotation is tracked from the first sample.

Cheap: ~3 us per update; no ROS, no threads. Also used by the simulated demonstration generator
and the IMU validation.
"""

from __future__ import annotations

import math

import imufusion
import numpy as np

STANDARD_GRAVITY_M_S2 = 9.80665
RAD_TO_DEG = 180.0 / math.pi


def tilt_quaternion(accel: np.ndarray) -> np.ndarray:
    """(w, x, y, z): the shortest rotation taking the direction of ``accel`` (sensor frame, any
    unit, at rest = up) to earth +z. Heading 0."""
    a = np.asarray(accel, dtype=float)
    n = float(np.linalg.norm(a))
    if not n > 0.0 or not math.isfinite(n):
        return np.array([1.0, 0.0, 0.0, 0.0])
    a = a / n
    w = 1.0 + a[2]                              # 1 + a . z
    if w < 1e-9:                                # upside down: half a turn about x
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([w, a[1], -a[0], 0.0])         # (1 + a.z, a x z)
    return q / np.linalg.norm(q)


class Fusion6:
    """Gyroscope + accelerometer fusion at ``rate_hz`` (nominal; each update gives its own dt).

    gain: imufusion's complementary gain (0.5 default; larger trusts the accelerometer more).
    acceleration_rejection_deg: an accelerometer disagreeing with the estimate by more than this
      is ignored (the probe is being accelerated), for at most ``rejection_timeout_s``; 0 = off.
    gyro_range_dps: the gyroscope full scale; samples near it trigger imufusion's overrange
      recovery. 0 = off.
    gyro_offset_correction: run imufusion's ``Bias`` (gyro offset learnt while still: below 3 dps
      for 3 s). Off by default: slow deliberate motions look "still" to it.
    init_from_accel: see the module docstring.
    """

    def __init__(self, rate_hz: float = 200.0, gain: float = 0.5,
                 acceleration_rejection_deg: float = 10.0, rejection_timeout_s: float = 5.0,
                 gyro_range_dps: float = 2000.0, gyro_offset_correction: bool = False,
                 init_from_accel: bool = True) -> None:
        for name, v in (('rate_hz', rate_hz), ('gain', gain),
                        ('acceleration_rejection_deg', acceleration_rejection_deg),
                        ('rejection_timeout_s', rejection_timeout_s),
                        ('gyro_range_dps', gyro_range_dps)):
            if not math.isfinite(v) or v < 0.0 or (name == 'rate_hz' and v == 0.0):
                raise ValueError(f'Fusion6.{name}: must be finite and >= 0 (rate > 0), got {v!r}')
        self.rate_hz = float(rate_hz)
        self.init_from_accel = bool(init_from_accel)
        self._settings = imufusion.AhrsSettings(
            sample_rate=self.rate_hz, convention=imufusion.CONVENTION_NWU, gain=float(gain),
            gyroscope_range=float(gyro_range_dps),
            acceleration_rejection=float(acceleration_rejection_deg),
            magnetic_rejection=0.0,
            rejection_timeout=float(rejection_timeout_s))        # seconds in imufusion 1.3
        self._bias_settings = (imufusion.BiasSettings(sample_rate=self.rate_hz)
                               if gyro_offset_correction else None)
        self._q = (1.0, 0.0, 0.0, 0.0)
        self.reset()

    def reset(self) -> None:
        """Back to the start: the next sample re-initialises the orientation."""
        self._ahrs = imufusion.Ahrs()
        self._ahrs.set_settings(self._settings)
        self._bias = None
        if self._bias_settings is not None:
            self._bias = imufusion.Bias()
            self._bias.set_settings(self._bias_settings)
        self._fresh = True
        self.updates = 0
        self._q = (1.0, 0.0, 0.0, 0.0)

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """The latest (w, x, y, z)."""
        return self._q

    @property
    def gravity(self) -> np.ndarray:
        """(3,) the estimated gravity direction in the sensor frame (unit, "up" as the
        accelerometer reads it at rest)."""
        return np.asarray(self._ahrs.get_gravity(), dtype=float)

    @property
    def accelerometer_ignored(self) -> bool:
        """The last update rejected the accelerometer (the probe was being accelerated)."""
        return bool(self._ahrs.get_internal_states().accelerometer_ignored)

    def update(self, gyro_rad_s, accel_m_s2, dt_s: float) -> tuple[float, float, float, float]:
        """One sample: gyro (3,) rad/s and accel (3,) m/s^2 in the sensor frame, taken ``dt_s``
        seconds after the previous one. Returns the quaternion (w, x, y, z)."""
        if not (dt_s > 0.0 and math.isfinite(dt_s)):
            raise ValueError(f'Fusion6.update: dt_s must be finite and > 0, got {dt_s!r}')
        gyro_dps = np.asarray(gyro_rad_s, dtype=np.float64).reshape(3) * RAD_TO_DEG
        accel_g = np.asarray(accel_m_s2, dtype=np.float64).reshape(3) / STANDARD_GRAVITY_M_S2
        ahrs = self._ahrs
        if self._fresh:
            self._fresh = False
            if self.init_from_accel:
                ahrs.set_quaternion(tilt_quaternion(accel_g))
                ahrs.skip_startup()
        if self._bias is not None:
            gyro_dps = np.asarray(self._bias.update(gyro_dps), dtype=np.float64)
        ahrs.set_sample_period(float(dt_s))
        ahrs.update_no_magnetometer(gyro_dps, accel_g)
        q = ahrs.get_quaternion()
        self._q = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
        self.updates += 1
        return self._q
