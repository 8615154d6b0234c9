"""The monitoring run's bookkeeping, ROS-free: the streams a console sees (features, the contact
force, the supervisor's level, DIMC's mode), the live task-view verdict, and the run's summary,
scored by dataset_tools.episode, the same scorer as every bag and lockstep episode.

Times are int ns on one clock (the console's; a frame's own stamp for its features). The start
of control is the first features frame (the main job: DIMC runs from the start), or, with
``start_at='contact'``, the first |F| >= 1 N (the blind test's episodes: the force loop has made
contact and DIMC leaves Idle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from dataset_tools.episode import CONTACT_N, Episode, score_episode
from dimc_controller.view import ViewTracker, shows_view

LEVEL_NAMES = {0: 'OK', 1: 'WARN', 2: 'RETREAT', 3: 'FAULT'}
START_AT = ('features', 'contact')


@dataclass
class Monitor:
    start_at: str = 'features'
    view: ViewTracker = field(default_factory=ViewTracker)
    start_ns: int | None = None
    feature_ns: list[int] = field(default_factory=list)
    features: list[tuple[float, float, float, bool]] = field(default_factory=list)
    force_ns: list[int] = field(default_factory=list)
    force_n: list[float] = field(default_factory=list)
    safety: list[tuple[int, int, str]] = field(default_factory=list)
    dimc: list[tuple[int, int]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.start_at not in START_AT:
            raise ValueError(f'Monitor.start_at: one of {START_AT}, got {self.start_at!r}')

    def _maybe_start(self, t_ns: int) -> None:
        if self.start_ns is None:
            self.start_ns = t_ns
            self.view.start_ns = t_ns

    def on_features(self, t_ns: int, area: float, dx: float, lcf: float, valid: bool) -> bool:
        """One frame; True while the task-relevant view is held (after the start)."""
        self.feature_ns.append(t_ns)
        self.features.append((area, dx, lcf, valid))
        if self.start_at == 'features':
            self._maybe_start(t_ns)
        if self.start_ns is None or t_ns < self.start_ns:
            return False
        return self.view.update(t_ns, valid and shows_view(area, dx, lcf))

    def on_force(self, t_ns: int, force_n: float) -> None:
        if not math.isfinite(force_n):
            return
        self.force_ns.append(t_ns)
        self.force_n.append(force_n)
        if self.start_at == 'contact' and force_n >= CONTACT_N:
            self._maybe_start(t_ns)

    def on_safety(self, t_ns: int, level: int, reason: str) -> None:
        self.safety.append((t_ns, level, reason))

    def on_dimc(self, t_ns: int, mode: int) -> None:
        self.dimc.append((t_ns, mode))

    def episode(self) -> Episode:
        f = self.features
        return Episode(feature_ns=self.feature_ns, area=[v[0] for v in f],
                       dx=[v[1] for v in f], lcf=[v[2] for v in f],
                       mask_present=[v[3] for v in f], force_ns=self.force_ns,
                       force_n=self.force_n, safety_ns=[s[0] for s in self.safety],
                       safety_level=[s[1] for s in self.safety],
                       safety_reason=[s[2] for s in self.safety],
                       dimc_ns=[d[0] for d in self.dimc], dimc_mode=[d[1] for d in self.dimc],
                       source='arrays', force_source='safety/state')

    def summary(self, end_ns: int) -> dict:
        """The run scored from its start to ``end_ns`` (dataset_tools.episode's fields)."""
        if self.start_ns is None or not self.feature_ns:
            return {'time_to_first_view_s': None, 'held_fraction_after_first_view': 0.0,
                    'success': False, 'duration_s': 0.0}
        duration = max(1e-9, (end_ns - self.start_ns) * 1e-9)
        return score_episode(self.episode(), start_ns=self.start_ns,
                             duration_s=duration).as_dict()


def verdict(summary: dict, min_held_fraction: float) -> tuple[bool, str]:
    """(passed, why): found, and held for ``min_held_fraction`` of the time after it was first
    reached."""
    if summary['time_to_first_view_s'] is None:
        return False, 'the task-relevant view was never reached'
    frac = summary['held_fraction_after_first_view']
    if frac < min_held_fraction:
        return False, (f'the view was found at {summary["time_to_first_view_s"]:.1f} s but '
                       f'held only {frac:.0%} of the time after (needs {min_held_fraction:.0%})')
    return True, (f'found at {summary["time_to_first_view_s"]:.1f} s, held {frac:.0%} of the '
                  'time after')
