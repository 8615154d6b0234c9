"""Zeroed CDR padding: the bytes equal an independent encoder's (mcap_ros2's, which writes zero
padding by construction), the message decodes the same, and a reproducible BagWriter writes
byte-identical files for equal messages (rclpy leaves the padding as the buffer held it)."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from mcap_ros2._dynamic import generate_dynamic, serialize_dynamic
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Image, JointState

from rus_bag import BagWriter
from rus_bag.cdr import zero_padding
from rus_bag.errors import BagError
from rus_bag.msgdefs import definition
from rus_bag.writer import msgtype_of
from rus_interfaces.msg import DimcState, ForceState, ImageFeatures, SafetyState, SimTruth


def messages() -> list:
    out = []
    d = DimcState(axis='theta_y', reason='Find: widened', hold_reason='dead_band')
    d.header.frame_id = 'probe'
    d.best_coords = [1.0, 2.0, 3.0, 4.0, 5.0]
    out.append(d)
    for cls in (ForceState, SafetyState, ImageFeatures, SimTruth, WrenchStamped, PoseStamped,
                TwistStamped):
        for frame in ('probe', 'a', 'fr5_base', ''):       # every residue of the string's end
            m = cls()
            m.header.stamp.sec, m.header.stamp.nanosec = 12, 345
            m.header.frame_id = frame
            if cls is SafetyState:
                m.reason = 'force_retreat'
            if cls is ImageFeatures:
                m.gate_reason = 'no_coupling'
            out.append(m)
    j = JointState(name=['a', 'bb', 'ccc'], position=[1.0, 2.0], effort=[3.0])
    j.header.frame_id = 'x'
    out.append(j)
    out.append(Image(height=2, width=3, encoding='mono8', step=3, data=bytes(range(6))))
    return out


@pytest.mark.parametrize('msg', messages(), ids=lambda m: f'{type(m).__name__}')
def test_padding_is_zero_as_an_independent_encoder_writes_it(msg):
    name = msgtype_of(msg)
    encode = serialize_dynamic(name, definition(name))[name]
    decode = generate_dynamic(name, definition(name))[name]
    raw = serialize_message(msg)
    out = zero_padding(raw, type(msg))
    reference = encode(decode(raw))
    assert len(out) == len(raw)
    assert out[:len(reference)] == reference          # rclpy may add trailing bytes: zeroed
    assert not any(out[len(reference):])
    assert deserialize_message(out, type(msg)) == msg


def test_short_data_is_an_error():
    raw = serialize_message(ForceState())
    with pytest.raises(BagError, match='ForceState needs'):
        zero_padding(raw[:12], ForceState)
    with pytest.raises(BagError, match='encapsulation'):
        zero_padding(b'\x00', ForceState)


def test_a_reproducible_writer_writes_byte_identical_bags(tmp_path):
    def write(where):
        where.mkdir()
        with BagWriter(where / 'episode', reproducible=True, metadata={'seed': 3}) as w:
            for k, msg in enumerate(messages() * 20):
                w.write('t/' + type(msg).__name__, msg, 1_000_000 * k)
        return (where / 'episode' / 'episode_0.mcap').read_bytes()
    assert write(tmp_path / 'a') == write(tmp_path / 'b')


def test_equal_lengths_with_different_strings_keep_their_own_layout():
    # 'probe' and 'fr5_base' both serialize a WrenchStamped to the same length (the string's
    # end pads to the same 8-byte boundary): the cached layout must not be shared between them.
    out = []
    for frame in ('probe', 'fr5_base', 'probe', 'fr5_base'):
        m = WrenchStamped()
        m.header.frame_id = frame
        m.wrench.force.x = 1.5
        raw = serialize_message(m)
        out.append(len(raw))
        assert deserialize_message(zero_padding(raw, WrenchStamped), WrenchStamped) == m
    assert len(set(out)) == 1
