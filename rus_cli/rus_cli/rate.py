"""Rate statistics of ``topic hz`` (no ROS): arrivals in, ``ros2 topic hz``'s numbers out.

Time is an argument: the caller passes each arrival as integer nanoseconds on one monotonic
clock, so tests step it by hand.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from itertools import pairwise

DEFAULT_WINDOW = 10000


@dataclass(frozen=True)
class RateStats:
    """Over the last ``window`` arrivals: mean rate [Hz], period min, max and std dev [s]."""

    rate_hz: float
    min_s: float
    max_s: float
    std_dev_s: float
    window: int

    def format(self) -> str:
        """Two lines in ``ros2 topic hz``'s layout."""
        return (f'average rate: {self.rate_hz:.3f}\n'
                f'\tmin: {self.min_s:.3f}s max: {self.max_s:.3f}s std dev: '
                f'{self.std_dev_s:.5f}s window: {self.window}')


class RateMeter:
    """Arrival times of one topic over a sliding window of ``window`` messages."""

    def __init__(self, window: int = DEFAULT_WINDOW) -> None:
        if window < 2:
            raise ValueError(f'window must be >= 2 messages, got {window}')
        self._arrivals: deque[int] = deque(maxlen=window)
        self.count = 0           # every arrival, not only those in the window

    def add(self, t_ns: int) -> None:
        """Record one arrival at ``t_ns``. A time before the last one starts the window anew."""
        if self._arrivals and t_ns < self._arrivals[-1]:
            self._arrivals.clear()
        self._arrivals.append(t_ns)
        self.count += 1

    def stats(self) -> RateStats | None:
        """The statistics of the window; None with fewer than two arrivals in it."""
        if len(self._arrivals) < 2:
            return None
        times = list(self._arrivals)
        periods = [(b - a) * 1e-9 for a, b in pairwise(times)]
        mean = (times[-1] - times[0]) * 1e-9 / len(periods)
        rate = 1.0 / mean if mean > 0.0 else math.inf
        std = math.sqrt(sum((p - mean) ** 2 for p in periods) / len(periods))
        return RateStats(rate_hz=rate, min_s=min(periods), max_s=max(periods), std_dev_s=std,
                         window=len(times))
