"""Crashed and damaged bags: a file cut at any byte reads up to its last valid message with
``truncated=True``; damaged bytes never raise anything but BagError; a SIGKILLed writer loses at
most one chunk duration of messages."""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
import textwrap
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from std_msgs.msg import String

from rus_bag.errors import BagError
from rus_bag.reader import BagReader, McapScan
from rus_bag.writer import BagWriter

N = 300
PERIOD_NS = 5_000_000                      # 200 Hz
CHUNK_NS = 250_000_000                     # 50 messages per chunk
FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope='module', params=['zstd', 'none'])
def full_bag(request, tmp_path_factory):
    """A finished single-file bag of N numbered messages on three topics, in time order."""
    path = tmp_path_factory.mktemp(request.param) / 'full.mcap'
    with BagWriter(path, chunk_duration_ns=CHUNK_NS, compression=request.param) as w:
        for k in range(N):
            w.write(f'topic_{k % 3}', String(data=f'{k:06d}' + 'x' * (k % 50)), k * PERIOD_NS)
    data = path.read_bytes()
    scan = McapScan(path)
    # Where each chunk's record ends, and how many messages precede that end.
    chunk_ends = [(g.offset + g.size, 50 * (i + 1)) for i, g in enumerate(scan.groups)]
    return data, chunk_ends


def read_numbers(path) -> tuple[list[int], object]:
    reader = BagReader(path)
    numbers = [int(m.message().data[:6]) for m in reader.messages()]
    return numbers, reader.report


@FUZZ
@given(cut=st.floats(0.0, 1.0))
def test_a_cut_file_reads_up_to_its_last_valid_message(full_bag, tmp_path, cut) -> None:
    data, chunk_ends = full_bag
    at = round(cut * len(data))
    path = tmp_path / 'cut.mcap'
    path.write_bytes(data[:at])
    numbers, report = read_numbers(path)
    assert numbers == list(range(len(numbers)))          # a gap-free prefix, in order
    assert report.messages == len(numbers)
    assert report.truncated == (at < len(data))
    assert report.last_log_time_ns == ((numbers[-1] * PERIOD_NS) if numbers else None)
    complete = max([n for end, n in chunk_ends if end <= at], default=0)
    assert len(numbers) >= complete                       # every chunk before the cut
    if at < len(data):
        assert report.error and str(path) in report.error
    else:
        assert report.error == '' and len(numbers) == N


@FUZZ
@given(flips=st.lists(st.tuples(st.floats(0.0, 1.0), st.integers(1, 255)), min_size=1,
                      max_size=4))
def test_damaged_bytes_raise_nothing_but_bag_error(full_bag, tmp_path, flips) -> None:
    data = bytearray(full_bag[0])
    for where, xor in flips:
        data[min(len(data) - 1, round(where * len(data)))] ^= xor
    path = tmp_path / 'damaged.mcap'
    path.write_bytes(bytes(data))
    try:
        reader = BagReader(path)
        got = list(reader.messages())
    except BagError:
        return                                            # e.g. the magic bytes were hit
    assert all(m.topic in ('/topic_0', '/topic_1', '/topic_2') for m in got)
    assert [m.log_time_ns for m in got] == sorted(m.log_time_ns for m in got)
    assert reader.report.messages == len(got)


def test_a_damaged_channel_record_is_replaced_by_the_summarys(full_bag, tmp_path) -> None:
    """Channel records before the chunks carry no CRC: a flipped byte in a topic name (found by
    the fuzz test above, 22 of 30,243 single-byte flips of the uncompressed bag) gave messages
    on '/uopic_0'. The summary's copy is covered by the footer's CRC and wins."""
    data, _ = full_bag
    at = data.index(b'topic_0')
    damaged = bytearray(data)
    damaged[at] ^= 1
    (tmp_path / 'bad.mcap').write_bytes(bytes(damaged))
    reader = BagReader(tmp_path / 'bad.mcap')
    got = list(reader.messages())
    assert len(got) == N and {m.topic for m in got} == {'/topic_0', '/topic_1', '/topic_2'}
    assert 'replaced by the summary' in reader.report.error


