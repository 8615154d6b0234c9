"""FR5 controller wire protocol: constants and the port-20004 real-time state frame codec.

Pure: no sockets, no threads, no ROS. Written from the public protocol notes
(``shared/reference/fr5_protocol.md`` §1.4 and §2), not from any emulator.

A state frame is little-endian and packed::

    0  u16 header 0x5A5A        2  u8 frame_cnt (wraps)     3  u16 data_len = total - 7
    5  payload (program_state ...)                          total-2  u16 checksum

``checksum`` is the sum of every preceding byte, header included, modulo 65536. The first 582
bytes are the same in every firmware layout since 2024 and hold everything the bridge decodes;
``rbtEnableState`` (offset 771) and ``servoJCmdNum`` (offset 1230, the controller's servo command
counter, which only a controller restart resets) are read only when the frame is long enough.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

RPC_PORT = 20003
STATE_PORT = 20004
DEFAULT_ARM_HOST = '192.168.58.2'
SIM_HOST = '127.0.0.1'

HEADER = 0x5A5A
HEADER_BYTES = b'\x5a\x5a'
FRAME_OVERHEAD_BYTES = 7            # header 2 + frame_cnt 1 + data_len 2 + checksum 2
COMMON_PREFIX_BYTES = 582           # identical in every layout (through gripper_voltage)
MIN_FRAME_BYTES = COMMON_PREFIX_BYTES + 2      # the prefix plus a checksum
FRAME_3_9_4_BYTES = 1236            # robot software 3.8.7 - 3.9.4, data_len 1229
# Larger than any known layout (the 3.9.5 local structs are 2073/2673 B and not wire formats);
# a data_len beyond this is a corrupted length field, not a newer firmware.
MAX_FRAME_BYTES = 4096
RBT_ENABLE_STATE_OFFSET = 771
SERVO_CMD_NUM_OFFSET = 1230

# Field offsets in the frame (bytes from the header), from the 3.8.7-3.9.4 layout.
_FIELDS: dict[str, tuple[int, str]] = {
    'frame_cnt': (2, 'B'),
    'program_state': (5, 'B'),
    'robot_state': (6, 'B'),
    'main_code': (7, 'i'),
    'sub_code': (11, 'i'),
    'robot_mode': (15, 'B'),
    'joints_deg': (16, '6d'),
    'tcp_pose': (64, '6d'),
    'flange_pose': (112, '6d'),
    'joint_vel_deg_s': (160, '6d'),
    'joint_torque_nm': (384, '6d'),
    'tool_id': (432, 'i'),
    'ft_raw': (452, '6d'),
    'ft': (500, '6d'),
    'ft_active': (548, 'B'),
    'estop': (549, 'B'),
    'motion_done': (550, 'i'),
    'collision': (559, 'B'),
    'safety_stop0': (564, 'B'),
    'safety_stop1': (565, 'B'),
}
_STRUCTS = {name: (off, struct.Struct('<' + fmt)) for name, (off, fmt) in _FIELDS.items()}
_U16 = struct.Struct('<H')
_I32 = struct.Struct('<i')
_VECTOR_FIELDS = ('joints_deg', 'tcp_pose', 'flange_pose', 'joint_vel_deg_s',
                  'joint_torque_nm', 'ft_raw', 'ft')

Vec6 = tuple[float, float, float, float, float, float]
_ZERO6: Vec6 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RobotState:
    """One decoded state frame. Units: deg, mm, deg/s, N, N m (controller units).

    ``tcp_pose`` / ``flange_pose``: x, y, z [mm], rx, ry, rz [deg] in the base frame, with
    R = Rz(rz) Ry(ry) Rx(rx). ``ft``: ``ft_sensor_data`` in the frame chosen by FT_SetRCS
    (the bridge selects the tool frame), after the controller's tare; ``ft_raw``: the sensor's
    own, uncompensated reading. ``enable_state`` is ``None`` for frames shorter than 775 bytes,
    ``servo_cmd_count`` (servoJCmdNum) for frames shorter than 1236 bytes.
    """

    frame_cnt: int = 0
    frame_bytes: int = FRAME_3_9_4_BYTES
    program_state: int = 1
    robot_state: int = 1
    main_code: int = 0
    sub_code: int = 0
    robot_mode: int = 0
    joints_deg: Vec6 = _ZERO6
    tcp_pose: Vec6 = _ZERO6
    flange_pose: Vec6 = _ZERO6
    joint_vel_deg_s: Vec6 = _ZERO6
    joint_torque_nm: Vec6 = _ZERO6
    tool_id: int = 0
    ft_raw: Vec6 = _ZERO6
    ft: Vec6 = _ZERO6
    ft_active: bool = False
    estop: bool = False
    motion_done: bool = True
    collision: bool = False
    safety_stop0: bool = False
    safety_stop1: bool = False
    enable_state: int | None = None
    servo_cmd_count: int | None = None

    @property
    def faulted(self) -> bool:
        return self.main_code != 0

    @property
    def safety_stop(self) -> bool:
        return self.safety_stop0 or self.safety_stop1


def checksum(data: bytes | bytearray | memoryview) -> int:
    """Sum of the bytes modulo 65536 (the frame's trailing u16)."""
    return sum(data) & 0xFFFF


def decode_frame(frame: bytes | bytearray | memoryview) -> RobotState:
    """Decode one complete, already validated frame (header through checksum)."""
    values: dict = {'frame_bytes': len(frame)}
    for name, (off, st) in _STRUCTS.items():
        v = st.unpack_from(frame, off)
        values[name] = v if len(v) > 1 else v[0]
    for name in ('ft_active', 'estop', 'motion_done', 'collision', 'safety_stop0',
                 'safety_stop1'):
        values[name] = bool(values[name])
    if len(frame) >= RBT_ENABLE_STATE_OFFSET + 4 + 2:
        values['enable_state'] = _I32.unpack_from(frame, RBT_ENABLE_STATE_OFFSET)[0]
    if len(frame) >= SERVO_CMD_NUM_OFFSET + 4 + 2:
        values['servo_cmd_count'] = _I32.unpack_from(frame, SERVO_CMD_NUM_OFFSET)[0]
    return RobotState(**values)


def encode_frame(state: RobotState, frame_bytes: int | None = None) -> bytes:
    """A valid frame carrying ``state`` (zeros elsewhere). For tests and tools."""
    size = state.frame_bytes if frame_bytes is None else frame_bytes
    if not MIN_FRAME_BYTES <= size <= MAX_FRAME_BYTES:
        raise ValueError(f'frame size {size} outside {MIN_FRAME_BYTES}..{MAX_FRAME_BYTES}')
    buf = bytearray(size)
    _U16.pack_into(buf, 0, HEADER)
    _U16.pack_into(buf, 3, size - FRAME_OVERHEAD_BYTES)
    for name, (off, st) in _STRUCTS.items():
        v = getattr(state, name)
        if name == 'frame_cnt':
            v &= 0xFF
        if isinstance(v, tuple):
            st.pack_into(buf, off, *v)
        else:
            st.pack_into(buf, off, int(v))
    if state.enable_state is not None and size >= RBT_ENABLE_STATE_OFFSET + 6:
        _I32.pack_into(buf, RBT_ENABLE_STATE_OFFSET, state.enable_state)
    if state.servo_cmd_count is not None and size >= SERVO_CMD_NUM_OFFSET + 6:
        _I32.pack_into(buf, SERVO_CMD_NUM_OFFSET, state.servo_cmd_count)
    _U16.pack_into(buf, size - 2, checksum(buf[:size - 2]))
    return bytes(buf)


@dataclass
class ParserCounters:
    """Why bytes were thrown away. A frame never counts twice."""

    frames: int = 0               # valid frames decoded
    checksum: int = 0             # header and length plausible, checksum wrong
    length: int = 0               # data_len outside MIN..MAX
    nonfinite: int = 0            # checksum right but a pose/joint/FT value is NaN or inf
    resync_bytes: int = 0         # bytes skipped while looking for a header
    by_size: dict[int, int] = field(default_factory=dict)   # valid frames per frame size

    @property
    def bad_frames(self) -> int:
        return self.checksum + self.length + self.nonfinite


class StateFrameParser:
    """Incremental parser for the 20004 byte stream: ``feed(bytes)`` returns :class:`RobotState`.

    It scans for the 0x5A5A header, so it resynchronises after garbage, a truncated frame or a
    connection that starts mid-frame. A candidate whose length field is implausible or whose
    checksum fails is dropped and counted, and the scan restarts one byte after its header, so a
    real frame hidden inside the rejected bytes is still found. Bad frames never yield a state.
    """

    def __init__(self, min_frame_bytes: int = MIN_FRAME_BYTES,
                 max_frame_bytes: int = MAX_FRAME_BYTES) -> None:
        if not MIN_FRAME_BYTES <= min_frame_bytes <= max_frame_bytes:
            raise ValueError('need MIN_FRAME_BYTES <= min_frame_bytes <= max_frame_bytes')
        self.min_frame_bytes = min_frame_bytes
        self.max_frame_bytes = max_frame_bytes
        self.counters = ParserCounters()
        self._buf = bytearray()

    def reset(self) -> None:
        """Forget buffered bytes (a new connection); counters are kept."""
        self._buf.clear()

    @property
    def buffered(self) -> int:
        return len(self._buf)

    def feed(self, data: bytes | bytearray | memoryview) -> list[RobotState]:
        """Append ``data``; return every complete valid frame now in the buffer, in order."""
        out: list[RobotState] = []
        buf = self._buf
        buf += data
        c = self.counters
        pos = 0
        while True:
            start = buf.find(HEADER_BYTES, pos)
            if start < 0:
                # Keep a trailing 0x5A: it may be the first half of the next header.
                keep = 1 if buf and buf[-1] == 0x5A else 0
                c.resync_bytes += len(buf) - pos - keep
                pos = len(buf) - keep
                break
            c.resync_bytes += start - pos
            pos = start
            if len(buf) - start < 5:
                break
            total = _U16.unpack_from(buf, start + 3)[0] + FRAME_OVERHEAD_BYTES
            if not self.min_frame_bytes <= total <= self.max_frame_bytes:
                c.length += 1
                c.resync_bytes += 1
                pos = start + 1
                continue
            if len(buf) - start < total:
                break
            frame = memoryview(buf)[start:start + total]
            try:
                ok = checksum(frame[:-2]) == _U16.unpack_from(frame, total - 2)[0]
                state = decode_frame(frame) if ok else None
            finally:
                frame.release()
            if state is None:
                c.checksum += 1
                c.resync_bytes += 1
                pos = start + 1
                continue
            if not all(math.isfinite(x) for name in _VECTOR_FIELDS
                       for x in getattr(state, name)):
                c.nonfinite += 1
                pos = start + total
                continue
            c.frames += 1
            c.by_size[total] = c.by_size.get(total, 0) + 1
            pos = start + total
            out.append(state)
        del buf[:pos]
        return out
