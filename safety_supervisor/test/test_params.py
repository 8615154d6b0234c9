"""The supervisor's schema: defaults valid, hard limits that no configuration can exceed."""

from dataclasses import replace

import pytest

from rus_common.params import ParameterValueError
from safety_supervisor import params as sp
from safety_supervisor.params import SupervisorParams


def test_defaults_are_the_paper_envelope() -> None:
    p = SupervisorParams()
    assert (p.warn_force_n, p.retreat_force_n, p.rate_hz) == (4.5, 5.0, 125.0)


@pytest.mark.parametrize(('name', 'value'), [
    ('retreat_force_n', sp.HARD_RETREAT_FORCE_N + 0.01),
    ('warn_force_n', sp.HARD_WARN_FORCE_N + 0.01),
    ('max_linear_speed_m_s', sp.HARD_MAX_LINEAR_SPEED_M_S * 1.01),
    ('max_angular_speed_rad_s', sp.HARD_MAX_ANGULAR_SPEED_RAD_S * 1.01),
    ('wrench_timeout_s', sp.HARD_MAX_WRENCH_TIMEOUT_S + 0.01),
    ('dimc_timeout_s', sp.HARD_MAX_COMMAND_TIMEOUT_S + 0.01),
    ('admittance_timeout_s', sp.HARD_MAX_COMMAND_TIMEOUT_S + 0.01),
    ('retreat_max_travel_m', sp.HARD_MAX_RETREAT_TRAVEL_M + 0.001),
    ('retreat_speed_m_s', sp.HARD_MIN_RETREAT_SPEED_M_S / 2),
    ('rate_hz', 20.0),
    ('retreat_force_n', float('nan')),
    ('retreat_force_n', 'five'),
    ('probe_frame', ''),
])
def test_values_beyond_hard_limits_are_refused_by_name(name: str, value: object) -> None:
    with pytest.raises(ParameterValueError) as err:
        replace(SupervisorParams(), **{name: value})
    assert err.value.name == name
    assert f"'{name}'" in str(err.value)


@pytest.mark.parametrize(('changes', 'name'), [
    ({'warn_force_n': 4.0, 'retreat_force_n': 4.0}, 'warn_force_n'),
    ({'retreat_speed_m_s': 0.008, 'max_linear_speed_m_s': 0.005}, 'retreat_speed_m_s'),
    ({'reject_linear_speed_m_s': 0.005}, 'reject_linear_speed_m_s'),
    ({'reject_angular_speed_rad_s': 0.01}, 'reject_angular_speed_rad_s'),
    ({'wrench_timeout_s': 0.01}, 'wrench_timeout_s'),
])
def test_cross_field_checks_name_the_parameter(changes: dict, name: str) -> None:
    with pytest.raises(ParameterValueError) as err:
        replace(SupervisorParams(), **changes)
    assert err.value.name == name


def test_stricter_envelope_is_allowed() -> None:
    p = replace(SupervisorParams(), warn_force_n=2.0, retreat_force_n=2.5,
                max_linear_speed_m_s=0.005, retreat_speed_m_s=0.004)
    assert p.retreat_force_n == 2.5


def test_speed_ceilings_are_the_shared_ones_and_bind_the_schema() -> None:
    """The supervisor's caps are rus_common.safety_limits' (the bridge reads the same), and the
    schema's maxima are those ceilings, not copies that could drift apart."""
    from dataclasses import fields

    from rus_common import safety_limits as lim
    assert sp.HARD_MAX_LINEAR_SPEED_M_S is lim.HARD_MAX_LINEAR_SPEED_M_S
    assert sp.HARD_MAX_ANGULAR_SPEED_RAD_S is lim.HARD_MAX_ANGULAR_SPEED_RAD_S
    maxima = {f.name: f.metadata['maximum'] for f in fields(SupervisorParams)}
    assert maxima['max_linear_speed_m_s'] == lim.HARD_MAX_LINEAR_SPEED_M_S
    assert maxima['max_angular_speed_rad_s'] == lim.HARD_MAX_ANGULAR_SPEED_RAD_S
