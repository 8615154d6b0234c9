"""operator_console: the graph on one screen, for the clinician and the engineer.

Subscribes to the topics of :mod:`operator_console.topics` and shows them through

- **rerun** (:class:`operator_console.scene.Scene`): the native viewer (``rerun_spawn``), the
  web viewer served on this host (``rerun_web``: the viewer from the rerun-sdk wheel over HTTP on
  ``rerun_web_port``, data over gRPC on ``rerun_grpc_port``), and/or an ``.rrd`` file
  (``rrd_path``);
- **Foxglove** (``foxglove``): the same topics on a Foxglove WebSocket server (foxglove-sdk) at
  ``foxglove_host:foxglove_port``, each channel with its ROS 2 schema (ros2msg) and the CDR
  bytes as they came off DDS, so Foxglove decodes them as it does from foxglove_bridge;
  ``operator_console/layouts/foxglove.json`` lays out the image, the plots and the state.

Read-only unless started with ``allow_actions:=true``: then the Foxglove server also offers
the operator's actions (:mod:`operator_console.actions`), each forwarded to the service or
parameter that exists for it and logged.

``operator_console --bag FILE.mcap --rrd OUT.rrd`` writes a recorded session's ``.rrd`` without
any graph (:mod:`operator_console.offline`).
"""

from __future__ import annotations

import sys

from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Image, Imu

from operator_console.outputs import open_recording
from operator_console.params import OperatorConsoleParams
from operator_console.scene import Scene
from operator_console.topics import TOPICS, MessageError, show
from rus_common import qos
from rus_common.node_main import main_for
from rus_common.params import declare
from rus_interfaces.msg import DimcState, ForceState, ImageFeatures, RobotStatus, SafetyState

# The classes of the types operator_console.topics names.
MESSAGE_CLASSES = {f'{c.__module__.split(".")[0]}/msg/{c.__name__}': c
                   for c in (Image, Imu, PoseStamped, DimcState, ForceState, ImageFeatures,
                             RobotStatus, SafetyState)}


class OperatorConsole(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('operator_console', **kwargs)
        self.params = declare(self, OperatorConsoleParams)
        self.outputs = open_recording(self.params)
        self.rec, urls = self.outputs.rec, self.outputs.urls
        self.scene = Scene(self.rec)
        self.dropped = 0
        self.actions = None
        if self.params.allow_actions:
            from operator_console.actions import OperatorActions
            self.actions = OperatorActions(self, self.scene, self.params.action_timeout_s)
        self.fox = None
        if self.params.foxglove:
            from operator_console.foxglove_server import FoxgloveServer
            self.fox = FoxgloveServer(self.params.foxglove_host, self.params.foxglove_port,
                                      list(TOPICS.items()), self.actions)
            urls.append(f'foxglove ws://{self.params.foxglove_host}:{self.fox.port}')
        self._classes = {}
        for topic, (msgtype, qos_class, _) in TOPICS.items():
            cls = MESSAGE_CLASSES[msgtype]
            self._classes[topic] = cls
            self.create_subscription(cls, topic, lambda data, t=topic: self._on_raw(t, data),
                                     getattr(qos, qos_class)(), raw=True)
        for url in urls:
            self.get_logger().info(f'serving {url}')
        self.get_logger().info('read-only' if self.actions is None else
                               'operator actions enabled (allow_actions)')

    def _on_raw(self, topic: str, data: bytes) -> None:
        if self.fox is not None:
            self.fox.publish(topic, data, self.get_clock().now().nanoseconds)
        try:
            show(self.scene, topic, deserialize_message(data, self._classes[topic]))
        except (MessageError, ValueError) as exc:
            self.dropped += 1
            self.get_logger().warn(f'dropped ({self.dropped}): {exc}',
                                   throttle_duration_sec=5.0)

    def destroy_node(self) -> None:
        if self.fox is not None:
            self.fox.stop()
        if self.params.rerun_outputs:
            self.rec.flush(timeout_sec=5.0)
        self.outputs.close()
        super().destroy_node()


_node_main = main_for('operator_console', OperatorConsole)


def main(args: list[str] | None = None) -> None:
    argv = sys.argv[1:] if args is None else args
    if '--bag' in argv:
        from operator_console.offline import main as offline_main
        sys.exit(offline_main(argv))
    _node_main(args)

if __name__ == '__main__':
    main()
