"""dataset_tools' IMU validation (Table II) on the simulated teleoperated recording: the six-axis
estimate is good and recovers the mount, the nine-axis one is spoiled by the arm's field, and
translation error grows with integration time."""

from __future__ import annotations

import numpy as np
import pytest

from dataset_tools import imu_validation as iv
from sim_datasets import teleop_recording as tr


def _session(rec) -> iv.Session:
    return iv.Session(robot_t_ns=rec.robot_t_ns, tcp_R=rec.tcp_T[:, :3, :3],
                      tcp_p=rec.tcp_T[:, :3, 3], imu_t_ns=rec.imu_t_ns,
                      gyro_rad_s=rec.gyro_rad_s, accel_m_s2=rec.accel_m_s2, mag_ut=rec.mag_ut,
                      quat_wxyz=rec.quat_wxyz, metadata={'sim_truth': rec.truth.as_dict()})


@pytest.fixture(scope='module')
def results():
    out = {}
    for name, distortion in (('arm', True), ('free', False)):
        rec = tr.build_recording(tr.config_for(0, 20.0, distortion=distortion))
        out[name] = iv.validate(_session(rec))
    return out


def test_six_axis_is_good_and_the_mount_is_recovered(results):
    r = results['arm']
    assert r.six.rms_deg < 2.0 and r.six.p95_deg < 3.0
    assert r.hand_eye.rms_deg < 1.5
    assert r.truth_R_PS_error_deg < 1.5
    assert len(r.static_pose_ns) == 7
    assert r.paired_samples > 0.97 * 20.0 * 200.0


def test_nine_axis_is_bad_near_the_arm_and_good_without_its_field(results):
    assert results['arm'].nine.rms_deg > 3.0 * results['arm'].six.rms_deg
    assert results['arm'].nine.rms_deg > 4.0
    assert results['free'].nine.rms_deg < 1.5
    # The six-axis estimate does not use the magnetometer: identical in both sessions.
    assert results['free'].six.rms_deg == pytest.approx(results['arm'].six.rms_deg)


def test_translation_error_grows_with_integration_time(results):
    tr_ = results['arm'].translation
    assert tr_.horizons_s.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert np.all(np.diff(tr_.median_mm) > 0.0)
    assert tr_.median_mm[-1] > 5.0 * tr_.median_mm[0]
    assert results['arm'].zupt.errors_mm.size >= 5
