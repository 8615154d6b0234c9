"""The task-relevant view: the one definition used by DIMC, the console and the episode scorer.

Frozen before any experiment, with the values of the paper's authors (their scoring code; the
area is the median of 78 labelled views): a frame *shows* the view when its mask is present,
``area >= 0.04`` of the sector, the largest connected component holds ``>= 0.80`` of the mask and
``|dx| <= 0.30`` image widths. The view is *task-relevant* once frames have shown it continuously
for ``>= 3.0 s``, judged from the start of the episode. Pure: time is an argument (int ns).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

MIN_AREA = 0.04
MIN_LARGEST_FRACTION = 0.80
MAX_ABS_DX = 0.30
HOLD_S = 3.0
MAX_GAP_S = 0.5
"""Frames further apart than this break continuity (about five lost frames at 10 Hz): a view
is not "held" across a stretch where no frame was seen."""


def shows_view(area: float, dx: float, largest_component_fraction: float,
               mask_present: bool = True) -> bool:
    """One frame's verdict (area: fraction of the sector; dx: image widths, +right)."""
    if not mask_present or not all(math.isfinite(v) for v in
                                   (area, dx, largest_component_fraction)):
        return False
    return (area >= MIN_AREA and largest_component_fraction >= MIN_LARGEST_FRACTION
            and abs(dx) <= MAX_ABS_DX)


@dataclass
class ViewTracker:
    """Running verdicts over a stream of frames: whether the task-relevant view is held now, when
    it was first reached, and for how long it has been held in total."""

    hold_ns: int = int(HOLD_S * 1e9)
    max_gap_ns: int = int(MAX_GAP_S * 1e9)
    start_ns: int | None = None          # episode start (first frame unless given)
    run_start_ns: int | None = None      # start of the current run of showing frames
    last_ns: int | None = None
    first_view_ns: int | None = None     # when the view first became task-relevant
    held_ns: int = 0                     # total time in runs that lasted >= hold_ns

    def update(self, t_ns: int, shows: bool) -> bool:
        """Add one frame at ``t_ns``; True while the view is task-relevant."""
        if self.start_ns is None:
            self.start_ns = t_ns
        if self.last_ns is not None and t_ns < self.last_ns:
            raise ValueError(f'ViewTracker: time went backwards ({t_ns} < {self.last_ns})')
        prev = self.last_ns
        gap = self.last_ns is not None and t_ns - self.last_ns > self.max_gap_ns
        if not shows or gap:
            self.run_start_ns = None
        was = self.run_start_ns is not None and self.held(self.last_ns)
        if shows and self.run_start_ns is None:
            self.run_start_ns = t_ns
        self.last_ns = t_ns
        now = self.held(t_ns)
        if now:
            # A run counts from its start once it has lasted HOLD_S.
            self.held_ns += (t_ns - self.run_start_ns) if not was else (t_ns - prev)
        if now and self.first_view_ns is None:
            self.first_view_ns = self.run_start_ns + self.hold_ns
        return now

    def held(self, t_ns: int) -> bool:
        return self.run_start_ns is not None and t_ns - self.run_start_ns >= self.hold_ns

    def time_to_first_view_s(self) -> float | None:
        """Seconds from the episode start to the first task-relevant view (the moment the 3 s
        run completed), or None if never."""
        if self.first_view_ns is None or self.start_ns is None:
            return None
        return (self.first_view_ns - self.start_ns) * 1e-9
