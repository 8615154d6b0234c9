"""Fuzz the stack's parsers of untrusted bytes: cases/s, rejections by kind, memory, coverage.

    .venv/bin/python benchmarks/fuzz.py [--target all] [--cases 100000] [--seed 0]
                                        [--engine random|hypothesis|atheris] [--no-coverage]

Targets (``--target``, several may be given; ``all`` is every one):

- ``sonologger``: :class:`sonologger_driver.protocol.FrameParser`, streams of intact frames,
  garbage, damaged frames, repeated and skipped sequence numbers in random chunks; every fourth
  case arbitrary bytes;
- ``fr5_state_bridge``: :class:`fr5_bridge.protocol.StateFrameParser` on encoded random states
  (every layout size), garbage, damaged and non-finite frames; every fourth case arbitrary bytes;
- ``fr5_state_emulator``: the emulator's encoder (:mod:`fr5_emulator.state_packet`) on random
  snapshots, decoded by the bridge's parser and the emulator's own unpacker; invalid snapshots
  must be refused with ``ValueError``;
- ``xmlrpc``: :class:`fr5_bridge.client.RpcClient` (``call``, ``command``, ``get``) against
  hostile controller replies, fed through the real ``http.client`` and ``xmlrpc.client`` over a
  scripted socket: wrong types, faults, malformed, truncated, huge and deep XML, entity bombs,
  bad HTTP, a stalled socket; only :class:`fr5_bridge.errors.ControllerRpcError` may come out;
- ``mcap``: :class:`rus_bag.reader.BagReader` on mutations of small bags written by rus_bag's
  writer (zstd, lz4, none): bit flips, byte changes, cuts, record, chunk and string length
  fields set to other values, inserted, deleted and repeated ranges; only ``BagError`` may come
  out (at open), the messages come out in log-time order and a loss is always reported;
- ``params``: :func:`rus_common.schema.from_params_file` with the supervisor's and the bridge's
  schemas on mutated YAML parameter files (wrong types, unknown keys, huge numbers, NaN/inf,
  non-mapping documents, aliases, deep nesting, damaged text); every rejection must be a
  ``ConfigError`` naming the file;
- ``ft_driver``: :mod:`ft_driver.fuzz_parser` (the PX6D frame parser's own fuzz run).

Engines: ``random`` (structure-aware generators, the default; case ``k`` of seed ``s`` is the
same on every run, ``--only-case k`` replays it), ``hypothesis`` (``st.binary()`` through each
target's bytes decoder, shrinking a failure) and ``atheris`` (coverage-guided libFuzzer on the
same decoder; one subprocess per target, since ``atheris.Fuzz`` never returns).

Checked per case: no exception but the documented ones (each counted by kind as a rejection),
the target's invariants (above), no case longer than ``--case-timeout-s``, and on every 64th
case a traced allocation peak under ``--max-case-mb``. Per target it prints the cases, cases/s
(with coverage measurement on, unless ``--no-coverage``), the rejections by kind, the peak RSS
growth (bounded by ``--max-rss-growth-mb``) and the line coverage of the fuzzed modules
(the ``coverage`` package). Exits 1 on any violation. Imports no ROS: the seed bags are written
by a subprocess. ``test/test_fuzz.py`` runs every target for a few hundred cases.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import dataclasses
import gzip
import http.client
import io
import math
import os
import random
import resource
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import traceback
import tracemalloc
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


class Violation(AssertionError):
    """An invariant of the target failed."""


class CaseTimeout(BaseException):
    """A case ran past its time limit (BaseException: a target's ``except Exception`` cannot
    swallow it)."""


# ============================================================================ the harness

@dataclasses.dataclass
class Target:
    """One fuzz target. ``setup(workdir)`` returns a state; ``generate(rng)`` makes a case
    (random engine); ``from_bytes(data)`` makes one from raw bytes (hypothesis, atheris);
    ``run(state, case)`` runs it, raises :class:`Violation` on a broken invariant and returns
    what happened ('accepted' or a rejection kind) plus extra counts. ``coverage`` names the
    fuzzed code: (file relative to the repository, qualified name or None for all of it)."""

    name: str
    setup: Callable[[Path], Any]
    generate: Callable[[random.Random], Any]
    from_bytes: Callable[[bytes], Any]
    run: Callable[[Any, Any], tuple[str, dict[str, int]]]
    coverage: tuple[tuple[str, str | None], ...]
    max_len: int = 4096


@dataclasses.dataclass
class Result:
    target: str
    engine: str
    cases: int = 0
    seconds: float = 0.0
    outcomes: collections.Counter = dataclasses.field(default_factory=collections.Counter)
    counts: collections.Counter = dataclasses.field(default_factory=collections.Counter)
    violations: list[str] = dataclasses.field(default_factory=list)
    rss_growth_mb: float = 0.0
    max_case_mb: float = 0.0
    coverage: dict[str, tuple[int, int]] = dataclasses.field(default_factory=dict)

    @property
    def cases_per_s(self) -> float:
        return self.cases / self.seconds if self.seconds else 0.0

    @property
    def rejections(self) -> int:
        return sum(n for k, n in self.outcomes.items() if k != 'accepted')

    def coverage_percent(self) -> float | None:
        if not self.coverage:
            return None
        hit = sum(h for h, _ in self.coverage.values())
        total = sum(t for _, t in self.coverage.values())
        return 100.0 * hit / total if total else None

    def lines(self) -> list[str]:
        out = [f'{self.target} [{self.engine}]: {self.cases} cases in {self.seconds:.1f} s: '
               f'{self.cases_per_s:.0f} cases/s; {len(self.violations)} violations; peak RSS '
               f'+{self.rss_growth_mb:.1f} MB, largest traced case {self.max_case_mb:.2f} MB']
        out.append('  outcomes: ' + ', '.join(f'{k} {n}' for k, n in
                                             sorted(self.outcomes.items())))
        if self.counts:
            out.append('  counted: ' + ', '.join(f'{k} {n}' for k, n in
                                                sorted(self.counts.items()) if n))
        pct = self.coverage_percent()
        if pct is not None:
            parts = [f'{name} {100.0 * h / t:.0f}% ({h}/{t})' if t else f'{name} -'
                     for name, (h, t) in self.coverage.items()]
            out.append(f'  line coverage {pct:.1f}%: ' + ', '.join(parts))
        out += [f'  VIOLATION {v}' for v in self.violations[:5]]
        return out


@contextlib.contextmanager
def case_deadline(seconds: float) -> Iterator[None]:
    """Raise :class:`CaseTimeout` in the main thread after ``seconds`` (SIGALRM)."""
    if seconds <= 0 or not hasattr(signal, 'setitimer'):
        yield
        return

    def expire(signum: int, frame: Any) -> None:
        raise CaseTimeout(f'case ran past {seconds:g} s')

    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _maxrss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0   # KiB on Linux


def _short(case: Any, limit: int = 300) -> str:
    text = repr(case)
    return text if len(text) <= limit else text[:limit] + f'... ({len(text)} chars)'


class Runner:
    """Runs cases of one target with the checks; collects a :class:`Result`."""

    TRACE_EVERY = 64

    def __init__(self, target: Target, engine: str, workdir: Path, *, case_timeout_s: float,
                 max_case_mb: float) -> None:
        self.target = target
        self.state = target.setup(workdir)
        self.result = Result(target.name, engine)
        self.case_timeout_s = case_timeout_s
        self.max_case_mb = max_case_mb

    def one(self, case: Any, label: str) -> None:
        r = self.result
        traced = r.cases % self.TRACE_EVERY == 0
        r.cases += 1
        if traced:
            tracemalloc.start()
        try:
            with case_deadline(self.case_timeout_s):
                outcome, counts = self.target.run(self.state, case)
        except Violation as exc:
            r.violations.append(f'{label}: {exc}; case {_short(case)}')
            outcome, counts = 'VIOLATION', {}
        except CaseTimeout as exc:
            r.violations.append(f'{label}: hang: {exc}; case {_short(case)}')
            outcome, counts = 'VIOLATION', {}
        except Exception as exc:
            tb = traceback.format_exception(exc)[-3:]
            r.violations.append(f'{label}: unexpected {type(exc).__name__}: {exc}; case '
                                f'{_short(case)}\n' + ''.join(tb))
            outcome, counts = 'VIOLATION', {}
        finally:
            if traced:
                peak = tracemalloc.get_traced_memory()[1] / 2**20
                tracemalloc.stop()
                r.max_case_mb = max(r.max_case_mb, peak)
                if peak > self.max_case_mb:
                    r.violations.append(f'{label}: allocated {peak:.1f} MB (limit '
                                        f'{self.max_case_mb:g} MB); case {_short(case)}')
        r.outcomes[outcome] += 1
        r.counts.update(counts)


def _import_time_lines(tree: Any) -> set[int]:
    """Lines that run when the module is imported (module and class bodies, def and decorator
    lines): not code the fuzz run can reach or miss."""
    import ast

    out: set[int] = set()

    def walk(body: list) -> None:
        for n in body:
            out.add(n.lineno)
            out.update(d.lineno for d in getattr(n, 'decorator_list', ()))
            if isinstance(n, ast.ClassDef):
                walk(n.body)
            elif isinstance(n, (ast.If, ast.Try)):
                walk(n.body + n.orelse + getattr(n, 'finalbody', []))
                for h in getattr(n, 'handlers', ()):
                    walk(h.body)

    walk(tree.body)
    return out


def _coverage_of(cov: Any, spec: tuple[tuple[str, str | None], ...]) -> dict[str, tuple[int, int]]:
    """(lines hit, lines) per fuzzed file, or per qualified name inside it: the lines of
    function bodies (what runs at import is left out)."""
    import ast

    out: dict[str, tuple[int, int]] = {}
    for rel, qualname in spec:
        path = str(ROOT / rel)
        _, statements, _, missing, _ = cov.analysis2(path)
        tree = ast.parse(Path(path).read_text(encoding='utf-8'))
        keep = set(statements) - _import_time_lines(tree)
        if qualname is not None:
            node: Any = tree
            for part in qualname.split('.'):
                node = next(n for n in node.body if getattr(n, 'name', None) == part)
            keep = {ln for ln in keep if node.lineno <= ln <= node.end_lineno}
        hit = len(keep - set(missing))
        name = Path(rel).name + (f':{qualname}' if qualname else '')
        out[name] = (hit, len(keep))
    return out


def _start_coverage(target: Target) -> Any:
    try:
        import coverage
    except ImportError:
        return None
    cov = coverage.Coverage(include=[str(ROOT / rel) for rel, _ in target.coverage],
                            data_file=None, config_file=False)
    cov.start()
    return cov


def run_target(name: str, cases: int, seed: int = 0, *, engine: str = 'random',
               measure_coverage: bool = True, case_timeout_s: float = 5.0,
               max_case_mb: float = 64.0, max_rss_growth_mb: float = 256.0,
               only_case: int | None = None, workdir: Path | None = None) -> Result:
    """Run ``cases`` cases of target ``name`` in this process (engines random, hypothesis)."""
    target = TARGETS[name]()
    own = workdir is None
    work = Path(tempfile.mkdtemp(prefix=f'fuzz_{name}_', dir=_scratch())) if own else workdir
    try:
        cov = _start_coverage(target) if measure_coverage else None
        rss0 = _maxrss_mb()
        runner = Runner(target, engine, work, case_timeout_s=case_timeout_s,
                        max_case_mb=max_case_mb)
        t0 = time.perf_counter()
        if engine == 'random':
            ks = range(cases) if only_case is None else [only_case]
            for k in ks:
                rng = random.Random(seed * 1_000_003 + k)
                runner.one(target.generate(rng), f'case {k} (--seed {seed} --only-case {k})')
        elif engine == 'hypothesis':
            _hypothesis_loop(runner, cases, seed)
        else:
            raise ValueError(f'engine {engine!r} runs in its own process (main())')
        r = runner.result
        r.seconds = time.perf_counter() - t0
        r.rss_growth_mb = _maxrss_mb() - rss0
        if r.rss_growth_mb > max_rss_growth_mb:
            r.violations.append(f'peak RSS grew by {r.rss_growth_mb:.0f} MB (limit '
                                f'{max_rss_growth_mb:g} MB)')
        if cov is not None:
            cov.stop()
            r.coverage = _coverage_of(cov, target.coverage)
        return r
    finally:
        if own:
            shutil.rmtree(work, ignore_errors=True)


def _hypothesis_loop(runner: Runner, cases: int, seed: int) -> None:
    from hypothesis import HealthCheck, given, settings
    from hypothesis import seed as hseed
    from hypothesis import strategies as st

    target = runner.target

    @hseed(seed)
    @settings(max_examples=cases, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(st.binary(max_size=target.max_len))
    def prop(data: bytes) -> None:
        before = len(runner.result.violations)
        runner.one(target.from_bytes(data), f'hypothesis input {data!r:.200}')
        if len(runner.result.violations) > before:
            raise Violation(runner.result.violations[-1])

    try:
        prop()
    except Violation:
        pass      # recorded; hypothesis shrank it and the shrunk input is the last violation


def _scratch() -> str | None:
    """A RAM-backed scratch directory where there is one (the MCAP target writes a file per
    case)."""
    shm = Path('/dev/shm')
    return str(shm) if shm.is_dir() and os.access(shm, os.W_OK) else None


def _atheris_main(name: str, cases: int, seed: int, case_timeout_s: float,
                  max_case_mb: float) -> int:
    """One target under atheris in this process; never returns (``os._exit``)."""
    import atheris

    work = Path(tempfile.mkdtemp(prefix=f'fuzz_{name}_', dir=_scratch()))
    # The target's factory imports the fuzzed modules: inside, so atheris instruments them.
    with atheris.instrument_imports(include=list(_INSTRUMENT[name])):
        target = TARGETS[name]()
        runner = Runner(target, 'atheris', work, case_timeout_s=case_timeout_s,
                        max_case_mb=max_case_mb)
    rss0 = _maxrss_mb()
    t0 = time.perf_counter()

    def finish() -> None:
        r = runner.result
        r.seconds = time.perf_counter() - t0
        r.rss_growth_mb = _maxrss_mb() - rss0
        print('\n'.join(r.lines()), flush=True)
        shutil.rmtree(work, ignore_errors=True)
        os._exit(1 if r.violations else 0)

    def one_input(data: bytes) -> None:
        runner.one(target.from_bytes(data), f'atheris input {data!r:.200}')
        if runner.result.cases >= cases or runner.result.violations:
            finish()

    atheris.Setup([sys.argv[0], f'-seed={seed + 1}', f'-max_len={target.max_len}',
                   '-runs=-1', '-print_final_stats=0'], one_input)
    atheris.Fuzz()
    finish()
    return 0


# The packages atheris instruments per target (the fuzzed code's).
_INSTRUMENT = {'sonologger': ('sonologger_driver', 'rus_common'),
               'fr5_state_bridge': ('fr5_bridge',), 'fr5_state_emulator': ('fr5_emulator',
                                                                           'fr5_bridge'),
               'xmlrpc': ('fr5_bridge', 'xmlrpc', 'http'), 'mcap': ('rus_bag',),
               'params': ('rus_common', 'yaml'), 'ft_driver': ('ft_driver',)}


# ============================================================================ sonologger

def _sonologger() -> Target:
    from sonologger_driver import protocol as P

    def frame(seq: int, rng: random.Random) -> bytes:
        body = P._BODY.pack(P.FRAME_TYPE_IMU6_V1, seq % P.SEQ_MOD,
                            rng.getrandbits(32), *(rng.randint(-32768, 32767) for _ in range(6)))
        return P.SYNC + body + P._CRC.pack(P.crc16_ccitt_false(body))

    def generate(rng: random.Random) -> dict:
        chunks = [rng.randint(1, 64) for _ in range(64)]
        if rng.random() < 0.25:
            return {'data': rng.randbytes(rng.randint(0, 400)), 'chunks': chunks}
        stream, want, dropped = bytearray(), [], 0
        seq = rng.randrange(P.SEQ_MOD)
        dup = gaps = lost = stale = restarts = 0
        first, last_stale = True, None
        for _ in range(rng.randint(0, 14)):
            r = rng.random()
            if not first and r < 0.06:               # a stale frame, behind the last one
                old = (seq - rng.randint(2, 30000)) % P.SEQ_MOD
                if last_stale is not None and old == (last_stale + 1) % P.SEQ_MOD:
                    old = (old + 1) % P.SEQ_MOD      # not the run of a restart
                stream += frame(old, rng)
                stale, last_stale = stale + 1, old
                continue
            if not first and r < 0.09:               # the board restarted its counter
                seq = (seq - rng.randint(100, 30000)) % P.SEQ_MOD
                if last_stale is not None and seq == (last_stale + 1) % P.SEQ_MOD:
                    seq = (seq - 1) % P.SEQ_MOD      # a stale frame must not join the run
                for i in range(P.RESTART_RUN):
                    f = frame(seq + i, rng)
                    stream += f
                seq += P.RESTART_RUN - 1
                want.append(f)
                stale += P.RESTART_RUN - 1
                restarts += 1
                last_stale = None
                continue
            last_stale = None
            if r < 0.15:
                g = rng.randbytes(rng.randint(1, 40)).replace(b'\xa5', b'\x00')
                stream += g
                dropped += len(g)
                continue
            if r < 0.30:
                f = bytearray(frame(seq + 1, rng))
                f[rng.randrange(len(f))] ^= rng.randint(1, 255)   # CRC-16 catches every one
                stream += f
                dropped += len(f)
                continue
            if not first and r < 0.38:
                step = 0                                   # a repeated sequence number
                dup += 1
            elif not first and r < 0.46:
                step = rng.randint(2, 1000)                # frames lost on the way
                gaps += 1
                lost += step - 1
            else:
                step = 1
            seq += 0 if first else step
            f = frame(seq, rng)
            stream += f
            if step or first:
                want.append(f)
            first = False
        return {'data': bytes(stream), 'chunks': chunks, 'want': want, 'dropped': dropped,
                'dup': dup, 'gaps': gaps, 'lost': lost, 'stale': stale, 'restarts': restarts}

    def from_bytes(data: bytes) -> dict:
        return {'data': data[1:], 'chunks': [1 + (data[0] if data else 0) % 64]}

    def run(state: Any, case: dict) -> tuple[str, dict[str, int]]:
        p = P.FrameParser()
        data, chunks = case['data'], case['chunks']
        out, i, j = [], 0, 0
        while i < len(data):
            n = chunks[j % len(chunks)]
            out += p.feed(data[i:i + n])
            if p.pending_bytes > P.FRAME_LEN + n:
                raise Violation(f'{p.pending_bytes} bytes held after a {n}-byte chunk')
            i, j = i + n, j + 1
        s = p.stats
        if s.frames * P.FRAME_LEN + s.discarded_bytes + p.pending_bytes != s.bytes_in \
                or s.bytes_in != len(data):
            raise Violation(f'bytes not accounted for: {s}, pending {p.pending_bytes}')
        for smp in out:
            if not (all(math.isfinite(v) and abs(v) <= 16.0 * P.STANDARD_GRAVITY_M_S2
                        for v in smp.accel_m_s2)
                    and all(math.isfinite(v) and abs(v) <= math.radians(2000.0)
                            for v in smp.gyro_rad_s)):
                raise Violation(f'sample out of full scale: {smp}')
        if s.samples != len(out):
            raise Violation(f'{len(out)} samples out, {s.samples} counted')
        if 'want' in case:
            got = [(smp.seq, smp.device_time_us) for smp in out]
            want = [(P.decode_frame(f).seq, P.decode_frame(f).device_time_us)
                    for f in case['want']]
            if got != want:
                raise Violation(f'samples {got[:5]}... != intact frames {want[:5]}...')
            if s.discarded_bytes + p.pending_bytes != case['dropped']:
                raise Violation(f"dropped {s.discarded_bytes} + {p.pending_bytes} pending, "
                                f"expected {case['dropped']}")
            got = (s.duplicates, s.seq_gaps, s.lost_frames, s.out_of_order, s.restarts)
            want = tuple(case[k] for k in ('dup', 'gaps', 'lost', 'stale', 'restarts'))
            if got != want:
                raise Violation(f'sequence counts (duplicates, gaps, lost, out of order, '
                                f'restarts) {got} != {want}')
        counts = {k: v for k, v in s.as_dict().items()
                  if k in ('crc_errors', 'bad_type', 'resyncs', 'discarded_bytes', 'duplicates',
                           'out_of_order', 'seq_gaps', 'lost_frames', 'restarts', 'samples')}
        rejected = s.crc_errors + s.bad_type + s.duplicates + s.out_of_order + s.discarded_bytes
        return ('rejected (counted)' if rejected else 'accepted'), counts

    return Target('sonologger', lambda w: None, generate, from_bytes, run,
                  (('sonologger_driver/sonologger_driver/protocol.py', 'FrameParser'),
                   ('rus_common/rus_common/serial_link.py', 'ResyncingParser')), max_len=1024)


# ============================================================================ FR5 state frames

def _random_state(rng: random.Random, P: Any, size: int, nonfinite: bool = False) -> Any:
    def vec() -> tuple:
        return tuple(rng.choice((rng.uniform(-1e3, 1e3), rng.uniform(-1e300, 1e300), 0.0,
                                 -0.0, 5e-324)) for _ in range(6))

    values: dict[str, Any] = {n: vec() for n in P._VECTOR_FIELDS}
    if nonfinite:
        name = rng.choice(P._VECTOR_FIELDS)
        v = list(values[name])
        v[rng.randrange(6)] = rng.choice((math.nan, math.inf, -math.inf))
        values[name] = tuple(v)
    return P.RobotState(
        frame_cnt=rng.randrange(256), frame_bytes=size, program_state=rng.randrange(256),
        robot_state=rng.randrange(256), main_code=rng.randint(-2**31, 2**31 - 1),
        sub_code=rng.randint(-2**31, 2**31 - 1), robot_mode=rng.randrange(256),
        tool_id=rng.randint(-2**31, 2**31 - 1), ft_active=rng.random() < 0.5,
        estop=rng.random() < 0.5, motion_done=rng.random() < 0.5,
        collision=rng.random() < 0.5, safety_stop0=rng.random() < 0.5,
        safety_stop1=rng.random() < 0.5,
        enable_state=(rng.randint(-2**31, 2**31 - 1)
                      if size >= P.RBT_ENABLE_STATE_OFFSET + 6 else None),
        servo_cmd_count=(rng.randint(-2**31, 2**31 - 1)
                         if size >= P.SERVO_CMD_NUM_OFFSET + 6 else None), **values)


def _feed_all(parser: Any, data: bytes, chunks: list[int]) -> list:
    out, i, j = [], 0, 0
    while i < len(data):
        n = chunks[j % len(chunks)]
        out += parser.feed(data[i:i + n])
        if parser.buffered > parser.max_frame_bytes + n:
            raise Violation(f'{parser.buffered} bytes held after a {n}-byte chunk')
        i, j = i + n, j + 1
    return out


def _check_states_finite(P: Any, states: list) -> None:
    for s in states:
        if not all(math.isfinite(x) for n in P._VECTOR_FIELDS for x in getattr(s, n)):
            raise Violation(f'a non-finite state came out: {s}')


def _fr5_state_bridge() -> Target:
    from fr5_bridge import protocol as P

    sizes = (P.MIN_FRAME_BYTES, 777, 888, 902, 954, 960, 1184, P.FRAME_3_9_4_BYTES,
             P.MAX_FRAME_BYTES)

    def generate(rng: random.Random) -> dict:
        chunks = [rng.choice((rng.randint(1, 64), rng.randint(64, 3000))) for _ in range(32)]
        if rng.random() < 0.25:
            data = bytearray(rng.randbytes(rng.randint(0, 3000)))
            for _ in range(rng.randint(0, 4)):    # plant headers with plausible lengths
                at = rng.randrange(len(data) + 1)
                data[at:at] = P.HEADER_BYTES + bytes([rng.randrange(256)]) + struct.pack(
                    '<H', rng.randint(P.MIN_FRAME_BYTES - 7, P.MAX_FRAME_BYTES - 7))
            return {'data': bytes(data), 'chunks': chunks}
        stream, want, nonfinite = bytearray(), [], 0
        for _ in range(rng.randint(0, 6)):
            r = rng.random()
            if r < 0.15:
                stream += rng.randbytes(rng.randint(1, 300)).replace(b'\x5a', b'\x00')
                continue
            size = rng.choice(sizes) if rng.random() < 0.8 else rng.randint(
                P.MIN_FRAME_BYTES, P.MAX_FRAME_BYTES)
            bad_value = r < 0.22
            st = _random_state(rng, P, size, nonfinite=bad_value)
            f = P.encode_frame(st)
            if r < 0.40 and not bad_value:
                b = bytearray(f)
                b[rng.randrange(len(b))] ^= rng.randint(1, 255)   # the sum catches every one
                stream += b
                continue
            stream += f
            if bad_value:
                nonfinite += len(f)
            else:
                want.append(st)
        # Zeros flush any candidate a damaged frame left waiting for more bytes.
        stream += bytes(P.MAX_FRAME_BYTES)
        return {'data': bytes(stream), 'chunks': chunks, 'want': want,
                'nonfinite_bytes': nonfinite}

    def from_bytes(data: bytes) -> dict:
        return {'data': data[1:], 'chunks': [1 + (data[0] if data else 0) * 16]}

    def run(state: Any, case: dict) -> tuple[str, dict[str, int]]:
        p = P.StateFrameParser()
        out = _feed_all(p, case['data'], case['chunks'])
        c = p.counters
        _check_states_finite(P, out)
        frame_bytes = sum(size * n for size, n in c.by_size.items())
        if c.frames != len(out) or frame_bytes != sum(s.frame_bytes for s in out):
            raise Violation(f'{len(out)} states out, counters {c}')
        total = frame_bytes + c.resync_bytes + p.buffered
        if total > len(case['data']) or (c.nonfinite == 0 and total != len(case['data'])):
            raise Violation(f"bytes not accounted for: {total} of {len(case['data'])}, {c}")
        if 'want' in case:
            if out != case['want']:
                raise Violation(f"{len(out)} states out, {len(case['want'])} intact frames in")
            if total + case['nonfinite_bytes'] != len(case['data']):
                raise Violation(f"bytes not accounted for: {total} + "
                                f"{case['nonfinite_bytes']} non-finite of {len(case['data'])}")
        counts = {'checksum': c.checksum, 'length': c.length, 'nonfinite': c.nonfinite,
                  'resync_bytes': c.resync_bytes, 'frames': c.frames}
        return ('rejected (counted)' if c.bad_frames or c.resync_bytes else 'accepted'), counts

    return Target('fr5_state_bridge', lambda w: None, generate, from_bytes, run,
                  (('fr5_bridge/fr5_bridge/protocol.py', 'StateFrameParser'),
                   ('fr5_bridge/fr5_bridge/protocol.py', 'decode_frame'),
                   ('fr5_bridge/fr5_bridge/protocol.py', 'checksum')), max_len=8192)


def _fr5_state_emulator() -> Target:
    import numpy as np

    from fr5_bridge import protocol as B
    from fr5_emulator import state_packet as E

    vec_fields = ('joints_deg', 'tcp_pose', 'flange_pose', 'joint_vel_deg_s', 'joint_acc_deg_s2',
                  'tcp_speed', 'target_tcp_speed', 'joint_torque_nm', 'ft_raw', 'ft_data',
                  'tool_coord', 'last_servo_target')
    vec_of_field = {'joints_deg': 'jt_cur_pos', 'tcp_pose': 'tl_cur_pos',
                    'flange_pose': 'flange_cur_pos', 'joint_vel_deg_s': 'actual_qd',
                    'joint_acc_deg_s2': 'actual_qdd', 'joint_torque_nm': 'jt_cur_tor',
                    'ft_raw': 'ft_sensor_raw_data', 'ft_data': 'ft_sensor_data',
                    'tool_coord': 'toolCoord', 'last_servo_target': 'lastServoTarget'}
    int_ranges = {'ft_active': (0, 255), 'estop': (0, 255), 'motion_done': (-2**31, 2**31 - 1),
                  'main_code': (-2**31, 2**31 - 1), 'sub_code': (-2**31, 2**31 - 1),
                  'robot_mode': (0, 255), 'program_state': (0, 255), 'robot_state': (0, 255),
                  'enabled': (-2**31, 2**31 - 1), 'tool_id': (-2**31, 2**31 - 1),
                  'user_id': (-2**31, 2**31 - 1), 'servo_cmd_count': (-2**31, 2**31 - 1)}

    def generate(rng: random.Random) -> dict:
        kw: dict[str, Any] = {n: np.array([rng.uniform(-1e4, 1e4) for _ in range(6)])
                              for n in vec_fields}
        kw.update({n: rng.randint(lo, hi) for n, (lo, hi) in int_ranges.items()})
        size = rng.choice(sorted(E.FRAME_SIZES))
        broken = None
        r = rng.random()
        if r < 0.10:
            broken = 'frame_size'
            size = rng.choice((0, 582, 900, 1235, 1237, 4096, -1))
        elif r < 0.20:
            broken = 'vector length'       # of a field in the layout (others are not packed)
            inside = [n for n, f in vec_of_field.items()
                      if E.OFFSETS[f] + 48 <= size - 2]
            kw[rng.choice(inside)] = np.zeros(rng.choice((0, 3, 5, 7, 12)))
        elif r < 0.30:
            broken = 'integer range'
            name = rng.choice([n for n in sorted(int_ranges)
                               if n != 'servo_cmd_count' or size == E.FRAME_SIZE])
            lo, hi = int_ranges[name]
            kw[name] = rng.choice((lo - rng.randint(1, 2**40), hi + rng.randint(1, 2**40)))
        elif r < 0.38:
            broken = 'nonfinite'         # packs; the bridge must drop the frame, counted
            kw[rng.choice(('joints_deg', 'tcp_pose', 'flange_pose', 'joint_vel_deg_s',
                           'joint_torque_nm', 'ft_raw', 'ft_data'))][rng.randrange(6)] = \
                rng.choice((math.nan, math.inf, -math.inf))
        return {'snapshot': E.StateSnapshot(**kw), 'size': size, 'frame_cnt': rng.randrange(512),
                'broken': broken}

    def from_bytes(data: bytes) -> dict:
        data = data.ljust(8 * 6 * 12 + 8, b'\x00')
        floats = struct.unpack_from(f'<{6 * 12}d', data)
        kw: dict[str, Any] = {n: np.array(floats[6 * i:6 * i + 6]) for i, n in
                              enumerate(vec_fields)}
        size = sorted(E.FRAME_SIZES)[data[-1] % len(E.FRAME_SIZES)]
        bad = not all(math.isfinite(v) for n in vec_fields[:10] for v in kw[n])
        return {'snapshot': E.StateSnapshot(**kw), 'size': size, 'frame_cnt': data[-2],
                'broken': 'nonfinite' if bad else None}

    def run(state: Any, case: dict) -> tuple[str, dict[str, int]]:
        s, size, broken = case['snapshot'], case['size'], case['broken']
        try:
            frame = E.pack_frame(E.snapshot_values(s), case['frame_cnt'], size)
        except ValueError:
            if broken in ('frame_size', 'vector length', 'integer range'):
                return f'refused: {broken}', {}
            raise
        if broken in ('frame_size', 'vector length', 'integer range'):
            raise Violation(f'the emulator packed an invalid snapshot ({broken})')
        if len(frame) != size:
            raise Violation(f'{len(frame)}-byte frame, asked for {size}')
        p = B.StateFrameParser()
        out = p.feed(frame)
        if broken == 'nonfinite':
            if out or p.counters.nonfinite != 1:
                raise Violation(f'a non-finite frame was not dropped and counted: {p.counters}')
            return 'dropped by the bridge: nonfinite', {'nonfinite': 1}
        if len(out) != 1:
            raise Violation(f'the bridge decoded {len(out)} states from one frame: {p.counters}')
        d = out[0]
        checks = {'frame_cnt': (d.frame_cnt, case['frame_cnt'] & 0xFF),
                  'frame_bytes': (d.frame_bytes, size),
                  'main_code': (d.main_code, s.main_code), 'sub_code': (d.sub_code, s.sub_code),
                  'program_state': (d.program_state, s.program_state),
                  'robot_state': (d.robot_state, s.robot_state),
                  'robot_mode': (d.robot_mode, s.robot_mode), 'tool_id': (d.tool_id, s.tool_id),
                  'ft_active': (d.ft_active, bool(s.ft_active)),
                  'estop': (d.estop, bool(s.estop)),
                  'motion_done': (d.motion_done, bool(s.motion_done)),
                  'joints_deg': (d.joints_deg, tuple(s.joints_deg)),
                  'tcp_pose': (d.tcp_pose, tuple(s.tcp_pose)),
                  'flange_pose': (d.flange_pose, tuple(s.flange_pose)),
                  'joint_vel_deg_s': (d.joint_vel_deg_s, tuple(s.joint_vel_deg_s)),
                  'joint_torque_nm': (d.joint_torque_nm, tuple(s.joint_torque_nm)),
                  'ft_raw': (d.ft_raw, tuple(s.ft_raw)), 'ft': (d.ft, tuple(s.ft_data)),
                  'enable_state': (d.enable_state, s.enabled if size >= 777 else None),
                  'servo_cmd_count': (d.servo_cmd_count,
                                      s.servo_cmd_count if size >= 1236 else None)}
        bad = [k for k, (got, want) in checks.items() if got != want]
        if bad:
            raise Violation('bridge decode differs: ' + ', '.join(
                f'{k} {checks[k][0]!r} != {checks[k][1]!r}' for k in bad[:3]))
        prefix = E.decode_prefix(frame)
        if prefix['jt_cur_pos'] != tuple(s.joints_deg) or prefix['main_code'] != s.main_code:
            raise Violation('the emulator decode_prefix differs from the snapshot')
        if size == E.FRAME_SIZE:
            u = E.unpack_frame(frame)
            if u['servoJCmdNum'] != s.servo_cmd_count or u['tl_cur_pos'] != tuple(s.tcp_pose) \
                    or u['check_sum'] != E.checksum(frame[:-2]):
                raise Violation('the emulator unpack_frame differs from the snapshot')
        return 'accepted', {f'size_{size}': 1}

    return Target('fr5_state_emulator', lambda w: None, generate, from_bytes, run,
                  (('fr5_emulator/fr5_emulator/state_packet.py', 'pack_frame'),
                   ('fr5_emulator/fr5_emulator/state_packet.py', 'snapshot_values'),
                   ('fr5_emulator/fr5_emulator/state_packet.py', 'unpack_frame'),
                   ('fr5_emulator/fr5_emulator/state_packet.py', 'decode_prefix'),
                   ('fr5_bridge/fr5_bridge/protocol.py', 'decode_frame')), max_len=600)


# ============================================================================ XML-RPC replies

class _ScriptedFile(io.BytesIO):
    """The socket's read side: the scripted bytes, then EOF or (``stall``) a socket timeout."""

    def __init__(self, data: bytes, stall: bool) -> None:
        super().__init__(data)
        self._end = len(data)
        self._stall = stall

    def _check(self) -> None:
        if self._stall and self.tell() >= self._end:
            raise TimeoutError('timed out')

    def read(self, n: int | None = -1) -> bytes:
        self._check()
        return super().read(n)

    def read1(self, n: int = -1) -> bytes:
        self._check()
        return super().read1(n)

    def readline(self, n: int | None = -1) -> bytes:
        self._check()
        return super().readline(n)

    def readinto(self, b: Any) -> int:
        self._check()
        return super().readinto(b)

    def peek(self, n: int = 0) -> bytes:
        self._check()
        pos = self.tell()
        return self.getvalue()[pos:pos + max(n, 1)]


