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

from rus_bag.msgdefs import DELIMITER, PRIMITIVES, definition, dependencies, prefixes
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


def share_msg(pkg: str, name: str) -> str:
    """An installed .msg file's exact text (bytes decoded, no newline translation)."""
    for prefix in prefixes():
        path = prefix / 'share' / pkg / 'msg' / f'{name}.msg'
        if path.is_file():
            return path.read_bytes().decode('utf-8')
    raise AssertionError(f'{pkg}/msg/{name}.msg is not installed')


def test_schema_text_is_byte_for_byte_rosbag2s_ros2msg_encoding() -> None:
    # rosbag2 (rosbag2_cpp LocalMessageDefinitionSource): the .msg file as it is, then per
    # dependency, in sorted order and depth first: newline, 80 '=', 'MSG: ' + the field type as
    # the .msg writes it (pkg/Type, same-package types prefixed with the package), its .msg file.
    def section(name: str) -> str:
        pkg, typ = name.split('/')
        return f'\n{DELIMITER}\nMSG: {name}\n' + share_msg(pkg, typ)

    assert definition('geometry_msgs/msg/PoseStamped') == (
        share_msg('geometry_msgs', 'PoseStamped') + section('geometry_msgs/Pose')
        + section('geometry_msgs/Point') + section('geometry_msgs/Quaternion')
        + section('std_msgs/Header') + section('builtin_interfaces/Time'))
    assert definition('rus_interfaces/msg/SafetyState') == (
        share_msg('rus_interfaces', 'SafetyState') + section('std_msgs/Header')
        + section('builtin_interfaces/Time'))
    assert definition('std_msgs/String') == share_msg('std_msgs', 'String')   # no dependencies
    # A type two fields use is written once, where the sorted walk first meets it.
    accel = definition('geometry_msgs/msg/AccelStamped')
    assert [line for line in accel.splitlines() if line.startswith('MSG: ')] == [
        'MSG: geometry_msgs/Accel', 'MSG: geometry_msgs/Vector3', 'MSG: std_msgs/Header',
        'MSG: builtin_interfaces/Time']


def test_dependencies_are_named_as_the_fields_write_them() -> None:
    text = (
        '# comment std_msgs/Bad x\n'
        'uint8 LEVEL=3   # constants are primitive\n'
        'string<=8 short\n'
        'wstring wide\n'
        '  std_msgs/Header header\n'
        'Point[] points\n'
        'geometry_msgs/Vector3[<=4] few\n'
        'builtin_interfaces/Time[2] times\n'
        'Header old_style\n'
        '\n'
        'int32[] plain\n')
    assert dependencies(text, 'geometry_msgs') == [
        'builtin_interfaces/Time', 'geometry_msgs/Point', 'geometry_msgs/Vector3',
        'std_msgs/Header']
    # A bare Header is the package's own Header.msg where it has one, else std_msgs/Header.
    assert dependencies('Header h\n', 'std_msgs') == ['std_msgs/Header']
    assert dependencies('Header h\n', 'sensor_msgs') == ['std_msgs/Header']


def foxglove_names_resolve(text: str) -> list[str]:
    """The complex field types of a ros2msg text that Foxglove's parser (@foxglove/rosmsg
    fixupTypes) cannot find a section for: a name with a '/' must equal a 'MSG:' name exactly;
    a bare name is looked up in the section's package (in the first section: any 'MSG:' name
    ending in '/Name'). Primitives (constants too) and builtin_interfaces Time/Duration, which it
    maps to its own time types, need none."""
    sections = text.split('\n' + DELIMITER + '\n')
    names = [s.split('\n', 1)[0].removeprefix('MSG: ').strip() for s in sections[1:]]
    missing = []
    for k, body in enumerate(sections):
        namespace = names[k - 1].rsplit('/', 1)[0] if k else None
        for line in body.splitlines()[1 if k else 0:]:
            code = line.split('#', 1)[0].strip()
            if not code:
                continue
            typ = code.split()[0].split('[', 1)[0].split('<=', 1)[0]
            if typ in PRIMITIVES or typ in ('builtin_interfaces/Time',
                                            'builtin_interfaces/Duration'):
                continue
            if '/' in typ:
                found = typ in names
            elif typ == 'Header':
                found = 'std_msgs/Header' in names
            elif namespace is not None:
                found = f'{namespace}/{typ}' in names
            else:
                found = any(n.endswith('/' + typ) for n in names)
            if not found:
                missing.append(typ)
    return missing


def test_every_recorded_types_schema_resolves_as_foxglove_resolves_it(samples) -> None:
    for _topic, msg in samples:
        text = definition(msgtype_of(msg))
        assert foxglove_names_resolve(text) == [], msgtype_of(msg)
        names = [line for line in text.splitlines() if line.startswith('MSG: ')]
        assert len(names) == len(set(names)) and not any('/msg/' in n for n in names)


LEGACY = Path(__file__).parent / 'data' / 'legacy_msg_names'


def test_bags_written_with_msg_in_the_schema_names_stay_readable() -> None:
    """rus_bag wrote 'MSG: std_msgs/msg/Header' until the schema text matched rosbag2's; such a
    bag (written by that writer, committed) reads as before with rus_bag, rosbags and mcap_ros2."""
    from rus_bag.reader import BagReader
    mcap_path = LEGACY / 'legacy_msg_names_0.mcap'
    with open(mcap_path, 'rb') as f:
        schemas = make_reader(f).get_summary().schemas.values()
        assert all('MSG: std_msgs/msg/Header' in s.data.decode() for s in schemas)
    expected = {'/ft/wrench': (('wrench', 'force', 'z'), 3.25),
                '/sonologger/imu': (('linear_acceleration', 'z'), 9.81),
                '/safety/state': (('reason',), 'force_warn')}
    frames = {'/ft/wrench': 'ft_sensor', '/sonologger/imu': 'probe', '/safety/state': 'base'}

    def check(topic: str, msg) -> None:
        path, value = expected[topic]
        got = msg
        for name in path:
            got = getattr(got, name)
        assert got == value and msg.header.frame_id == frames[topic], (topic, msg)

    ours = list(BagReader(LEGACY).messages())
    assert [m.topic for m in ours] == ['/ft/wrench', '/sonologger/imu', '/safety/state']
    for m in ours:
        check(m.topic, m.message())
    with AnyReader([LEGACY]) as reader:
        theirs = [(c.topic, reader.deserialize(raw, c.msgtype)) for c, _t, raw in reader.messages()]
    assert [t for t, _ in theirs] == [m.topic for m in ours]
    for topic, msg in theirs:
        check(topic, msg)
    with open(mcap_path, 'rb') as f:
        decoded = list(make_reader(f, decoder_factories=[DecoderFactory()])
                       .iter_decoded_messages(log_time_order=True))
    assert len(decoded) == 3
    for _s, channel, _m, msg in decoded:
        check(channel.topic, msg)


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
