"""F* search core: the choice rule and the sequencer, on a simulated quality curve."""

from __future__ import annotations

import math

import numpy as np
import pytest

from us_perception.fstar import FStarParams, FStarSearch, Level, choose, write_report


def _level(f: float, q: float, sd: float = 0.005, n: int = 30, passed: float = 1.0) -> Level:
    return Level(f, f, q, sd, n, passed, True, 5.0)


def q_of(f: float) -> float:
    """The simulator's coupling law: 1 - exp(-(F - 0.1) / 0.7)."""
    return 1.0 - math.exp(-(f - 0.1) / 0.7)


def test_fstar_is_the_lowest_force_near_the_best_quality():
    levels = [_level(f, q_of(f)) for f in np.arange(0.5, 4.01, 0.25)]
    r = choose(levels, FStarParams())
    # Q_max = q(4.0) = 0.9962; delta_Q = max(0.01, 2 x 0.005) = 0.01: Q >= 0.986 from 3.25 N on
    assert r.q_max == pytest.approx(q_of(4.0))
    assert r.delta_q == pytest.approx(0.01)
    assert r.fstar_n == 3.25


def test_delta_q_grows_with_frame_noise_and_lowers_fstar():
    levels = [_level(f, q_of(f), sd=0.03) for f in np.arange(0.5, 4.01, 0.25)]
    r = choose(levels, FStarParams())
    assert r.delta_q == pytest.approx(0.06, rel=0.05)
    assert r.fstar_n == 2.25      # q(2.0) = 0.934 < 0.996 - 0.06 = 0.936 <= q(2.25) = 0.953


def test_levels_failing_the_coupling_gate_are_not_eligible():
    levels = [_level(0.5, 0.99, passed=0.5), _level(1.0, 0.8), _level(2.0, 0.95)]
    assert choose(levels, FStarParams()).fstar_n == 2.0
    none = choose([_level(1.0, 0.2, passed=0.1)], FStarParams())
    assert none.fstar_n is None and 'coupling gate' in none.reason


def test_the_sequencer_settles_measures_and_steps_through_the_levels(tmp_path):
    p = FStarParams(forces_n=(1.0, 2.0, 3.0), measure_s=2.0, settle_hold_s=1.0)
    rng = np.random.default_rng(0)
    t, f, next_frame = 0, 0.0, 0
    s = FStarSearch(p, t)
    targets = []
    while not s.done and t < 600e9:
        target = s.set_point()
        if not targets or targets[-1] != target:
            targets.append(target)
        t += 8_000_000                              # 125 Hz force states
        f += (target - f) * 0.008 / 3.0             # a 3 s first-order force response
        s.on_force(t, f + rng.normal(0.0, 0.022))
        if t >= next_frame:                         # 10 Hz frames
            next_frame += 100_000_000
            s.on_features(t, q_of(f) + rng.normal(0.0, 0.004), True)
    assert s.done and targets == [1.0, 2.0, 3.0]
    r = s.result
    assert [lv.force_target_n for lv in r.levels] == [1.0, 2.0, 3.0]
    for lv in r.levels:
        assert lv.settled and lv.frames == pytest.approx(20, abs=1)
        assert lv.force_mean_n == pytest.approx(lv.force_target_n, abs=0.06)
    assert r.fstar_n == 3.0
    paths = write_report(r, p, tmp_path, 'test')
    assert all(path.stat().st_size > 100 for path in paths)


@pytest.mark.parametrize('change', [{'forces_n': (0.2, 1.0)}, {'forces_n': (1.0, 4.5)},
                                    {'forces_n': ()}, {'measure_s': 0.0},
                                    {'min_pass_fraction': 0.0}])
def test_set_points_outside_the_safe_range_are_refused(change):
    with pytest.raises(ValueError, match='FStarParams'):
        FStarParams(**change)
