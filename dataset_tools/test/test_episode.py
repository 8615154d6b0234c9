"""The episode scorer on hand-built streams (every edge of the view, the start of control, the
duration, the force integration, the supervisor and DIMC counts), the CSV format, real MCAP bags
of rus_interfaces messages (whole and cut in the middle) and the CLI."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from hypothesis import given, settings
from hypothesis import strategies as st

from dataset_tools.cli import main
from dataset_tools.episode import (
    CSV_COLUMNS,
    Episode,
    EpisodeError,
    load_bag,
    load_csv,
    score_episode,
    score_file,
    write_csv,
)
from dimc_controller.view import HOLD_S, MAX_GAP_S
from rus_bag import BagWriter
from rus_interfaces.msg import DimcState, ForceState, ImageFeatures, SafetyState

NS = 1_000_000_000
DT = NS // 10                          # 10 Hz frames
T0 = 1_700_000_000 * NS                # an epoch clock, so ns exactness matters


def features(times_ns, shows, **kw) -> Episode:
    """Frames at ``times_ns``; a showing frame is a centred, large, one-piece mask."""
    shows = np.asarray(shows, bool)
    return Episode(feature_ns=times_ns, area=np.where(shows, 0.10, 0.01),
                   dx=np.zeros(len(shows)), lcf=np.full(len(shows), 0.95),
                   mask_present=np.ones(len(shows), bool), **kw)


def grid(n: int, t0: int = 0) -> np.ndarray:
    return t0 + np.arange(n, dtype=np.int64) * DT


# --- the view --------------------------------------------------------------------------------

@pytest.mark.parametrize('run_frames, success', [(29, False), (30, True)])
def test_a_view_of_2_9_s_fails_and_one_of_3_0_s_succeeds(run_frames, success):
    t = grid(100)                                      # 0 .. 9.9 s
    k = np.arange(100)
    sc = score_episode(features(t, (k >= 10) & (k <= 10 + run_frames)))
    assert sc.success is success
    assert sc.duration_s == pytest.approx(9.9)
    if success:
        assert sc.time_to_first_view_s == pytest.approx(1.0 + HOLD_S)
        assert sc.held_s == pytest.approx(3.0)
        # monitoring's rule: the time after the first view counts the 3 s that earned it
        assert sc.held_fraction_after_first_view == pytest.approx(3.0 / (9.9 - 4.0 + 3.0))
    else:
        assert sc.time_to_first_view_s is None and sc.held_s == 0.0
        assert sc.held_fraction_after_first_view == 0.0


@pytest.mark.parametrize('gap_s, success', [(MAX_GAP_S, True), (0.6, False)])
def test_a_gap_in_the_stream_longer_than_max_gap_breaks_the_run(gap_s, success):
    before = grid(21)                                  # 0 .. 2.0 s, all showing
    after = before[-1] + round(gap_s * NS) + grid(25)  # then a gap, then 2.4 s more
    t = np.concatenate([before, after])
    sc = score_episode(features(t, np.ones(t.size, bool)))
    assert sc.success is success
    if success:
        assert sc.time_to_first_view_s == pytest.approx(HOLD_S)


def test_nan_features_are_frames_that_do_not_show_the_view():
    t = grid(51)                                       # 0 .. 5.0 s, all showing
    ep = features(t, np.ones(51, bool))
    area = ep.area.copy()
    area[25] = math.nan                                # at 2.5 s: the run restarts at 2.6 s
    sc = score_episode(Episode(feature_ns=t, area=area, dx=ep.dx, lcf=ep.lcf,
                               mask_present=ep.mask_present))
    assert not sc.success
    assert score_episode(ep).success


def test_a_view_reached_at_the_very_end_of_the_episode_counts():
    t = grid(101)                                      # 0 .. 10.0 s
    ep = features(t, np.arange(101) >= 70)             # shows from 7.0 s
    sc = score_episode(ep)
    assert sc.success and sc.time_to_first_view_s == pytest.approx(10.0)
    assert sc.held_s == pytest.approx(3.0)
    assert sc.held_fraction_after_first_view == pytest.approx(1.0)
    assert not score_episode(ep, duration_s=9.95).success


def _pre_roll(**kw) -> Episode:
    """Shows 0 .. 6.0 s (a pre-roll that would pass on its own), not 6.1 .. 6.9, then from 7."""
    t = grid(121, T0)
    k = np.arange(121)
    return features(t, (k <= 60) | (k >= 70), **kw)


@pytest.mark.parametrize('how', ['start_s', 'start_ns', 'metadata', 'dimc'])
def test_a_pre_roll_before_the_start_of_control_does_not_count(how):
    start = T0 + 4 * NS
    args, kw = {}, {}
    if how == 'start_s':
        args = {'start_s': 4.0}
    elif how == 'start_ns':
        args = {'start_ns': start}
    elif how == 'metadata':
        kw = {'control_start_ns': start}
    else:
        kw = {'dimc_ns': [start, start + DT], 'dimc_mode': [1, 1]}
    sc = score_episode(_pre_roll(**kw), **args)
    assert sc.start_ns == start
    assert sc.start_from == {'dimc': 'dimc/state'}.get(how, how)
    assert sc.start_offset_s == pytest.approx(4.0)
    assert sc.frames == 121 - 40
    # 4.0 .. 6.0 s is only 2 s; the run from 7.0 s completes at 10.0 s
    assert sc.time_to_first_view_s == pytest.approx(6.0)
    assert sc.held_s == pytest.approx(5.0)             # 7.0 .. 12.0 s, not 4.0 .. 6.0 s
    # Without a start of control the first frame starts it, and the pre-roll passes.
    assert score_episode(_pre_roll()).time_to_first_view_s == pytest.approx(3.0)


def test_a_run_straddling_the_start_counts_from_the_start():
    sc = score_episode(_pre_roll(), start_s=2.0)
    assert sc.time_to_first_view_s == pytest.approx(3.0)    # 2.0 .. 5.0 s, not 0 .. 3 s


def test_time_to_first_view_counts_from_the_start_not_from_the_first_frame():
    # DIMC starts at 1.0 s; perception delivers its first frame at 2.0 s, showing the view.
    ep = features(grid(51, 2 * NS), np.ones(51, bool), dimc_ns=[NS], dimc_mode=[1])
    sc = score_episode(ep)
    assert sc.start_from == 'dimc/state' and sc.time_to_first_view_s == pytest.approx(4.0)
    assert sc.duration_s == pytest.approx(6.0)


def test_start_of_control_precedence_and_bad_starts():
    ep = _pre_roll(control_start_ns=T0 + 2 * NS, dimc_ns=[T0 + 3 * NS], dimc_mode=[1])
    assert score_episode(ep).start_from == 'metadata'
    assert score_episode(ep, start_s=1.0).start_ns == T0 + NS
    ep2 = _pre_roll(dimc_ns=[T0 + 3 * NS], dimc_mode=[1])
    assert (score_episode(ep2).start_from, score_episode(ep2).start_ns) == ('dimc/state',
                                                                            T0 + 3 * NS)
    assert score_episode(_pre_roll()).start_from == 'us/features'
    with pytest.raises(EpisodeError, match='not both'):
        score_episode(ep, start_s=1.0, start_ns=T0)
    with pytest.raises(EpisodeError, match='after the episode'):
        score_episode(ep, start_s=13.0)
    with pytest.raises(EpisodeError, match='no us/features'):
        score_episode(Episode(force_ns=[0, 1], force_n=[0.0, 1.0]))


def test_duration_cuts_the_episode():
    t = grid(200)                                      # 0 .. 19.9 s
    ep = features(t, np.arange(200) >= 100)            # shows from 10.0 s
    cut = score_episode(ep, duration_s=12.9)
    assert not cut.success and cut.frames == 130 and cut.duration_s == pytest.approx(12.9)
    ok = score_episode(ep, duration_s=13.0)
    assert ok.success and ok.frames == 131 and ok.time_to_first_view_s == pytest.approx(13.0)
    long = score_episode(ep, duration_s=120.0)        # never past the last message
    assert long.duration_s == pytest.approx(19.9) and long.frames == 200
    with pytest.raises(EpisodeError, match='duration_s'):
        score_episode(ep, duration_s=0.0)


# --- force -----------------------------------------------------------------------------------

def _ramp(keep=None) -> Episode:
    """|F| = t N/s sampled at 100 Hz over 0 .. 10 s, with frames at 10 Hz."""
    k = np.arange(1001)
    if keep is not None:
        k = k[keep(k)]
    return features(grid(101), np.zeros(101, bool), force_ns=k * (NS // 100),
                    force_n=k / 100.0)


def test_force_time_above_4_5_and_5_n_on_a_known_ramp():
    sc = score_episode(_ramp())
    assert sc.time_above_4_5_n_s == pytest.approx(5.5, abs=1e-9)
    assert sc.time_above_5_n_s == pytest.approx(5.0, abs=1e-9)
    assert (sc.force_gaps, sc.force_unknown_s) == (0, 0.0)
    assert sc.contact_at_s == pytest.approx(1.0)
    assert sc.force_mean_n == pytest.approx(5.5)                  # samples 1.00 .. 10.00 N
    assert sc.force_sd_n == pytest.approx(np.arange(100, 1001).std() / 100)
    assert (sc.force_peak_n, sc.force_peak_at_s) == (pytest.approx(10.0), pytest.approx(10.0))
    assert sc.force_samples == 1001


def test_force_integration_does_not_count_across_a_gap():
    sc = score_episode(_ramp(lambda k: (k <= 600) | (k >= 700)))   # nothing in (6 s, 7 s)
    assert (sc.force_gaps, sc.force_unknown_s) == (1, pytest.approx(1.0))
    assert sc.time_above_4_5_n_s == pytest.approx(4.5, abs=1e-9)
    assert sc.time_above_5_n_s == pytest.approx(4.0, abs=1e-9)
    tail = score_episode(_ramp(lambda k: k <= 800))              # the force stops at 8 s
    assert (tail.force_gaps, tail.force_unknown_s) == (1, pytest.approx(2.0))
    assert tail.time_above_5_n_s == pytest.approx(3.0, abs=1e-9)
    short = score_episode(_ramp(lambda k: (k <= 600) | (k >= 650)))   # 0.5 s: not a gap
    assert short.force_gaps == 0 and short.time_above_5_n_s == pytest.approx(5.0, abs=1e-9)


def test_a_force_sample_before_the_start_holds_into_it():
    sc = score_episode(_ramp(lambda k: (k <= 550) | (k >= 600)), start_s=5.8)
    assert sc.force_gaps == 0                          # 5.5 -> 6.0 s is 0.5 s
    assert sc.time_above_5_n_s == pytest.approx(10.0 - 5.8, abs=1e-9)
    assert sc.contact_at_s == pytest.approx(0.2)       # the first sample after the start
    none = score_episode(features(grid(10), np.zeros(10, bool)))
    assert none.time_above_5_n_s is None and none.force_mean_n is None


# --- supervisor and DIMC ---------------------------------------------------------------------

def test_supervisor_events_count_level_changes_from_the_start():
    levels = [(0.5, 1, 'force_warn'), (1.0, 0, ''),              # before the start
              (2.0, 0, ''), (3.0, 1, 'force_warn'), (3.1, 2, 'force_retreat'),
              (3.2, 2, 'force_retreat'), (3.5, 1, 'force_warn'), (4.0, 0, ''),
              (5.0, 2, 'force_retreat'), (5.5, 2, 'dimc_stale'), (6.0, 0, ''),
              (9.5, 3, 'retreat_travel_limit')]                 # after the end
    ep = features(grid(100), np.zeros(100, bool),
                  safety_ns=[round(t * NS) for t, _, _ in levels],
                  safety_level=[lv for _, lv, _ in levels],
                  safety_reason=[r for _, _, r in levels])
    sc = score_episode(ep, start_s=2.0, duration_s=7.0)
    assert sc.supervisor_events == {'WARN': 2, 'RETREAT': 2, 'OK': 2}
    assert sc.supervisor_reasons == {'WARN:force_warn': 2, 'RETREAT:force_retreat': 2}
    assert sc.forced_retreats == 2
    assert score_episode(ep).supervisor_events['FAULT'] == 1


def test_dimc_mode_at_the_end_and_find_to_hold_transitions():
    modes = [0, 1, 1, 2, 2, 4, 1, 2, 3]
    ep = features(grid(100), np.zeros(100, bool), dimc_ns=grid(9, NS), dimc_mode=modes)
    sc = score_episode(ep)
    assert (sc.dimc_mode_end, sc.find_to_hold) == ('HOME', 2)
    assert sc.start_from == 'dimc/state'
    sc2 = score_episode(ep, start_s=1.25, duration_s=0.4)       # 1.25 .. 1.65 s
    assert (sc2.dimc_mode_end, sc2.find_to_hold) == ('FIND', 1)
    assert score_episode(features(grid(10), np.zeros(10, bool))).find_to_hold is None


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(1, 8), st.booleans()), min_size=1, max_size=30),
       st.lists(st.floats(0.0, 8.0), min_size=1, max_size=40), st.integers(1, 12))
def test_invariants_on_random_streams(steps, forces, force_step):
    t = np.cumsum([dt * DT for dt, _ in steps])
    ep = features(t, [s for _, s in steps],
                  force_ns=np.arange(len(forces)) * force_step * DT, force_n=forces)
    sc = score_episode(ep)
    assert 0.0 <= sc.held_s <= sc.duration_s + 1e-9
    assert 0.0 <= sc.held_fraction_after_first_view <= 1.0
    assert sc.success is (sc.time_to_first_view_s is not None)
    if sc.force_samples:
        assert 0.0 <= sc.time_above_5_n_s <= sc.time_above_4_5_n_s
        assert sc.time_above_4_5_n_s + sc.force_unknown_s <= sc.duration_s + 1e-9
    else:
        assert sc.time_above_5_n_s is None and sc.force_mean_n is None


# --- CSV -------------------------------------------------------------------------------------

def _csv_episode() -> Episode:
    t = grid(150, T0 + 123)                            # ns that a float of seconds would lose
    k = np.arange(150)
    ep = features(t, (k >= 20) & (k != 90))
    area = ep.area.copy()
    area[50] = math.nan
    mask = ep.mask_present.copy()
    mask[60] = False
    force = np.where(k < 10, math.nan, np.minimum(k / 20.0, 6.0))
    return Episode(feature_ns=t, area=area, dx=ep.dx + 0.01, lcf=ep.lcf, mask_present=mask,
                   force_ns=t[k >= 10], force_n=force[k >= 10])


def test_csv_round_trip(tmp_path):
    ep = _csv_episode()
    path = write_csv(tmp_path / 'episode.csv', ep)
    back = load_csv(path)
    np.testing.assert_array_equal(back.feature_ns, ep.feature_ns)
    np.testing.assert_array_equal(back.area, ep.area)
    np.testing.assert_array_equal(back.mask_present, ep.mask_present)
    np.testing.assert_array_equal(back.force_ns, ep.force_ns)
    a, b = score_episode(ep).as_dict(), score_episode(back).as_dict()
    assert b.pop('source') == 'csv' and b.pop('force_source') == 'force_n'
    a.pop('source'), a.pop('force_source')
    assert a == b
    assert b['success'] and b['force_peak_n'] == 6.0 and b['time_above_5_n_s'] > 0


def _write(path: Path, header: list[str], rows: list[list[str]]) -> Path:
    path.write_text('\n'.join(','.join(r) for r in [header, *rows]) + '\n')
    return path


GOOD = [['0.0', '0.1', '0.0', '0.9', '1', '2.0'], ['0.1', '0.1', '0.0', '0.9', 'true', ''],
        ['0.2', 'nan', 'nan', 'nan', '0', 'nan']]


@pytest.mark.parametrize('column', CSV_COLUMNS)
def test_csv_with_a_missing_column_names_it(tmp_path, column):
    keep = [i for i, c in enumerate(CSV_COLUMNS) if c != column]
    path = _write(tmp_path / 'e.csv', [CSV_COLUMNS[i] for i in keep],
                  [[r[i] for i in keep] for r in GOOD])
    with pytest.raises(ValueError, match=f"missing column '{column}'"):
        load_csv(path)


@pytest.mark.parametrize('column, value, why', [
    ('area', 'abc', "row 2, column 'area': 'abc' is not a number"),
    ('dx', '', "row 2, column 'dx': '' is not a number"),
    ('t_s', 'x1', "row 2, column 't_s': 'x1' is not a number"),
    ('t_s', '-1', "row 2, column 't_s': -1 is earlier"),
    ('t_s', 'inf', "row 2, column 't_s': 'inf' is not a finite time"),
    ('mask_present', 'maybe', "row 2, column 'mask_present'"),
    ('force_n', 'high', "row 2, column 'force_n': 'high' is not a number")])
def test_csv_with_a_bad_cell_names_the_column_and_row(tmp_path, column, value, why):
    rows = [list(r) for r in GOOD]
    rows[1][CSV_COLUMNS.index(column)] = value
    path = _write(tmp_path / 'e.csv', list(CSV_COLUMNS), rows)
    with pytest.raises(ValueError, match=re.escape(why)):
        load_csv(path)


def test_csv_extra_columns_spaces_and_empty_force(tmp_path):
    path = tmp_path / 'e.csv'
    path.write_text('note, t_s, area, dx, largest_component_fraction, mask_present, force_n\n'
                    + ''.join(f'x, {k / 10}, 0.1, 0.0, 0.9, 1, {"" if k % 2 else 3.0}\n'
                              for k in range(40)))
    ep = load_csv(path)
    assert ep.feature_ns.size == 40 and ep.force_ns.size == 20
    sc = score_episode(ep)
    assert sc.success and sc.time_to_first_view_s == pytest.approx(3.0)
    assert sc.force_mean_n == 3.0 and sc.force_gaps == 0


# --- real bags -------------------------------------------------------------------------------

# Distinct offsets of log time after the header stamp, per topic: the scorer must use the
# stamps, and no two messages share a log time (so a cut bag holds a prefix in log time).
LOG_AFTER = {'us/features': 150_000_001, 'dimc/state': 20_000_003, 'force/state': 1_000_007,
             'safety/state': 5_000_011, 'ft/wrench': 2_000_013}
START = T0 + 2 * NS


def _stamp(msg, t_ns: int):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, NS)
    return msg


def _session(seconds: float = 30.0, wrench: bool = False) -> list[tuple[int, str, object]]:
    """(log ns, topic, message) of a DIMC run: IDLE to 2 s, FIND to 8 s (the view shows from
    8 s), HOLD after; |F| ramps to 3 N over 2 s with a spike over 5 N at 20 s; the supervisor
    warns and retreats on it."""
    out = []
    n = round(seconds * 10)
    for k in range(n):
        t = T0 + k * DT
        shows = k >= 80
        m = ImageFeatures(area=0.09 if shows else 0.02, dx=0.05, largest_component_fraction=0.9,
                          coupling_quality=0.8, valid=k != 150, gate_reason='' if k != 150
                          else 'coupling')
        out.append((t, 'us/features', _stamp(m, t)))
        mode = 0 if k < 20 else (1 if k < 80 else 2)
        out.append((t, 'dimc/state', _stamp(DimcState(mode=mode, area=m.area), t)))
    for k in range(round(seconds * 50)):
        t = T0 + k * (NS // 50)
        s = k / 50
        f = min(s * 1.5, 3.0) + (2.4 if 20.0 <= s < 20.3 else 0.0)
        if wrench:
            w = WrenchStamped()
            w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = 0.6 * f, 0.0, 0.8 * f
            out.append((t, 'ft/wrench', _stamp(w, t)))
        else:
            out.append((t, 'force/state', _stamp(ForceState(force_norm_n=f,
                                                            force_target_n=3.0), t)))
    for s, level, why in [(0.0, 3, 'waiting_for_wrench'), (0.5, 0, ''), (20.0, 1, 'force_warn'),
                          (20.1, 2, 'force_retreat'), (20.4, 1, 'force_warn'), (20.6, 0, '')]:
        t = T0 + round(s * NS)
        out.append((t, 'safety/state', _stamp(SafetyState(level=level, reason=why), t)))
    out = [(t + LOG_AFTER[topic], topic, m) for t, topic, m in out]
    out.sort(key=lambda e: e[0])
    return out


def _write_bag(path: Path, msgs, metadata=None) -> Path:
    with BagWriter(path, metadata=metadata) as w:
        for log, topic, m in msgs:
            w.write(topic, m, log)
    return path


def _expected(msgs, **kw) -> Episode:
    """The Episode the bag should load as: header stamps, valid as mask_present."""
    def stamp(m):
        return m.header.stamp.sec * NS + m.header.stamp.nanosec
    by = {topic: [m for _, tp, m in msgs if tp == topic] for topic in LOG_AFTER}
    fe, di, fo, sa, wr = (by[t] for t in ('us/features', 'dimc/state', 'force/state',
                                          'safety/state', 'ft/wrench'))
    if wr:
        fo_ns = [stamp(m) for m in wr]
        fo_n = [math.sqrt(m.wrench.force.x ** 2 + m.wrench.force.y ** 2
                          + m.wrench.force.z ** 2) for m in wr]
    else:
        fo_ns, fo_n = [stamp(m) for m in fo], [m.force_norm_n for m in fo]
    return Episode(feature_ns=[stamp(m) for m in fe], area=[m.area for m in fe],
                   dx=[m.dx for m in fe], lcf=[m.largest_component_fraction for m in fe],
                   mask_present=[m.valid for m in fe], force_ns=fo_ns, force_n=fo_n,
                   safety_ns=[stamp(m) for m in sa], safety_level=[m.level for m in sa],
                   safety_reason=[m.reason for m in sa], dimc_ns=[stamp(m) for m in di],
                   dimc_mode=[m.mode for m in di], **kw)


def _core(d: dict) -> dict:
    for k in ('source', 'force_source', 'bag_truncated', 'bag_messages', 'bag_error'):
        d.pop(k)
    return d


@pytest.fixture(scope='module')
def session(tmp_path_factory):
    msgs = _session()
    bag = _write_bag(tmp_path_factory.mktemp('bags') / 'run', msgs,
                     metadata={'control_start_ns': START, 'scenario': 'test'})
    return bag, msgs


def test_a_real_bag_scores_like_its_streams(session):
    bag, msgs = session
    sc = score_file(bag)
    assert sc.source == 'bag' and not sc.bag_truncated and sc.bag_messages == len(msgs)
    assert sc.force_source == 'force/state'
    assert sc.start_from == 'metadata' and sc.start_ns == START
    assert _core(sc.as_dict()) == _core(score_episode(_expected(msgs,
                                                                control_start_ns=START)).as_dict())
    # the view shows from 8.0 s but frame 150 (15.0 s) is not valid: runs 8.0-14.9, 15.1-29.9
    assert sc.time_to_first_view_s == pytest.approx(11.0 - 2.0)
    assert sc.held_s == pytest.approx(6.9 + 14.8)
    assert sc.frames == 280 and sc.duration_s == pytest.approx(29.98 - 2.0)
    assert sc.forced_retreats == 1
    assert sc.supervisor_events == {'WARN': 2, 'RETREAT': 1, 'OK': 1}
    assert (sc.dimc_mode_end, sc.find_to_hold) == ('HOLD', 1)
    assert sc.force_peak_n == pytest.approx(5.4) and sc.force_peak_at_s == pytest.approx(18.0)
    assert sc.time_above_5_n_s == pytest.approx(0.3) and sc.force_gaps == 0
    assert sc.contact_at_s == pytest.approx(0.0)       # 3 N already at the start of control


def test_a_bag_without_force_state_uses_the_wrench_norm(tmp_path):
    msgs = _session(12.0, wrench=True)
    sc = score_file(_write_bag(tmp_path / 'mcap_only.mcap', msgs))
    assert sc.force_source == 'ft/wrench'
    assert sc.start_from == 'dimc/state'
    assert sc.force_peak_n == pytest.approx(3.0)
    assert _core(sc.as_dict()) == _core(score_episode(_expected(msgs)).as_dict())


def test_a_truncated_bag_is_scored_as_far_as_it_is_valid(session, tmp_path):
    bag, msgs = session
    (mcap,) = bag.glob('*.mcap')
    cut = tmp_path / 'cut.mcap'
    data = mcap.read_bytes()
    cut.write_bytes(data[:len(data) // 2])
    ep = load_bag(cut)
    assert ep.truncated and ep.control_start_ns == START
    sc = score_episode(ep)
    full = score_file(bag)
    assert sc.bag_truncated and 0 < sc.frames < full.frames
    assert sc.end_ns < full.end_ns
    prefix = msgs[:ep.messages]          # written in log-time order, no two at one time
    assert _core(sc.as_dict()) == _core(score_episode(_expected(prefix,
                                                                control_start_ns=START)).as_dict())


def test_a_malformed_message_is_skipped_and_reported(tmp_path):
    msgs = _session(6.0)
    with BagWriter(tmp_path / 'bad.mcap') as w:
        for k, (log, topic, m) in enumerate(msgs):
            if k == 40 and topic == 'us/features':
                w.write_raw(topic, 'rus_interfaces/msg/ImageFeatures', b'\x00\x01\x00\x00\x01', log)
            else:
                w.write(topic, m, log)
    sc = score_file(tmp_path / 'bad.mcap')
    assert '1 messages did not deserialize' in sc.bag_error and not sc.bag_truncated
    assert sc.frames == score_file(_write_bag(tmp_path / 'good.mcap', msgs)).frames - 1


def test_a_bag_that_is_not_a_bag_is_unusable(tmp_path):
    (tmp_path / 'x.mcap').write_bytes(b'not an mcap file at all')
    with pytest.raises(EpisodeError, match='not an MCAP'):
        load_bag(tmp_path / 'x.mcap')
    with pytest.raises(EpisodeError, match='no such bag'):
        load_bag(tmp_path / 'missing')


# --- CLI -------------------------------------------------------------------------------------

def test_cli_scores_a_bag_and_a_csv(session, tmp_path, capsys):
    bag, msgs = session
    assert main(['score', str(bag), '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['success'] and doc['start_from'] == 'metadata' and doc['forced_retreats'] == 1
    assert main(['score', str(bag), '--start-s', '9.0', '--duration-s', '2.5', '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert not doc['success'] and doc['duration_s'] == pytest.approx(2.5)
    assert doc['start_from'] == 'start_s'
    assert main(['score', str(bag), '--start-ns', str(START)]) == 0
    out = capsys.readouterr().out
    assert 'view: task-relevant at 9.00 s' in out and 'RETREAT:force_retreat 1' in out
    csv_path = write_csv(tmp_path / 'run.csv', _expected(msgs))
    assert main(['score', str(csv_path), '--json']) == 0
    assert json.loads(capsys.readouterr().out)['source'] == 'csv'
    assert main(['score', str(csv_path)]) == 0
    assert 'view: task-relevant' in capsys.readouterr().out


def test_cli_scores_a_failed_and_a_truncated_episode_with_exit_0(session, tmp_path, capsys):
    bag, _ = session
    (mcap,) = bag.glob('*.mcap')
    shutil.copy(mcap, tmp_path / 'whole.mcap')
    data = (tmp_path / 'whole.mcap').read_bytes()
    (tmp_path / 'cut.mcap').write_bytes(data[:len(data) // 3])
    assert main(['score', str(tmp_path / 'cut.mcap'), '--json']) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc['bag_truncated'] and doc['frames'] > 0
    assert main(['score', str(tmp_path / 'cut.mcap')]) == 0
    assert 'bag truncated' in capsys.readouterr().out
    assert main(['score', str(bag), '--duration-s', '3']) == 0
    assert 'never task-relevant' in capsys.readouterr().out


def test_cli_exits_2_on_unusable_input(tmp_path, capsys):
    assert main(['score', str(tmp_path / 'missing')]) == 2
    bad = _write(tmp_path / 'bad.csv', ['t_s', 'area'], [['0', '1']])
    assert main(['score', str(bad)]) == 2
    assert "missing column 'dx'" in capsys.readouterr().err
    (tmp_path / 'x.mcap').write_bytes(b'garbage')
    assert main(['score', str(tmp_path / 'x.mcap')]) == 2
    with pytest.raises(SystemExit) as exc:
        main(['score', str(bad), '--start-s', '1', '--start-ns', '5'])
    assert exc.value.code == 2
