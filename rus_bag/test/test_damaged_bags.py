"""A bag with bits flipped in its data section, through each tool: ``bag_info`` counts what the
reader yields (not what the summary claims) and says which chunks failed their checks;
``rus_bag_info`` still prints what it could read and exits 3; ``bag_player`` plays what is valid,
says what it skipped, and exits 1 when that is nothing (reported: info showed a bag with 200
flipped bits as healthy with 2,884 messages, the player played 0 and exited 0)."""

from __future__ import annotations

import json
import random
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.parameter import Parameter
from std_msgs.msg import String

from rus_bag import bag_info
from rus_bag import info as info_cli
from rus_bag import records as rec
from rus_bag.player_node import BagPlayerNode
from rus_bag.reader import BagReader, McapScan
from rus_bag.writer import BagWriter

N = 120
PERIOD_NS = 5_000_000
CHUNK_NS = 100_000_000                       # 20 messages per chunk, 6 chunks
TOPICS = ('/a', '/b')


def write_bag(path: Path, compression: str = 'zstd') -> Path:
    with BagWriter(path, chunk_duration_ns=CHUNK_NS, compression=compression) as w:
        for k in range(N):
            w.write(TOPICS[k % 2], String(data=f'{k:04d}' + 'x' * (k % 30)), k * PERIOD_NS)
    return path


def mcap_of(bag: Path) -> Path:
    return next(bag.glob('*.mcap'))


def data_section(data: bytes) -> tuple[int, int]:
    """[first record after the header, the data end record): schemas, channels, chunks and
    their message indexes."""
    pos = len(rec.MAGIC)
    op, length = rec.RECORD_PREFIX.unpack_from(data, pos)
    assert op == rec.OP_HEADER
    start = pos = pos + rec.RECORD_PREFIX.size + length
    while True:
        op, length = rec.RECORD_PREFIX.unpack_from(data, pos)
        if op == rec.OP_DATA_END:
            return start, pos
        pos += rec.RECORD_PREFIX.size + length


