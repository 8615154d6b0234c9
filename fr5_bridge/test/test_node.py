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
