"""Parameter values read as ros2 param reads them, printed and dumped as it does."""

from __future__ import annotations

import math

import pytest
import yaml

from rus_cli.errors import EXIT_USAGE, BadValue
from rus_cli.values import classify, describe, file_key, nest, param_file, parse_value


@pytest.mark.parametrize(('text', 'kind', 'value'), [
    ('2.0', 'double', 2.0),
    ('2', 'integer', 2),
    ('-3', 'integer', -3),
    ('1e-3', 'double', 1e-3),
    ('.nan', 'double', math.nan),
    ('true', 'bool', True),
    ('False', 'bool', False),
    ('probe', 'string', 'probe'),
    ('"2.0"', 'string', '2.0'),
    ("''", 'string', ''),
    ('[1, 2, 3]', 'integer_array', [1, 2, 3]),
    ('[1.0, 2]', 'double_array', [1.0, 2.0]),
    ('[true, false]', 'bool_array', [True, False]),
    ('[a, b]', 'string_array', ['a', 'b']),
    ('9223372036854775807', 'integer', 2 ** 63 - 1),
])
def test_values_read_as_yaml_like_ros2_param_set(text, kind, value) -> None:
    got_kind, got = parse_value(text)
    assert got_kind == kind
    if isinstance(value, float) and math.isnan(value):
        assert math.isnan(got)
    else:
        assert got == value
        assert type(got) is type(value)
    if kind == 'double_array':
        assert all(isinstance(v, float) for v in got)


@pytest.mark.parametrize(('text', 'words'), [
    ('[1, a]', 'one type'),
    ('[true, 1]', 'one type'),
    ('[]', 'empty list'),
    ('{a: 1}', 'mapping'),
    ('a: b', 'mapping'),
    ('', 'no value'),
    ('~', 'no value'),
    ('[1, 2', 'not a YAML value'),
    ('"unclosed', 'not a YAML value'),
    ('2026-01-01', 'YAML date'),
    ('9223372036854775808', '64-bit'),
    ('[[1], [2]]', 'one type'),
])
def test_values_no_parameter_can_hold_are_refused_with_a_reason(text, words) -> None:
    with pytest.raises(BadValue) as err:
        parse_value(text)
    assert words in str(err.value)
    assert err.value.code == EXIT_USAGE


def test_classify_takes_yaml_loaded_data() -> None:
    assert classify(3.5) == ('double', 3.5)
    assert classify(['x']) == ('string_array', ['x'])


@pytest.mark.parametrize(('kind', 'value', 'line'), [
    ('double', 3.0, 'Double value is: 3.0'),
    ('integer', 5, 'Integer value is: 5'),
    ('bool', True, 'Boolean value is: True'),
    ('string', 'probe', 'String value is: probe'),
    ('double_array', [1.0, 2.0], 'Double values are: [1.0, 2.0]'),
    ('string_array', ['a'], "String values are: ['a']"),
])
def test_get_prints_ros2_params_words(kind, value, line) -> None:
    assert describe(kind, value) == line


def test_describe_refuses_an_unknown_kind() -> None:
    with pytest.raises(ValueError):
        describe('quaternion', 1)


@pytest.mark.parametrize(('node', 'key'), [
    ('/force_admittance', 'force_admittance'),
    ('force_admittance', 'force_admittance'),
    ('/arm/fr5_bridge', '/arm/fr5_bridge'),
])
def test_the_file_key_is_the_config_files_spelling(node, key) -> None:
    assert file_key(node) == key


def test_dotted_names_nest_and_a_clash_stays_flat() -> None:
    assert nest({'a.b': 1, 'a.c': 2, 'd': 3}) == {'a': {'b': 1, 'c': 2}, 'd': 3}
    assert nest({'a': 1, 'a.b': 2}) == {'a': 1, 'a.b': 2}
    assert nest({'x.y.z': True}) == {'x': {'y': {'z': True}}}


def test_a_dump_is_a_parameter_file_that_loads_back_exactly() -> None:
    params = {'force_target_n': 3.0, 'enabled': True, 'damping_n_s_per_m': 4488.0,
              'max_angular_speed_rad_s': 0.0873, 'probe_frame': 'probe', 'rate': 125,
              'gains': [0.1, 0.2], 'names': ['a', 'b'], 'nan': math.nan}
    text = param_file('/force_admittance', params)
    assert text.startswith('force_admittance:\n  ros__parameters:\n')
    loaded = yaml.safe_load(text)['force_admittance']['ros__parameters']
    assert math.isnan(loaded.pop('nan'))
    assert loaded == {k: v for k, v in params.items() if k != 'nan'}
    assert list(loaded) == sorted(loaded)
    # Same spelling as config/*.yaml: one parameter per line, floats as written.
    assert '    damping_n_s_per_m: 4488.0\n' in text
    assert '    max_angular_speed_rad_s: 0.0873\n' in text
