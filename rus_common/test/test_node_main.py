"""node_main.run on hostile start-up arguments: a params file with no section for the node, an
empty one, a YAML syntax error, a malformed ``-p`` override. Each ends start-up with a short fatal
line naming the file or the override (exit code 2), never a traceback and never a node running on
its defaults.

The console-script tests run ``force_admittance`` (it starts in well under a second); the
matching cases run ``run()`` in-process with a small node that reports whether the file's value
reached it, so rclpy itself says which sections apply."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import rclpy
from rclpy.node import Node

from rus_common.node_main import EXIT_CONFIG_ERROR, run

EXE = Path(sys.executable).parent / 'force_admittance'
# Generous: a rejected start-up takes a fraction of a second; a node that starts runs until this.
START_TIMEOUT_S = 30.0


def _start(cwd: Path, *ros_args: str) -> tuple[int, list[str]]:
    """Run force_admittance with ``ros_args``; (exit code, non-empty output lines)."""
    try:
        r = subprocess.run([str(EXE), '--ros-args', *ros_args], cwd=cwd, capture_output=True,
                           text=True, timeout=START_TIMEOUT_S, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or b'') + (exc.stderr or b'')
        out = out.decode(errors='replace') if isinstance(out, bytes) else out
        pytest.fail(f'the node started (on its defaults) instead of refusing: {out[-500:]}')
    lines = [ln for ln in (r.stdout + r.stderr).splitlines() if ln.strip()]
    return r.returncode, lines


def _fatal(lines: list[str], most: int = 2) -> str:
    """The one FATAL line among at most ``most`` (rcl logs its own refusal before it)."""
    assert not any('Traceback' in ln for ln in lines), '\n'.join(lines)
    assert len(lines) <= most, '\n'.join(lines)
    fatal = [ln for ln in lines if '[FATAL]' in ln]
    assert len(fatal) == 1, '\n'.join(lines)
    return fatal[0]


def test_an_empty_params_file_stops_start_up(tmp_path) -> None:
    (tmp_path / 'empty.yaml').write_text('')
    code, lines = _start(tmp_path, '--params-file', 'empty.yaml')
    line = _fatal(lines)
    assert code == EXIT_CONFIG_ERROR
    assert 'empty.yaml' in line and 'empty' in line.split('empty.yaml', 1)[1]
    assert '/force_admittance' in line


def test_another_nodes_params_file_stops_start_up_naming_its_sections(tmp_path) -> None:
    (tmp_path / 'other.yaml').write_text(
        'other_node:\n  ros__parameters:\n    force_target_n: 2.0\n'
        '/ns/third:\n  ros__parameters:\n    force_target_n: 2.0\n')
    code, lines = _start(tmp_path, '--params-file', 'other.yaml')
    line = _fatal(lines)
    assert code == EXIT_CONFIG_ERROR
    assert 'other.yaml' in line and 'other_node' in line and '/ns/third' in line
    assert '/force_admittance' in line


def test_a_yaml_syntax_error_is_one_fatal_line_naming_file_and_parameter(tmp_path) -> None:
    (tmp_path / 'bad.yaml').write_text(
        'force_admittance:\n  ros__parameters:\n    force_target_n: [2.0\n')
    code, lines = _start(tmp_path, '--params-file', 'bad.yaml')
    line = _fatal(lines)
    assert code == EXIT_CONFIG_ERROR
    assert 'bad.yaml' in line and "parameter 'force_target_n'" in line and 'line 3' in line


def test_a_malformed_override_is_one_fatal_line_naming_it(tmp_path) -> None:
    code, lines = _start(tmp_path, '-p', 'force_target_n:=[1')
    line = _fatal(lines)
    assert code == EXIT_CONFIG_ERROR
    assert 'force_target_n:=[1' in line and "parameter 'force_target_n'" in line


# ================================================================== in-process: rclpy as oracle
MARK = 7      # the value every section of the test files gives parameter x


class Probe(Node):
    """Declares x and, on its first timer tick, exits 0 when the file's x reached it, 3 when it
    runs on its default: with the fix, run() returns 0 or 2 and never 3."""

    NAME = 'rus_probe'

    def __init__(self, name: str = NAME) -> None:
        super().__init__(name)
        applied = self.declare_parameter('x', 0).value == MARK

        def verdict() -> None:
            raise SystemExit(0 if applied else 3)
        self.create_timer(0.0, verdict)


def _file(tmp_path: Path, key: str, name: str = 'p.yaml') -> str:
    path = tmp_path / name
    if key.startswith('nested:'):                 # nested namespace form: ns: {node: ...}
        ns, node = key[len('nested:'):].split('/')
        path.write_text(f'{ns}:\n  {node}:\n    ros__parameters:\n      x: {MARK}\n')
    else:
        path.write_text(f'"{key}":\n  ros__parameters:\n    x: {MARK}\n')
    return str(path)


@pytest.mark.parametrize(('section', 'ros_args', 'applies'), [
    ('rus_probe', [], True),
    ('/rus_probe', [], True),
    ('/**', [], True),
    ('/*', [], True),
    ('other_node', [], False),
    ('rus_probe', ['-r', '__node:=renamed'], False),
    ('renamed', ['-r', '__node:=renamed'], True),
    ('renamed', ['--remap', '__name:=renamed'], True),
    ('renamed', ['-r', 'rus_probe:__node:=renamed'], True),
    ('renamed', ['-r', 'other_node:__node:=renamed'], False),
    ('first', ['-r', '__node:=first', '-r', '__node:=second'], True),
    ('rus_probe', ['-r', '__ns:=/bench'], False),
    ('/bench/rus_probe', ['-r', '__ns:=/bench'], True),
    ('bench/rus_probe', ['-r', '__ns:=/bench'], True),
    ('nested:bench/rus_probe', ['-r', '__ns:=/bench'], True),
    ('/bench/*', ['-r', '__ns:=/bench'], True),
    ('/*', ['-r', '__ns:=/bench'], False),
    ('/**', ['-r', '__ns:=/a/b'], True),
    ('/**/rus_probe', ['-r', '__ns:=/a/b'], True),
    ('/a/*', ['-r', '__ns:=/a/b'], False),
    ('/z/renamed', ['-r', '__node:=renamed', '-r', 'renamed:__ns:=/z'], True),
    ('renamed', ['-r', '__node:=renamed', '-r', 'rus_probe:__ns:=/z'], True),
    ('/bench/rus_probe', ['--', '--ros-args', '-r', '__ns:=/bench'], True),
])
def test_a_params_file_either_applies_or_stops_start_up(tmp_path, section, ros_args,
                                                        applies) -> None:
    argv = ['probe', '--ros-args', '--params-file', _file(tmp_path, section), *ros_args]
    assert run(Probe.NAME, Probe, argv) == (0 if applies else EXIT_CONFIG_ERROR)


def test_every_params_file_must_apply(tmp_path) -> None:
    mine, other = _file(tmp_path, 'rus_probe', 'a.yaml'), _file(tmp_path, 'other', 'b.yaml')
    both = ['probe', '--ros-args', '--params-file', mine, '--params-file', other]
    assert run(Probe.NAME, Probe, both) == EXIT_CONFIG_ERROR
    assert run(Probe.NAME, Probe, ['probe', '--ros-args', '--params-file', mine,
                                   '--params-file', _file(tmp_path, '/**', 'c.yaml')]) == 0


def test_the_node_built_is_checked_when_its_name_is_not_the_one_given(tmp_path) -> None:
    # run() is told 'rus_probe' but the factory builds /elsewhere: the file is not for it.
    argv = ['probe', '--ros-args', '--params-file', _file(tmp_path, 'rus_probe')]
    assert run(Probe.NAME, lambda: Probe('elsewhere'), argv) == EXIT_CONFIG_ERROR
    assert not rclpy.ok()


@pytest.mark.parametrize(('ros_args', 'words'), [
    (['-p', 'x=1'], ["'x=1'", 'NAME:=VALUE']),
    (['-p', 'x:='], ["'x:='", "parameter 'x'"]),
    (['--param', 'x:=[1, a]'], ["'x:=[1, a]'", "parameter 'x'"]),
    (['-p', 'rus_probe:x:={a: [1}'], ['rus_probe:x:={a: [1', "parameter 'x'"]),
    (['-p'], ['-p']),
    (['--params-file'], ['--params-file']),
    (['--params-file', 'missing.yaml'], ['missing.yaml', 'cannot read']),
    # rcl warns, then errs, then the fatal line: three.
    (['-r', '__ns:=relative'], ['__ns:=relative']),
    (['--no-such-flag'], ['--no-such-flag']),
])
def test_malformed_arguments_end_in_one_fatal_line(tmp_path, capfd, ros_args, words) -> None:
    assert run(Probe.NAME, Probe, ['probe', '--ros-args', *ros_args]) == EXIT_CONFIG_ERROR
    out = capfd.readouterr()
    lines = [ln for ln in (out.out + out.err).splitlines() if ln.strip()]
    line = _fatal(lines, 3 if '-r' in ros_args else 2)
    for w in words:
        assert w in line, line


def test_an_rcl_refusal_of_good_yaml_names_file_and_parameter(tmp_path, capfd) -> None:
    path = tmp_path / 'mixed.yaml'
    path.write_text('rus_probe:\n  ros__parameters:\n    y: 1\n    x: [1, a]\n')
    assert run(Probe.NAME, Probe, ['probe', '--ros-args', '--params-file', str(path)]) \
        == EXIT_CONFIG_ERROR
    out = capfd.readouterr()
    line = _fatal([ln for ln in (out.out + out.err).splitlines() if ln.strip()])
    assert str(path) in line and "parameter 'x'" in line and '/project/src' not in line
