"""ROS 2 node of the FR5 bridge: the one robot interface, the same code for the sim and the arm.

Threads:

- the **state reader** (:class:`~fr5_bridge.client.StateLink`) publishes ``ft/wrench``,
  ``fr5/joint_states`` and ``fr5/tcp_pose`` for every valid state frame, straight from its
  thread (no executor hop), stamped with the host receive time on the node clock;
- the **servo thread** owns the controller session: the activation sequence, the servo loop at
  ``cmd_period_s`` with absolute-deadline sleeps (not a ROS timer), and the operator requests
  of the services, so every XML-RPC call that moves or stops the arm is issued in one order;
- the **executor** receives ``safety/cmd_twist`` (the only command the bridge executes) and
  serves ``fr5/tare``, ``fr5/enable``, ``fr5/stop``; it publishes ``fr5/status`` at
  ``status_rate_hz`` (the other threads publish it on change).

Activation (at start when ``auto_enable``, after a link loss or a cleared fault, and on
``fr5/enable true``): GetControllerIP (liveness), GetSoftwareVersion (logged), ResetAllError,
Mode(0), RobotEnable(1), SetToolCoord (the probe TCP), FT_SetRCS(0) (F/T in the tool frame),
SetRobotRealtimeStateSamplePeriod, StopMotion, ServoMoveEnd, and in the first activation the
working-pose tare (``tare_at_start``: FT_SetZero(0) then (1), probe free of contact; no
``ft/wrench`` before it). ServoMoveStart follows when the watchdog first lets servoing begin.
An e-stop, ``fr5/stop`` and ``fr5/enable false`` hold the bridge until ``fr5/enable true``
(releasing the e-stop is not consent to move); a controller fault that someone clears
re-activates automatically, as do a recovered link and XML-RPC.
"""

from __future__ import annotations

import queue
import sys
import threading
import time
from collections import deque
from collections.abc import Callable

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from fr5_bridge.client import RpcClient, StateLink
from fr5_bridge.convert import deg_to_rad, pose_to_si
from fr5_bridge.errors import ControllerRpcError, RpcCallError, RpcFault
from fr5_bridge.params import BridgeParams
from fr5_bridge.protocol import RobotState
from fr5_bridge.servo import Health, ServoWatchdog, Transition
from rus_common import qos
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_interfaces.msg import RobotStatus

JOINT_NAMES = ['j1', 'j2', 'j3', 'j4', 'j5', 'j6']
SERVO_CART_MODE_TOOL_INCREMENT = 2
FAULT_ARG_COUNT = -502            # XML-RPC fault: wrong argument count/format
TARE_SETTLE_S = 0.1               # between FT_SetZero(0) and FT_SetZero(1)
NOT_TARED = 2 ** 62               # _wrench_from_ns before the start-up tare
ACTIVATION_BACKOFF_MIN_S = 0.2
ACTIVATION_BACKOFF_MAX_S = 2.0
HELD_STOPPED = 'stopped_by_operator'
HELD_DISABLED = 'disabled_by_operator'
HELD_ESTOP = 'estop_enable_required'
GIL_SWITCH_INTERVAL_S = 0.0005


