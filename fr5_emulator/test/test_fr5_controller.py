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


def stream(rig, mode, poses, gain=GAIN, cmd_t=0.008):
    """ServoCart each pose in turn, cmd_t apart (as a client streams); all must be taken."""
    for pose in poses:
        assert rig.servo_cart(mode, pose, gain, cmd_t) == 0, rig.ctl.last_servo_refusal
        rig.run(cmd_t)


def test_servo_cart_modes(rig):
    # Streams of small steps: one step of several mm from rest is refused (the step limits).
    rig.call('ServoMoveStart')
    home = rig.tcp()
    # mode 1: increment in base
    stream(rig, 1, [[0.5, -0.3, 0.2, 0, 0, 0]] * 10)
    rig.run(0.1)
    np.testing.assert_allclose(rig.tcp()[:3], home[:3] + [5.0, -3.0, 2.0], atol=1e-3)
    # pos_gain scales the increment per axis
    stream(rig, 1, [[1.0, 0, 0, 0, 0, 0]] * 10, gain=[0.5, 1, 1, 1, 1, 1])
    rig.run(0.1)
    np.testing.assert_allclose(rig.tcp()[:3], home[:3] + [10.0, -3.0, 2.0], atol=1e-3)
    # mode 0: absolute, back home along the line
    here = rig.tcp()
    stream(rig, 0, [[*(here[:3] + (home[:3] - here[:3]) * k / 20), *home[3:]]
                    for k in range(1, 21)])
    rig.run(0.2)
    np.testing.assert_allclose(rig.tcp()[:3], home[:3], atol=1e-3)
    # mode 2 with a rotation: rotate 5° about tool z keeps the TCP in place
    stream(rig, 2, [[0, 0, 0, 0, 0, 0.1]] * 50)
    rig.run(0.1)
    np.testing.assert_allclose(rig.tcp()[:3], home[:3], atol=1e-3)
    assert rig.tcp()[5] == pytest.approx(home[5] - 5.0, abs=1e-3)  # tool z is world -z


def test_servo_cart_in_an_offset_tool_frame_moves_along_tool_axes(rig):
    assert rig.call('SetToolCoord', 1, [0.0, 0.0, 150.0, 0.0, 30.0, 0.0], 0, 0, 0, 0) == 0
    rig.call('ServoMoveStart')
    q0 = rig.arm.joint_positions_deg()
    tool = pose_to_matrix([0, 0, 150, 0, 30, 0])
    t0 = rig.ctl.kin.fk_tcp(q0, tool)
    stream(rig, 2, [[0.5, 0.0, 1.0, 0, 0, 0]] * 20)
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
    q = list(np.asarray(HOME_DEG) + [0.1] * 6)     # 12.5 deg/s from rest: within the limits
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


# ---------------------------------------------------------------- servo step limits
# The real controller's limits on one servo step are not public; the emulator's are named in
# fr5_emulator.controller (MAX_JOINT_SPEED_DEG_S, MAX_JOINT_ACC_DEG_S2, MAX_TCP_SPEED_MM_S,
# SERVO_STREAM_GAP_S). These tests stream from rest the way a client must: ramping.
def _limits():
    from fr5_emulator import controller as c
    return c


def servo_j(rig, q, cmd_t=0.008):
    return rig.call('ServoJ', [float(v) for v in q], EX, 0.0, 0.0, cmd_t, 0.0, 0.0)


def ramp_joint(rig, joint, speeds_deg_s, q=None, cmd_t=0.008):
    """ServoJ one step per cmd_t at each speed in turn (cmd_t apart, as a stream) until one
    is refused; returns the codes and the last accepted joints."""
    q = np.array(HOME_DEG if q is None else q, dtype=float)
    codes = []
    for v in speeds_deg_s:
        nxt = q.copy()
        nxt[joint] += v * cmd_t
        code = servo_j(rig, nxt, cmd_t)
        codes.append(code)
        rig.run(cmd_t)
        if code != 0:
            break
        q = nxt
    return codes, q


