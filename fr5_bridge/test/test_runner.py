"""The servo thread's I/O without sockets or rclpy: a fake controller port, time by hand."""

from __future__ import annotations

from fr5_bridge.client import LinkEvent
from fr5_bridge.errors import RpcCallError, RpcLinkError, RpcTimeout
from fr5_bridge.protocol import RobotState
from fr5_bridge.runner import SessionRunner
from fr5_bridge.servo import ServoLimits
from fr5_bridge.session import HELD_RESTART, BridgeSession, SessionConfig

MS = 1_000_000
UP = (0.0, 0.0, 0.002, 0.0, 0.0, 0.0)


class Port:
    def __init__(self) -> None:
        self.calls: list[str] = []
        self.fail: dict[str, Exception] = {}

    def command(self, method, *params) -> None:
        self.calls.append(method)
        if method in self.fail:
            raise self.fail[method]

    def get(self, method, *params) -> list:
        self.command(method, *params)
        return ['x']


def _runner(log):
    clock = [0]
    port = Port()
    r = SessionRunner(BridgeSession(SessionConfig(), ServoLimits()), port, 0.008, log,
                      clock_ns=lambda: clock[0], sleep=lambda s: None)
    return r, port, log, clock


def _period(r, clock, **frame) -> None:
    clock[0] += 8 * MS
    r.on_state(RobotState(tool_id=1, enable_state=1, servo_cmd_count=0, **frame), clock[0])
    r.on_command(UP, clock[0])
    r.tick(clock[0])


def test_activation_then_servo_then_a_timeout_stops_and_retries(log_lines) -> None:
    r, port, log, clock = _runner(log_lines)
    r.on_link(LinkEvent(0, True))
    _period(r, clock)
    assert port.calls[0] == 'GetControllerIP' and port.calls[-2:] == ['FT_SetZero'] * 2
    assert r.session.activated and ('info', 'F/T tared in the working pose (tare_at_start)') \
        in log.lines
    port.calls.clear()
    _period(r, clock)
    _period(r, clock)
    assert port.calls == ['ServoMoveStart', 'ServoCart', 'ServoCart']
    port.fail['ServoCart'] = RpcTimeout('ServoCart', 0.2)
    port.calls.clear()
    _period(r, clock)
    assert port.calls == ['ServoCart', 'ServoMoveEnd', 'StopMotion']
    assert not r.session.activated and r.rpc_errors == 1 and not r.alarms
    del port.fail['ServoCart']
    for _ in range(30):                                   # the 200 ms back-off, then again
        _period(r, clock)
    assert 'GetControllerIP' in port.calls[3:] and r.session.activated


def test_a_refused_servo_call_is_a_restart_alarm_and_enable_is_refused(log_lines) -> None:
    r, port, log, clock = _runner(log_lines)
    r.on_link(LinkEvent(0, True))
    for _ in range(3):
        _period(r, clock)
    port.fail['ServoCart'] = RpcLinkError('ServoCart', 'refused', refused=True)
    _period(r, clock)
    assert len(r.alarms) == 1 and ('error', r.alarms[0]) in log.lines
    assert r.session.held == HELD_RESTART
    ok, msg = r._do_enable()
    assert not ok and 'fr5/tare' in msg
    ok, msg = r._do_tare()
    assert ok and r.session.tare_valid
    ok, msg = r._do_enable()
    assert ok and r.session.activated and r.session.held == ''


def test_stop_failures_are_logged_once_a_second(log_lines) -> None:
    r, port, log, clock = _runner(log_lines)
    port.fail['ServoMoveEnd'] = RpcCallError('ServoMoveEnd', 14)
    for _ in range(5):
        assert not r._send_stop()
    assert sum(1 for level, text in log.lines if 'ServoMoveEnd' in text) == 1
    clock[0] += 1_000 * MS
    r._send_stop()
    assert sum(1 for level, text in log.lines if 'ServoMoveEnd' in text) == 2


def _activation_lines(log) -> list[tuple[str, str]]:
    return [(level, text) for level, text in log.lines if 'activation' in text]


def test_a_refused_activation_is_a_warning_with_a_reminder_then_recovery_is_info(log_lines) -> None:
    """A wrong rpc_port (or the controller software not up): the activation is retried with
    back-off; the log gets one warning, then a reminder about every REMINDER_S that says for how
    long and how many attempts, and one INFO line when it succeeds."""
    import re

    r, port, log, clock = _runner(log_lines)
    r.on_link(LinkEvent(0, True))
    port.fail['GetControllerIP'] = RpcLinkError('GetControllerIP', 'ConnectionRefusedError: '
                                                '[Errno 111] Connection refused', refused=True)
    for _ in range(int(75_000 / 8)):                       # 75 s of servo periods
        _period(r, clock)
    attempts = port.calls.count('GetControllerIP')
    lines = _activation_lines(log)
    assert attempts > 30 and not r.session.activated
    assert {level for level, _ in lines} == {'warn'}, lines
    assert 2 <= len(lines) <= 4, lines                     # the first, reminders at ~30, 60 s
    reminder = lines[1][1]
    m = re.search(r'(\d+) s\b.*?(\d+) attempts', reminder)
    assert m, reminder
    assert 25 <= int(m.group(1)) <= 35 and 10 <= int(m.group(2)) <= attempts, reminder
    assert 'refused' in reminder
    del port.fail['GetControllerIP']
    for _ in range(300):
        _period(r, clock)
    assert r.session.activated
    up = [text for level, text in log.lines if level == 'info' and text.startswith('activated')]
    assert up and re.search(r'after \d+ s.*\d+ failed attempts', up[0]), up


def test_an_activation_the_controller_refuses_is_an_error_once_per_change(log_lines) -> None:
    """The controller answers, with an error code: the robot is reachable but unusable, an
    ERROR; repeated, it is not logged again until it changes."""
    r, port, log, clock = _runner(log_lines)
    port.fail['RobotEnable'] = RpcCallError('RobotEnable', 14)
    for _ in range(int(10_000 / 8)):
        _period(r, clock)
    assert port.calls.count('RobotEnable') > 3
    lines = _activation_lines(log)
    assert [level for level, _ in lines] == ['error'], lines
    port.fail['RobotEnable'] = RpcTimeout('RobotEnable', 0.2)
    for _ in range(int(5_000 / 8)):
        _period(r, clock)
    lines = _activation_lines(log)
    assert [level for level, _ in lines] == ['error', 'warn'], lines
    assert 'no reply' in lines[1][1]