class _ScriptedSocket:
    def __init__(self, reply: bytes, stall: bool) -> None:
        self.reply, self.stall = reply, stall
        self.sent = 0

    def sendall(self, data: bytes) -> None:
        self.sent += len(data)

    def makefile(self, mode: str, *args: Any, **kwargs: Any) -> _ScriptedFile:
        return _ScriptedFile(self.reply, self.stall)

    def setsockopt(self, *args: Any) -> None:
        pass

    def settimeout(self, t: float | None) -> None:
        pass

    def close(self) -> None:
        pass


def _scripted_client(reply: bytes, stall: bool) -> Any:
    """An :class:`fr5_bridge.client.RpcClient` whose transport talks to a scripted socket: the
    first connection gets ``reply``, a reconnect (xmlrpc.client retries once) gets nothing."""
    import xmlrpc.client

    from fr5_bridge import client as C

    replies = [reply]

    class Connection(http.client.HTTPConnection):
        def connect(self) -> None:
            self.sock = _ScriptedSocket(replies.pop() if replies else b'', stall)

    class Transport(C._TimeoutTransport):
        def make_connection(self, host: Any) -> http.client.HTTPConnection:
            if self._connection and host == self._connection[0]:
                return self._connection[1]
            conn = Connection('fuzz.invalid', timeout=self.timeout_s)
            conn.connect()
            self._connection = host, conn
            return conn

    rpc = C.RpcClient('fuzz.invalid', 20003, 0.5)
    rpc._transport = Transport(0.5)
    rpc._proxy = xmlrpc.client.ServerProxy('http://fuzz.invalid:20003', transport=rpc._transport,
                                           allow_none=False)
    return rpc


