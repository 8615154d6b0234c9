"""BagWriter / BagReader / read_bag: round trips, ordering, filters, chunking, errors."""

from __future__ import annotations

import logging
import math
import random

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu
from std_msgs.msg import String

from rus_bag import BagError, BagMessage, BagReader, BagWriter, ReadReport, bag_info, read_bag
from rus_bag import info as info_cli
from rus_bag.reader import McapScan
from rus_bag.writer import msgtype_of

T0 = 1_700_000_000_000_000_000


def same(a, b) -> bool:
    """Message equality field by field, NaN equal to NaN (rclpy's __eq__ says no). Bytes of two
    serializations cannot be compared: rclpy leaves CDR padding uninitialised."""
    if hasattr(a, 'get_fields_and_field_types'):
        return type(a) is type(b) and all(same(getattr(a, f), getattr(b, f))
                                          for f in a.get_fields_and_field_types())
    if isinstance(a, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    if isinstance(a, (str, bytes, int, bool)):
        return a == b
    return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_round_trip_every_stack_type(tmp_path, samples, compression) -> None:
    bag = tmp_path / 'session'
    with BagWriter(bag, compression=compression) as w:
        for k, (topic, msg) in enumerate(samples):
            w.write(topic, msg, T0 + k * 1000, publish_time_ns=T0 + k * 1000 - 7)
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml', 'session_0.mcap']
    reader = BagReader(bag)
    got = list(reader.messages())
    assert reader.report == ReadReport(messages=len(samples), truncated=False, error='',
                                       last_log_time_ns=T0 + (len(samples) - 1) * 1000,
                                       valid_bytes=(bag / 'session_0.mcap').stat().st_size)
    assert len(got) == len(samples)
    for k, (m, (topic, msg)) in enumerate(zip(got, samples, strict=True)):
        assert isinstance(m, BagMessage)
        assert m.topic == (topic if topic.startswith('/') else '/' + topic)
        assert m.msgtype == msgtype_of(msg)
        assert (m.log_time_ns, m.publish_time_ns) == (T0 + k * 1000, T0 + k * 1000 - 7)
        assert same(m.message(), msg)
    nan_state = [m.message() for m in got if m.topic == '/safety/state'][1]
    assert math.isnan(nan_state.force_norm_n)


def test_write_raw_equals_write_and_accepts_both_type_spellings(tmp_path) -> None:
    imu = Imu()
    imu.linear_acceleration.x = 1.0
    raw = serialize_message(imu)
    with BagWriter(tmp_path / 'a') as w:
        w.write('imu', imu, 10)
        w.write_raw('imu', 'sensor_msgs/msg/Imu', raw, 20)
        w.write_raw('/imu', 'sensor_msgs/Imu', raw, 30)
    got = list(read_bag(tmp_path / 'a'))
    assert [m.log_time_ns for m in got] == [10, 20, 30]
    assert [m.data for m in got[1:]] == [raw, raw]            # stored byte for byte
    assert all(same(m.message(), imu) for m in got)
    assert {(m.topic, m.msgtype) for m in got} == {('/imu', 'sensor_msgs/msg/Imu')}
    assert bag_info(tmp_path / 'a')['topics'] == {
        '/imu': {'type': 'sensor_msgs/msg/Imu', 'count': 3}}


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(0, 3_000_000_000), min_size=1, max_size=120),
       st.sampled_from([50_000_000, 500_000_000]))
def test_messages_come_in_log_time_order_whatever_the_write_order(tmp_path_factory, times,
                                                                  chunk_ns) -> None:
    bag = tmp_path_factory.mktemp('order') / 'bag'
    with BagWriter(bag, chunk_duration_ns=chunk_ns) as w:
        for k, t in enumerate(times):
            w.write_raw(f'topic_{k % 3}', 'std_msgs/msg/String',
                        serialize_message(String(data=str(k))), t)
    got = list(read_bag(bag))
    # Sorted by log time; equal times keep the write order.
    expected = sorted(range(len(times)), key=lambda k: times[k])
    assert [int(m.message().data) for m in got] == expected


