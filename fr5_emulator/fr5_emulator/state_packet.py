"""The real-time state frame the controller pushes on port 20004 (reference §1.4, §2).

Emulates ``ROBOT_STATE_PKG`` of robot software 3.8.7-3.9.4: 1236 bytes, packed little-endian,
header 0x5A5A, ``frame_cnt`` u8 (+1 mod 256 per frame), ``data_len`` = size - 7, and
``check_sum`` = sum of every preceding byte mod 65536. Older layouts whose size the reference
lists are exact prefixes of this one followed by the checksum (verified by offset arithmetic:
888 ends at endLuaErrCode, 902 at weldingBreakOffState, 954 at smartToolState, 960 at
wideVoltageCtrlBoxFanCurrent, 1184 at loadCog), so ``StatePacker(frame_size=...)`` can emit them.
The 582/777/900-byte variants are not offered (their tail/checksum layout is not in the
reference).

Fields the emulator has no value for (digital I/O, grippers, external axes, drive temperatures,
...) are zero. ``robotTime`` is zero too (the controller's wall clock is not emulated).
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

HEADER = 0x5A5A
FRAME_SIZE = 1236
# The verified struct format of the reference (§2.2), calcsize == 1236.
REFERENCE_FORMAT = (
    '<HBHBBiiB6d6d6d6d6d2d6d2d6d6dii6B2HH6d6dBBiBiBiBBBHHBbbiiBiidffddi9Bddi9Bddi9Bddi9B8H8H4H4Hi'
    '6d6dHBBBBBHiH2HHfBBBB6difH6d6d6d6dd3d6diH')


def _ext_axis(k: int) -> list[tuple[str, str]]:
    return [(f'exaxis{k}_pos', 'd'), (f'exaxis{k}_vel', 'd'), (f'exaxis{k}_errorCode', 'i'),
            (f'exaxis{k}_flags', '9B')]  # ready, inPos, alarm, flerr, nlimit, pLimit, ...


# (name, struct code) in wire order; names as in the SDK struct where it has one.
FIELDS: tuple[tuple[str, str], ...] = (
    ('frame_head', 'H'), ('frame_cnt', 'B'), ('data_len', 'H'),
    ('program_state', 'B'), ('robot_state', 'B'), ('main_code', 'i'), ('sub_code', 'i'),
    ('robot_mode', 'B'),
    ('jt_cur_pos', '6d'), ('tl_cur_pos', '6d'), ('flange_cur_pos', '6d'),
    ('actual_qd', '6d'), ('actual_qdd', '6d'),
    ('target_TCP_CmpSpeed', '2d'), ('target_TCP_Speed', '6d'),
    ('actual_TCP_CmpSpeed', '2d'), ('actual_TCP_Speed', '6d'),
    ('jt_cur_tor', '6d'), ('tool', 'i'), ('user', 'i'),
    ('cl_dgt_output_h', 'B'), ('cl_dgt_output_l', 'B'), ('tl_dgt_output_l', 'B'),
    ('cl_dgt_input_h', 'B'), ('cl_dgt_input_l', 'B'), ('tl_dgt_input_l', 'B'),
    ('cl_analog_input', '2H'), ('tl_anglog_input', 'H'),
    ('ft_sensor_raw_data', '6d'), ('ft_sensor_data', '6d'),
    ('ft_sensor_active', 'B'), ('EmergencyStop', 'B'), ('motion_done', 'i'),
    ('gripper_motiondone', 'B'), ('mc_queue_len', 'i'), ('collisionState', 'B'),
    ('trajectory_pnum', 'i'), ('safety_stop0_state', 'B'), ('safety_stop1_state', 'B'),
    ('gripper_fault_id', 'B'), ('gripper_fault', 'H'), ('gripper_active', 'H'),
    ('gripper_position', 'B'), ('gripper_speed', 'b'), ('gripper_current', 'b'),
    ('gripper_temp', 'i'), ('gripper_voltage', 'i'),
    ('aux_servoId', 'B'), ('aux_errCode', 'i'), ('aux_servoState', 'i'), ('aux_servoPos', 'd'),
    ('aux_servoVel', 'f'), ('aux_servoTorque', 'f'),
    *_ext_axis(0), *_ext_axis(1), *_ext_axis(2), *_ext_axis(3),
    ('extDIState', '8H'), ('extDOState', '8H'), ('extAIState', '4H'), ('extAOState', '4H'),
    ('rbtEnableState', 'i'), ('jointDriverTorque', '6d'), ('jointDriverTemperature', '6d'),
    ('robotTime_year', 'H'), ('robotTime_mouth', 'B'), ('robotTime_day', 'B'),
    ('robotTime_hour', 'B'), ('robotTime_minute', 'B'), ('robotTime_second', 'B'),
    ('robotTime_millisecond', 'H'),
    ('softwareUpgradeState', 'i'), ('endLuaErrCode', 'H'), ('cl_analog_output', '2H'),
    ('tl_analog_output', 'H'), ('gripperRotNum', 'f'), ('gripperRotSpeed', 'B'),
    ('gripperRotTorque', 'B'), ('weldingBreakOffState', '2B'), ('jt_tgt_tor', '6d'),
    ('smartToolState', 'i'), ('wideVoltageCtrlBoxTemp', 'f'),
    ('wideVoltageCtrlBoxFanCurrent', 'H'),
    ('toolCoord', '6d'), ('wobjCoord', '6d'), ('extoolCoord', '6d'), ('exAxisCoord', '6d'),
    ('load', 'd'), ('loadCog', '3d'), ('lastServoTarget', '6d'), ('servoJCmdNum', 'i'),
    ('check_sum', 'H'),
)

FORMAT = '<' + ''.join(code for _, code in FIELDS)


def _count(code: str) -> int:
    return int(code[:-1]) if len(code) > 1 else 1


def _offsets() -> dict[str, int]:
    out, pos = {}, 0
    for name, code in FIELDS:
        out[name] = pos
        pos += struct.calcsize('<' + code)
    return out


# Byte offset of every field in the 1236-byte frame.
OFFSETS: Mapping[str, int] = _offsets()

# Frame sizes the packer can emit: size -> last payload field before the checksum.
FRAME_SIZES: Mapping[int, str] = {
    888: 'endLuaErrCode',
    902: 'weldingBreakOffState',
    954: 'smartToolState',
    960: 'wideVoltageCtrlBoxFanCurrent',
    1184: 'loadCog',
    1236: 'servoJCmdNum',
}


def checksum(data: bytes) -> int:
    """Sum of all bytes mod 65536 (the u16 ``check_sum`` field)."""
    return sum(data) & 0xFFFF


@dataclass
class StateSnapshot:
    """What the controller knows at one instant; every field the packet fills from real data.

    Angles deg, positions mm, speeds deg/s and mm/s, torques N m, forces N.
    """

    joints_deg: np.ndarray = field(default_factory=lambda: np.zeros(6))
    tcp_pose: np.ndarray = field(default_factory=lambda: np.zeros(6))  # active tool, base frame
    flange_pose: np.ndarray = field(default_factory=lambda: np.zeros(6))
    joint_vel_deg_s: np.ndarray = field(default_factory=lambda: np.zeros(6))
    joint_acc_deg_s2: np.ndarray = field(default_factory=lambda: np.zeros(6))
    tcp_speed: np.ndarray = field(default_factory=lambda: np.zeros(6))  # mm/s, deg/s
    target_tcp_speed: np.ndarray = field(default_factory=lambda: np.zeros(6))
    joint_torque_nm: np.ndarray = field(default_factory=lambda: np.zeros(6))
    ft_raw: np.ndarray = field(default_factory=lambda: np.zeros(6))
    ft_data: np.ndarray = field(default_factory=lambda: np.zeros(6))
    ft_active: int = 0
    estop: int = 0
    motion_done: int = 1
    main_code: int = 0
    sub_code: int = 0
    robot_mode: int = 0  # 0 automatic, 1 manual
    program_state: int = 1  # 1 stop
    robot_state: int = 1  # 1 stop, 2 run
    enabled: int = 0
    tool_id: int = 0
    user_id: int = 0
    tool_coord: np.ndarray = field(default_factory=lambda: np.zeros(6))  # active tool, mm/deg
    last_servo_target: np.ndarray = field(default_factory=lambda: np.zeros(6))
    servo_cmd_count: int = 0
    t_ns: int = 0


def _composite(v: np.ndarray) -> list[float]:
    return [float(np.linalg.norm(v[:3])), float(np.linalg.norm(v[3:]))]


def snapshot_values(s: StateSnapshot) -> dict[str, object]:
    """The packet fields the snapshot fills (everything else is zero)."""
    return {
        'program_state': s.program_state, 'robot_state': s.robot_state,
        'main_code': s.main_code, 'sub_code': s.sub_code, 'robot_mode': s.robot_mode,
        'jt_cur_pos': s.joints_deg, 'tl_cur_pos': s.tcp_pose, 'flange_cur_pos': s.flange_pose,
        'actual_qd': s.joint_vel_deg_s, 'actual_qdd': s.joint_acc_deg_s2,
        'target_TCP_CmpSpeed': _composite(np.asarray(s.target_tcp_speed)),
        'target_TCP_Speed': s.target_tcp_speed,
        'actual_TCP_CmpSpeed': _composite(np.asarray(s.tcp_speed)),
        'actual_TCP_Speed': s.tcp_speed,
        'jt_cur_tor': s.joint_torque_nm, 'tool': s.tool_id, 'user': s.user_id,
        'ft_sensor_raw_data': s.ft_raw, 'ft_sensor_data': s.ft_data,
        'ft_sensor_active': s.ft_active, 'EmergencyStop': s.estop,
        'motion_done': s.motion_done, 'rbtEnableState': s.enabled,
        'jointDriverTorque': s.joint_torque_nm, 'toolCoord': s.tool_coord,
        'lastServoTarget': s.last_servo_target, 'servoJCmdNum': s.servo_cmd_count,
    }


_STRUCTS: Mapping[str, tuple[int, struct.Struct, int]] = {
    name: (OFFSETS[name], struct.Struct('<' + code), _count(code)) for name, code in FIELDS
}


def pack_frame(values: Mapping[str, object], frame_cnt: int,
               frame_size: int = FRAME_SIZE) -> bytes:
    """One frame of ``frame_size`` bytes from field values (missing fields are zero).

    ``ValueError`` for a frame size the reference does not list, a vector of the wrong length or
    an integer outside its field's range (a u8 field given 300)."""
    if frame_size not in FRAME_SIZES:
        raise ValueError(f'frame_size {frame_size} not one of {sorted(FRAME_SIZES)}')
    end = frame_size - 2
    buf = bytearray(end)
    struct.pack_into('<HBH', buf, 0, HEADER, frame_cnt & 0xFF, frame_size - 7)
    for name, v in values.items():
        off, st, n = _STRUCTS[name]
        if off + st.size > end:
            continue  # not in this (older) layout
        try:
            if n == 1:
                st.pack_into(buf, off, v if st.format[-1] in 'df' else int(v))  # type: ignore
            else:
                seq = np.asarray(v, dtype=float).reshape(-1).tolist()
                if len(seq) != n:
                    raise ValueError(f'field {name} needs {n} values, got {len(seq)}')
                st.pack_into(buf, off, *(seq if st.format[-1] in 'df' else map(int, seq)))
        except struct.error as exc:        # an integer outside its field's range
            raise ValueError(f'field {name}: {exc}') from None
    return bytes(buf) + struct.pack('<H', checksum(buf))


