"""The bridge's I/O around the session core, without ROS: the servo thread and the XML-RPC calls.

:class:`SessionRunner` owns the :class:`~fr5_bridge.session.BridgeSession` (behind one lock),
the XML-RPC port and the servo thread. Every ``cmd_period_s``, on absolute deadlines (a slow
call skips the missed periods and keeps the phase), the thread runs the queued operator
requests, asks the session what to do and does it: the activation sequence, ServoMoveStart and
ServoCart, the stop calls. So every call that moves or stops the arm is issued from one thread,
in one order. The other threads feed the session through :meth:`on_state`, :meth:`on_link` and
:meth:`on_command`. The node (``node.py``) adds only ROS: topics, services, status messages.

An activation (or start-up tare) that keeps failing is logged by a
:class:`~fr5_bridge.report.FailureLog`: once per change of the failure, then a reminder every
``reminder_s`` with the time and the attempts; at WARN when the channel is in doubt (no reply,
refused, not XML-RPC: the controller may come up), at ERROR when the controller answered with a
fault or an error code (reachable, and refusing). The success after it is INFO with the outage.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Sequence

from fr5_bridge.client import LinkEvent
from fr5_bridge.errors import ControllerRpcError, link_in_doubt
from fr5_bridge.protocol import RobotState
from fr5_bridge.report import ERROR, REMINDER_S, WARN, FailureLog, Log, emit
from fr5_bridge.session import (
    STOP_CALLS,
    BridgeSession,
    Call,
    CommandPort,
    Do,
    StateVerdict,
    activation_calls,
    run_calls,
    servo_cart_params,
    tare_calls,
)

Result = tuple[bool, str]

__all__ = ['Log', 'Result', 'SessionRunner']


def _failure_kind(exc: ControllerRpcError) -> tuple:
    """What makes two failures the same one for the log: the call and the kind of failure, not
    the text (a reply's bytes, a delay)."""
    return (exc.method, type(exc).__name__, getattr(exc, 'code', None),
            getattr(exc, 'refused', None))


class SessionRunner:
    """The servo thread of one bridge. ``on_change()`` is called whenever the status may have
    changed (the node publishes ``fr5/status``); ``alarms`` keeps every restart alarm."""

    REPEAT_LOG_S = 1.0             # the same failure is logged at most once a second

    def __init__(self, session: BridgeSession, rpc: CommandPort, cmd_period_s: float, log: Log,
                 *, on_change: Callable[[], None] = lambda: None,
                 clock_ns: Callable[[], int] = time.monotonic_ns,
                 sleep: Callable[[float], None] = time.sleep,
                 reminder_s: float = REMINDER_S) -> None:
        self.session = session
        self.rpc = rpc
        self.cmd_period_s = cmd_period_s
        self.log = log
        self.on_change = on_change
        self.clock_ns = clock_ns
        self.sleep = sleep
        self.lock = threading.Lock()          # every session call holds it
        self.software_version: list | None = None
        self.alarms: list[str] = []
        self.rpc_errors = 0
        self.tick_errors = 0
        self.overruns = 0
        self.servo_calls = 0                   # ServoCart calls sent (no per-call history:
                                               # memory stays flat over a long run)
        self._requests: queue.Queue = queue.Queue()
        self._last_logged: dict[str, int] = {}
        self.activation_log = FailureLog('activation', reminder_s)
        self.tare_log = FailureLog('start-up tare', reminder_s)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name='fr5_servo', daemon=True)

    # ================================================================== lifecycle
    def start(self) -> None:
        self._thread.start()

    def stop(self, timeout_s: float) -> None:
        """End the servo thread; if it was servoing, stop the arm."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout_s)
        with self.lock:
            was = self.session.watchdog.force_stop(self.clock_ns(), 'shutdown')
        if was:
            self._send_stop()

    # ================================================================== other threads' inputs
    def on_state(self, state: RobotState, t_ns: int) -> StateVerdict:
        with self.lock:
            verdict = self.session.on_state(state, t_ns)
        self._alarm(verdict.alarm)
        return verdict

    def on_link(self, event: LinkEvent) -> None:
        with self.lock:
            alarm = self.session.on_link(event.t_ns, event.up, event.refused)
        self._alarm(alarm)
        self.on_change()

    def on_command(self, twist: Sequence[float], t_ns: int) -> bool:
        with self.lock:
            return self.session.on_command(twist, t_ns)

    # ================================================================== operator requests
    def request(self, action: Callable[[], Result], timeout_s: float) -> Result:
        """Run ``action`` on the servo thread and wait for its result."""
        done = threading.Event()
        box: list[Result] = []

        def run() -> None:
            try:
                box.append(action())
            except Exception as exc:  # a service must answer, whatever failed
                box.append((False, f'{type(exc).__name__}: {exc}'))
            done.set()

        self._requests.put(run)
        if not done.wait(timeout_s):
            return False, f'no answer within {timeout_s:g} s (controller busy or unreachable)'
        return box[0]

    def enable(self, timeout_s: float) -> Result:
        return self.request(self._do_enable, timeout_s)

    def disable(self, timeout_s: float) -> Result:
        with self.lock:                      # no new servo step from now on
            self.session.request_disable(self.clock_ns())
        return self.request(self._do_disable, timeout_s)

    def stop_motion(self, timeout_s: float) -> Result:
        with self.lock:
            was = self.session.request_stop(self.clock_ns())
        return self.request(lambda: self._do_stop(was), timeout_s)

    def tare(self, timeout_s: float) -> Result:
        return self.request(self._do_tare, timeout_s)

    # ================================================================== the servo thread
    def _loop(self) -> None:
        period_ns = int(round(self.cmd_period_s * 1e9))
        next_ns = self.clock_ns()
        while not self._stop.is_set():
            try:
                self.tick(self.clock_ns())
            except Exception as exc:  # contain: the loop is the watchdog, it must keep running
                self.tick_errors += 1
                self._error_once('tick', f'servo tick failed: {type(exc).__name__}: {exc} '
                                 f'({self.tick_errors} so far)')
            next_ns += period_ns
            now = self.clock_ns()
            if next_ns <= now:
                missed = (now - next_ns) // period_ns + 1
                self.overruns += 1
                next_ns += missed * period_ns
            self.sleep((next_ns - now) * 1e-9)

    def tick(self, now_ns: int) -> None:
        """One servo period: the queued requests, then what the session says."""
        while True:
            try:
                self._requests.get_nowait()()
            except queue.Empty:
                break
        with self.lock:
            cmd = self.session.tick(now_ns)
        if cmd.do is Do.ACTIVATE:
            self._activate(cmd.tare)
        elif cmd.do is Do.STOP:
            self.log.warn(f'servo stopped: {cmd.reason}')
            self._send_stop()
            self.on_change()
        elif cmd.do is Do.SERVO:
            self._servo(cmd.increment, cmd.start)
        elif cmd.do is Do.TARE:
            self._startup_tare()

    def _servo(self, increment: Sequence[float], start: bool) -> None:
        try:
            if start:
                self.rpc.command('ServoMoveStart')
                self.log.info('servo started')
                self.on_change()
            self.servo_calls += 1
            self.rpc.command('ServoCart', *servo_cart_params(increment, self.cmd_period_s))
        except ControllerRpcError as exc:
            self.rpc_errors += 1
            with self.lock:
                alarm = self.session.servo_failed(self.clock_ns(), exc)
            self._alarm(alarm)
            self.log.error(f'servo stopped: {exc}')
            self._send_stop()
            self.on_change()
            return
        with self.lock:
            self.session.rpc_succeeded()

    def _activate(self, tare: bool) -> Result:
        s = self.session
        try:
            got = self._run(activation_calls(s.cfg, tare))
        except ControllerRpcError as exc:
            self.rpc_errors += 1
            now = self.clock_ns()
            with self.lock:
                text, _new, alarm = s.activation_failed(now, exc)
            self._alarm(alarm)
            self._failed(self.activation_log, now, exc)
            self.on_change()
            return False, text
        version = got.get('GetSoftwareVersion')
        if version is not None and version != self.software_version:
            ip = got.get('GetControllerIP') or ['?']
            self.log.info(f'controller {ip[0]}: software {version}')
            self.software_version = version
        now = self.clock_ns()
        with self.lock:
            s.activation_done(now, tared=tare)
        outage = self.activation_log.recovered(now)
        if tare:
            self.log.info('F/T tared in the working pose (tare_at_start)')
        self.log.info(f'activated{" " + outage if outage else ""}: tool {s.cfg.tool_id} = '
                      f'{list(s.cfg.tool_coord)}, F/T in the tool frame, state every '
                      f'{s.cfg.state_period_ms} ms')
        self.on_change()
        return True, 'activated'

    def _startup_tare(self) -> None:
        s = self.session
        try:
            self._run(tare_calls(s.cfg))
        except ControllerRpcError as exc:
            self.rpc_errors += 1
            now = self.clock_ns()
            with self.lock:
                _text, _new, alarm = s.startup_tare_failed(now, exc)
            self._alarm(alarm)
            self._failed(self.tare_log, now, exc)
            self.on_change()
            return
        now = self.clock_ns()
        with self.lock:
            s.startup_tare_done(now)
        outage = self.tare_log.recovered(now)
        self.log.info('F/T tared in the working pose (tare_at_start)'
                      + (f', {outage}' if outage else ''))
        self.on_change()

    def _run(self, calls: Sequence[Call]) -> dict:
        return run_calls(calls, self.rpc, sleep=self.sleep, note=self.log.warn)

    def _send_stop(self) -> bool:
        """ServoMoveEnd then StopMotion, best effort (each failure logged, never raised)."""
        ok = True
        for call in STOP_CALLS:
            try:
                self.rpc.command(call.method, *call.params)
            except ControllerRpcError as exc:
                ok = False
                self._rpc_failed(exc)
                self._error_once(call.method, f'{exc}')
        return ok

    def _rpc_failed(self, exc: ControllerRpcError) -> None:
        self.rpc_errors += 1
        with self.lock:
            alarm = self.session.rpc_failed(self.clock_ns(), exc)
        self._alarm(alarm)

    # ------------------------------------------------------------------ requests
    def _do_enable(self) -> Result:
        with self.lock:
            d = self.session.request_enable(self.clock_ns())
        if not d.ok:
            self.log.warn(f'fr5/enable refused: {d.message}')
            return False, d.message
        if d.stop_first:
            self._send_stop()
        return self._activate(d.tare)

    def _do_disable(self) -> Result:
        self._send_stop()
        try:
            self.rpc.command('RobotEnable', 0)
        except ControllerRpcError as exc:
            self._rpc_failed(exc)
            return False, str(exc)
        self.on_change()
        return True, 'servo stopped, robot disabled; fr5/enable true to re-activate'

    def _do_stop(self, was_servoing: bool) -> Result:
        ok = self._send_stop()
        self.on_change()
        if not ok:
            return False, 'stop sent, but the controller did not confirm it (see log)'
        return True, ('servo stopped' if was_servoing else 'not servoing; motion stopped') + \
            '; fr5/enable true to resume'

    def _do_tare(self) -> Result:
        with self.lock:
            d = self.session.request_tare(self.clock_ns())
        if not d.ok:
            return False, d.message
        try:
            self._run(tare_calls(self.session.cfg))
        except ControllerRpcError as exc:
            self.rpc_errors += 1
            with self.lock:
                alarm = self.session.tare_failed(self.clock_ns(), exc)
            self._alarm(alarm)
            return False, str(exc)
        with self.lock:
            self.session.tare_done(self.clock_ns())
        self.log.info('F/T sensor tared')
        return True, 'F/T sensor tared'

    # ------------------------------------------------------------------ logging
    def _failed(self, failures: FailureLog, t_ns: int, exc: ControllerRpcError) -> None:
        """An activation or start-up tare failed: the throttled line, WARN while the channel
        is in doubt, ERROR when the controller answered and refused."""
        level = WARN if link_in_doubt(exc) else ERROR
        retry = self.session.cfg.activation_backoff_max_s
        emit(self.log, failures.failed(t_ns, _failure_kind(exc),
                                       f'failed at {exc}; retrying every <= {retry:g} s',
                                       level=level))

    def _alarm(self, text: str) -> None:
        if text:
            self.alarms.append(text)
            self.log.error(text)

    def _error_once(self, key: str, text: str) -> None:
        now = self.clock_ns()
        last = self._last_logged.get(key)
        if last is None or now - last >= self.REPEAT_LOG_S * 1e9:
            self._last_logged[key] = now
            self.log.error(text)
