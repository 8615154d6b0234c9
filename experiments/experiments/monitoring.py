"""The monitoring run's bookkeeping, ROS-free: the task-relevant view over the features stream,
the contact force, the supervisor's events, and the summary the main job ends with.

Times are int ns on one clock (the console's). The view is dimc_controller.view's, judged from
the start of the run; the force statistics cover the time in contact (from the first |F| >=
``contact_n``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dimc_controller.view import ViewTracker, shows_view

LEVEL_NAMES = {0: 'OK', 1: 'WARN', 2: 'RETREAT', 3: 'FAULT'}


@dataclass
class Monitor:
    contact_n: float = 1.0
    start_ns: int | None = None
    view: ViewTracker = field(default_factory=ViewTracker)
    forces: list[float] = field(default_factory=list)
    force_ns: list[int] = field(default_factory=list)
    contact_ns: int | None = None
    events: list[tuple[int, str, str]] = field(default_factory=list)   # (t, level, reason)
    _level: str | None = None
    last_ns: int | None = None

    def start(self, t_ns: int) -> None:
        self.start_ns = t_ns
        self.view.start_ns = t_ns

    def on_features(self, t_ns: int, area: float, dx: float, lcf: float, valid: bool) -> bool:
        if self.start_ns is None:
            self.start(t_ns)
        self.last_ns = t_ns
        return self.view.update(t_ns, valid and shows_view(area, dx, lcf))

    def on_force(self, t_ns: int, force_n: float) -> None:
        if not math.isfinite(force_n):
            return
        if self.contact_ns is None and force_n >= self.contact_n:
            self.contact_ns = t_ns
        if self.contact_ns is not None:
            self.forces.append(force_n)
            self.force_ns.append(t_ns)

    def on_safety(self, t_ns: int, level: int, reason: str) -> None:
        name = LEVEL_NAMES.get(level, str(level))
        if name != self._level:
            if self._level is not None or name != 'OK':
                self.events.append((t_ns, name, reason))
            self._level = name

    def summary(self, end_ns: int) -> dict:
        start = self.start_ns if self.start_ns is not None else end_ns
        duration = max(0.0, (end_ns - start) * 1e-9)
        first = self.view.time_to_first_view_s()
        held = self.view.held_ns * 1e-9
        after = duration - first + 3.0 if first is not None else 0.0  # the run counts from start
        f = np.asarray(self.forces)
        counts: dict[str, int] = {}
        reasons: dict[str, int] = {}
        for _, name, why in self.events:
            counts[name] = counts.get(name, 0) + 1
            if why:
                reasons[f'{name}:{why}'] = reasons.get(f'{name}:{why}', 0) + 1
        return {
            'duration_s': round(duration, 1),
            'time_to_first_view_s': None if first is None else round(first, 1),
            'held_s': round(held, 1),
            'held_fraction': round(held / duration, 3) if duration > 0 else 0.0,
            'held_fraction_after_first_view': round(min(1.0, held / after), 3)
            if after > 0 else 0.0,
            'force_mean_n': round(float(f.mean()), 3) if f.size else None,
            'force_sd_n': round(float(f.std()), 3) if f.size else None,
            'force_peak_n': round(float(f.max()), 3) if f.size else None,
            'force_peak_at_s': round((self.force_ns[int(f.argmax())] - start) * 1e-9, 1)
            if f.size else None,
            'supervisor_events': counts,
            'supervisor_reasons': reasons,
        }


def verdict(summary: dict, min_held_fraction: float) -> tuple[bool, str]:
    """(passed, why): found, and held for ``min_held_fraction`` of the time after it was first
    reached."""
    if summary['time_to_first_view_s'] is None:
        return False, 'the task-relevant view was never reached'
    frac = summary['held_fraction_after_first_view']
    if frac < min_held_fraction:
        return False, (f'the view was found at {summary["time_to_first_view_s"]} s but held '
                       f'only {frac:.0%} of the time after (needs {min_held_fraction:.0%})')
    return True, (f'found at {summary["time_to_first_view_s"]} s, held {frac:.0%} of the time '
                  'after')
