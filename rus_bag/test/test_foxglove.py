"""Foxglove opens these bags: a recorded bag decoded by Foxglove's own libraries under node
(@mcap/core's indexed reader, @foxglove/rosmsg parse(text, {ros2: true}) on each schema,
@foxglove/rosmsg2-serialization's MessageReader on each message), with
test_tools/js/decode_mcap.mjs. Every message must decode, with the values written.

Needs node (>= 20) and test_tools/js/node_modules, which scripts/setup installs (npm ci)."""

from __future__ import annotations

import json
import math
import re
import shutil
import struct
import subprocess
from pathlib import Path

import pytest
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import Image, Imu

from rus_bag.writer import BagWriter
from rus_interfaces.msg import RobotStatus, SafetyState

ROOT = Path(__file__).resolve().parents[2]
JS = ROOT / 'test_tools' / 'js'
SCRIPT = JS / 'decode_mcap.mjs'
PACKAGES = ('@foxglove/rosmsg', '@foxglove/rosmsg2-serialization', '@mcap/core',
            '@foxglove/wasm-zstd', '@foxglove/wasm-lz4')
T0 = 1_700_000_000_000_000_000
SETUP_HINT = 'run scripts/setup (it runs npm ci in test_tools/js)'


def node() -> str:
    """The node executable, with test_tools/js/node_modules installed as package-lock.json
    pins it; the test fails (no skip) otherwise."""
    exe = shutil.which('node')
    if exe is None:
        pytest.fail(f'node is not on PATH: install Node.js >= 20 with npm, then {SETUP_HINT}')
    lock = json.loads((JS / 'package-lock.json').read_text())['packages']
    for pkg in PACKAGES:
        installed = JS / 'node_modules' / pkg / 'package.json'
        if not installed.is_file():
            pytest.fail(f'{installed.parent} is missing: {SETUP_HINT}')
        version = json.loads(installed.read_text())['version']
        if version != lock[f'node_modules/{pkg}']['version']:
            pytest.fail(f'{pkg} {version} is installed, package-lock.json pins '
                        f'{lock[f"node_modules/{pkg}"]["version"]}: {SETUP_HINT}')
    return exe


def decode_with_foxglove(mcap: Path) -> dict:
    proc = subprocess.run([node(), str(SCRIPT), str(mcap), '--samples', '1000'],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def _base(field_type: str) -> str:
    """'sequence<float, 5>' / 'float[9]' / 'float' -> 'float' (rclpy's type spellings)."""
    m = re.fullmatch(r'sequence<([^,>]+)(?:, \d+)?>', field_type)
    return (m.group(1) if m else field_type).split('[', 1)[0]


def _scalar(value, base: str):
    if isinstance(value, float):
        if base == 'float':                                 # float32 on the wire
            value = struct.unpack('<f', struct.pack('<f', value))[0]
        return value if math.isfinite(value) else {'$float': repr(value).replace('nan', 'NaN')
                                                   .replace('inf', 'Infinity')}
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 2 ** 53 - 1:
        return str(value)                                   # decode_mcap.mjs: BigInt as string
    return value


def as_foxglove(value, field_type: str = ''):
    """An rclpy message as decode_mcap.mjs prints Foxglove's decoded object."""
    if hasattr(value, 'get_fields_and_field_types'):
        return {name: as_foxglove(getattr(value, name), typ)
                for name, typ in value.get_fields_and_field_types().items()}
    base = _base(field_type)
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, str) or not hasattr(value, '__len__'):
        return _scalar(value, base)
    return [as_foxglove(v, base) for v in (value.tolist() if hasattr(value, 'tolist') else value)]


