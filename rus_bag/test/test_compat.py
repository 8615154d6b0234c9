"""Other readers open these bags: rosbags (the rosbag2 directory, a type store built from the
stored definitions and checked against the recorded type hashes) and the mcap library with its
ROS 2 decoder (what Foxglove does with ros2msg schemas)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader as Rosbag2Reader

from rus_bag.msgdefs import DELIMITER, definition
from rus_bag.writer import BagWriter, msgtype_of
from rus_common import qos

T0 = 1_700_000_000_000_000_000


def matches(ours, theirs) -> bool:
    """An rclpy message equals another reader's decoded object, field by field."""
    if hasattr(ours, 'get_fields_and_field_types'):
        return all(matches(getattr(ours, f), getattr(theirs, f))
                   for f in ours.get_fields_and_field_types())
    if isinstance(ours, float):
        return (math.isnan(ours) and math.isnan(theirs)) or ours == theirs
    if isinstance(ours, (str, int, bool)):
        return ours == theirs
    ours = list(ours)
    theirs = list(theirs.tolist() if isinstance(theirs, np.ndarray) else theirs)
    return len(ours) == len(theirs) and all(matches(a, b) for a, b in zip(ours, theirs,
                                                                           strict=True))


def write(bag: Path, samples) -> None:
    with BagWriter(bag, chunk_duration_ns=3000) as w:
        w.add_topic('safety/state', 'rus_interfaces/msg/SafetyState',
                    offered_qos=[qos.latched_state()])
        w.add_topic('sonologger/imu', 'sensor_msgs/msg/Imu', offered_qos=[qos.sensor()])
        for k, (topic, msg) in enumerate(samples):
            w.write(topic, msg, T0 + k * 1000)


def test_rosbags_opens_the_directory_and_deserializes_every_type(tmp_path, samples) -> None:
    bag = tmp_path / 'session'
    write(bag, samples)
    with AnyReader([bag]) as reader:         # also checks RIHS01 hashes of the stored schemas
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype))
               for c, t, raw in reader.messages()]
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert len(got) == len(samples)
    for (topic, t, theirs), (k, (_, msg)) in zip(got, enumerate(samples), strict=True):
        assert t == T0 + k * 1000
        assert matches(msg, theirs), (topic, msg, theirs)
    assert counts['/safety/state'] == 2 and counts['/us/image_raw'] == 1

    with Rosbag2Reader(bag) as reader:
        assert reader.message_count == len(samples)
        assert reader.duration == (len(samples) - 1) * 1000 + 1
        conns = {c.topic: c for c in reader.connections}
        latched = conns['/safety/state'].ext.offered_qos_profiles
        sensor = conns['/sonologger/imu'].ext.offered_qos_profiles
        assert latched[0].durability == QosDurability.TRANSIENT_LOCAL
        assert latched[0].reliability == QosReliability.RELIABLE
        assert sensor[0].reliability == QosReliability.BEST_EFFORT
        assert all(c.msgdef.data for c in reader.connections)


def test_mcap_reader_and_ros2_decoder_read_every_type(tmp_path, samples) -> None:
    bag = tmp_path / 'session'
    write(bag, samples)
    path = bag / 'session_0.mcap'
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count == len(samples)
        assert len(summary.chunk_indexes) > 1
        schemas = {s.name: s for s in summary.schemas.values()}
        assert all(s.encoding == 'ros2msg' for s in schemas.values())
        decoded = list(reader.iter_decoded_messages(log_time_order=True))
    assert len(decoded) == len(samples)
    for (_schema, channel, message, obj), (topic, msg) in zip(decoded, samples, strict=True):
        assert channel.topic == (topic if topic.startswith('/') else '/' + topic)
        assert channel.message_encoding == 'cdr'
        assert message.log_time == message.publish_time
        assert matches(msg, obj), (topic, obj)
    # Streaming readers (no seeking, no summary) see the same.
    with open(path, 'rb') as f:
        streamed = list(NonSeekingReader(f, decoder_factories=[DecoderFactory()])
                        .iter_decoded_messages())
    assert [m.log_time for _, _, m, _ in streamed] == [m.log_time for _, _, m, _ in decoded]
    metadata = {name: rec for name, rec in
                ((r.name, r) for r in make_reader(open(path, 'rb')).iter_metadata())}
    assert 'rosbag2' in metadata


def test_schema_text_is_rosbag2s_ros2msg_encoding(samples) -> None:
    text = definition('geometry_msgs/msg/PoseStamped')
    sections = text.split(DELIMITER + '\n')
    assert not sections[0].startswith('MSG:') and 'Pose pose' in sections[0]
    names = [s.splitlines()[0] for s in sections[1:]]
    assert names == ['MSG: std_msgs/msg/Header', 'MSG: builtin_interfaces/msg/Time',
                     'MSG: geometry_msgs/msg/Pose', 'MSG: geometry_msgs/msg/Point',
                     'MSG: geometry_msgs/msg/Quaternion']
    for _topic, msg in samples:
        assert definition(msgtype_of(msg)).count('MSG: ') == len(set(
            line for line in definition(msgtype_of(msg)).splitlines()
            if line.startswith('MSG: ')))


def test_stored_qos_round_trips_through_channel_metadata(tmp_path) -> None:
    from rus_bag.qos_meta import load_profiles, playback_qos, recording_qos
    from rus_bag.reader import BagReader
    with BagWriter(tmp_path / 'q') as w:
        w.add_topic('safety/state', 'rus_interfaces/msg/SafetyState',
                    offered_qos=[qos.latched_state()])
        w.add_topic('dimc/cmd_twist', 'geometry_msgs/msg/TwistStamped',
                    offered_qos=[qos.command(qos.DIMC_CMD_PERIOD_S)])
        w.add_topic('us/image_raw', 'sensor_msgs/msg/Image', offered_qos=[qos.sensor()])
    meta = BagReader(tmp_path / 'q').channel_metadata
    latched = load_profiles(meta['/safety/state']['offered_qos_profiles'])
    command = load_profiles(meta['/dimc/cmd_twist']['offered_qos_profiles'])
    sensor = load_profiles(meta['/us/image_raw']['offered_qos_profiles'])
    assert latched[0].durability == DurabilityPolicy.TRANSIENT_LOCAL and latched[0].depth == 1
    assert command[0].deadline.nanoseconds == 200_000_000
    assert sensor[0].reliability == ReliabilityPolicy.BEST_EFFORT
    # Recording follows the publishers; playback is reliable, latched where they were, and
    # offers the recorded deadline (a deadline-requesting subscriber needs one).
    assert recording_qos(sensor).reliability == ReliabilityPolicy.BEST_EFFORT
    assert recording_qos(latched).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert recording_qos([*latched, *sensor]).durability == DurabilityPolicy.VOLATILE
    assert playback_qos(sensor).reliability == ReliabilityPolicy.RELIABLE
    assert playback_qos(latched).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert playback_qos([], latched=True).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert playback_qos(command).deadline.nanoseconds == 200_000_000
    assert playback_qos([]).durability == DurabilityPolicy.VOLATILE
    assert load_profiles('not: [valid') == [] and load_profiles('') == []
