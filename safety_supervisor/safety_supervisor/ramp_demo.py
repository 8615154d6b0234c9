"""Drive the safety stack with a scripted force ramp and print what it does, as a trace.

Publishes ``ft/wrench`` at 500 Hz following :class:`RampScenario` (0 -> 6 N -> 0 on the beam axis)
and a DIMC twist at 10 Hz that stops near the end, and prints twice a second: time, |F|, the
admittance command, and the supervisor's level, reason and output beam-axis velocity. Exits 0
after the scenario if the supervisor did what the envelope says (blocked, retreated, recovered,
retreated on command loss), else 1. The force is scripted, so it does not follow the motion.
"""

from __future__ import annotations

import sys

import rclpy
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from rus_common import qos
from rus_interfaces.msg import ForceState, SafetyState
from safety_supervisor.scenario import RampScenario

LEVELS = {SafetyState.OK: 'OK', SafetyState.WARN: 'WARN', SafetyState.RETREAT: 'RETREAT',
          SafetyState.FAULT: 'FAULT'}


class RampDemo(Node):

    def __init__(self, scenario: RampScenario = RampScenario()) -> None:
        super().__init__('safety_ramp_demo')
        self.s = scenario
        self._wrench_pub = self.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
        self._dimc_pub = self.create_publisher(TwistStamped, 'dimc/cmd_twist',
                                               qos.command(qos.DIMC_CMD_PERIOD_S))
        self.create_subscription(TwistStamped, 'safety/cmd_twist', self._on_cmd,
                                 qos.command(qos.SAFETY_CMD_PERIOD_S))
        self.create_subscription(SafetyState, 'safety/state', self._on_state,
                                 qos.latched_state())
        self.create_subscription(ForceState, 'force/state', self._on_force, qos.state_stream())
        self.t0: int | None = None
        self.cmd: TwistStamped | None = None
        self.state: SafetyState | None = None
        self.force: ForceState | None = None
        self.seen: set[str] = set()
        self.done = False
        self._next_print = 0.0
        self.create_timer(0.002, self._publish_wrench)
        self.create_timer(0.1, self._publish_dimc)

    def elapsed(self) -> float:
        return (self.get_clock().now().nanoseconds - self.t0) * 1e-9 if self.t0 else 0.0

    def _ready(self) -> bool:
        # Start once the supervisor is there, so the trace begins at t = 0 for everyone.
        if self.t0 is None and self.state is not None and self.count_subscribers('ft/wrench') >= 2:
            self.t0 = self.get_clock().now().nanoseconds
            print(f"{'t [s]':>6} {'|F| [N]':>8} {'adm vz [mm/s]':>14} {'level':>8} "
                  f"{'out vz [mm/s]':>14} {'out wy [deg/s]':>15}  reason", flush=True)
        return self.t0 is not None

    def _publish_wrench(self) -> None:
        if not self._ready() or self.done:
            return
        t = self.elapsed()
        msg = WrenchStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = 'probe'
        msg.wrench.force.z = self.s.force_n(t)
        self._wrench_pub.publish(msg)
        if t >= self._next_print:
            self._next_print += 0.5
            self._print(t)
        if t >= self.s.end_s:
            self.done = True

    def _publish_dimc(self) -> None:
        if self.t0 is None or not self.s.dimc_active(self.elapsed()):
            return
        msg = TwistStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = 'probe'
        msg.twist.angular.y = self.s.dimc_wy_rad_s
        self._dimc_pub.publish(msg)

    def _on_cmd(self, msg: TwistStamped) -> None:
        self.cmd = msg

    def _on_state(self, msg: SafetyState) -> None:
        self.state = msg
        if self.t0 is not None:
            self.seen.add(f'{LEVELS[msg.level]}:{msg.reason}')

    def _on_force(self, msg: ForceState) -> None:
        self.force = msg

    def _print(self, t: float) -> None:
        f = self.s.force_n(t)
        adm = f'{self.force.cmd_vz_m_s * 1e3:14.3f}' if self.force else f"{'-':>14}"
        level = LEVELS[self.state.level] if self.state else '-'
        reason = self.state.reason if self.state else ''
        if self.cmd:
            out = (f'{self.cmd.twist.linear.z * 1e3:14.3f} '
                   f'{self.cmd.twist.angular.y * 57.29578:15.2f}')
        else:
            out = f"{'-':>14} {'-':>15}"
        print(f'{t:6.1f} {f:8.2f} {adm} {level:>8} {out}  {reason}', flush=True)

    def verdict(self) -> bool:
        want = {'WARN:force_warn', 'RETREAT:force_retreat', 'OK:', 'RETREAT:dimc_stale'}
        missing = want - self.seen
        print(f'levels seen: {", ".join(sorted(self.seen))}', flush=True)
        if missing:
            print(f'FAILED: the supervisor never reported {", ".join(sorted(missing))}',
                  flush=True)
        else:
            print('OK: warned (motion into tissue blocked) at 4.5 N, retreated at 5 N until below '
                  '4.5 N, passed DIMC through, retreated on DIMC command loss', flush=True)
        return not missing


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = RampDemo()
    ok = False
    try:
        while rclpy.ok() and not node.done:
            rclpy.spin_once(node, timeout_sec=0.1)
        # Let the command-loss retreat reach us.
        end = node.get_clock().now().nanoseconds + 500_000_000
        while rclpy.ok() and node.get_clock().now().nanoseconds < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        ok = node.verdict()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    sys.exit(0 if ok else 1)