def unpack_frame(buf: bytes) -> dict[str, object]:
    """Decode one full 1236-byte frame into a field dict (arrays as tuples); checks nothing."""
    vals = struct.unpack(FORMAT, buf[:FRAME_SIZE])
    out: dict[str, object] = {}
    i = 0
    for name, code in FIELDS:
        n = _count(code)
        out[name] = vals[i] if n == 1 else tuple(vals[i:i + n])
        i += n
    return out


class StatePacker:
    """Packs snapshots into frames, incrementing ``frame_cnt`` mod 256 on every frame."""

    def __init__(self, frame_size: int = FRAME_SIZE) -> None:
        if frame_size not in FRAME_SIZES:
            raise ValueError(f'frame_size {frame_size} not one of {sorted(FRAME_SIZES)}')
        self.frame_size = frame_size
        self.frame_cnt = 0

    def pack(self, snapshot: StateSnapshot) -> bytes:
        frame = pack_frame(snapshot_values(snapshot), self.frame_cnt, self.frame_size)
        self.frame_cnt = (self.frame_cnt + 1) & 0xFF
        return frame


def decode_prefix(buf: Sequence[int] | bytes) -> dict[str, object]:
    """The bridge-relevant fields of any frame size (all live in the common 582-byte prefix)."""
    b = bytes(buf)
    g = OFFSETS
    return {
        'frame_cnt': b[g['frame_cnt']],
        'main_code': struct.unpack_from('<i', b, g['main_code'])[0],
        'sub_code': struct.unpack_from('<i', b, g['sub_code'])[0],
        'jt_cur_pos': struct.unpack_from('<6d', b, g['jt_cur_pos']),
        'tl_cur_pos': struct.unpack_from('<6d', b, g['tl_cur_pos']),
        'flange_cur_pos': struct.unpack_from('<6d', b, g['flange_cur_pos']),
        'ft_sensor_raw_data': struct.unpack_from('<6d', b, g['ft_sensor_raw_data']),
        'ft_sensor_data': struct.unpack_from('<6d', b, g['ft_sensor_data']),
        'EmergencyStop': b[g['EmergencyStop']],
        'motion_done': struct.unpack_from('<i', b, g['motion_done'])[0],
    }
