"""Servo core: twist -> tool-frame increments, caps, and the watchdog's transitions."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fr5_bridge.servo import (
    ZERO6,
    Health,
    ServoLimits,
    ServoWatchdog,
    Transition,
    limit_increment,
    twist_to_increment,
)

MS = 1_000_000
LIM = ServoLimits()
GOOD = Health(link_connected=True, state_age_s=0.004, rpc_ok=True, activated=True)


def test_twist_becomes_mm_and_deg_per_period() -> None:
    inc = twist_to_increment((0.0, 0.0, 0.002, 0.0, math.radians(5.0), 0.0), 0.008)
    assert inc == pytest.approx((0.0, 0.0, 0.016, 0.0, 0.04, 0.0))


def test_caps_and_rate_limit() -> None:
    fast = twist_to_increment((0.05, -0.05, 0.0, 1.0, 0.0, -1.0), LIM.cmd_period_s)
    prev = ZERO6
    seen = []
    for _ in range(15):
        prev = limit_increment(fast, prev, LIM)
        seen.append(prev)
    assert seen[0] == pytest.approx((0.008, -0.008, 0.0, 0.004, 0.0, -0.004))
    assert seen[-1] == pytest.approx((0.08, -0.08, 0.0, 0.04, 0.0, -0.04))   # capped


def _running(t_ns: int = 0) -> ServoWatchdog:
    wd = ServoWatchdog(LIM)
    wd.on_command((0, 0, 0.002, 0, 0, 0), t_ns)
    out = wd.step(t_ns, GOOD)
    assert out.transition is Transition.START and out.servo
    return wd


def test_waits_for_a_command_then_starts_and_ramps() -> None:
    wd = ServoWatchdog(LIM)
    assert wd.step(0, GOOD).reason == 'waiting_for_command'
    wd.on_command((0, 0, 0.002, 0, 0, 0), 1 * MS)
    first = wd.step(2 * MS, GOOD)
    assert first.transition is Transition.START and first.increment[2] == pytest.approx(0.008)
    second = wd.step(10 * MS, GOOD)
    assert second.transition is Transition.NONE and second.increment[2] == pytest.approx(0.016)
    assert wd.transitions == [(2 * MS, True, '')]


def test_stale_command_stops_once_and_only_a_new_command_resumes() -> None:
    wd = _running()
    assert wd.step(50 * MS, GOOD).servo                 # exactly at the timeout: still fresh
    out = wd.step(51 * MS, GOOD)
    assert (out.servo, out.transition, out.reason) == (False, Transition.STOP, 'cmd_timeout')
    assert out.increment == ZERO6
    again = wd.step(60 * MS, GOOD)
    assert again.transition is Transition.NONE and again.reason == 'cmd_timeout'
    wd.on_command((0, 0, 0.002, 0, 0, 0), 70 * MS)
    back = wd.step(71 * MS, GOOD)
    assert back.transition is Transition.START and back.increment[2] == pytest.approx(0.008)


@pytest.mark.parametrize(('change', 'reason'), [
    (dict(link_connected=False), 'state_link_lost'),
    (dict(state_age_s=0.06), 'state_stale'),
    (dict(state_age_s=math.inf), 'state_stale'),
    (dict(rpc_ok=False), 'rpc_error'),
    (dict(estop=True), 'estop'),
    (dict(safety_stop=True), 'safety_stop'),
    (dict(main_code=1, sub_code=22), 'controller_fault 1/22'),
    (dict(enabled=False), 'robot_disabled'),
    (dict(activated=False), 'waiting_for_activation'),
    (dict(held='stopped_by_operator'), 'stopped_by_operator'),
])
def test_every_condition_stops_servo_with_its_reason(change: dict, reason: str) -> None:
    wd = _running()
    wd.on_command((0, 0, 0.002, 0, 0, 0), 4 * MS)
    out = wd.step(8 * MS, GOOD._replace(**change))
    assert (out.servo, out.transition, out.reason) == (False, Transition.STOP, reason)
    assert wd.transitions[-1] == (8 * MS, False, reason)


def test_after_a_fault_the_commands_in_flight_do_not_restart_servo() -> None:
    wd = _running()
    wd.on_command((0, 0, 0.002, 0, 0, 0), 6 * MS)
    assert wd.step(8 * MS, GOOD._replace(estop=True)).transition is Transition.STOP
    # Released 2 ms later; the newest command (6 ms) is still within the timeout but older
    # than the stop, so it does not count.
    assert wd.step(10 * MS, GOOD).reason == 'waiting_for_fresh_command'
    wd.on_command((0, 0, 0.002, 0, 0, 0), 12 * MS)
    assert wd.step(16 * MS, GOOD).transition is Transition.START


def test_nonfinite_or_malformed_commands_are_rejected() -> None:
    wd = ServoWatchdog(LIM)
    assert not wd.on_command((0, 0, float('nan'), 0, 0, 0), 0)
    assert not wd.on_command((0, 0, 0), 0)
    assert wd.rejected_commands == 2 and wd.step(1, GOOD).reason == 'waiting_for_command'


def test_force_stop_marks_the_transition() -> None:
    wd = _running()
    assert wd.force_stop(3 * MS, 'rpc: ServoCart: returned error code 14')
    assert not wd.active and wd.reason.startswith('rpc:')
    assert not wd.force_stop(4 * MS, 'again')


_twists = st.tuples(*[st.floats(-1.0, 1.0)] * 6)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(_twists, st.booleans(), st.integers(1, 30)), min_size=1,
                max_size=60))
def test_increments_never_exceed_the_caps(seq: list) -> None:
    wd = ServoWatchdog(LIM)
    t = 0
    prev = ZERO6
    for twist, fresh, dt_ms in seq:
        t += dt_ms * MS
        if fresh:
            wd.on_command(twist, t)
        out = wd.step(t, GOOD)
        if not out.servo:
            assert out.increment == ZERO6 and not wd.active
            prev = ZERO6
            continue
        assert wd.command_age_s(t) <= LIM.cmd_timeout_s
        for i, (x, p) in enumerate(zip(out.increment, prev, strict=True)):
            cap, dcap = (LIM.max_step_mm, LIM.max_step_delta_mm) if i < 3 else \
                (LIM.max_step_deg, LIM.max_step_delta_deg)
            assert abs(x) <= cap + 1e-12 and abs(x - p) <= dcap + 1e-12
        prev = out.increment
