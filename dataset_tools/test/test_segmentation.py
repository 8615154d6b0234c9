"""Still-move-still segmentation on synthetic IMU: a slow, long move with tremor and a gyro bias
stays one move (two-pass bias, tight drift check), and a held probe with the same bias stays
one still."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dataset_tools.corpus import ImuArrays
from dataset_tools.segmentation import SegmentParams, segment, smooth_velocity

RATE_HZ = 200.0
BIAS = np.array([0.003, -0.002, 0.004])          # rad/s, within a BNO085's turn-on range


def imu(moves: list[tuple[float, float, float]], duration_s: float, seed: int = 0,
        ramp: float = 0.12) -> ImuArrays:
    """Moves (onset s, duration s, total angle rad about the sensor z axis), tremor (three
    sinusoids, 0.05 deg), white gyro noise and BIAS; the quaternion integrates the true rate."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 1.0 / RATE_HZ)
    w = np.zeros((t.size, 3))
    for on, dur, angle in moves:
        w[:, 2] += angle / dur * smooth_velocity((t - on) / dur, ramp)
    for k, (f, ph) in enumerate([(1.3, 0.2), (2.3, 1.1), (3.7, 2.0)]):
        w[:, k] += math.radians(0.05) * 2 * math.pi * f * np.cos(2 * math.pi * f * t + ph)
    rot = [Rotation.identity()]
    for i in range(1, t.size):
        rot.append(rot[-1] * Rotation.from_rotvec(w[i - 1] / RATE_HZ))
    quat = Rotation.concatenate(rot).as_quat()
    gyro = w + BIAS + rng.normal(0.0, 0.004, w.shape)
    accel = np.tile([0.0, 0.0, 9.81], (t.size, 1)) + rng.normal(0.0, 0.05, w.shape)
    return ImuArrays((t * 1e9).astype(np.int64), quat, gyro, accel)


SLOW = [(2.0, 1.0, math.radians(8.0)), (5.0, 4.0, math.radians(2.5)),
        (11.0, 1.2, math.radians(-6.0))]


def _accepted(seg):
    return [m for m in seg.moves if not m.reason]


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_a_slow_long_move_is_one_move(seed):
    """2.5 deg over 4 s (0.0124 rad/s at its constant part: at the 0.012 still threshold, so the
    0.3 s statistic calls parts of it still): one accepted move with its extent, between the
    two quick ones. The 0.012 rad/s drift check alone (before: one pass) splits it."""
    data = imu(SLOW, 15.0, seed=seed)
    moves = _accepted(segment(data, np.eye(3), SegmentParams()))
    assert len(moves) == 3, [(m.onset_ns / 1e9, m.offset_ns / 1e9) for m in moves]
    slow = moves[1]
    assert slow.onset_ns / 1e9 == pytest.approx(5.0, abs=0.3)
    assert slow.offset_ns / 1e9 == pytest.approx(9.0, abs=0.3)
    assert slow.theta_deg[2] == pytest.approx(2.5, abs=0.4)   # ramps below threshold: ~-0.3
    loose = _accepted(segment(data, np.eye(3), SegmentParams(drift_thr_rad_s=0.012)))
    assert not (len(loose) == 3 and abs(loose[1].onset_ns / 1e9 - 5.0) < 0.3
                and abs(loose[1].offset_ns / 1e9 - 9.0) < 0.3)


def test_held_probe_with_bias_is_one_still():
    seg = segment(imu([], 10.0, seed=1), np.eye(3), SegmentParams())
    assert seg.moves == [] and len(seg.stills) == 1
    assert (seg.stills[0][1] - seg.stills[0][0]) / 1e9 > 9.5
