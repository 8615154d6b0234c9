"""The simulated IMU measures what the trajectory does, in the sensor frame."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sim_phantom.imu_model import ImuNoise, MagneticDistortion, simulate

QUIET = ImuNoise(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def _t(n: int) -> np.ndarray:
    return np.arange(n, dtype=np.int64) * 5_000_000            # 200 Hz


def test_a_constant_rate_reads_as_that_rate_in_the_sensor_frame():
    n = 400
    tilt = Rotation.from_euler('x', 30, degrees=True)
    R = (tilt * Rotation.from_rotvec(np.outer(np.arange(n) * 0.005, [0, 0, 1.0]))).as_matrix()
    s = simulate(_t(n), R, np.zeros((n, 3)), QUIET, np.random.default_rng(0))
    assert s.gyro_rad_s[:-1] == pytest.approx(np.tile([0.0, 0.0, 1.0], (n - 1, 1)), abs=1e-9)


def test_at_rest_the_accelerometer_reads_gravity_up_in_the_sensor_frame():
    n = 50
    R = np.tile(Rotation.from_euler('y', 90, degrees=True).as_matrix(), (n, 1, 1))
    s = simulate(_t(n), R, np.zeros((n, 3)), QUIET, np.random.default_rng(0))
    # The sensor's x axis points down (world -z): specific force +9.81 along world z = -x_S.
    assert s.accel_m_s2 == pytest.approx(np.tile([-9.81, 0.0, 0.0], (n, 1)), abs=1e-9)


def test_noise_and_bias_have_their_stated_size():
    n = 20000
    R = np.tile(np.eye(3), (n, 1, 1))
    noise = ImuNoise(gyro_noise_rad_s=0.01, gyro_bias_rad_s=0.0, gyro_bias_walk_rad_s_sqrt_s=0.0)
    s = simulate(_t(n), R, np.zeros((n, 3)), noise, np.random.default_rng(1))
    assert s.gyro_rad_s.std(axis=0) == pytest.approx([0.01] * 3, rel=0.05)


def test_a_steel_dipole_bends_the_magnetometer_near_it_only():
    n = 10
    R = np.tile(np.eye(3), (n, 1, 1))
    dist = MagneticDistortion(centre_m=(0.0, 0.0, 0.0), moment_ut_m3=(0.0, 0.0, 2.0))
    near = simulate(_t(n), R, np.tile([0.1, 0, 0], (n, 1)), QUIET, np.random.default_rng(0),
                    magnetometer=True, distortion=dist).mag_ut
    far = simulate(_t(n), R, np.tile([5.0, 0, 0], (n, 1)), QUIET, np.random.default_rng(0),
                   magnetometer=True, distortion=dist).mag_ut
    assert far[0] == pytest.approx([20.0, 0.0, -45.0], abs=0.1)
    assert np.linalg.norm(near[0] - far[0]) > 1000.0     # -m / r^3 = -2000 uT at 10 cm


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match='uniformly'):
        simulate(np.array([0, 5, 11, 15]), np.tile(np.eye(3), (4, 1, 1)), np.zeros((4, 3)),
                 QUIET, np.random.default_rng(0))
    with pytest.raises(ValueError, match='ImuNoise.accel_noise_m_s2'):
        ImuNoise(accel_noise_m_s2=-1.0)
