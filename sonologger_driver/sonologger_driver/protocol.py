"""Wire format of the Sonologger IMU board and a streaming, resynchronising parser. Pure: no I/O.

The board (a 6-axis accelerometer + gyroscope, no magnetometer, clamped on the probe) sends one
fixed-length frame per sample at 200 Hz, little-endian, 23 bytes::

    offset size type    field
    0      2    u8[2]   sync: 0xA5 0x5A
    2      1    u8      frame type / protocol version: 0x01 = 6-axis IMU sample, version 1
    3      2    u16     sequence number, +1 per sample, wraps 65535 -> 0
    5      4    u32     device timestamp, microseconds of the board's free-running clock (wraps
                        every 2^32 us = 71.6 min); the sampling instant
    9      6    i16[3]  accelerometer x, y, z: 1 LSB = 16 g / 32768 (+-16 g full scale)
    15     6    i16[3]  gyroscope x, y, z: 1 LSB = 2000 dps / 32768 (+-2000 dps full scale)
    21     2    u16     CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xorout 0)
                        over bytes 2..20 (everything after the sync bytes, before the CRC)

At 200 Hz that is 4600 B/s, 46 kbit/s with 8N1 framing: 115200 baud leaves 60 % headroom (a USB
CDC port ignores the baud rate).

Axes: the board frame S, right-handed, as printed on the board (x towards the connector, z out of
the component side). The accelerometer reads specific force, so a board lying still with z up
reads +1 g on z. The gyroscope is right-handed about the same axes. Nothing here rotates into the
probe frame: the once-per-mount calibration R_PS (board -> probe) is applied downstream.

:class:`FrameParser` is fed arbitrary chunks (a serial read returns whatever arrived) and returns
the samples whose frames are intact. It never raises on bad bytes: it hunts for the sync bytes,
checks the type and the CRC, and on a failure skips one byte and hunts again, so a real frame that
starts inside a damaged one is still found. Everything dropped is counted in
:class:`ParserStats`. Sequence numbers classify the accepted frames: +1 in order, a jump forward a
gap (the lost frames are counted), 0 a duplicate (dropped), backwards out of order (dropped),
unless a run of consecutive frames says the board restarted its counter.
"""

from __future__ import annotations

import binascii
import dataclasses
import math
import struct
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from rus_common.serial_link import ResyncingParser

SYNC = b'\xa5\x5a'
FRAME_TYPE_IMU6_V1 = 0x01
FRAME_LEN = 23
_BODY = struct.Struct('<BHI3h3h')          # type, seq, device time, accel, gyro (after sync)
_CRC = struct.Struct('<H')
BODY_LEN = _BODY.size                      # 19: the CRC covers these bytes
assert FRAME_LEN == len(SYNC) + BODY_LEN + _CRC.size

STANDARD_GRAVITY_M_S2 = 9.80665
ACCEL_FULL_SCALE_G = 16.0
GYRO_FULL_SCALE_DPS = 2000.0
ACCEL_LSB_M_S2 = ACCEL_FULL_SCALE_G * STANDARD_GRAVITY_M_S2 / 32768.0
GYRO_LSB_RAD_S = math.radians(GYRO_FULL_SCALE_DPS) / 32768.0
SEQ_MOD = 1 << 16
DEVICE_TIME_MOD = 1 << 32
NOMINAL_RATE_HZ = 200.0
# Consecutive in-order frames that all run backwards from the last accepted one: the board
# restarted (power cycle, replug) rather than a stale frame arriving late.
RESTART_RUN = 3


def crc16_ccitt_false(data: bytes) -> int:
    """CRC-16/CCITT-FALSE of ``data`` (check value of b'123456789' = 0x29B1)."""
    return binascii.crc_hqx(data, 0xFFFF)


class ImuSample(NamedTuple):
    """One decoded board sample. Board frame S (see the module docstring), SI units.

    seq: sequence number (u16). device_time_us: the board's timestamp (u32 us, wraps).
    accel_m_s2: (3,) specific force, m/s^2. gyro_rad_s: (3,) angular rate, rad/s.
    """

    seq: int
    device_time_us: int
    accel_m_s2: np.ndarray
    gyro_rad_s: np.ndarray


def _counts(values, lsb: float, name: str) -> tuple[int, int, int]:
    v = np.asarray(values, dtype=float).reshape(3)
    if not np.all(np.isfinite(v)):
        raise ValueError(f'{name}: must be finite, got {v}')
    # Saturate as the sensor does at full scale.
    return tuple(int(c) for c in np.clip(np.rint(v / lsb), -32768, 32767))


def encode_sample(seq: int, device_time_us: int, accel_m_s2, gyro_rad_s) -> bytes:
    """One wire frame. ``seq`` and ``device_time_us`` wrap (mod 2^16, 2^32); accel (m/s^2) and
    gyro (rad/s), board frame, are quantised to the LSBs above and saturate at full scale."""
    body = _BODY.pack(FRAME_TYPE_IMU6_V1, int(seq) % SEQ_MOD, int(device_time_us) % DEVICE_TIME_MOD,
                      *_counts(accel_m_s2, ACCEL_LSB_M_S2, 'accel_m_s2'),
                      *_counts(gyro_rad_s, GYRO_LSB_RAD_S, 'gyro_rad_s'))
    return SYNC + body + _CRC.pack(crc16_ccitt_false(body))


