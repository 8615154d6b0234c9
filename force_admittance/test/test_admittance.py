"""The admittance law: sign, dead band, clamp, loop off; and its schema."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from force_admittance.admittance import admittance_vz, force_norm
from force_admittance.params import DEFAULT_DAMPING_N_S_PER_M, AdmittanceParams
from rus_common.params import ParameterValueError

P = AdmittanceParams()


def test_default_damping_is_the_papers_time_constant_on_the_bench_stiffness() -> None:
    assert DEFAULT_DAMPING_N_S_PER_M == pytest.approx(12.0 * 374.0)
    # A 1 N deficit presses at 1/4488 m/s: the 0.374 N/mm contact closes it with tau = 12 s.
    assert admittance_vz(2.0, P).vz_m_s == pytest.approx(1.0 / 4488.0)


def test_presses_when_short_of_target_and_backs_off_when_over() -> None:
    assert admittance_vz(2.5, P).vz_m_s > 0.0
    assert admittance_vz(3.5, P).vz_m_s < 0.0


@pytest.mark.parametrize('force_n', [2.95, 3.0, 3.05])
def test_dead_band_holds_still(force_n: float) -> None:
    out = admittance_vz(force_n, P)
    assert out.vz_m_s == 0.0 and out.in_band


def test_just_outside_the_band_uses_the_full_error() -> None:
    out = admittance_vz(2.94, P)
    assert not out.in_band
    assert out.vz_m_s == pytest.approx(0.06 / P.damping_n_s_per_m)


def test_speed_is_clamped() -> None:
    p = replace(P, damping_n_s_per_m=100.0, max_speed_m_s=0.001)
    assert admittance_vz(0.0, p).vz_m_s == 0.001
    assert admittance_vz(9.0, p).vz_m_s == -0.001


def test_loop_off_commands_nothing_but_still_reports() -> None:
    out = admittance_vz(1.0, replace(P, enabled=False))
    assert out.vz_m_s == 0.0 and out.error_n == pytest.approx(2.0) and not out.in_band


def test_non_finite_force_is_an_error() -> None:
    with pytest.raises(ValueError):
        admittance_vz(math.nan, P)


def test_force_norm() -> None:
    assert force_norm((3.0, 0.0, 4.0)) == 5.0


@pytest.mark.parametrize(('name', 'value'), [
    ('force_target_n', 0.4), ('force_target_n', 4.01), ('max_speed_m_s', 0.011),
    ('dead_band_n', -0.01), ('damping_n_s_per_m', 10.0), ('probe_frame', ''),
    ('enabled', 'yes'),
])
def test_schema_refuses_by_name(name: str, value: object) -> None:
    with pytest.raises(ParameterValueError) as err:
        replace(P, **{name: value})
    assert err.value.name == name


@given(st.floats(0.0, 20.0), st.floats(0.5, 4.0), st.floats(100.0, 1e5), st.booleans())
def test_law_properties(force_n: float, target_n: float, damping: float, enabled: bool) -> None:
    p = replace(P, force_target_n=target_n, damping_n_s_per_m=damping, enabled=enabled)
    out = admittance_vz(force_n, p)
    assert abs(out.vz_m_s) <= p.max_speed_m_s
    assert out.in_band == (abs(target_n - force_n) <= p.dead_band_n)
    if out.in_band or not enabled:
        assert out.vz_m_s == 0.0
    else:
        assert math.copysign(1.0, out.vz_m_s) == math.copysign(1.0, target_n - force_n)
        assert out.vz_m_s != 0.0