def recorded(samples) -> list[tuple[str, object]]:
    """Every stack type once (conftest's samples) and several of the nested-message types
    Foxglove once failed on, with values in every field."""
    out = list(samples)
    for k in range(4):
        wrench = WrenchStamped()
        wrench.header.frame_id = f'ft_sensor_{k}'
        wrench.header.stamp.sec, wrench.header.stamp.nanosec = 1_700_000_000 + k, 250_000_001 * k
        f, t = wrench.wrench.force, wrench.wrench.torque
        f.x, f.y, f.z = 0.5 * k, -1.25 * k, 3.0 + k / 8
        t.x, t.y, t.z = -0.01 * k, 0.02, 1e-9 * k
        imu = Imu()
        imu.header.frame_id = 'probe'
        imu.header.stamp.sec = k
        imu.orientation.x, imu.orientation.w = 0.1 * k, math.sqrt(1 - (0.1 * k) ** 2)
        imu.angular_velocity.y = -0.3 * k
        imu.linear_acceleration.z = 9.81 + k / 100
        imu.orientation_covariance[0] = -1.0 if k == 0 else 0.0
        imu.linear_acceleration_covariance[8] = 0.5 * k
        image = Image(height=3, width=4, encoding='rgb8', is_bigendian=0, step=12,
                      data=bytes((37 * k + i) % 256 for i in range(36)))
        image.header.frame_id = 'us_probe'
        image.header.stamp.nanosec = 999_999_999 - k
        safety = SafetyState(level=k % 4,
                             reason=['', 'force_warn', 'force_retreat', 'waiting_for_wrench'][k],
                             force_norm_n=math.nan if k == 3 else 1.5 * k, warn_force_n=4.5,
                             retreat_force_n=5.0, wrench_fresh=k != 3, dimc_fresh=k % 2 == 0,
                             admittance_fresh=True, retreat_count=k,
                             dropped_messages=2 ** 32 - 1 - k)
        safety.header.frame_id = 'probe'
        safety.header.stamp.sec = 100 + k
        out += [('/ft/wrench', wrench), ('/sonologger/imu', imu), ('/us/image_raw', image),
                ('/safety/state', safety)]
    out.append(('/fr5/status', RobotStatus(connected=True, mode=2, main_code=-3, sub_code=7,
                                           link_age_s=0.004, bad_frames=2 ** 60 + 1)))
    return out


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])   # zstd: the recorder default
def test_foxglove_decodes_every_message_of_a_recorded_bag(tmp_path, samples,
                                                          compression) -> None:
    messages = recorded(samples)
    bag = tmp_path / 'session'
    with BagWriter(bag, chunk_duration_ns=3000, compression=compression) as w:
        for k, (topic, msg) in enumerate(messages):
            w.write(topic, msg, T0 + k * 1000)
    out = decode_with_foxglove(bag / 'session_0.mcap')

    expected: dict[str, list] = {}
    types: dict[str, str] = {}
    for topic, msg in messages:
        topic = topic if topic.startswith('/') else '/' + topic
        expected.setdefault(topic, []).append(as_foxglove(msg))
        types[topic] = f'{type(msg).__module__.split(".")[0]}/msg/{type(msg).__name__}'
    assert out['profile'] == 'ros2'
    assert out['compressions'] == ['' if compression == 'none' else compression]
    assert out['chunks'] > 1
    assert out['message_count'] == out['statistics_message_count'] == len(messages)
    assert sorted(out['topics']) == sorted(expected)
    failures = {topic: (t['failed'], t['schema_error'] or t['first_error'])
                for topic, t in out['topics'].items() if t['failed'] or t['schema_error']}
    assert failures == {}, f'Foxglove failed to decode: {failures}'
    for topic, t in out['topics'].items():
        assert (t['schema'], t['schema_encoding'], t['message_encoding']) == (
            types[topic], 'ros2msg', 'cdr'), topic
        assert t['count'] == t['decoded'] == len(expected[topic]), topic
        # CDR ignores trailing bytes; any here means Foxglove read the payload with a schema that
        # does not match what rclpy serialized (or rclpy's stray bytes after an empty float64
        # sequence, see the README).
        assert t['trailing_bytes'] == 0, topic
        assert t['samples'] == expected[topic], topic