def damage_chunks(bag: Path, which: list[int]) -> None:
    """One flipped bit in the middle of each listed chunk's compressed records."""
    path = mcap_of(bag)
    groups = McapScan(path).groups
    data = bytearray(path.read_bytes())
    for i in which:
        data[groups[i].offset + groups[i].size // 2] ^= 0x10
    path.write_bytes(bytes(data))


def read_counts(bag: Path) -> tuple[Counter, BagReader]:
    reader = BagReader(bag)
    return Counter(m.topic for m in reader.messages()), reader


def run_info(bag: Path, capsys, *args: str) -> tuple[int, str, str]:
    try:
        code = info_cli.main([str(bag), *args]) or 0
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


# --- rus_bag_info -----------------------------------------------------------------------------

def test_an_intact_bag_is_reported_intact_and_exits_0(tmp_path, capsys) -> None:
    bag = write_bag(tmp_path / 'ok')
    info = bag_info(bag)
    assert info['message_count'] == N and info['intact'] and info['damaged'] == []
    assert info['corrupt_chunks'] == 0 and info['chunks'] == 6
    code, out, _ = run_info(bag, capsys)
    assert code == 0 and 'Damaged' not in out


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_every_chunk_damaged_nothing_readable(tmp_path, capsys, compression) -> None:
    """The reported case: the flips hit every chunk, nothing is readable."""
    bag = write_bag(tmp_path / 'flipped', compression)
    damage_chunks(bag, list(range(6)))
    counts, reader = read_counts(bag)
    info = bag_info(bag)
    assert info['message_count'] == sum(counts.values())      # was N: the statistics record's
    assert info['message_count'] == 0 and not info['intact']
    assert info['corrupt_chunks'] == reader.report.corrupt_chunks == 6
    assert info['summary_message_count'] == N                  # what the writer wrote
    assert all('chunk' in d for d in info['damaged'][:6])
    code, out, _ = run_info(bag, capsys)
    assert code == info_cli.EXIT_DAMAGED == 3
    assert 'Damaged:' in out and '0 of 120' in out and 'failed' in out
    assert 'Topics:' in out                                   # still prints what it read


def test_one_damaged_chunk_is_named_and_the_rest_counted(tmp_path, capsys) -> None:
    bag = write_bag(tmp_path / 'one')
    damage_chunks(bag, [2])
    counts, _ = read_counts(bag)
    info = bag_info(bag)
    assert info['message_count'] == N - 20 == sum(counts.values())
    assert {t: v['count'] for t, v in info['topics'].items()} == dict(counts)
    assert info['corrupt_chunks'] == 1 and info['chunks'] == 6 and not info['intact']
    assert len(info['damaged']) == 1 and 'CRC' in info['damaged'][0]
    assert info['end_ns'] == (N - 1) * PERIOD_NS and info['start_ns'] == 0
    code, out, _ = run_info(bag, capsys, '--json')
    assert code == 3
    assert json.loads(out)['message_count'] == N - 20
    code, out, _ = run_info(bag, capsys)
    assert code == 3 and '1 of 6 chunks' in out and f'{N - 20} of {N}' in out


def test_a_cut_bag_is_not_intact(tmp_path, capsys) -> None:
    bag = write_bag(tmp_path / 'cut')
    path = mcap_of(bag)
    data = path.read_bytes()
    path.write_bytes(data[:len(data) * 2 // 3])
    counts, reader = read_counts(bag)
    info = bag_info(bag)
    assert info['truncated'] and not info['intact']
    assert info['message_count'] == sum(counts.values()) == reader.report.messages
    code, out, _ = run_info(bag, capsys)
    assert code == 3 and 'Truncated:' in out


FUZZ = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope='module')
def pristine(tmp_path_factory) -> bytes:
    bag = write_bag(tmp_path_factory.mktemp('pristine') / 'p')
    return mcap_of(bag).read_bytes()


@FUZZ
@given(bits=st.integers(1, 200), seed=st.integers(0, 2**32 - 1))
def test_info_counts_exactly_what_the_reader_yields(pristine, tmp_path, bits, seed) -> None:
    path = tmp_path / 'fuzz.mcap'
    path.write_bytes(pristine)
    data = bytearray(pristine)
    lo, hi = data_section(pristine)
    rng = random.Random(seed)
    for _ in range(bits):
        data[rng.randrange(lo, hi)] ^= 1 << rng.randrange(8)
    path.write_bytes(bytes(data))
    reader = BagReader(path)
    counts = Counter(m.topic for m in reader.messages())
    info = bag_info(path)
    assert info['message_count'] == sum(counts.values()) == reader.report.messages
    assert {t: v['count'] for t, v in info['topics'].items() if v['count']} == dict(counts)
    assert info['corrupt_chunks'] == reader.report.corrupt_chunks
    if reader.report.corrupt_chunks or sum(counts.values()) < N:
        assert not info['intact'] and info['damaged']


# --- bag_player -------------------------------------------------------------------------------

def _player(*ros_args: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).parent / 'bag_player'
    cmd = [str(exe)] if exe.exists() else [sys.executable, '-m', 'rus_bag.player_node']
    return subprocess.run([*cmd, '--ros-args', *ros_args], capture_output=True, text=True,
                          timeout=60)


@pytest.mark.parametrize('loop', [False, True])
def test_the_player_exits_1_when_it_played_nothing(tmp_path, loop) -> None:
    bag = write_bag(tmp_path / 'dead')
    damage_chunks(bag, list(range(6)))
    proc = _player('-p', f'bag:={bag}', '-p', 'rate:=0.0', '-p', f'loop:={str(loop).lower()}')
    log = proc.stdout + proc.stderr
    assert proc.returncode == 1, log                            # was 0 (and loop never ended)
    assert 'played nothing' in log and '6 damaged chunk' in log, log


def play_in_process(in_process, spin, bag: Path):
    """Play ``bag`` at full speed through an in-process player to a probe subscribed to every
    topic; the player must end with exit 0. -> (player node, received payloads, executor)."""
    got: list[str] = []

    def factory():
        return BagPlayerNode(parameter_overrides=[
            Parameter('bag', value=str(bag)), Parameter('rate', value=0.0),
            Parameter('wait_for_subscribers', value=2)])

    node, probe, ex = in_process(factory)
    for t in TOPICS:
        probe.create_subscription(String, t, lambda m: got.append(m.data), 200)
    with pytest.raises(SystemExit) as done:
        spin(ex, lambda: False, 20.0)
    assert done.value.code == 0
    return node, got, ex


def test_the_player_plays_what_is_valid_and_says_what_it_skipped(in_process, spin, tmp_path,
                                                                  capfd) -> None:
    bag = write_bag(tmp_path / 'partly')
    damage_chunks(bag, [1, 4])
    node, got, ex = play_in_process(in_process, spin, bag)
    spin(ex, lambda: len(got) == N - 40, 2.0)
    assert node.published == N - 40
    assert sorted(int(d[:4]) for d in got) == [k for k in range(N) if k // 20 not in (1, 4)]
    err = capfd.readouterr().err
    assert 'skipped 2 damaged chunk' in err, err


def test_the_player_plays_what_info_counts_when_a_chunk_header_time_is_damaged(
        in_process, spin, tmp_path) -> None:
    """Chunk header times are outside the CRC. Bit 62 of the first chunk's start puts it after
    its end: the reader reads that chunk first and info counts all N, but the player took its
    start from the chunk headers (the second chunk's) and left the first 20 out."""
    bag = write_bag(tmp_path / 'hdr')
    path = mcap_of(bag)
    g = McapScan(path).groups[0]
    head = g.offset - (8 + 8 + 8 + 4 + 4 + len(g.compression) + 8)   # the chunk record body
    data = bytearray(path.read_bytes())
    data[head + 62 // 8] ^= 1 << (62 % 8)
    path.write_bytes(bytes(data))
    assert bag_info(bag)['message_count'] == N
    node, got, ex = play_in_process(in_process, spin, bag)
    assert node.published == N                                  # was 100
