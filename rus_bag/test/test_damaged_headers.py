"""A chunk whose record header is damaged is passed over by the scan like any record it does not
read; the summary's chunk index says it was there, so the loss is reported and counted
(found by ``benchmarks/fuzz.py --target mcap``: the reader returned fewer messages with a clean
report)."""

from __future__ import annotations

import struct

import pytest
from std_msgs.msg import String

from rus_bag import records as rec
from rus_bag.reader import BagReader
from rus_bag.writer import BagWriter


@pytest.fixture
def bag(tmp_path):
    path = tmp_path / 'b.mcap'
    with BagWriter(path, chunk_duration_ns=100_000_000) as w:
        for k in range(60):
            w.write('t', String(data=str(k)), k * 5_000_000)        # 3 chunks of 20
    return path


def _chunk_positions(data: bytes) -> list[int]:
    out, pos = [], len(rec.MAGIC)
    while True:
        op, length = rec.RECORD_PREFIX.unpack_from(data, pos)
        if op == rec.OP_CHUNK:
            out.append(pos)
        if op == rec.OP_FOOTER:
            return out
        pos += rec.RECORD_PREFIX.size + length


def test_an_intact_bag_reports_nothing(bag) -> None:
    r = BagReader(bag)
    assert len(list(r.messages())) == 60
    assert r.report.corrupt_chunks == 0 and r.report.error == '' and not r.report.truncated


@pytest.mark.parametrize('how', ['unknown opcode', 'message index opcode', 'length before it'])
def test_a_chunk_lost_to_a_damaged_header_is_reported_and_counted(bag, how) -> None:
    data = bytearray(bag.read_bytes())
    chunks = _chunk_positions(bytes(data))
    if how == 'unknown opcode':
        data[chunks[1]] = 0x46
    elif how == 'message index opcode':
        data[chunks[1]] = rec.OP_MESSAGE_INDEX
    else:   # the record before the chunk claims the chunk too (it ends on a record boundary)
        pos = len(rec.MAGIC)
        while True:
            op, length = rec.RECORD_PREFIX.unpack_from(data, pos)
            nxt = pos + rec.RECORD_PREFIX.size + length
            if nxt == chunks[1]:
                chunk_len = struct.unpack_from('<Q', data, nxt + 1)[0]
                struct.pack_into('<Q', data, pos + 1, length + 9 + chunk_len)
                break
            pos = nxt
    bag.write_bytes(bytes(data))
    r = BagReader(bag)
    numbers = [int(m.data[8:-1].decode()) for m in r.messages()]
    assert numbers == list(range(20)) + list(range(40, 60))
    assert r.report.corrupt_chunks == 1 and r.report.truncated
    assert 'damaged record header' in r.report.error
