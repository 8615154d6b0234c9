"""bag_player: a bag -> its topics again, with the recorded or scaled timing, optionally /clock.

    bag_player --ros-args -p bag:=bags/session_001 -p rate:=2.0 -p clock:=true

The stored CDR bytes are published unchanged. Each topic gets a publisher from
:func:`rus_bag.qos_meta.playback_qos`: reliable (it matches reliable and best-effort
subscribers), transient local where the recorded publishers were (or the topic is listed in
``latched_topics``), and the recorded deadline where there was one (the supervisor's command
subscriptions match nothing else). Timing: the message at bag time ``t`` is published at
``(t - start) / rate`` after the start (:mod:`rus_bag.playback`), from a playback thread while
the executor serves the node.

A damaged bag plays what is valid: chunks that fail their checks are skipped, and the end of
each pass logs how many and which. Exit codes: 0 at the end of the bag (never, with ``loop``)
having published at least one message; 1 nothing was published (every chunk damaged, or the
topics, ``start_offset_s`` or missing message types left nothing; ``loop`` stops then too) or
the bag could not be read during playback; 2 a bad parameter, or a bag that cannot be opened
or holds no messages (naming ``bag``).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from rus_bag.errors import BagError
from rus_bag.layout import normalize_topic
from rus_bag.params import PlayerParams, parse_remaps, split_list
from rus_bag.playback import schedule
from rus_bag.qos_meta import load_profiles, playback_qos
from rus_bag.reader import BagMessage, BagReader, ReadReport, message_class
from rus_common.node_main import main_for
from rus_common.params import ConfigError, declare

CLOCK_TOPIC = '/clock'
DONE_CHECK_S = 0.05
ACK_TIMEOUT_S = 2.0
EXIT_NOTHING_PLAYED = 1
EXIT_PLAYBACK_FAILED = 1


class BagPlayerNode(Node):

    def __init__(self, **kwargs) -> None:
        super().__init__('bag_player', **kwargs)
        self.params = p = declare(self, PlayerParams)
        try:
            self.reader = BagReader(p.bag)
        except BagError as exc:
            raise ConfigError(f"parameter 'bag': {exc}") from exc
        if self.reader.start_time_ns is None:
            raise ConfigError(f"parameter 'bag': {p.bag} holds no messages")
        self.only = {normalize_topic(t) for t in split_list(p.topics)} or None
        self.latched = {normalize_topic(t) for t in split_list(p.latched_topics)}
        self.remaps = {normalize_topic(k): normalize_topic(v)
                       for k, v in parse_remaps(p.remap).items()}
        self._pubs: dict[str, object] = {}
        self._unplayable: set[str] = set()
        for topic, msgtype in self.reader.topics.items():
            if self._wanted(topic):
                self._publisher(topic, msgtype)
        self._clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, 10) if p.clock else None
        self.published = 0
        self.last_report: ReadReport | None = None
        self.exit_code = 0
        self._stop = threading.Event()
        self._done = threading.Event()
        self.create_timer(DONE_CHECK_S, self._check_done)
        self._thread = threading.Thread(target=self._play, name='bag_player', daemon=True)
        self._thread.start()

    def _wanted(self, topic: str) -> bool:
        if self.params.clock and topic == CLOCK_TOPIC:
            return False                       # this player's own /clock replaces it
        return self.only is None or topic in self.only

    def _publisher(self, topic: str, msgtype: str) -> object | None:
        if topic in self._pubs or topic in self._unplayable:
            return self._pubs.get(topic)
        try:
            cls = message_class(msgtype)
        except BagError as exc:
            self.get_logger().error(f'{topic}: not played: {exc}')
            self._unplayable.add(topic)
            return None
        meta = self.reader.channel_metadata.get(topic, {})
        qos = playback_qos(load_profiles(meta.get('offered_qos_profiles')),
                           latched=topic in self.latched)
        name = self.remaps.get(topic, topic)
        pub = self._pubs[topic] = self.create_publisher(cls, name, qos)
        self.get_logger().info(f'{topic}{" -> " + name if name != topic else ""} [{msgtype}] '
                               f'{qos.durability.name.lower()}')
        return pub

    # --- playback thread ------------------------------------------------------------------

    def _sleep_until(self, deadline_ns: int) -> bool:
        """False if stopped while waiting."""
        delay = (deadline_ns - time.monotonic_ns()) / 1e9
        if delay > 0:
            return not self._stop.wait(delay)
        return not self._stop.is_set()

    def _wait_start(self) -> bool:
        p = self.params
        if p.wait_for_subscribers:
            self.get_logger().info(f'waiting for {p.wait_for_subscribers} subscriptions')
            while sum(pub.get_subscription_count() for pub in self._pubs.values()) \
                    < p.wait_for_subscribers:
                if self._stop.wait(0.02):
                    return False
        return not (p.delay_s and self._stop.wait(p.delay_s))

    def _publish(self, m: BagMessage) -> None:
        pub = self._pubs.get(m.topic)
        if pub is None:
            if m.topic in self._unplayable or not self._wanted(m.topic):
                return
            pub = self._publisher(m.topic, m.msgtype)   # a channel declared inside a chunk
            if pub is None:
                return
        pub.publish(m.data)
        self.published += 1

    def _publish_clock(self, t_ns: int) -> None:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
        self._clock_pub.publish(msg)

    def _start_ns(self, reader: BagReader) -> int | None:
        """Bag time playback starts at: the first readable message's log time plus
        ``start_offset_s`` (``None``: no readable message). Not the chunk headers' start time:
        it is outside their CRC, and a damaged one left valid messages out."""
        first = reader.messages()
        try:
            m = next(first, None)
        finally:
            first.close()
        return None if m is None else m.log_time_ns + round(self.params.start_offset_s * 1e9)

    def _play_once(self, log: Callable[[str], None]) -> bool:
        p = self.params
        reader = BagReader(p.bag)
        start = self._start_ns(reader)
        if start is None:
            self._warn_damage(reader.report)
            return True
        # Without an offset nothing is left out by time: the player plays what bag_info counts.
        messages = reader.messages(self.only, start_ns=start if p.start_offset_s else None)
        t0 = time.monotonic_ns()
        for due in schedule(messages, start_ns=start, rate=p.rate,
                            clock_rate_hz=p.clock_rate_hz if p.clock else None):
            if due.wall_offset_ns is not None:
                if not self._sleep_until(t0 + due.wall_offset_ns):
                    return False
            elif self._stop.is_set():
                return False
            if due.message is None:
                self._publish_clock(due.bag_time_ns)
            else:
                self._publish(due.message)
        report = reader.report
        log(f'played {report.messages} messages ({self.published} published in all) in '
            f'{(time.monotonic_ns() - t0) / 1e9:.2f} s')
        self._warn_damage(report)
        return True

    def _warn_damage(self, report: ReadReport) -> None:
        """What the pass skipped, once per pass."""
        self.last_report = report
        if not report.intact:
            skipped = (f'skipped {report.corrupt_chunks} damaged chunk(s)'
                       if report.corrupt_chunks else 'read as far as it is valid')
            self.get_logger().warn(f'{self.params.bag}: {skipped}: {report.error}')

    def _nothing_played(self) -> str:
        """Why the pass just played published no message."""
        r = self.last_report
        if r is None or r.messages:
            return 'no message of a type that is installed and played'
        if r.corrupt_chunks:
            return (f'{r.corrupt_chunks} damaged chunk(s) skipped and no valid message left to '
                    'play')
        if not r.intact:
            return 'the bag is cut or damaged before its first complete message'
        return 'no message on the played topics after start_offset_s'

    def _play(self) -> None:
        log = self.get_logger().info
        try:
            if not self._wait_start():
                return
            while True:
                before = self.published
                if not self._play_once(log):
                    return                                      # stopped
                if self.published == before:
                    break                   # a pass that played nothing: so would the next
                if not self.params.loop:
                    break
            if self.published == 0:
                self.get_logger().error(f'{self.params.bag}: played nothing: '
                                        f'{self._nothing_played()}')
                self.exit_code = EXIT_NOTHING_PLAYED
            for pub in self._pubs.values():
                if pub.qos_profile.reliability == ReliabilityPolicy.RELIABLE:
                    pub.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        except BagError as exc:
            self.get_logger().error(f'playback failed: {exc}')
            self.exit_code = EXIT_PLAYBACK_FAILED
        except Exception as exc:  # the context shut down under the thread
            if not self._stop.is_set():
                self.get_logger().error(f'playback failed: {exc!r}')
                self.exit_code = EXIT_PLAYBACK_FAILED
        finally:
            self._done.set()

    def _check_done(self) -> None:
        if self._done.is_set():
            raise SystemExit(self.exit_code)

    def destroy_node(self) -> None:
        stop = getattr(self, '_stop', None)
        if stop is not None:
            stop.set()
            self._thread.join(timeout=5.0)
        super().destroy_node()


main = main_for('bag_player', BagPlayerNode)

if __name__ == '__main__':
    main()
