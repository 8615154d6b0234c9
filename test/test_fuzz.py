"""The fuzz harness (benchmarks/fuzz.py) in CI: every target for a few hundred cases with no
violation and its rejections counted, and the harness's own checks shown to fail on a broken
parser (an unexpected exception, a hang, a silent drop, an unbounded allocation)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location('rus_fuzz', ROOT / 'benchmarks' / 'fuzz.py')
fuzz = importlib.util.module_from_spec(_spec)
sys.modules['rus_fuzz'] = fuzz
_spec.loader.exec_module(fuzz)

# Cases per target: about 2 s each on the 2-core development machine.
CASES = {'sonologger': 600, 'fr5_state_bridge': 400, 'fr5_state_emulator': 600, 'xmlrpc': 500,
         'mcap': 600, 'params': 500, 'ft_driver': 600}
# Rejection kinds each target's generator must reach in that many cases.
MUST_REJECT = {'sonologger': {'rejected (counted)'}, 'fr5_state_bridge': {'rejected (counted)'},
               'fr5_state_emulator': {'refused: frame_size', 'refused: integer range',
                                      'refused: vector length',
                                      'dropped by the bridge: nonfinite'},
               'xmlrpc': {'RpcLinkError', 'RpcCallError', 'RpcFault', 'RpcTimeout'},
               'mcap': {'read, chunks skipped (counted)', 'read, truncated (reported)'},
               'params': {'ConfigError: YAML', 'ConfigError: bad value',
                          'ConfigError: unknown key', 'ConfigError: structure'},
               'ft_driver': set()}


def test_every_target_is_run_here() -> None:
    assert set(CASES) == set(fuzz.TARGETS) == set(MUST_REJECT)


@pytest.mark.parametrize('name', sorted(CASES))
def test_a_short_fuzz_run_finds_no_violation(name: str) -> None:
    r = fuzz.run_target(name, CASES[name], seed=1, measure_coverage=False)
    assert r.violations == [], '\n'.join(r.lines())
    assert r.cases == CASES[name]
    assert MUST_REJECT[name] <= set(r.outcomes), r.outcomes
    if name != 'ft_driver':
        assert r.rejections > 0


def test_coverage_is_measured_and_reported() -> None:
    r = fuzz.run_target('sonologger', 200, seed=2)
    pct = r.coverage_percent()
    assert pct is not None and pct > 50.0, r.coverage
    assert any('line coverage' in line for line in r.lines())


from sonologger_driver.protocol import FrameParser as _REAL_FRAME_PARSER  # noqa: E402


class _Raising:
    """A Sonologger parser that raises on a byte it should only count."""

    def __init__(self) -> None:
        self._p = _REAL_FRAME_PARSER()

    def __getattr__(self, name: str):
        return getattr(self._p, name)

    def feed(self, data: bytes) -> list:
        if b'\x00' in data:
            raise IndexError('broken parser')
        return self._p.feed(data)


def test_the_harness_catches_an_unexpected_exception(monkeypatch) -> None:
    from sonologger_driver import protocol
    monkeypatch.setattr(protocol, 'FrameParser', _Raising)
    r = fuzz.run_target('sonologger', 50, seed=1, measure_coverage=False)
    assert r.violations and 'unexpected IndexError' in r.violations[0]
    assert fuzz.main(['--target', 'sonologger', '--cases', '20', '--no-coverage']) == 1


def test_the_harness_catches_a_silent_drop(monkeypatch) -> None:
    from fr5_bridge import protocol
    real = protocol.StateFrameParser.feed

    def drops_every_other(self, data):
        return real(self, data)[::2]          # frames lost, no counter says so
    monkeypatch.setattr(protocol.StateFrameParser, 'feed', drops_every_other)
    r = fuzz.run_target('fr5_state_bridge', 40, seed=1, measure_coverage=False)
    assert r.violations and any('states out' in v for v in r.violations)


def test_the_harness_catches_a_stray_error_type(monkeypatch) -> None:
    from rus_common import schema

    def leaks(*args, **kwargs):
        raise KeyError('ros__parameters')
    monkeypatch.setattr(schema, 'from_params_file', leaks)
    monkeypatch.setitem(fuzz.TARGETS, 'params', fuzz._params)
    r = fuzz.run_target('params', 5, seed=1, measure_coverage=False)
    assert len(r.violations) == 5 and 'unexpected KeyError' in r.violations[0]


def test_the_harness_catches_a_hang_and_an_allocation(monkeypatch) -> None:
    from fr5_bridge import protocol
    calls = []

    def hangs_then_allocates(self, data):
        calls.append(1)
        if len(calls) == 1:
            time.sleep(10)                    # SIGALRM ends it after case_timeout_s
        self.held = bytearray(80 << 20)       # 80 MB, as from a corrupt length field
        return []
    monkeypatch.setattr(protocol.StateFrameParser, 'feed', hangs_then_allocates)
    t0 = time.monotonic()
    r = fuzz.run_target('fr5_state_bridge', 1, seed=1, measure_coverage=False,
                        case_timeout_s=0.5)
    assert time.monotonic() - t0 < 5.0
    assert 'hang' in r.violations[0]
    r = fuzz.run_target('fr5_state_bridge', 1, seed=1, measure_coverage=False,
                        max_case_mb=64.0)
    assert any('allocated' in v for v in r.violations), r.violations


def test_one_case_replays_from_its_seed_and_index() -> None:
    import random
    t = fuzz.TARGETS['xmlrpc']()
    assert t.generate(random.Random(5 * 1_000_003 + 7)) == t.generate(random.Random(5_000_022))
    r = fuzz.run_target('xmlrpc', 1, seed=5, only_case=7, measure_coverage=False)
    assert r.cases == 1 and not r.violations


def test_the_hypothesis_engine_runs() -> None:
    r = fuzz.run_target('fr5_state_bridge', 100, seed=0, engine='hypothesis',
                        measure_coverage=False)
    assert r.cases >= 50 and not r.violations


def test_the_atheris_engine_runs() -> None:
    out = subprocess.run([sys.executable, str(ROOT / 'benchmarks' / 'fuzz.py'), '--engine',
                          'atheris', '--target', 'sonologger', '--cases', '300'],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert 'sonologger [atheris]: 300 cases' in out.stdout
