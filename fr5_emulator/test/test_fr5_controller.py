"""The controller core with time stepped by hand: servo interpolation, ServoCart frames, errors,
e-stop, F/T reference frames and tare. No sockets (see test_fr5_server.py for the wire)."""

from __future__ import annotations

import numpy as np
import pytest

from fr5_emulator.arm import HorizontalSpringSurface, KinematicArm
from fr5_emulator.controller import BadParams, Fr5Controller, UnknownMethod
from fr5_emulator.kinematics import HOME_DEG, Fr5Kinematics, pose_to_matrix

DT_NS = 1_000_000
EX = [0.0] * 4
GAIN = [1.0] * 6


class Rig:
    """A controller on a kinematic arm, with its own stepped clock (1 ms)."""

    def __init__(self, ft_model=None, sensor_T_flange=None, tau_s=0.002) -> None:
        self.arm = KinematicArm(tau_s=tau_s, ft_model=ft_model, sensor_T_flange=sensor_T_flange)
        self.t_ns = 0
        self.ctl = Fr5Controller(self.arm, clock_ns=lambda: self.t_ns)

    def call(self, name, *params):
        return self.ctl.dispatch(name, list(params))

    def run(self, seconds: float) -> None:
        for _ in range(int(round(seconds * 1000))):
            self.ctl.tick(self.t_ns)
            self.arm.step(DT_NS * 1e-9)
            self.t_ns += DT_NS

    def tcp(self) -> np.ndarray:
        err, *pose = self.call('GetActualTCPPose', 0)
        assert err == 0
        return np.array(pose)

    def servo_cart(self, mode, pose, gain=GAIN, cmd_t=0.008):
        return self.call('ServoCart', mode, list(pose), list(gain), EX, 0.0, 0.0, cmd_t, 0.0, 0.0)


@pytest.fixture
def rig() -> Rig:
    return Rig()


def test_unknown_method_and_bad_arity(rig):
    with pytest.raises(UnknownMethod):
        rig.call('NoSuchMethod')
    with pytest.raises(BadParams):
        rig.call('FT_GetForceTorqueRCS')
    with pytest.raises(BadParams):
        rig.call('ServoJ', [0.0] * 5, EX, 0.0, 0.0, 0.008, 0.0, 0.0)  # 5 joints
    assert rig.ctl.calls[-1].name == 'ServoJ'


def test_servo_increment_is_spread_over_cmd_t_and_held(rig):
    assert rig.call('ServoMoveStart') == 0
    z0 = rig.tcp()[2]
    assert rig.servo_cart(2, [0, 0, 4.0, 0, 0, 0], cmd_t=0.016) == 0
    rig.run(0.008)  # ticks at 0..7 ms: the segment starts at the first, 7/16 of it done
    target_T = rig.ctl.kin.fk_tcp(rig.ctl.joint_target_deg)
    assert target_T[2, 3] * 1e3 == pytest.approx(z0 - 4.0 * 7 / 16, abs=0.01)
    rig.run(0.5)  # no more commands: the last target is held
    assert rig.tcp()[2] == pytest.approx(z0 - 4.0, abs=1e-3)
    assert rig.call('GetRobotMotionDone') == [0, 1]


def test_servo_cart_modes(rig):
    rig.call('ServoMoveStart')
    home = rig.tcp()
    # mode 1: increment in base
    rig.servo_cart(1, [5.0, -3.0, 2.0, 0, 0, 0])
    rig.run(0.1)
    np.testing.assert_allclose(rig.tcp()[:3], home[:3] + [5.0, -3.0, 2.0], atol=1e-3)
    # pos_gain scales the increment per axis
    rig.servo_cart(1, [10.0, 0, 0, 0, 0, 0], gain=[0.5, 1, 1, 1, 1, 1])
    rig.run(0.1)
    np.testing.assert_allclose(rig.tcp()[:3], home[:3] + [10.0, -3.0, 2.0], atol=1e-3)
    # mode 0: absolute
    rig.servo_cart(0, home)
    rig.run(0.2)
    np.testing.assert_allclose(rig.tcp()[:3], home[:3], atol=1e-3)
    # mode 2 with a rotation: rotate 5° about tool z keeps the TCP in place
    rig.servo_cart(2, [0, 0, 0, 0, 0, 5.0])
    rig.run(0.1)
    np.testing.assert_allclose(rig.tcp()[:3], home[:3], atol=1e-3)
    assert rig.tcp()[5] == pytest.approx(home[5] - 5.0, abs=1e-3)  # tool z is world -z