def _xml_value(rng: random.Random, depth: int = 0) -> str:
    r = rng.random()
    if depth > 3 or r < 0.25:
        return f'<int>{rng.choice((0, 1, -1, 14, 99, 112, 2**31 - 1, -2**31))}</int>'
    kinds = [
        lambda: f'<i4>{rng.randint(-2**31, 2**31 - 1)}</i4>',
        lambda: f'<i8>{rng.randint(-2**63, 2**63 - 1)}</i8>',
        lambda: f'<int>{rng.choice(("", "x", "1.5", "0x10", " 7 ", "9" * rng.randint(20, 6000)))}'
                '</int>',
        lambda: f'<boolean>{rng.choice(("0", "1", "2", "true", ""))}</boolean>',
        lambda: f'<double>{rng.choice(("1.5", "nan", "inf", "-inf", "1e400", "abc", ""))}</double>',
        lambda: f'<string>{rng.choice(("", "ok", "&amp;&lt;", "x" * rng.randint(0, 3000)))}'
                '</string>',
        lambda: 'bare text',
        lambda: f'<base64>{rng.choice(("aGVsbG8=", "!!!", "a", ""))}</base64>',
        lambda: f'<dateTime.iso8601>{rng.choice(("20240101T00:00:00", "garbage"))}'
                '</dateTime.iso8601>',
        lambda: '<nil/>',
        lambda: '<struct><member><name>a</name><value>' + _xml_value(rng, depth + 1)
                + '</value></member><member><value><int>1</int></value></member></struct>',
        lambda: '<array><data>' + ''.join(f'<value>{_xml_value(rng, depth + 1)}</value>'
                                          for _ in range(rng.randint(0, 7))) + '</data></array>',
        lambda: '<unknowntag>1</unknowntag>',
        lambda: '<array><data><value>' * (n := rng.randint(10, 3000)) + '<int>0</int>'
                + '</value></data></array>' * n,
    ]
    return rng.choice(kinds)()


