"""Wire format of the PaXini PX6D six-axis F/T sensor (USB CDC-ACM serial) and a streaming,
resynchronising parser. Pure: no I/O.

What the authors documented (shared/reference/paper_implementation.md and the issue): a frame
``AA 55 | device id 0x7F | command | payload | CRC-8 (poly 0x07)``, the data payload 6 x float32
little-endian, 921600 baud, 1 kHz. Everything else below is **ours, not the vendor's**, chosen
where the documentation is silent and kept in this one module so that it can be corrected
against a real sensor::

    offset size      field
    0      2         sync 0xAA 0x55
    2      1         device id 0x7F
    3      1         command (table below)
    4      1         payload length n (ours: a length byte, checked against the command)
    5      n         payload
    5+n    1         CRC-8/SMBUS (poly 0x07, init 0x00, not reflected, xorout 0x00) over
                     bytes 2 .. 4+n: device id, command, length, payload (not the sync bytes)

    command                      direction        payload
    0x01 DATA                    sensor -> host   24 B: Fx Fy Fz [N], Mx My Mz [N m], float32 LE,
                                                  the sensor's own axes (see ft_driver.axes)
    0x10 START (stream at 1 kHz) host -> sensor   none
    0x11 STOP                    host -> sensor   none
    0x12 TARE (zero here, now)   host -> sensor   none
    0x90 ACK                     sensor -> host   1 B: the command acknowledged

A data frame is 30 bytes: 30 kB/s at 1 kHz, 300 kbit/s with 8N1, a third of 921600 baud (a USB
CDC-ACM port ignores the rate anyway). The frame carries no sequence number and no device time,
so the host stamps at reception (:mod:`ft_driver.clock`) and a dropped frame is only visible in
the rate.

Non-finite values: :func:`encode_wrench` refuses NaN, inf and values beyond float32 (a sensor
never sends them); :func:`encode_frame` writes any payload bytes, so tests can build such frames.
:func:`decode_frame` decodes what it is given; :class:`FrameParser` drops a data frame with a NaN
or inf component (counted as ``nonfinite``): a wrench with a NaN must never reach the supervisor.

:class:`FrameParser` is fed arbitrary chunks and never raises on input. It hunts for the sync
bytes and rejects a candidate as soon as its header shows it cannot be a frame (wrong device id,
unknown command, a length that is not the command's), or once it is complete with a bad CRC; a
rejected candidate costs one byte, and the hunt starts again at the next byte, so a real frame
that begins inside a damaged one is still found. CRC-8 detects every error burst of up to 8 bits,
so one corrupted byte is always caught. Every byte fed is accounted for:
``frame_bytes + discarded_bytes + pending_bytes == bytes_in``.
"""

from __future__ import annotations

import dataclasses
import math
import struct
from dataclasses import dataclass
from typing import NamedTuple

from rus_common.serial_link import ResyncingParser

SYNC = b'\xaa\x55'
DEVICE_ID = 0x7F
CMD_DATA = 0x01
CMD_START = 0x10
CMD_STOP = 0x11
CMD_TARE = 0x12
CMD_ACK = 0x90
# Payload length of every command we know; anything else is not a frame of ours.
PAYLOAD_LEN = {CMD_DATA: 24, CMD_START: 0, CMD_STOP: 0, CMD_TARE: 0, CMD_ACK: 1}
HEADER_LEN = 5                       # sync, device id, command, length
OVERHEAD = HEADER_LEN + 1            # + CRC
DATA_FRAME_LEN = OVERHEAD + PAYLOAD_LEN[CMD_DATA]
NOMINAL_RATE_HZ = 1000.0
BAUDRATE = 921600
_WRENCH = struct.Struct('<6f')
_FLOAT32_MAX = 3.4028234663852886e38
assert DATA_FRAME_LEN == 30 and _WRENCH.size == PAYLOAD_LEN[CMD_DATA]


def _crc8_table() -> bytes:
    table = bytearray(256)
    for i in range(256):
        c = i
        for _ in range(8):
            c = ((c << 1) ^ 0x07) & 0xFF if c & 0x80 else (c << 1) & 0xFF
        table[i] = c
    return bytes(table)


_CRC8 = _crc8_table()


def crc8(data: bytes) -> int:
    """CRC-8/SMBUS: poly 0x07, init 0, not reflected, xorout 0 (check value of b'123456789' =
    0xF4)."""
    c = 0
    table = _CRC8
    for b in data:
        c = table[c ^ b]
    return c


class Frame(NamedTuple):
    """One intact frame: its command byte and payload bytes."""

    command: int
    payload: bytes

    @property
    def wrench(self) -> tuple[float, float, float, float, float, float]:
        """(Fx, Fy, Fz [N], Mx, My, Mz [N m]) of a DATA frame, sensor axes."""
        if self.command != CMD_DATA:
            raise ValueError(f'command 0x{self.command:02x} carries no wrench')
        return _WRENCH.unpack(self.payload)


def encode_frame(command: int, payload: bytes = b'') -> bytes:
    """One wire frame of ``command`` with ``payload`` (any bytes, up to 255)."""
    if not 0 <= command <= 0xFF or len(payload) > 0xFF:
        raise ValueError('command is one byte and a payload at most 255 bytes')
    body = bytes((DEVICE_ID, command, len(payload))) + payload
    return SYNC + body + bytes((crc8(body),))


