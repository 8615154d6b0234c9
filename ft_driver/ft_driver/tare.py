"""The tare: the sensor's own zero (TARE command) and a zero in the host. Pure: time is
``t_ns``, the caller sends the command and feeds samples.

A tare must be taken with the probe **in the air**: whatever load is on the sensor becomes zero,
so a tare in contact would hide the contact force from the supervisor. Nothing here can tell air
from contact; the caller (the operator, a procedure) is responsible.

Sequence: :meth:`Tare.request` (the caller sends TARE) -> the sensor's ACK, or ``ack_timeout_s``
without one (a sensor that does not ack: the host zero alone then removes the offset) -> the
next ``samples`` samples, already in the probe frame, are averaged and become the host offset
-> :meth:`apply` subtracts it. A tare not done within ``timeout_s`` fails. While one runs the
node publishes nothing (the samples are neither tared nor untared).
"""

from __future__ import annotations

from collections.abc import Sequence

IDLE, WAIT_ACK, COLLECT = 'idle', 'waiting_for_ack', 'collecting'


class Tare:
    """Host zero of a 6-vector wrench. ``offset`` is in the probe frame [N, N m]."""

    def __init__(self, samples: int = 100, ack_timeout_s: float = 0.1,
                 timeout_s: float = 1.0) -> None:
        if samples < 1 or not 0.0 < ack_timeout_s < timeout_s:
            raise ValueError('Tare: samples >= 1 and 0 < ack_timeout_s < timeout_s')
        self.samples = int(samples)
        self.ack_timeout_ns = int(ack_timeout_s * 1e9)
        self.timeout_ns = int(timeout_s * 1e9)
        self.offset: tuple[float, ...] = (0.0,) * 6
        self.valid = False                # an offset of this sensor session is in force
        self.state = IDLE
        self.acked = False
        self.done = 0
        self.failed = 0
        self.last_result = ''
        self._t0 = 0
        self._sum = [0.0] * 6
        self._n = 0

    @property
    def running(self) -> bool:
        return self.state != IDLE

    def request(self, t_ns: int) -> None:
        """Start a tare (the caller sends TARE now)."""
        self.state, self.acked, self._t0 = WAIT_ACK, False, t_ns
        self._sum, self._n = [0.0] * 6, 0

    def on_ack(self, t_ns: int) -> None:
        if self.state == WAIT_ACK:
            self.acked = True
            self.state = COLLECT

    def invalidate(self) -> None:
        """The sensor lost its zero (power cycle, replug): the offset no longer holds."""
        self.valid = False
        self.abort('the sensor went away during the tare')

    def abort(self, why: str) -> str | None:
        """End a running tare as failed (the offset in force, if any, stays)."""
        return self._fail(why) if self.running else None

    def poll(self, t_ns: int) -> str | None:
        """Advance on time alone; a result line when the tare failed."""
        if self.state == IDLE:
            return None
        if t_ns - self._t0 > self.timeout_ns:
            return self._fail(f'no {self.samples} samples within {self.timeout_ns * 1e-9:g} s')
        if self.state == WAIT_ACK and t_ns - self._t0 > self.ack_timeout_ns:
            self.state = COLLECT              # no ACK: the host zero alone
        return None

    def on_sample(self, w: Sequence[float], t_ns: int) -> str | None:
        """A sample (probe frame) received at ``t_ns``; a result line when the tare ends."""
        result = self.poll(t_ns)
        if self.state != COLLECT:
            return result
        s = self._sum
        for i in range(6):
            s[i] += w[i]
        self._n += 1
        if self._n >= self.samples:
            self.offset = tuple(v / self._n for v in s)
            self.valid = True
            self.state = IDLE
            self.done += 1
            f = self.offset
            self.last_result = (f'tared ({"sensor acked, " if self.acked else "no sensor ack, "}'
                                f'host offset F = ({f[0]:.3f}, {f[1]:.3f}, {f[2]:.3f}) N over '
                                f'{self._n} samples)')
            return self.last_result
        return None

    def apply(self, w: Sequence[float]) -> tuple[float, ...]:
        o = self.offset
        return tuple(w[i] - o[i] for i in range(6))

    def _fail(self, why: str) -> str:
        self.state = IDLE
        self.failed += 1
        self.last_result = f'tare failed: {why}'
        return self.last_result
