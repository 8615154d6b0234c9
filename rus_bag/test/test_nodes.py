"""The recorder and player: cores (timing, topic selection), nodes in-process, bad parameters."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy
from std_msgs.msg import String

from rus_bag.params import SONOLOGGER_SESSION_TOPICS, parse_remaps, split_list
from rus_bag.playback import Due, clock_period_ns, schedule
from rus_bag.player_node import BagPlayerNode
from rus_bag.reader import BagMessage, BagReader
from rus_bag.recorder_node import BagRecorderNode, default_output
from rus_bag.recording import TopicSelector
from rus_bag.writer import BagWriter
from rus_common import qos
from rus_common.params import ConfigError
from rus_interfaces.msg import SafetyState

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def msg(t: int, topic: str = '/a') -> BagMessage:
    return BagMessage(topic, 'std_msgs/msg/String', t, t, b'')


# --- cores ------------------------------------------------------------------------------------

def test_schedule_keeps_recorded_timing_scaled_by_rate() -> None:
    times = [1000, 1500, 4000]
    original = list(schedule([msg(t) for t in times], start_ns=1000, rate=1.0))
    assert [d.wall_offset_ns for d in original] == [0, 500, 3000]
    faster = list(schedule([msg(t) for t in times], start_ns=1000, rate=2.0))
    assert [d.wall_offset_ns for d in faster] == [0, 250, 1500]
    flat_out = list(schedule([msg(t) for t in times], start_ns=1000, rate=0.0))
    assert [d.wall_offset_ns for d in flat_out] == [None, None, None]
    late_start = list(schedule([msg(t) for t in times], start_ns=2000, rate=1.0))
    assert [d.wall_offset_ns for d in late_start] == [0, 0, 2000]


def test_clock_ticks_interleave_at_the_clock_rate() -> None:
    out = list(schedule([msg(0), msg(25_000_000)], start_ns=0, rate=1.0, clock_rate_hz=100.0))
    assert out == [Due(0, 0, None), Due(0, 0, msg(0)), Due(10_000_000, 10_000_000, None),
                   Due(20_000_000, 20_000_000, None), Due(25_000_000, 25_000_000,
                                                          msg(25_000_000))]
    # Twice as fast: still 100 ticks per wall second, 20 ms of bag time apart.
    assert clock_period_ns(2.0, 100.0) == 20_000_000 and clock_period_ns(0.0, 50.0) == 20_000_000
    fast = [d for d in schedule([msg(0), msg(100_000_000)], start_ns=0, rate=2.0,
                                clock_rate_hz=100.0) if d.message is None]
    assert [d.wall_offset_ns for d in fast] == [k * 10_000_000 for k in range(6)]


def test_topic_selection() -> None:
    every = TopicSelector([], split_list('/rosout, /parameter_events'))
    assert every.wants('/us/image_raw') and not every.wants('/rosout')
    assert not every.wants('/_hidden/x') and not every.wants('/ns/_x')
    listed = TopicSelector(split_list(SONOLOGGER_SESSION_TOPICS), ['/us/mask'])
    assert listed.wants('/sonologger/imu') and listed.wants('/us/features')
    assert not listed.wants('/us/mask') and not listed.wants('/ft/wrench')
    assert listed.missing(['/us/features']) == ['/sonologger/imu', '/us/image_raw']
    patterns = TopicSelector(['/sim/*'], ['/sim/us_mask'])
    assert patterns.wants('/sim/truth') and not patterns.wants('/sim/us_mask')
    assert parse_remaps('a:=b, /c:=/d') == {'a': 'b', '/c': '/d'}
    with pytest.raises(ValueError):
        parse_remaps('a=b')
    assert default_output().parent == Path('bags') and default_output().name.startswith('rus_')


# --- nodes in-process -------------------------------------------------------------------------

def test_recorder_records_a_publisher_in_process(in_process, spin, tmp_path) -> None:
    bag = tmp_path / 'rec'

    def factory():
        return BagRecorderNode(parameter_overrides=[
            Parameter('output', value=str(bag)), Parameter('topics', value='chat,safety/state'),
            Parameter('discovery_period_s', value=0.1), Parameter('report_period_s', value=0.2),
            Parameter('fsync', value=False)])

    probe_pubs = {}

    def start():
        node, probe, ex = in_process(factory)
        probe_pubs['chat'] = probe.create_publisher(String, 'chat', qos.sensor())
        probe_pubs['state'] = probe.create_publisher(SafetyState, 'safety/state',
                                                     qos.latched_state())
        probe_pubs['other'] = probe.create_publisher(String, 'not_recorded', 10)
        return node, probe, ex

    node, probe, ex = start()
    probe_pubs['state'].publish(SafetyState(level=SafetyState.OK))     # before the recorder
    assert spin(ex, lambda: probe_pubs['chat'].get_subscription_count() == 1
                and probe_pubs['state'].get_subscription_count() == 1, 10.0)
    sent = 0

    def publish_some() -> bool:
        nonlocal sent
        probe_pubs['chat'].publish(String(data=str(sent)))
        probe_pubs['other'].publish(String(data='x'))
        sent += 1
        return node.writer.topic_counts().get('/chat', 0) >= 20

    assert spin(ex, publish_some, 10.0)
    assert spin(ex, lambda: node.writer.chunk_count >= 1, 5.0)   # chunks written as it goes
    node.destroy_node()
    reader = BagReader(bag)
    got = list(reader.messages())
    assert not reader.report.truncated
    topics = {m.topic for m in got}
    assert topics == {'/chat', '/safety/state'}                  # the latched one came late
    state = [m.message() for m in got if m.topic == '/safety/state']
    assert state[0].level == SafetyState.OK
    assert [int(m.message().data) for m in got if m.topic == '/chat'] == \
        sorted(int(m.message().data) for m in got if m.topic == '/chat')
    assert all(m.publish_time_ns > 0 for m in got)
    meta = reader.channel_metadata['/safety/state']['offered_qos_profiles']
    assert 'transient_local' in meta


def test_player_publishes_with_latched_qos_and_exits_at_the_end(in_process, spin,
                                                                 tmp_path) -> None:
    bag = tmp_path / 'play'
    with BagWriter(bag) as w:
        w.add_topic('safety/state', 'rus_interfaces/msg/SafetyState',
                    offered_qos=[qos.latched_state()])
        w.write('safety/state', SafetyState(level=SafetyState.WARN, reason='force_warn'), 10)
        for k in range(5):
            w.write('chat', String(data=str(k)), 10 + k * 1_000_000)
    got, states = [], []

    def factory():
        return BagPlayerNode(parameter_overrides=[
            Parameter('bag', value=str(bag)), Parameter('rate', value=0.0),
            Parameter('wait_for_subscribers', value=1), Parameter('remap', value='chat:=echo')])

    node, probe, ex = in_process(factory)
    assert node._pubs['/safety/state'].qos_profile.durability == \
        DurabilityPolicy.TRANSIENT_LOCAL
    probe.create_subscription(String, 'echo', lambda m: got.append(m.data), 10)
    probe.create_subscription(SafetyState, 'safety/state', states.append, qos.latched_state())
    with pytest.raises(SystemExit) as done:
        spin(ex, lambda: False, 20.0)
    assert done.value.code == 0
    spin(ex, lambda: len(got) == 5, 2.0)
    assert got == ['0', '1', '2', '3', '4']
    assert states and states[0].reason == 'force_warn'


def test_shipped_config_files_load(rclpy_context, tmp_path) -> None:
    rec = BagRecorderNode(cli_args=['--ros-args', '--params-file',
                                    str(CONFIG / 'bag_recorder.yaml'), '-p',
                                    f'output:={tmp_path / "cfg"}'])
    assert rec.params.topics == SONOLOGGER_SESSION_TOPICS and rec.params.chunk_duration_s == 0.5
    rec.destroy_node()
    with BagWriter(tmp_path / 'one') as w:
        w.write('x', String(), 1)
    player = BagPlayerNode(cli_args=['--ros-args', '--params-file',
                                     str(CONFIG / 'bag_player.yaml'), '-p',
                                     f'bag:={tmp_path / "one"}'])
    assert player.params.rate == 1.0 and player.params.latched_topics == '/safety/state'
    player.destroy_node()


@pytest.mark.parametrize(('factory', 'name', 'value'), [
    (BagRecorderNode, 'compression', 'gzip'), (BagRecorderNode, 'chunk_duration_s', 0.0),
    (BagPlayerNode, 'rate', -1.0), (BagPlayerNode, 'remap', 'a=b')])
def test_bad_values_name_the_parameter(rclpy_context, tmp_path, factory, name, value) -> None:
    overrides = [Parameter(name, value=value)]
    if factory is BagRecorderNode:
        overrides.append(Parameter('output', value=str(tmp_path / 'b')))
    else:
        overrides.append(Parameter('bag', value=str(tmp_path)))
    with pytest.raises(ConfigError, match=f"'{name}'"):
        factory(parameter_overrides=overrides)


def _run(module: str, *ros_args: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / module
    cmd = [str(exe)] if exe.exists() else [sys.executable, '-m', f'rus_bag.{module}_node']
    return subprocess.run([*cmd, '--ros-args', *ros_args], capture_output=True, text=True,
                          timeout=60)


@pytest.mark.parametrize(('exe', 'args', 'name'), [
    ('bag_player', [], 'bag'),                                   # required
    ('bag_player', ['-p', 'bag:=/nonexistent/bag'], 'bag'),
    ('bag_recorder', ['-p', 'compression:=gzip'], 'compression'),
    ('bag_recorder', ['-p', 'chunk_duraton_s:=1.0'], 'chunk_duraton_s'),  # typo
])
def test_bad_parameter_exits_2_naming_it(exe, args, name) -> None:
    proc = _run(exe, *args)
    assert proc.returncode == 2, proc.stderr
    assert f"parameter '{name}'" in proc.stderr + proc.stdout
