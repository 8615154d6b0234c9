"""The 20004 frame codec: offsets, checksum, resync; bad bytes never yield a state."""

from __future__ import annotations

import struct

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fr5_bridge.protocol import (
    FRAME_3_9_4_BYTES,
    MAX_FRAME_BYTES,
    MIN_FRAME_BYTES,
    RobotState,
    StateFrameParser,
    checksum,
    decode_frame,
    encode_frame,
)


def _state(i: int = 0, **kw) -> RobotState:
    base = dict(frame_cnt=i % 256, main_code=0, joints_deg=(float(i), -90.0, 90.0, -90.0,
                                                            -90.0, 0.5 * i),
                tcp_pose=(-497.0, -102.0, 292.0, 180.0, 0.0, 90.0),
                ft=(0.1, -0.2, 3.0 + i, 0.0, 0.0, 0.01), enable_state=1)
    base.update(kw)
    return RobotState(**base)


def _fix_checksum(frame: bytearray) -> bytes:
    struct.pack_into('<H', frame, len(frame) - 2, checksum(frame[:-2]))
    return bytes(frame)


def test_offsets_follow_the_reference_layout() -> None:
    frame = bytearray(FRAME_3_9_4_BYTES)
    struct.pack_into('<HBH', frame, 0, 0x5A5A, 7, FRAME_3_9_4_BYTES - 7)
    struct.pack_into('<BBiiB', frame, 5, 2, 2, 1, 22, 1)
    struct.pack_into('<6d', frame, 16, 1, 2, 3, 4, 5, 6)            # jt_cur_pos
    struct.pack_into('<6d', frame, 64, 10, 20, 30, 40, 50, 60)      # tl_cur_pos
    struct.pack_into('<6d', frame, 112, 7, 7, 7, 7, 7, 7)           # flange_cur_pos
    struct.pack_into('<6d', frame, 160, 0.5, 0, 0, 0, 0, 0)         # actual_qd
    struct.pack_into('<6d', frame, 384, 1.5, 0, 0, 0, 0, 0)         # jt_cur_tor
    struct.pack_into('<6d', frame, 452, 9, 9, 9, 9, 9, 9)           # ft_sensor_raw_data
    struct.pack_into('<6d', frame, 500, 0.1, 0.2, 0.3, 0, 0, 0)     # ft_sensor_data
    struct.pack_into('<BBi', frame, 548, 1, 1, 1)                   # active, e-stop, done
    frame[559] = 1                                                  # collisionState
    frame[565] = 1                                                  # safety_stop1_state
    struct.pack_into('<i', frame, 771, 1)                           # rbtEnableState
    struct.pack_into('<i', frame, 1230, 4711)                       # servoJCmdNum
    s = decode_frame(_fix_checksum(frame))
    assert (s.frame_cnt, s.program_state, s.robot_state, s.main_code, s.sub_code,
            s.robot_mode) == (7, 2, 2, 1, 22, 1)
    assert s.joints_deg == (1, 2, 3, 4, 5, 6) and s.tcp_pose == (10, 20, 30, 40, 50, 60)
    assert s.flange_pose == (7,) * 6 and s.joint_vel_deg_s[0] == 0.5
    assert s.joint_torque_nm[0] == 1.5 and s.ft_raw == (9,) * 6
    assert s.ft == (0.1, 0.2, 0.3, 0, 0, 0)
    assert s.ft_active and s.estop and s.motion_done and s.collision
    assert s.safety_stop1 and not s.safety_stop0 and s.safety_stop and s.faulted
    assert s.enable_state == 1 and s.servo_cmd_count == 4711


@pytest.mark.parametrize('size', [MIN_FRAME_BYTES, 777, 900, 960, 1184, FRAME_3_9_4_BYTES, 2073])
def test_every_layout_size_from_the_common_prefix_up_decodes(size: int) -> None:
    s = _state(3, servo_cmd_count=12)
    p = StateFrameParser()
    (out,) = p.feed(encode_frame(s, size))
    assert out.joints_deg == s.joints_deg and out.ft == s.ft and out.frame_bytes == size
    # rbtEnableState (offset 771) and servoJCmdNum (1230) exist only in frames that reach them.
    assert out.enable_state == (1 if size >= 777 else None)
    assert out.servo_cmd_count == (12 if size >= FRAME_3_9_4_BYTES else None)
    assert p.counters.by_size == {size: 1}


def test_checksum_is_the_byte_sum_mod_65536() -> None:
    # Large doubles: the byte sum is far above 65536, the unbounded-sum SDK bug would reject it.
    big = struct.unpack('<d', b'\xfe' * 8)[0]          # finite, every byte 0xFE
    vec = (big,) * 6
    s = _state(1, joints_deg=vec, tcp_pose=vec, flange_pose=vec, joint_vel_deg_s=vec,
               joint_torque_nm=vec, ft_raw=vec, ft=vec)
    frame = encode_frame(s)
    assert sum(frame[:-2]) > 65536
    assert struct.unpack_from('<H', frame, len(frame) - 2)[0] == sum(frame[:-2]) % 65536
    assert StateFrameParser().feed(frame)[0].joints_deg == vec


