"""ROS 2 node of the admittance loop: one force/cmd_vz per ft/wrench.

Subscribes ``ft/wrench`` (probe frame, tared); publishes ``force/cmd_vz`` (TwistStamped, only
``linear.z``) and ``force/state``. ``force_target_n`` and ``enabled`` can be changed at run time
(``ros2 param set /force_admittance force_target_n 2.0``); a value outside 0.5-4.0 N is refused.
"""

from __future__ import annotations

import math

from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.node import Node

from force_admittance.admittance import AdmittanceOutput, admittance_vz, force_norm
from force_admittance.params import AdmittanceParams
from rus_common import qos
from rus_common.messages import twist_stamped
from rus_common.node_main import main_for
from rus_common.params import declare, on_update
from rus_interfaces.msg import ForceState


class ForceAdmittanceNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('force_admittance', **kwargs)
        self.params = declare(self, AdmittanceParams)
        on_update(self, lambda: self.params, self._apply)
        self.dropped = 0
        self.skipped = 0                      # wrenches inside cmd_min_period_s of the last cmd
        self._last_cmd_ns: int | None = None
        self._cmd_pub = self.create_publisher(
            TwistStamped, 'force/cmd_vz', qos.command(qos.FORCE_CMD_PERIOD_S))
        self._state_pub = self.create_publisher(ForceState, 'force/state', qos.state_stream())
        self.create_subscription(WrenchStamped, 'ft/wrench', self._on_wrench, qos.sensor())
        p = self.params
        self._min_period_ns = int(p.cmd_min_period_s * 1e9)
        self.get_logger().info(
            f'admittance F* = {p.force_target_n:g} N, B_z = {p.damping_n_s_per_m:g} N s/m, '
            f'dead band {p.dead_band_n:g} N, loop {"on" if p.enabled else "off"}')

    def _apply(self, new: AdmittanceParams) -> None:
        self.get_logger().info(f'F* = {new.force_target_n:g} N, loop '
                               f'{"on" if new.enabled else "off"}')
        self.params = new

    def _on_wrench(self, msg: WrenchStamped) -> None:
        f = msg.wrench.force
        norm = force_norm((f.x, f.y, f.z))
        if msg.header.frame_id != self.params.probe_frame or not math.isfinite(norm):
            # No command: the supervisor sees the stream lapse and the bad wrench itself.
            self.dropped += 1
            self.get_logger().warn(
                f"ft/wrench: dropped (frame '{msg.header.frame_id}', |F| = {norm}); "
                f'{self.dropped} dropped', throttle_duration_sec=1.0)
            return
        t_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        last = self._last_cmd_ns
        if last is not None and 0 < t_ns - last < self._min_period_ns:
            self.skipped += 1
            return
        self._last_cmd_ns = t_ns
        cmd, state = force_messages(admittance_vz(norm, self.params), self.params,
                                    msg.header.stamp)
        self._cmd_pub.publish(cmd)
        self._state_pub.publish(state)


def force_messages(out: AdmittanceOutput, params: AdmittanceParams,
                   stamp) -> tuple[TwistStamped, ForceState]:
    """``force/cmd_vz`` and ``force/state`` for one wrench, stamped with the wrench's stamp."""
    cmd = twist_stamped((0.0, 0.0, out.vz_m_s, 0.0, 0.0, 0.0), stamp, params.probe_frame)
    state = ForceState(force_target_n=params.force_target_n, force_norm_n=out.force_norm_n,
                       error_n=out.error_n, in_band=out.in_band, enabled=params.enabled,
                       cmd_vz_m_s=out.vz_m_s)
    state.header = cmd.header
    return cmd, state


main = main_for('force_admittance', ForceAdmittanceNode)
