"""Parameter schemas of bag_recorder and bag_player (values in config/bag_*.yaml).

The schema has no array type, so topic lists are comma-separated strings
(``'sonologger/imu,us/image_raw'``); relative names are resolved against the node namespace.
"""

from __future__ import annotations

from dataclasses import dataclass

from rus_bag.layout import COMPRESSIONS
from rus_common.schema import ParameterValueError, param, validate

# The recorder's preset for a Sonologger session (also in config/bag_recorder.yaml).
SONOLOGGER_SESSION_TOPICS = 'sonologger/imu,us/image_raw,us/features,us/mask'


def split_list(text: str) -> list[str]:
    """``' a, b ,,c'`` -> ``['a', 'b', 'c']``."""
    return [item.strip() for item in text.split(',') if item.strip()]


def parse_remaps(text: str) -> dict[str, str]:
    """``'from:=to,a:=b'`` -> ``{'from': 'to', 'a': 'b'}``; :class:`ValueError` if malformed."""
    out: dict[str, str] = {}
    for item in split_list(text):
        src, sep, dst = item.partition(':=')
        if not sep or not src.strip() or not dst.strip():
            raise ValueError(f'{item!r} is not from:=to')
        out[src.strip()] = dst.strip()
    return out


@dataclass(frozen=True)
class RecorderParams:
    output: str = param('', 'Bag directory to create; empty: bags/rus_<YYYYmmdd_HHMMSS> under '
                            'the working directory', read_only=True)
    topics: str = param('', 'Comma-separated topics to record; empty: every topic discovered '
                            '(the graph is polled for new ones)', read_only=True)
    exclude: str = param('/rosout,/parameter_events',
                         'Comma-separated topics (or fnmatch patterns) never recorded',
                         read_only=True)
    chunk_duration_s: float = param(0.5, 'A chunk is written once it spans this much log time: '
                                         'the most a crash can lose', unit='s', minimum=0.01,
                                    maximum=10.0, read_only=True)
    chunk_size_mb: float = param(4.0, 'A chunk is also written at this size', unit='MB',
                                 minimum=0.01, maximum=512.0, read_only=True)
    compression: str = param('zstd', 'Chunk compression: zstd, lz4 or none', read_only=True,
                             choices=COMPRESSIONS)
    fsync: bool = param(True, 'fsync every chunk (survives power loss, not only a crash)',
                        read_only=True)
    discovery_period_s: float = param(1.0, 'How often the graph is polled for new topics and '
                                           'publishers', unit='s', minimum=0.05, maximum=60.0,
                                      read_only=True)
    report_period_s: float = param(10.0, 'How often message counts are logged (0: never)',
                                   unit='s', minimum=0.0, maximum=3600.0, read_only=True)
    queue_depth: int = param(100, 'Subscription history depth', minimum=1, maximum=10000,
                             read_only=True)

    def __post_init__(self) -> None:
        validate(self)


@dataclass(frozen=True)
class PlayerParams:
    bag: str = param('', 'Bag directory or .mcap file to play (required)', read_only=True)
    rate: float = param(1.0, 'Playback speed: 1 = recorded timing, 2 = twice as fast, '
                             '0 = as fast as possible', minimum=0.0, maximum=1000.0,
                        read_only=True)
    clock: bool = param(False, 'Publish the bag time on /clock (for use_sim_time nodes)',
                        read_only=True)
    clock_rate_hz: float = param(100.0, 'Rate of /clock messages (wall time; per bag time at '
                                        'rate 0)', unit='Hz', minimum=1.0, maximum=1000.0,
                                 read_only=True)
    topics: str = param('', 'Comma-separated topics to play; empty: all', read_only=True)
    start_offset_s: float = param(0.0, 'Skip this much of the bag from its start', unit='s',
                                  minimum=0.0, maximum=1.0e7, read_only=True)
    loop: bool = param(False, 'Start again at the end (else exit 0 at the end)',
                       read_only=True)
    remap: str = param('', "Comma-separated 'from:=to' topic renames", read_only=True)
    latched_topics: str = param('/safety/state', 'Topics published transient-local even where '
                                                 'the bag stores no QoS', read_only=True)
    wait_for_subscribers: int = param(0, 'Start once the played topics have this many matched '
                                         'subscriptions in total (0: start at once)',
                                      minimum=0, maximum=10000, read_only=True)
    delay_s: float = param(0.0, 'Wait this long (wall time) before the first message',
                           unit='s', minimum=0.0, maximum=3600.0, read_only=True)

    def __post_init__(self) -> None:
        validate(self)
        if not self.bag:
            raise ParameterValueError('bag', 'required: the bag directory or .mcap file')
        try:
            parse_remaps(self.remap)
        except ValueError as exc:
            raise ParameterValueError('remap', str(exc)) from None
