"""The log of a failure that repeats (a link that will not come up, an activation that keeps
failing): one line when it starts or changes, a reminder every ``reminder_s`` while it goes on
that says for how long and after how many attempts, and the outage for the INFO line of the
recovery. Not one line per retry.

Pure: no I/O, no ROS; time is ``t_ns`` (integer nanoseconds, one monotonic clock). The caller
logs the :class:`LogLine` it gets back (:func:`emit`) at the level it chose: WARN for a link that
is down or a port that answers wrongly (it may come up: an arm powered later), ERROR where the
controller answered and refused (reachable, and unusable as it is).
"""

from __future__ import annotations

import logging
from typing import NamedTuple, Protocol

INFO, WARN, ERROR = 'info', 'warn', 'error'
REMINDER_S = 30.0        # a failure that goes on is said again this often [s]
_NO_KIND = object()


class LogLine(NamedTuple):
    level: str           # INFO, WARN or ERROR: the name of the Log method
    text: str


class Log(Protocol):
    """What the bridge logs through: an rclpy logger, or :class:`StdLog`."""

    def info(self, text: str) -> None: ...

    def warn(self, text: str) -> None: ...

    def error(self, text: str) -> None: ...


class StdLog:
    """A :class:`Log` over a standard-library logger (components used without ROS)."""

    def __init__(self, logger: logging.Logger) -> None:
        self.logger = logger

    def info(self, text: str) -> None:
        self.logger.info(text)

    def warn(self, text: str) -> None:
        self.logger.warning(text)

    def error(self, text: str) -> None:
        self.logger.error(text)


def emit(log: Log, line: LogLine | None) -> None:
    if line is not None:
        getattr(log, line.level)(line.text)


def seconds(t_ns: int) -> str:
    """A duration for a log line: tenths under 10 s, whole seconds from there."""
    s = t_ns * 1e-9
    return f'{s:.1f} s' if s < 10.0 else f'{s:.0f} s'


def _attempts(n: int, failed: bool = False) -> str:
    return f'{n} {"failed " if failed else ""}attempt{"" if n == 1 else "s"}'


class FailureLog:
    """The log lines of one repeating failure of ``what`` ('state link 192.168.58.2:20004').

    :meth:`failed` for each failure, with a ``kind`` that stays the same while the failure is
    the same (a refused connect, a timeout, a port that sends something else) and the text
    that says it; :meth:`recovered` when it works again.
    """

    def __init__(self, what: str, reminder_s: float = REMINDER_S) -> None:
        if not reminder_s > 0.0:
            raise ValueError(f'reminder_s must be > 0, got {reminder_s}')
        self.what = what
        self.reminder_ns = int(reminder_s * 1e9)
        self.attempts = 0                 # failed attempts in the current outage
        self.since_ns: int | None = None  # when the current outage began
        self.kind: object = _NO_KIND
        self._said_ns = 0

    @property
    def failing(self) -> bool:
        return self.since_ns is not None

    def failed(self, t_ns: int, kind: object, text: str, *, level: str = WARN,
               attempt: bool = True) -> LogLine | None:
        """A failure at ``t_ns``; the line to log now, or None. ``attempt`` False: an event
        that begins the outage (a session that ended) rather than a try that failed."""
        if self.since_ns is None:
            self.since_ns, self.attempts, self.kind = t_ns, 0, _NO_KIND
        self.attempts += int(attempt)
        span = t_ns - self.since_ns
        if kind != self.kind:
            first = self.kind is _NO_KIND
            self.kind, self._said_ns = kind, t_ns
            streak = '' if first else f' (failing for {seconds(span)}, ' \
                                      f'{_attempts(self.attempts)})'
            return LogLine(level, f'{self.what}: {text}{streak}')
        if t_ns - self._said_ns >= self.reminder_ns:
            self._said_ns = t_ns
            return LogLine(level, f'{self.what}: still failing after {seconds(span)}, '
                                  f'{_attempts(self.attempts)}: {text}')
        return None

    def recovered(self, t_ns: int) -> str:
        """It works again at ``t_ns``: '' when nothing was failing, else 'after 12 s and 7
        failed attempts' for the caller's INFO line. The next failure is said at once."""
        if self.since_ns is None:
            return ''
        text = f'after {seconds(t_ns - self.since_ns)} and {_attempts(self.attempts, True)}'
        self.since_ns, self.attempts, self.kind = None, 0, _NO_KIND
        return text
