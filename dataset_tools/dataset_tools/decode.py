"""Direct CDR decoders for the two Sonologger topics (no rclpy deserialization).

Reading a corpus is dominated by message decoding when it goes through rclpy: a generated
message class copies every field into Python objects, and an Image's 64 KiB ``data`` into a
``array.array``. The CDR layouts of ``sensor_msgs/msg/Imu`` and ``sensor_msgs/msg/Image`` are
fixed, so these decoders read the few fields the analysis needs with ``struct`` and
``numpy.frombuffer`` (a view, no copy). ``test_decode.py`` checks them against rclpy's
serializer, for both byte orders' encapsulation headers.

Layout (XCDR1, 4-byte encapsulation header; alignment counted from the end of that header):
``std_msgs/Header`` = int32 sec, uint32 nanosec, string frame_id (uint32 length incl. NUL +
bytes); then the message's own fields, each aligned to its size.
"""

from __future__ import annotations

import struct
from typing import NamedTuple

import numpy as np

_ENCAPS = 4


class DecodeError(ValueError):
    """A message's bytes do not hold the expected layout."""


class DecodedImu(NamedTuple):
    """One IMU message: stamp (integer ns), orientation quaternion (x, y, z, w: the fusion's
    R_ES), angular velocity (rad/s, sensor frame), linear acceleration (m/s^2, sensor frame)."""

    stamp_ns: int
    quat_xyzw: tuple[float, float, float, float]
    gyro: tuple[float, float, float]
    accel: tuple[float, float, float]


class ImageFrame(NamedTuple):
    """One Image message: stamp (integer ns), encoding and the pixels as a read-only
    ``(height, width)`` uint8 view of the message bytes (mono8) or ``None`` when the encoding
    or size does not fit mono8."""

    stamp_ns: int
    encoding: str
    height: int
    width: int
    pixels: np.ndarray | None


def _endian(data: bytes | memoryview) -> str:
    if len(data) < _ENCAPS:
        raise DecodeError('message shorter than its CDR encapsulation header')
    kind = data[1]
    if kind == 1:
        return '<'
    if kind == 0:
        return '>'
    raise DecodeError(f'unsupported CDR encapsulation 0x{data[0]:02x}{data[1]:02x}')


def _header(data: bytes | memoryview, e: str) -> tuple[int, int]:
    """(stamp_ns, position after frame_id, relative to the CDR origin)."""
    try:
        sec, nsec, n = struct.unpack_from(e + 'iII', data, _ENCAPS)
    except struct.error:
        raise DecodeError('message too short for a std_msgs/Header') from None
    pos = 12 + n
    if _ENCAPS + pos > len(data):
        raise DecodeError('frame_id runs past the message')
    return sec * 1_000_000_000 + nsec, pos


def _align(pos: int, n: int) -> int:
    return (pos + n - 1) // n * n


def decode_imu(data: bytes | memoryview) -> DecodedImu:
    """The fields of a CDR ``sensor_msgs/msg/Imu`` that the analysis uses."""
    e = _endian(data)
    stamp, pos = _header(data, e)
    pos = _align(pos, 8)
    try:
        q = struct.unpack_from(e + '4d', data, _ENCAPS + pos)
        w = struct.unpack_from(e + '3d', data, _ENCAPS + pos + 32 + 72)
        a = struct.unpack_from(e + '3d', data, _ENCAPS + pos + 32 + 72 + 24 + 72)
    except struct.error:
        raise DecodeError('message too short for sensor_msgs/msg/Imu') from None
    return DecodedImu(stamp, q, w, a)


def decode_image(data: bytes | memoryview) -> ImageFrame:
    """The header, size, encoding and (for mono8) the pixels of a CDR
    ``sensor_msgs/msg/Image``; the pixel array is a view of ``data``."""
    e = _endian(data)
    stamp, pos = _header(data, e)
    pos = _align(pos, 4)
    try:
        height, width, n = struct.unpack_from(e + 'III', data, _ENCAPS + pos)
        pos += 12
        encoding = bytes(data[_ENCAPS + pos:_ENCAPS + pos + n]).rstrip(b'\x00').decode()
        pos = _align(pos + n + 1, 4)                       # + is_bigendian (uint8)
        step, size = struct.unpack_from(e + 'II', data, _ENCAPS + pos)
    except (struct.error, UnicodeDecodeError):
        raise DecodeError('message too short for sensor_msgs/msg/Image') from None
    start = _ENCAPS + pos + 8
    if start + size > len(data):
        raise DecodeError('image data runs past the message')
    pixels = None
    if encoding == 'mono8' and step == width and size == height * width and height * width:
        pixels = np.frombuffer(data, np.uint8, size, start).reshape(height, width)
    return ImageFrame(stamp, encoding, height, width, pixels)


