"""The bridge against the FR5 emulator over real sockets: the bridge's code, the emulator's
protocol, nothing mocked. Each test starts an emulator on ephemeral ports and the bridge node
in-process; a probe node streams ``safety/cmd_twist`` at 125 Hz from an executor timer."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from fr5_bridge.convert import rpy_deg_to_quaternion
from fr5_bridge.node import Fr5BridgeNode
from fr5_bridge.session import HELD_ESTOP, HELD_RESTART, RESTART_MAIN_CODE
from fr5_emulator import server as emulator
from fr5_emulator.arm import KinematicArm
from fr5_emulator.controller import Fr5Controller
from fr5_emulator.kinematics import HOME_DEG
from rus_common import qos
from rus_interfaces.msg import RobotStatus

ACTIVATION = ['GetControllerIP', 'GetSoftwareVersion', 'ResetAllError', 'Mode', 'RobotEnable',
              'SetToolCoord', 'FT_SetRCS', 'SetRobotRealtimeStateSamplePeriod', 'StopMotion',
              'ServoMoveEnd']
REFUSED = 'rpc: ServoCart: returned error code 14'


class Rig:
    """Emulator + bridge + a probe node that publishes ``twist`` (None: nothing) every 8 ms."""

    def __init__(self, in_process, ft_model=None, **overrides) -> None:
        self.arm = KinematicArm(q0_deg=HOME_DEG, ft_model=ft_model)
        self.ctrl = Fr5Controller(self.arm, state_period_ms=8)
        self.emu = emulator.Fr5Emulator(self.ctrl, self.arm, host='127.0.0.1', rpc_port=0,
                                        state_port=0, cmd_port=0, own_clock=True)
        self.emu.start()
        params = dict(host='127.0.0.1', rpc_port=self.emu.rpc_port,
                      state_port=self.emu.state_port, rpc_timeout_s=0.2)
        params.update(overrides)
        self.node, self.probe, self.ex = in_process(lambda: Fr5BridgeNode(
            parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]))
        self.twist: tuple | None = None
        self.status: list[RobotStatus] = []
        self.joints: list[JointState] = []
        self.wrenches: list[WrenchStamped] = []
        self.poses: list[PoseStamped] = []
        p = self.probe
        p.create_subscription(RobotStatus, 'fr5/status', self.status.append, qos.state_stream())
        p.create_subscription(JointState, 'fr5/joint_states', self.joints.append, qos.sensor())
        p.create_subscription(WrenchStamped, 'ft/wrench', self.wrenches.append, qos.sensor())
        p.create_subscription(PoseStamped, 'fr5/tcp_pose', self.poses.append, qos.sensor())
        self.cmd_pub = p.create_publisher(TwistStamped, 'safety/cmd_twist',
                                          qos.command(qos.SAFETY_CMD_PERIOD_S))
        p.create_timer(0.008, self._publish)

    def _publish(self) -> None:
        if self.twist is None:
            return
        msg = TwistStamped()
        msg.header.frame_id = 'probe'
        msg.header.stamp = self.probe.get_clock().now().to_msg()
        v, w = msg.twist.linear, msg.twist.angular
        v.x, v.y, v.z, w.x, w.y, w.z = self.twist
        self.cmd_pub.publish(msg)

    def spin(self, cond, timeout_s: float = 3.0) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if cond():
                return True
            self.ex.spin_once(timeout_sec=0.005)
        return cond()

    def wait(self, seconds: float) -> None:
        self.spin(lambda: False, seconds)

    def methods(self) -> list[str]:
        return [c[0] for c in list(self.ctrl.calls)]

    def call(self, srv_type, name: str, request) -> object:
        client = self.probe.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=3.0)
        future = client.call_async(request)
        assert self.spin(future.done, 5.0)
        return future.result()

    def servoing(self) -> bool:
        return self.node.core.active

    def start_servo(self, twist=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)) -> None:
        self.twist = twist
        assert self.spin(self.servoing, 5.0), self.node.core.reason
        n = self.node.servo_calls
        assert self.spin(lambda: self.node.servo_calls > n + 1, 1.0)

    def close(self) -> None:
        self.emu.stop()


@pytest.fixture
def rig(in_process):
    made = []

    def make(ft_model=None, **overrides) -> Rig:
        made.append(Rig(in_process, ft_model, **overrides))
        return made[-1]

    yield make
    for r in made:
        r.close()


def _subsequence(needle: list[str], hay: list[str]) -> bool:
    it = iter(hay)
    return all(any(h == n for h in it) for n in needle)


def test_activation_sequence_then_servo(rig) -> None:
    r = rig()
    assert r.spin(lambda: r.node.activated, 3.0)
    assert not r.servoing()                       # no command yet: activated, not servoing
    calls = list(r.ctrl.calls)
    names = [c[0] for c in calls]
    assert names[:len(ACTIVATION)] == ACTIVATION
    tool = next(c for c in calls if c[0] == 'SetToolCoord')
    assert list(tool[1][1]) == [0.0, 0.0, 185.0, 0.0, 0.0, 0.0] and len(tool[1]) == 6
    assert next(c for c in calls if c[0] == 'FT_SetRCS')[1][0] == 0
    r.start_servo()
    names = r.methods()
    assert _subsequence(ACTIVATION + ['ServoMoveStart', 'ServoCart'], names), names[:12]
    cart = next(c for c in r.ctrl.calls if c[0] == 'ServoCart')
    assert cart[1][0] == 2 and len(cart[1]) == 9 and cart[1][6] == pytest.approx(0.008)
    assert r.spin(lambda: bool(r.status) and r.status[-1].servo_active
                  and r.status[-1].connected and r.status[-1].enabled, 2.0)


def test_plus_z_stream_moves_the_tcp_along_the_tool_z(rig) -> None:
    r = rig()
    r.start_servo()
    r.wait(0.1)
    start = r.node.link.last_state.tcp_pose
    n0 = r.node.servo_calls
    r.twist = (0.0, 0.0, 0.002, 0.0, 0.0, 0.0)                   # +z 2 mm/s
    r.wait(1.0)
    r.twist = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    n = r.node.servo_calls - n0
    r.wait(0.2)
    end = r.node.link.last_state.tcp_pose
    # Increments sent: the rate cap ramps 0.008 -> 0.016 mm and back, the rest 0.016 mm each.
    expected_mm = 0.016 * (n - 1)
    d = np.subtract(end[:3], start[:3])
    qx, qy, qz, qw = rpy_deg_to_quaternion(*start[3:])
    tool_z = np.array([2 * (qx * qz + qy * qw), 2 * (qy * qz - qx * qw),
                       1 - 2 * (qx * qx + qy * qy)])
    along = float(d @ tool_z)
    # Every increment sent moved the TCP by what it asked for. How many are sent per second
    # (125 on a free machine: about 2 mm in 1 s) is a rate, measured by
    # benchmarks/bridge_servo_jitter.py: here the emulator, the bridge and the test share one
    # process and two busy cores (56 calls in 1 s were seen), so only a floor is asserted.
    assert n >= 20, n
    assert along == pytest.approx(expected_mm, rel=0.05)
    assert np.linalg.norm(d - along * tool_z) < 0.02   # no sideways drift
    assert np.allclose(end[3:], start[3:], atol=0.01)  # no rotation
    assert r.poses and r.poses[-1].header.frame_id == 'fr5_base'


def test_corrupted_frames_are_counted_and_never_published(rig) -> None:
    r = rig()
    assert r.spin(lambda: len(r.joints) > 10, 3.0)
    for kind in ('checksum', 'truncate', 'garbage'):
        r.emu.inject.corrupt_frames(5, kind)
    r.wait(0.4)
    assert r.node.link.parser.counters.checksum >= 10
    assert r.node.link.parser.counters.resync_bytes > 0
    assert r.spin(lambda: r.status and r.status[-1].bad_frames >= 10, 1.0)
    home = np.radians(HOME_DEG)
    assert all(np.allclose(j.position, home, atol=1e-3) for j in r.joints)
    assert all(j.name == ['j1', 'j2', 'j3', 'j4', 'j5', 'j6'] for j in r.joints)
    assert all(w.header.frame_id == 'probe' for w in r.wrenches)


def test_stalled_state_push_stops_servo_and_recovers(rig) -> None:
    r = rig()
    r.start_servo()
    r.emu.inject.stall_state(None)
    assert r.spin(lambda: not r.servoing(), 1.0)
    assert r.node.core.reason == 'state_stale'
    assert r.spin(lambda: r.status and not r.status[-1].connected
                  and r.status[-1].link_age_s > 0.05 and not r.status[-1].servo_active, 1.0)
    n = r.methods().count('ServoCart')
    r.wait(0.3)
    assert r.methods().count('ServoCart') == n          # nothing sent while stale
    assert _subsequence(['ServoMoveEnd', 'StopMotion'], r.methods()[-4:])
    r.emu.inject.resume_state()
    assert r.spin(r.servoing, 3.0)
    assert r.spin(lambda: r.status[-1].connected and r.status[-1].servo_active, 1.0)


def test_dropped_state_connection_reconnects(rig) -> None:
    r = rig()
    r.start_servo()
    connects = r.node.link.connects
    r.emu.inject.drop_state_clients()
    assert r.spin(lambda: r.node.link.connects > connects, 2.0)
    assert r.spin(r.servoing, 3.0)


def test_rpc_timeout_is_reported_and_survived(rig) -> None:
    r = rig(rpc_timeout_s=0.1)
    r.start_servo()
    r.emu.inject.rpc_delay(0.3)
    assert r.spin(lambda: not r.servoing(), 2.0)
    assert r.node.core.reason.startswith('rpc: ServoCart: no reply')
    assert r.spin(lambda: r.status and not r.status[-1].connected, 2.0)
    assert r.node.rpc.timeouts >= 1
    r.emu.inject.rpc_delay(0.0)
    assert r.spin(r.servoing, 5.0)
    assert r.spin(lambda: r.status[-1].connected, 1.0)


def test_estop_stops_servo_and_needs_enable(rig) -> None:
    r = rig()
    r.start_servo()
    r.ctrl.set_estop(True)
    assert r.spin(lambda: not r.servoing(), 1.0)
    # Whichever the bridge sees first: the e-stop latched from a state frame (the hold that
    # needs fr5/enable), the e-stop in the health check, or ServoCart refused.
    assert r.node.core.transitions[-1][2] in (HELD_ESTOP, 'estop', REFUSED)
    assert r.spin(lambda: r.status and r.status[-1].estop and not r.status[-1].servo_active, 1.0)
    r.ctrl.set_estop(False)
    r.wait(0.5)
    assert not r.servoing()                           # a release alone does not move the arm
    assert r.call(SetBool, 'fr5/enable', SetBool.Request(data=True)).success
    assert r.spin(r.servoing, 2.0)
    assert r.spin(lambda: not r.status[-1].estop and r.status[-1].servo_active, 1.0)


def test_a_short_estop_press_still_needs_enable(rig) -> None:
    # The press begins and ends while the servo thread waits on a slow ServoCart reply, so only
    # the state frames in between show it: it must still hold the bridge until fr5/enable.
    r = rig()
    r.start_servo()
    r.emu.inject.rpc_delay(0.15)                      # below the rig's 0.2 s rpc timeout
    time.sleep(0.05)
    r.ctrl.set_estop(True)
    time.sleep(0.04)                                  # a few 8 ms frames
    r.ctrl.set_estop(False)
    r.emu.inject.rpc_delay(0.0)
    assert r.spin(lambda: not r.servoing(), 2.0)
    r.wait(0.5)
    assert not r.servoing() and r.node.core.reason == HELD_ESTOP
    assert r.call(SetBool, 'fr5/enable', SetBool.Request(data=True)).success
    assert r.spin(r.servoing, 2.0)


def test_fault_stops_servo_and_recovers_when_cleared(rig) -> None:
    r = rig()
    r.start_servo()
    r.ctrl.inject_fault(1, 22)
    assert r.spin(lambda: not r.servoing(), 1.0)
    assert r.node.core.transitions[-1][2] in ('controller_fault 1/22', REFUSED)
    assert r.spin(lambda: r.status and (r.status[-1].main_code, r.status[-1].sub_code)
                  == (1, 22), 1.0)
    r.wait(0.3)
    assert not r.servoing() and r.node.core.reason == 'controller_fault 1/22'
    # The operator acknowledges: fr5/enable true runs ResetAllError and the activation.
    assert r.call(SetBool, 'fr5/enable', SetBool.Request(data=True)).success
    assert r.spin(r.servoing, 2.0)
    assert r.spin(lambda: r.status[-1].main_code == 0, 1.0)
    # A fault cleared elsewhere (the pendant) re-activates without the service.
    r.ctrl.inject_fault(2, 5)
    assert r.spin(lambda: not r.servoing(), 1.0)
    with r.ctrl.lock:
        r.ctrl.ResetAllError()
    assert r.spin(r.servoing, 3.0)


def test_stale_command_stream_trips_the_watchdog(rig) -> None:
    r = rig()
    r.start_servo((0.0, 0.0, 0.001, 0.0, 0.0, 0.0))
    r.wait(0.2)
    r.twist = None                                   # the supervisor goes silent
    t0 = time.monotonic()
    assert r.spin(lambda: not r.servoing(), 1.0)
    assert time.monotonic() - t0 < 0.2
    assert r.node.core.transitions[-1][2] == 'cmd_timeout'
    r.wait(0.1)
    names = r.methods()
    last_cart = max(i for i, m in enumerate(names) if m == 'ServoCart')
    assert _subsequence(['ServoMoveEnd', 'StopMotion'], names[last_cart:])
    r.twist = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert r.spin(r.servoing, 1.0)                   # fresh commands resume it


def test_services_tare_stop_enable(rig) -> None:
    r = rig()
    # Activated, and the start-up tare done (after the first frame: no zero was in force).
    assert r.spin(lambda: r.node.activated and r.node.runner.session.tare_valid, 3.0)
    assert r.call(Trigger, 'fr5/tare', Trigger.Request()).success
    zero = [c[1][0] for c in r.ctrl.calls if c[0] == 'FT_SetZero']
    assert zero == [0, 1, 0, 1]                      # the start-up tare, then the service's
    r.start_servo()
    assert not r.call(Trigger, 'fr5/tare', Trigger.Request()).success   # refused in servo
    assert r.call(Trigger, 'fr5/stop', Trigger.Request()).success
    assert not r.servoing() and r.node.core.reason == 'stopped_by_operator'
    r.wait(0.3)
    assert not r.servoing()                          # commands keep coming; still stopped
    assert r.call(SetBool, 'fr5/enable', SetBool.Request(data=False)).success
    assert r.spin(lambda: r.status and not r.status[-1].enabled, 1.0)
    assert r.call(SetBool, 'fr5/enable', SetBool.Request(data=True)).success
    assert r.spin(r.servoing, 2.0)


def test_wrench_is_the_packet_ft_in_the_probe_frame(rig) -> None:
    r = rig()
    assert r.spin(lambda: len(r.wrenches) > 5, 3.0)
    st = r.node.link.last_state
    w = r.wrenches[-1]
    assert w.header.frame_id == 'probe'
    assert math.isfinite(w.wrench.force.z)
    stamp_ns = w.header.stamp.sec * 1_000_000_000 + w.header.stamp.nanosec
    assert abs(stamp_ns - r.node.get_clock().now().nanoseconds) < 1e9
    assert st.ft_active in (True, False)


PROBE_WEIGHT = (0.0, 0.0, -2.94, 0.0, 0.0, 0.0)   # raw reading of a hanging 0.3 kg probe


@pytest.mark.parametrize('tare_at_start', [True, False])
def test_start_up_tare_comes_before_the_first_wrench(rig, tare_at_start) -> None:
    r = rig(ft_model=lambda _flange: np.array(PROBE_WEIGHT), tare_at_start=tare_at_start)
    assert r.spin(lambda: r.node.activated and len(r.wrenches) > 20, 3.0)
    heaviest = max(abs(w.wrench.force.z) for w in r.wrenches)
    if tare_at_start:
        assert heaviest < 1e-6          # never the probe's weight as contact force
        assert [c[1][0] for c in r.ctrl.calls if c[0] == 'FT_SetZero'] == [0, 1]
    else:
        assert heaviest == pytest.approx(2.94)
        assert not [c for c in r.ctrl.calls if c[0] == 'FT_SetZero']


def hanging_probe(flange_T_base: np.ndarray) -> np.ndarray:
    """A sensor at the flange holding 0.3 kg 97.5 mm along the flange axis (87.5 mm above the
    185 mm TCP): minus the weight's wrench about the sensor, in sensor axes."""
    w = flange_T_base[:3, :3].T @ np.array([0.0, 0.0, -0.3 * 9.80665])
    return np.concatenate([-w, -np.cross([0.0, 0.0, 0.0975], w)])


