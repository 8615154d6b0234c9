"""The scene core: the plain state, and what it logs read back from the .rrd with rerun's API."""

from __future__ import annotations

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from operator_console.params import OperatorConsoleParams
from operator_console.scene import Scene, plain_state
from rus_common.schema import ParameterValueError


@pytest.mark.parametrize('mode, level, view, expected', [
    (2, 0, True, 'holding'),
    (2, 1, False, 'holding (re-centring)'),
    (1, 0, False, 'searching'),
    (3, 0, False, 'searching'),
    (4, 1, False, 'searching'),
    (0, 0, False, 'waiting for contact'),
    (None, None, False, 'waiting for the controller'),
    (2, 2, True, 'retreating'),
    (1, 3, False, 'stopped'),
])
def test_plain_state_puts_the_supervisor_first(mode, level, view, expected):
    assert plain_state(mode, level, view) == expected


def rows(rrd, entity: str, column: str) -> list:
    """Values of ``entity``'s ``column`` in time order, read with rerun's RrdReader."""
    out = []
    for chunk in RrdReader(rrd).stream():
        if chunk.entity_path != entity:
            continue
        batch = chunk.to_record_batch()
        if column not in batch.schema.names:
            continue
        times = batch.column('ros_time').to_pylist() if 'ros_time' in batch.schema.names \
            else [None] * batch.num_rows
        for t, v in zip(times, batch.column(column).to_pylist(), strict=True):
            out.append((t, v))
    return [v for _, v in sorted(out, key=lambda tv: (tv[0] is not None, tv[0]))]


def test_scene_logs_what_the_operator_reads(tmp_path):
    rrd = tmp_path / 's.rrd'
    rec = rr.RecordingStream('test_scene')
    rec.set_log_time_enabled(False)
    rec.save(str(rrd))
    scene = Scene(rec)
    t0 = 1_700_000_000_000_000_000
    img = np.zeros((40, 60), np.uint8)
    mask = np.zeros((40, 60), np.uint8)
    mask[10:20, 40:50] = 255
    scene.on_safety(t0, 0, '', 1.0, 4.5, 5.0)
    for i in range(5):
        t = t0 + i * 100_000_000
        scene.on_image(t, img, 'sector')
        scene.on_mask(t, mask)
        scene.on_features(t, 0.05, 0.1 * i, 0.9, True, '')
        scene.on_dimc(t, 1 if i < 3 else 2, 1, 'y', 'sweep' if i < 3 else 'view found',
                      i >= 3, 0.05, 0.0)
    scene.on_image(t0 + 10, img, 'polar')      # a polar frame beside sector frames: not shown
    scene.on_safety(t0 + 600_000_000, 2, 'force_retreat', 5.1, 4.5, 5.0)
    rec.flush()
    rec.disconnect()

    assert scene.counts.images == 5 and scene.counts.masks == 5
    assert [m for _, m in scene.counts.mode_changes] == ['FIND', 'HOLD']
    assert rows(rrd, '/features/dx', 'Scalars:scalars') == [[pytest.approx(0.1 * i)]
                                                            for i in range(5)]
    assert len(rows(rrd, '/us/image', 'Image:buffer')) == 5
    assert rows(rrd, '/dimc/mode', 'Scalars:scalars') == [[1.0]] * 3 + [[2.0]] * 2
    centroid = rows(rrd, '/us/image/centroid', 'Points2D:positions')
    assert centroid[-1] == [[pytest.approx(44.5), pytest.approx(14.5)]]
    assert rows(rrd, '/features/thresholds/area_min', 'Scalars:scalars')[0] == [0.04]
    assert rows(rrd, '/force/retreat', 'Scalars:scalars')[-1] == [5.0]
    status = rows(rrd, '/status', 'TextDocument:text')
    assert status == [['# waiting for the controller'], ['# searching'], ['# holding'],
                      ['# retreating']]
    events = rows(rrd, '/safety/events', 'TextLog:text')
    assert events[-1] == ['supervisor RETREAT: force_retreat']


def test_a_console_with_no_output_is_refused_with_the_parameter_name():
    with pytest.raises(ParameterValueError, match='rerun_web'):
        OperatorConsoleParams(rerun_web=False, foxglove=False)
    with pytest.raises(ParameterValueError, match='allow_actions'):
        OperatorConsoleParams(rerun_web=True, foxglove=False, allow_actions=True)
    OperatorConsoleParams(rrd_path='x.rrd')


def test_every_adapter_reads_its_message_by_field_name(tmp_path):
    """Each topic's adapter on a message built from its rclpy class (what the node and a bag
    give it): the scene counts one of each, and a wrong encoding is refused, not shown."""
    import importlib

    from operator_console.topics import TOPICS, MessageError, show

    rec = rr.RecordingStream('test_adapters')
    rec.save(str(tmp_path / 'a.rrd'))
    scene = Scene(rec)
    for topic, (msgtype, _, _) in TOPICS.items():
        pkg, _, name = msgtype.split('/')
        msg = getattr(importlib.import_module(f'{pkg}.msg'), name)()
        if msgtype == 'sensor_msgs/msg/Image':
            msg.encoding, msg.height, msg.width, msg.step = 'mono8', 4, 6, 6
            msg.data = bytes(range(24))
        if msgtype == 'sensor_msgs/msg/Imu':
            msg.orientation.w = 1.0
        assert show(scene, topic, msg), topic
        assert show(scene, '/' + topic, msg), topic          # a bag's absolute name
    assert not show(scene, 'ft/wrench', object())
    c = scene.counts
    assert (c.images, c.masks, c.features, c.dimc, c.force, c.safety, c.robot, c.poses,
            c.imu) == (2, 2, 2, 2, 2, 2, 2, 2, 2)
    bad = importlib.import_module('sensor_msgs.msg').Image(encoding='rgb8', height=1, width=1,
                                                           step=3, data=b'abc')
    with pytest.raises(MessageError, match='rgb8'):
        show(scene, 'us/mask', bad)