def _xml_body(rng: random.Random) -> tuple[bytes, str]:
    head = '<?xml version="1.0"?>'
    r = rng.random()
    if r < 0.15:
        return (f'{head}<methodResponse><params><param><value><int>'
                f'{rng.choice((0, 0, 1, 14, 99, -1))}</int></value></param></params>'
                '</methodResponse>').encode(), 'code'
    if r < 0.40:
        vals = ''.join(f'<value>{_xml_value(rng)}</value>' for _ in range(rng.randint(0, 7)))
        return (f'{head}<methodResponse><params><param><value><array><data>{vals}'
                '</data></array></value></param></params></methodResponse>').encode(), 'list'
    if r < 0.55:
        return (f'{head}<methodResponse><params><param><value>{_xml_value(rng)}</value>'
                '</param></params></methodResponse>').encode(), 'value'
    if r < 0.70:
        members = rng.choice((
            f'<member><name>faultCode</name><value><int>{rng.choice((-506, -502, 1))}</int>'
            '</value></member><member><name>faultString</name><value><string>no</string>'
            '</value></member>',
            '<member><name>faultCode</name><value><string>abc</string></value></member>'
            '<member><name>faultString</name><value><string>no</string></value></member>',
            '<member><name>faultCode</name><value><int>3</int></value></member>',
            '<member><name>faultString</name><value>' + _xml_value(rng) + '</value></member>',
            '<member><name>faultCode</name><value>' + _xml_value(rng) + '</value></member>'
            '<member><name>faultString</name><value>' + _xml_value(rng) + '</value></member>',
            '<member><name>extra</name><value><int>1</int></value></member>',
        ))
        fault = rng.choice((f'<value><struct>{members}</struct></value>',
                            f'<value>{_xml_value(rng)}</value>'))
        return f'{head}<methodResponse><fault>{fault}</fault></methodResponse>'.encode(), 'fault'
    if r < 0.78:
        n = rng.randint(2, 9)
        ents = '<!ENTITY e0 "lol">' + ''.join(
            f'<!ENTITY e{i} "{f"&e{i - 1};" * 10}">' for i in range(1, n))
        return rng.choice((
            f'<?xml version="1.0"?><!DOCTYPE m [{ents}]><methodResponse><params><param>'
            f'<value><string>&e{n - 1};</string></value></param></params></methodResponse>',
            '<?xml version="1.0"?><!DOCTYPE m [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
            '<methodResponse><params><param><value><string>&x;</string></value></param>'
            '</params></methodResponse>',
        )).encode(), 'entities'
    if r < 0.80:
        return (f'{head}<methodResponse><params><param><value><string>'
                + 'x' * rng.choice((2 << 20, 3 << 20))
                + '</string></value></param></params></methodResponse>').encode(), 'huge'
    body, _ = _xml_body(rng)
    b = bytearray(body)
    for _ in range(rng.randint(1, 4)):
        m = rng.random()
        if m < 0.4 and b:
            b[rng.randrange(len(b))] = rng.randrange(256)
        elif m < 0.7:
            del b[rng.randrange(len(b) + 1):]
        else:
            at = rng.randrange(len(b) + 1)
            b[at:at] = rng.choice((b'<', b'</value>', b'<params>', b'\x00', b'&', b']]>',
                                   b'<value>', rng.randbytes(8)))
    return bytes(b), 'damaged'


