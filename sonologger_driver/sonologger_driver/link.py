"""Connection state of the IMU link: unplug is reported, replug is survived. Pure (t_ns args).

States:

- ``connecting``: never opened yet (start-up), retrying with back-off;
- ``waiting_for_data``: the port is open, no valid sample yet in this session;
- ``connected``: valid samples flowing, first session;
- ``reconnected``: valid samples flowing again after at least one disconnect;
- ``disconnected``: the session ended (read error, device gone, or no valid sample for
  ``data_timeout_s``); the port is closed and re-opened with exponential back-off.

The back-off doubles from ``backoff_min_s`` to ``backoff_max_s`` on each failed attempt (or
session without data) and returns to the minimum once data flows.
"""

from __future__ import annotations

CONNECTING = 'connecting'
WAITING = 'waiting_for_data'
CONNECTED = 'connected'
RECONNECTED = 'reconnected'
DISCONNECTED = 'disconnected'
STREAMING = frozenset({CONNECTED, RECONNECTED})


class LinkMonitor:
    """Tracks one link. The node calls the event methods; each returns a log line on a change of
    state (or None), and ``state`` / the counters feed the status topic."""

    def __init__(self, data_timeout_s: float = 0.5, backoff_min_s: float = 0.1,
                 backoff_max_s: float = 2.0) -> None:
        if not (data_timeout_s > 0.0 and 0.0 < backoff_min_s <= backoff_max_s):
            raise ValueError('LinkMonitor: need data_timeout_s > 0, 0 < backoff_min <= max')
        self.data_timeout_ns = int(data_timeout_s * 1e9)
        self.backoff_min_ns = int(backoff_min_s * 1e9)
        self.backoff_max_ns = int(backoff_max_s * 1e9)
        self.state = CONNECTING
        self.is_open = False
        self.disconnects = 0
        self.reconnects = 0
        self.open_failures = 0
        self.last_error = ''
        self._backoff_ns = self.backoff_min_ns
        self._next_open_ns = 0
        self._opened_ns = 0
        self._last_data_ns = 0
        self._lost_ns: int | None = None

    def should_open(self, t_ns: int) -> bool:
        return not self.is_open and t_ns >= self._next_open_ns

    def opened(self, t_ns: int) -> str | None:
        self.is_open = True
        self._opened_ns = t_ns
        return self._set(WAITING)

    def open_failed(self, t_ns: int, why: str) -> str | None:
        self.open_failures += 1
        self.last_error = why
        self._schedule(t_ns)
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
            self._backoff_ns = self.backoff_min_ns
        self._schedule(t_ns)
        return self._set(DISCONNECTED, why)

    def data(self, t_ns: int) -> str | None:
        """A valid sample arrived at ``t_ns``."""
        self._last_data_ns = t_ns
        if self.state in STREAMING:
            return None
        self._backoff_ns = self.backoff_min_ns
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
        return self._backoff_ns * 1e-9

    def _schedule(self, t_ns: int) -> None:
        self._next_open_ns = t_ns + self._backoff_ns
        self._backoff_ns = min(2 * self._backoff_ns, self.backoff_max_ns)

    def _set(self, state: str, why: str = '') -> str | None:
        if state == self.state:
            return None
        self.state = state
        return state + (f': {why}' if why else '')
