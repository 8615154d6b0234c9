"""Playback timing, ROS-free: when each stored message and each /clock tick is due.

Bag time ``t`` is due at wall offset ``(t - start_ns) / rate`` after playback starts; at rate 0
everything is due at once (as fast as possible). /clock ticks every ``1 / clock_rate_hz`` of
wall time, i.e. every ``rate / clock_rate_hz`` of bag time (every ``1 / clock_rate_hz`` of bag
time at rate 0), from ``start_ns`` to the last message, interleaved with the messages.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import NamedTuple

from rus_bag.reader import BagMessage


class Due(NamedTuple):
    """One action: publish ``message`` (or, if None, the clock at ``bag_time_ns``) at
    ``wall_offset_ns`` after playback start (``None``: at once)."""

    wall_offset_ns: int | None
    bag_time_ns: int
    message: BagMessage | None


def wall_offset_ns(bag_time_ns: int, start_ns: int, rate: float) -> int | None:
    if rate <= 0.0:
        return None
    return max(0, round((bag_time_ns - start_ns) / rate))


def clock_period_ns(rate: float, clock_rate_hz: float) -> int:
    """Bag time between /clock ticks."""
    seconds = (rate if rate > 0.0 else 1.0) / clock_rate_hz
    return max(1, round(seconds * 1e9))


def schedule(messages: Iterable[BagMessage], *, start_ns: int, rate: float,
             clock_rate_hz: float | None = None) -> Iterator[Due]:
    """Messages (in log-time order) and, if ``clock_rate_hz``, /clock ticks, in due order.

    A tick and a message at the same bag time: the tick first, so a ``use_sim_time``
    subscriber's clock has reached a message's log time when the message arrives.
    """
    period = clock_period_ns(rate, clock_rate_hz) if clock_rate_hz else None
    next_tick = start_ns
    for m in messages:
        t = m.log_time_ns
        if period is not None:
            while next_tick <= t:
                yield Due(wall_offset_ns(next_tick, start_ns, rate), next_tick, None)
                next_tick += period
        yield Due(wall_offset_ns(t, start_ns, rate), t, m)
