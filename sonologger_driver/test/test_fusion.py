"""Fusion6 (imufusion, no magnetometer): tilt at rest, integrated rotation, reset, the pipeline."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sonologger_driver.board_emulator import BoardModel, EmulatorConfig, MotionModel
from sonologger_driver.fusion import STANDARD_GRAVITY_M_S2, Fusion6, tilt_quaternion
from sonologger_driver.imu import ImuPipeline

G = STANDARD_GRAVITY_M_S2
DT = 1.0 / 200.0


def _rot(q) -> np.ndarray:
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _angle_deg(r_a: np.ndarray, r_b: np.ndarray) -> float:
    c = (np.trace(r_a.T @ r_b) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


@pytest.mark.parametrize(('roll', 'pitch'), [(0.0, 0.0), (30.0, 0.0), (-20.0, 40.0),
                                             (170.0, 10.0)])
def test_at_rest_tilted_the_fused_gravity_matches(roll: float, pitch: float) -> None:
    motion = MotionModel(roll_deg=roll, pitch_deg=pitch, gyro_bias_rad_s=(0.0, 0.0, 0.0))
    board = BoardModel(EmulatorConfig(motion=motion), np.random.default_rng(0))
    f = Fusion6(rate_hz=200.0, gain=0.5)
    for k in range(400):
        _, _, acc, gyr = board.sample(k)
        q = f.update(gyr, acc, DT)
    up_true = motion.truth(0.0)[0].T @ np.array([0.0, 0.0, 1.0])    # earth up in the board frame
    up_est = _rot(q).T @ np.array([0.0, 0.0, 1.0])
    assert math.degrees(math.acos(np.clip(up_est @ up_true, -1, 1))) < 1.0
    np.testing.assert_allclose(f.gravity, up_true, atol=0.02)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-5)


def test_tilt_initialisation_is_exact_from_the_first_sample() -> None:
    acc = np.array([0.0, math.sin(math.radians(30)), math.cos(math.radians(30))]) * G
    q = Fusion6().update(np.zeros(3), acc, DT)
    assert _angle_deg(_rot(q), _rot(tilt_quaternion(acc))) < 0.05
    np.testing.assert_allclose(_rot(tilt_quaternion(acc)) @ (acc / G), [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(tilt_quaternion([0, 0, -G]), [0, 1, 0, 0])


@pytest.mark.parametrize('axis', [0, 1, 2])
def test_rotating_at_a_known_rate_integrates_the_right_angle(axis: int) -> None:
    rate = math.radians(45.0)
    f = Fusion6(rate_hz=200.0, gain=0.5)
    n = 400                                              # 2 s at 45 deg/s = 90 deg
    r_true = np.eye(3)
    for _ in range(n):
        gyro = np.zeros(3)
        gyro[axis] = rate
        acc = r_true.T @ np.array([0.0, 0.0, G])          # consistent gravity reading
        q = f.update(gyro, acc, DT)
        c, s = math.cos(rate * DT), math.sin(rate * DT)
        step = np.eye(3)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        step[i, i], step[i, j], step[j, i], step[j, j] = c, -s, s, c
        r_true = r_true @ step
    total = _angle_deg(np.eye(3), _rot(q))
    assert total == pytest.approx(90.0, abs=1.0)
    assert _angle_deg(r_true, _rot(q)) < 1.0


def test_reset_starts_over_and_bad_dt_is_refused() -> None:
    f = Fusion6()
    for _ in range(100):
        f.update((0.0, 0.0, 1.0), (0.0, 0.0, G), DT)
    assert abs(f.quaternion[3]) > 0.1
    f.reset()
    assert f.quaternion == (1.0, 0.0, 0.0, 0.0) and f.updates == 0
    q = f.update((0.0, 0.0, 0.0), (0.0, 0.0, G), DT)
    assert q == pytest.approx((1.0, 0.0, 0.0, 0.0), abs=1e-6)
    with pytest.raises(ValueError, match='dt_s'):
        f.update((0, 0, 0), (0, 0, G), 0.0)
    with pytest.raises(ValueError, match='gain'):
        Fusion6(gain=-1.0)


def test_pipeline_tracks_the_rocking_board_through_the_wire_format() -> None:
    motion = MotionModel(profile='rock', amplitude_deg=15.0, period_s=2.0)
    board = BoardModel(EmulatorConfig(motion=motion), np.random.default_rng(3))
    pipe = ImuPipeline(Fusion6(rate_hz=200.0))
    t0 = 10 ** 12
    readings = []
    for k in range(0, 1000, 4):                           # 5 s, 4 frames per read
        chunk = b''.join(board.frame(i) for i in range(k, k + 4))
        readings += pipe.feed(chunk, t0 + (k + 4) * 5_000_000 + 400_000)
    assert [r.seq for r in readings] == list(range(1000))
    r0 = _rot(readings[0].quaternion)
    worst = 0.0
    for k in (250, 500, 625, 875, 999):                   # relative rotation since sample 0
        rel_est = r0.T @ _rot(readings[k].quaternion)
        rel_true = motion.truth(0.0)[0].T @ motion.truth(k / 200.0)[0]
        worst = max(worst, _angle_deg(rel_est, rel_true))
    assert worst < 2.0
    stamps = np.array([r.t_ns for r in readings])
    assert np.all(np.diff(stamps) > 0) and pipe.long_gaps == 0
    pipe.reset()
    assert pipe.fusion.updates == 0 and pipe.parser.stats.samples == 1000
