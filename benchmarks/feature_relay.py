#!/usr/bin/env python3
"""Bare rclpy relay: the baseline of ``benchmarks/dimc_latency.py``.

Subscribes ``us/features`` (ImageFeatures, sensor QoS, as DIMC does) and, in the callback,
publishes a TwistStamped on ``bench/relay_out`` (DIMC's command QoS) at once. The same message
types and QoS as DIMC's features -> command hop, none of its logic.

    .venv/bin/python benchmarks/feature_relay.py [--ros-args ...]
"""

from __future__ import annotations

from geometry_msgs.msg import TwistStamped
from rclpy.node import Node

from rus_common import qos
from rus_common.node_main import main_for
from rus_interfaces.msg import ImageFeatures


class FeatureRelay(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('bench_feature_relay', **kwargs)
        self._pub = self.create_publisher(TwistStamped, 'bench/relay_out',
                                          qos.command(qos.DIMC_CMD_PERIOD_S))
        self.create_subscription(ImageFeatures, 'us/features', self._on_features, qos.sensor())

    def _on_features(self, msg: ImageFeatures) -> None:
        out = TwistStamped()
        out.header.stamp = msg.header.stamp           # carries the frame's stamp through
        out.twist.angular.y = msg.dx
        self._pub.publish(out)


main = main_for('bench_feature_relay', FeatureRelay)


if __name__ == '__main__':
    main()