class Fr5BridgeNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('fr5_bridge', **kwargs)
        self.params = p = declare(self, BridgeParams)
        self.host = p.resolved_host
        self.rpc = RpcClient(self.host, p.rpc_port, p.rpc_timeout_s)
        self.core = ServoWatchdog(p.servo_limits())
        self._core_lock = threading.Lock()
        self._log = self.get_logger()

        # Session state, written by the servo thread (``_held`` also by the services).
        self.activated = False
        self.rpc_ok = True
        self.software_version: list | None = None
        self._held = ''
        self._first_activation = True
        self._next_activation_ns = 0
        self._activation_backoff_s = ACTIVATION_BACKOFF_MIN_S
        self._last_activation_error = ''
        self._requests: queue.Queue = queue.Queue()

        # Counters and records (read by tests and the benchmark).
        self.bad_commands = 0
        self.rpc_errors = 0
        self.tick_errors = 0
        self.overruns = 0
        self.wrenches_published = 0
        # ft/wrench is published for frames received from here on (after the start-up tare)
        self._wrench_from_ns = NOT_TARED if self.params.tare_at_start else 0
        self.servo_call_ns: deque[int] = deque(maxlen=100_000)   # monotonic start of ServoCart
        self.wrench_latency_ns: deque[int] = deque(maxlen=100_000)   # receive -> publish done

        self._wrench_pub = self.create_publisher(WrenchStamped, 'ft/wrench', qos.sensor())
        self._joint_pub = self.create_publisher(JointState, 'fr5/joint_states', qos.sensor())
        self._pose_pub = self.create_publisher(PoseStamped, 'fr5/tcp_pose', qos.sensor())
        self._status_pub = self.create_publisher(RobotStatus, 'fr5/status', qos.state_stream())
        self._status_lock = threading.Lock()
        self._status_key: tuple | None = None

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
        self.create_timer(1.0 / p.status_rate_hz, lambda: self._publish_status(force=True))

        self.link = StateLink(self.host, p.state_port, self._on_state,
                              on_event=lambda text: self._log.info(text))
        self._stop = threading.Event()
        self._servo_thread = threading.Thread(target=self._servo_loop, name='fr5_servo',
                                              daemon=True)
        self._log.info(
            f'FR5 bridge, backend {p.backend}: {self.host} rpc {p.rpc_port} state '
            f'{p.state_port}; servo {p.cmd_period_s * 1e3:g} ms, caps {p.max_step_mm:g} mm / '
            f'{p.max_step_deg:g} deg per step, cmd timeout {p.cmd_timeout_s * 1e3:g} ms')
        self.link.start()
        self._servo_thread.start()

    # ================================================================== executor side
    def _on_cmd(self, msg: TwistStamped) -> None:
        if msg.header.frame_id != self.params.probe_frame:
            self._bad_command(f"frame '{msg.header.frame_id}', expected "
                              f"'{self.params.probe_frame}'")
            return
        v, w = msg.twist.linear, msg.twist.angular
        with self._core_lock:
            ok = self.core.on_command((v.x, v.y, v.z, w.x, w.y, w.z), time.monotonic_ns())
        if not ok:
            self._bad_command('non-finite component')

    def _bad_command(self, why: str) -> None:
        self.bad_commands += 1
        self._log.warn(f'safety/cmd_twist: dropped ({why}); {self.bad_commands} dropped',
                       throttle_duration_sec=1.0)

    def _request(self, action: Callable[[], tuple[bool, str]],
                 timeout_s: float | None = None) -> tuple[bool, str]:
        """Run ``action`` on the servo thread (it owns the session) and wait for its result."""
        done = threading.Event()
        box: list[tuple[bool, str]] = []

        def run() -> None:
            try:
                box.append(action())
            except Exception as exc:  # a service must answer, whatever failed
                box.append((False, f'{type(exc).__name__}: {exc}'))
            done.set()

        self._requests.put(run)
        if timeout_s is None:
            timeout_s = 12 * self.params.rpc_timeout_s + 1.0
        if not done.wait(timeout_s):
            return False, f'no answer within {timeout_s:g} s (controller busy or unreachable)'
        return box[0]

    def _srv_tare(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        resp.success, resp.message = self._request(self._do_tare)
        return resp

    def _srv_enable(self, req: SetBool.Request, resp: SetBool.Response) -> SetBool.Response:
        if req.data:
            resp.success, resp.message = self._request(self._do_enable)
        else:
            self._held = HELD_DISABLED       # no new servo step from now on
            resp.success, resp.message = self._request(self._do_disable)
        return resp

    def _srv_stop(self, _req: Trigger.Request, resp: Trigger.Response) -> Trigger.Response:
        self._held = HELD_STOPPED
        resp.success, resp.message = self._request(self._do_stop)
        return resp

    # ================================================================== state reader thread
    def _on_state(self, state: RobotState, t_recv_ns: int) -> None:
        if state.estop and self._held != HELD_DISABLED:
            # Releasing the e-stop is not consent to move: fr5/enable true re-activates. Latched
            # here, on every frame, so that a short press is never missed while the servo thread
            # is busy in a call (it reads only the newest state, once per period).
            self._held = HELD_ESTOP
        # Stamp = receive time on the node clock (the frame carries no controller time).
        now = self.get_clock().now()
        stamp = Time(nanoseconds=now.nanoseconds - (time.monotonic_ns() - t_recv_ns),
                     clock_type=now.clock_type).to_msg()
        # Before the start-up tare (and for frames sampled before it) no wrench: it would show
        # the probe's weight as contact force. The supervisor waits for the first one.
        if t_recv_ns >= self._wrench_from_ns:
            w = WrenchStamped()
            w.header.stamp = stamp
            w.header.frame_id = self.params.probe_frame
            f = state.ft
            w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = f[0], f[1], f[2]
            w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = f[3], f[4], f[5]
            self._wrench_pub.publish(w)
            self.wrenches_published += 1
            self.wrench_latency_ns.append(time.monotonic_ns() - t_recv_ns)

        js = JointState()
        js.header.stamp = stamp
        js.name = JOINT_NAMES
        js.position = deg_to_rad(state.joints_deg)
        js.velocity = deg_to_rad(state.joint_vel_deg_s)
        js.effort = list(state.joint_torque_nm)
        self._joint_pub.publish(js)

        pose = PoseStamped()
        pose.header.stamp = stamp
        pose.header.frame_id = self.params.base_frame
        (px, py, pz), (qx, qy, qz, qw) = pose_to_si(state.tcp_pose)
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = px, py, pz
        o = pose.pose.orientation
        o.x, o.y, o.z, o.w = qx, qy, qz, qw
        self._pose_pub.publish(pose)
        self._publish_status()

    # ================================================================== status
    def robot_enabled(self) -> bool:
        st = self.link.last_state
        if st is not None and st.enable_state is not None:
            return st.enable_state != 0
        return self.activated

    def connected(self, now_ns: int | None = None) -> bool:
        now_ns = time.monotonic_ns() if now_ns is None else now_ns
        return (self.link.connected and self.rpc_ok
                and self.link.age_s(now_ns) <= self.params.state_timeout_s)

    def status(self) -> RobotStatus:
        now_ns = time.monotonic_ns()
        st = self.link.last_state
        msg = RobotStatus(
            connected=self.connected(now_ns), enabled=self.robot_enabled(),
            mode=st.robot_mode if st else 0, main_code=st.main_code if st else 0,
            sub_code=st.sub_code if st else 0, estop=bool(st.estop) if st else False,
            link_age_s=float(self.link.age_s(now_ns)), servo_active=self.core.active,
            bad_frames=self.link.bad_frames)
        msg.header.stamp = self.get_clock().now().to_msg()
        return msg

    def _status_key_now(self) -> tuple:
        st = self.link.last_state
        return (self.connected(), self.robot_enabled(), self.core.active,
                (st.robot_mode, st.main_code, st.sub_code, st.estop) if st else None)

    def _publish_status(self, force: bool = False) -> None:
        # Called for every state frame: the change test is cheap, the message built only on
        # a change or for the heartbeat.
        key = self._status_key_now()
        with self._status_lock:
            if not force and key == self._status_key:
                return
            self._status_key = key
            try:
                self._status_pub.publish(self.status())
            except Exception:  # shutting down: the publisher may already be gone
                pass

    # ================================================================== servo thread
    def _servo_loop(self) -> None:
        period_ns = int(round(self.params.cmd_period_s * 1e9))
        next_ns = time.monotonic_ns()
        while not self._stop.is_set():
            try:
                self._tick(time.monotonic_ns())
            except Exception as exc:  # contain: the loop is the watchdog, it must keep running
                self.tick_errors += 1
                self._log.error(f'servo tick failed: {type(exc).__name__}: {exc} '
                                f'({self.tick_errors} so far)', throttle_duration_sec=1.0)
            next_ns += period_ns
            now = time.monotonic_ns()
            if next_ns <= now:
                # Overrun (a slow call): skip the missed periods, keep the phase.
                missed = (now - next_ns) // period_ns + 1
                self.overruns += 1
                next_ns += missed * period_ns
            time.sleep((next_ns - now) * 1e-9)

    def _health(self, now_ns: int) -> Health:
        st = self.link.last_state
        return Health(
            link_connected=self.link.connected, state_age_s=self.link.age_s(now_ns),
            rpc_ok=self.rpc_ok, activated=self.activated,
            estop=st.estop if st else False, main_code=st.main_code if st else 0,
            sub_code=st.sub_code if st else 0, enabled=self.robot_enabled(),
            safety_stop=st.safety_stop if st else False, held=self._held)

    def _controller_healthy(self, h: Health) -> bool:
        return not (h.estop or h.safety_stop or h.main_code != 0)

    def _link_good(self, h: Health) -> bool:
        return h.link_connected and h.state_age_s <= self.params.state_timeout_s

    def _tick(self, now_ns: int) -> None:
        while True:
            try:
                self._requests.get_nowait()()
            except queue.Empty:
                break
        h = self._health(now_ns)
        if self.activated and not (self._link_good(h) and h.rpc_ok
                                   and self._controller_healthy(h)):
            # A loss or a fault ends the session: after it clears, activation runs again.
            self.activated = False
            h = h._replace(activated=False)
        elif (not self.activated and self.params.auto_enable and not self._held
              and now_ns >= self._next_activation_ns
              and (self._first_activation
                   or (self._link_good(h) and self._controller_healthy(h)))):
            self._activate(now_ns)
            return
        with self._core_lock:
            step = self.core.step(now_ns, h)
        if step.transition is Transition.STOP:
            self._log.warn(f'servo stopped: {step.reason}')
            self._send_stop()
            self._publish_status()
            return
        if step.transition is Transition.START:
            try:
                self.rpc.command('ServoMoveStart')
            except ControllerRpcError as exc:
                self._servo_failed(now_ns, exc)
                return
            self._log.info('servo started')
            self._publish_status()
        if step.servo:
            self.servo_call_ns.append(time.monotonic_ns())
            try:
                self.rpc.command('ServoCart', SERVO_CART_MODE_TOOL_INCREMENT, list(step.increment),
                                 [1.0] * 6, [0.0] * 4, 0.0, 0.0, self.params.cmd_period_s,
                                 0.0, 0.0)
                self.rpc_ok = True
            except ControllerRpcError as exc:
                self._servo_failed(now_ns, exc)

    def _servo_failed(self, now_ns: int, exc: ControllerRpcError) -> None:
        self._rpc_error(exc)
        with self._core_lock:
            self.core.force_stop(now_ns, f'rpc: {exc}')
        self.activated = False
        self._schedule_activation_retry()
        self._log.error(f'servo stopped: {exc}')
        self._send_stop()
        self._publish_status()

    def _rpc_error(self, exc: ControllerRpcError) -> None:
        self.rpc_errors += 1
        if not isinstance(exc, (RpcCallError, RpcFault)):
            self.rpc_ok = False     # timeout or broken connection: the link itself is in doubt

    def _send_stop(self) -> None:
        """ServoMoveEnd then StopMotion, best effort (each failure logged, never raised)."""
        for method in ('ServoMoveEnd', 'StopMotion'):
            try:
                self.rpc.command(method)
            except ControllerRpcError as exc:
                self._rpc_error(exc)
                self._log.error(f'{exc}', throttle_duration_sec=1.0)

    def _schedule_activation_retry(self) -> None:
        self._next_activation_ns = time.monotonic_ns() + int(self._activation_backoff_s * 1e9)
        self._activation_backoff_s = min(ACTIVATION_BACKOFF_MAX_S,
                                         self._activation_backoff_s * 2.0)

    def _activate(self, now_ns: int) -> tuple[bool, str]:
        """The activation sequence; on failure, schedule a retry with back-off."""
        p = self.params
        try:
            ip = self.rpc.get('GetControllerIP')
            self.rpc_ok = True
            try:
                version = self.rpc.get('GetSoftwareVersion')
                if version != self.software_version:
                    self._log.info(f'controller {ip[0] if ip else "?"}: software {version}')
                self.software_version = version
            except (RpcFault, RpcCallError) as exc:
                self._log.warn(f'{exc} (version unknown)')
            self.rpc.command('ResetAllError')
            self.rpc.command('Mode', 0)
            self.rpc.command('RobotEnable', 1)
            # Wire form of robot >= 3.8: (id, t_coord, type 0 = tool, install 0 = on the flange,
            # toolID, loadNum); older firmware takes the first four only.
            self._call_with_fallback('SetToolCoord', (p.tool_id, p.tool_coord, 0, 0, 0, 0),
                                     (p.tool_id, p.tool_coord, 0, 0))
            self._call_with_fallback('FT_SetRCS', (0, [0.0] * 6), (0,))
            self.rpc.command('SetRobotRealtimeStateSamplePeriod', p.state_period_ms)
            self.rpc.command('StopMotion')
            self.rpc.command('ServoMoveEnd')
            if self._wrench_from_ns == NOT_TARED:
                self._tare_rpc()
                # frames already on the wire were sampled before the tare
                self._wrench_from_ns = (time.monotonic_ns()
                                        + 2 * p.state_period_ms * 1_000_000)
                self._log.info('F/T tared in the working pose (tare_at_start)')
        except ControllerRpcError as exc:
            self._rpc_error(exc)
            text = f'activation failed at {exc}'
            if text != self._last_activation_error:
                self._log.error(f'{text}; retrying in {self._activation_backoff_s:.1f} s')
            self._last_activation_error = text
            self._schedule_activation_retry()
            self._publish_status()
            return False, text
        self.activated = True
        self._first_activation = False
        self._last_activation_error = ''
        self._activation_backoff_s = ACTIVATION_BACKOFF_MIN_S
        self._log.info(f'activated: tool {p.tool_id} = {p.tool_coord}, F/T in the tool frame, '
                       f'state every {p.state_period_ms} ms')
        self._publish_status()
        return True, 'activated'

    def _call_with_fallback(self, method: str, params: tuple, older: tuple) -> None:
        try:
            self.rpc.command(method, *params)
        except RpcFault as exc:
            if exc.code != FAULT_ARG_COUNT:
                raise
            self._log.warn(f'{method}: {len(params)}-argument form refused, using '
                           f'{len(older)} arguments')
            self.rpc.command(method, *older)

    # ------------------------------------------------------------------ requests (servo thread)
    def _do_enable(self) -> tuple[bool, str]:
        self._held = ''
        self._first_activation = False
        self._activation_backoff_s = ACTIVATION_BACKOFF_MIN_S
        with self._core_lock:
            if self.core.force_stop(time.monotonic_ns(), 'reactivating'):
                self._send_stop()
        return self._activate(time.monotonic_ns())

    def _do_disable(self) -> tuple[bool, str]:
        with self._core_lock:
            self.core.force_stop(time.monotonic_ns(), HELD_DISABLED)
        self._send_stop()
        self.activated = False
        try:
            self.rpc.command('RobotEnable', 0)
        except ControllerRpcError as exc:
            self._rpc_error(exc)
            return False, str(exc)
        self._publish_status()
        return True, 'servo stopped, robot disabled; fr5/enable true to re-activate'

    def _do_stop(self) -> tuple[bool, str]:
        with self._core_lock:
            was = self.core.force_stop(time.monotonic_ns(), HELD_STOPPED)
        errors_before = self.rpc_errors
        self._send_stop()
        self._publish_status()
        if self.rpc_errors != errors_before:
            return False, 'stop sent, but the controller did not confirm it (see log)'
        return True, ('servo stopped' if was else 'not servoing; motion stopped') + \
            '; fr5/enable true to resume'

    def _do_tare(self) -> tuple[bool, str]:
        if self.core.active:
            # Taring in contact would make the pressing force read zero.
            return False, 'refused while servoing: stop (fr5/stop) and lift the probe first'
        try:
            self._tare_rpc()
        except ControllerRpcError as exc:
            self._rpc_error(exc)
            return False, str(exc)
        return True, 'F/T sensor tared'

    def _tare_rpc(self) -> None:
        self.rpc.command('FT_SetZero', 0)
        time.sleep(TARE_SETTLE_S)
        self.rpc.command('FT_SetZero', 1)

    # ================================================================== shutdown
    def destroy_node(self) -> None:
        self._stop.set()
        if self._servo_thread.is_alive():
            self._servo_thread.join(2.0 + self.params.rpc_timeout_s * 3)
        if self.core.active:
            self.core.force_stop(time.monotonic_ns(), 'shutdown')
            self._send_stop()
        self.link.stop()
        self.rpc.close()
        super().destroy_node()


_main = main_for('fr5_bridge', Fr5BridgeNode)


def main(args: list[str] | None = None) -> None:
    # Three Python threads share the GIL; the servo thread waking at its deadline should not
    # wait out the default 5 ms switch interval behind the reader or the executor.
    sys.setswitchinterval(GIL_SWITCH_INTERVAL_S)
    _main(args)
