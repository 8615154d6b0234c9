"""The monitoring console's bookkeeping: the start of control (first frame, or first contact),
the live view verdict, and the summary scored by dataset_tools.episode."""

from __future__ import annotations

import pytest

from experiments.monitoring import Monitor, verdict

MS = 1_000_000


def feed(m: Monitor, t0_ms: int, t1_ms: int, shows: bool, force: float) -> bool:
    held = False
    for t in range(t0_ms, t1_ms, 100):
        m.on_force(t * MS, force)
        held = m.on_features(t * MS, 0.05 if shows else 0.0, 0.0, 1.0, True)
    return held


def test_contact_start_ignores_the_approach_and_scores_from_contact():
    m = Monitor(start_at='contact')
    assert not feed(m, 0, 4000, True, 0.2)            # a view before contact does not count
    assert m.start_ns is None
    feed(m, 4000, 6000, False, 2.0)                   # contact at 4 s, then 2 s without it
    assert m.start_ns == 4000 * MS
    assert feed(m, 6000, 12000, True, 3.0)            # 3 s run done at 9 s
    s = m.summary(12000 * MS)
    assert s['success'] and s['time_to_first_view_s'] == pytest.approx(5.0, abs=0.11)
    assert s['duration_s'] == pytest.approx(7.9)       # to the last message (11.9 s)
    assert s['force_peak_n'] == 3.0
    ok, why = verdict(s, 0.8)
    assert ok, why


def test_features_start_and_a_view_never_reached():
    m = Monitor()
    feed(m, 1000, 5000, False, 3.0)
    assert m.start_ns == 1000 * MS
    m.on_safety(2000 * MS, 2, 'wrench_stale')
    m.on_safety(2100 * MS, 0, '')
    s = m.summary(5000 * MS)
    assert not s['success'] and s['supervisor_reasons'] == {'RETREAT:wrench_stale': 1}
    assert verdict(s, 0.8) == (False, 'the task-relevant view was never reached')
    with pytest.raises(ValueError, match='start_at'):
        Monitor(start_at='later')
