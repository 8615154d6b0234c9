"""Schema declaration on a real node: types, ranges, unknown names, run-time updates."""

from __future__ import annotations

from dataclasses import dataclass

import pytest
import rclpy
from rclpy.parameter import Parameter

from rus_common.params import ConfigError, ParameterValueError, declare, on_update
from rus_common.schema import param, validate


@dataclass(frozen=True)
class Schema:
    gain: float = param(1.0, 'A gain', unit='1/s', minimum=0.0, maximum=2.0)
    limit: float = param(5.0, 'A hard limit', unit='N', maximum=5.0, read_only=True)
    count: int = param(3, 'A count', minimum=1, maximum=10)
    label: str = param('probe', 'A label', read_only=True)
    on: bool = param(True, 'A switch')

    def __post_init__(self) -> None:
        validate(self)
        if self.gain > self.limit:
            raise ParameterValueError('gain', 'must not exceed limit')


def _node(**overrides):
    return rclpy.create_node('schema_test', parameter_overrides=[
        Parameter(k, value=v) for k, v in overrides.items()])


def test_defaults_and_overrides(rclpy_context) -> None:
    node = _node(gain=1.5, count=4)
    s = declare(node, Schema)
    assert s == Schema(gain=1.5, count=4)
    d = node.describe_parameter('limit')
    assert d.read_only and '[N]' in d.description and '<= 5.0' in d.additional_constraints
    node.destroy_node()


def test_an_integer_is_accepted_for_a_float(rclpy_context) -> None:
    s = declare(_node(gain=1), Schema)
    assert s.gain == 1.0 and isinstance(s.gain, float)


@pytest.mark.parametrize(('overrides', 'name'), [
    ({'gain': 3.0}, 'gain'),            # range
    ({'gain': 'fast'}, 'gain'),         # type
    ({'count': 1.5}, 'count'),          # type
    ({'limit': 6.0}, 'limit'),          # one-sided limit
    ({'on': 1}, 'on'),                  # type
    ({'gian': 1.0}, 'gian'),            # typo: unknown
])
def test_start_up_errors_name_the_parameter(rclpy_context, overrides, name) -> None:
    with pytest.raises(ConfigError, match=f"parameter '{name}'"):
        declare(_node(**overrides), Schema)


def test_cross_field_check(rclpy_context) -> None:
    with pytest.raises(ConfigError, match="parameter 'gain': must not exceed limit"):
        declare(_node(gain=2.0, limit=1.0), Schema)


def test_run_time_updates_go_through_the_schema(rclpy_context) -> None:
    node = _node()
    state = {'s': declare(node, Schema)}
    on_update(node, lambda: state['s'], lambda new: state.update(s=new))
    assert node.set_parameters([Parameter('gain', value=0.5)])[0].successful
    assert state['s'].gain == 0.5
    # Atomically: one bad value refuses the whole change.
    refused = node.set_parameters_atomically([Parameter('gain', value=1.9),
                                              Parameter('count', value=0)])
    assert not refused.successful
    assert state['s'].gain == 0.5 and state['s'].count == 3
    assert not node.set_parameters([Parameter('limit', value=1.0)])[0].successful  # read-only
    assert not node.set_parameters([Parameter('gain', value='x')])[0].successful
    node.destroy_node()


def test_parameter_messages_carry_each_type_and_leave_out_none():
    from rcl_interfaces.msg import ParameterType

    from rus_common.params import parameter_messages
    msgs = parameter_messages({'f': 2.0, 'on': False, 'n': 3, 's': 'x', 'skip': None})
    assert [(m.name, m.value.type) for m in msgs] == [
        ('f', ParameterType.PARAMETER_DOUBLE), ('on', ParameterType.PARAMETER_BOOL),
        ('n', ParameterType.PARAMETER_INTEGER), ('s', ParameterType.PARAMETER_STRING)]
    assert (msgs[0].value.double_value, msgs[1].value.bool_value, msgs[2].value.integer_value,
            msgs[3].value.string_value) == (2.0, False, 3, 'x')
    with pytest.raises(TypeError, match='skip2'):
        parameter_messages({'skip2': [1, 2]})
