"""The bridge node in-process without a controller: configuration, bad input, no crash."""

from __future__ import annotations

from pathlib import Path

import pytest
from geometry_msgs.msg import TwistStamped
from rclpy.parameter import Parameter

from fr5_bridge.node import Fr5BridgeNode
from rus_common import qos
from rus_common.params import ConfigError

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'fr5_bridge.yaml'
NOWHERE = [Parameter('rpc_port', value=1), Parameter('state_port', value=1)]


def test_shipped_config_file_loads(rclpy_context) -> None:
    node = Fr5BridgeNode(cli_args=['--ros-args', '--params-file', str(CONFIG), '-p',
                                   'rpc_port:=1', '-p', 'state_port:=1'])
    assert node.params.backend == 'sim' and node.host == '127.0.0.1'
    assert node.params.cmd_period_s == 0.008
    assert node.session.gravity is not None                   # the sim probe's payload
    assert node.params.payload.cog_mm[2] == pytest.approx(node.params.payload_cog_z_mm)
    assert node.params.payload_cog_z_mm < 0.0
    node.destroy_node()


@pytest.mark.parametrize(('name', 'value'), [('backend', 'ur5'), ('max_step_mm', 0.5),
                                             ('cmd_timeout', 0.1), ('state_period_ms', 0)])
def test_bad_start_up_values_name_the_parameter(rclpy_context, name: str, value) -> None:
    with pytest.raises(ConfigError, match=f"'{name}'"):
        Fr5BridgeNode(parameter_overrides=[Parameter(name, value=value)])


def test_bad_commands_are_counted_and_nothing_moves(in_process, spin) -> None:
    node, probe, ex = in_process(lambda: Fr5BridgeNode(parameter_overrides=NOWHERE))
    pub = probe.create_publisher(TwistStamped, 'safety/cmd_twist',
                                 qos.command(qos.SAFETY_CMD_PERIOD_S))
    assert spin(ex, lambda: pub.get_subscription_count() > 0, 5.0)
    wrong, nan = TwistStamped(), TwistStamped()
    wrong.header.frame_id = 'tool0'
    nan.header.frame_id = 'probe'
    nan.twist.linear.z = float('nan')

    def feed() -> bool:
        pub.publish(wrong)
        pub.publish(nan)
        return node.bad_commands >= 4
    assert spin(ex, feed, 5.0)
    assert not node.core.active and node.core.command_age_s(0) == float('inf')
    assert not node.status().connected and not node.activated
    result = node.set_parameters([Parameter('max_step_mm', value=0.01)])[0]
    assert not result.successful                    # safety-relevant values are read-only


def test_state_stamps_only_increase_even_for_frames_of_one_receive(in_process, spin) -> None:
    # Frames parsed from one recv share their receive time. Each was stamped by reading the
    # node clock and the monotonic clock again, so their stamps came out in the order of those
    # reads' jitter: ft/wrench stamps went backwards. Now: one offset, stamps that increase.
    import time

    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState

    from fr5_bridge.protocol import RobotState

    node, probe, ex = in_process(lambda: Fr5BridgeNode(parameter_overrides=[
        *NOWHERE, Parameter('tare_at_start', value=False)]))
    got: dict[str, list[int]] = {'ft/wrench': [], 'fr5/joint_states': []}

    def keep(topic):
        return lambda m: got[topic].append(m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec)
    probe.create_subscription(WrenchStamped, 'ft/wrench', keep('ft/wrench'), qos.sensor())
    probe.create_subscription(JointState, 'fr5/joint_states', keep('fr5/joint_states'),
                              qos.sensor())
    assert spin(ex, lambda: node.count_subscribers('ft/wrench') > 0, 5.0)
    state = RobotState(ft=(0.0, 0.0, 1.0, 0.0, 0.0, 0.0))
    for _ in range(60):
        t_recv = time.monotonic_ns()
        for _ in range(4):                                 # one recv, four frames
            node._on_state(state, t_recv)
        spin(ex, lambda: False, 0.004)
    spin(ex, lambda: False, 0.2)
    for topic, stamps in got.items():
        assert len(stamps) > 50, topic
        back = sum(1 for a, b in zip(stamps, stamps[1:], strict=False) if b <= a)
        assert back == 0, f'{topic}: {back} of {len(stamps) - 1} stamps not after the previous'
        now = node.get_clock().now().nanoseconds
        assert 0 <= now - stamps[-1] < 10 ** 9             # on the node clock


# ================================================================== link loss is a warning
def _levels(lines: list[tuple[str, str]]) -> set[str]:
    return {level for level, _ in lines}


def test_a_refused_controller_is_a_throttled_warning(in_process, spin, node_log) -> None:
    """Nothing listens on either port (a wrong port, or the controller software not up): the
    state link and the activation each say so once, as a warning (not INFO, not an ERROR: the
    arm may come up later), not once per retry."""
    node, _, ex = in_process(lambda: Fr5BridgeNode(parameter_overrides=NOWHERE))
    assert spin(ex, lambda: node.link.connect_failures >= 4 and node.runner.rpc_errors >= 3,
                10.0)
    state, rpc = node_log.having('state link'), node_log.having('activation')
    assert state and _levels(state) == {'warn'}, state
    assert 'refused' in state[0][1]
    assert rpc and _levels(rpc) == {'warn'}, rpc
    assert len(state) == 1 and len(rpc) == 1, (state, rpc)


