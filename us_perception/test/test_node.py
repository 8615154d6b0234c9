"""The perception node in-process: one feature message per frame with the frame's stamp, bad
frames counted and dropped, and start-up refusals that name the parameter or the model file."""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image

from rus_common import qos
from rus_common.images import mono8_image
from rus_common.params import ConfigError
from rus_interfaces.msg import ImageFeatures
from us_perception.node import PerceptionNode

CONFIG = Path(__file__).resolve().parents[2] / 'config' / 'us_perception.yaml'


def _frame(array: np.ndarray, sec: int, nanosec: int = 0) -> Image:
    msg = mono8_image(array, Image().header.stamp, '')
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    msg.header.frame_id = 'probe'
    return msg


def test_shipped_config_file_loads(rclpy_context) -> None:
    node = PerceptionNode(cli_args=['--ros-args', '--params-file', str(CONFIG)])
    assert node.params.segmenter == 'onnx' and node.pipeline.input_shape == (512, 128)
    node.destroy_node()


def test_features_images_and_masks_carry_the_source_stamp(in_process, spin, render,
                                                          centred_spec) -> None:
    node, probe, ex = in_process(PerceptionNode)
    feats, masks, sectors = [], [], []
    probe.create_subscription(ImageFeatures, 'us/features', feats.append, qos.state_stream())
    probe.create_subscription(Image, 'us/mask', masks.append, qos.sensor())
    probe.create_subscription(Image, 'us/image_sector', sectors.append, qos.sensor())
    pub = probe.create_publisher(Image, 'us/image_raw', qos.sensor())
    assert spin(ex, lambda: pub.get_subscription_count() > 0
                and probe.count_publishers('us/features') > 0, 5.0)
    stamps = []
    for k, x in enumerate((-0.02, 0.0, 0.02)):
        pub.publish(_frame(render(replace(centred_spec, lateral_m=x), k)[0], 100 + k, 7))
        stamps.append((100 + k, 7))
        assert spin(ex, lambda k=k: len(feats) > k and len(masks) > k and len(sectors) > k, 5.0)
    assert [(f.header.stamp.sec, f.header.stamp.nanosec) for f in feats] == stamps
    assert [(m.header.stamp.sec, m.header.stamp.nanosec) for m in masks] == stamps
    assert all(f.valid and f.gate_reason == '' and f.header.frame_id == 'probe' for f in feats)
    assert feats[0].dx < -0.03 < 0.03 < feats[2].dx
    m = masks[1]
    assert (m.height, m.width, m.encoding) == (192, 256, 'mono8')
    assert set(np.unique(np.frombuffer(m.data, np.uint8))) == {0, 255}


def test_bad_frames_are_counted_by_reason_and_dropped(in_process, spin, render,
                                                      centred_spec) -> None:
    node, probe, ex = in_process(PerceptionNode)
    feats = []
    probe.create_subscription(ImageFeatures, 'us/features', feats.append, qos.state_stream())
    pub = probe.create_publisher(Image, 'us/image_raw', qos.sensor())
    assert spin(ex, lambda: pub.get_subscription_count() > 0, 5.0)
    good = render(centred_spec)[0]
    rgb = _frame(good, 1)
    rgb.encoding = 'rgb8'
    short = _frame(good[:500], 2)
    empty = Image(encoding='mono8')
    lying = _frame(good, 3)
    lying.data = lying.data[:-128]                 # header says 512 rows, 511 arrive
    for msg in (rgb, short, empty, lying):
        pub.publish(msg)
    assert spin(ex, lambda: sum(node.rejected.values()) == 4, 5.0)
    assert node.rejected == {'wrong_encoding': 1, 'wrong_size': 2, 'empty': 1}
    assert not feats and node.processed == 0
    pub.publish(_frame(good, 4))                  # and the node still works
    assert spin(ex, lambda: len(feats) == 1, 5.0)


@pytest.mark.parametrize(('name', 'value'), [('segmenter', 'tensorrt'), ('layout', 'cartesian'),
                                             ('sector_width_px', 250), ('min_area', 0.5),
                                             ('sector_height_px', 100), ('threads', 0)])
def test_bad_start_up_values_name_the_parameter(rclpy_context, name, value) -> None:
    with pytest.raises(ConfigError, match=f"'{name}'"):
        PerceptionNode(parameter_overrides=[Parameter(name, value=value)])


def test_missing_or_corrupt_model_stops_start_up_naming_the_file(tmp_path) -> None:
    corrupt = tmp_path / 'corrupt.onnx'
    corrupt.write_bytes(b'\x08\x07not a model' * 50)
    for path, why in ((tmp_path / 'missing.onnx', 'model file not found'),
                      (corrupt, 'not a usable ONNX model')):
        run = subprocess.run([sys.executable, '-m', 'us_perception.node', '--ros-args', '-p',
                              f'model_path:={path}'], capture_output=True, text=True,
                             timeout=60)
        assert run.returncode == 2, run.stdout + run.stderr
        assert f"parameter 'model_path': {path}: {why}" in run.stderr + run.stdout
