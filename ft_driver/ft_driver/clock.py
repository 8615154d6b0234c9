"""Receive time -> sample time on one host clock. Pure: times are integer nanoseconds of the
host's monotonic clock, passed in.

A PX6D frame carries no device time, so a sample's instant is known only from when its bytes
arrived. One serial read often returns several frames (USB packets, the reader thread woken
late); stamping them all with the read's time would give n equal stamps and then a gap. The
sensor samples at a steady rate, so :class:`ReceiveStamper` spreads a batch of n backwards from
the receive time at the nominal period: sample k of n gets ``t_recv - (n - 1 - k) * period``, then
clamped to be after the previous stamp (stamps strictly increase: then 1 ns after it, the only
way a stamp can pass its receive time). A stamp is therefore late by the transport latency (USB
polling, the latency timer), never early.
"""

from __future__ import annotations


class ReceiveStamper:
    """Stamps for samples received together; ``rate_hz`` is the sensor's nominal rate."""

    def __init__(self, rate_hz: float) -> None:
        if not rate_hz > 0.0:
            raise ValueError('ReceiveStamper: rate_hz must be > 0')
        self.period_ns = int(round(1e9 / rate_hz))
        self.last_ns: int | None = None

    def reset(self) -> None:
        """A new session: forget the previous stamp."""
        self.last_ns = None

    def stamps(self, n: int, t_recv_ns: int) -> list[int]:
        """Host times [ns] of ``n`` samples that arrived together at ``t_recv_ns``, in order."""
        out = []
        last = self.last_ns
        for k in range(n):
            t = t_recv_ns - (n - 1 - k) * self.period_ns
            if last is not None and t <= last:
                t = last + 1
            out.append(t)
            last = t
        if n:
            self.last_ns = last
        return out
