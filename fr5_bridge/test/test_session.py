"""The session core without sockets or rclpy: e-stop latch and consent, activation back-off and
retry, the firmware fallback, tare gating, controller-restart detection, and a state machine
that never sees motion after an e-stop or a restart without the operator's consent."""

from __future__ import annotations

import math

import pytest
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, precondition, rule

from fr5_bridge.errors import RpcCallError, RpcFault, RpcLinkError, RpcTimeout
from fr5_bridge.protocol import RobotState
from fr5_bridge.servo import ServoLimits
from fr5_bridge.session import (
    HELD_DISABLED,
    HELD_ESTOP,
    HELD_RESTART,
    HELD_STOPPED,
    HELD_ZERO,
    RESTART_MAIN_CODE,
    ZERO_SUB_CODE,
    BridgeSession,
    Call,
    Do,
    Fingerprint,
    SessionConfig,
    activation_calls,
    restart_evidence,
    run_calls,
    tare_calls,
)
from rus_common.payload import GravityCompensator, Payload, tool_rotation

MS = 1_000_000
PERIOD = 8 * MS
CFG = SessionConfig()
LIM = ServoLimits()
UP = (0.0, 0.0, 0.002, 0.0, 0.0, 0.0)          # 2 mm/s along the beam
TOOL = CFG.tool_id


def frame(**kw) -> RobotState:
    base = dict(tool_id=TOOL, enable_state=1, servo_cmd_count=0)
    base.update(kw)
    return RobotState(**base)


class Rig:
    """A session stepped by hand: ``t`` advances, frames and commands arrive every period."""

    def __init__(self, cfg: SessionConfig = CFG) -> None:
        self.s = BridgeSession(cfg, LIM)
        self.t = 0
        self.servo_count = 0
        self.published: list[bool] = []

    def feed(self, **kw) -> bool:
        kw.setdefault('servo_cmd_count', self.servo_count)
        v = self.s.on_state(frame(**kw), self.t)
        self.published.append(v.publish_wrench)
        return v.publish_wrench

    def period(self, twist=UP, **frame_kw):
        """One servo period: a frame, a command, the tick; the tick's command is returned."""
        self.t += PERIOD
        self.feed(**frame_kw)
        if twist is not None:
            self.s.on_command(twist, self.t)
        cmd = self.s.tick(self.t)
        if cmd.do is Do.SERVO:
            self.servo_count += 1
        return cmd

    def up(self) -> Rig:
        """Link up, activated (with the start-up tare), servoing."""
        self.s.on_link(self.t, up=True)
        cmd = self.period()
        assert cmd.do is Do.ACTIVATE and cmd.tare == CFG.tare_at_start
        self.s.activation_done(self.t, tared=cmd.tare)
        assert self.period().do is Do.SERVO
        return self


# ---------------------------------------------------------------------- activation calls
class FakePort:
    """A controller's XML-RPC face: records calls; ``refuse`` maps (method, n_params) to an
    exception to raise."""

    def __init__(self, refuse: dict | None = None) -> None:
        self.calls: list[tuple[str, tuple]] = []
        self.refuse = refuse or {}

    def _call(self, method: str, params: tuple):
        self.calls.append((method, params))
        exc = self.refuse.get((method, len(params)))
        if exc is not None:
            raise exc

    def command(self, method, *params) -> None:
        self._call(method, params)

    def get(self, method, *params) -> list:
        self._call(method, params)
        return ['value']


def _run(calls, port):
    notes: list[str] = []
    slept: list[float] = []
    out = run_calls(calls, port, sleep=slept.append, note=notes.append)
    return out, notes, slept