def test_bad_checksum_is_dropped_and_counted_never_zeroed() -> None:
    good, bad = encode_frame(_state(1)), bytearray(encode_frame(_state(2)))
    bad[20] ^= 0xFF
    p = StateFrameParser()
    out = p.feed(good + bytes(bad) + good)
    assert [s.frame_cnt for s in out] == [1, 1]
    assert p.counters.checksum == 1 and p.counters.bad_frames == 1


def test_truncated_frame_then_a_good_one() -> None:
    p = StateFrameParser()
    out = p.feed(encode_frame(_state(1))[:700] + encode_frame(_state(2)))
    assert [s.frame_cnt for s in out] == [2]
    assert p.counters.checksum == 1


def test_garbage_and_a_mid_frame_start_resync() -> None:
    frame = encode_frame(_state(5))
    p = StateFrameParser()
    out = p.feed(b'\x00\x01\x5a' + frame[300:] + frame + frame)
    assert [s.frame_cnt for s in out] == [5, 5]
    assert p.counters.resync_bytes >= 3 + len(frame) - 300


@pytest.mark.parametrize('data_len', [0, MIN_FRAME_BYTES - 8, MAX_FRAME_BYTES, 65535])
def test_implausible_length_is_counted_and_skipped(data_len: int) -> None:
    p = StateFrameParser()
    out = p.feed(struct.pack('<HBH', 0x5A5A, 0, data_len) + encode_frame(_state(4)))
    assert [s.frame_cnt for s in out] == [4]
    assert p.counters.length == 1


def test_nonfinite_values_with_a_valid_checksum_are_dropped() -> None:
    p = StateFrameParser()
    out = p.feed(encode_frame(_state(1, joints_deg=(float('nan'),) * 6))
                 + encode_frame(_state(2)))
    assert [s.frame_cnt for s in out] == [2] and p.counters.nonfinite == 1


def test_byte_by_byte_feeding_gives_the_same_frames() -> None:
    data = b''.join(encode_frame(_state(i)) for i in range(3))
    p = StateFrameParser()
    out = [s for i in range(len(data)) for s in p.feed(data[i:i + 1])]
    assert [s.frame_cnt for s in out] == [0, 1, 2] and p.buffered == 0


# ---------------------------------------------------------------- properties
_FRAMES = [encode_frame(_state(i)) for i in range(8)]
_STATES = [decode_frame(f) for f in _FRAMES]
_no_header = st.binary(max_size=64).map(lambda b: b.replace(b'\x5a', b'\x00'))


def _chunks(data: bytes, cuts: list[int]) -> list[bytes]:
    points = sorted({c % (len(data) + 1) for c in cuts} | {0, len(data)})
    return [data[a:b] for a, b in zip(points, points[1:], strict=False)]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=5000), st.lists(st.integers(0, 10_000), max_size=20))
def test_arbitrary_bytes_never_raise_and_counters_add_up(data: bytes, cuts: list[int]) -> None:
    p = StateFrameParser()
    out = [s for chunk in _chunks(data, cuts) for s in p.feed(chunk)]
    assert len(out) == p.counters.frames
    assert p.counters.resync_bytes + p.buffered <= len(data)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(0, 7), _no_header,
                          st.sampled_from(['ok', 'flip', 'truncate', 'checksum'])),
                min_size=1, max_size=12),
       st.integers(0, 1235), st.lists(st.integers(0, 20_000), max_size=15))
def test_streams_with_corruption_yield_exactly_the_intact_frames(
        items: list, flip_at: int, cuts: list[int]) -> None:
    stream, expected, corrupted = b'', [], 0
    for i, garbage, kind in items:
        frame = bytearray(_FRAMES[i])
        if kind == 'flip':
            pos = 5 + flip_at % (len(frame) - 7)          # payload byte
            frame[pos] ^= 0x01
        elif kind == 'truncate':
            frame = frame[:max(5, flip_at % len(frame))]
        elif kind == 'checksum':
            frame[-1] ^= 0x80
        if kind == 'ok':
            expected.append(_STATES[i])
        else:
            corrupted += 1
        stream += garbage + bytes(frame)
    # A trailing intact frame ends the stream, so a truncated last frame is resolved.
    stream += _FRAMES[0]
    expected.append(_STATES[0])
    p = StateFrameParser()
    out = [s for chunk in _chunks(stream, cuts) for s in p.feed(chunk)]
    assert out == expected
    if corrupted:
        assert p.counters.bad_frames >= 1
    assert p.counters.frames == len(expected)
