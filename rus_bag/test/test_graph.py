"""Recorder and player as real processes over DDS.

A publisher process (graph_publisher.py: sensor IMU, deadline-carrying commands, latched state
at irregular times) is recorded by bag_recorder; the bag is then played by bag_player into this
process, once with the recorded timing and once twice as fast with /clock. Timing tolerances
leave room for process scheduling on a loaded 2-core machine.
"""

from __future__ import annotations

import re
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import String

from rus_bag.qos_meta import load_profiles
from rus_bag.reader import BagReader
from rus_common import qos
from rus_interfaces.msg import SafetyState

pytestmark = pytest.mark.graph

HERE = Path(__file__).resolve().parent
TOPICS = 'sonologger/imu,dimc/cmd_twist,safety/state'


def node_cmd(exe: str) -> list[str]:
    path = Path(sys.executable).parent / exe
    return [str(path)] if path.exists() else [sys.executable, '-m', f'rus_bag.{exe}_node']


def start(cmd: list[str], log: Path, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(cmd, stdout=log.open('w'), stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, text=True, **kwargs)


def finish(proc: subprocess.Popen, timeout_s: float) -> int:
    try:
        return proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        raise


class Sink:
    """This process's subscriptions to the played topics, with arrival times."""

    def __init__(self) -> None:
        self.node = rclpy.create_node('bag_graph_sink')
        self.ex = SingleThreadedExecutor()
        self.ex.add_node(self.node)
        self.arrivals: list[tuple[float, str, int]] = []     # (wall s, topic, sequence number)
        self.clocks: list[tuple[float, int]] = []            # (wall s, clock ns)
        n = self.node
        n.create_subscription(Imu, 'sonologger/imu', lambda m: self._got(
            'imu', int(m.linear_acceleration.z)), qos.sensor())
        # Requests a deadline: only a publisher that offers one (the recorded 0.2 s) matches.
        n.create_subscription(TwistStamped, 'dimc/cmd_twist', lambda m: self._got(
            'twist', round(m.twist.angular.y * 100)), qos.command(0.35))
        n.create_subscription(SafetyState, 'safety/state', lambda m: self._got(
            'state', m.retreat_count), qos.latched_state())
        n.create_subscription(Clock, '/clock', lambda m: self.clocks.append(
            (time.monotonic(), m.clock.sec * 1_000_000_000 + m.clock.nanosec)), 10)

    def _got(self, topic: str, seq: int) -> None:
        self.arrivals.append((time.monotonic(), topic, seq))

    def run_until_exit(self, proc: subprocess.Popen, timeout_s: float) -> int:
        end = time.monotonic() + timeout_s
        while proc.poll() is None and time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.002)
        for _ in range(50):                                  # what is still in flight
            self.ex.spin_once(timeout_sec=0.002)
        return finish(proc, 1.0)

    def reset(self) -> None:
        self.arrivals.clear()
        self.clocks.clear()

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()


def timing_errors(arrivals, recorded: dict[tuple[str, int], int], rate: float) -> list[float]:
    """|arrival offset - recorded offset / rate| of every reliable message, from the first."""
    got = [(t, recorded[(topic, seq)]) for t, topic, seq in arrivals if topic != 'imu']
    t0, log0 = got[0]
    return [abs((t - t0) - (log - log0) / 1e9 / rate) for t, log in got]


