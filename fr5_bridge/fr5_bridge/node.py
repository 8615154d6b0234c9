"""ROS 2 node of the FR5 bridge: the one robot interface, the same code for the sim and the arm.

The decisions are the session core's (:mod:`fr5_bridge.session`: activation and its retries,
e-stop and operator holds, tare gating, controller-restart detection, the servo watchdog); the
servo thread and the XML-RPC calls are :class:`~fr5_bridge.runner.SessionRunner`'s. This node
adds ROS only:

- the **state reader** (:class:`~fr5_bridge.client.StateLink`) hands each valid frame to the
  session and publishes ``ft/wrench`` (when the session says the frame is tared, as the
  session gives it: without the payload's weight when ``payload_mass_kg`` is set),
  ``fr5/joint_states`` and ``fr5/tcp_pose`` straight from its thread (no executor hop), stamped
  with the host receive time on the node clock (:mod:`rus_common.stamps`: one clock offset,
  stamps that only increase);
- the **executor** receives ``safety/cmd_twist`` (the only command the bridge executes), serves
  ``fr5/tare``, ``fr5/enable``, ``fr5/stop`` (run on the servo thread), and publishes
  ``fr5/status`` at ``status_rate_hz`` (the other threads publish it on change). A detected
  controller restart shows there as ``main_code`` :data:`~fr5_bridge.session.RESTART_MAIN_CODE`
  until the operator has re-tared and enabled.
"""

from __future__ import annotations

import sys
import threading
import time

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from fr5_bridge.client import RpcClient, StateLink
from fr5_bridge.convert import deg_to_rad, pose_to_si
from fr5_bridge.params import BridgeParams, controller_host
from fr5_bridge.protocol import RobotState
from fr5_bridge.runner import SessionRunner
from fr5_bridge.session import BridgeSession
from rus_common import qos
from rus_common.messages import pose_stamped, wrench_stamped
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_common.stamps import ClockOffset, TopicStamps, observe_clocks
from rus_interfaces.msg import RobotStatus

JOINT_NAMES = ['j1', 'j2', 'j3', 'j4', 'j5', 'j6']
GIL_SWITCH_INTERVAL_S = 0.0005


