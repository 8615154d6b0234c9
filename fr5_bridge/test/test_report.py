"""The throttled log of a repeating failure, time by hand."""

from __future__ import annotations

import pytest

from fr5_bridge.report import ERROR, WARN, FailureLog, LogLine, emit

S = 1_000_000_000


def test_one_line_per_change_then_a_reminder_per_period() -> None:
    f = FailureLog('state link 10.0.0.2:20004', reminder_s=30.0)
    assert not f.failing
    first = f.failed(0, 'refused', 'connect failed (refused)')
    assert first == LogLine(WARN, 'state link 10.0.0.2:20004: connect failed (refused)')
    lines = [f.failed(t * S, 'refused', 'connect failed (refused)') for t in range(2, 61, 2)]
    said = [line for line in lines if line is not None]
    assert len(said) == 2                               # at 30 s and 60 s, not 30 lines
    assert said[0] == LogLine(WARN, 'state link 10.0.0.2:20004: still failing after 30 s, '
                                    '16 attempts: connect failed (refused)')
    assert f.failing and f.attempts == 31
    changed = f.failed(61 * S, 'timeout', 'connect failed (timed out)')
    assert changed is not None and changed.level == WARN
    assert changed.text.endswith('connect failed (timed out) (failing for 61 s, 32 attempts)')
    assert f.failed(62 * S, 'timeout', 'connect failed (timed out)') is None
    assert f.recovered(70 * S) == 'after 70 s and 33 failed attempts'
    assert not f.failing and f.recovered(71 * S) == ''
    assert f.failed(80 * S, 'timeout', 'x') is not None       # a new outage: said at once


def test_the_opening_event_is_not_an_attempt_and_levels_are_the_callers() -> None:
    f = FailureLog('activation', reminder_s=1.0)
    line = f.failed(0, 'lost', 'link lost', attempt=False)
    assert line is not None and f.attempts == 0
    line = f.failed(S // 2, 'code', 'RobotEnable returned 14', level=ERROR)
    assert line == LogLine(ERROR, 'activation: RobotEnable returned 14 (failing for 0.5 s, '
                                  '1 attempt)')
    assert f.recovered(2 * S) == 'after 2.0 s and 1 failed attempt'


def test_emit_calls_the_level_and_skips_none() -> None:
    got = []

    class Log:
        def info(self, text): got.append(('info', text))

        def warn(self, text): got.append(('warn', text))

        def error(self, text): got.append(('error', text))

    emit(Log(), None)
    emit(Log(), LogLine(WARN, 'a'))
    emit(Log(), LogLine(ERROR, 'b'))
    assert got == [('warn', 'a'), ('error', 'b')]


def test_reminder_period_must_be_positive() -> None:
    with pytest.raises(ValueError):
        FailureLog('x', reminder_s=0.0)
