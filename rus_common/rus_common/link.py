"""Connection state of one link and its reconnect back-off. Pure: no ROS, no I/O; time is
``t_ns`` (integer nanoseconds on one monotonic clock), passed in by the caller.

One implementation for every link of the stack: the Sonologger's serial IMU and frame source,
the FR5 bridge's state push (port 20004), and the bridge's activation retries (:class:`Backoff`
alone). The caller does the I/O and reports what happened; the monitor says when to try again
and returns a log line whenever the state changes.

States (:class:`LinkMonitor`):

- ``connecting``: never opened yet (start-up), retrying with back-off;
- ``waiting_for_data``: open, no valid sample yet in this session;
- ``connected``: valid samples flowing, first session;
- ``reconnected``: valid samples flowing again after at least one disconnect;
- ``disconnected``: the session ended (read error, peer gone, or no valid sample for
  ``data_timeout_s``); the caller closes and re-opens after the back-off.

The back-off doubles from ``backoff_min_s`` to ``backoff_max_s`` on each failed attempt (or
session without data) and returns to the minimum once data flows, so a link that streamed and
dropped is retried at once, and a dead one is not hammered.
"""

from __future__ import annotations

CONNECTING = 'connecting'
WAITING = 'waiting_for_data'
CONNECTED = 'connected'
RECONNECTED = 'reconnected'
DISCONNECTED = 'disconnected'
STREAMING = frozenset({CONNECTED, RECONNECTED})


class Backoff:
    """Exponential back-off between ``min_s`` and ``max_s``.

    :meth:`failed` schedules the next attempt one delay after ``t_ns`` and doubles the delay
    (up to the maximum); :meth:`reset` returns it to the minimum after a success.
    """

    def __init__(self, min_s: float, max_s: float) -> None:
        if not 0.0 < min_s <= max_s:
            raise ValueError(f'Backoff: need 0 < min_s <= max_s, got {min_s}, {max_s}')
        self.min_ns = int(min_s * 1e9)
        self.max_ns = int(max_s * 1e9)
        self.delay_ns = self.min_ns           # the delay the next failure will wait
        self.next_ns = 0                      # no attempt before this time

    def ready(self, t_ns: int) -> bool:
        return t_ns >= self.next_ns

    def failed(self, t_ns: int) -> int:
        """An attempt failed at ``t_ns``: wait the current delay, then double it. Returns the
        delay now waited [ns]."""
        waited = self.delay_ns
        self.next_ns = t_ns + waited
        self.delay_ns = min(2 * self.delay_ns, self.max_ns)
        return waited

    def reset(self) -> None:
        """A success: the next failure waits the minimum again."""
        self.delay_ns = self.min_ns

    def wait_s(self, t_ns: int) -> float:
        """Seconds from ``t_ns`` until the next attempt may start (0 when it may now)."""
        return max(0, self.next_ns - t_ns) * 1e-9


class LinkMonitor:
    """Tracks one link. The caller reports events; each returns a log line on a change of
    state (or None), and ``state`` / the counters feed the status topic."""

    def __init__(self, data_timeout_s: float = 0.5, backoff_min_s: float = 0.1,
                 backoff_max_s: float = 2.0) -> None:
        if not (data_timeout_s > 0.0 and 0.0 < backoff_min_s <= backoff_max_s):
            raise ValueError('LinkMonitor: need data_timeout_s > 0, 0 < backoff_min <= max')
        self.data_timeout_ns = int(data_timeout_s * 1e9)
        self.backoff = Backoff(backoff_min_s, backoff_max_s)
        self.state = CONNECTING
        self.is_open = False
        self.opens = 0                    # successful opens (sessions begun)
        self.disconnects = 0
        self.reconnects = 0
        self.open_failures = 0
        self.failures_in_row = 0          # failed opens since the last successful one
        self.last_error = ''
        self._opened_ns = 0
        self._last_data_ns = 0
        self._lost_ns: int | None = None

    def should_open(self, t_ns: int) -> bool:
        return not self.is_open and self.backoff.ready(t_ns)

    def opened(self, t_ns: int) -> str | None:
        self.is_open = True
        self.opens += 1
        self.failures_in_row = 0
        self._opened_ns = t_ns
        return self._set(WAITING)

    def open_failed(self, t_ns: int, why: str) -> str | None:
        self.open_failures += 1
        self.failures_in_row += 1
        self.last_error = why
        self.backoff.failed(t_ns)
        return None

    def lost(self, t_ns: int, why: str) -> str | None:
        """The session ended (read error or :meth:`timed_out`). The caller closes the port."""
        if not self.is_open:
            return None
        self.is_open = False
        self.last_error = why
        self.disconnects += 1
        if self.state in STREAMING:
            self._lost_ns = t_ns
            self.backoff.reset()
        self.backoff.failed(t_ns)
        return self._set(DISCONNECTED, why)

    def data(self, t_ns: int) -> str | None:
        """A valid sample arrived at ``t_ns``."""
        self._last_data_ns = t_ns
        if self.state in STREAMING:
            return None
        self.backoff.reset()
        if self.disconnects == 0:
            return self._set(CONNECTED)
        self.reconnects += 1
        down = '' if self._lost_ns is None else f' after {(t_ns - self._lost_ns) * 1e-9:.1f} s'
        self._lost_ns = None
        return self._set(RECONNECTED, f'streaming again{down}, reconnect {self.reconnects}')

    def timed_out(self, t_ns: int) -> bool:
        """Open, but no valid sample for ``data_timeout_s`` (since the last one or the open)."""
        if not self.is_open:
            return False
        return t_ns - max(self._last_data_ns, self._opened_ns) > self.data_timeout_ns

    @property
    def retry_in_s(self) -> float:
        """The delay the next failure will wait [s]."""
        return self.backoff.delay_ns * 1e-9

    def _set(self, state: str, why: str = '') -> str | None:
        if state == self.state:
            return None
        self.state = state
        return state + (f': {why}' if why else '')