class Fr5BridgeNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('fr5_bridge', **kwargs)
        self.params = p = declare(self, BridgeParams)
        self.host = controller_host(p)      # a name that resolves nowhere: ConfigError here
        self._log = self.get_logger()
        self.rpc = RpcClient(self.host, p.rpc_port, p.rpc_timeout_s)
        self.session = BridgeSession(p.session_config(), p.servo_limits())
        self.runner = SessionRunner(self.session, self.rpc, p.cmd_period_s, self._log,
                                    on_change=self._publish_status)
        self._request_timeout_s = 12 * p.rpc_timeout_s + 1.0
        self.bad_commands = 0
        self.wrenches_published = 0
        self.clock_offset = ClockOffset()
        self._observe_clock()
        self._state_stamps = TopicStamps(self.clock_offset)   # the reader thread's topics

        # One wrench source per stack: with the sensor on its own link, ft_driver publishes it.
        self._wrench_pub = (self.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
                            if p.wrench_source == 'controller' else None)
        self._joint_pub = self.create_publisher(JointState, 'fr5/joint_states', qos.sensor())
        self._pose_pub = self.create_publisher(PoseStamped, 'fr5/tcp_pose', qos.sensor())
        self._status_pub = self.create_publisher(RobotStatus, 'fr5/status', qos.state_stream())
        self._status_key: tuple | None = None
        self._status_lock = threading.Lock()
        self.create_subscription(
            TwistStamped, 'safety/cmd_twist', self._on_cmd,
            qos.command(max(p.cmd_timeout_s, qos.SAFETY_CMD_PERIOD_S)),
            event_callbacks=SubscriptionEventCallbacks(
                incompatible_qos=lambda e: self._log.error(
                    'safety/cmd_twist: publisher with incompatible QoS (policy '
                    f'{e.last_policy_kind}); its commands are not received, use rus_common.qos')))
        self.create_service(Trigger, 'fr5/tare', self._srv_tare)
        self.create_service(SetBool, 'fr5/enable', self._srv_enable)
        self.create_service(Trigger, 'fr5/stop', self._srv_stop)
        self.create_timer(1.0 / p.status_rate_hz, self._on_status_timer)

        # Link loss and a failing connect are warnings, throttled by the link itself.
        self.link = StateLink(self.host, p.state_port, self._on_state, log=self._log,
                              on_link=self.runner.on_link)
        self._log.info(
            f'FR5 bridge, backend {p.backend}: {self.host} rpc {p.rpc_port} state '
            f'{p.state_port}; servo {p.cmd_period_s * 1e3:g} ms, caps {p.max_step_mm:g} mm / '
            f'{p.max_step_deg:g} deg per step, cmd timeout {p.cmd_timeout_s * 1e3:g} ms')
        pl = p.payload
        if p.wrench_source == 'sensor':
            self._log.info('ft/wrench: from the F/T sensor (ft_driver), not published here')
        self._log.info(f'ft/wrench gravity compensation: {pl.mass_kg:g} kg at '
                       f'{", ".join(f"{v:g}" for v in pl.cog_mm)} mm from the TCP'
                       if pl.active else 'ft/wrench gravity compensation off (payload_mass_kg 0)')
        self.link.start()
        self.runner.start()

    # Read by tests and tools.
    @property
    def core(self):
        """The servo watchdog (its ``active``, ``reason``, ``transitions``)."""
        return self.session.watchdog

    @property
    def activated(self) -> bool:
        return self.session.activated

    @property
    def alarms(self) -> list[str]:
        return self.runner.alarms

    @property
    def servo_calls(self) -> int:
        return self.runner.servo_calls

    # ================================================================== executor side
    def _on_cmd(self, msg: TwistStamped) -> None:
        if msg.header.frame_id != self.params.probe_frame:
            self._bad_command(f"frame '{msg.header.frame_id}', expected "
                              f"'{self.params.probe_frame}'")
            return
        v, w = msg.twist.linear, msg.twist.angular
        if not self.runner.on_command((v.x, v.y, v.z, w.x, w.y, w.z), time.monotonic_ns()):
            self._bad_command('non-finite component')

    def _bad_command(self, why: str) -> None:
        self.bad_commands += 1
        self._log.warn(f'safety/cmd_twist: dropped ({why}); {self.bad_commands} dropped',
                       throttle_duration_sec=1.0)

    def _srv_tare(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        resp.success, resp.message = self.runner.tare(self._request_timeout_s)
        return resp

    def _srv_enable(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        act = self.runner.enable if req.data else self.runner.disable
        resp.success, resp.message = act(self._request_timeout_s)
        return resp

    def _srv_stop(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        resp.success, resp.message = self.runner.stop_motion(self._request_timeout_s)
        return resp

    def _on_status_timer(self) -> None:
        self._observe_clock()
        self._publish_status(force=True)

    def _observe_clock(self) -> None:
        clock = self.get_clock()
        observe_clocks(self.clock_offset, lambda: clock.now().nanoseconds)

    # ================================================================== state reader thread
    def _on_state(self, state: RobotState, t_recv_ns: int) -> None:
        verdict = self.runner.on_state(state, t_recv_ns)
        stamp = Time(nanoseconds=self._state_stamps.ros_ns(t_recv_ns),
                     clock_type=self.get_clock().clock_type).to_msg()
        if verdict.publish_wrench and self._wrench_pub is not None:
            self._wrench_pub.publish(wrench_stamped(verdict.wrench, stamp,
                                                    self.params.probe_frame))
            self.wrenches_published += 1

        js = JointState()
        js.header.stamp = stamp
        js.name = JOINT_NAMES
        js.position = deg_to_rad(state.joints_deg)
        js.velocity = deg_to_rad(state.joint_vel_deg_s)
        js.effort = list(state.joint_torque_nm)
        self._joint_pub.publish(js)

        self._pose_pub.publish(pose_stamped(*pose_to_si(state.tcp_pose), stamp,
                                            self.params.base_frame))
        self._publish_status()

    # ================================================================== status
    def connected(self, now_ns: int | None = None) -> bool:
        return self.session.connected(time.monotonic_ns() if now_ns is None else now_ns)

    def status(self) -> RobotStatus:
        now_ns = time.monotonic_ns()
        s = self.session
        st = s.last_state
        main, sub = s.status_codes()
        msg = RobotStatus(
            connected=s.connected(now_ns), enabled=s.robot_enabled(),
            mode=st.robot_mode if st else 0, main_code=main, sub_code=sub,
            estop=bool(st.estop) if st else False,
            link_age_s=float(s.state_age_s(now_ns)), servo_active=s.watchdog.active,
            bad_frames=self.link.bad_frames)
        msg.header.stamp = self.get_clock().now().to_msg()
        return msg

    def _publish_status(self, force: bool = False) -> None:
        # Called for every state frame: the change test is cheap, the message built only on
        # a change or for the heartbeat.
        s = self.session
        st = s.last_state
        key = (s.connected(time.monotonic_ns()), s.robot_enabled(), s.watchdog.active,
               s.status_codes(), (st.robot_mode, st.estop) if st else None)
        with self._status_lock:
            if not force and key == self._status_key:
                return
            self._status_key = key
            try:
                self._status_pub.publish(self.status())
            except Exception:  # shutting down: the publisher may already be gone
                pass

    # ================================================================== shutdown
    def destroy_node(self) -> None:
        self.runner.stop(2.0 + self.params.rpc_timeout_s * 3)
        self.link.stop()
        self.rpc.close()
        super().destroy_node()


_main = main_for('fr5_bridge', Fr5BridgeNode)


def main(args: list[str] | None = None) -> None:
    # Three Python threads share the GIL; the servo thread waking at its deadline should not
    # wait out the default 5 ms switch interval behind the reader or the executor.
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
    _main(args)