def _http_reply(rng: random.Random, body: bytes) -> tuple[bytes, bool, str]:
    """(reply bytes, stall at the end, what kind of HTTP)."""
    ok = b'HTTP/1.1 200 OK\r\nContent-Type: text/xml\r\n'
    r = rng.random()
    if r < 0.55:
        return ok + b'Content-Length: %d\r\n\r\n' % len(body) + body, False, 'http ok'
    if r < 0.60:
        return ok + b'Connection: close\r\n\r\n' + body, False, 'http no length'
    if r < 0.65:
        n = max(0, len(body) + rng.choice((-1, 1, 100, -len(body))))
        return ok + b'Content-Length: %d\r\n\r\n' % n + body, rng.random() < 0.5, \
            'http wrong length'
    if r < 0.70:
        chunked = b''.join(b'%x\r\n%s\r\n' % (len(body[i:i + 100]), body[i:i + 100])
                           for i in range(0, len(body), 100)) + b'0\r\n\r\n'
        if rng.random() < 0.5:
            chunked = chunked[:rng.randrange(len(chunked) + 1)] + rng.choice((b'', b'zz\r\n'))
        return ok + b'Transfer-Encoding: chunked\r\n\r\n' + chunked, False, 'http chunked'
    if r < 0.74:
        z = gzip.compress(body) if rng.random() < 0.5 else rng.randbytes(40)
        return ok + b'Content-Encoding: gzip\r\nContent-Length: %d\r\n\r\n' % len(z) + z, \
            False, 'http gzip'
    if r < 0.80:
        status = rng.choice((b'500 Internal Server Error', b'404 Not Found', b'100 Continue',
                             b'999 What', b'abc', b'200', b''))
        return b'HTTP/1.1 ' + status + b'\r\nContent-Length: %d\r\n\r\n' % len(body) + body, \
            False, 'http status'
    if r < 0.84:
        return rng.choice((b'', b'HTTP/1.1', b'garbage\r\n\r\n', b'HTTP/1.1 200 OK\r\n' + b'X-A: '
                           + b'a' * 70000 + b'\r\n\r\n', b'HTTP/1.1 200 OK\r\n'
                           + b'X-A: 1\r\n' * 120 + b'\r\n', rng.randbytes(rng.randint(1, 200)))), \
            False, 'http malformed'
    if r < 0.92:
        cut = ok + b'Content-Length: %d\r\n\r\n' % len(body) + body
        return cut[:rng.randrange(len(cut) + 1)], rng.random() < 0.5, 'http cut'
    return ok + b'Content-Length: %d\r\n\r\n' % len(body) + body, True, 'http stall'


