"""Messages that have arrived but not yet been handed to their callbacks.

rclpy's executors run the ready timers of a node before its ready subscriptions. A node that
judges an input's freshness in a timer callback (the supervisor's 125 Hz tick: "no wrench for
50 ms") therefore sees a false gap whenever the process was not scheduled for a while: on waking,
the overdue tick runs first, before the wrenches that arrived meanwhile and sit in the
subscription's queue. On a loaded 2-core machine that is a retreat for ``wrench_stale`` with the
next wrench already delivered (it showed up as a 16 ms RETREAT/OK blip about once a minute).

:func:`take_pending` runs those callbacks first, oldest message first, so the timer judges what
has actually arrived. Nothing is judged more leniently: a stream that stopped still has no
message to take and still goes stale at its timeout. Later, the executor's own take for the same
subscription finds the queue empty and does nothing.
"""

from __future__ import annotations

from collections.abc import Iterable


def take_pending(subscriptions: Iterable) -> int:
    """Hand every message already queued on these rclpy subscriptions to its callback, in
    arrival order per subscription; returns how many. For message-only callbacks (the
    project's); call it from a callback of the same node under a single-threaded executor."""
    n = 0
    for sub in subscriptions:
        while True:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                break
            sub.callback(taken[0])
            n += 1
    return n
