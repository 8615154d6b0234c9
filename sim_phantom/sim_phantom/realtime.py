"""Run the world and the FR5 controller emulator against the wall clock (pure of ROS).

One thread steps the controller core and the physics every ``dt_s`` (1 ms) with absolute
deadlines, so the emulator's state push, the servo interpolation and the F/T samples all live on
world time that tracks wall time. When the thread falls behind (a loaded machine), it catches up
by stepping several physics steps per wake-up, up to ``max_catch_up_s``; beyond that it drops the
backlog and counts an overrun instead of running the world in a burst.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable


class RealtimeRunner:
    """Calls ``tick(dt_s)`` every ``dt_s`` of wall time in a thread until :meth:`stop`."""

    def __init__(self, tick: Callable[[float], None], dt_s: float = 0.001,
                 max_catch_up_s: float = 0.05, clock_ns: Callable[[], int] = time.monotonic_ns
                 ) -> None:
        if not dt_s > 0:
            raise ValueError(f'dt_s must be > 0, got {dt_s}')
        self._tick = tick
        self._dt_ns = int(round(dt_s * 1e9))
        self._dt_s = dt_s
        self._max_behind_ns = int(max_catch_up_s * 1e9)
        self._clock = clock_ns
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.steps = 0
        self.overruns = 0
        self.error: BaseException | None = None
        self._rtf_window: list[tuple[int, int]] = []

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name='world', daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def real_time_factor(self) -> float:
        """World time over wall time across the last ~1 s (1.0 when keeping up)."""
        w = self._rtf_window
        if len(w) < 2 or w[-1][0] == w[0][0]:
            return float('nan')
        return (w[-1][1] - w[0][1]) * self._dt_ns / (w[-1][0] - w[0][0])

    def _run(self) -> None:
        next_ns = self._clock()
        try:
            while not self._stop.is_set():
                now = self._clock()
                if now < next_ns:
                    time.sleep((next_ns - now) / 1e9)
                    continue
                if now - next_ns > self._max_behind_ns:
                    self.overruns += 1
                    next_ns = now
                self._tick(self._dt_s)
                self.steps += 1
                next_ns += self._dt_ns
                if self.steps % 100 == 0:
                    self._rtf_window.append((now, self.steps))
                    if len(self._rtf_window) > 11:
                        del self._rtf_window[0]
        except BaseException as exc:  # reported by the owner (phantom_sim fails and stops)
            self.error = exc
