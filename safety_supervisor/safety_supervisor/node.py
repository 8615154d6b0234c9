"""ROS 2 node of the safety supervisor: declares parameters, converts messages, calls the core.

Subscribes ``ft/wrench``, ``dimc/cmd_twist``, ``force/cmd_vz``; publishes ``safety/cmd_twist``
(the only command the bridge executes) at ``rate_hz``, ``safety/state`` (latched), and at 1 Hz
``safety/status`` (``diagnostic_msgs/DiagnosticArray``: its ticks, the late ones, the longest gap
between two; WARN when a tick came late in the last second). Input
freshness is judged on this node's clock at arrival, so clock offsets between hosts do not matter;
that clock and the tick's are steady (``rus_common.clock``: a step of the host's wall clock
neither stops the ticks nor blinds the timeouts), the ROS clock under ``use_sim_time``. Stamps
are ROS time.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from rus_common import qos
from rus_common.clock import judging_clock
from rus_common.messages import twist_stamped
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_common.pending import take_pending
from rus_interfaces.msg import SafetyState
from safety_supervisor.params import SupervisorParams
from safety_supervisor.supervisor import Level, Output, SafetySupervisor

STATUS_PERIOD_S = 1.0


class SafetySupervisorNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('safety_supervisor', **kwargs)
        self.params = p = declare(self, SupervisorParams)
        self._judging = judging_clock(self)
        self.core = SafetySupervisor(p)
        self.dropped = 0
        self._last_state: tuple[int, str] | None = None
        self._out: Output = self.core.output(self._now())   # not a tick: none runs until spin

        self._cmd_pub = self.create_publisher(
            TwistStamped, 'safety/cmd_twist', qos.command(qos.SAFETY_CMD_PERIOD_S))
        self._state_pub = self.create_publisher(SafetyState, 'safety/state', qos.latched_state())

        def events(topic: str, deadline: bool = True) -> SubscriptionEventCallbacks:
            # A missed command deadline is evaluated at once rather than at the next tick.
            return SubscriptionEventCallbacks(
                deadline=(lambda _e: self._tick()) if deadline else None,
                incompatible_qos=lambda e: self.get_logger().error(
                    f'{topic}: publisher with incompatible QoS (policy {e.last_policy_kind}); '
                    'its messages are not received, use rus_common.qos'))

        # The commands' callbacks only record; the wrench's evaluates the rules at once. Created
        # first, the commands are taken first when the executor wakes to several ready inputs.
        self._commands = (
            self.create_subscription(
                TwistStamped, 'dimc/cmd_twist', self._on_dimc,
                qos.command(max(p.dimc_timeout_s, qos.DIMC_CMD_PERIOD_S)),
                event_callbacks=events('dimc/cmd_twist')),
            self.create_subscription(
                TwistStamped, 'force/cmd_vz', self._on_force_cmd,
                qos.command(max(p.admittance_timeout_s, qos.FORCE_CMD_PERIOD_S)),
                event_callbacks=events('force/cmd_vz')))
        # The wrench is best effort without a deadline: its staleness is the core's timestamp rule.
        self._wrench_sub = self.create_subscription(
            WrenchStamped, 'ft/wrench', self._on_wrench, qos.sensor(),
            event_callbacks=events('ft/wrench', deadline=False))
        self.tick_timer = self.create_timer(1.0 / p.rate_hz, self._tick, clock=self._judging)
        self.create_timer(1.0 / p.state_rate_hz, self._heartbeat, clock=self._judging)
        self._status_pub = self.create_publisher(DiagnosticArray, 'safety/status',
                                                 qos.state_stream())
        self._late_reported = 0
        self.create_timer(STATUS_PERIOD_S, self._publish_status, clock=self._judging)
        self._publish_state(self._out, force=True)
        self.get_logger().info(
            f'supervising at {p.rate_hz:g} Hz: warn {p.warn_force_n:g} N, retreat '
            f'{p.retreat_force_n:g} N at {p.retreat_speed_m_s * 1e3:g} mm/s')

    def _now(self) -> int:
        return self._judging.now().nanoseconds

    def _frame_ok(self, frame_id: str, topic: str) -> bool:
        if frame_id == self.params.probe_frame:
            return True
        self.dropped += 1
        self.get_logger().warn(
            f"{topic}: dropped message in frame '{frame_id}', expected "
            f"'{self.params.probe_frame}' ({self.dropped} dropped)", throttle_duration_sec=1.0)
        return False

    def _on_wrench(self, msg: WrenchStamped) -> None:
        if not self._frame_ok(msg.header.frame_id, 'ft/wrench'):
            return
        f = msg.wrench.force
        take_pending(self._commands)      # commands that arrived before this wrench count
        out = self.core.on_wrench((f.x, f.y, f.z), self._now())
        if out is not None:
            self._publish(out)

    def _on_dimc(self, msg: TwistStamped) -> None:
        if self._frame_ok(msg.header.frame_id, 'dimc/cmd_twist'):
            v, w = msg.twist.linear, msg.twist.angular
            self.core.on_dimc((v.x, v.y, v.z, w.x, w.y, w.z), self._now())

    def _on_force_cmd(self, msg: TwistStamped) -> None:
        if self._frame_ok(msg.header.frame_id, 'force/cmd_vz'):
            self.core.on_force_cmd(msg.twist.linear.z, self._now())

    def _tick(self) -> None:
        # Inputs that arrived while this process was not scheduled come first: rclpy runs an
        # overdue timer before the ready subscriptions (rus_common.pending).
        take_pending(self._commands)
        take_pending((self._wrench_sub,))
        self._publish(self.core.step(self._now()))

    def _publish_status(self) -> None:
        c = self.core
        late_now = c.late_ticks - self._late_reported
        self._late_reported = c.late_ticks
        st = DiagnosticStatus(
            name='safety_supervisor: ticks', hardware_id='safety_supervisor',
            level=DiagnosticStatus.WARN if late_now else DiagnosticStatus.OK,
            message=f'{c.ticks} ticks, {c.late_ticks} late' + (
                f' ({late_now} in the last {STATUS_PERIOD_S:g} s)' if late_now else ''))
        st.values = [KeyValue(key=k, value=str(v)) for k, v in (
            ('ticks', c.ticks), ('late_ticks', c.late_ticks),
            ('late_bound_s', 2.0 / self.params.rate_hz),
            ('max_tick_gap_s', round(c.max_tick_gap_ns * 1e-9, 4)),
            ('retreat_count', c.retreat_count), ('dropped_messages', self.dropped))]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status.append(st)
        self._status_pub.publish(arr)

    def _heartbeat(self) -> None:
        self._publish_state(self._out, force=True)

    def _publish(self, out: Output) -> None:
        self._cmd_pub.publish(twist_stamped(out.twist, self.get_clock().now().to_msg(),
                                            self.params.probe_frame))
        self._publish_state(out)

    def _publish_state(self, out: Output, force: bool = False) -> None:
        self._out = out
        key = (int(out.level), out.reason)
        if not force and key == self._last_state:
            return
        if key != self._last_state:
            text = (f'{out.level.name}{": " + out.reason if out.reason else ""} '
                    f'(|F| = {out.force_norm_n:.3f} N)')
            if out.level is Level.OK:
                self.get_logger().info(text)
            else:
                self.get_logger().warn(text)
        self._last_state = key
        self._state_pub.publish(state_message(out, self.core, self.params, self._now(),
                                              self.get_clock().now().to_msg(), self.dropped))


def state_message(out: Output, core: SafetySupervisor, params: SupervisorParams, now_ns: int,
                  stamp, dropped: int = 0) -> SafetyState:
    """``safety/state`` for the core's last output, its inputs' freshness at ``now_ns``."""
    wrench, dimc, force_cmd = core.freshness(now_ns)
    msg = SafetyState(
        level=int(out.level), reason=out.reason, force_norm_n=float(out.force_norm_n),
        warn_force_n=params.warn_force_n, retreat_force_n=params.retreat_force_n,
        wrench_fresh=wrench, dimc_fresh=dimc, admittance_fresh=force_cmd,
        retreat_count=core.retreat_count, dropped_messages=dropped)
    msg.header.stamp = stamp
    msg.header.frame_id = params.probe_frame
    return msg


main = main_for('safety_supervisor', SafetySupervisorNode)