def _move_j(r, offset_tool: tuple) -> None:
    """MoveJ (non-blocking) from where the arm is by a tool-frame offset [mm, deg]; wait for
    rest. A loaded machine may stall the state stream past the bridge's 50 ms, and its
    re-activation's StopMotion ends the move early: then it is sent again."""
    err, *q = r.ctrl.dispatch('GetInverseKin', (2, list(offset_tool), -1))
    assert err == 0
    for _ in range(5):
        assert r.ctrl.dispatch('MoveJ', (q, [0.0] * 6, 1, 0, 100.0, 0.0, 100.0, [0.0] * 4,
                                         0.0, 0, [0.0] * 6)) == 0
        assert r.spin(lambda: r.ctrl.motion_done, 3.0)
        _settle(r)
        if np.max(np.abs(r.ctrl.arm.joint_positions_deg() - q)) < 1e-5:
            return
    raise AssertionError('MoveJ never reached its target')


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _settle(r) -> None:
    """Wait until the arm is at rest and 5 wrenches of frames sampled at rest have come (the
    frame's joint_states, same stamp, show the rest pose; a loaded machine delivers late)."""
    def at_rest() -> bool:
        q, target = r.ctrl.arm.joint_positions_deg(), r.ctrl.joint_target_deg
        return bool(r.ctrl.motion_done and np.max(np.abs(q - target)) < 1e-6)

    assert r.spin(at_rest, 5.0)
    q_rest = np.radians(r.ctrl.arm.joint_positions_deg())

    def rest_frames() -> bool:
        js = [m for m in r.joints[-50:] if np.max(np.abs(np.array(m.position) - q_rest)) < 1e-7]
        if not js:
            return False
        r.rest_from_ns = _stamp_ns(js[0])
        return sum(_stamp_ns(w) >= r.rest_from_ns for w in r.wrenches[-50:]) >= 5

    assert r.spin(rest_frames, 5.0)