def test_activation_sequence_and_start_up_tare() -> None:
    port = FakePort()
    out, notes, slept = _run(activation_calls(CFG, tare=True), port)
    assert [m for m, _ in port.calls] == [
        'GetControllerIP', 'GetSoftwareVersion', 'ResetAllError', 'Mode', 'RobotEnable',
        'SetToolCoord', 'FT_SetRCS', 'SetRobotRealtimeStateSamplePeriod', 'StopMotion',
        'ServoMoveEnd', 'FT_SetZero', 'FT_SetZero']
    assert port.calls[5][1] == (1, [0.0, 0.0, 185.0, 0.0, 0.0, 0.0], 0, 0, 0, 0)
    assert [p for m, p in port.calls if m == 'FT_SetZero'] == [(0,), (1,)]
    assert slept == [CFG.tare_settle_s] and not notes
    assert out == {'GetControllerIP': ['value'], 'GetSoftwareVersion': ['value']}
    assert 'FT_SetZero' not in [c.method for c in activation_calls(CFG, tare=False)]


def test_firmware_fallback_uses_the_older_form_on_fault_502_only() -> None:
    old = FakePort({('SetToolCoord', 6): RpcFault('SetToolCoord', -502, 'arity'),
                    ('FT_SetRCS', 2): RpcFault('FT_SetRCS', -502, 'arity')})
    _, notes, _ = _run(activation_calls(CFG, tare=False), old)
    tool = [p for m, p in old.calls if m == 'SetToolCoord']
    assert [len(p) for p in tool] == [6, 4] and tool[1] == tool[0][:4]
    assert [p for m, p in old.calls if m == 'FT_SetRCS'] == [(0, [0.0] * 6), (0,)]
    assert len(notes) == 2 and '6-argument form refused, using 4' in notes[0]
    # Any other fault, and a call without an older form, fails the sequence.
    for exc in (RpcFault('SetToolCoord', -506, 'unknown'), RpcCallError('SetToolCoord', 4)):
        port = FakePort({('SetToolCoord', 6): exc})
        with pytest.raises(type(exc)):
            _run(activation_calls(CFG, tare=False), port)
        assert port.calls[-1][0] == 'SetToolCoord'         # nothing after it
    with pytest.raises(RpcFault):
        _run([Call('Mode', (0,))], FakePort({('Mode', 1): RpcFault('Mode', -502, 'x')}))


def test_an_optional_call_may_fail_but_not_for_a_lost_link() -> None:
    port = FakePort({('GetSoftwareVersion', 0): RpcFault('GetSoftwareVersion', -506, 'x')})
    out, notes, _ = _run(activation_calls(CFG, tare=False), port)
    assert 'GetSoftwareVersion' not in out and 'not required' in notes[0]
    assert port.calls[-1][0] == 'ServoMoveEnd'
    gone = FakePort({('GetSoftwareVersion', 0): RpcTimeout('GetSoftwareVersion', 0.2)})
    with pytest.raises(RpcTimeout):
        _run(activation_calls(CFG, tare=False), gone)


# ---------------------------------------------------------------------- activation, back-off
def test_first_activation_runs_before_any_frame_later_ones_need_a_good_link() -> None:
    r = Rig()
    assert r.s.tick(0).do is Do.ACTIVATE                 # no link yet: the liveness probe decides
    r.s.activation_done(0, tared=True)
    r.s.on_link(0, up=True)
    assert r.period().do is Do.SERVO
    r.s.on_link(r.t, up=False)                           # link lost: the session ends
    r.t += PERIOD
    cmd = r.s.tick(r.t)
    assert cmd.do is Do.STOP and cmd.reason == 'state_link_lost' and not r.s.activated
    r.t += 100 * PERIOD
    assert r.s.tick(r.t).do is Do.NOTHING                # no activation without a good link
    r.s.on_link(r.t, up=True)
    assert r.period().do is Do.ACTIVATE                  # fresh frames: activate again


