"""The PX6D codec: known answers, the documented layout, round trips, and a parser that
survives any byte stream with every dropped byte and every bad frame counted."""

from __future__ import annotations

import math
import random
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ft_driver.fuzz_parser import fuzz
from ft_driver.protocol import (
    CMD_ACK,
    CMD_DATA,
    CMD_START,
    CMD_STOP,
    CMD_TARE,
    DATA_FRAME_LEN,
    DEVICE_ID,
    SYNC,
    Frame,
    FrameParser,
    crc8,
    decode_frame,
    encode_ack,
    encode_command,
    encode_frame,
    encode_wrench,
)

F32 = st.floats(width=32, allow_nan=False, allow_infinity=False)
WRENCH = st.tuples(F32, F32, F32, F32, F32, F32)
# Garbage without 0xAA cannot start a sync, so the exact byte count of the drop is known.
GARBAGE = st.binary(max_size=40).map(lambda b: b.replace(b'\xaa', b'\x00'))


@pytest.mark.parametrize(('data', 'crc'), [
    (b'123456789', 0xF4),          # the CRC-8/SMBUS check value
    (b'', 0x00), (b'\x00', 0x00), (b'\x01', 0x07), (b'\xff', 0xF3), (b'\x80', 0x89)])
def test_crc8_known_answers(data: bytes, crc: int) -> None:
    assert crc8(data) == crc


def test_crc8_matches_a_bitwise_reference() -> None:
    def ref(data: bytes) -> int:
        c = 0
        for b in data:
            c ^= b
            for _ in range(8):
                c = ((c << 1) ^ 0x07) & 0xFF if c & 0x80 else (c << 1) & 0xFF
        return c
    rng = random.Random(3)
    for _ in range(200):
        data = rng.randbytes(rng.randint(0, 40))
        assert crc8(data) == ref(data)


def test_data_frame_layout_matches_the_readme() -> None:
    frame = encode_wrench((1.0, -2.0, 3.5, 0.25, -0.125, 0.0))
    assert len(frame) == DATA_FRAME_LEN == 30
    assert frame[:2] == SYNC == b'\xaa\x55'
    assert frame[2] == DEVICE_ID == 0x7F
    assert frame[3] == CMD_DATA == 0x01
    assert frame[4] == 24
    assert struct.unpack('<6f', frame[5:29]) == (1.0, -2.0, 3.5, 0.25, -0.125, 0.0)
    assert frame[5:9] == b'\x00\x00\x80\x3f'            # 1.0f little-endian
    assert frame[29] == crc8(frame[2:29])                # CRC over id, command, length, payload


def test_command_and_ack_frames() -> None:
    assert encode_command(CMD_START) == bytes((0xAA, 0x55, 0x7F, 0x10, 0x00, crc8(b'\x7f\x10\x00')))
    assert (CMD_DATA, CMD_START, CMD_STOP, CMD_TARE, CMD_ACK) == (0x01, 0x10, 0x11, 0x12, 0x90)
    for cmd in (CMD_START, CMD_STOP, CMD_TARE):
        assert decode_frame(encode_command(cmd)) == Frame(cmd, b'')
        assert decode_frame(encode_ack(cmd)) == Frame(CMD_ACK, bytes((cmd,)))
    with pytest.raises(ValueError):
        encode_command(CMD_DATA)


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, 1e39])
def test_encode_refuses_what_float32_cannot_carry(bad: float) -> None:
    with pytest.raises(ValueError, match='finite float32'):
        encode_wrench((0.0, 0.0, bad, 0.0, 0.0, 0.0))


def test_decode_rejects_each_kind_of_damage() -> None:
    good = encode_wrench((1, 2, 3, 4, 5, 6))
    cases = {'no sync': b'\xab' + good[1:], 'device id': good[:2] + b'\x7e' + good[3:],
             'unknown command': good[:3] + b'\x02' + good[4:],
             'bad length': good[:4] + b'\x17' + good[5:],
             'CRC': good[:-1] + bytes((good[-1] ^ 1,)), 'short': good[:-1]}
    for what, frame in cases.items():
        with pytest.raises(ValueError):
            decode_frame(frame)
        assert FrameParser().feed(frame) == [], what


