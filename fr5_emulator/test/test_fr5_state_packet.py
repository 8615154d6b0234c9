"""The 20004 state frame: size, struct layout, offsets, checksum, frame counter (reference §2)."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from fr5_emulator.state_packet import (
    FORMAT,
    FRAME_SIZE,
    FRAME_SIZES,
    OFFSETS,
    REFERENCE_FORMAT,
    StatePacker,
    StateSnapshot,
    checksum,
    decode_prefix,
    pack_frame,
    snapshot_values,
    unpack_frame,
)

# Offsets as printed in the reference's layout table (§2.2).
REFERENCE_OFFSETS = {
    'frame_cnt': 2, 'data_len': 3, 'program_state': 5, 'robot_state': 6, 'main_code': 7,
    'sub_code': 11, 'robot_mode': 15, 'jt_cur_pos': 16, 'tl_cur_pos': 64, 'flange_cur_pos': 112,
    'actual_qd': 160, 'actual_qdd': 208, 'target_TCP_CmpSpeed': 256, 'target_TCP_Speed': 272,
    'actual_TCP_CmpSpeed': 320, 'actual_TCP_Speed': 336, 'jt_cur_tor': 384, 'tool': 432,
    'user': 436, 'cl_dgt_output_h': 440, 'cl_analog_input': 446, 'tl_anglog_input': 450,
    'ft_sensor_raw_data': 452, 'ft_sensor_data': 500, 'ft_sensor_active': 548,
    'EmergencyStop': 549, 'motion_done': 550, 'gripper_motiondone': 554, 'mc_queue_len': 555,
    'collisionState': 559, 'trajectory_pnum': 560, 'safety_stop0_state': 564,
    'safety_stop1_state': 565, 'gripper_fault_id': 566, 'gripper_fault': 567,
    'gripper_active': 569, 'gripper_position': 571, 'gripper_speed': 572, 'gripper_current': 573,
    'gripper_temp': 574, 'gripper_voltage': 578, 'aux_servoId': 582, 'exaxis0_pos': 607,
    'extDIState': 723, 'extDOState': 739, 'extAIState': 755, 'extAOState': 763,
    'rbtEnableState': 771, 'jointDriverTorque': 775, 'jointDriverTemperature': 823,
    'robotTime_year': 871, 'softwareUpgradeState': 880, 'endLuaErrCode': 884,
    'cl_analog_output': 886, 'tl_analog_output': 890, 'gripperRotNum': 892,
    'gripperRotSpeed': 896, 'gripperRotTorque': 897, 'weldingBreakOffState': 898,
    'jt_tgt_tor': 900, 'smartToolState': 948, 'wideVoltageCtrlBoxTemp': 952,
    'wideVoltageCtrlBoxFanCurrent': 956, 'toolCoord': 958, 'wobjCoord': 1006,
    'extoolCoord': 1054, 'exAxisCoord': 1102, 'load': 1150, 'loadCog': 1158,
    'lastServoTarget': 1182, 'servoJCmdNum': 1230, 'check_sum': 1234,
}


def busy_snapshot(**kw) -> StateSnapshot:
    s = StateSnapshot(
        joints_deg=np.array([1.5, -90.25, 90.0, -90.0, -90.0, 12.0]),
        tcp_pose=np.array([-497.0, -102.0, 327.0, 180.0, 0.0, 90.0]),
        flange_pose=np.array([-497.0, -102.0, 477.0, 180.0, 0.0, 90.0]),
        ft_raw=np.array([0.1, 0.2, -3.0, 0.01, 0.02, 0.03]),
        ft_data=np.array([0.3, 0.2, 3.0, 0.0, 0.0, 0.0]),
        estop=1, motion_done=0, main_code=1, sub_code=22, robot_mode=1, enabled=1, tool_id=3,
        servo_cmd_count=77, last_servo_target=np.arange(6.0))
    for k, v in kw.items():
        setattr(s, k, v)
    return s


def test_format_matches_the_verified_reference_format():
    assert struct.calcsize(FORMAT) == FRAME_SIZE == 1236
    assert struct.calcsize(REFERENCE_FORMAT) == 1236
    n = len(struct.unpack(REFERENCE_FORMAT, bytes(1236)))
    assert len(struct.unpack(FORMAT, bytes(1236))) == n
    # Same element types in the same order.
    frame = pack_frame({}, 0)
    assert struct.unpack(FORMAT, frame) == struct.unpack(REFERENCE_FORMAT, frame)


@pytest.mark.parametrize('name', sorted(REFERENCE_OFFSETS))
def test_offsets_of_the_reference(name):
    assert OFFSETS[name] == REFERENCE_OFFSETS[name]


def test_header_length_and_checksum():
    frame = StatePacker().pack(busy_snapshot())
    assert len(frame) == 1236
    assert frame[:2] == b'\x5a\x5a'
    assert struct.unpack_from('<H', frame, 3)[0] == 1229
    assert struct.unpack_from('<H', frame, 1234)[0] == sum(frame[:1234]) % 65536


def test_checksum_wraps_mod_65536():
    rng = np.random.default_rng(0)  # a moving robot: full-mantissa doubles everywhere
    frame = StatePacker().pack(busy_snapshot(
        joints_deg=rng.uniform(-90, 90, 6), tcp_pose=rng.uniform(-500, 500, 6),
        flange_pose=rng.uniform(-500, 500, 6), joint_vel_deg_s=rng.uniform(-9, 9, 6),
        joint_acc_deg_s2=rng.uniform(-9, 9, 6), tcp_speed=rng.uniform(-9, 9, 6),
        target_tcp_speed=rng.uniform(-9, 9, 6), joint_torque_nm=rng.uniform(-9, 9, 6),
        ft_raw=rng.uniform(-9, 9, 6), ft_data=rng.uniform(-9, 9, 6)))
    assert sum(frame[:-2]) >= 65536  # a realistic frame overflows 16 bits
    assert checksum(frame[:-2]) == sum(frame[:-2]) - 65536 * (sum(frame[:-2]) // 65536)
    assert struct.unpack_from('<H', frame, 1234)[0] == checksum(frame[:-2])


def test_frame_cnt_increments_and_wraps():
    packer = StatePacker()
    counts = [packer.pack(StateSnapshot())[2] for _ in range(300)]
    assert counts[:3] == [0, 1, 2]
    assert counts[255] == 255 and counts[256] == 0
    assert all((b - a) % 256 == 1 for a, b in zip(counts, counts[1:], strict=False))


def test_fields_carry_the_snapshot():
    s = busy_snapshot()
    d = unpack_frame(pack_frame(snapshot_values(s), 9))
    assert d['jt_cur_pos'] == tuple(s.joints_deg)
    assert d['tl_cur_pos'] == tuple(s.tcp_pose)
    assert d['flange_cur_pos'] == tuple(s.flange_pose)
    assert d['ft_sensor_raw_data'] == tuple(s.ft_raw)
    assert d['ft_sensor_data'] == tuple(s.ft_data)
    assert (d['EmergencyStop'], d['motion_done'], d['rbtEnableState']) == (1, 0, 1)
    assert (d['main_code'], d['sub_code'], d['robot_mode'], d['tool']) == (1, 22, 1, 3)
    assert d['servoJCmdNum'] == 77 and d['lastServoTarget'] == tuple(range(6))
    assert d['frame_cnt'] == 9 and d['frame_head'] == 0x5A5A
    # Raw byte offsets, independently of the field table.
    frame = pack_frame({'jt_cur_pos': s.joints_deg, 'ft_sensor_data': s.ft_data}, 0)
    assert struct.unpack_from('<6d', frame, 16) == tuple(s.joints_deg)
    assert struct.unpack_from('<6d', frame, 500) == tuple(s.ft_data)


@pytest.mark.parametrize('size', sorted(FRAME_SIZES))
def test_older_frame_sizes_are_prefixes_plus_checksum(size):
    full = pack_frame({'jt_cur_pos': [1, 2, 3, 4, 5, 6], 'EmergencyStop': 1}, 5)
    frame = pack_frame({'jt_cur_pos': [1, 2, 3, 4, 5, 6], 'EmergencyStop': 1}, 5, size)
    assert len(frame) == size
    assert struct.unpack_from('<H', frame, 3)[0] == size - 7
    assert frame[2:3] == b'\x05' and frame[5:size - 2] == full[5:size - 2]
    assert struct.unpack_from('<H', frame, size - 2)[0] == sum(frame[:-2]) % 65536
    assert decode_prefix(frame)['jt_cur_pos'] == (1, 2, 3, 4, 5, 6)


def test_unknown_frame_size_is_refused():
    with pytest.raises(ValueError):
        StatePacker(frame_size=777)


@pytest.mark.parametrize(('name', 'value'), [('main_code', 2**31), ('program_state', 300),
                                             ('EmergencyStop', -1), ('servoJCmdNum', -2**40)])
def test_an_integer_outside_its_field_is_a_value_error_naming_it(name, value):
    # struct.error before (found by benchmarks/fuzz.py --target fr5_state_emulator)
    with pytest.raises(ValueError, match=name):
        pack_frame({name: value}, 0)
