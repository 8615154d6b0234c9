"""The admittance node in-process: one command per wrench, run-time F* within the envelope."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.parameter import Parameter

from force_admittance.node import ForceAdmittanceNode
from rus_common import qos
from rus_common.params import ConfigError
from rus_interfaces.msg import ForceState


@pytest.fixture
def graph(in_process):
    return in_process(ForceAdmittanceNode)


def _wrench(fz: float, frame: str = 'probe') -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.frame_id = frame
    msg.wrench.force.z = fz
    return msg


def test_each_wrench_gives_a_beam_axis_command_and_a_state(graph, spin) -> None:
    node, probe, ex = graph
    cmds, states = [], []
    probe.create_subscription(TwistStamped, 'force/cmd_vz', cmds.append,
                              qos.command(qos.FORCE_CMD_PERIOD_S))
    probe.create_subscription(ForceState, 'force/state', states.append, qos.state_stream())
    pub = probe.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
    assert spin(ex, lambda: pub.get_subscription_count() > 0 and
                probe.count_publishers('force/cmd_vz') > 0, 5.0)
    assert spin(ex, lambda: (pub.publish(_wrench(2.0)), bool(cmds) and bool(states))[1], 5.0)
    cmd, state = cmds[-1], states[-1]
    assert cmd.header.frame_id == 'probe'
    assert cmd.twist.linear.z == pytest.approx(1.0 / 4488.0)
    assert (cmd.twist.linear.x, cmd.twist.angular.y) == (0.0, 0.0)
    assert state.force_target_n == 3.0 and state.error_n == pytest.approx(1.0)
    assert not state.in_band and state.enabled
    # A wrench in another frame is dropped: no command.
    spin(ex, lambda: False, 0.3)             # drain the wrenches sent while waiting
    n = len(cmds)
    pub.publish(_wrench(2.0, frame='tool0'))
    spin(ex, lambda: False, 0.3)
    assert len(cmds) == n and node.dropped >= 1


def test_force_target_changes_at_run_time_only_inside_the_envelope(graph) -> None:
    node, _, _ = graph
    ok = node.set_parameters([Parameter('force_target_n', value=2.0)])[0]
    assert ok.successful and node.params.force_target_n == 2.0
    refused = node.set_parameters([Parameter('force_target_n', value=4.5)])[0]
    assert not refused.successful
    assert node.params.force_target_n == 2.0
    read_only = node.set_parameters([Parameter('damping_n_s_per_m', value=100.0)])[0]
    assert not read_only.successful
    off = node.set_parameters([Parameter('enabled', value=False)])[0]
    assert off.successful and node.params.enabled is False


def test_bad_start_up_value_names_the_parameter(rclpy_context) -> None:
    with pytest.raises(ConfigError, match="'max_speed_m_s'"):
        ForceAdmittanceNode(parameter_overrides=[Parameter('max_speed_m_s', value=0.5)])


@pytest.mark.parametrize(('period_ms', 'every'), [(8, 1), (1, 7)])
def test_one_command_per_servo_period_whatever_the_wrench_rate(graph, spin, period_ms: int,
                                                                every: int) -> None:
    """125 Hz wrenches (the controller path): a command each. 1 kHz (the F/T sensor): one per
    7 ms of wrench stamps (cmd_min_period_s), each stamped with its wrench."""
    node, probe, ex = graph
    cmds = []
    # Depth 100: with the command QoS's keep-last-1 a slow spin overwrites one command with the
    # next (seen once on a loaded host), which this test would read as a command not sent.
    keep = qos.command(qos.FORCE_CMD_PERIOD_S)
    keep.depth = 100
    probe.create_subscription(TwistStamped, 'force/cmd_vz', cmds.append, keep)
    pub = probe.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
    assert spin(ex, lambda: pub.get_subscription_count() > 0 and
                probe.count_publishers('force/cmd_vz') > 0, 5.0)
    t0 = 1_000_000_000
    for k in range(80):
        w = _wrench(2.0)
        w.header.stamp.sec, w.header.stamp.nanosec = divmod(t0 + k * period_ms * 10**6, 10**9)
        pub.publish(w)
        spin(ex, lambda: False, 0.002)
    spin(ex, lambda: False, 0.3)
    stamps = [c.header.stamp.sec * 10**9 + c.header.stamp.nanosec - t0 for c in cmds]
    assert stamps == [k * period_ms * 10**6 for k in range(0, 80, every)]
    assert node.skipped == 80 - len(stamps)
