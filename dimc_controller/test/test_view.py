"""The task-relevant view: the frozen thresholds, the 3 s continuity, time held."""

from __future__ import annotations

import pytest

from dimc_controller.view import HOLD_S, ViewTracker, shows_view

NS = 1_000_000_000


@pytest.mark.parametrize('area, dx, lcf, ok', [
    (0.04, 0.0, 0.8, True), (0.039, 0.0, 0.9, False), (0.1, 0.30, 0.9, True),
    (0.1, -0.31, 0.9, False), (0.1, 0.0, 0.79, False), (float('nan'), 0.0, 0.9, False)])
def test_frame_verdict_uses_the_frozen_thresholds(area, dx, lcf, ok):
    assert shows_view(area, dx, lcf) is ok


def test_the_view_counts_only_after_three_continuous_seconds():
    v = ViewTracker()
    t = 0
    for k in range(100):                     # 10 s at 10 Hz: nothing for 2 s, then the view
        t = k * NS // 10
        held = v.update(t, k >= 20)
        assert held == (k >= 20 + int(HOLD_S * 10))
    assert v.time_to_first_view_s() == pytest.approx(2.0 + HOLD_S)
    assert v.held_ns * 1e-9 == pytest.approx(9.9 - 2.0, abs=0.01)


def test_a_break_or_a_gap_restarts_the_run():
    v = ViewTracker()
    for k in range(25):
        v.update(k * NS // 10, k != 12)      # one frame without the view at 1.2 s
    assert v.time_to_first_view_s() is None
    v2 = ViewTracker()
    for k in list(range(20)) + list(range(30, 70)):   # a 1 s gap with no frame
        v2.update(k * NS // 10, True)
    assert v2.time_to_first_view_s() == pytest.approx(3.0 + 3.0)


def test_time_must_not_go_backwards():
    v = ViewTracker()
    v.update(10, True)
    with pytest.raises(ValueError):
        v.update(5, True)
