"""The simulated teleoperated session: script, kinematics, arm field, IMU, bag and CLI."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fr5_emulator.kinematics import HOME_DEG, Fr5Kinematics
from sim_datasets import teleop_recording as tr


@pytest.fixture(scope='module')
def short():
    return tr.build_recording(tr.config_for(0, 12.0))


def test_min_jerk_runs_from_zero_to_one_with_zero_end_rates():
    tau = np.linspace(0.0, 1.0, 101)
    s = tr.min_jerk(tau)
    assert s[0] == 0.0 and s[-1] == pytest.approx(1.0)
    assert np.all(np.diff(s) >= 0.0)
    assert tr.min_jerk(np.array([-1.0, 2.0])).tolist() == [0.0, 1.0]
    assert np.diff(tr.min_jerk(np.array([0.0, 1e-4])))[0] < 1e-10


def test_default_script_lasts_84_s_and_scales():
    assert tr.script_duration_s(tr.DEFAULT_SCRIPT) == pytest.approx(84.0)
    script, lead = tr.scaled_script(20.0)
    assert tr.script_duration_s(script, lead) == pytest.approx(20.0)


def test_tcp_path_applies_each_jog_in_the_tool_frame_of_its_start_pose():
    T0 = np.eye(4)
    T0[:3, :3] = Rotation.from_euler('x', 180, degrees=True).as_matrix()
    script = (tr.Move(1.0, rot_deg=(0.0, 0.0, 90.0), hold_s=1.0),
              tr.Move(1.0, trans_mm=(10.0, 0.0, 0.0), hold_s=1.0))
    T = tr.tcp_path(script, T0, np.array([0.0, 0.5, 1.5, 2.0, 3.5]), lead_s=0.5)
    assert T[0] == pytest.approx(T0)
    R1 = T0[:3, :3] @ Rotation.from_euler('z', 90, degrees=True).as_matrix()
    assert T[2, :3, :3] == pytest.approx(R1)                 # held after the rotation
    # The translation runs along the rotated tool x axis.
    assert T[4, :3, 3] == pytest.approx(R1 @ [0.01, 0.0, 0.0])


def test_a_fixed_dipole_field_is_the_dipole_formula_at_the_link_pose():
    kin = Fr5Kinematics()
    q = np.deg2rad(np.array([HOME_DEG]))
    d = tr.ArmDipole(5, (0.0, 0.0, 0.04), (0.01, 0.0, 0.0))
    import pinocchio as pin
    pin.forwardKinematics(kin.model, kin.data, q[0])
    m_i = kin.data.oMi[5]
    c = m_i.rotation @ [0.0, 0.0, 0.04] + m_i.translation
    m = m_i.rotation @ [0.01, 0.0, 0.0]
    p = c + np.array([0.0, 0.0, -0.15])
    r = p - c
    u = r / np.linalg.norm(r)
    expected = (3.0 * (u @ m) * u - m) / np.linalg.norm(r) ** 3
    assert tr.arm_field_ut(kin, q, p[None], (d,))[0] == pytest.approx(expected)
    assert tr.arm_field_ut(kin, q, p[None], ())[0].tolist() == [0.0, 0.0, 0.0]


def test_a_rotor_dipole_turns_with_its_joint_and_a_housing_dipole_does_not():
    kin = Fr5Kinematics()
    q = np.deg2rad(np.array([HOME_DEG, HOME_DEG]))
    q[1, 5] += np.deg2rad(0.9)                       # J6 by 0.9 deg: its rotor by 90 deg
    p = kin.fk_flange(HOME_DEG)[:3, 3] + [0.0, 0.03, -0.08]
    p2 = np.array([p, p])
    rotor = tr.ArmDipole(6, (0.0, 0.0, 0.05), (0.01, 0.0, 0.0), spin=100.0)
    housing = tr.ArmDipole(5, (0.0, 0.0, 0.05), (0.01, 0.0, 0.0))
    b_rotor = tr.arm_field_ut(kin, q, p2, (rotor,))
    b_house = tr.arm_field_ut(kin, q, p2, (housing,))
    assert np.linalg.norm(b_rotor[1] - b_rotor[0]) > 0.5 * np.linalg.norm(b_rotor[0])
    assert b_house[1] == pytest.approx(b_house[0])


def test_the_recording_is_deterministic_for_a_seed(short):
    again = tr.build_recording(tr.config_for(0, 12.0))
    other = tr.build_recording(tr.config_for(1, 12.0))
    assert np.array_equal(again.imu_t_ns, short.imu_t_ns)
    assert np.array_equal(again.gyro_rad_s, short.gyro_rad_s)
    assert np.array_equal(again.mag_ut, short.mag_ut)
    assert not np.allclose(other.truth.R_PS, short.truth.R_PS)


def test_streams_rates_drops_and_the_still_start(short):
    cfg = short.config
    assert np.all(np.diff(short.robot_t_ns) > 0)
    assert np.median(np.diff(short.robot_t_ns)) == pytest.approx(8e6, rel=0.05)
    assert np.median(np.diff(short.imu_t_ns)) == pytest.approx(5e6, rel=0.05)
    n_sampled = int(cfg.duration_s * cfg.imu_rate_hz)
    assert 0.98 * n_sampled < short.imu_t_ns.size <= n_sampled + 1
    # Still at the start: the accelerometer reads 1 g, the gyro ~0, the field ~|B_earth|.
    still = slice(0, 50)
    assert np.linalg.norm(short.accel_m_s2[still].mean(0)) == pytest.approx(9.81, rel=0.02)
    assert np.abs(short.gyro_rad_s[still].mean(0)).max() < 0.002
    assert np.linalg.norm(short.mag_ut[still].mean(0)) == pytest.approx(49.2, rel=0.4)
    # The reported TCP is the nominal FK of the reported joints.
    tool = np.eye(4)
    tool[2, 3] = cfg.tool_z_m
    kin = Fr5Kinematics(tool)
    k = short.q_rad.shape[0] // 2
    assert short.tcp_T[k] == pytest.approx(kin.fk_tcp(np.rad2deg(short.q_rad[k])))
    assert Rotation.from_matrix(short.truth.R_PS).magnitude() > 0.5     # a real mount rotation


def test_the_probe_does_move_through_rotations_and_translations(short):
    R = short.tcp_T[:, :3, :3]
    ang = np.degrees(Rotation.from_matrix(R[0].T @ R).magnitude())
    travel = np.linalg.norm(short.tcp_T[:, :3, 3] - short.tcp_T[0, :3, 3], axis=1)
    assert ang.max() > 20.0
    assert travel.max() > 0.02


def test_cli_writes_a_bag_with_the_four_topics(tmp_path):
    from rus_bag import bag_info
    out = tmp_path / 'rec'
    assert tr.main(['--out', str(out), '--seed', '3', '--duration-s', '6']) == 0
    info = bag_info(out)
    topics = info['topics']
    assert topics['/sonologger/imu']['type'] == 'sensor_msgs/msg/Imu'
    assert topics['/sonologger/mag']['count'] == topics['/sonologger/imu']['count'] > 1100
    assert topics['/fr5/tcp_pose']['count'] == topics['/fr5/joint_states']['count'] > 700
    assert '"R_PS"' in info['metadata']['sim_truth']
    assert tr.main(['--out', str(out)]) == 1                   # bags are never overwritten


def test_table2_cli_simulates_a_short_recording_and_writes_the_table(tmp_path, capsys):
    from dataset_tools import imu_validation as iv

    out = tmp_path / 'results'
    bag = tmp_path / 'bag'
    assert tr.table2_main(['--out', str(out), '--duration-s', '20',
                           '--keep-recording', str(bag)]) == 0
    for ext in ('md', 'csv', 'png'):
        assert (out / f'table2_imu_validation.{ext}').stat().st_size > 0
    md = (out / 'table2_imu_validation.md').read_text()
    assert 'Six-axis fusion, no magnetometer' in md and '(2.52° / 3.61°)' in md
    rows = list(csv.DictReader((out / 'table2_imu_validation.csv').open()))
    six = {r['configuration']: r for r in rows if r['quantity'] == 'six-axis'}
    assert float(six['RMS']['paper']) == 2.52
    assert float(six['RMS']['simulated']) < 2.0
    # The kept bag scores the same through --recording.
    assert iv.main(['--recording', str(bag), '--out', str(tmp_path / 'again')]) == 0
    again = list(csv.DictReader((tmp_path / 'again' / 'table2_imu_validation.csv').open()))
    assert [r['simulated'] for r in again] == [r['simulated'] for r in rows]
    capsys.readouterr()