def encode_wrench(wrench) -> bytes:
    """A DATA frame of (Fx, Fy, Fz, Mx, My, Mz) [N, N m], sensor axes, as float32.
    ``ValueError`` on a non-finite value or one beyond float32's range."""
    values = tuple(float(v) for v in wrench)
    if len(values) != 6:
        raise ValueError(f'a wrench has 6 components, got {len(values)}')
    for v in values:
        if not math.isfinite(v) or abs(v) > _FLOAT32_MAX:
            raise ValueError(f'wrench component {v!r} is not a finite float32')
    return encode_frame(CMD_DATA, _WRENCH.pack(*values))


def encode_command(command: int) -> bytes:
    """START, STOP or TARE (host -> sensor), no payload."""
    if command not in (CMD_START, CMD_STOP, CMD_TARE):
        raise ValueError(f'0x{command:02x} is not a host command')
    return encode_frame(command)


def encode_ack(command: int) -> bytes:
    """The sensor's ACK of ``command``."""
    return encode_frame(CMD_ACK, bytes((command,)))


def decode_frame(frame: bytes) -> Frame:
    """Decode one complete frame; ``ValueError`` if it is not an intact frame of ours."""
    if len(frame) < OVERHEAD or frame[:2] != SYNC:
        raise ValueError('not a frame: too short or no sync')
    if frame[2] != DEVICE_ID:
        raise ValueError(f'device id 0x{frame[2]:02x}, expected 0x{DEVICE_ID:02x}')
    cmd, n = frame[3], frame[4]
    if cmd not in PAYLOAD_LEN:
        raise ValueError(f'unknown command 0x{cmd:02x}')
    if n != PAYLOAD_LEN[cmd] or len(frame) != OVERHEAD + n:
        raise ValueError(f'bad length {n} for command 0x{cmd:02x}')
    if crc8(frame[2:HEADER_LEN + n]) != frame[HEADER_LEN + n]:
        raise ValueError('CRC mismatch')
    return Frame(cmd, bytes(frame[HEADER_LEN:HEADER_LEN + n]))


@dataclass
class ParserStats:
    """Counters of one :class:`FrameParser` (cumulative until :meth:`FrameParser.reset_stats`).

    bytes_in: bytes fed. frames: intact frames (any command). frame_bytes: their bytes.
    wrenches: DATA frames handed out. acks: ACK frames. commands: START/STOP/TARE frames (what the
    emulated sensor receives). crc_errors: complete candidates whose CRC failed. bad_device: a
    sync followed by another device id. unknown_command: a command byte we do not know.
    bad_length: a length byte that is not its command's. nonfinite: intact DATA frames with a NaN
    or inf component (dropped). resyncs: runs of skipped bytes. discarded_bytes: bytes skipped.
    """

    bytes_in: int = 0
    frames: int = 0
    frame_bytes: int = 0
    wrenches: int = 0
    acks: int = 0
    commands: int = 0
    crc_errors: int = 0
    bad_device: int = 0
    unknown_command: int = 0
    bad_length: int = 0
    nonfinite: int = 0
    resyncs: int = 0
    discarded_bytes: int = 0

    def as_dict(self) -> dict[str, int]:
        return dataclasses.asdict(self)

    @property
    def errors(self) -> int:
        """Rejected candidates and dropped frames, all kinds."""
        return (self.crc_errors + self.bad_device + self.unknown_command + self.bad_length
                + self.nonfinite)


class FrameParser(ResyncingParser):
    """Streaming decoder: :meth:`feed` any chunk of the byte stream, get the intact frames.

    Never raises on input bytes; the buffer stays below one frame plus the last chunk. The
    buffer and the sync hunt are :class:`rus_common.serial_link.ResyncingParser`'s.
    """

    sync = SYNC
    stats_type = ParserStats

    def reset(self) -> None:
        """Forget buffered bytes (a new connection; they are counted as discarded)."""
        self._skip(len(self._buf))
        self._skipping = False

    def feed(self, data: bytes) -> list[Frame]:
        """Append ``data`` and return every intact frame now complete, in order (DATA frames
        with a non-finite value left out)."""
        st = self.stats
        st.bytes_in += len(data)
        buf = self._buf
        buf += data
        out: list[Frame] = []
        while self._hunt():
            n_buf = len(buf)
            if n_buf > 2 and buf[2] != DEVICE_ID:
                st.bad_device += 1
                self._skip(1)
                continue
            if n_buf > 3 and buf[3] not in PAYLOAD_LEN:
                st.unknown_command += 1
                self._skip(1)
                continue
            if n_buf < HEADER_LEN:
                break
            cmd, n = buf[3], buf[4]
            if n != PAYLOAD_LEN[cmd]:
                st.bad_length += 1
                self._skip(1)
                continue
            end = HEADER_LEN + n
            if n_buf <= end:
                break
            if crc8(buf[2:end]) != buf[end]:
                st.crc_errors += 1
                self._skip(1)
                continue
            payload = bytes(buf[HEADER_LEN:end])
            self._took(end + 1)
            st.frames += 1
            st.frame_bytes += end + 1
            if cmd == CMD_DATA:
                if not all(map(math.isfinite, _WRENCH.unpack(payload))):
                    st.nonfinite += 1
                    continue
                st.wrenches += 1
            elif cmd == CMD_ACK:
                st.acks += 1
            else:
                st.commands += 1
            out.append(Frame(cmd, payload))
        return out