@pytest.mark.parametrize('mode', [0, 1, 2])
def test_a_500_mm_servo_cart_step_is_refused_and_the_arm_holds(rig, mode):
    # Tool x = base +y at home, so all three are the same 500 mm move (reachable: not 112).
    rig.call('ServoMoveStart')
    home = rig.tcp()
    pose = {0: [home[0], home[1] + 500.0, *home[2:]], 1: [0, 500.0, 0, 0, 0, 0],
            2: [500.0, 0, 0, 0, 0, 0]}[mode]
    assert rig.servo_cart(mode, pose) == 29
    assert 'speed' in rig.ctl.last_servo_refusal
    rig.run(0.05)
    np.testing.assert_allclose(rig.tcp(), home, atol=1e-9)
    assert rig.ctl.servo_cmd_count == 0
    assert rig.call('GetRobotErrorCode') == [0, 0, 0]      # refused, not latched
    assert rig.servo_cart(mode, {0: home, 1: [0.05, 0, 0, 0, 0, 0],
                                 2: [0.05, 0, 0, 0, 0, 0]}[mode]) == 0  # the stream goes on


def test_servoj_joint_speed_over_the_urdf_limit_is_refused(rig):
    c = _limits()
    rig.call('ServoMoveStart')
    dv = 0.8 * c.MAX_JOINT_ACC_DEG_S2 * 0.008          # an acceleration the limit allows
    speeds = [dv * k for k in range(1, 100) if dv * k < c.MAX_JOINT_SPEED_DEG_S[5]]
    codes, q = ramp_joint(rig, 5, speeds)
    assert codes == [0] * len(speeds)                  # up to just under 3.2 rad/s
    over = speeds[-1] + dv
    assert over > c.MAX_JOINT_SPEED_DEG_S[5]
    held = rig.ctl.last_servo_target.copy()
    codes, _ = ramp_joint(rig, 5, [over], q)
    assert codes == [29] and 'speed' in rig.ctl.last_servo_refusal
    np.testing.assert_allclose(rig.ctl.last_servo_target, held)
    rig.run(0.05)
    np.testing.assert_allclose(rig.arm.joint_positions_deg(), held, atol=1e-6)  # held there
    # The refused step left the arm at rest: the old cruise speed is now a jump from rest.
    codes, _ = ramp_joint(rig, 5, [speeds[-1]], held)
    assert codes == [29] and 'acceleration' in rig.ctl.last_servo_refusal
    assert c.MAX_JOINT_SPEED_DEG_S == pytest.approx(np.rad2deg([3.15, 3.15, 3.15, 3.2, 3.2, 3.2]))


def test_servoj_acceleration_from_rest_and_reversal_are_limited(rig):
    c = _limits()
    a_t = c.MAX_JOINT_ACC_DEG_S2 * 0.008               # the largest speed change in one step
    rig.call('ServoMoveStart')
    assert ramp_joint(rig, 5, [1.2 * a_t])[0] == [29]  # from rest, too abrupt
    assert 'acceleration' in rig.ctl.last_servo_refusal
    np.testing.assert_allclose(rig.arm.joint_positions_deg(), HOME_DEG, atol=1e-9)
    codes, q = ramp_joint(rig, 5, [0.9 * a_t, 1.8 * a_t, 2.7 * a_t])
    assert codes == [0, 0, 0]
    assert ramp_joint(rig, 5, [-2.7 * a_t], q)[0] == [29]   # reversing in one step
    # A ServoMoveStart starts from rest as well.
    rig.call('ServoMoveEnd')
    rig.call('ServoMoveStart')
    assert ramp_joint(rig, 5, [1.2 * a_t], rig.arm.joint_positions_deg())[0] == [29]


def test_a_stream_that_pauses_longer_than_the_gap_restarts_from_rest(rig):
    c = _limits()
    a_t = c.MAX_JOINT_ACC_DEG_S2 * 0.008
    rig.call('ServoMoveStart')
    codes, q = ramp_joint(rig, 5, [0.8 * a_t, 1.6 * a_t])
    assert codes == [0, 0]
    rig.run(c.SERVO_STREAM_GAP_S / 2)                  # a hiccup: still one stream
    codes, q = ramp_joint(rig, 5, [1.6 * a_t], q)
    assert codes == [0]
    rig.run(c.SERVO_STREAM_GAP_S + 0.05)               # a pause: the arm is at rest
    assert ramp_joint(rig, 5, [1.6 * a_t], q)[0] == [29]
    assert 'acceleration' in rig.ctl.last_servo_refusal