@pytest.mark.parametrize('bit', [62, 48, 27])
def test_a_chunk_header_with_a_wrong_start_time_still_reads_in_order(full_bag, tmp_path,
                                                                     bit) -> None:
    """Chunk header times are outside the CRC. Bits 62 and 48 put chunk 4's start after its
    end (found by the fuzz test above); bit 27 moves it 134 ms later, still before its end."""
    data, _ = full_bag
    scan_path = tmp_path / 'ok.mcap'
    scan_path.write_bytes(data)
    g = McapScan(scan_path).groups[3]
    head = g.offset - (8 + 8 + 8 + 4 + 4 + len(g.compression) + 8)   # chunk record body
    assert struct.unpack_from('<Q', data, head)[0] == g.start_ns == 150 * PERIOD_NS
    damaged = bytearray(data)
    damaged[head + bit // 8] ^= 1 << (bit % 8)
    (tmp_path / 'bad.mcap').write_bytes(bytes(damaged))
    assert (McapScan(tmp_path / 'bad.mcap').groups[3].start_ns > g.end_ns) == (bit > 27)
    numbers, report = read_numbers(tmp_path / 'bad.mcap')
    assert numbers == list(range(N))
    assert ('start time after end time' in report.error) == (bit > 27)


def test_tiny_and_empty_files(tmp_path) -> None:
    for size in range(8):
        path = tmp_path / f'{size}.mcap'
        path.write_bytes(b'\x89MCAP0\r\n'[:size])
        reader = BagReader(path)
        assert list(reader.messages()) == [] and reader.report.truncated
    (tmp_path / 'bad.mcap').write_bytes(b'\x89MCAX')
    with pytest.raises(BagError, match='bad.mcap'):
        BagReader(tmp_path / 'bad.mcap')


def test_a_corrupt_chunk_is_skipped_and_reported(full_bag, tmp_path) -> None:
    data, chunk_ends = full_bag
    scan_path = tmp_path / 'ok.mcap'
    scan_path.write_bytes(data)
    second = McapScan(scan_path).groups[1]
    damaged = bytearray(data)
    damaged[second.offset + second.size // 2] ^= 0xFF      # inside chunk 2's records
    (tmp_path / 'bad.mcap').write_bytes(bytes(damaged))
    numbers, report = read_numbers(tmp_path / 'bad.mcap')
    assert report.corrupt_chunks == 1 and report.truncated and 'skipped' in report.error
    assert numbers == list(range(50)) + list(range(100, N))


# --- SIGKILL ----------------------------------------------------------------------------------

WRITER = textwrap.dedent("""
    import sys, time
    from std_msgs.msg import String
    from rus_bag.writer import BagWriter
    bag, mode, count = sys.argv[1], sys.argv[2], int(sys.argv[3])
    period = 5_000_000
    w = BagWriter(bag, chunk_duration_ns=500_000_000)
    if mode == 'pause':
        for k in range(count):
            w.write('sonologger/imu', String(data=str(k)), k * period)
        print('ready', flush=True)
        time.sleep(120)
    else:
        t0 = time.monotonic_ns()
        k = 0
        while True:
            w.write('sonologger/imu', String(data=str(k)), k * period)
            if k == count:
                print('ready', flush=True)
            k += 1
            time.sleep(max(0.0, (t0 + k * period - time.monotonic_ns()) / 1e9))
""")


def _kill_writer(bag, mode: str, count: int, after_ready_s: float = 0.0) -> None:
    proc = subprocess.Popen([sys.executable, '-c', WRITER, str(bag), mode, str(count)],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == 'ready'
        time.sleep(after_ready_s)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL


def test_sigkill_loses_at_most_one_chunk_duration(tmp_path) -> None:
    written = 733                                    # 3.665 s of 200 Hz messages
    _kill_writer(tmp_path / 'killed', 'pause', written)
    reader = BagReader(tmp_path / 'killed')
    numbers = [int(m.message().data) for m in reader.messages()]
    report = reader.report
    assert report.truncated and 'without a footer' in report.error
    assert numbers == list(range(len(numbers)))
    lost = written - len(numbers)
    assert 0 < lost * PERIOD_NS <= 500_000_000, lost     # only the open chunk is gone
    print(f'SIGKILL: {lost} of {written} messages lost ({lost * PERIOD_NS / 1e6:.0f} ms)')


def test_sigkill_while_writing_leaves_a_readable_prefix(tmp_path) -> None:
    _kill_writer(tmp_path / 'running', 'run', 150, after_ready_s=0.4)
    reader = BagReader(tmp_path / 'running')
    numbers = [int(m.message().data) for m in reader.messages()]
    assert reader.report.truncated
    assert len(numbers) >= 100 and numbers == list(range(len(numbers)))
