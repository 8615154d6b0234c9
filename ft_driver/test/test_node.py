"""The driver node in-process on the PX6D emulator over a real pty (pyserial): ft/wrench tared,
in the probe frame, pressing +z, at the sensor's rate; unplug -> reported, stale, nothing
published -> replug -> held until ft/tare (or re-tared by itself) -> streaming; wire faults
counted and dropped; bad configuration refused naming the parameter."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from ft_driver.node import HELD, FtDriverNode
from ft_driver.sensor_emulator import Faults
from rus_common import qos
from rus_common.params import ConfigError

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'ft_driver.yaml'
# data_timeout_s 0.5: the emulator shares this process (and the GIL) with the node and the
# probe; on two busy cores a 0.1 s gap can be scheduling, not a lost sensor.
EMULATED = [Parameter('transport', value='pty_emulator'),
            Parameter('reconnect_min_s', value=0.05), Parameter('reconnect_max_s', value=0.2),
            Parameter('status_rate_hz', value=10.0), Parameter('data_timeout_s', value=0.5)]


def _status(arr: DiagnosticArray) -> dict:
    (s,) = arr.status
    return {kv.key: kv.value for kv in s.values} | {'_level': s.level, '_message': s.message}


def _subscribe(probe) -> dict:
    got = {'wrench': [], 'status': []}
    probe.create_subscription(WrenchStamped, 'ft/wrench', got['wrench'].append, qos.sensor())
    probe.create_subscription(DiagnosticArray, 'ft/status', got['status'].append,
                              qos.state_stream())
    return got


def _state(got) -> str | None:
    return _status(got['status'][-1])['state'] if got['status'] else None


def _tare(probe, ex, spin) -> Trigger.Response:
    client = probe.create_client(Trigger, 'ft/tare')
    assert spin(ex, client.service_is_ready, 5.0)
    future = client.call_async(Trigger.Request())
    assert spin(ex, future.done, 5.0)
    return future.result()


def test_shipped_config_file_loads(rclpy_context) -> None:
    node = FtDriverNode(cli_args=['--ros-args', '--params-file', str(CONFIG), '-p',
                                  'device:=/nonexistent/ttyPX6D'])
    try:
        assert node.params.rate_hz == 1000.0 and node.params.transport == 'serial'
        assert str(node.axes) == 'x,y,z'
    finally:
        node.destroy_node()


@pytest.mark.parametrize(('name', 'value'), [
    ('transport', 'usb'), ('axes', 'x,y,-z'), ('baudrate', 9600), ('axez', 'x,y,z'),
    ('data_timeout_s', 0.001), ('reconnect_max_s', 0.02)])
def test_bad_start_up_values_name_the_parameter(rclpy_context, name: str, value) -> None:
    with pytest.raises(ConfigError, match=f"'{name}'"):
        FtDriverNode(parameter_overrides=[Parameter(name, value=value)])


def test_bad_parameter_exits_2_naming_it() -> None:
    exe = Path(sys.executable).parent / 'ft_driver'
    cmd = [str(exe)] if exe.exists() else [sys.executable, '-c',
                                          'from ft_driver.node import main; main()']
    proc = subprocess.run([*cmd, '--ros-args', '-p', 'axes:=x,z'], capture_output=True,
                          text=True, timeout=30)
    assert proc.returncode == 2
    assert "parameter 'axes'" in proc.stderr + proc.stdout


@pytest.mark.parametrize('mount', ['x,y,z', '-y,x,z'])
def test_tared_wrench_in_the_probe_frame_pressing_plus_z_at_the_sensor_rate(
        in_process, spin, mount: str) -> None:
    node, probe, ex = in_process(lambda: FtDriverNode(parameter_overrides=[
        *EMULATED, Parameter('emulator_mount', value=mount), Parameter('axes', value=mount)]))
    got = _subscribe(probe)
    assert spin(ex, lambda: len(got['wrench']) >= 50, 10.0)
    assert any(e.startswith('tared (sensor acked') for e in node.events)
    # Nothing before the tare: the 2.94 N probe weight on the sensor never reached ft/wrench.
    assert all(abs(m.wrench.force.z) < 0.3 for m in got['wrench'])
    assert {m.header.frame_id for m in got['wrench']} == {'probe'}
    emu = node.transport.emulator
    emu.load = (0.0, 0.0, 5.0, 0.0, 0.0, 0.0)         # the probe presses with 5 N
    n = len(got['wrench'])
    assert spin(ex, lambda: len(got['wrench']) > n + 50, 5.0)
    f = got['wrench'][-1].wrench.force
    assert f.z == pytest.approx(5.0, abs=0.15) and abs(f.x) < 0.15 and abs(f.y) < 0.15
    emu.load = (1.0, -2.0, 0.0, 0.0, 0.0, 0.0)
    n = len(got['wrench'])
    assert spin(ex, lambda: len(got['wrench']) > n + 50, 5.0)
    f = got['wrench'][-1].wrench.force
    assert (f.x, f.y, f.z) == pytest.approx((1.0, -2.0, 0.0), abs=0.15)
    # The rate: published from the reader thread at the sensor's rate (loose bound, 2 busy
    # cores). The in-process probe's single-threaded executor may drop some (best effort), the
    # more the busier the machine (a CI run beside a full-load job got 138 of ~1000 a second):
    # it must go on receiving, without a rate of its own.
    t0, p0, r0 = time.monotonic(), node.published, len(got['wrench'])
    spin(ex, lambda: False, 2.0)
    dt = time.monotonic() - t0
    assert (node.published - p0) / dt > 500.0
    assert spin(ex, lambda: len(got['wrench']) - r0 > 400, 5.0), len(got['wrench']) - r0
    stamps = [m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec for m in got['wrench']]
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
    now = node.get_clock().now().nanoseconds
    assert 0 <= now - stamps[-1] < 10 ** 9
    assert spin(ex, lambda: _state(got) == 'connected', 5.0)
    s = _status(got['status'][-1])
    assert s['_level'] == DiagnosticStatus.OK and json.loads(s['tare_valid'])
    assert float(s['rate_hz']) > 500.0


def test_unplug_is_reported_and_stale_replug_holds_until_tared_in_the_air(in_process,
                                                                        spin) -> None:
    node, probe, ex = in_process(lambda: FtDriverNode(parameter_overrides=EMULATED))
    got = _subscribe(probe)
    assert spin(ex, lambda: len(got['wrench']) >= 50 and _state(got) == 'connected', 10.0)
    emu = node.transport.emulator

    emu.unplug()
    assert spin(ex, lambda: _state(got) == 'disconnected', 5.0)
    down = _status(got['status'][-1])
    assert down['_level'] == DiagnosticStatus.ERROR and down['last_error']
    assert json.loads(down['disconnects']) == 1 and not json.loads(down['tare_valid'])
    published = node.published
    spin(ex, lambda: False, 0.1)                       # what was in flight before the loss
    n = len(got['wrench'])
    spin(ex, lambda: False, 0.5)                       # back-off attempts fail while unplugged
    assert node.published == published and len(got['wrench']) == n
    assert node.link.open_failures >= 1
    assert float(_status(got['status'][-1])['stale_s']) > 0.4
    refused = _tare(probe, ex, spin)
    assert not refused.success and 'no sensor data' in refused.message

    emu.replug()                                       # powered up: no zero, not streaming
    assert spin(ex, lambda: _state(got) == HELD, 10.0)
    held = _status(got['status'][-1])
    assert held['_level'] == DiagnosticStatus.WARN and node.link.state == 'reconnected'
    spin(ex, lambda: False, 0.3)
    assert node.published == published and len(got['wrench']) == n   # no untared weight
    assert emu.streaming and emu.model.tares == 0

    emu.load = (0.0,) * 6                              # the probe in the air
    result = _tare(probe, ex, spin)
    assert result.success and result.message.startswith('tared'), result.message
    assert emu.model.tares == 1
    assert spin(ex, lambda: len(got['wrench']) > n + 50 and _state(got) == 'reconnected', 5.0)
    assert all(abs(m.wrench.force.z) < 0.3 for m in got['wrench'][n:])
    assert any(e.startswith('disconnected') for e in node.events)
    assert any(e.startswith('reconnected') for e in node.events)


def test_retare_on_reconnect_resumes_by_itself(in_process, spin) -> None:
    node, probe, ex = in_process(lambda: FtDriverNode(parameter_overrides=[
        *EMULATED, Parameter('retare_on_reconnect', value=True)]))
    got = _subscribe(probe)
    assert spin(ex, lambda: len(got['wrench']) >= 20, 10.0)
    emu = node.transport.emulator
    emu.unplug()
    assert spin(ex, lambda: node.link.state == 'disconnected', 5.0)
    n = len(got['wrench'])
    emu.replug()
    assert spin(ex, lambda: len(got['wrench']) > n + 50, 10.0)
    assert node.tare.done >= 2 and emu.model.tares >= 1
    assert all(abs(m.wrench.force.z) < 0.3 for m in got['wrench'])


def test_a_stalled_sensor_is_a_lost_link_that_resumes_with_its_zero(in_process, spin) -> None:
    """The stream stops with the device node open throughout (a hung sensor, a stalled
    simulator): the link is lost and reported, and the same device streaming again keeps the
    zero it had (nothing to tare; no re-tare either)."""
    node, probe, ex = in_process(lambda: FtDriverNode(parameter_overrides=EMULATED))
    got = _subscribe(probe)
    assert spin(ex, lambda: len(got['wrench']) >= 20, 10.0)
    emu = node.transport.emulator
    emu.load = (0.0, 0.0, 2.0, 0.0, 0.0, 0.0)          # 2 N on the probe: the zero is the air's
    assert spin(ex, lambda: abs(got['wrench'][-1].wrench.force.z - 2.0) < 0.3, 5.0)
    emu.stall(1.5)
    assert spin(ex, lambda: node.link.disconnects >= 1, 5.0)
    assert 'no valid wrench' in node.link.last_error
    assert spin(ex, lambda: _state(got) == 'disconnected', 2.0)
    n = len(got['wrench'])
    assert spin(ex, lambda: len(got['wrench']) > n + 50, 10.0)
    assert node.link.state == 'reconnected' and not node.held
    assert node.tare.done == 1 and emu.model.tares == 1  # the start's tare, still in force
    assert all(abs(m.wrench.force.z - 2.0) < 0.3 for m in got['wrench'][n:])


def test_another_device_node_at_the_reopen_holds_until_tared(in_process, spin) -> None:
    """After a stall the driver re-opens the port; a different device node behind the path
    (re-enumerated between the close and the open: powered up, no zero) holds ft/wrench."""
    node, probe, ex = in_process(lambda: FtDriverNode(parameter_overrides=EMULATED))
    got = _subscribe(probe)
    assert spin(ex, lambda: len(got['wrench']) >= 20, 10.0)
    first = node.transport.identity()
    assert first is not None and node._device == first
    node.transport.identity = lambda: ('another', 'device', 'node')
    node.transport.emulator.stall(1.0)
    assert spin(ex, lambda: _state(got) == HELD, 10.0)
    n = node.published
    spin(ex, lambda: False, 0.3)
    assert node.published == n and not node.tare.valid


def test_wire_faults_are_counted_and_dropped_and_streaming_goes_on(in_process, spin) -> None:
    node, probe, ex = in_process(lambda: FtDriverNode(parameter_overrides=EMULATED))
    got = _subscribe(probe)
    assert spin(ex, lambda: len(got['wrench']) >= 20, 10.0)
    node.transport.emulator.faults = Faults(corrupt=0.05, garbage=0.02)
    n = len(got['wrench'])

    def counted() -> bool:
        if not got['status']:
            return False
        s = _status(got['status'][-1])
        return int(s['crc_errors']) + int(s['bad_length']) + int(s['unknown_command']) \
            + int(s['bad_device']) > 10 and int(s['discarded_bytes']) > 300
    assert spin(ex, counted, 10.0)
    # Streaming goes on through the faults (received, not a rate: the probe's share of a busy
    # machine decides how many arrive by the time the counts are in).
    assert spin(ex, lambda: len(got['wrench']) > n + 200, 10.0), len(got['wrench']) - n
    assert node.link.state == 'connected' and node.link.disconnects == 0
    # No corrupted value got through: the emulated probe is in the air.
    assert all(math.isfinite(m.wrench.force.z) and abs(m.wrench.force.z) < 0.3
               and abs(m.wrench.torque.z) < 0.05 for m in got['wrench'])


def test_the_probes_weight_is_removed_at_the_pose_on_fr5_tcp_pose(in_process, spin) -> None:
    """Gravity compensation (payload_mass_kg > 0): nothing is published before a pose; the tare
    takes the orientation it completed in; tilted afterwards, the weight's change of share
    (rus_common.payload, the bridge's code) comes off the force."""
    from geometry_msgs.msg import PoseStamped

    from fr5_bridge.convert import rpy_deg_to_quaternion
    from rus_common.payload import GravityCompensator, Payload, rotation_from_rpy_deg
    payload = Payload.from_params(0.3, (0.0, 0.0, -87.5))
    node, probe, ex = in_process(lambda: FtDriverNode(parameter_overrides=[
        *EMULATED, Parameter('payload_mass_kg', value=0.3),
        Parameter('payload_cog_z_mm', value=-87.5)]))
    got = _subscribe(probe)
    pose_pub = probe.create_publisher(PoseStamped, 'fr5/tcp_pose', qos.sensor())

    def pose(rx: float, ry: float) -> PoseStamped:
        msg = PoseStamped()
        q = msg.pose.orientation
        q.x, q.y, q.z, q.w = rpy_deg_to_quaternion(rx, ry, 90.0)
        return msg
    # The pose at 125 Hz, as the bridge publishes it (published from the spin condition, every
    # pose would wake the executor at once: a busy loop that starved the emulator's thread).
    current: list[PoseStamped] = []
    probe.create_timer(0.008, lambda: current and pose_pub.publish(current[0]))
    # Streaming and tared, but no pose yet: nothing published.
    assert spin(ex, lambda: node.tare.valid, 10.0)
    spin(ex, lambda: False, 0.3)
    assert not got['wrench'] and node.held_for_pose > 0
    current.append(pose(180.0, 0.0))
    assert spin(ex, lambda: len(got['wrench']) > 50, 5.0)
    f = got['wrench'][-1].wrench.force
    assert abs(f.x) < 0.15 and abs(f.y) < 0.15 and abs(f.z) < 0.15      # the tare pose
    # Tilted 20 deg: the emulated reading does not change, so what is published is exactly
    # minus the correction the compensator computes for that tilt.
    comp = GravityCompensator(payload)
    comp.set_tare(rotation_from_rpy_deg(180.0, 0.0, 90.0))
    want = [-c for c in comp.correction(rotation_from_rpy_deg(160.0, 0.0, 90.0))[:3]]
    assert math.hypot(*want) > 0.5
    current[0] = pose(160.0, 0.0)
    spin(ex, lambda: False, 0.1)
    n = len(got['wrench'])
    assert spin(ex, lambda: len(got['wrench']) > n + 100, 5.0)
    f = got['wrench'][-1].wrench.force
    assert (f.x, f.y, f.z) == pytest.approx(tuple(want), abs=0.15)
