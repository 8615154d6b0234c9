"""from_params_file on damaged parameter files: every problem is a ConfigError naming the file,
in bounded time and with a bounded message (regressions found by ``benchmarks/fuzz.py --target
params``)."""

from __future__ import annotations

import dataclasses
import time

import pytest

from rus_common.schema import ConfigError, describe, from_params_file, param, validate


@dataclasses.dataclass(frozen=True)
class Params:
    rate_hz: float = param(125.0, 'rate', unit='Hz', minimum=1.0, maximum=1000.0)
    depth: int = param(3, 'depth', minimum=0, maximum=10)
    frame: str = param('probe', 'frame')

    def __post_init__(self) -> None:
        validate(self)


BOMB = ''.join(f'{c}: &{c} [{", ".join([f"*{p}"] * 9)}]\n'
               for p, c in zip('abcdef', 'bcdefg', strict=True))


@pytest.mark.parametrize('text', [
    '- 1\n- 2\n',                                    # not a mapping
    'node: 5\n',                                     # the node's block is not a mapping
    'node:\n  ros__parameters: [1, 2]\n',            # nor ros__parameters
    'node: {ros__parameters: {1: 2}}\n',             # a parameter name that is not a string
    'node:\n  ros__parameters:\n    rate_hz: ' + '9' * 400 + '\n',     # int too large for float
    'node:\n  ros__parameters:\n    depth: ' + '9' * 5000 + '\n',      # over Python's 4300 digits
    'node:\n  ros__parameters:\n    depth: 0x' + 'f' * 5000 + '\n',    # a huge int in hex
    'node:\n  ros__parameters:\n    frame: ' + '[' * 3000 + ']' * 3000 + '\n',  # deep nesting
    'node:\n  ros__parameters:\n    rate_hz: [1\n',  # not YAML
    '---\nnode: {}\n---\nb: 1\n',                    # two documents
])
def test_a_damaged_file_is_a_config_error_naming_it(tmp_path, text: str) -> None:
    path = tmp_path / 'p.yaml'
    path.write_text(text)
    t0 = time.monotonic()
    with pytest.raises(ConfigError) as err:
        from_params_file(Params, path, 'node')
    assert str(err.value).startswith(str(path))
    assert len(str(err.value)) < 1000
    assert time.monotonic() - t0 < 1.0


def test_an_alias_bomb_gives_a_short_message_at_once(tmp_path) -> None:
    path = tmp_path / 'p.yaml'
    path.write_text('a: &a ["x", "x", "x", "x", "x", "x", "x", "x", "x"]\n' + BOMB
                    + 'node:\n  ros__parameters:\n    frame: *g\n')
    t0 = time.monotonic()
    with pytest.raises(ConfigError, match="parameter 'frame': expected a string") as err:
        from_params_file(Params, path, 'node')
    assert len(str(err.value)) < 300 and time.monotonic() - t0 < 1.0


def test_not_utf8_a_missing_file_and_a_huge_one(tmp_path) -> None:
    bad = tmp_path / 'bad.yaml'
    bad.write_bytes(b'node:\n  ros__parameters:\n    frame: \xff\xfe\n')
    with pytest.raises(ConfigError, match='not UTF-8'):
        from_params_file(Params, bad, 'node')
    with pytest.raises(ConfigError, match='cannot read'):
        from_params_file(Params, tmp_path / 'missing.yaml', 'node')
    huge = tmp_path / 'huge.yaml'
    huge.write_text('# ' + 'x' * (2 << 20) + '\n')
    with pytest.raises(ConfigError, match='larger than'):
        from_params_file(Params, huge, 'node')


def test_a_good_file_still_loads(tmp_path) -> None:
    path = tmp_path / 'p.yaml'
    path.write_text('node:\n  ros__parameters:\n    rate_hz: 200\n    depth: 4\n')
    assert from_params_file(Params, path, 'node') == Params(rate_hz=200.0, depth=4)