def test_servo_cart_in_an_offset_tool_frame_moves_along_tool_axes(rig):
    assert rig.call('SetToolCoord', 1, [0.0, 0.0, 150.0, 0.0, 30.0, 0.0], 0, 0, 0, 0) == 0
    rig.call('ServoMoveStart')
    q0 = rig.arm.joint_positions_deg()
    tool = pose_to_matrix([0, 0, 150, 0, 30, 0])
    t0 = rig.ctl.kin.fk_tcp(q0, tool)
    for _ in range(10):
        rig.servo_cart(2, [1.0, 0.0, 2.0, 0, 0, 0])
    rig.run(0.3)
    t1 = rig.ctl.kin.fk_tcp(rig.arm.joint_positions_deg(), tool)
    expected = t0[:3, 3] + t0[:3, :3] @ np.array([0.010, 0.0, 0.020])
    np.testing.assert_allclose(t1[:3, 3], expected, atol=1e-6)
    np.testing.assert_allclose(t1[:3, :3], t0[:3, :3], atol=1e-6)


def test_servo_without_start_is_refused(rig):
    assert rig.servo_cart(2, [0, 0, 1, 0, 0, 0]) == 14
    assert rig.call('ServoJ', list(HOME_DEG), EX, 0.0, 0.0, 0.008, 0.0, 0.0) == 14


def test_servoj_seven_and_eight_params_and_cmd_t_range(rig):
    rig.call('ServoMoveStart')
    q = list(np.asarray(HOME_DEG) + [1, 1, 1, 1, 1, 1])
    assert rig.call('ServoJ', q, EX, 0.0, 0.0, 0.008, 0.0, 0.0) == 0
    assert rig.call('ServoJ', q, EX, 0.0, 0.0, 0.008, 0.0, 0.0, 1) == 0
    assert rig.call('ServoJ', q, EX, 0.0, 0.0, 0.1, 0.0, 0.0) == 4
    rig.run(0.1)
    np.testing.assert_allclose(rig.arm.joint_positions_deg(), q, atol=1e-6)
    assert rig.ctl.servo_cmd_count == 2
    # the older 8-parameter ServoCart (no ex[4])
    assert rig.call('ServoCart', 2, [0, 0, 1.0, 0, 0, 0], GAIN, 0.0, 0.0, 0.008, 0.0, 0.0) == 0


def test_unreachable_servo_cart_returns_112_and_does_not_move(rig):
    rig.call('ServoMoveStart')
    before = rig.tcp()
    assert rig.servo_cart(1, [0, 0, 2000.0, 0, 0, 0]) == 112
    rig.run(0.05)
    np.testing.assert_allclose(rig.tcp(), before, atol=1e-9)


def test_soft_limit_latch_until_reset(rig):
    rig.call('ServoMoveStart')
    bad = [0.0, -90.0, 170.0, -90.0, -90.0, 0.0]  # J3 beyond ±162
    assert rig.call('ServoJ', bad, EX, 0.0, 0.0, 0.008, 0.0, 0.0) == 29
    assert rig.call('GetRobotErrorCode') == [0, 1, 22]
    assert rig.call('GetActualJointPosDegree', 0)[0] == 14
    assert rig.call('ServoMoveStart') == 14
    assert rig.call('ResetAllError') == 0
    assert rig.call('GetRobotErrorCode') == [0, 0, 0]
    assert rig.call('ServoMoveStart') == 0


