"""Rules of the safety supervisor core, by example and as properties over random inputs."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from safety_supervisor.params import SupervisorParams
from safety_supervisor.supervisor import ZERO, Level, SafetySupervisor

P = SupervisorParams()
MS = 1_000_000
RETREAT = (0.0, 0.0, -P.retreat_speed_m_s, 0.0, 0.0, 0.0)


def fed(force_n: float = 2.0, t_ns: int = 0, **params) -> SafetySupervisor:
    sup = SafetySupervisor(replace(P, **params))
    sup.on_wrench((0.0, 0.0, force_n), t_ns)
    return sup


def test_no_wrench_yet_is_fault_with_zero_motion() -> None:
    sup = SafetySupervisor(P)
    sup.on_dimc((0.001, 0, 0, 0, 0.01, 0), 0)
    sup.on_force_cmd(0.001, 0)
    out = sup.step(MS)
    assert (out.level, out.reason, out.twist) == (Level.FAULT, 'waiting_for_wrench', ZERO)
    assert math.isnan(out.force_norm_n)


def test_merges_dimc_non_beam_axes_with_admittance_beam_axis() -> None:
    sup = fed(2.0)
    sup.on_dimc((0.001, 0.002, 0.009, 0.01, 0.02, 0.03), 0)   # its z is never used
    sup.on_force_cmd(0.0005, 0)
    out = sup.step(MS)
    assert out.level is Level.OK and out.reason == ''
    assert out.twist == (0.001, 0.002, 0.0005, 0.01, 0.02, 0.03)


def test_streams_never_received_contribute_zeros() -> None:
    sup = fed(2.0)
    assert sup.step(MS).twist == ZERO
    sup.on_force_cmd(0.001, MS)
    assert sup.step(2 * MS).twist == (0.0, 0.0, 0.001, 0.0, 0.0, 0.0)


def test_every_axis_is_clamped_to_its_cap() -> None:
    sup = fed(1.0)
    sup.on_dimc((0.03, -0.03, 0.0, 0.3, -0.3, 0.3), 0)
    sup.on_force_cmd(0.04, 0)
    lin, ang = P.max_linear_speed_m_s, P.max_angular_speed_rad_s
    assert sup.step(MS).twist == (lin, -lin, lin, ang, -ang, ang)


@pytest.mark.parametrize('force_n', [4.5, 4.7, 4.99])
def test_warn_blocks_motion_into_tissue_only(force_n: float) -> None:
    sup = fed(force_n)
    sup.on_dimc((0.001, 0, 0, 0, 0.02, 0), 0)
    sup.on_force_cmd(0.001, 0)
    out = sup.step(MS)
    assert (out.level, out.reason) == (Level.WARN, 'force_warn')
    assert out.twist == (0.001, 0.0, 0.0, 0.0, 0.02, 0.0)
    sup.on_force_cmd(-0.001, MS)
    assert sup.step(2 * MS).twist[2] == -0.001


def test_retreat_is_returned_by_the_crossing_wrench_itself() -> None:
    sup = fed(4.9)
    sup.step(MS)
    out = sup.on_wrench((0.0, 0.0, 5.0), 2 * MS)
    assert out is not None
    assert (out.level, out.reason, out.twist) == (Level.RETREAT, 'force_retreat', RETREAT)
    # Already retreating: nothing extra to publish, the tick keeps retreating.
    assert sup.on_wrench((0.0, 0.0, 5.5), 3 * MS) is None
    assert sup.step(4 * MS).twist == RETREAT


def test_force_norm_counts_every_axis() -> None:
    sup = SafetySupervisor(P)
    out = sup.on_wrench((3.0, 0.0, 4.0), 0)     # |F| = 5 N with only 4 N on the beam axis
    assert out is not None and out.level is Level.RETREAT


def test_retreat_holds_until_below_the_warning_line() -> None:
    sup = fed(5.2)
    t = MS
    for f in (5.1, 4.8, 4.51, 4.5):
        sup.on_wrench((0.0, 0.0, f), t)
        assert sup.step(t).level is Level.RETREAT, f
        t += MS
    sup.on_wrench((0.0, 0.0, 4.49), t)
    assert sup.step(t).level is Level.OK


def test_force_retreat_without_fresh_wrench_becomes_a_bounded_loss_retreat() -> None:
    sup = fed(6.0, retreat_max_travel_m=0.005)
    out = sup.step(int(P.wrench_timeout_s * 1e9) + MS)
    assert (out.level, out.reason) == (Level.RETREAT, 'wrench_stale')
    t = out_t = int(P.wrench_timeout_s * 1e9) + MS
    while out.level is Level.RETREAT and t - out_t < 10 * 10**9:
        t += 8 * MS
        out = sup.step(t)
    assert (out.level, out.reason, out.twist) == (Level.FAULT, 'retreat_travel_limit', ZERO)
    assert 0.9 < (t - out_t) * 1e-9 < 1.1     # 5 mm at 5 mm/s
    # A fresh wrench still above the warning line resumes the (unbounded) force retreat.
    sup.on_wrench((0.0, 0.0, 4.8), t)
    assert sup.step(t).reason == 'force_retreat'


def test_force_retreat_is_not_bounded_by_travel() -> None:
    sup = fed(6.0)
    for k in range(1, 3000):                 # 24 s at 125 Hz, 12 cm of travel at 5 mm/s
        sup.on_wrench((0.0, 0.0, 6.0), k * 8 * MS)
        assert sup.step(k * 8 * MS).twist == RETREAT


@pytest.mark.parametrize(('bad', 'reason'), [
    ((math.nan, 0.0, 1.0), 'wrench_nonfinite'),
    ((0.0, math.inf, 1.0), 'wrench_nonfinite'),
])
def test_non_finite_wrench_retreats_until_a_valid_one(bad, reason) -> None:
    sup = fed(2.0)
    out = sup.on_wrench(bad, MS)
    assert out is not None and (out.level, out.reason) == (Level.RETREAT, reason)
    assert out.force_norm_n == 2.0           # the last valid norm is kept for display
    sup.on_wrench((0.0, 0.0, 2.0), 2 * MS)
    assert sup.step(2 * MS).level is Level.OK


def test_stale_wrench_retreats() -> None:
    sup = fed(2.0)
    timeout = int(P.wrench_timeout_s * 1e9)
    assert sup.step(timeout).level is Level.OK
    out = sup.step(timeout + 1)
    assert (out.level, out.reason, out.twist) == (Level.RETREAT, 'wrench_stale', RETREAT)


@pytest.mark.parametrize(('feed', 'timeout_s', 'reason'), [
    ('dimc', P.dimc_timeout_s, 'dimc_stale'),
    ('force', P.admittance_timeout_s, 'force_cmd_stale'),
])
def test_command_loss_retreats(feed: str, timeout_s: float, reason: str) -> None:
    sup = fed(2.0)
    if feed == 'dimc':
        sup.on_dimc((0.0, 0.0, 0.0, 0.0, 0.01, 0.0), 0)
    else:
        sup.on_force_cmd(0.0005, 0)
    t = int(timeout_s * 1e9)
    sup.on_wrench((0.0, 0.0, 2.0), t)
    assert sup.step(t).level is Level.OK
    sup.on_wrench((0.0, 0.0, 2.0), t + MS)
    out = sup.step(t + MS)
    assert (out.level, out.reason, out.twist) == (Level.RETREAT, reason, RETREAT)


@pytest.mark.parametrize(('twist', 'reason'), [
    ((math.nan, 0, 0, 0, 0, 0), 'dimc_nonfinite'),
    ((0, 0, 0, 0, math.inf, 0), 'dimc_nonfinite'),
    ((0.06, 0, 0, 0, 0, 0), 'dimc_out_of_range'),
    ((0, 0, 0, 0, 0, -0.6), 'dimc_out_of_range'),
])
def test_invalid_dimc_command_retreats_until_replaced(twist, reason) -> None:
    sup = fed(2.0)
    sup.on_dimc(twist, 0)
    out = sup.step(MS)
    assert (out.level, out.reason, out.twist) == (Level.RETREAT, reason, RETREAT)
    sup.on_dimc((0, 0, 0, 0, 0.01, 0), 2 * MS)
    assert sup.step(2 * MS).twist == (0, 0, 0, 0, 0.01, 0)


def test_dimc_beam_axis_is_not_checked_because_it_is_never_used() -> None:
    sup = fed(2.0)
    sup.on_dimc((0, 0, math.nan, 0, 0, 0), 0)
    assert sup.step(MS).level is Level.OK


@pytest.mark.parametrize(('vz', 'reason'), [(math.nan, 'force_cmd_nonfinite'),
                                            (0.2, 'force_cmd_out_of_range')])
def test_invalid_force_command_retreats(vz: float, reason: str) -> None:
    sup = fed(2.0)
    sup.on_force_cmd(vz, 0)
    assert sup.step(MS).reason == reason


def test_loss_retreat_stops_after_its_travel_limit() -> None:
    sup = fed(2.0, retreat_max_travel_m=0.01)
    sup.on_dimc((0, 0, 0, 0, 0.01, 0), 0)
    t, period = 0, 8 * MS
    levels = []
    for _ in range(int(3.0 / 0.008)):        # 3 s: 2 s of retreat reach 10 mm at 5 mm/s
        t += period
        sup.on_wrench((0.0, 0.0, 2.0), t)
        levels.append(sup.step(t))
    retreating = [o for o in levels if o.level is Level.RETREAT]
    travelled = len(retreating) * period * 1e-9 * P.retreat_speed_m_s
    assert 0.01 - 2 * period * 1e-9 * P.retreat_speed_m_s <= travelled <= 0.01 + 1e-9
    assert (levels[-1].level, levels[-1].reason, levels[-1].twist) == (
        Level.FAULT, 'retreat_travel_limit', ZERO)
    # Fresh commands end the fault.
    sup.on_dimc((0, 0, 0, 0, 0.01, 0), t)
    assert sup.step(t + MS).level is Level.OK


def test_retreat_count_counts_entries() -> None:
    sup = fed(2.0)
    for k, f in enumerate((5.5, 5.5, 4.0, 5.5, 4.0)):
        sup.on_wrench((0.0, 0.0, f), (k + 1) * MS)
        sup.step((k + 1) * MS)
    assert sup.retreat_count == 2


# --------------------------------------------------------------------------------- properties
# Forces cluster around the thresholds, where the rules change; speeds span valid, clamped,
# out-of-range and non-finite; gaps are mostly short so streams stay fresh long enough to matter.
side_force = st.one_of(st.just(0.0), st.just(0.0), st.floats(-1.0, 1.0),
                       st.floats(-8.0, 8.0))
beam_force = st.one_of(st.floats(0.0, 7.0), st.sampled_from([4.49, 4.5, 4.75, 4.99, 5.0, 5.01]),
                       st.sampled_from([math.nan, math.inf, -math.inf]))
linear = st.floats(-0.015, 0.015)             # cap 0.01: some are clamped
angular = st.floats(-0.12, 0.12)              # cap 0.0873
bad = st.sampled_from([math.nan, math.inf, -math.inf, 0.06, -0.7, 2.0])
dimc_twist = st.one_of(
    st.tuples(linear, linear, linear, angular, angular, angular),
    st.tuples(st.one_of(linear, bad), linear, st.one_of(linear, bad), angular,
              st.one_of(angular, bad), angular))
events = st.lists(st.one_of(
    st.tuples(st.just('wrench'), st.tuples(side_force, side_force, beam_force)),
    st.tuples(st.just('dimc'), dimc_twist),
    st.tuples(st.just('force'), st.one_of(linear, bad)),
    st.tuples(st.just('step'), st.none()),
), min_size=30, max_size=150)
gaps_ms = st.lists(st.one_of(st.integers(0, 10), st.integers(0, 120)), min_size=150,
                   max_size=150)


@settings(max_examples=300, deadline=None)
@given(events, gaps_ms)
def test_envelope_holds_for_any_input_sequence(seq, gaps) -> None:
    sup = SafetySupervisor(P)
    t = 0
    last_wrench = None                       # (t_ns, finite, norm) of the newest wrench
    last_valid_norm = math.nan
    level_before = Level.FAULT
    commands = {}                            # stream -> (t_ns, valid, timeout_ns)
    latched = False                          # force retreat: set at >= retreat, cleared < warn
    for (kind, value), gap in zip(seq, gaps, strict=False):
        t += gap * MS
        outs = []
        if kind == 'wrench':
            finite = all(math.isfinite(v) for v in value)
            norm = math.sqrt(sum(v * v for v in value)) if finite else math.nan
            last_wrench = (t, finite, norm)
            if finite:
                last_valid_norm = norm
                latched = norm >= P.retreat_force_n or (latched and norm >= P.warn_force_n)
            out = sup.on_wrench(value, t)
            if finite and norm >= P.retreat_force_n:
                # -z immediately: from this callback, unless already retreating.
                assert out is not None or level_before is Level.RETREAT
            if out is not None:
                outs.append(out)
        elif kind == 'dimc':
            sup.on_dimc(value, t)
            lin, ang = (value[0], value[1]), value[3:]
            commands['dimc'] = (t, _valid(lin, ang), P.dimc_timeout_s * 1e9)
        elif kind == 'force':
            sup.on_force_cmd(value, t)
            commands['force'] = (t, _valid((value,), ()), P.admittance_timeout_s * 1e9)
        outs.append(sup.step(t))
        fresh = last_wrench is not None and last_wrench[1] and \
            t - last_wrench[0] <= P.wrench_timeout_s * 1e9
        for out in outs:
            _check_envelope(out, last_wrench, last_valid_norm, t)
            if latched and fresh:
                assert out.level is Level.RETREAT, 'force retreat released above the warn line'
        if last_wrench is not None and any(not ok or t - t_c > limit
                                           for t_c, ok, limit in commands.values()):
            assert outs[-1].level in (Level.RETREAT, Level.FAULT), 'command loss not handled'
            assert outs[-1].twist in (RETREAT, ZERO)
        level_before = outs[-1].level


def _valid(linear, angular) -> bool:
    return (all(math.isfinite(v) and abs(v) <= P.reject_linear_speed_m_s for v in linear)
            and all(math.isfinite(v) and abs(v) <= P.reject_angular_speed_rad_s
                    for v in angular))


def _check_envelope(out, last_wrench, last_valid_norm, t) -> None:
    vx, vy, vz, wx, wy, wz = out.twist
    assert all(math.isfinite(v) for v in out.twist)
    assert max(abs(vx), abs(vy), abs(vz)) <= P.max_linear_speed_m_s
    assert max(abs(wx), abs(wy), abs(wz)) <= P.max_angular_speed_rad_s
    if last_wrench is None:
        assert out.twist == ZERO
        return
    t_w, finite, norm = last_wrench
    if last_valid_norm >= P.warn_force_n:
        assert vz <= 0.0, 'motion into tissue above the warning line'
    stale = t - t_w > P.wrench_timeout_s * 1e9
    if finite and not stale and norm >= P.retreat_force_n:
        assert out.level is Level.RETREAT and out.twist == RETREAT
    if not finite or stale:
        assert out.level in (Level.RETREAT, Level.FAULT)
        assert out.twist in (RETREAT, ZERO)
    if out.level is Level.RETREAT:
        assert out.twist == RETREAT


def test_ticks_more_than_two_periods_apart_are_counted_late() -> None:
    sup = SafetySupervisor(P)                  # 125 Hz: 8 ms period, late beyond 16 ms
    t = 0
    for gap_ms in (8, 8, 16, 17, 8, 40, 8):
        t += gap_ms * 1_000_000
        sup.step(t)
    assert sup.ticks == 7 and sup.late_ticks == 2
    assert sup.max_tick_gap_ns == 40_000_000
    out = sup.output(t + 10**9)                # a look without a tick counts nothing
    assert sup.ticks == 7 and out.level is sup.step(t + 10**9).level
