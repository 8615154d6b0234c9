"""The graph's topics on a Foxglove WebSocket server (foxglove-sdk), as foxglove_bridge serves them.

Each topic is a channel named as the topic (absolute, ``/us/features``) with the ROS 2 schema:
name ``pkg/msg/Type``, encoding ``ros2msg``, the complete definition text rosbag2 writes
(:func:`rus_bag.msgdefs.definition`), and message encoding ``cdr``. Messages are the CDR bytes
as they came off DDS, logged with the console's receive time. No ROS import: the node hands
over bytes.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import foxglove
from foxglove import Channel, Schema
from foxglove.websocket import Capability

from rus_bag.msgdefs import definition


class FoxgloveServer:
    """A WebSocket server with one channel per topic; ``publish`` is thread-safe."""

    def __init__(self, host: str, port: int, topics: Iterable[tuple[str, tuple[Any, ...]]],
                 actions: Any = None, name: str = 'rus operator_console') -> None:
        """``actions`` (an :class:`operator_console.actions.OperatorActions`) adds the
        operator's services; without it the server is read-only."""
        self._context = foxglove.Context()
        self.channels: dict[str, Channel] = {}
        for topic, entry in topics:
            msgtype = entry[0]
            schema = Schema(name=msgtype, encoding='ros2msg',
                            data=definition(msgtype).encode('utf-8'))
            self.channels[topic] = Channel('/' + topic.lstrip('/'), schema=schema,
                                           message_encoding='cdr', context=self._context)
        capabilities, services = [], None
        if actions is not None:
            capabilities, services = [Capability.Services], actions.foxglove_services()
        self.server = foxglove.start_server(
            name=name, host=host, port=port, capabilities=capabilities, services=services,
            supported_encodings=['json'], context=self._context)

    @property
    def port(self) -> int:
        return self.server.port

    def publish(self, topic: str, data: bytes, log_time_ns: int) -> None:
        channel = self.channels.get(topic)
        if channel is not None:
            channel.log(bytes(data), log_time=log_time_ns)

    def stop(self) -> None:
        self.server.stop()