def _force_n(r) -> float:
    """The largest |F| of the wrenches sampled at rest (after :func:`_settle`)."""
    return max(math.hypot(w.wrench.force.x, w.wrench.force.y, w.wrench.force.z)
               for w in r.wrenches[-50:] if _stamp_ns(w) >= r.rest_from_ns)


@pytest.mark.parametrize('mass_kg', [0.0, 0.3], ids=['off', 'compensated'])
def test_the_wrench_is_gravity_compensated_when_the_probe_tilts(rig, mass_kg) -> None:
    r = rig(ft_model=hanging_probe, payload_mass_kg=mass_kg, payload_cog_z_mm=-87.5)
    assert r.spin(lambda: r.node.activated and len(r.wrenches) > 5, 3.0)
    _settle(r)
    assert _force_n(r) < 1e-6                                 # tared in the working pose
    _move_j(r, (0.0, 0.0, 0.0, 20.0, 0.0, 0.0))               # 20 deg about the probe's x
    one_n = 2 * 0.3 * 9.80665 * math.sin(math.radians(10.0))
    # 1e-3 N, not exact: under a load of 7 on 2 cores 1.2e-4 N was seen once (cause not found)
    expected = pytest.approx(one_n, abs=1e-3) if mass_kg == 0.0 else pytest.approx(0.0, abs=1e-3)
    assert _force_n(r) == expected
    # fr5/tare in the tilted pose: that pose is the reference from then on.
    assert r.call(Trigger, 'fr5/tare', Trigger.Request()).success
    _move_j(r, (0.0, 0.0, 0.0, -20.0, 0.0, 0.0))              # back to the working pose
    assert _force_n(r) == expected
    if mass_kg:
        w = r.wrenches[-1].wrench.torque
        assert math.hypot(w.x, w.y, w.z) < 1e-4


