#!/usr/bin/env python3
"""Bare rclpy relay: the baseline of ``benchmarks/supervisor_latency.py``.

Subscribes ``bench/relay_in`` (WrenchStamped, sensor QoS) and, in the callback, publishes a
TwistStamped on ``bench/relay_out`` (the supervisor's command QoS) at once. Same QoS, message
types and header handling as the supervisor's wrench -> command path, none of its logic, so the
difference between the two round trips is what the supervisor node adds.

    .venv/bin/python benchmarks/relay.py [--ros-args ...]
"""

from __future__ import annotations

import rclpy
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from rus_common import qos


class Relay(Node):

    def __init__(self) -> None:
        super().__init__('bench_relay')
        self._pub = self.create_publisher(
            TwistStamped, 'bench/relay_out', qos.command(qos.SAFETY_CMD_PERIOD_S))
        self.create_subscription(WrenchStamped, 'bench/relay_in', self._on_wrench, qos.sensor())

    def _on_wrench(self, msg: WrenchStamped) -> None:
        out = TwistStamped()
        out.header.stamp = self.get_clock().now().to_msg()
        out.header.frame_id = msg.header.frame_id
        out.twist.linear.z = -0.005
        self._pub.publish(out)


def main(args: list[str] | None = None) -> None:
    rclpy.init(args=args)
    node = None
    try:
        node = Relay()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