def decode_frame(frame: bytes) -> ImuSample:
    """Decode one complete frame; ``ValueError`` if it is not an intact v1 IMU frame."""
    if len(frame) != FRAME_LEN or frame[:2] != SYNC:
        raise ValueError('not a frame: wrong length or sync')
    body = frame[2:2 + BODY_LEN]
    if crc16_ccitt_false(body) != _CRC.unpack_from(frame, 2 + BODY_LEN)[0]:
        raise ValueError('CRC mismatch')
    if body[0] != FRAME_TYPE_IMU6_V1:
        raise ValueError(f'unknown frame type 0x{body[0]:02x}')
    return _sample(_BODY.unpack(body))


def _sample(fields: tuple) -> ImuSample:
    _, seq, t_us, ax, ay, az, gx, gy, gz = fields
    return ImuSample(seq, t_us, np.array((ax, ay, az), dtype=float) * ACCEL_LSB_M_S2,
                     np.array((gx, gy, gz), dtype=float) * GYRO_LSB_RAD_S)


@dataclass
class ParserStats:
    """Counters of one :class:`FrameParser` (cumulative until :meth:`FrameParser.reset_stats`).

    bytes_in: bytes fed. frames: intact frames (sync, CRC and type good). samples: frames handed
    out. crc_errors: candidate frames (sync found, type byte plausible) whose CRC failed.
    bad_type: frames with a good CRC but an unknown type byte. resyncs: times the parser had to
    skip bytes to find the next frame. discarded_bytes: bytes skipped. seq_gaps: forward jumps in
    the sequence; lost_frames: the sequence numbers they skipped. duplicates: a repeated sequence
    number (dropped). out_of_order: a sequence number behind the last one (dropped).
    restarts: the board restarted its counter (a run of RESTART_RUN consecutive frames behind).
    """

    bytes_in: int = 0
    frames: int = 0
    samples: int = 0
    crc_errors: int = 0
    bad_type: int = 0
    resyncs: int = 0
    discarded_bytes: int = 0
    seq_gaps: int = 0
    lost_frames: int = 0
    duplicates: int = 0
    out_of_order: int = 0
    restarts: int = 0

    def as_dict(self) -> dict[str, int]:
        return dataclasses.asdict(self)


class FrameParser(ResyncingParser):
    """Streaming decoder: :meth:`feed` any chunk of the byte stream, get the intact samples.

    Never raises on input bytes. The internal buffer stays below one frame plus the last chunk.
    The buffer and the sync hunt are :class:`rus_common.serial_link.ResyncingParser`'s.
    """

    sync = SYNC
    stats_type = ParserStats

    def __init__(self) -> None:
        super().__init__()
        self._last_seq: int | None = None
        self._behind: list[int] = []        # consecutive frames behind _last_seq (restart test)

    def reset(self) -> None:
        """Forget buffered bytes and the sequence (a new connection); counters are kept."""
        self._buf.clear()
        self._last_seq = None
        self._behind = []
        self._skipping = False

    def feed(self, data: bytes) -> list[ImuSample]:
        """Append ``data`` and return the samples of every intact frame now complete."""
        st = self.stats
        st.bytes_in += len(data)
        buf = self._buf
        buf += data
        out: list[ImuSample] = []
        while self._hunt():
            if len(buf) < FRAME_LEN:
                if len(buf) > 2 and buf[2] != FRAME_TYPE_IMU6_V1:
                    st.bad_type += 1     # cannot be a frame; do not wait for the rest
                    self._skip(1)
                    continue
                break
            body = bytes(buf[2:2 + BODY_LEN])
            if crc16_ccitt_false(body) != _CRC.unpack_from(buf, 2 + BODY_LEN)[0]:
                if body[0] == FRAME_TYPE_IMU6_V1:
                    st.crc_errors += 1
                else:
                    st.bad_type += 1
                self._skip(1)
                continue
            if body[0] != FRAME_TYPE_IMU6_V1:
                st.bad_type += 1
                self._skip(1)
                continue
            self._took(FRAME_LEN)
            st.frames += 1
            sample = _sample(_BODY.unpack(body))
            if self._accept(sample.seq):
                st.samples += 1
                out.append(sample)
        return out

    def _accept(self, seq: int) -> bool:
        st = self.stats
        last = self._last_seq
        if last is None:
            self._last_seq = seq
            return True
        delta = (seq - last) % SEQ_MOD
        if delta == 0:
            st.duplicates += 1
            return False
        if delta < SEQ_MOD // 2:
            if delta > 1:
                st.seq_gaps += 1
                st.lost_frames += delta - 1
            self._last_seq = seq
            self._behind = []
            return True
        # Behind the last accepted frame: stale, unless it starts a consistent new run.
        run = self._behind
        if run and (seq - run[-1]) % SEQ_MOD != 1:
            run.clear()
        run.append(seq)
        if len(run) >= RESTART_RUN:
            st.restarts += 1
            self._last_seq = seq
            self._behind = []
            return True
        st.out_of_order += 1
        return False