def test_record_a_publisher_process_then_play_it_back(tmp_path, rclpy_context) -> None:
    bag = tmp_path / 'session'
    publisher = subprocess.Popen([sys.executable, str(HERE / 'graph_publisher.py'), '3'],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    recorder = start([*node_cmd('bag_recorder'), '--ros-args', '-p', f'output:={bag}',
                      '-p', f'topics:={TOPICS}', '-p', 'discovery_period_s:=0.2',
                      '-p', 'fsync:=false', '-p', 'report_period_s:=0.0'],
                     tmp_path / 'recorder.log')
    try:
        out, err = publisher.communicate(timeout=90)
    finally:
        publisher.kill()
    assert publisher.returncode == 0, err
    sent = {k: int(v) for k, v in re.findall(r'(\w+)=(\d+)', out)}
    time.sleep(0.3)
    recorder.send_signal(signal.SIGINT)
    assert finish(recorder, 20) == 0, (tmp_path / 'recorder.log').read_text()

    # The bag: complete, every reliable message, nearly every best-effort one.
    reader = BagReader(bag)
    msgs = list(reader.messages())
    assert not reader.report.truncated and reader.report.error == ''
    by_topic: dict[str, list] = {}
    for m in msgs:
        by_topic.setdefault(m.topic, []).append(m)
    assert len(by_topic['/safety/state']) == sent['state']
    assert len(by_topic['/dimc/cmd_twist']) == sent['twist']
    assert len(by_topic['/sonologger/imu']) >= 0.9 * sent['imu']
    meta = reader.channel_metadata
    state_qos = load_profiles(meta['/safety/state']['offered_qos_profiles'])[0]
    twist_qos = load_profiles(meta['/dimc/cmd_twist']['offered_qos_profiles'])[0]
    imu_qos = load_profiles(meta['/sonologger/imu']['offered_qos_profiles'])[0]
    assert state_qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert twist_qos.deadline.nanoseconds == 200_000_000
    assert imu_qos.reliability == ReliabilityPolicy.BEST_EFFORT
    recorded = {}
    for m in msgs:
        obj = m.message()
        key = {'/sonologger/imu': ('imu', lambda o: int(o.linear_acceleration.z)),
               '/dimc/cmd_twist': ('twist', lambda o: round(o.twist.angular.y * 100)),
               '/safety/state': ('state', lambda o: o.retreat_count)}[m.topic]
        recorded[(key[0], key[1](obj))] = m.log_time_ns
    log_span_s = (max(recorded.values()) - min(recorded.values())) / 1e9

    sink = Sink()
    try:
        # Recorded timing.
        player = start([*node_cmd('bag_player'), '--ros-args', '-p', f'bag:={bag}',
                        '-p', 'wait_for_subscribers:=3'], tmp_path / 'player1.log')
        assert sink.run_until_exit(player, 60) == 0, (tmp_path / 'player1.log').read_text()
        topics = [topic for _, topic, _ in sink.arrivals]
        assert topics.count('state') == sent['state'] and topics.count('twist') == sent['twist']
        errors = timing_errors(sink.arrivals, recorded, 1.0)
        print(f'rate 1: timing error median {statistics.median(errors) * 1e3:.1f} ms, '
              f'max {max(errors) * 1e3:.1f} ms over {len(errors)} messages')
        assert statistics.median(errors) < 0.03 and max(errors) < 0.15, errors
        span = sink.arrivals[-1][0] - sink.arrivals[0][0]
        assert abs(span - log_span_s) < 0.2, (span, log_span_s)
        assert not sink.clocks                               # clock is off by default

        # Twice as fast, with /clock.
        sink.reset()
        player = start([*node_cmd('bag_player'), '--ros-args', '-p', f'bag:={bag}',
                        '-p', 'rate:=2.0', '-p', 'clock:=true', '-p', 'clock_rate_hz:=50.0',
                        '-p', 'wait_for_subscribers:=3'], tmp_path / 'player2.log')
        assert sink.run_until_exit(player, 60) == 0, (tmp_path / 'player2.log').read_text()
        errors = timing_errors(sink.arrivals, recorded, 2.0)
        print(f'rate 2: timing error median {statistics.median(errors) * 1e3:.1f} ms, '
              f'max {max(errors) * 1e3:.1f} ms over {len(errors)} messages')
        assert statistics.median(errors) < 0.03 and max(errors) < 0.15, errors
        span = sink.arrivals[-1][0] - sink.arrivals[0][0]
        assert abs(span - log_span_s / 2) < 0.2, (span, log_span_s)
        clock_ns = [c for _, c in sink.clocks]
        assert len(clock_ns) > 20 and clock_ns == sorted(clock_ns)
        assert min(recorded.values()) <= clock_ns[0] and clock_ns[-1] <= max(recorded.values())
        wall = sink.clocks[-1][0] - sink.clocks[0][0]
        assert 1.6 < (clock_ns[-1] - clock_ns[0]) / 1e9 / wall < 2.4    # bag time runs 2x
    finally:
        sink.close()


def test_a_sigkilled_recorder_leaves_all_but_its_last_chunk(tmp_path, rclpy_context) -> None:
    """Messages from this process at 100 Hz; the recorder process is SIGKILLed right after the
    last one. Its chunks are written every 0.5 s of log time and of wall time (a 50 ms timer
    checks), so at most ~0.5 s (+ the timer period and delivery) of messages is lost."""
    bag = tmp_path / 'killed'
    recorder = start([*node_cmd('bag_recorder'), '--ros-args', '-p', f'output:={bag}',
                      '-p', 'topics:=chatter', '-p', 'discovery_period_s:=0.1',
                      '-p', 'report_period_s:=0.0'], tmp_path / 'recorder.log')
    node = rclpy.create_node('bag_kill_source')
    pub = node.create_publisher(String, 'chatter', qos.state_stream())
    try:
        end = time.monotonic() + 60
        while pub.get_subscription_count() < 1:
            assert time.monotonic() < end and recorder.poll() is None
            time.sleep(0.02)
        time.sleep(0.3)
        t0 = time.monotonic()
        sent = 0
        while sent < 230:                                   # 2.3 s
            pub.publish(String(data=str(sent)))
            sent += 1
            time.sleep(max(0.0, t0 + sent * 0.01 - time.monotonic()))
        recorder.send_signal(signal.SIGKILL)
        assert finish(recorder, 10) == -signal.SIGKILL
    finally:
        if recorder.poll() is None:
            recorder.kill()
        node.destroy_node()
    reader = BagReader(bag)
    numbers = [int(m.message().data) for m in reader.messages()]
    assert reader.report.truncated and 'without a footer' in reader.report.error
    assert numbers == list(range(numbers[0], numbers[0] + len(numbers)))
    lost = sent - 1 - numbers[-1]
    print(f'recorder SIGKILL: last {lost} of {sent} messages lost ({lost * 10} ms)')
    assert lost <= 75, lost