def test_a_state_port_speaking_another_protocol_is_a_warning_saying_what_it_sent(
        in_process, spin, node_log, talker) -> None:
    """The wrong-port loop: state_port is open but is not the state push (it sends a banner and
    closes). Each attempt connects and ends without a frame; that is one warning naming what
    arrived, not an INFO connect/disconnect pair per attempt."""
    other = talker(b'SSH-2.0-OpenSSH_9.6\r\n')
    node, _, ex = in_process(lambda: Fr5BridgeNode(parameter_overrides=[
        Parameter('rpc_port', value=1), Parameter('state_port', value=other.port)]))
    assert spin(ex, lambda: node.link.connects >= 4, 10.0)
    state = node_log.having('state link')
    warnings = [text for level, text in state if level == 'warn']
    assert warnings and 'SSH-2.0' in warnings[0], state
    assert str(other.port) in warnings[0]
    assert len(state) <= 2, state                   # the first connect (INFO), one warning


def test_an_rpc_port_speaking_another_protocol_is_a_bounded_warning(
        in_process, spin, node_log, talker) -> None:
    """rpc_port set to the state push's port: the reply is binary frames, not HTTP. The
    activation fails as a warning that shows the start of what came back, not kilobytes of it,
    and not as an ERROR."""
    from fr5_bridge.protocol import RobotState, encode_frame

    frames = talker(encode_frame(RobotState()), repeat=20, gap_s=0.02)
    node, _, ex = in_process(lambda: Fr5BridgeNode(parameter_overrides=[
        Parameter('rpc_port', value=frames.port), Parameter('state_port', value=1)]))
    assert spin(ex, lambda: node.runner.rpc_errors >= 2, 10.0)
    rpc = node_log.having('activation')
    assert rpc and _levels(rpc) == {'warn'}, [(lv, t[:200]) for lv, t in rpc]
    text = rpc[0][1]
    assert len(text) < 500, f'{len(text)} characters'
    assert 'ZZ' in text and str(frames.port) in text, text


def test_an_unreachable_address_keeps_retrying_as_a_warning(monkeypatch, in_process, spin,
                                                           node_log) -> None:
    """A valid address where nothing answers yet (the arm powered later): start-up goes on and
    retries; the log says so at WARN. 192.0.2.10 is TEST-NET-1; the connects are faked (they
    time out), so no packet leaves this machine."""
    import socket

    def no_answer(self, address):
        raise TimeoutError('timed out')

    monkeypatch.setattr(socket.socket, 'connect', no_answer)
    node, _, ex = in_process(lambda: Fr5BridgeNode(parameter_overrides=[
        Parameter('backend', value='fr5'), Parameter('host', value='192.0.2.10')]))
    assert spin(ex, lambda: node.link.connect_failures >= 3 and node.runner.rpc_errors >= 2,
                10.0)
    lines = node_log.having('192.0.2.10') + node_log.having('activation')
    assert lines and _levels(lines) <= {'info', 'warn'}, lines
    assert any(level == 'warn' and 'state link' in text for level, text in lines), lines
    assert any(level == 'warn' and 'activation' in text for level, text in lines), lines


# ================================================================== the controller address
BAD_HOSTS = ['192.168.58.999', 'fr5 arm', ' 192.168.58.2', '0.0.0.0', 'http://192.168.58.2',
             '192.168.58.2:20003']


@pytest.mark.parametrize('host', BAD_HOSTS)
def test_a_malformed_host_stops_start_up_naming_it(rclpy_context, host: str) -> None:
    with pytest.raises(ConfigError, match="parameter 'host'"):
        Fr5BridgeNode(parameter_overrides=[Parameter('backend', value='fr5'),
                                           Parameter('host', value=host)])


def test_a_host_name_that_does_not_resolve_stops_start_up(rclpy_context, monkeypatch) -> None:
    """A name (not an address) is resolved once at start-up; a name nothing resolves is a
    configuration error, not a reason to retry forever. (The resolver is faked: no DNS.)"""
    import socket

    asked: list[str] = []

    def nowhere(host, *args, **kwargs):
        asked.append(host)
        raise socket.gaierror(socket.EAI_NONAME, 'Name or service not known')

    monkeypatch.setattr(socket, 'getaddrinfo', nowhere)
    with pytest.raises(ConfigError, match="parameter 'host'.*fr5-arm.lab"):
        Fr5BridgeNode(parameter_overrides=[Parameter('backend', value='fr5'),
                                           Parameter('host', value='fr5-arm.lab')])
    assert 'fr5-arm.lab' in asked


def test_a_malformed_host_exits_2_at_start_up() -> None:
    """Through the console script: a fatal line naming the parameter and exit code 2, at once
    (it used to start and retry the address forever)."""
    import os
    import subprocess
    import sys

    exe = Path(sys.executable).parent / 'fr5_bridge'
    cmd = [str(exe)] if exe.exists() else [sys.executable, '-c',
                                          'from fr5_bridge.node import main; main()']
    env = dict(os.environ, ROS_DOMAIN_ID='221', ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    try:
        proc = subprocess.run([*cmd, '--ros-args', '-p', 'backend:=fr5', '-p',
                               'host:=192.168.58.999'], capture_output=True, text=True,
                              timeout=30, env=env)
    except subprocess.TimeoutExpired:
        pytest.fail('the bridge was still running after 30 s with host 192.168.58.999')
    out = proc.stderr + proc.stdout
    assert proc.returncode == 2, out
    assert "parameter 'host'" in out and '192.168.58.999' in out, out
