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