def _xmlrpc() -> Target:
    from fr5_bridge import errors as Err

    def generate(rng: random.Random) -> dict:
        body, kind = _xml_body(rng)
        reply, stall, http_kind = _http_reply(rng, body)
        return {'reply': reply, 'stall': stall, 'call': rng.choice(('call', 'command', 'get')),
                'kind': f'{kind}/{http_kind}'}

    def from_bytes(data: bytes) -> dict:
        sel = data[0] if data else 0
        body = data[1:]
        if sel & 1:
            reply = b'HTTP/1.1 200 OK\r\nContent-Length: %d\r\n\r\n' % len(body) + body
        else:
            reply = body
        return {'reply': reply, 'stall': bool(sel & 2),
                'call': ('call', 'command', 'get')[(sel >> 2) % 3], 'kind': 'bytes'}

    def run(state: Any, case: dict) -> tuple[str, dict[str, int]]:
        rpc = _scripted_client(case['reply'], case['stall'])
        try:
            result = getattr(rpc, case['call'])('GetActualTCPPose', 0)
        except Err.ControllerRpcError as exc:
            if isinstance(exc, (Err.RpcFault, Err.RpcCallError)) and not isinstance(exc.code, int):
                raise Violation(f'{type(exc).__name__} with a non-int code {exc.code!r}') from None
            return type(exc).__name__, {}
        if case['call'] == 'command' and result is not None:
            raise Violation(f'command returned {result!r}')
        if case['call'] == 'get' and not isinstance(result, list):
            raise Violation(f'get returned a {type(result).__name__}')
        return 'accepted', {}

    return Target('xmlrpc', lambda w: None, generate, from_bytes, run,
                  (('fr5_bridge/fr5_bridge/client.py', 'RpcClient'),
                   ('fr5_bridge/fr5_bridge/client.py', '_TimeoutTransport'),
                   ('fr5_bridge/fr5_bridge/errors.py', None)), max_len=4096)


# ============================================================================ MCAP bags

_SEED_BAGS = r"""
import sys
from std_msgs.msg import String
from rus_bag.writer import BagWriter
for comp in ('zstd', 'lz4', 'none'):
    with BagWriter(f'{sys.argv[1]}/seed_{comp}.mcap', chunk_duration_ns=100_000_000,
                   compression=comp) as w:
        for k in range(60):
            w.write(f'topic_{k % 3}', String(data=f'{k:06d}' + 'x' * (k % 20)), k * 5_000_000)
"""


def _record_offsets(data: bytes) -> list[tuple[int, int]]:
    """(offset, opcode) of every top-level record of a well-formed MCAP file, and of the
    records inside uncompressed chunks."""
    from rus_bag import records as rec

    out, pos = [], len(rec.MAGIC)
    while pos + 9 <= len(data) - len(rec.MAGIC):
        op, length = rec.RECORD_PREFIX.unpack_from(data, pos)
        out.append((pos, op))
        if op == rec.OP_CHUNK:
            h = rec.parse_chunk_head(data[pos + 9:pos + 9 + 4096])
            if h.compression == '':
                inner, end = pos + 9 + h.data_offset, pos + 9 + length
                while inner + 9 <= end:
                    iop, ilen = rec.RECORD_PREFIX.unpack_from(data, inner)
                    out.append((inner, iop))
                    inner += 9 + ilen
        if op == rec.OP_FOOTER:
            break
        pos += 9 + length
    return out