def test_disabled_and_faulted_refuse_motion(rig):
    assert rig.call('RobotEnable', 0) == 0
    assert rig.call('ServoMoveStart') == 14
    assert rig.call('MoveJ', list(HOME_DEG), [0.0] * 6, 0, 0, 20.0, 0.0, 100.0, EX, 0.0, 0,
                    [0.0] * 6) == 14
    assert rig.call('GetActualJointPosDegree', 0)[0] == 0  # disabled is not faulted
    assert rig.call('RobotEnable', 1) == 0
    rig.ctl.inject_fault(3, 7)
    assert rig.call('GetRobotErrorCode') == [0, 3, 7]
    assert rig.call('ServoMoveStart') == 14
    assert rig.call('GetActualTCPPose', 0) == [14, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    assert rig.call('ResetAllError') == 0
    assert rig.call('ServoMoveStart') == 0


def test_estop_stops_and_needs_reset_and_enable(rig):
    rig.call('ServoMoveStart')
    rig.servo_cart(1, [20.0, 0, 0, 0, 0, 0], cmd_t=0.016)
    rig.run(0.004)
    rig.ctl.set_estop(True)
    stopped = rig.tcp()
    rig.run(0.1)
    assert np.max(np.abs(rig.tcp()[:3] - stopped[:3])) < 1.0  # the arm's own lag only
    snap = rig.ctl.snapshot()
    assert snap.estop == 1 and snap.enabled == 0
    assert rig.call('ServoMoveStart') == 14
    assert rig.call('ResetAllError') == 14  # still pressed
    rig.ctl.set_estop(False)
    assert rig.call('RobotEnable', 1) == 14  # not reset yet
    assert rig.call('ResetAllError') == 0
    assert rig.call('RobotEnable', 1) == 0
    assert rig.call('ServoMoveStart') == 0


def test_stop_motion_and_servo_move_end_stop_and_end_servo(rig):
    for stop in ('StopMotion', 'ServoMoveEnd'):
        rig.call('ServoMoveStart')
        rig.servo_cart(1, [10.0, 0, 0, 0, 0, 0], cmd_t=0.016)
        rig.run(0.004)
        assert rig.call(stop) == 0
        rig.run(0.05)
        here = rig.tcp()
        rig.run(0.1)
        np.testing.assert_allclose(rig.tcp(), here, atol=1e-6)
        assert rig.servo_cart(1, [1.0, 0, 0, 0, 0, 0]) == 14


def test_movej_non_blocking_reaches_the_target(rig):
    q = [10.0, -80.0, 80.0, -90.0, -90.0, 5.0]
    assert rig.call('MoveJ', q, [0.0] * 6, 0, 0, 100.0, 0.0, 100.0, EX, 0.0, 0, [0.0] * 6) == 0
    assert rig.call('GetRobotMotionDone') == [0, 0]
    rig.run(0.5)
    assert rig.call('GetRobotMotionDone') == [0, 1]
    np.testing.assert_allclose(rig.arm.joint_positions_deg(), q, atol=1e-6)


def test_inverse_and_forward_kin_rpcs(rig):
    err, *pose = rig.call('GetForwardKin', [0.0] * 6)
    assert err == 0
    np.testing.assert_allclose(pose[:3], [-820, -202, 50], atol=1e-9)
    err, *q = rig.call('GetInverseKin', 0, list(rig.tcp()), -1)
    assert err == 0
    np.testing.assert_allclose(q, HOME_DEG, atol=1e-5)
    assert rig.call('GetInverseKin', 0, [3000.0, 0, 0, 0, 0, 0], -1)[0] == 112
    err, *q = rig.call('GetInverseKin', 1, [0, 0, 10.0, 0, 0, 0], -1)
    np.testing.assert_allclose(rig.ctl.kin.fk_flange(q)[:3, 3] * 1e3, [-497, -102, 487],
                               atol=1e-5)
    err, *q = rig.call('GetInverseKinRef', 2, [0, 0, 10.0, 0, 0, 0], list(HOME_DEG))
    np.testing.assert_allclose(rig.ctl.kin.fk_flange(q)[:3, 3] * 1e3, [-497, -102, 467],
                               atol=1e-5)


def test_period_and_stop_on_com_disc_setters(rig):
    assert rig.call('SetRobotRealtimeStateSamplePeriod', 2) == 0
    assert rig.call('GetRobotRealtimeStateSamplePeriod') == [0, 2]
    assert rig.call('SetRobotRealtimeStateSamplePeriod', 0) == 4
    assert rig.call('SetRobotRealtimeStateSamplePeriod', 1001) == 4
    assert rig.call('SetRobotStopOnComDisc', [3, 1, 100]) == 0
    assert rig.call('GetRobotStopOnComDisc', [3]) == [0, 1, 100]
    assert rig.call('SetRobotStopOnComDisc', [3, 1, 6000]) == 4


def test_stop_on_com_disc_stops_motion_after_confirm_time(rig):
    rig.call('SetRobotStopOnComDisc', [3, 1, 50])
    rig.ctl.client_connected(3)
    rig.call('ServoMoveStart')
    rig.run(0.01)
    rig.ctl.client_disconnected(3)
    rig.run(0.02)
    assert rig.ctl.servo_active
    rig.run(0.05)
    assert not rig.ctl.servo_active
    assert rig.servo_cart(1, [1.0, 0, 0, 0, 0, 0]) == 14


def test_ft_data_in_tool_and_base_frames_with_tare():
    # Probe tip 150 mm along flange z; sensor 40 mm along flange z; floor 20 mm under the tip.
    probe = pose_to_matrix([0, 0, 150, 0, 0, 0])
    sensor = pose_to_matrix([0, 0, 40, 0, 0, 0])
    tip_z = Fr5Kinematics().fk_tcp(HOME_DEG, probe)[2, 3]
    floor = HorizontalSpringSurface(tip_z + 0.002, 1000.0, contact_T_flange=probe,
                                    sensor_T_flange=sensor)
    rig = Rig(ft_model=floor, sensor_T_flange=sensor)
    rig.call('SetToolCoord', 1, [0.0, 0.0, 150.0, 0.0, 0.0, 0.0], 0, 0)
    raw = rig.ctl.snapshot().ft_raw
    np.testing.assert_allclose(raw, [0, 0, -2.0, 0, 0, 0], atol=1e-9)  # sensor z points down
    np.testing.assert_allclose(rig.call('FT_GetForceTorqueRCS', 0)[1:], [0, 0, -2.0, 0, 0, 0],
                               atol=1e-9)
    assert rig.call('FT_SetRCS', 1, [0.0] * 6) == 0
    np.testing.assert_allclose(rig.call('FT_GetForceTorqueRCS', 0)[1:], [0, 0, 2.0, 0, 0, 0],
                               atol=1e-9)
    assert rig.call('FT_SetZero', 1) == 0
    np.testing.assert_allclose(rig.call('FT_GetForceTorqueRCS', 0)[1:], 0.0, atol=1e-12)
    np.testing.assert_allclose(rig.call('FT_GetForceTorqueOrigin', 0)[1:], raw, atol=1e-12)
    assert rig.call('FT_SetZero', 0) == 0
    np.testing.assert_allclose(rig.call('FT_GetForceTorqueRCS', 0)[1:3], [0, 0], atol=1e-12)


def test_ft_torque_is_moved_to_the_tcp():
    # A constant lateral 1 N at the sensor (sensor frame x) with no torque at the sensor. In a
    # tool frame 100 mm further along z, the torque about the TCP is r × F with r = (0,0,-0.1).
    sensor = np.eye(4)
    rig = Rig(ft_model=lambda _t: np.array([1.0, 0, 0, 0, 0, 0]), sensor_T_flange=sensor)
    rig.call('SetToolCoord', 2, [0.0, 0.0, 100.0, 0.0, 0.0, 0.0], 0, 0, 0, 0)
    data = np.array(rig.call('FT_GetForceTorqueRCS', 1)[1:])
    np.testing.assert_allclose(data, [1.0, 0, 0, 0, -0.1, 0], atol=1e-12)


def test_set_tool_coord_forms_and_tcp_pose(rig):
    assert rig.call('SetToolCoord', 1, [0.0, 0.0, 100.0, 0.0, 0.0, 0.0], 0, 0) == 0
    np.testing.assert_allclose(rig.tcp()[:3], [-497, -102, 377], atol=1e-9)
    assert rig.ctl.snapshot().tool_id == 1
    assert rig.call('SetToolCoord', 16, [0.0] * 6, 0, 0) == 4
    with pytest.raises(BadParams):
        rig.call('SetToolCoord', 1, [0.0] * 6, 0)
    err, *flange = rig.call('GetActualToolFlangePose', 0)
    np.testing.assert_allclose(flange[:3], [-497, -102, 477], atol=1e-9)
