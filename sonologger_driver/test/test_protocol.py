"""The serial codec: round trip, and a parser that survives any byte stream with counted errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonologger_driver.board_emulator import BoardModel, EmulatorConfig, Faults
from sonologger_driver.protocol import (
    ACCEL_LSB_M_S2,
    FRAME_LEN,
    GYRO_LSB_RAD_S,
    SYNC,
    FrameParser,
    crc16_ccitt_false,
    decode_frame,
    encode_sample,
)


def _frames(n: int, seq0: int = 0, t0: int = 1000) -> list[bytes]:
    return [encode_sample(seq0 + k, t0 + 5000 * k, (0.1 * k, -9.8, 1.0), (0.01, 0.02 * k, -0.3))
            for k in range(n)]


def test_crc_is_ccitt_false() -> None:
    assert crc16_ccitt_false(b'123456789') == 0x29B1


def test_frame_layout_matches_the_documented_table() -> None:
    frame = encode_sample(0x1234, 0xDEADBEEF, (ACCEL_LSB_M_S2, 0.0, -2 * ACCEL_LSB_M_S2),
                          (GYRO_LSB_RAD_S, 0.0, 0.0))
    assert len(frame) == FRAME_LEN == 23
    assert frame[:2] == SYNC == b'\xa5\x5a'
    assert frame[2] == 0x01
    assert frame[3:5] == b'\x34\x12'                       # u16 little-endian
    assert frame[5:9] == b'\xef\xbe\xad\xde'               # u32 little-endian
    assert frame[9:15] == b'\x01\x00\x00\x00\xfe\xff'      # i16 counts
    assert frame[15:21] == b'\x01\x00\x00\x00\x00\x00'
    assert int.from_bytes(frame[21:23], 'little') == crc16_ccitt_false(frame[2:21])


def test_scales_are_the_stated_full_scales() -> None:
    assert ACCEL_LSB_M_S2 * 32768 == pytest.approx(16 * 9.80665)
    assert GYRO_LSB_RAD_S * 32768 == pytest.approx(math.radians(2000.0))


@given(seq=st.integers(0, 2 ** 20), t=st.integers(0, 2 ** 40),
       acc=st.lists(st.floats(-150.0, 150.0), min_size=3, max_size=3),
       gyr=st.lists(st.floats(-30.0, 30.0), min_size=3, max_size=3))
def test_round_trip_within_one_lsb_and_wraps(seq, t, acc, gyr) -> None:
    s = decode_frame(encode_sample(seq, t, acc, gyr))
    assert s.seq == seq % 65536 and s.device_time_us == t % 2 ** 32
    np.testing.assert_allclose(s.accel_m_s2, np.clip(acc, -32768 * ACCEL_LSB_M_S2,
                                                     32767 * ACCEL_LSB_M_S2),
                               atol=ACCEL_LSB_M_S2 * 0.51)
    np.testing.assert_allclose(s.gyro_rad_s, np.clip(gyr, -32768 * GYRO_LSB_RAD_S,
                                                     32767 * GYRO_LSB_RAD_S),
                               atol=GYRO_LSB_RAD_S * 0.51)


def test_encode_refuses_non_finite() -> None:
    with pytest.raises(ValueError, match='accel'):
        encode_sample(0, 0, (math.nan, 0, 0), (0, 0, 0))


def test_decode_frame_rejects_damage() -> None:
    frame = bytearray(_frames(1)[0])
    frame[10] ^= 0x40
    with pytest.raises(ValueError, match='CRC'):
        decode_frame(bytes(frame))


def test_byte_by_byte_equals_one_chunk() -> None:
    stream = b''.join(_frames(50))
    p1, p2 = FrameParser(), FrameParser()
    one = p1.feed(stream)
    bytewise = [s for i in range(len(stream)) for s in p2.feed(stream[i:i + 1])]
    assert [s.seq for s in one] == [s.seq for s in bytewise] == list(range(50))
    assert p1.stats == p2.stats
    assert p1.stats.resyncs == p1.stats.discarded_bytes == 0


def test_each_fault_kind_is_counted() -> None:
    f = _frames(10)
    corrupt = bytearray(f[3])
    corrupt[12] ^= 0xFF
    stream = (f[0] + f[1] + b'\x00\xa5junk' + f[2] + bytes(corrupt) + f[4] + f[4] + f[6][:9]
              + f[7] + f[5] + f[8])
    p = FrameParser()
    out = p.feed(stream)
    assert [s.seq for s in out] == [0, 1, 2, 4, 7, 8]
    st_ = p.stats
    assert st_.crc_errors >= 1                      # frame 3 (and truncated 6 runs into 7)
    assert st_.duplicates == 1                      # 4 twice
    assert st_.out_of_order == 1                    # 5 after 7
    assert st_.seq_gaps == 2 and st_.lost_frames == 1 + 2    # 2 -> 4, 4 -> 7
    assert st_.resyncs >= 3 and st_.discarded_bytes >= 6 + FRAME_LEN + 9
    assert st_.frames == 8 and st_.samples == 6
    accounted = FRAME_LEN * st_.frames + st_.discarded_bytes + p.pending_bytes
    assert accounted == st_.bytes_in == len(stream)


def test_sequence_wraps_and_a_restarted_board_is_followed() -> None:
    p = FrameParser()
    out = p.feed(b''.join(encode_sample(s, 0, (0, 0, 9.8), (0, 0, 0))
                          for s in [65534, 65535, 0, 1]))
    assert [s.seq for s in out] == [65534, 65535, 0, 1] and p.stats.seq_gaps == 0
    # The board powers up again: sequence from 40000 would be "behind"; after a short run the
    # parser follows the new counter instead of dropping everything forever.
    p2 = FrameParser()
    p2.feed(b''.join(_frames(5, seq0=50000)))
    out = p2.feed(b''.join(_frames(10, seq0=20000)))
    assert out and out[-1].seq == 20009 and p2.stats.restarts == 1
    p2.reset()                                      # a new connection forgets the sequence
    assert [s.seq for s in p2.feed(_frames(1, seq0=7)[0])] == [7]


# ---------------------------------------------------------------- properties
FRAMES = _frames(40)
STREAM = b''.join(FRAMES)


@settings(max_examples=300, deadline=None)
@given(data=st.binary(max_size=600), cuts=st.lists(st.integers(0, 600), max_size=20))
def test_arbitrary_bytes_never_raise_and_are_accounted(data: bytes, cuts) -> None:
    p = FrameParser()
    for a, b in zip([0, *sorted(cuts)], [*sorted(cuts), len(data)], strict=True):
        p.feed(data[a:b])
    s = p.stats
    assert FRAME_LEN * s.frames + s.discarded_bytes + p.pending_bytes == s.bytes_in == len(data)
    assert p.pending_bytes < FRAME_LEN
    assert s.samples == s.frames - s.duplicates - s.out_of_order


@settings(max_examples=200, deadline=None)
@given(garbage=st.lists(st.binary(max_size=40), min_size=len(FRAMES) + 1,
                        max_size=len(FRAMES) + 1),
       chunk=st.integers(1, 97))
def test_every_intact_frame_between_garbage_is_recovered(garbage, chunk: int) -> None:
    stream = garbage[0] + b''.join(f + g for f, g in zip(FRAMES, garbage[1:], strict=True))
    p = FrameParser()
    out = [s for i in range(0, len(stream), chunk) for s in p.feed(stream[i:i + chunk])]
    assert [s.seq for s in out] == list(range(len(FRAMES)))
    assert p.stats.seq_gaps == 0 and p.stats.duplicates == 0
    if any(garbage[:-1]):
        assert p.stats.resyncs >= 1
    assert p.stats.discarded_bytes <= sum(map(len, garbage))


@settings(max_examples=200, deadline=None)
@given(ops=st.lists(st.tuples(st.sampled_from(['flip', 'cut', 'swap', 'insert']),
                              st.integers(0, len(STREAM) - 1), st.integers(1, 60),
                              st.integers(1, 255)), max_size=12),
       chunk=st.integers(1, 64))
def test_corrupted_truncated_shuffled_streams_resync_with_counted_errors(ops, chunk) -> None:
    data = bytearray(STREAM)
    touched = set()                                 # frame indices whose bytes were changed
    for op, i, n, v in ops:
        i = min(i, len(data) - 1)
        if op == 'flip':
            data[i] ^= v
        elif op == 'cut':
            del data[i:i + n]
        elif op == 'swap':
            span = data[i:i + n]
            data[i:i + n] = span[::-1] if v % 2 else span[n // 2:] + span[:n // 2]
        else:
            data[i:i] = bytes([v]) * n
        touched.update(range(max(0, i - FRAME_LEN) // FRAME_LEN, (i + n) // FRAME_LEN + 2))
    p = FrameParser()
    out = [s for k in range(0, len(data), chunk) for s in p.feed(bytes(data[k:k + chunk]))]
    seqs = [s.seq for s in out]
    assert seqs == sorted(set(seqs))                # in order, no duplicates handed out
    known = {decode_frame(f).seq: decode_frame(f) for f in FRAMES}
    for s in out:                                   # nothing invented (CRC-16 holds)
        ref = known[s.seq]
        assert s.device_time_us == ref.device_time_us
        np.testing.assert_array_equal(s.accel_m_s2, ref.accel_m_s2)
    # Every frame the faults left alone (and that is not behind an accepted later one) comes out
    # when the damage sits in the middle of the stream; the head is never lost.
    if not ops:
        assert seqs == list(range(len(FRAMES)))
    if ops and 0 not in touched and len(data) >= FRAME_LEN:
        assert seqs and seqs[0] == 0
    lost = len(FRAMES) - len(out)
    if lost:
        assert (p.stats.crc_errors + p.stats.discarded_bytes + p.stats.lost_frames
                + p.stats.out_of_order + p.stats.bad_type + p.pending_bytes) > 0


def test_emulator_faults_at_high_rates_resync_with_counted_errors() -> None:
    rng = np.random.default_rng(7)
    board = BoardModel(EmulatorConfig(), rng)
    faults = Faults(corrupt=0.1, truncate=0.1, garbage=0.1, shuffle=0.1, duplicate=0.1, drop=0.1)
    stream = b''.join(faults.apply(board.frame(k), rng) for k in range(3000))
    p = FrameParser()
    out = [s for i in range(0, len(stream), 61) for s in p.feed(stream[i:i + 61])]
    s = p.stats
    assert 0.4 * 3000 < len(out) < 3000
    assert s.crc_errors > 0 and s.resyncs > 0 and s.duplicates > 0 and s.seq_gaps > 0
    assert [o.seq for o in out] == sorted({o.seq for o in out})
    assert FRAME_LEN * s.frames + s.discarded_bytes + p.pending_bytes == s.bytes_in
    assert sum(faults.injected.values()) > 1000