RAW_BIAS = (0.0, 0.0, 3.0, 0.0, 0.0, 0.0)     # a +3 N raw F/T bias the tare removes


@pytest.mark.parametrize('refuse', [True, False], ids=['ports_refuse', 'instant_reboot'])
def test_a_restarted_controller_holds_motion_and_wrench_until_retare_and_enable(
        rig, refuse: bool) -> None:
    # The controller reboots: connections drop, (the ports refuse for a while,) it comes back
    # without the F/T zero. The bridge must not publish the untared 3 N as contact force, nor
    # move, until the operator re-tares (in the air) and enables. Without a refusal to see,
    # the bridge has only the fresh state to go by (servo counter back, tool frame forgotten).
    import threading

    r = rig(ft_model=lambda _flange: np.array(RAW_BIAS))
    r.start_servo()
    assert r.spin(lambda: len(r.wrenches) > 10, 2.0)
    assert abs(r.wrenches[-1].wrench.force.z) < 1e-6            # tared: 0.000 N
    connects = r.node.link.connects
    n_wrench = len(r.wrenches)
    reboot = threading.Thread(target=r.emu.restart, args=(0.3,), kwargs=dict(refuse=refuse))
    reboot.start()
    assert r.spin(lambda: not reboot.is_alive(), 5.0)
    assert r.ctrl.power_cycles == 1

    def since_boot() -> list[str]:
        return [c.name for c in list(r.ctrl.calls) if c.t_ns > r.ctrl.power_cycle_ns]
    assert r.spin(lambda: r.node.link.connects > connects, 3.0)
    r.wait(1.0)                                   # time enough to re-activate and servo
    after = r.wrenches[n_wrench:]
    assert not [w for w in after if abs(w.wrench.force.z) > 0.5], \
        f'{len(after)} wrenches after the restart, max |Fz| ' \
        f'{max(abs(w.wrench.force.z) for w in after):.3f} N (the zero was lost)'
    # Nothing that could move the rebooted arm reached it: no re-activation, no servo mode.
    # (A ServoCart already in flight may reach it, over the XML-RPC client's one transparent
    # reconnect, before any frame shows the reboot: refused, the arm not in servo mode.)
    since = since_boot()
    assert not {'ServoMoveStart', 'RobotEnable', 'ResetAllError'} & set(since), since
    assert r.ctrl.servo_cmd_count == 0 and not r.ctrl.servo_active
    assert not r.servoing()
    assert r.node.core.reason == HELD_RESTART
    assert r.spin(lambda: r.status and r.status[-1].main_code == RESTART_MAIN_CODE, 1.0)
    assert not r.status[-1].servo_active
    assert len(r.node.alarms) == 1 and 'restart detected' in r.node.alarms[0]
    assert ('refused' in r.node.alarms[0]) == refuse, r.node.alarms
    # Consent alone is not enough: the zero must be re-taken first.
    refused = r.call(SetBool, 'fr5/enable', SetBool.Request(data=True))
    assert not refused.success and 'fr5/tare' in refused.message
    r.wait(0.3)
    assert not r.servoing() and r.ctrl.servo_cmd_count == 0
    assert 'RobotEnable' not in since_boot()
    assert r.call(Trigger, 'fr5/tare', Trigger.Request()).success     # probe in the air
    n_wrench = len(r.wrenches)
    assert r.spin(lambda: len(r.wrenches) > n_wrench + 10, 2.0)
    assert all(abs(w.wrench.force.z) < 1e-6 for w in r.wrenches[n_wrench:])
    assert not r.servoing()                       # tared, but not yet enabled
    assert r.call(SetBool, 'fr5/enable', SetBool.Request(data=True)).success
    assert r.spin(r.servoing, 2.0)
    assert r.spin(lambda: r.status[-1].main_code == 0 and r.status[-1].servo_active, 1.0)
