"""ROS 2 node of the perception pipeline: one us/features per accepted us/image_raw frame.

Subscribes ``us/image_raw`` (mono8; layout by parameter). Publishes ``us/image_sector`` (mono8),
``us/mask`` (mono8, 0/255) and ``us/features`` (rus_interfaces/ImageFeatures), each stamped with
the source frame's stamp. A frame with the wrong encoding, the wrong size or no data is dropped,
counted by reason and reported in a throttled warning; nothing is published for it (DIMC sees
the feature stream lapse, which is its loss signal). A missing or unusable model file stops
start-up with a message naming the file.
"""

from __future__ import annotations

import time
from collections import Counter

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Image

from rus_common import qos
from rus_common.images import mono8_image
from rus_common.node_main import main_for
from rus_common.params import ConfigError, declare
from rus_interfaces.msg import ImageFeatures
from us_perception.features import Features
from us_perception.geometry import GeometryError, ScanConverter
from us_perception.params import PerceptionParams
from us_perception.pipeline import PerceptionPipeline
from us_perception.segmenters import ModelError, make_segmenter

ACCEPTED_ENCODINGS = ('mono8', '8UC1')
STATS_PERIOD_S = 10.0


def image_array(msg: Image, shape: tuple[int, int]) -> np.ndarray:
    """The (rows, cols) uint8 view of a mono8 Image, or GeometryError with the reason first:
    'empty', 'wrong_encoding' or 'wrong_size'."""
    if msg.height == 0 or msg.width == 0 or len(msg.data) == 0:
        raise GeometryError(f'empty: {msg.height}x{msg.width}, {len(msg.data)} bytes')
    if msg.encoding not in ACCEPTED_ENCODINGS:
        raise GeometryError(f"wrong_encoding: '{msg.encoding}', expected mono8")
    if (msg.height, msg.width) != shape:
        raise GeometryError(f'wrong_size: {msg.height}x{msg.width}, expected '
                            f'{shape[0]}x{shape[1]}')
    if msg.step < msg.width or len(msg.data) != msg.step * msg.height:
        raise GeometryError(f'wrong_size: step {msg.step}, {len(msg.data)} bytes for '
                            f'{msg.height} rows of {msg.width}')
    buf = np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.step)
    return np.ascontiguousarray(buf[:, :msg.width])


class PerceptionNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('us_perception', **kwargs)
        self.params = p = declare(self, PerceptionParams)
        cfg = p.pipeline_config()
        g = cfg.geometry
        try:
            conv = ScanConverter(g)
            seg = make_segmenter(p.segmenter, model_path=p.model_path or None, threads=p.threads,
                                 shape=conv.sector_shape, sector_mask=conv.sector)
        except ModelError as exc:
            raise ConfigError(f"parameter 'model_path': {exc}") from exc
        try:
            self.pipeline = PerceptionPipeline(cfg, seg)
        except ValueError as exc:
            raise ConfigError(f"parameter 'coupling_window_start_m': {exc}") from exc
        self.rejected: Counter[str] = Counter()
        self.processed = 0
        self._stage_sum = np.zeros(4)
        self._stats_t = time.monotonic()
        self._stats_n = 0
        self._features_pub = self.create_publisher(ImageFeatures, 'us/features',
                                                   qos.state_stream())
        if p.publish_images:
            self._sector_pub = self.create_publisher(Image, 'us/image_sector', qos.sensor())
            self._mask_pub = self.create_publisher(Image, 'us/mask', qos.sensor())
        self.create_subscription(Image, 'us/image_raw', self._on_image, qos.sensor())
        shape = self.pipeline.input_shape
        self.get_logger().info(
            f'{p.segmenter} segmenter ({seg.__class__.__name__}), {p.layout} input '
            f'{shape[0]}x{shape[1]} -> sector {g.height_px}x{g.width_px} '
            f'({g.pixel_m * 1e3:.2f} mm pixels), coupling gate Q >= {p.coupling_min_quality:g}')

    def _on_image(self, msg: Image) -> None:
        try:
            frame = image_array(msg, self.pipeline.input_shape)
        except GeometryError as exc:
            reason = str(exc).split(':')[0]
            self.rejected[reason] += 1
            counts = ', '.join(f'{k} {v}' for k, v in sorted(self.rejected.items()))
            self.get_logger().warn(f'us/image_raw: frame rejected ({exc}); rejected so far: '
                                   f'{counts}', throttle_duration_sec=2.0)
            return
        res = self.pipeline.process(frame)
        f = res.features
        out = features_message(f, msg.header.stamp, self.params.probe_frame)
        self._features_pub.publish(out)
        if self.params.publish_images:
            self._sector_pub.publish(mono8_image(res.sector, out.header.stamp,
                                                  out.header.frame_id))
            self._mask_pub.publish(mono8_image(res.mask * np.uint8(255), out.header.stamp,
                                                out.header.frame_id))
        self.processed += 1
        t = res.times
        self._stage_sum += (t.convert_s, t.coupling_s, t.segment_s, t.features_s)
        self._stats_n += 1
        now = time.monotonic()
        if now - self._stats_t >= STATS_PERIOD_S:
            ms = 1e3 * self._stage_sum / self._stats_n
            self.get_logger().info(
                f'{self._stats_n / (now - self._stats_t):.1f} frames/s; per frame: convert '
                f'{ms[0]:.2f} ms, coupling {ms[1]:.2f} ms, segment {ms[2]:.2f} ms, features '
                f'{ms[3]:.2f} ms; last: {f.gate_reason or "valid"}, area {f.area:.4f}, '
                f'dx {f.dx:+.4f}')
            self._stage_sum[:] = 0.0
            self._stats_n = 0
            self._stats_t = now


def features_message(f: Features, stamp, frame_id: str) -> ImageFeatures:
    """A frame's features as ``us/features``, stamped with the frame's own stamp."""
    out = ImageFeatures(area=f.area, dx=f.dx,
                        largest_component_fraction=f.largest_component_fraction,
                        coupling_quality=f.coupling_quality, valid=f.valid,
                        gate_reason=f.gate_reason)
    out.header.stamp = stamp
    out.header.frame_id = frame_id
    return out


main = main_for('us_perception', PerceptionNode)


if __name__ == '__main__':
    main()
