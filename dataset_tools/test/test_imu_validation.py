"""IMU validation (Table II): metrics, hand-eye alignment, estimators on simulated sessions, CLI."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dataset_tools import imu_validation as iv

NS = 1_000_000_000


def _rot(rv_deg) -> np.ndarray:
    return Rotation.from_rotvec(rv_deg, degrees=True).as_matrix()


def test_geodesic_angle_of_known_rotations():
    a = _rot([0.0, 0.0, 10.0])
    b = _rot([0.0, 0.0, 35.0])
    assert iv.geodesic_deg(a, b) == pytest.approx(25.0)
    assert iv.geodesic_deg(b, a) == pytest.approx(25.0)
    assert iv.geodesic_deg(a, a) == pytest.approx(0.0, abs=1e-6)
    many = np.stack([_rot([3.0, 4.0, 0.0]), _rot([0.0, 0.0, 179.0])])
    assert iv.geodesic_deg(np.eye(3)[None], many) == pytest.approx([5.0, 179.0])


def _poses(X: np.ndarray, Z: np.ndarray, noise_deg: float, seed: int = 0):
    rng = np.random.default_rng(seed)
    A = np.stack([_rot(v) for v in rng.uniform(-40.0, 40.0, (7, 3))])
    B = np.stack([Z.T @ a @ X for a in A])              # A X = Z B
    if noise_deg:
        B = np.stack([b @ _rot(rng.normal(0.0, noise_deg, 3)) for b in B])
    return A, B


@pytest.mark.parametrize('noise_deg, tol_deg', [(0.0, 1e-6), (0.3, 0.5)])
def test_hand_eye_recovers_a_known_mount_from_seven_static_poses(noise_deg, tol_deg):
    X = _rot([10.0, -170.0, 95.0])
    Z = _rot([0.3, -0.2, 35.0])
    A, B = _poses(X, Z, noise_deg)
    he = iv.hand_eye(A, B)
    assert iv.geodesic_deg(he.R_PS, X) < tol_deg
    assert iv.geodesic_deg(he.R_BE, Z) < tol_deg
    assert he.residuals_deg.shape == (7,)
    if noise_deg:
        assert 0.1 * noise_deg < he.rms_deg < 3.0 * noise_deg
    else:
        assert he.rms_deg < 1e-6


def test_hand_eye_refuses_rotations_about_one_axis():
    A = np.stack([_rot([0.0, 0.0, a]) for a in (0, 10, 20, 30)])
    with pytest.raises(ValueError, match='two axes'):
        iv.hand_eye(A, A)


def test_drift_is_the_slope_of_the_error_rotation_vector():
    t = np.arange(0, 60 * NS, NS // 10, dtype=np.int64)
    rv = np.column_stack([np.zeros_like(t, float), 0.1 + 0.0 * t,
                          0.5 * (t / NS / 60.0)])            # 0.5 deg/min about z
    assert iv.drift_deg_min(t, rv) == pytest.approx(0.5)


def test_robot_pose_is_interpolated_to_imu_stamps_and_gaps_are_not_paired():
    rt = np.array([0, 8, 16, 100], dtype=np.int64) * 1_000_000
    R = np.stack([_rot([0.0, 0.0, a]) for a in (0.0, 8.0, 16.0, 100.0)])
    p = np.column_stack([rt / NS, np.zeros(4), np.zeros(4)])
    t = np.array([-1, 4, 12, 50, 200], dtype=np.int64) * 1_000_000
    R_at, p_at, paired = iv.robot_at(rt, R, p, t, max_gap_s=0.05)
    assert paired.tolist() == [False, True, True, False, False]
    assert iv.geodesic_deg(R_at[1], _rot([0.0, 0.0, 4.0])) == pytest.approx(0.0, abs=1e-6)
    assert p_at[2, 0] == pytest.approx(0.012)


def test_still_intervals_find_the_pauses():
    t = np.arange(0, 1000, dtype=np.int64) * 8_000_000        # 8 s at 125 Hz
    ang = np.where(t < 2 * NS, 0.0, np.where(t < 4 * NS, (t - 2 * NS) / NS * 5.0, 10.0))
    R = np.stack([_rot([0.0, a, 0.0]) for a in ang])
    stills = iv.still_intervals(t, R, np.zeros((t.size, 3)), min_still_s=0.5)
    assert len(stills) == 2
    assert stills[0][0] == 0 and stills[0][1] == pytest.approx(2 * NS, abs=16_000_000)
    assert stills[1][0] == pytest.approx(4 * NS, abs=16_000_000)


def test_static_pose_selection_spreads_orientations():
    R = np.stack([_rot(v) for v in ([0, 0, 0], [0, 0, 1], [0, 30, 0], [30, 0, 0], [0, 0, 2])])
    assert iv.select_static_poses(R, 3) == [0, 2, 3]
    with pytest.raises(ValueError):
        iv.select_static_poses(R, 6)


def test_triad_orientation_maps_gravity_up_and_the_field_north():
    R_es = _rot([20.0, -10.0, 60.0])
    up_s = R_es.T @ [0.0, 0.0, 9.81]
    mag_s = R_es.T @ [20.0, 0.0, -45.0]
    q = iv.triad_quaternion(up_s, mag_s)
    assert iv.geodesic_deg(iv.quat_wxyz_to_matrix(q)[0], R_es) == pytest.approx(0.0, abs=1e-6)