def test_topic_and_time_filters(tmp_path) -> None:
    with BagWriter(tmp_path / 'b', chunk_duration_ns=100) as w:
        for k in range(100):
            w.write('a', String(data=f'a{k}'), k * 10)
            w.write('ns/b', String(data=f'b{k}'), k * 10 + 5)
    assert len(list(read_bag(tmp_path / 'b', ['a']))) == 100
    assert len(list(read_bag(tmp_path / 'b', ['/ns/b', '/nothing']))) == 100
    window = list(read_bag(tmp_path / 'b', start_ns=100, stop_ns=200))
    assert [m.log_time_ns for m in window] == [t for k in range(10, 20) for t in (k * 10,
                                                                                  k * 10 + 5)]
    assert list(read_bag(tmp_path / 'b', [], start_ns=0)) == []


def test_chunks_close_at_the_duration_and_the_byte_cap(tmp_path) -> None:
    bag = tmp_path / 'c'
    with BagWriter(bag, chunk_duration_ns=500, chunk_bytes=10**9,
                   compression='none') as w:
        for t in range(0, 2000, 10):
            w.write('x', String(data='.'), t)
        assert w.flush_if_due(1999) is False and w.pending_messages == 50
        assert w.flush_if_due(2000 + 1500) is True and w.pending_messages == 0
    scan = McapScan(bag / 'c_0.mcap')
    spans = [(g.start_ns, g.end_ns) for g in scan.groups]
    assert spans == [(s, s + 490) for s in range(0, 2000, 500)]
    with BagWriter(tmp_path / 'd', chunk_duration_ns=10**12, chunk_bytes=4096,
                   compression='none') as w:
        for t in range(100):
            w.write('x', String(data='y' * 200), t)
    groups = McapScan(tmp_path / 'd' / 'd_0.mcap').groups
    assert len(groups) > 3 and all(g.uncompressed_size < 4096 + 300 for g in groups)


def test_metadata_and_info(tmp_path, capsys) -> None:
    meta = {'operator': 'sim_op_17', 'truth': {'axis': 'wy', 'dead_band': 0.03}, 'n': 3}
    with BagWriter(tmp_path / 'm', metadata=meta) as w:
        w.write('us/features', String(data='x'), T0)
        w.write('us/features', String(data='y'), T0 + 2_000_000_000)
    reader = BagReader(tmp_path / 'm')
    assert reader.metadata == {'operator': 'sim_op_17',
                               'truth': '{"axis": "wy", "dead_band": 0.03}', 'n': '3'}
    info = bag_info(tmp_path / 'm')
    assert info['message_count'] == 2 and info['duration_ns'] == 2_000_000_000
    assert info['start_ns'] == T0 and not info['truncated'] and info['error'] == ''
    doc = yaml.safe_load((tmp_path / 'm' / 'metadata.yaml').read_text())
    ros = doc['rosbag2_bagfile_information']
    assert ros['version'] == 9 and ros['storage_identifier'] == 'mcap'
    assert ros['relative_file_paths'] == ['m_0.mcap'] and ros['message_count'] == 2
    assert ros['custom_data']['operator'] == 'sim_op_17'
    assert ros['topics_with_message_count'][0]['topic_metadata']['type_description_hash'] \
        .startswith('RIHS01_')
    info_cli.main([str(tmp_path / 'm')])
    out = capsys.readouterr().out
    assert '/us/features' in out and 'std_msgs/msg/String' in out and 'Duration:     2.000' in out


def test_metadata_added_while_recording_is_merged_over_the_first(tmp_path) -> None:
    with BagWriter(tmp_path / 'm', metadata={'seed': 3, 'control_start_ns': 0}) as w:
        w.write('a', String(data='x'), T0)
        w.add_metadata({'control_start_ns': T0 + 5})
        w.write('a', String(data='y'), T0 + 10)
    assert BagReader(tmp_path / 'm').metadata == {'seed': '3', 'control_start_ns': str(T0 + 5)}
    doc = yaml.safe_load((tmp_path / 'm' / 'metadata.yaml').read_text())
    assert doc['rosbag2_bagfile_information']['custom_data']['control_start_ns'] == str(T0 + 5)
    with pytest.raises(BagError):
        w.add_metadata({'late': 1})


def test_single_mcap_file_mode_and_reading_the_file_directly(tmp_path) -> None:
    with BagWriter(tmp_path / 'plain.mcap') as w:
        w.write('t', String(data='z'), 5)
    assert [p.name for p in tmp_path.iterdir()] == ['plain.mcap']
    assert [m.message().data for m in read_bag(tmp_path / 'plain.mcap')] == ['z']
    with BagWriter(tmp_path / 'dir') as w:
        w.write('t', String(data='z'), 5)
    assert len(list(read_bag(tmp_path / 'dir' / 'dir_0.mcap'))) == 1
    (tmp_path / 'dir' / 'metadata.yaml').unlink()       # the reader does not need it
    assert len(list(read_bag(tmp_path / 'dir'))) == 1


