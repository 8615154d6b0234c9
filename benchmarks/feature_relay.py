#!/usr/bin/env python3
"""Bare rclpy relay: the baseline of ``benchmarks/dimc_latency.py``.

Subscribes ``us/features`` (ImageFeatures, sensor QoS, as DIMC does) and, in the callback,
publishes a TwistStamped on ``bench/relay_out`` (DIMC's command QoS) at once. The same message
types and QoS as DIMC's features -> command hop, none of its logic.

    .venv/bin/python benchmarks/feature_relay.py [--ros-args ...]
"""

from __future__ import annotations

import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from rus_common import qos
from rus_interfaces.msg import ImageFeatures


class FeatureRelay(Node):

    def __init__(self) -> None:
        super().__init__('bench_feature_relay')
        self._pub = self.create_publisher(TwistStamped, 'bench/relay_out',
                                          qos.command(qos.DIMC_CMD_PERIOD_S))
        self.create_subscription(ImageFeatures, 'us/features', self._on_features, qos.sensor())

    def _on_features(self, msg: ImageFeatures) -> None:
        out = TwistStamped()
        out.header.stamp = msg.header.stamp           # carries the frame's stamp through
        out.twist.angular.y = msg.dx
        self._pub.publish(out)


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = FeatureRelay()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