def test_tcp_speed_over_the_cartesian_limit_is_refused_with_4(rig):
    # J1 ramped within its speed and acceleration limits swings the TCP (507 mm from the J1
    # axis at home) past MAX_TCP_SPEED_MM_S at about 113 deg/s.
    c = _limits()
    rig.call('ServoMoveStart')
    dv = 0.8 * c.MAX_JOINT_ACC_DEG_S2 * 0.008
    codes, _ = ramp_joint(rig, 0, [dv * k for k in range(1, 9)])
    first = len(codes) - 1
    assert codes == [0] * first + [4] and first >= 3
    assert 'TCP' in rig.ctl.last_servo_refusal
    r_mm = np.hypot(*rig.tcp()[:2])
    assert np.deg2rad(dv * (first + 1)) * r_mm > c.MAX_TCP_SPEED_MM_S
    assert np.deg2rad(dv * first) * r_mm < c.MAX_TCP_SPEED_MM_S


def _shaped_stream(rig, caps, dcaps, targets, steps_each):
    """The bridge's shaping (fr5_bridge.servo.limit_increment, restated): each axis of the
    increment clamped to ``caps`` and its change per step to ``dcaps``; ``targets`` are the
    wanted increments (as fractions of the caps) held for ``steps_each`` steps."""
    caps, dcaps = np.asarray(caps), np.asarray(dcaps)
    inc = np.zeros(6)
    codes = []
    for frac in targets:
        want = np.clip(np.asarray(frac) * caps, -caps, caps)
        for _ in range(steps_each):
            inc = inc + np.clip(want - inc, -dcaps, dcaps)
            codes.append(rig.servo_cart(2, inc))
            rig.run(0.008)
    return codes


def test_bridge_shaped_streams_at_its_hard_caps_pass():
    # The bridge's probe tool (185 mm), its hard caps (20 mm/s, 15 deg/s on every axis at
    # once) and its default step-to-step caps (0.008 mm, 0.004 deg): up, cruise, reverse, stop.
    rig = Rig()
    rig.call('SetToolCoord', 1, [0.0, 0.0, 185.0, 0.0, 0.0, 0.0], 0, 0, 0, 0)
    rig.call('ServoMoveStart')
    caps = [0.16] * 3 + [0.12] * 3
    dcaps = [0.008] * 3 + [0.004] * 3
    codes = _shaped_stream(rig, caps, dcaps, [[1] * 6, [-1] * 6, [0] * 6], 80)
    assert codes == [0] * len(codes), rig.ctl.last_servo_refusal
    # At its default caps (10 mm/s, 5 deg/s) a stream may resume after a stall at full speed.
    caps = [0.08] * 3 + [0.04] * 3
    inc = np.array([1, -1, 1, -1, 1, -1]) * caps
    for _ in range(3):
        assert rig.servo_cart(2, inc) == 0
        rig.run(0.008)
    rig.run(0.5)
    assert rig.servo_cart(2, inc) == 0, rig.ctl.last_servo_refusal


def test_a_burst_of_steps_is_executed_no_faster_than_the_limits(rig):
    # Each step passes (ramped to 6 mm per 8 ms = 750 mm/s), but all arrive at once: the arm
    # may not follow them faster than the joint speed and TCP speed limits.
    c = _limits()
    rig.call('ServoMoveStart')
    home = rig.tcp()
    steps = [0.5 * k for k in range(1, 13)] + [6.0] * 50
    for dy in steps:
        assert rig.servo_cart(1, [0, dy, 0, 0, 0, 0]) == 0, rig.ctl.last_servo_refusal
    rig.run(0.03)
    moved = np.linalg.norm(rig.tcp()[:3] - home[:3])
    assert moved <= c.MAX_TCP_SPEED_MM_S * 0.03 * 1.05   # along the chord; the arc is longer
    rig.run(0.5)
    np.testing.assert_allclose(rig.tcp()[:3], home[:3] + [0, sum(steps), 0], atol=0.01)
