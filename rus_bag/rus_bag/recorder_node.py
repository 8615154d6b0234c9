"""bag_recorder: topics -> an MCAP bag, as received (raw CDR), chunked for crash safety.

    bag_recorder --ros-args --params-file config/bag_recorder.yaml -p output:=bags/session_001

Subscribes raw (``raw=True``: the CDR bytes are stored as they arrived, nothing is
deserialized) to the listed topics, or to every topic the graph shows (polled every
``discovery_period_s``). Each subscription follows its publishers' QoS (rosbag2's rule, in
:func:`rus_bag.qos_meta.recording_qos`): best effort unless every publisher is reliable,
transient local when every publisher is. Log time is the receive time on the node clock
(``use_sim_time`` aware), publish time the sender's source timestamp. A chunk is written every
``chunk_duration_s`` even on a quiet graph, so a crash loses at most that much. SIGINT or
SIGTERM closes the bag cleanly (summary, footer, metadata.yaml).
"""

from __future__ import annotations

import datetime
import time
from pathlib import Path

import rclpy.logging
from rclpy.node import Node
from rclpy.qos import QoSProfile

from rus_bag.errors import BagError
from rus_bag.msgdefs import normalize_type
from rus_bag.params import RecorderParams, split_list
from rus_bag.qos_meta import recording_qos
from rus_bag.reader import message_class
from rus_bag.recording import TopicSelector
from rus_bag.writer import BagWriter
from rus_common.node_main import main_for
from rus_common.params import ConfigError, declare

FLUSH_CHECK_S = 0.05


def default_output(now: datetime.datetime | None = None) -> Path:
    now = now or datetime.datetime.now()
    return Path('bags') / f'rus_{now:%Y%m%d_%H%M%S}'


class BagRecorderNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('bag_recorder', **kwargs)
        self.params = p = declare(self, RecorderParams)
        self.selector = TopicSelector(split_list(p.topics), split_list(p.exclude),
                                      self.resolve_topic_name)
        output = Path(p.output) if p.output else default_output()
        try:
            self.writer = BagWriter(
                output, chunk_duration_ns=round(p.chunk_duration_s * 1e9),
                chunk_bytes=round(p.chunk_size_mb * 1e6), compression=p.compression,
                fsync=p.fsync, metadata={'recorder': 'rus_bag bag_recorder',
                                         'node_namespace': self.get_namespace()})
        except BagError as exc:
            raise ConfigError(f"parameter 'output': {exc}") from exc
        self._subs: dict[str, tuple[object, QoSProfile, str]] = {}
        self._skipped: set[str] = set()
        self._last_count = 0
        self._warned_missing = False
        self._open_since: float | None = None
        self._chunks_seen = 0
        self.create_timer(p.discovery_period_s, self._discover)
        self.create_timer(FLUSH_CHECK_S, self._flush_check)
        if p.report_period_s > 0:
            self.create_timer(p.report_period_s, self._report)
        what = 'all topics' if self.selector.record_all else ', '.join(self.selector.include)
        self.get_logger().info(f'recording {what} to {self.writer.path} '
                               f'(chunks of {p.chunk_duration_s:g} s, {p.compression})')
        self._discover()

    # --- graph ----------------------------------------------------------------------------

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if not self.selector.wants(topic) or topic in self._skipped:
                continue
            offered = [i.qos_profile for i in self.get_publishers_info_by_topic(topic)]
            if not offered:
                continue                       # no publisher yet: its QoS decides ours
            current = self._subs.get(topic)
            want = recording_qos(offered, self.params.queue_depth)
            if current is not None:
                _sub, qos, _type = current
                if (qos.reliability, qos.durability) == (want.reliability, want.durability):
                    continue
                # A publisher with other QoS joined: follow it (best effort takes both).
                self.get_logger().info(f'{topic}: publishers changed, subscribing again as '
                                       f'{want.reliability.name.lower()}/'
                                       f'{want.durability.name.lower()}')
                self.destroy_subscription(_sub)
            self._subscribe(topic, types, offered, want)
        if not self._warned_missing and self.selector.include:
            missing = self.selector.missing(self._subs)
            if missing:
                self.get_logger().info(f'waiting for publishers on {", ".join(missing)}')
            self._warned_missing = True

    def _subscribe(self, topic: str, types: list[str], offered: list[QoSProfile],
                   qos: QoSProfile) -> None:
        msgtype = normalize_type(types[0])
        if len(types) > 1:
            self.get_logger().warn(f'{topic} has several types {types}; recording {msgtype}')
        try:
            cls = message_class(msgtype)
            self.writer.add_topic(topic, msgtype, offered_qos=offered)
        except BagError as exc:
            self.get_logger().error(f'{topic}: not recorded: {exc}')
            self._skipped.add(topic)
            return
        writer, clock = self.writer, self.get_clock()

        def on_message(data: bytes, info: dict) -> None:
            writer.write_raw(topic, msgtype, data, clock.now().nanoseconds,
                             publish_time_ns=info.get('source_timestamp') or None)

        sub = self.create_subscription(cls, topic, on_message, qos, raw=True)
        self._subs[topic] = (sub, qos, msgtype)
        self.get_logger().info(f'subscribed to {topic} [{msgtype}] '
                               f'{qos.reliability.name.lower()}/'
                               f'{qos.durability.name.lower()}')

    # --- timers ---------------------------------------------------------------------------

    def _flush_check(self) -> None:
        # Log time may be simulated (and paused); a crash loses wall time, so a chunk is also
        # written once it has been open for chunk_duration_s of wall time.
        w = self.writer
        if w.closed or not w.pending_messages:
            self._open_since = None
            return
        now = time.monotonic()
        if self._open_since is None or w.chunk_count != self._chunks_seen:
            self._open_since, self._chunks_seen = now, w.chunk_count
        if w.flush_if_due(self.get_clock().now().nanoseconds) \
                or now - self._open_since >= self.params.chunk_duration_s:
            w.flush()
            self._open_since = None

    def _report(self) -> None:
        w = self.writer
        new = w.message_count - self._last_count
        self._last_count = w.message_count
        counts = ', '.join(f'{t} {n}' for t, n in sorted(w.topic_counts().items()))
        self.get_logger().info(f'{w.message_count} messages (+{new}), '
                               f'{w.bytes_written / 1e6:.1f} MB: {counts or "no topics yet"}')

    def destroy_node(self) -> None:
        writer = getattr(self, 'writer', None)
        if writer is not None and not writer.closed:
            writer.close()
            # Not the node's logger: after SIGINT its /rosout publisher is already gone.
            rclpy.logging.get_logger('rus_bag.recorder').info(
                f'closed {writer.path}: {writer.message_count} messages, '
                f'{writer.chunk_count} chunks, {writer.bytes_written / 1e6:.2f} MB')
        super().destroy_node()


main = main_for('bag_recorder', BagRecorderNode)

if __name__ == '__main__':
    main()
