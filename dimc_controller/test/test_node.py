"""The DIMC node in-process: 10 Hz twists whatever the image rate, linear.z never, the state
published, and start-up refused when the demonstrations and the self-probe disagree."""

from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.parameter import Parameter

from dimc_controller.node import DimcNode
from rus_common import qos
from rus_common.params import ConfigError
from rus_interfaces.msg import DimcState, ForceState, ImageFeatures


def _node(**overrides):
    return lambda: DimcNode(parameter_overrides=[Parameter(k, value=v)
                                                 for k, v in overrides.items()])


@pytest.mark.parametrize('frame_period_s', [0.3, 0.033], ids=['3Hz_frames', '30Hz_frames'])
def test_twists_at_the_control_rate_with_no_beam_axis_and_a_state(frame_period_s, in_process,
                                                                  spin):
    node, probe, ex = in_process(_node())
    cmds, states = [], []
    probe.create_subscription(TwistStamped, 'dimc/cmd_twist', cmds.append,
                              qos.command(qos.DIMC_CMD_PERIOD_S))
    probe.create_subscription(DimcState, 'dimc/state', states.append, qos.state_stream())
    feats = probe.create_publisher(ImageFeatures, 'us/features', qos.sensor())
    poses = probe.create_publisher(PoseStamped, 'fr5/tcp_pose', qos.sensor())
    force = probe.create_publisher(ForceState, 'force/state', qos.state_stream())
    assert spin(ex, lambda: feats.get_subscription_count() > 0 and len(cmds) > 0
                and len(states) > 0, 5.0)
    # No inputs yet: a zero twist with the reason.
    assert states and states[-1].hold_reason == 'pose_stale'

    def feed():
        now = node.get_clock().now().to_msg()
        p = PoseStamped()
        p.header.stamp = now
        p.pose.orientation.x = 1.0                     # probe z down
        p.pose.position.z = 0.3
        poses.publish(p)
        f = ImageFeatures(area=0.001, dx=0.0, largest_component_fraction=0.0, valid=False,
                          gate_reason='no_target')
        f.header.stamp = now
        feats.publish(f)
        s = ForceState(force_norm_n=3.0)
        s.header.stamp = now
        force.publish(s)

    n0 = len(cmds)
    t0 = node.get_clock().now().nanoseconds
    for _ in range(int(1.8 / frame_period_s)):
        feed()
        spin(ex, lambda: False, frame_period_s)
    dt = (node.get_clock().now().nanoseconds - t0) * 1e-9
    rate = (len(cmds) - n0) / dt
    assert 7.0 <= rate <= 12.0, rate      # 9.1 Hz without frames, 10 Hz following them
    assert all(c.twist.linear.z == 0.0 for c in cmds)
    assert all(c.header.frame_id == 'probe' for c in cmds)
    s = states[-1]
    assert s.mode == DimcState.FIND and s.find_pass == 1 and s.axis
    moving = [c for c in cmds[n0:] if any(abs(v) > 0 for v in (
        c.twist.linear.x, c.twist.linear.y, c.twist.angular.x, c.twist.angular.y))]
    assert moving                                       # Find sweeps
    for c in moving:
        assert math.degrees(max(abs(c.twist.angular.x), abs(c.twist.angular.y))) <= 5.0 + 1e-9


def test_sign_disagreement_stops_start_up_naming_the_parameter(rclpy_context):
    with pytest.raises(ConfigError, match="'dx_gain'.*sign disagreement"):
        DimcNode(parameter_overrides=[Parameter('dx_gain', value=-0.01913)])


def test_axis_disagreement_stops_start_up_naming_the_parameter(rclpy_context):
    with pytest.raises(ConfigError, match="'centring_axis'"):
        DimcNode(parameter_overrides=[Parameter('centring_axis', value='theta_x')])


def test_a_limit_beyond_the_envelope_stops_start_up(rclpy_context):
    with pytest.raises(ConfigError, match="'max_correction_deg'"):
        DimcNode(parameter_overrides=[Parameter('max_correction_deg', value=15.0)])
