"""The driver node in-process against the board emulator on a real pty (pyserial): both topics
on one clock, status, unplug -> disconnected -> replug -> reconnected, faults counted, and bad
configuration refused naming the parameter (in-process and as a process: exit 2)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image, Imu

from rus_common import qos
from rus_common.params import ConfigError
from sonologger_driver.board_emulator import BoardEmulator, EmulatorConfig, Faults
from sonologger_driver.node import SonologgerDriverNode

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'sonologger_driver.yaml'
FAST = [Parameter('reconnect_min_s', value=0.05), Parameter('reconnect_max_s', value=0.2),
        Parameter('status_rate_hz', value=10.0)]


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec


def _imu_status(arr: DiagnosticArray) -> dict[str, str]:
    (s,) = [s for s in arr.status if s.name.endswith('imu')]
    return {kv.key: kv.value for kv in s.values} | {'_level': s.level, '_message': s.message}


@pytest.fixture
def board():
    emu = BoardEmulator(EmulatorConfig(seed=2))
    emu.start()
    yield emu
    emu.stop()


def _subscribe(probe):
    got = {'imu': [], 'image': [], 'status': []}
    probe.create_subscription(Imu, 'sonologger/imu', got['imu'].append, qos.sensor())
    probe.create_subscription(Image, 'us/image_raw', got['image'].append, qos.sensor())
    probe.create_subscription(DiagnosticArray, 'sonologger/status', got['status'].append,
                              qos.state_stream())
    return got


def test_shipped_config_file_loads(rclpy_context) -> None:
    node = SonologgerDriverNode(cli_args=['--ros-args', '--params-file', str(CONFIG), '-p',
                                          'device:=/nonexistent/ttySONO'])
    try:
        assert node.params.imu_rate_hz == 200.0 and node.params.transport == 'serial'
        assert node.source is None
    finally:
        node.destroy_node()


@pytest.mark.parametrize(('name', 'value'), [
    ('transport', 'usb'), ('frame_source', 'gige'), ('layout', 'cartesian'),
    ('baudrate', 9600), ('emulator_profile', 'shake'), ('devcie', '/dev/ttyUSB0'),
    ('reconnect_max_s', 0.02)])
def test_bad_start_up_values_name_the_parameter(rclpy_context, name: str, value) -> None:
    with pytest.raises(ConfigError, match=f"'{name}'"):
        SonologgerDriverNode(parameter_overrides=[Parameter(name, value=value)])


@pytest.mark.parametrize(('overrides', 'name'), [
    ({'frame_source': 'video_file'}, 'frame_source_uri'),
    ({'frame_source': 'image_folder', 'layout': 'cartesian'}, 'layout')])
def test_bad_combinations_name_the_parameter(rclpy_context, overrides, name: str) -> None:
    with pytest.raises(ConfigError, match=f"'{name}'"):
        SonologgerDriverNode(parameter_overrides=[Parameter(k, value=v)
                                                  for k, v in overrides.items()])


def test_bad_parameter_exits_2_naming_it() -> None:
    exe = Path(sys.executable).parent / 'sonologger_driver'
    cmd = [str(exe)] if exe.exists() else [sys.executable, '-c',
                                          'from sonologger_driver.node import main; main()']
    proc = subprocess.run([*cmd, '--ros-args', '-p', 'frame_source:=gige'], capture_output=True,
                          text=True, timeout=30)
    assert proc.returncode == 2
    assert "parameter 'frame_source'" in proc.stderr + proc.stdout


def test_streams_survive_unplug_and_replug(board, in_process, spin, tmp_path) -> None:
    rng = np.random.default_rng(0)
    for k in range(3):                    # polar frames as a probe gives them: 512 x 128
        cv2.imwrite(str(tmp_path / f'{k:03d}.png'), rng.integers(0, 256, (512, 128), np.uint8))
    node, probe, ex = in_process(lambda: SonologgerDriverNode(parameter_overrides=[
        Parameter('device', value=board.link_path),
        Parameter('frame_source', value='image_folder'),
        Parameter('frame_source_uri', value=str(tmp_path)),
        Parameter('frame_rate_hz', value=20.0), *FAST]))
    got = _subscribe(probe)
    assert spin(ex, lambda: len(got['imu']) >= 20 and len(got['image']) >= 2, 10.0)
    assert node.link.state == 'connected'

    imu = got['imu'][-1]
    assert imu.header.frame_id == 'sonologger_imu'
    q = imu.orientation
    assert math.isclose(math.sqrt(q.w ** 2 + q.x ** 2 + q.y ** 2 + q.z ** 2), 1.0, abs_tol=1e-6)
    acc = imu.linear_acceleration
    assert math.isclose(math.sqrt(acc.x ** 2 + acc.y ** 2 + acc.z ** 2), 9.81, abs_tol=0.3)
    assert imu.orientation_covariance[8] == pytest.approx(math.pi ** 2)
    assert imu.angular_velocity_covariance[0] == pytest.approx(0.0025 ** 2)
    stamps = [_stamp_ns(m) for m in got['imu']]
    assert stamps == sorted(stamps)
    img = got['image'][-1]
    assert (img.encoding, img.height, img.width, img.header.frame_id) == ('mono8', 512, 128,
                                                                          'probe')
    # One clock: the newest IMU sample and frame were both stamped within the last second.
    now = node.get_clock().now().nanoseconds
    assert 0 <= now - stamps[-1] < 10 ** 9 and 0 <= now - _stamp_ns(img) < 10 ** 9
    assert spin(ex, lambda: got['status'] and _imu_status(got['status'][-1])['state']
                == 'connected', 5.0)

    board.unplug()
    assert spin(ex, lambda: got['status'] and _imu_status(got['status'][-1])['state']
                == 'disconnected', 5.0)
    down = _imu_status(got['status'][-1])
    assert down['_level'] == DiagnosticStatus.ERROR
    assert json.loads(down['disconnects']) == 1 and down['last_error']
    assert node.pipeline.fusion.updates == 0            # fusion reset with the session
    n_before = len(got['imu'])
    spin(ex, lambda: False, 0.5)                         # back-off attempts fail while unplugged
    assert node.link.open_failures >= 1

    board.replug()
    assert spin(ex, lambda: node.link.state == 'reconnected' and len(got['imu']) > n_before + 20,
                10.0)
    assert spin(ex, lambda: _imu_status(got['status'][-1])['state'] == 'reconnected', 5.0)
    up = _imu_status(got['status'][-1])
    assert json.loads(up['reconnects']) == 1 and up['_level'] == DiagnosticStatus.OK
    assert any(e.startswith('imu disconnected') for e in node.events)
    assert any(e.startswith('imu reconnected') for e in node.events)
    assert node.frames_published >= 2


def test_wire_faults_are_counted_and_streaming_goes_on(in_process, spin) -> None:
    node, probe, ex = in_process(lambda: SonologgerDriverNode(parameter_overrides=[
        Parameter('transport', value='pty_emulator'), Parameter('emulator_profile', value='spin'),
        *FAST]))
    got = _subscribe(probe)
    assert spin(ex, lambda: len(got['imu']) >= 5, 10.0)
    node.transport.emulator.faults = Faults(corrupt=0.1, truncate=0.05, garbage=0.1,
                                            shuffle=0.05, duplicate=0.05, drop=0.05)
    n = len(got['imu'])

    def counted() -> bool:
        if not got['status']:
            return False
        s = _imu_status(got['status'][-1])
        return (int(s['crc_errors']) > 0 and int(s['resyncs']) > 0 and int(s['seq_gaps']) > 0
                and int(s['duplicates']) > 0)
    assert spin(ex, counted, 15.0)
    assert len(got['imu']) > n + 20
    assert node.link.state == 'connected' and node.link.disconnects == 0
    w = got['imu'][-1].angular_velocity
    assert w.z == pytest.approx(math.radians(30.0), abs=0.03)


def test_an_internal_error_is_contained_and_the_session_restarts(in_process, spin) -> None:
    node, probe, ex = in_process(lambda: SonologgerDriverNode(parameter_overrides=[
        Parameter('transport', value='pty_emulator'), *FAST]))
    got = _subscribe(probe)
    assert spin(ex, lambda: len(got['imu']) >= 5, 10.0)
    feed = node.pipeline.feed
    calls = []

    def broken(data, t_ns):
        calls.append(t_ns)
        if len(calls) == 1:
            raise RuntimeError('boom')
        return feed(data, t_ns)
    node.pipeline.feed = broken
    n = len(got['imu'])
    assert spin(ex, lambda: node.link.state == 'reconnected' and len(got['imu']) > n + 10, 10.0)
    assert node.internal_errors == 1 and node.link.disconnects == 1