def _mcap() -> Target:
    from rus_bag import records as rec
    from rus_bag.errors import BagError
    from rus_bag.reader import BagReader

    def setup(work: Path) -> dict:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, (
            str(ROOT / 'rus_bag'), os.environ.get('PYTHONPATH')))))
        subprocess.run([sys.executable, '-c', _SEED_BAGS, str(work)], check=True, env=env,
                       timeout=120, cwd=ROOT)
        seeds = []
        for comp in ('zstd', 'lz4', 'none'):
            path = work / f'seed_{comp}.mcap'
            data = path.read_bytes()
            r = BagReader(path)
            msgs = [(m.topic, m.log_time_ns, m.data) for m in r.messages()]
            assert r.report.error == '' and not r.report.truncated and len(msgs) == 60
            seeds.append((comp, data, msgs, _record_offsets(data)))
        return {'seeds': seeds, 'path': work / 'case.mcap'}

    def mutate(rng: random.Random, data: bytes, offsets: list[tuple[int, int]]) -> tuple[bytes,
                                                                                       list[str]]:
        b = bytearray(data)
        ops = []
        for _ in range(rng.choice((1, 1, 1, 2, 3))):
            m = rng.random()
            if not b:
                break
            if m < 0.25:
                for _ in range(rng.randint(1, 8)):
                    b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
                ops.append('bit flips')
            elif m < 0.35:
                b[rng.randrange(len(b))] = rng.randrange(256)
                ops.append('byte')
            elif m < 0.50:
                del b[rng.randrange(len(b) + 1):]
                ops.append('cut')
            elif m < 0.75:
                pos, op = rng.choice(offsets)
                if pos + 9 > len(b):
                    continue
                old = struct.unpack_from('<Q', b, pos + 1)[0]
                new = rng.choice((0, 1, old - 1, old + 1, old + rng.randint(2, 5000),
                                  rng.randrange(2**64), 2**63, 2**64 - 1, 2**32 - 1))
                struct.pack_into('<Q', b, pos + 1, new % 2**64)
                ops.append(f'length of opcode 0x{op:02x}')
            elif m < 0.88:
                chunks = [p for p, op in offsets if op == rec.OP_CHUNK]
                pos = rng.choice(chunks) + 9
                if pos + 40 > len(b):
                    continue
                field = rng.choice(((0, 'Q', 'start'), (8, 'Q', 'end'), (16, 'Q', 'usize'),
                                    (24, 'I', 'crc'), (28, 'I', 'compression length')))
                off, fmt, what = field
                limit = 2**(64 if fmt == 'Q' else 32)
                struct.pack_into('<' + fmt, b, pos + off, rng.choice((
                    0, 1, limit - 1, rng.randrange(limit), 2**31, 4095, 4096)) % limit)
                ops.append(f'chunk {what}')
            else:
                i = rng.randrange(len(b) + 1)
                j = min(len(b), i + rng.randint(1, 200))
                k = rng.random()
                if k < 0.33:
                    del b[i:j]
                    ops.append('delete')
                elif k < 0.66:
                    b[i:i] = rng.randbytes(j - i)
                    ops.append('insert')
                else:
                    b[i:i] = b[i:j]
                    ops.append('repeat')
        return bytes(b), ops

    def generate(rng: random.Random) -> dict:
        si = rng.randrange(3)
        _, data, _, offsets = SEED_CACHE['seeds'][si]
        mutated, ops = mutate(rng, data, offsets)
        return {'seed': si, 'data': mutated, 'ops': ops}

    def from_bytes(data: bytes) -> dict:
        si = (data[0] if data else 0) % 3
        seed = SEED_CACHE['seeds'][si][1]
        # Bytes after the selector: (offset u16, value u8) triples written over the seed bag.
        b = bytearray(seed)
        for i in range(1, len(data) - 2, 3):
            off = int.from_bytes(data[i:i + 2], 'little')
            if off < len(b):
                b[off] = data[i + 2]
        if len(data) % 7 == 0 and len(data) > 1:
            del b[int.from_bytes(data[:2], 'little') % len(b):]
        return {'seed': si, 'data': bytes(b), 'ops': ['bytes']}

    SEED_CACHE: dict[str, Any] = {}

    def setup_cached(work: Path) -> dict:
        state = setup(work)
        SEED_CACHE.update(state)
        return state

    def run(state: dict, case: dict) -> tuple[str, dict[str, int]]:
        _, seed, original, _ = state['seeds'][case['seed']]
        path = state['path']
        path.write_bytes(case['data'])
        try:
            reader = BagReader(path)
        except BagError:
            return 'BagError at open', {}
        got = []
        for m in reader.messages():
            got.append(m)
            if len(got) > 10 * len(original):
                raise Violation(f'{len(got)} messages out of a bag of {len(original)}')
        rep = reader.report
        if rep.messages != len(got):
            raise Violation(f'report says {rep.messages} messages, {len(got)} came out')
        times = [m.log_time_ns for m in got]
        if times != sorted(times):
            raise Violation('messages out of log-time order')
        if not 0 <= rep.valid_bytes <= len(case['data']):
            raise Violation(f'valid_bytes {rep.valid_bytes} of {len(case["data"])}')
        clean = not rep.truncated and not rep.error
        if len(got) < len(original) and clean:
            raise Violation(f'{len(original) - len(got)} messages lost without a report')
        if case['data'] == seed and (not clean or len(got) != len(original)):
            raise Violation('the unchanged bag did not read cleanly')
        lost = max(0, len(original) - len(got))
        counts = {'messages_lost': lost, 'corrupt_chunks': rep.corrupt_chunks,
                  'truncated': int(rep.truncated), 'reported': int(bool(rep.error))}
        if clean:
            return 'accepted', counts
        if rep.corrupt_chunks:
            return 'read, chunks skipped (counted)', counts
        return ('read, truncated (reported)' if rep.truncated else 'read, damage reported'), counts

    return Target('mcap', setup_cached, generate, from_bytes, run,
                  (('rus_bag/rus_bag/reader.py', 'McapScan'),
                   ('rus_bag/rus_bag/reader.py', 'BagReader'),
                   ('rus_bag/rus_bag/reader.py', '_decompress'),
                   ('rus_bag/rus_bag/reader.py', '_parse_statistics'),
                   ('rus_bag/rus_bag/records.py', 'Cursor'),
                   ('rus_bag/rus_bag/records.py', 'parse_schema'),
                   ('rus_bag/rus_bag/records.py', 'parse_channel'),
                   ('rus_bag/rus_bag/records.py', 'parse_metadata'),
                   ('rus_bag/rus_bag/records.py', 'parse_chunk_head'),
                   ('rus_bag/rus_bag/records.py', 'parse_footer')), max_len=600)


# ============================================================================ parameter files

_YAML_ATOMS = ('0', '1', '-1', '125', '125.0', '0.005', '1e400', '1.0e400', '-1.0e400', '.nan',
               '.NaN', '.inf', '-.inf', 'nan', 'inf', '"nan"', "'inf'", 'true', 'false', 'yes',
               'no', 'on', 'off', 'null', '~', '""', 'probe', "'probe'", '0x10', '0o17', '0b11',
               '1_000', '12:30:00', '2024-01-01', '[]', '{}', '[1, 2]', '{a: 1}', '!!binary aGk=',
               '!!float 1', '!!int "3"', '!!str 5', '&anc 1', '*anc', '|\n      block',
               '9' * 400, '-' + '9' * 400, '9' * 5000, '0.' + '0' * 400 + '1', '1.5e-400',
               '"\\u0000"', '"\\ud800"', '? complex', '!!python/object:os.system "x"')


def _yaml_value(rng: random.Random) -> str:
    r = rng.random()
    if r < 0.75:
        return rng.choice(_YAML_ATOMS)
    if r < 0.85:
        return '[' + ', '.join(rng.choice(_YAML_ATOMS[:20]) for _ in range(rng.randint(0, 4))) \
            + ']'
    if r < 0.92:
        n = rng.randint(50, 3000)
        return '[' * n + '1' + ']' * n
    return '{' + ', '.join(f'k{i}: {rng.choice(_YAML_ATOMS[:20])}'
                           for i in range(rng.randint(0, 3))) + '}'


_BOMB = """a: &a ["x", "x", "x", "x", "x", "x", "x", "x", "x"]
b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]
c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]
d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]
e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]
f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]
g: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f]
"""