def _one_by_one(datas: list[bytes], idx: list[int], stamp: np.ndarray, vals: np.ndarray,
                ok: np.ndarray) -> None:
    for i in idx:
        try:
            s = decode_imu(datas[i])
        except DecodeError:
            continue
        stamp[i] = s.stamp_ns
        vals[i] = (*s.quat_xyzw, *s.gyro, *s.accel)
        ok[i] = True


def decode_imu_batch(datas: list[bytes]) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                  np.ndarray, np.ndarray]:
    """:func:`decode_imu` over many messages at once: (stamp_ns (N,) int64, quat_xyzw (N, 4),
    gyro (N, 3), accel (N, 3), ok (N,) bool). Messages of one length and byte order (a driver
    writes one frame_id) are decoded as a single (N, L) byte array; the rest one by one. A
    message that does not decode has ok False and NaN fields."""
    n = len(datas)
    stamp = np.zeros(n, np.int64)
    vals = np.full((n, 10), np.nan)
    ok = np.zeros(n, bool)
    groups: dict[tuple[int, bytes], list[int]] = {}
    for i, d in enumerate(datas):
        groups.setdefault((len(d), bytes(d[:2])), []).append(i)
    for (length, _), idx in groups.items():
        try:
            first = decode_imu(datas[idx[0]])
        except DecodeError:
            first = None
        if first is None or len(idx) < 8:
            _one_by_one(datas, idx, stamp, vals, ok)
            continue
        e = _endian(datas[idx[0]])
        _, pos = _header(datas[idx[0]], e)
        q0 = _ENCAPS + _align(pos, 8)
        arr = np.frombuffer(b''.join(datas[i] for i in idx), np.uint8).reshape(len(idx), length)
        # Every message of the group has the first one's frame_id length (same total length
        # and layout); check it, else fall back to one by one.
        n_fid = arr[:, 12:16].copy().view(e + 'u4')[:, 0]
        if not np.all(n_fid == n_fid[0]):
            _one_by_one(datas, idx, stamp, vals, ok)
            continue
        sec = arr[:, 4:8].copy().view(e + 'i4')[:, 0].astype(np.int64)
        nsec = arr[:, 8:12].copy().view(e + 'u4')[:, 0].astype(np.int64)
        f8 = e + 'f8'
        q = arr[:, q0:q0 + 32].copy().view(f8)
        w = arr[:, q0 + 104:q0 + 128].copy().view(f8)
        a = arr[:, q0 + 200:q0 + 224].copy().view(f8)
        ii = np.asarray(idx)
        stamp[ii] = sec * 1_000_000_000 + nsec
        vals[ii] = np.concatenate([q, w, a], axis=1)
        ok[ii] = True
    return stamp, vals[:, :4], vals[:, 4:7], vals[:, 7:], ok


# --- encoders (the synthetic corpus writer and the tests) -----------------------------------

def _header_bytes(stamp_ns: int, frame_id: str) -> bytes:
    fid = frame_id.encode() + b'\x00'
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return struct.pack('<iII', sec, nsec, len(fid)) + fid


def encode_imu(stamp_ns: int, quat_xyzw, gyro, accel, frame_id: str = 'sonologger_imu') -> bytes:
    """CDR (little-endian) ``sensor_msgs/msg/Imu`` with zero covariances."""
    head = _header_bytes(stamp_ns, frame_id)
    pad = b'\x00' * (_align(len(head), 8) - len(head))
    zeros9 = b'\x00' * 72
    return (b'\x00\x01\x00\x00' + head + pad + struct.pack('<4d', *quat_xyzw) + zeros9
            + struct.pack('<3d', *gyro) + zeros9 + struct.pack('<3d', *accel) + zeros9)


def encode_image(stamp_ns: int, pixels: np.ndarray, frame_id: str = 'us_probe') -> bytes:
    """CDR (little-endian) mono8 ``sensor_msgs/msg/Image`` of a 2-D uint8 array."""
    if pixels.dtype != np.uint8 or pixels.ndim != 2:
        raise ValueError('encode_image: pixels must be a 2-D uint8 array')
    h, w = pixels.shape
    head = _header_bytes(stamp_ns, frame_id)
    body = head + b'\x00' * (_align(len(head), 4) - len(head))
    enc = b'mono8\x00'
    body += struct.pack('<III', h, w, len(enc)) + enc + b'\x00'      # + is_bigendian
    body += b'\x00' * (_align(len(body), 4) - len(body))
    body += struct.pack('<II', w, h * w)
    return b'\x00\x01\x00\x00' + body + np.ascontiguousarray(pixels).tobytes()