def test_describe_is_bounded() -> None:
    assert describe(10 ** 5000) == 'an integer of 16610 bits'
    assert len(describe([[list(range(10 ** 5))]] * 10 ** 5)) < 100
    assert describe([10 ** 5000]) == 'a list'
    with pytest.raises(ValueError, match='does not fit a float'):
        Params(rate_hz=10 ** 400)


# ================================================================== sections, as rcl reads them
def test_a_yaml_error_is_one_line_naming_the_parameter_and_its_line(tmp_path) -> None:
    path = tmp_path / 'p.yaml'
    path.write_text('node:\n  ros__parameters:\n    depth: 3\n    rate_hz: [2.0\n')
    with pytest.raises(ConfigError) as err:
        from_params_file(Params, path, 'node')
    msg = str(err.value)
    assert '\n' not in msg and msg.startswith(f'{path}: not valid YAML')
    assert "parameter 'rate_hz' (line 4)" in msg


def test_a_yaml_error_outside_the_parameters_names_the_place(tmp_path) -> None:
    from rus_common.params_file import sections
    path = tmp_path / 'p.yaml'
    path.write_text('node:\n  ros__parameters:\n    depth: 3\n  : x\n   bad\n')
    with pytest.raises(ConfigError) as err:
        sections(path)
    msg = str(err.value)
    assert '\n' not in msg and msg.startswith(f'{path}: not valid YAML at line ')
    assert 'parameter' not in msg


def test_sections_are_the_paths_to_ros_parameters(tmp_path) -> None:
    from rus_common.params_file import sections
    path = tmp_path / 'p.yaml'
    path.write_text('a:\n  ros__parameters: {x: 1}\n'
                    '/b/c:\n  ros__parameters: {}\n'
                    'ns:\n  d:\n    ros__parameters:\n      ros__parameters_like: 1\n'
                    '"/**":\n  ros__parameters: {x: 2}\n'
                    'not_a_section: {x: 1}\n')
    assert sections(path) == ['a', '/b/c', 'ns/d', '/**']
    empty = tmp_path / 'empty.yaml'
    empty.write_text('# only a comment\n')
    assert sections(empty) is None


@pytest.mark.parametrize(('section', 'fqn', 'applies'), [
    ('fa', '/fa', True), ('/fa', '/fa', True), ('fa', '/ns/fa', False),
    ('ns/fa', '/ns/fa', True), ('/ns/fa', '/ns/fa', True), ('/**', '/ns/deep/fa', True),
    ('/*', '/fa', True), ('/*', '/ns/fa', False), ('/ns/*', '/ns/fa', True),
    ('/**/fa', '/fa', True), ('/**/fa', '/a/b/fa', True), ('/**/fa', '/a/b/fb', False),
    ('f', '/fa', False), ('fa_b', '/fa', False),
])
def test_a_section_applies_as_rclpy_matches_it(section, fqn, applies) -> None:
    from rus_common.params_file import section_applies
    assert section_applies(section, fqn) is applies


@pytest.mark.parametrize(('args', 'fqn'), [
    ([], '/fa'),
    (['--ros-args', '-r', '__node:=b'], '/b'),
    (['--ros-args', '-r', '__node:=b', '-r', '__node:=c'], '/b'),
    (['--ros-args', '-r', 'other:__node:=b'], '/fa'),
    (['--ros-args', '-r', 'fa:__node:=b', '-r', 'b:__ns:=/x/y'], '/x/y/b'),
    (['--ros-args', '-r', '__node:=b', '-r', 'fa:__ns:=/x'], '/b'),
    (['--ros-args', '-r', '__ns:=/', '-r', '__ns:=/x'], '/fa'),
    (['--ros-args', '-r', 'topic:=other', '--', '-r', '__node:=not_ros'], '/fa'),
    (['-r', '__node:=not_ros', '--ros-args', '--log-level', 'info', '--remap', '__name:=b'],
     '/b'),
])
def test_the_node_name_after_remapping(args, fqn) -> None:
    from rus_common.params_file import node_fqn
    assert node_fqn(['exe', *args], 'fa') == fqn