def test_read_bag_is_lazy(tmp_path) -> None:
    with BagWriter(tmp_path / 'lazy', chunk_duration_ns=1000) as w:
        for t in range(0, 100_000, 10):
            w.write('x', String(data=str(t)), t)
    gen = read_bag(tmp_path / 'lazy')
    first = [next(gen) for _ in range(3)]
    assert [m.log_time_ns for m in first] == [0, 10, 20]
    gen.close()


def test_bad_paths_raise_bag_error_naming_the_path(tmp_path) -> None:
    missing = tmp_path / 'nowhere'
    with pytest.raises(BagError, match='nowhere'):
        read_bag(missing)
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'this is not a bag at all')
    with pytest.raises(BagError, match='junk.mcap.*not an MCAP'):
        BagReader(junk)
    (tmp_path / 'empty_dir').mkdir()
    with pytest.raises(BagError, match='empty_dir'):
        bag_info(tmp_path / 'empty_dir')
    with pytest.raises(SystemExit) as exit_info:
        info_cli.main([str(missing)])
    assert exit_info.value.code == 1


def test_writer_refuses_what_it_cannot_store(tmp_path) -> None:
    with BagWriter(tmp_path / 'w') as w:
        w.write('x', String(data='1'), 1)
    with pytest.raises(BagError, match='not an empty directory'):
        BagWriter(tmp_path / 'w')
    with pytest.raises(BagError, match='compression'):
        BagWriter(tmp_path / 'v', compression='gzip')
    with BagWriter(tmp_path / 'u') as w:
        with pytest.raises(BagError, match='integer nanoseconds'):
            w.write('x', String(), 1.5)
        with pytest.raises(BagError, match='outside'):
            w.write('x', String(), -1)
        with pytest.raises(BagError, match='no message definition'):
            w.write_raw('x', 'nonexistent_msgs/msg/Thing', b'', 1)
        with pytest.raises(BagError, match='not a ROS message'):
            w.write('x', object(), 1)
        w.add_topic('custom', 'nonexistent_msgs/msg/Thing', definition='int32 a\n')
        w.write_raw('custom', 'nonexistent_msgs/msg/Thing', b'\x00\x01\x00\x00\x05\x00\x00\x00',
                    3)
    with pytest.raises(BagError, match='closed'):
        w.write('x', String(), 1)
    got = list(read_bag(tmp_path / 'u'))
    assert [(m.topic, m.log_time_ns) for m in got] == [('/custom', 3)]
    with pytest.raises(BagError, match='not installed'):
        got[0].message()


def test_a_failing_with_block_still_leaves_a_complete_bag(tmp_path) -> None:
    with pytest.raises(RuntimeError), BagWriter(tmp_path / 'e') as w:
        w.write('x', String(data='kept'), 1)
        raise RuntimeError('experiment failed')
    reader = BagReader(tmp_path / 'e')
    assert [m.message().data for m in reader.messages()] == ['kept']
    assert not reader.report.truncated


def test_read_bag_warns_once_about_a_truncated_bag(tmp_path, caplog) -> None:
    with BagWriter(tmp_path / 'cut', chunk_duration_ns=10) as w:
        for t in range(0, 100, 5):
            w.write('x', String(data=str(t)), t)
    path = tmp_path / 'cut' / 'cut_0.mcap'
    path.write_bytes(path.read_bytes()[:-300])
    with caplog.at_level(logging.WARNING, logger='rus_bag'):
        got = list(read_bag(tmp_path / 'cut'))
    assert got and [r.levelname for r in caplog.records] == ['WARNING']
    assert 'without a footer' in caplog.text or 'cut inside' in caplog.text


def test_many_topics_random_payloads_round_trip(tmp_path) -> None:
    rng = random.Random(3)
    sent = []
    with BagWriter(tmp_path / 'r', chunk_duration_ns=2_000, chunk_bytes=50_000) as w:
        for k in range(3000):
            data = 'x' * rng.randrange(0, 3000)
            topic = f'/t{rng.randrange(20)}'
            w.write(topic, String(data=data), k)
            sent.append((topic, data))
    got = [(m.topic, m.message().data) for m in read_bag(tmp_path / 'r')]
    assert got == sent
