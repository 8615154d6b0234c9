#!/usr/bin/env python3
"""Bare rclpy image relay: the baseline of ``benchmarks/perception_latency.py``.

Subscribes ``us/image_raw`` (sensor QoS) and publishes, in the callback, an ImageFeatures with the
frame's stamp on ``us/features`` (the perception node's QoS): the same transport path as the
perception node, none of its work, so the difference is what perception adds.
"""

from __future__ import annotations

from rclpy.node import Node
from sensor_msgs.msg import Image

from rus_common import qos
from rus_common.node_main import main_for
from rus_interfaces.msg import ImageFeatures


class ImageRelay(Node):

    def __init__(self) -> None:
        super().__init__('bench_image_relay')
        self._pub = self.create_publisher(ImageFeatures, 'us/features', qos.state_stream())
        self.create_subscription(Image, 'us/image_raw', self._on_image, qos.sensor())

    def _on_image(self, msg: Image) -> None:
        out = ImageFeatures(area=float(len(msg.data)))
        out.header = msg.header
        self._pub.publish(out)


if __name__ == '__main__':
    main_for('bench_image_relay', ImageRelay)()
