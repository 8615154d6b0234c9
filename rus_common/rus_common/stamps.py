"""Host monotonic time -> ROS header stamps: one clock offset, stamps monotonic per topic.

Pure (no ROS): times are integer nanoseconds passed in by the caller.

Drivers time their samples on the host's monotonic clock (``time.monotonic_ns()`` right after
``recv``) and publish them stamped on the ROS clock. Converting each sample by reading both
clocks again (``ros_now - (mono_now - t)``) makes every stamp carry the jitter between those two
reads: a thread preempted between them (three threads share the GIL in the bridge) shifts that
one stamp, and samples received in one batch then swap order. On a loaded machine a subscriber
saw ``ft/wrench`` stamps go backwards dozens of times in 12 s.

Instead:

- :class:`ClockOffset` holds one offset, ROS time minus monotonic time, estimated from a ROS
  clock read bracketed by two monotonic reads (:meth:`ClockOffset.observe`, or
  :func:`observe_clocks`). The bracket width bounds the pair's error, so a preempted read is
  recognised and ignored. The offset changes only when the ROS clock really moved against the
  monotonic one by more than ``step_ns`` (an NTP step or slew, ``use_sim_time``, a bag loop),
  never by read jitter;
- :class:`TopicStamps` converts for one topic and never returns a stamp earlier than that
  topic's previous one (the next nanosecond instead), except after a real jump of the ROS clock
  back by more than ``jump_back_ns``, which it follows.
"""

from __future__ import annotations

import time
from collections.abc import Callable

DEFAULT_MAX_BRACKET_NS = 1_000_000        # a ROS clock read bracketed wider than 1 ms: ignored
DEFAULT_STEP_NS = 1_000_000               # the ROS clock moved 1 ms against monotonic: follow
DEFAULT_JUMP_BACK_NS = 1_000_000_000      # a stamp 1 s before the previous one: a clock reset


class ClockOffset:
    """ROS time minus host monotonic time [ns], from bracketed clock reads.

    Read by many threads, written by :meth:`observe` (one int attribute: atomic in CPython).
    """

    def __init__(self, *, max_bracket_ns: int = DEFAULT_MAX_BRACKET_NS,
                 step_ns: int = DEFAULT_STEP_NS) -> None:
        if not (max_bracket_ns > 0 and step_ns > 0):
            raise ValueError('ClockOffset: max_bracket_ns and step_ns must be > 0')
        self.max_bracket_ns = int(max_bracket_ns)
        self.step_ns = int(step_ns)
        self.offset_ns: int | None = None
        self.bracket_ns: int | None = None     # width of the read behind the current offset
        self.changes = 0                       # times the offset was (re)set
        self.ignored = 0                       # reads too wide to trust

    def observe(self, mono_before_ns: int, ros_ns: int, mono_after_ns: int) -> bool:
        """One ROS clock read ``ros_ns`` taken between two monotonic reads. Returns whether the
        offset changed.

        Adopted: the first read; a tight read (bracket <= ``max_bracket_ns``) that moves the
        offset by more than ``step_ns``; a read tighter than a wide one behind the current
        offset. Everything else is read jitter and leaves the offset alone.
        """
        width = mono_after_ns - mono_before_ns
        if width < 0:
            raise ValueError('observe: mono_after_ns is before mono_before_ns')
        candidate = ros_ns - (mono_before_ns + width // 2)
        if self.offset_ns is None:
            return self._adopt(candidate, width)
        if width > self.max_bracket_ns:
            self.ignored += 1
            return False
        if abs(candidate - self.offset_ns) > self.step_ns:
            return self._adopt(candidate, width)
        if self.bracket_ns is not None and self.bracket_ns > self.max_bracket_ns:
            return self._adopt(candidate, width)      # a first estimate from a wide read
        return False

    def to_ros_ns(self, mono_ns: int) -> int:
        """``mono_ns`` on the ROS clock. Needs one :meth:`observe` first."""
        if self.offset_ns is None:
            raise RuntimeError('ClockOffset.to_ros_ns before any observe()')
        return mono_ns + self.offset_ns

    def _adopt(self, offset_ns: int, width_ns: int) -> bool:
        changed = offset_ns != self.offset_ns
        self.offset_ns = offset_ns
        self.bracket_ns = width_ns
        self.changes += changed
        return changed


def observe_clocks(offset: ClockOffset, ros_now_ns: Callable[[], int],
                   mono_now_ns: Callable[[], int] = time.monotonic_ns) -> bool:
    """Read the ROS clock between two monotonic reads and feed :meth:`ClockOffset.observe`.
    (The one place that reads both clocks; nodes pass ``lambda: clock.now().nanoseconds``.)"""
    before = mono_now_ns()
    ros = ros_now_ns()
    after = mono_now_ns()
    return offset.observe(before, ros, after)


class TopicStamps:
    """Stamps of one topic [ns on the ROS clock] from monotonic sample times.

    Strictly increasing for non-decreasing inputs: a stamp that would not be after the previous
    one (two samples of one receive batch, a backward correction of the offset) becomes the
    previous one plus 1 ns. A stamp more than ``jump_back_ns`` before the previous one is a
    reset of the ROS clock (sim time restarted, a bag looped) and is followed. Never negative.
    Call from one thread per topic.
    """

    def __init__(self, offset: ClockOffset, *, jump_back_ns: int = DEFAULT_JUMP_BACK_NS) -> None:
        self.offset = offset
        self.jump_back_ns = int(jump_back_ns)
        self.last_ns: int | None = None
        self.held = 0                          # stamps moved forward to keep the order

    def ros_ns(self, mono_ns: int) -> int:
        t = max(0, self.offset.to_ros_ns(mono_ns))
        last = self.last_ns
        if last is not None and last - self.jump_back_ns <= t <= last:
            t = last + 1
            self.held += 1
        self.last_ns = t
        return t
