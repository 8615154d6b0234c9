"""Messages to YAML and requests from YAML, on the project's own interface classes."""

from __future__ import annotations

import math

import pytest
import yaml
from rcl_interfaces.msg import ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from std_srvs.srv import SetBool, Trigger

from rus_cli.errors import EXIT_USAGE, BadValue, CliError
from rus_cli.messages import (
    field_value,
    interface_class,
    message_to_yaml,
    parse_mapping,
    set_fields,
    split_type,
    to_plain,
)
from rus_interfaces.msg import SafetyState


def safety_state() -> SafetyState:
    msg = SafetyState(level=SafetyState.FAULT, reason='waiting_for_wrench',
                      force_norm_n=math.nan, warn_force_n=4.5, retreat_force_n=5.0,
                      retreat_count=2)
    msg.header.frame_id = 'probe'
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    return msg


def test_a_message_is_yaml_in_field_order_like_ros2_topic_echo() -> None:
    text = message_to_yaml(safety_state())
    assert text.startswith('header:\n  stamp:\n    sec: 12\n    nanosec: 345\n'
                           '  frame_id: probe\nlevel: 3\nreason: waiting_for_wrench\n'
                           'force_norm_n: .nan\n')
    loaded = yaml.safe_load(text)
    assert list(loaded) == list(SafetyState.get_fields_and_field_types())
    assert loaded['retreat_count'] == 2 and loaded['wrench_fresh'] is False
    assert math.isnan(loaded['force_norm_n'])


def test_sequences_and_strings_are_cut_at_the_truncate_length() -> None:
    value = ParameterValue(double_array_value=[float(i) for i in range(6)],
                           string_value='x' * 10)
    plain = to_plain(value, truncate_length=3)
    assert plain['double_array_value'] == [0.0, 1.0, 2.0, '...']
    assert plain['string_value'] == 'xxx...'
    assert to_plain(value)['double_array_value'] == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]


def test_flow_style_is_one_line() -> None:
    assert message_to_yaml(SetBool.Request(data=True), flow_style=True).strip() == \
        '{data: true}'
    assert message_to_yaml(Trigger.Request(), flow_style=True).strip() == '{}'


def test_a_request_is_filled_from_yaml_nested_and_sequences_included() -> None:
    req = SetParameters.Request()
    set_fields(req, parse_mapping(
        '{parameters: [{name: force_target_n, value: {type: 3, double_value: 2}}]}'))
    p = req.parameters[0]
    assert p.name == 'force_target_n'
    assert p.value.type == 3 and p.value.double_value == 2.0     # an int taken as a double
    get = GetParameters.Request()
    set_fields(get, parse_mapping('{names: [force_target_n, enabled]}'))
    assert list(get.names) == ['force_target_n', 'enabled']
    msg = SafetyState()
    set_fields(msg, {'header': {'frame_id': 'probe', 'stamp': {'sec': 3}}, 'level': 2})
    assert msg.header.frame_id == 'probe' and msg.header.stamp.sec == 3 and msg.level == 2


@pytest.mark.parametrize(('values', 'words'), [
    ({'dta': True}, "no field 'dta' (fields: data)"),
    ({'data': 'yes'}, "field 'data' (boolean) cannot take 'yes'"),
    ({'data': [True]}, "field 'data'"),
])
def test_a_bad_request_names_the_field(values, words) -> None:
    with pytest.raises(BadValue) as err:
        set_fields(SetBool.Request(), values)
    assert words in str(err.value)


def test_a_bad_nested_value_names_the_whole_path() -> None:
    with pytest.raises(BadValue, match=r"field 'header\.stamp\.sec'"):
        set_fields(SafetyState(), {'header': {'stamp': {'sec': 'soon'}}})
    with pytest.raises(BadValue, match=r"field 'parameters\[0\]\.name'"):
        set_fields(SetParameters.Request(), {'parameters': [{'name': 5}]})
    with pytest.raises(BadValue, match='expected a mapping'):
        set_fields(SafetyState(), {'header': 3})


@pytest.mark.parametrize('text', ['[1, 2]', 'data', '{data: [true'])
def test_a_request_must_be_a_yaml_mapping(text) -> None:
    with pytest.raises(BadValue) as err:
        parse_mapping(text)
    assert err.value.code == EXIT_USAGE


def test_an_empty_request_is_an_empty_mapping() -> None:
    assert parse_mapping('') == {} and parse_mapping(None) == {} and parse_mapping('{}') == {}


def test_fields_by_dotted_path() -> None:
    msg = safety_state()
    assert field_value(msg, 'header.frame_id') == 'probe'
    assert field_value(msg, 'header.stamp').sec == 12
    with pytest.raises(CliError, match="no field 'header.frame'"):
        field_value(msg, 'header.frame')
    with pytest.raises(CliError, match='is not a message'):
        field_value(msg, 'level.x')


def test_interface_classes_by_name() -> None:
    assert interface_class('rus_interfaces/msg/SafetyState') is SafetyState
    assert interface_class('rus_interfaces/SafetyState') is SafetyState
    assert interface_class('std_srvs/srv/Trigger', 'srv') is Trigger
    assert split_type('std_srvs/srv/SetBool', 'srv') == ('std_srvs', 'SetBool')


@pytest.mark.parametrize(('name', 'kind', 'words'), [
    ('std_srvs/srv/Nope', 'srv', "unknown service type 'std_srvs/srv/Nope'"),
    ('nope_msgs/msg/Thing', 'msg', "no msg package 'nope_msgs'"),
    ('std_srvs/srv/Trigger', 'msg', 'is not a message type name'),
    ('Trigger', 'srv', 'is not a service type name'),
    ('rus_interfaces/msg/SafetyState', 'srv', 'is not a service type name'),
])
def test_an_unknown_type_is_a_clear_error(name, kind, words) -> None:
    with pytest.raises(CliError) as err:
        interface_class(name, kind)
    assert words in str(err.value)


def test_values_are_checked_against_the_field_types() -> None:
    with pytest.raises(BadValue, match=r"field 'level' \(uint8\) cannot take 300: expected an "
                       r'integer in \[0, 255\]'):
        set_fields(SafetyState(), {'level': 300})
    with pytest.raises(BadValue, match='expected a number'):
        set_fields(SafetyState(), {'force_norm_n': 'high'})
    with pytest.raises(BadValue, match='expected a string'):
        set_fields(SafetyState(), {'reason': 5})
    with pytest.raises(BadValue, match='element 1: expected a string'):
        set_fields(GetParameters.Request(), {'names': ['a', 2]})
    with pytest.raises(BadValue, match='expected a list'):
        set_fields(GetParameters.Request(), {'names': 'a'})