@settings(deadline=None)
@given(WRENCH)
def test_round_trip_of_float32_values_is_exact(w) -> None:
    (frame,) = FrameParser().feed(encode_wrench(w))
    assert frame.wrench == w
    assert decode_frame(encode_wrench(w)).wrench == w


@settings(deadline=None)
@given(st.tuples(*[st.floats(-1e6, 1e6)] * 6))
def test_round_trip_of_doubles_is_float32_rounding(w) -> None:
    got = decode_frame(encode_wrench(w)).wrench
    for a, b in zip(got, w, strict=True):
        assert a == pytest.approx(b, rel=2 ** -23, abs=1e-38)


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
def test_parser_drops_and_counts_a_nonfinite_wrench(bad: float) -> None:
    nan_frame = encode_frame(CMD_DATA, struct.pack('<6f', 0.0, 0.0, bad, 0.0, 0.0, 0.0))
    p = FrameParser()
    out = p.feed(encode_wrench((1,) * 6) + nan_frame + encode_wrench((2,) * 6))
    assert [f.wrench[0] for f in out] == [1.0, 2.0]
    assert p.stats.nonfinite == 1 and p.stats.wrenches == 2 and p.stats.frames == 3
    assert p.stats.discarded_bytes == 0


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(GARBAGE, WRENCH), max_size=12), GARBAGE,
       st.integers(1, 64), st.randoms(use_true_random=False))
def test_every_frame_between_garbage_is_recovered_and_every_byte_counted(
        items, tail, chunk, rnd) -> None:
    stream = b''.join(g + encode_wrench(w) for g, w in items) + tail
    p = FrameParser()
    out = []
    i = 0
    while i < len(stream):
        n = rnd.randint(1, chunk)
        out += p.feed(stream[i:i + n])
        i += n
    assert [f.wrench for f in out] == [w for _, w in items]
    s = p.stats
    assert s.discarded_bytes + p.pending_bytes == sum(len(g) for g, _ in items) + len(tail)
    assert s.frame_bytes + s.discarded_bytes + p.pending_bytes == s.bytes_in == len(stream)
    assert s.errors == 0


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(WRENCH, st.booleans(), st.integers(0, 29), st.integers(1, 255)),
                min_size=1, max_size=12))
def test_a_corrupted_byte_costs_exactly_its_frame_and_is_counted(items) -> None:
    """One byte of a frame XORed: CRC-8 catches every burst of up to 8 bits, so that frame is
    lost (never a wrong value), all its bytes are counted as dropped, and the others arrive."""
    stream, want, lost = b'', [], 0
    for w, damage, at, xor in items:
        frame = bytearray(encode_wrench(w))
        if damage:
            frame[at] ^= xor
            lost += 1
        else:
            want.append(w)
        stream += bytes(frame)
    p = FrameParser()
    out = p.feed(stream)
    assert [f.wrench for f in out] == want
    s = p.stats
    assert s.discarded_bytes + p.pending_bytes == lost * DATA_FRAME_LEN
    assert s.frame_bytes + s.discarded_bytes + p.pending_bytes == s.bytes_in
    if lost and p.pending_bytes == 0:
        assert s.resyncs >= 1


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=400), st.integers(1, 50))
def test_fuzz_arbitrary_bytes_never_raise_and_are_accounted_for(data: bytes, chunk: int) -> None:
    p = FrameParser()
    for i in range(0, len(data), chunk):
        for f in p.feed(data[i:i + chunk]):
            assert isinstance(f, Frame)
            if f.command == CMD_DATA:
                assert all(math.isfinite(v) for v in f.wrench)
    s = p.stats
    assert s.frame_bytes + s.discarded_bytes + p.pending_bytes == s.bytes_in == len(data)
    assert p.pending_bytes < DATA_FRAME_LEN


def test_a_frame_split_at_every_offset_is_recovered() -> None:
    frame = encode_wrench((0.5, -0.5, 9.0, 0.01, 0.02, -0.03))
    for k in range(1, len(frame)):
        p = FrameParser()
        assert p.feed(frame[:k]) == []
        (f,) = p.feed(frame[k:])
        assert f.wrench == decode_frame(frame).wrench


def test_the_fuzz_script_runs_and_accounts_for_every_byte() -> None:
    result = fuzz(cases=300, seed=1)
    assert result['cases'] == 300 and result['violations'] == 0
    assert result['recovered'] == result['intact']
