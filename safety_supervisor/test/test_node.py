"""The supervisor node in-process: wiring, immediate retreat, latched state, configuration."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.parameter import Parameter

from rus_common import qos
from rus_common.params import ConfigError
from rus_interfaces.msg import SafetyState
from safety_supervisor.node import SafetySupervisorNode
from safety_supervisor.supervisor import Level

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'safety_supervisor.yaml'


@pytest.fixture
def graph(in_process):
    return in_process(SafetySupervisorNode)


def _wrench(fz: float, frame: str = 'probe') -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.frame_id = frame
    msg.wrench.force.z = fz
    return msg


def _twist(wy: float = 0.0, vz: float = 0.0) -> TwistStamped:
    msg = TwistStamped()
    msg.header.frame_id = 'probe'
    msg.twist.angular.y = wy
    msg.twist.linear.z = vz
    return msg


def test_merges_streams_and_retreats_from_the_wrench_callback(graph, spin) -> None:
    node, probe, ex = graph
    cmds, states = [], []
    probe.create_subscription(TwistStamped, 'safety/cmd_twist', cmds.append,
                              qos.command(qos.SAFETY_CMD_PERIOD_S))
    probe.create_subscription(SafetyState, 'safety/state', states.append, qos.latched_state())
    wrench = probe.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
    dimc = probe.create_publisher(TwistStamped, 'dimc/cmd_twist',
                                  qos.command(qos.DIMC_CMD_PERIOD_S))
    force = probe.create_publisher(TwistStamped, 'force/cmd_vz',
                                   qos.command(qos.FORCE_CMD_PERIOD_S))
    # The latched state reaches a late subscriber: the supervisor is waiting for a wrench.
    assert spin(ex, lambda: bool(states), 5.0)
    assert (states[0].level, states[0].reason) == (SafetyState.FAULT, 'waiting_for_wrench')
    assert spin(ex, lambda: min(wrench.get_subscription_count(), dimc.get_subscription_count(),
                                force.get_subscription_count()) > 0, 5.0)

    def feed(fz: float) -> None:
        wrench.publish(_wrench(fz))
        dimc.publish(_twist(wy=0.02, vz=0.009))   # vz must be ignored
        force.publish(_twist(vz=0.0004))

    assert spin(ex, lambda: (feed(2.0), bool(cmds) and cmds[-1].twist.angular.y > 0)[1], 5.0)
    out = cmds[-1].twist
    assert (out.angular.y, out.linear.z) == pytest.approx((0.02, 0.0004))
    assert spin(ex, lambda: states[-1].level == SafetyState.OK, 2.0)
    assert states[-1].dimc_fresh and states[-1].wrench_fresh

    # The crossing wrench's own callback publishes the retreat: no tick in between.
    node.tick_timer.cancel()
    spin(ex, lambda: (feed(2.0), False)[1], 0.2)
    n = len(cmds)
    wrench.publish(_wrench(5.2))
    assert spin(ex, lambda: len(cmds) > n, 2.0)
    assert cmds[n].twist.linear.z == -0.005 and cmds[n].twist.angular.y == 0.0
    assert spin(ex, lambda: any(s.reason == 'force_retreat' for s in states), 2.0)
    retreat = next(s for s in states if s.reason == 'force_retreat')
    assert retreat.level == SafetyState.RETREAT and retreat.retreat_count == 1
    assert retreat.force_norm_n == pytest.approx(5.2)


def test_messages_in_another_frame_are_dropped_and_counted(graph, spin) -> None:
    node, probe, ex = graph
    wrench = probe.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
    assert spin(ex, lambda: wrench.get_subscription_count() > 0, 5.0)
    assert spin(ex, lambda: (wrench.publish(_wrench(6.0, 'tool0')), node.dropped > 0)[1], 5.0)
    assert node.core.retreat_count == 0


def test_shipped_config_file_loads(rclpy_context) -> None:
    node = SafetySupervisorNode(cli_args=['--ros-args', '--params-file', str(CONFIG)])
    assert node.params.retreat_force_n == 5.0 and node.params.warn_force_n == 4.5
    node.destroy_node()


@pytest.mark.parametrize(('name', 'value'), [('retreat_force_n', 6.0), ('warn_force_n', 4.8),
                                             ('max_linear_speed_m_s', 0.5),
                                             ('retreat_force_N', 4.0)])
def test_bad_start_up_values_name_the_parameter(rclpy_context, name: str, value) -> None:
    with pytest.raises(ConfigError, match=f"'{name}'"):
        SafetySupervisorNode(parameter_overrides=[Parameter(name, value=value)])


def test_thresholds_cannot_change_at_run_time(graph) -> None:
    node, _, _ = graph
    result = node.set_parameters([Parameter('retreat_force_n', value=4.0)])[0]
    assert not result.successful
    assert node.params.retreat_force_n == 5.0


def test_an_overdue_tick_judges_the_inputs_that_arrived_while_the_process_was_not_scheduled(
        graph, spin) -> None:
    """rclpy runs a ready timer before the ready subscriptions. After the process was not
    scheduled for longer than the wrench timeout, the overdue tick must first take the wrenches
    and commands that arrived meanwhile, or it retreats for wrench_stale with a fresh wrench
    queued (rus_common.pending); a stream that really stopped still goes stale."""
    import time
    node, probe, ex = graph
    states = []
    probe.create_subscription(SafetyState, 'safety/state', states.append, qos.latched_state())
    wrench = probe.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
    force = probe.create_publisher(TwistStamped, 'force/cmd_vz',
                                   qos.command(qos.FORCE_CMD_PERIOD_S))
    assert spin(ex, lambda: min(wrench.get_subscription_count(),
                                force.get_subscription_count()) > 0, 5.0)

    def feed() -> None:
        wrench.publish(_wrench(2.0))
        force.publish(_twist(vz=0.0001))

    assert spin(ex, lambda: (feed(), bool(states) and states[-1].level == SafetyState.OK)[1],
                5.0)
    timeout_s = node.params.wrench_timeout_s
    for _ in range(5):
        # The executor does not run for twice the wrench timeout (and the admittance's); the
        # inputs keep arriving (DDS queues them), the last ones just before the executor wakes.
        end = time.monotonic() + 2 * timeout_s
        while time.monotonic() < end:
            feed()
            time.sleep(0.005)
        feed()
        time.sleep(0.002)
        ex.spin_once(timeout_sec=0.0)          # the overdue tick is the first ready callback
        assert (node.core.retreat_count, node._out.level) == (0, Level.OK), node._out
        spin(ex, lambda: (feed(), False)[1], 0.1)
    assert node.core.retreat_count == 0
    assert all(s.level == SafetyState.OK for s in states[-3:]), states[-3:]
    # A stream that stops is still stale at its timeout.
    assert spin(ex, lambda: any(s.reason == 'wrench_stale' for s in states),
                5 * timeout_s + 1.0)


def test_ticks_on_the_steady_clock_and_reports_them_on_safety_status(graph, spin) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.clock import ClockType
    node, probe, ex = graph
    # The tick and the freshness clock: steady (a step of the wall clock moves neither).
    assert node.tick_timer.clock.clock_type == ClockType.STEADY_TIME
    status = []
    probe.create_subscription(DiagnosticArray, 'safety/status', status.append,
                              qos.state_stream())
    assert spin(ex, lambda: len(status) >= 2, 5.0)
    values = {kv.key: kv.value for kv in status[-1].status[0].values}
    ticks = int(values['ticks'])
    assert ticks >= 100 and int(values['late_ticks']) <= ticks      # 125 Hz for >= 1 s
    assert float(values['late_bound_s']) == pytest.approx(2.0 / node.params.rate_hz)
    assert ticks <= node.core.ticks
    # The stamps stay on the ROS clock (the node's own clock is untouched by the judging one).
    assert node.get_clock().clock_type == ClockType.ROS_TIME
    stamp = status[-1].header.stamp.sec + 1e-9 * status[-1].header.stamp.nanosec
    assert abs(stamp - time.time()) < 5.0, (stamp, time.time())


def test_on_sim_time_the_tick_follows_the_ros_clock(in_process) -> None:
    from rclpy.clock import ClockType
    node, _probe, _ex = in_process(lambda: SafetySupervisorNode(
        parameter_overrides=[Parameter('use_sim_time', value=True)]))
    assert node.tick_timer.clock.clock_type == ClockType.ROS_TIME
