"""The command line without a graph: parsing, values checked before ROS starts, and the
hand-over to a real ros2 (a fake one on PATH that records what it was given)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from rus_cli.cli import build_parser, parse, ros2_to_defer_to
from rus_cli.errors import EXIT_USAGE, BadValue, CliError


@pytest.mark.parametrize(('argv', 'handler', 'checks'), [
    (['node', 'list'], 'node_list', {'all': False, 'spin_time': 3.0}),
    (['topic', 'list', '-t'], 'topic_list', {'show_types': True}),
    (['topic', 'info', 'safety/state', '-v'], 'topic_info',
     {'topic': 'safety/state', 'verbose': True}),
    (['topic', 'echo', '/safety/state', '--once', '--field', 'level'], 'topic_echo',
     {'limit': 1, 'field': 'level', 'type': None, 'qos_reliability': None}),
    (['topic', 'echo', 'x', 'std_msgs/msg/String', '-n', '3', '--qos-reliability',
      'best_effort', '--full-length'], 'topic_echo',
     {'limit': 3, 'type': 'std_msgs/msg/String', 'qos_reliability': 'best_effort',
      'truncate_length': None}),
    (['topic', 'hz', 'safety/state', '--window', '50', '--duration', '3'], 'topic_hz',
     {'window': 50, 'duration': 3.0, 'count': None}),
    (['param', 'list', '/force_admittance'], 'param_list', {'node': '/force_admittance'}),
    (['param', 'list'], 'param_list', {'node': None}),
    (['param', 'get', 'force_admittance', 'force_target_n'], 'param_get',
     {'node': 'force_admittance', 'name': 'force_target_n', 'timeout': 5.0}),
    (['param', 'set', '/force_admittance', 'force_target_n', '2.0'], 'param_set',
     {'parsed_value': ('double', 2.0)}),
    (['param', 'dump', '/force_admittance'], 'param_dump', {'node': '/force_admittance'}),
    (['param', 'describe', '/n', 'a', 'b'], 'param_describe', {'names': ['a', 'b']}),
    (['service', 'list', '-t'], 'service_list', {'show_types': True}),
    (['service', 'call', '/fr5/enable', 'std_srvs/srv/SetBool', '{data: true}'],
     'service_call', {'request': {'data': True}, 'type': 'std_srvs/srv/SetBool'}),
    (['service', 'call', '/fr5/tare', 'std_srvs/srv/Trigger', '--timeout', '1'],
     'service_call', {'request': {}, 'timeout': 1.0}),
    (['--no-defer', 'node', 'list', '--spin-time', '0.5'], 'node_list', {'spin_time': 0.5}),
])
def test_the_ros2_words_parse(argv, handler, checks) -> None:
    args = parse(argv)
    assert args.handler == handler
    for key, value in checks.items():
        assert getattr(args, key) == value, key


@pytest.mark.parametrize('argv', [
    [], ['node'], ['topic', 'echo'], ['topic', 'hz', 't', '--window', '1'],
    ['topic', 'hz', 't', '--duration', '0'], ['param', 'set', '/n', 'p'],
    ['service', 'call', '/s'], ['topic', 'echo', 't', '--qos-reliability', 'sometimes'],
    ['node', 'list', '--spin-time', '-1'], ['bag', 'play'],
])
def test_a_malformed_command_line_exits_2(argv, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        parse(argv)
    assert exc.value.code == 2
    assert 'usage: rus2' in capsys.readouterr().err


def test_values_are_read_before_any_ros_starts() -> None:
    with pytest.raises(BadValue, match='one type'):
        parse(['param', 'set', '/n', 'p', '[1, a]'])
    with pytest.raises(BadValue, match='not a YAML mapping'):
        parse(['service', 'call', '/s', 'std_srvs/srv/SetBool', '[true]'])
    with pytest.raises(CliError, match='not both') as err:
        parse(['topic', 'echo', 't', '--once', '-n', '2'])
    assert err.value.code == EXIT_USAGE


def test_every_verb_has_help() -> None:
    text = build_parser().format_help()
    for command in ('node', 'topic', 'param', 'service'):
        assert command in text
    assert '--no-defer' in text


def which_in(found: dict[str, str]):
    return lambda name, path=None: found.get(name)


def test_defers_to_a_ros2_on_path_unless_told_not_to() -> None:
    which = which_in({'ros2': '/opt/ros/jazzy/bin/ros2'})
    assert ros2_to_defer_to(['topic', 'list'], {}, which) == '/opt/ros/jazzy/bin/ros2'
    assert ros2_to_defer_to(['--no-defer', 'topic', 'list'], {}, which) is None
    assert ros2_to_defer_to(['topic', 'list'], {'RUS2_NO_DEFER': '1'}, which) is None
    assert ros2_to_defer_to(['topic', 'list'], {'RUS2_NO_DEFER': '0'}, which) is not None
    assert ros2_to_defer_to(['topic', 'list'], {}, which_in({})) is None


def test_a_ros2_that_is_rus2_itself_is_not_deferred_to(tmp_path) -> None:
    me = tmp_path / 'rus2'
    me.write_text('')
    (tmp_path / 'ros2').symlink_to(me)
    assert ros2_to_defer_to(['node', 'list'], {}, which_in({'ros2': str(tmp_path / 'ros2')}),
                            self_path=str(me)) is None


def fake_ros2(bin_dir: Path, record: Path, code: int = 7) -> None:
    script = bin_dir / 'ros2'
    script.write_text(f'#!/bin/sh\nprintf "%s\\n" "$0" "$@" > "{record}"\nexit {code}\n')
    script.chmod(0o755)


def test_rus2_execs_the_ros2_on_path_with_the_same_arguments(tmp_path, rus2_cmd) -> None:
    cmd, env_for = rus2_cmd
    record = tmp_path / 'argv.txt'
    fake_ros2(tmp_path, record)
    env = env_for(PATH=f'{tmp_path}{os.pathsep}{os.environ.get("PATH", "")}')
    env.pop('RUS2_NO_DEFER', None)
    args = ['param', 'set', '/force_admittance', 'force_target_n', '2.0']
    run = subprocess.run([*cmd, *args], env=env, capture_output=True, text=True, timeout=60)
    assert run.returncode == 7, run.stderr            # ros2's own exit code, through exec
    assert record.read_text().splitlines()[1:] == args
    assert run.stderr.count('running `ros2 param set') == 1
    assert str(tmp_path / 'ros2') in run.stderr


@pytest.mark.parametrize('how', ['flag', 'env'])
def test_no_defer_keeps_rus2_with_a_ros2_on_path(tmp_path, rus2_cmd, how) -> None:
    cmd, env_for = rus2_cmd
    record = tmp_path / 'argv.txt'
    fake_ros2(tmp_path, record)
    env = env_for(PATH=f'{tmp_path}{os.pathsep}{os.environ.get("PATH", "")}')
    env.pop('RUS2_NO_DEFER', None)
    if how == 'env':
        env['RUS2_NO_DEFER'] = '1'
    # A bad value: rus2's own answer, before any ROS starts.
    argv = [*cmd, *(['--no-defer'] if how == 'flag' else []), 'param', 'set', '/n', 'p', '[1, a]']
    run = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=60)
    assert not record.exists()
    assert run.returncode == EXIT_USAGE
    assert run.stderr.startswith('rus2: ') and 'one type' in run.stderr
    assert 'running `ros2' not in run.stderr