def _params() -> Target:
    import yaml

    from fr5_bridge.params import BridgeParams
    from rus_common.schema import ConfigError, ParameterValueError, from_params_file
    from safety_supervisor.params import SupervisorParams

    schemas = [('safety_supervisor', SupervisorParams), ('fr5_bridge', BridgeParams)]
    bases = []
    for node, schema in schemas:
        text = (ROOT / 'config' / f'{node}.yaml').read_text(encoding='utf-8')
        values = yaml.safe_load(text)[node]['ros__parameters']
        bases.append((node, schema, text, values))

    def generate(rng: random.Random) -> dict:
        si = rng.randrange(len(bases))
        node, schema, text, values = bases[si]
        r = rng.random()
        if r < 0.45:       # one document, values replaced by YAML atoms, keys added or dropped
            lines = [f'{node}:', '  ros__parameters:']
            for k in values:
                if rng.random() < 0.05:
                    continue
                v = _yaml_value(rng) if rng.random() < 0.25 else yaml.safe_dump(
                    values[k], default_flow_style=True).strip().removesuffix('...').strip()
                lines.append(f'    {k}: {v}')
            for _ in range(rng.choice((0, 0, 0, 1, 2))):
                key = rng.choice(('unknown_key', 'rate_hz ', '1', 'true', '"a b"', '? [1]', 'null',
                                  'ros__parameters', '<<', 'RATE_HZ'))
                lines.append(f'    {key}: {_yaml_value(rng)}')
            if rng.random() < 0.1:
                lines.insert(0, _BOMB)
                lines.append(f'    {rng.choice(list(values))}: *g')
            doc = '\n'.join(lines) + '\n'
        elif r < 0.65:     # the structure around the parameters
            doc = rng.choice((
                '', '~', '[]', '- 1\n- 2', '"text"', '42', f'{node}: 5', f'{node}: [1, 2]',
                f'{node}:\n  ros__parameters: [1, 2]', f'{node}:\n  ros__parameters: text',
                f'{node}:\n  ros__parameters:\n    - rate_hz', f'/{node}:\n  ros__parameters: {{}}',
                f'{node}:\n  other: 1', f'{node}: {{ros__parameters: {{1: 2}}}}',
                f'{node}: {{ros__parameters: {{[1]: 2}}}}', f'---\n{node}: {{}}\n---\nb: 1',
                f'{node}: !!set {{a, b}}', '&x [*x]', f'{node}: {_yaml_value(rng)}',
                f'{node}:\n  ros__parameters:\n    {rng.choice(list(values))}: {_yaml_value(rng)}'
            ))
        else:              # damaged text of the real file
            b = bytearray(text.encode())
            for _ in range(rng.randint(1, 6)):
                m = rng.random()
                if m < 0.4 and b:
                    b[rng.randrange(len(b))] = rng.randrange(256)
                elif m < 0.6:
                    del b[rng.randrange(len(b) + 1):]
                elif m < 0.8:
                    at = rng.randrange(len(b) + 1)
                    b[at:at] = rng.choice((b'\t', b':', b' ', b'\n', b'- ', b'&a ', b'*a', b'!!',
                                           b'{', b'[', b'"', b"'", b'%', b'\xff\xfe', b'\x00'))
                else:
                    i = rng.randrange(len(b) + 1)
                    b[i:i] = b[i:i + rng.randint(1, 80)]
            return {'schema': si, 'raw': bytes(b)}
        return {'schema': si, 'raw': doc.encode('utf-8', 'surrogatepass')}

    def from_bytes(data: bytes) -> dict:
        return {'schema': (data[0] if data else 0) % len(bases), 'raw': data[1:]}

    def run(state: dict, case: dict) -> tuple[str, dict[str, int]]:
        node, schema, _, _ = bases[case['schema']]
        path = state / 'params.yaml'
        path.write_bytes(case['raw'])
        try:
            p = from_params_file(schema, path, node)
        except ConfigError as exc:
            msg = str(exc)
            if not msg.startswith(str(path)):
                raise Violation(f'ConfigError does not name the file: {msg[:200]}') from None
            if len(msg) > 2000:
                raise Violation(f'a {len(msg)}-character ConfigError') from None
            cause = exc.__cause__
            names = {f.name for f in dataclasses.fields(schema)}
            if isinstance(cause, ParameterValueError):
                if cause.name not in names:
                    raise Violation(f'ConfigError names {cause.name!r}, not a parameter') \
                        from None
                return 'ConfigError: bad value', {}
            return 'ConfigError: ' + _config_error_kind(msg), {}
        if not isinstance(p, schema):
            raise Violation(f'from_params_file returned a {type(p).__name__}')
        for f in dataclasses.fields(schema):
            v = getattr(p, f.name)
            if type(v) is not type(f.default):
                raise Violation(f'{f.name} = {v!r} accepted for a {type(f.default).__name__}')
            if isinstance(v, float) and not math.isfinite(v):
                raise Violation(f'{f.name} = {v!r} accepted')
        return 'accepted', {}

    return Target('params', lambda w: w, generate, from_bytes, run,
                  (('rus_common/rus_common/schema.py', 'validate'),
                   ('rus_common/rus_common/schema.py', 'from_params_file'),
                   ('rus_common/rus_common/params_file.py', 'read_text'),
                   ('rus_common/rus_common/params_file.py', 'load'),
                   ('rus_common/rus_common/params_file.py', '_yaml_error'),
                   ('rus_common/rus_common/params_file.py', 'parameter_at')), max_len=4096)


def _config_error_kind(msg: str) -> str:
    for key, kind in (('no such parameter', 'unknown key'), ('not valid YAML', 'YAML'),
                      ('mapping', 'structure'), ('UTF-8', 'encoding'), ('too deep', 'nesting'),
                      ('too large', 'number')):
        if key in msg:
            return kind
    return 'other'


# ============================================================================ ft_driver

def _ft_driver() -> Target:
    from ft_driver.fuzz_parser import fuzz

    def run(state: Any, case: int) -> tuple[str, dict[str, int]]:
        r = fuzz(cases=1, seed=case)
        if r['violations']:
            raise Violation(f'ft_driver.fuzz_parser seed {case}: {r}')
        return ('accepted' if r['recovered'] == r['intact'] else 'rejected (counted)'), {
            'intact': r['intact'], 'recovered': r['recovered']}

    return Target('ft_driver', lambda w: None, lambda rng: rng.getrandbits(48),
                  lambda data: int.from_bytes(data[:6], 'little'), run,
                  (('ft_driver/ft_driver/protocol.py', 'FrameParser'),), max_len=6)


TARGETS: dict[str, Callable[[], Target]] = {
    'sonologger': _sonologger, 'fr5_state_bridge': _fr5_state_bridge,
    'fr5_state_emulator': _fr5_state_emulator, 'xmlrpc': _xmlrpc, 'mcap': _mcap,
    'params': _params, 'ft_driver': _ft_driver,
}


# ============================================================================ main

def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--target', nargs='+', default=['all'], choices=[*TARGETS, 'all'])
    ap.add_argument('--cases', type=int, default=100_000)
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--engine', choices=('random', 'hypothesis', 'atheris'), default='random')
    ap.add_argument('--no-coverage', action='store_true')
    ap.add_argument('--only-case', type=int, help='replay one case of the random engine')
    ap.add_argument('--case-timeout-s', type=float, default=5.0)
    ap.add_argument('--max-case-mb', type=float, default=64.0)
    ap.add_argument('--max-rss-growth-mb', type=float, default=256.0)
    ap.add_argument('--atheris-child', action='store_true', help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    names = list(TARGETS) if 'all' in a.target else a.target
    if a.engine == 'atheris':
        if a.atheris_child:
            return _atheris_main(names[0], a.cases, a.seed, a.case_timeout_s, a.max_case_mb)
        worst = 0
        for name in names:
            rc = subprocess.run([sys.executable, __file__, '--engine', 'atheris', '--target',
                                 name, '--cases', str(a.cases), '--seed', str(a.seed),
                                 '--case-timeout-s', str(a.case_timeout_s), '--max-case-mb',
                                 str(a.max_case_mb), '--atheris-child']).returncode
            worst = max(worst, 1 if rc else 0)
        return worst
    failed = False
    for name in names:
        r = run_target(name, a.cases, a.seed, engine=a.engine,
                       measure_coverage=not a.no_coverage, case_timeout_s=a.case_timeout_s,
                       max_case_mb=a.max_case_mb, max_rss_growth_mb=a.max_rss_growth_mb,
                       only_case=a.only_case)
        print('\n'.join(r.lines()), flush=True)
        failed |= bool(r.violations)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