def test_activation_retries_back_off_and_reset_on_success() -> None:
    r = Rig()
    r.s.on_link(0, up=True)
    starts = []
    for _ in range(7):
        while r.period().do is not Do.ACTIVATE:
            pass
        starts.append(r.t)
        text, new, alarm = r.s.activation_failed(r.t, RpcCallError('RobotEnable', 14))
        assert 'activation failed at RobotEnable' in text and not alarm
    gaps_ms = [(b - a) // MS for a, b in zip(starts, starts[1:], strict=False)]
    # 0.2 s doubling to 2 s, rounded up to the next 8 ms period.
    assert gaps_ms == [200, 400, 800, 1600, 2000, 2000]
    assert r.s.activation_failed(r.t, RpcCallError('RobotEnable', 14))[1] is False   # same text
    r.t += 3 * 10 ** 9
    while r.period().do is not Do.ACTIVATE:
        pass
    r.s.activation_done(r.t, tared=True)
    r.s.servo_failed(r.t, RpcCallError('ServoCart', 14))
    t_fail = r.t
    while r.period().do is not Do.ACTIVATE:
        pass
    assert (r.t - t_fail) // MS == 200                   # back to the minimum after a success


def test_a_servo_timeout_ends_the_session_and_marks_the_link_in_doubt() -> None:
    r = Rig().up()
    assert r.s.servo_failed(r.t, RpcTimeout('ServoCart', 0.2)) == ''
    assert not r.s.activated and not r.s.rpc_ok and not r.s.connected(r.t)
    assert r.s.watchdog.reason.startswith('rpc: ServoCart')
    r.s.rpc_failed(r.t, RpcCallError('ServoMoveEnd', 14))   # an answer: the channel works
    assert r.s.rpc_ok


# ---------------------------------------------------------------------- e-stop and consent
def test_estop_latches_and_only_enable_resumes() -> None:
    r = Rig().up()
    assert r.period(estop=True).do is Do.STOP
    assert r.s.held == HELD_ESTOP
    for _ in range(50):                                   # released: still held
        assert r.period().do is Do.NOTHING
    assert r.s.watchdog.reason == HELD_ESTOP
    d = r.s.request_enable(r.t)
    assert d.ok and d.activate and not d.tare and not d.stop_first
    r.s.activation_done(r.t, tared=False)
    assert r.period().do is Do.SERVO


def test_a_one_frame_estop_between_ticks_is_latched() -> None:
    r = Rig().up()
    r.t += MS
    r.feed(estop=True)                                    # seen only by the reader thread
    r.t += MS
    r.feed(estop=False)
    assert r.period().do is Do.STOP and r.s.held == HELD_ESTOP


def test_consent_while_the_estop_is_still_pressed_does_not_move() -> None:
    r = Rig().up()
    r.period(estop=True)
    d = r.s.request_enable(r.t)                           # consent, but still pressed
    assert d.ok
    r.s.activation_failed(r.t, RpcCallError('ResetAllError', 14))
    for _ in range(300):
        assert r.period(estop=True).do is Do.NOTHING
    assert r.s.held == HELD_ESTOP                         # the next frame latched it again


@pytest.mark.parametrize('request_hold', ['stop', 'disable'])
def test_operator_holds_need_enable(request_hold: str) -> None:
    r = Rig().up()
    was = (r.s.request_stop if request_hold == 'stop' else r.s.request_disable)(r.t)
    assert was and r.s.held == (HELD_STOPPED if request_hold == 'stop' else HELD_DISABLED)
    for _ in range(100):
        assert r.period().do is Do.NOTHING
    assert r.s.request_enable(r.t).ok
    r.s.activation_done(r.t, tared=False)
    assert r.period().do is Do.SERVO


def test_a_fault_cleared_elsewhere_reactivates_without_consent() -> None:
    r = Rig().up()
    assert r.period(main_code=1, sub_code=22).do is Do.STOP
    assert r.period(main_code=1, sub_code=22).do is Do.NOTHING and not r.s.activated
    assert r.period().do is Do.ACTIVATE                   # cleared on the pendant


# ---------------------------------------------------------------------- tare gating
def test_no_wrench_before_the_start_up_tare_nor_from_frames_sampled_before_it() -> None:
    r = Rig()
    r.s.on_link(0, up=True)
    assert not r.feed()
    cmd = r.period()
    assert cmd.do is Do.ACTIVATE and cmd.tare
    assert not r.published[-1]
    t_done = r.t + 3 * MS
    r.s.activation_done(t_done, tared=True)
    r.t = t_done + PERIOD                                 # still on the wire (2 periods)
    assert not r.feed()
    r.t = t_done + 2 * PERIOD
    assert r.feed()


def test_without_tare_at_start_the_wrench_flows_at_once() -> None:
    r = Rig(SessionConfig(tare_at_start=False))
    assert r.feed()
    assert r.s.tick(0) == r.s.tick(0)._replace(do=Do.ACTIVATE, tare=False)


def test_tare_is_refused_while_servoing_and_withholds_the_wrench_while_it_runs() -> None:
    r = Rig().up()
    r.t += 3 * PERIOD
    d = r.s.request_tare(r.t)
    assert not d.ok and 'fr5/stop' in d.message
    r.s.request_stop(r.t)
    assert r.s.request_tare(r.t).ok
    assert not r.feed()                                   # the zero is removed meanwhile
    r.s.tare_done(r.t)
    r.t += 2 * PERIOD
    assert r.feed()


def test_a_failed_tare_leaves_the_zero_unknown_until_one_succeeds() -> None:
    r = Rig().up()
    r.s.request_stop(r.t)
    r.s.request_tare(r.t)
    r.s.tare_failed(r.t, RpcTimeout('FT_SetZero', 0.2))
    r.t += 10 * PERIOD
    assert not r.feed()
    d = r.s.request_enable(r.t)
    assert not d.ok and 'the tare failed' in d.message and 'fr5/tare' in d.message
    r.s.request_tare(r.t)
    r.s.tare_done(r.t)
    assert r.s.request_enable(r.t).ok


# ---------------------------------------------------------------------- gravity compensation
DOWN = (-497.0, -102.0, 292.0, 180.0, 0.0, 90.0)      # probe pointing down
TILTED = (-497.0, -102.0, 292.0, 160.0, 0.0, 90.0)    # 20 deg about base x


def test_the_wrench_is_compensated_against_the_pose_of_each_tare() -> None:
    probe = Payload(0.3, (0.0, 0.0, -0.0875))
    cfg = SessionConfig(payload=probe)
    r = Rig(cfg)
    r.s.on_link(0, up=True)
    assert r.period(tcp_pose=DOWN).do is Do.ACTIVATE
    r.s.activation_done(r.t, tared=True)
    r.t += 2 * PERIOD
    zero = (0.0,) * 6
    v = r.s.on_state(frame(tcp_pose=DOWN, ft=zero), r.t)      # the tare pose
    assert v.publish_wrench and v.wrench == pytest.approx(zero, abs=1e-12)
    # Tilted 20 deg: the tared reading holds the weight's change, the published wrench not.
    weight = GravityCompensator(probe)
    weight.set_tare(tool_rotation(DOWN))
    change = weight.correction(tool_rotation(TILTED))
    assert math.hypot(*change[:3]) == pytest.approx(2 * 0.3 * 9.80665 * math.sin(math.radians(10)))
    contact = (0.0, 0.0, 2.0, 0.0, 0.0, 0.0)
    tared = tuple(c + d for c, d in zip(contact, change, strict=True))
    r.t += PERIOD
    v = r.s.on_state(frame(tcp_pose=TILTED, ft=tared), r.t)
    assert v.wrench == pytest.approx(contact, abs=1e-12)
    # fr5/tare in the tilted pose: the newest frame when it completes gives the reference,
    # even when the arm moves away before the first frame sampled after it.
    r.s.request_stop(r.t)
    assert r.s.request_tare(r.t).ok
    assert not r.s.on_state(frame(tcp_pose=TILTED, ft=tared), r.t).publish_wrench
    r.s.tare_done(r.t)
    r.t += 2 * PERIOD
    back = tuple(-c for c in change)
    v = r.s.on_state(frame(tcp_pose=DOWN, ft=back), r.t)
    assert v.publish_wrench and v.wrench == pytest.approx(zero, abs=1e-12)
    # A tare long after the last frame (link down): the first frame sampled after it.
    r.s.request_tare(r.t)
    r.t += 10 * PERIOD
    r.s.tare_done(r.t)
    assert not r.s.gravity.ready
    r.t += 2 * PERIOD
    assert r.s.on_state(frame(tcp_pose=DOWN, ft=zero), r.t).wrench == pytest.approx(zero)
    assert r.s.gravity.tare_rotation == tool_rotation(DOWN)


def test_without_a_payload_or_a_tare_the_wrench_passes_as_it_is() -> None:
    ft = (0.1, 0.2, 0.3, 0.01, 0.02, 0.03)
    r = Rig(SessionConfig(tare_at_start=False, payload=Payload(0.3, (0.0, 0.0, -0.09))))
    assert r.s.on_state(frame(tcp_pose=TILTED, ft=ft), 0).wrench == ft   # zero's pose unknown
    r = Rig().up()
    assert r.s.gravity is None
    assert r.s.on_state(frame(tcp_pose=TILTED, ft=ft), r.t + 3 * PERIOD).wrench == ft


# ---------------------------------------------------------------------- controller restart
def test_the_start_up_tare_waits_for_a_first_frame_and_no_servo_runs_before_it() -> None:
    r = Rig()
    r.s.on_link(0, up=True)
    cmd = r.s.tick(0)                                    # no frame yet: activate without it
    assert cmd.do is Do.ACTIVATE and not cmd.tare
    r.s.activation_done(0, tared=False)
    r.s.on_command(UP, 0)
    assert r.period().do is Do.TARE                      # a frame, no zero in force: tare,
    assert r.period().do is Do.TARE                      # and no servo before it
    r.s.tare_done(r.t)
    for _ in range(3):
        cmd = r.period()
    assert cmd.do is Do.SERVO and r.published[-1]


def test_a_failed_start_up_tare_ends_the_session_and_retries_with_the_activation() -> None:
    r = Rig()
    r.s.on_link(0, up=True)
    r.s.activation_done(0, tared=r.s.tick(0).tare)
    assert r.period().do is Do.TARE
    r.s.startup_tare_failed(r.t, RpcTimeout('FT_SetZero', 0.5))
    assert not r.s.activated and not r.s.tare_valid
    cmds = [r.period() for _ in range(200)]
    assert all(c.do is not Do.SERVO for c in cmds)
    assert any(c.do is Do.ACTIVATE and c.tare for c in cmds)     # after the back-off


def test_a_zero_in_force_at_start_up_is_a_hold_not_a_tare() -> None:
    """A bridge restarted after a crash, the probe pressing 3 N: the controller's zero (taken
    by the last session) hides it; a new tare would too. Hold until a tare in the air."""
    r = Rig()
    r.s.on_link(0, up=True)
    r.s.activation_done(0, tared=r.s.tick(0).tare)
    r.t += PERIOD
    v = r.s.on_state(frame(ft_raw=(0.0, 0.0, 3.0, 0.0, 0.0, 0.0),
                           ft=(0.0, 0.0, 0.01, 0.0, 0.0, 0.0)), r.t)
    assert 'did not take' in v.alarm and 'fr5/tare' in v.alarm and not v.publish_wrench
    for _ in range(100):
        cmd = r.period(ft_raw=(0.0, 0.0, 3.0, 0.0, 0.0, 0.0))
        assert cmd.do in (Do.NOTHING, Do.STOP), cmd
        assert not r.published[-1]
    assert r.s.held == HELD_ZERO and r.s.status_codes() == (RESTART_MAIN_CODE, ZERO_SUB_CODE)
    r.s.request_stop(r.t)                                # a weaker hold does not replace it
    assert r.s.held == HELD_ZERO
    d = r.s.request_enable(r.t)
    assert not d.ok and 'fr5/tare' in d.message
    assert r.s.request_tare(r.t).ok                      # lifted by the operator, tared
    r.s.tare_done(r.t)
    d = r.s.request_enable(r.t)
    assert d.ok and not d.tare
    r.s.activation_done(r.t, tared=False)
    assert r.s.status_codes() == (0, 0)
    for _ in range(3):
        cmd = r.period()
    assert cmd.do is Do.SERVO and r.published[-1]


def test_restart_evidence_rules() -> None:
    assert restart_evidence(None, Fingerprint(0, 0), TOOL) == ''
    assert 'counter went back from 40 to 0' in restart_evidence(
        Fingerprint(TOOL, 40), Fingerprint(0, 0), TOOL)
    assert 'active tool went from 1 to 0' in restart_evidence(
        Fingerprint(TOOL, None), Fingerprint(0, None), TOOL)
    assert restart_evidence(Fingerprint(TOOL, 40), Fingerprint(TOOL, 52), TOOL) == ''
    assert restart_evidence(Fingerprint(0, 0), Fingerprint(0, 0), TOOL) == ''   # never ours


def _restart_detected(r: Rig) -> None:
    assert r.s.held == HELD_RESTART and r.s.restart_pending and not r.s.tare_valid
    assert r.s.status_codes() == (RESTART_MAIN_CODE, 1)


@pytest.mark.parametrize('how', ['state_refused', 'rpc_refused', 'counter_back', 'tool_lost'])
def test_a_restart_holds_motion_and_wrench_until_retare_then_consent(how: str) -> None:
    r = Rig().up()
    for _ in range(20):
        assert r.period().do is Do.SERVO
    assert r.feed()
    r.s.on_link(r.t, up=False)
    if how == 'state_refused':
        alarm = r.s.on_link(r.t + 100 * MS, up=False, refused=True)
    elif how == 'rpc_refused':
        alarm = r.s.rpc_failed(r.t, RpcLinkError('ServoCart', 'refused', refused=True))
    else:
        alarm = ''
    r.t += 300 * MS
    r.s.on_link(r.t, up=True)
    boot = dict(servo_cmd_count=0, tool_id=0)       # what a rebooted controller streams
    if how == 'counter_back':
        boot = dict(servo_cmd_count=0)              # (a controller that keeps its tool)
    elif how == 'tool_lost':
        boot = dict(servo_cmd_count=None, tool_id=0)   # (a frame without the counter)
    r.t += PERIOD
    v = r.s.on_state(frame(**boot), r.t)
    alarm = alarm or v.alarm
    assert 'controller restart detected' in alarm and 'fr5/tare' in alarm
    assert not v.publish_wrench
    _restart_detected(r)
    for _ in range(300):                                  # no motion, no activation, no wrench
        cmd = r.period(**boot)
        assert cmd.do in (Do.NOTHING, Do.STOP), cmd
        assert not r.published[-1]
    assert r.s.watchdog.reason == HELD_RESTART
    d = r.s.request_enable(r.t)                           # consent alone: refused
    assert not d.ok and 'fr5/tare' in d.message and 'restarted' in d.message
    assert r.s.request_tare(r.t).ok                       # the operator lifts and re-tares
    r.s.tare_done(r.t)
    r.t += 2 * PERIOD
    assert r.feed(**boot)
    assert r.period(**boot).do is Do.NOTHING              # tared, still held
    assert r.s.status_codes() == (RESTART_MAIN_CODE, 1)
    d = r.s.request_enable(r.t)
    assert d.ok and d.activate and not d.tare
    r.s.activation_done(r.t, tared=False)
    assert r.s.status_codes() == (0, 0)
    assert r.period().do is Do.SERVO


def test_a_network_loss_is_not_a_restart() -> None:
    r = Rig().up()
    for _ in range(10):
        r.period()
    r.s.on_link(r.t, up=False)
    r.t += PERIOD
    assert r.s.tick(r.t).do is Do.STOP
    r.s.rpc_failed(r.t, RpcTimeout('ServoCart', 0.2))       # timeouts, resets: not refusals
    r.s.rpc_failed(r.t, RpcLinkError('ServoCart', 'reset by peer'))
    r.t += 500 * MS
    r.s.on_link(r.t, up=True)
    v = r.s.on_state(frame(servo_cmd_count=r.servo_count), r.t)   # nothing forgotten
    assert not v.alarm and v.publish_wrench
    assert r.period().do is Do.ACTIVATE                   # re-activates by itself, as before
    assert not r.s.restart_pending and r.s.held == ''


def test_refusals_before_the_first_session_are_a_controller_not_up_yet() -> None:
    r = Rig()
    assert r.s.on_link(0, up=False, refused=True) == ''
    assert r.s.rpc_failed(0, RpcLinkError('GetControllerIP', 'refused', refused=True)) == ''
    assert r.s.held == '' and r.s.tick(0).do is Do.ACTIVATE
    r.s.activation_done(0, tared=True)                    # activated, but never streamed
    assert r.s.on_link(0, up=False, refused=True) == ''


def test_a_restart_is_reported_once_and_outranks_other_holds() -> None:
    r = Rig().up()
    first = r.s.on_link(r.t, up=False, refused=True)
    again = r.s.on_link(r.t + PERIOD, up=False, refused=True)
    assert first and not again and r.s.restarts == 1
    r.s.request_stop(r.t)
    r.s.request_disable(r.t)
    r.feed(estop=True)
    assert r.s.held == HELD_RESTART


def test_a_controller_fault_code_outranks_the_restart_code() -> None:
    r = Rig().up()
    r.s.on_link(r.t, up=False, refused=True)
    r.feed(main_code=2, sub_code=5)
    assert r.s.status_codes() == (2, 5)


# ---------------------------------------------------------------------- the state machine
_twist = st.tuples(*[st.floats(-0.02, 0.02)] * 6)


class NoMotionWithoutConsent(RuleBasedStateMachine):
    """Random frames, link events, RPC outcomes, commands and operator requests, with the
    activation running concurrently with the state reader (the node's threads). Whatever the
    order: after an e-stop frame or a detected restart, no servo step and no activation happen
    until the operator's accepted ``fr5/enable true``; after a restart, no wrench, servo step or
    activation until a tare has completed as well."""

    def __init__(self) -> None:
        super().__init__()
        self.s = BridgeSession(CFG, LIM)
        self.t = 0
        self.count = 0
        self.tool = 0
        self.pending: tuple[str, bool] | None = None    # an activation in flight: (why, tare)
        self.estop_since_consent = False
        self.restart_since_consent = False
        self.restart_since_tare = False
        self.restarts = 0
        self.zero_seen = False

    def _check(self, cmd) -> None:
        moving = cmd.do is Do.SERVO
        if self.estop_since_consent or self.restart_since_consent:
            assert not moving, (cmd, self.s.held)
            assert cmd.do is not Do.ACTIVATE, (cmd, self.s.held)
        if moving and any(cmd.increment):
            assert not (self.estop_since_consent or self.restart_since_consent)
        if self.restart_since_tare:                      # consent is not enough: re-tare too
            assert not moving and cmd.do is not Do.ACTIVATE, cmd

    def _seen_restart(self) -> None:
        if self.s.restarts > self.restarts:             # a new detection
            self.restarts = self.s.restarts
            self.restart_since_consent = self.restart_since_tare = True
        if self.s.zero_pending and not self.zero_seen:  # a zero it did not take: the same
            self.zero_seen = True
            self.restart_since_consent = self.restart_since_tare = True

    @rule(dt_ms=st.integers(1, 300), estop=st.booleans(), fault=st.booleans(),
          reboot=st.booleans(), zeroed=st.booleans())
    def state_frame(self, dt_ms: int, estop: bool, fault: bool, reboot: bool,
                    zeroed: bool) -> None:
        self.t += dt_ms * MS
        if reboot:                           # the controller streams its boot state from now
            self.count, self.tool = 0, 0
        # zeroed: the controller's F/T carries a zero (pressing 3 N raw, 0.2 N after it).
        ft = dict(ft_raw=(0.0, 0.0, 3.0, 0.0, 0.0, 0.0), ft=(0.0, 0.0, 0.2, 0.0, 0.0, 0.0)) \
            if zeroed else {}
        v = self.s.on_state(frame(estop=estop, main_code=int(fault), tool_id=self.tool,
                                  servo_cmd_count=self.count, **ft), self.t)
        if estop:
            self.estop_since_consent = True
        self._seen_restart()
        if self.restart_since_tare:
            assert not v.publish_wrench

    @rule(up=st.booleans(), refused=st.booleans())
    def link(self, up: bool, refused: bool) -> None:
        self.s.on_link(self.t, up, refused and not up)
        self._seen_restart()

    @rule(twist=_twist)
    def command(self, twist) -> None:
        self.s.on_command(twist, self.t)

    @precondition(lambda self: self.pending is None)
    @rule(dt_ms=st.integers(1, 50))
    def tick(self, dt_ms: int) -> None:
        self.t += dt_ms * MS
        cmd = self.s.tick(self.t)
        self._check(cmd)
        if cmd.do is Do.ACTIVATE:
            self.pending = ('auto', cmd.tare)
        elif cmd.do is Do.SERVO:
            self.count += 1
        elif cmd.do is Do.TARE:                          # the start-up tare, done at once
            assert not self.restart_since_tare, 'tared by itself after a restart or zero'
            self.s.startup_tare_done(self.t)


    @precondition(lambda self: self.pending is not None)
    @rule(ok=st.booleans(), refused=st.booleans())
    def finish_activation(self, ok: bool, refused: bool) -> None:
        _, tare = self.pending
        self.pending = None
        if ok:
            self.s.activation_done(self.t, tared=tare)
            if self.restart_since_tare:                  # detected while it ran: not counted
                assert not self.s.tare_valid and not self.s.activated
            self.tool = CFG.tool_id
        else:
            self.s.activation_failed(self.t, RpcLinkError('GetControllerIP', 'x',
                                                          refused=refused))
        self._seen_restart()

    @rule(refused=st.booleans())
    def servo_call_failed(self, refused: bool) -> None:
        self.s.servo_failed(self.t, RpcLinkError('ServoCart', 'x', refused=refused))
        self._seen_restart()

    @precondition(lambda self: self.pending is None)
    @rule()
    def enable(self) -> None:
        d = self.s.request_enable(self.t)
        if self.restart_since_tare:
            assert not d.ok, 'consent accepted before the re-tare'
        if d.ok:
            self.estop_since_consent = self.restart_since_consent = False
            self.pending = ('enable', d.tare)
        else:
            assert self.s.restart_pending or not self.s.tare_valid

    @rule(which=st.sampled_from(['stop', 'disable']))
    def hold(self, which: str) -> None:
        (self.s.request_stop if which == 'stop' else self.s.request_disable)(self.t)

    @precondition(lambda self: self.pending is None)
    @rule(ok=st.booleans())
    def tare(self, ok: bool) -> None:
        if not self.s.request_tare(self.t).ok:
            return
        if ok:
            self.s.tare_done(self.t)
            self.restart_since_tare = False
        else:
            self.s.tare_failed(self.t, RpcTimeout('FT_SetZero', 0.2))

    @invariant()
    def holds_are_consistent(self) -> None:
        if self.estop_since_consent or self.restart_since_consent:
            assert self.s.held in (HELD_ESTOP, HELD_RESTART, HELD_ZERO, HELD_DISABLED,
                                   HELD_STOPPED)


NoMotionWithoutConsent.TestCase.settings = settings(max_examples=300, stateful_step_count=60,
                                                    deadline=None)
test_no_motion_without_consent = NoMotionWithoutConsent.TestCase


def test_tare_calls_remove_then_take_the_zero() -> None:
    calls = tare_calls(CFG)
    assert [(c.method, c.params) for c in calls] == [('FT_SetZero', (0,)), ('FT_SetZero', (1,))]
    assert calls[0].settle_s == CFG.tare_settle_s
