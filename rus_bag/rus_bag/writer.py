"""BagWriter: ROS 2 CDR messages into a chunked MCAP file in a rosbag2 bag directory.

Crash tolerance: messages collect in an in-memory chunk that is compressed and written in one
piece (followed by its message indexes) when its log-time span would reach
``chunk_duration_ns``, when it reaches ``chunk_bytes``, or when :meth:`BagWriter.flush_if_due`
finds it old. Schemas, channels and the bag's metadata are written to the file as soon as they
are known. A process killed at any instant therefore leaves every earlier chunk on disk (in the
page cache; with ``fsync=True`` also on the medium) and loses only the open chunk: at most
``chunk_duration_ns`` of log time. :class:`rus_bag.BagReader` reads such a file up to its last
complete message.

Time is an argument: ``t_ns`` is the log time (integer ns; the recorder's receive time, the
lockstep runner's simulated time). The writer never reads a clock.
"""

from __future__ import annotations

import json
import operator
import os
import zlib
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType
from typing import Any

import zstandard
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message

from rus_bag import records as rec
from rus_bag.cdr import zero_padding
from rus_bag.errors import BagError
from rus_bag.layout import (
    COMPRESSIONS,
    USER_METADATA,
    TopicRecord,
    mcap_name,
    metadata_document,
    normalize_topic,
    write_metadata_yaml,
)
from rus_bag.msgdefs import definition as msg_definition
from rus_bag.msgdefs import normalize_type
from rus_bag.msgdefs import type_hash as msg_type_hash
from rus_bag.qos_meta import dump_profiles, dump_profiles_yaml

PROFILE = 'ros2'
LIBRARY = 'rus_bag 0.1.0'
DEFAULT_CHUNK_DURATION_NS = 500_000_000
DEFAULT_CHUNK_BYTES = 4 * 1024 * 1024
_MAX_U64 = 2**64 - 1


def msgtype_of(msg: Any) -> str:
    """``'sensor_msgs/msg/Imu'`` for an instance of a generated rclpy message class."""
    cls = type(msg)
    parts = cls.__module__.split('.')
    if len(parts) < 2 or parts[1] != 'msg' or not hasattr(cls, '_TYPE_SUPPORT'):
        raise BagError(f'not a ROS message instance: {cls.__module__}.{cls.__name__}')
    return f'{parts[0]}/msg/{cls.__name__}'


def _stringify(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value, sort_keys=True)


def _ns(name: str, value: Any) -> int:
    try:
        ns = operator.index(value)
    except TypeError:
        raise BagError(f'{name} must be integer nanoseconds, got {value!r}') from None
    if not 0 <= ns <= _MAX_U64:
        raise BagError(f'{name} = {ns} is outside 0 .. 2**64 - 1 ns')
    return ns


class _Channel:
    __slots__ = ('id', 'topic', 'msgtype', 'count', 'record')

    def __init__(self, cid: int, topic: TopicRecord) -> None:
        self.id = cid
        self.topic = topic.name
        self.msgtype = topic.msgtype
        self.count = 0
        self.record = topic


class BagWriter:
    """Writes one bag. Use as a context manager; :meth:`close` finishes the file (summary,
    footer, final ``metadata.yaml``) and is called on leaving the block, error or not.

    ``path``: the bag directory to create (it must not exist, or be empty); the MCAP file is
    ``<path>/<name>_0.mcap``. A path ending in ``.mcap`` writes that one file and no
    ``metadata.yaml``. ``compression``: ``'zstd'`` (default), ``'lz4'`` or ``'none'``, per
    chunk. ``metadata``: key/value pairs stored in the bag (an MCAP metadata record named
    ``rus_bag`` and ``custom_data`` of ``metadata.yaml``); values that are not strings are stored
    as JSON. ``fsync``: also ``os.fsync`` every chunk (survives power loss, costs a disk flush
    per chunk).
    """

    def __init__(self, path: str | os.PathLike, *,
                 chunk_duration_ns: int = DEFAULT_CHUNK_DURATION_NS,
                 chunk_bytes: int = DEFAULT_CHUNK_BYTES, compression: str = 'zstd',
                 metadata: dict[str, Any] | None = None, fsync: bool = False,
                 compression_level: int = 1, reproducible: bool = False) -> None:
        """``reproducible``: zero the CDR padding of every message :meth:`write` serializes
        (rus_bag.cdr), so equal messages at equal times give a byte-identical file (the lockstep
        runner's bags); costs about 15 us a message."""
        path = Path(path)
        self.reproducible = bool(reproducible)
        if compression == '':
            compression = 'none'
        if compression not in COMPRESSIONS:
            raise BagError(f'{path}: compression {compression!r} is not one of {COMPRESSIONS}')
        self.chunk_duration_ns = _ns('chunk_duration_ns', chunk_duration_ns)
        if self.chunk_duration_ns <= 0:
            raise BagError(f'{path}: chunk_duration_ns must be > 0')
        if chunk_bytes <= 0:
            raise BagError(f'{path}: chunk_bytes must be > 0')
        self.chunk_bytes = int(chunk_bytes)
        self.compression = compression
        self._compress = self._compressor(compression, compression_level)
        self._fsync = bool(fsync)
        self.user_metadata = {str(k): _stringify(v) for k, v in (metadata or {}).items()}

        if path.suffix == '.mcap':
            self.bag_dir: Path | None = None
            self.mcap_path = path
            if not path.parent.is_dir():
                raise BagError(f'{path}: directory {path.parent} does not exist')
        else:
            self.bag_dir = path
            self.mcap_path = path / mcap_name(path)
            if path.exists() and (not path.is_dir() or any(path.iterdir())):
                raise BagError(f'{path}: exists and is not an empty directory; '
                               'bags are never overwritten')
        try:
            if self.bag_dir is not None:
                self.bag_dir.mkdir(parents=True, exist_ok=True)
            self._file = open(self.mcap_path, 'xb', buffering=0)
        except OSError as exc:
            raise BagError(f'{path}: cannot create the bag: {exc}') from None

        self._pos = 0
        self._closed = False
        self._schemas: dict[str, int] = {}
        self._schema_records: list[bytes] = []
        self._channels: dict[tuple[str, str], _Channel] = {}
        self._by_class: dict[tuple[str, type], _Channel] = {}
        self._by_name: dict[tuple[str, str], _Channel] = {}
        self._channel_records: list[bytes] = []
        self._chunk_index: list[bytes] = []
        self._metadata_index: list[bytes] = []
        self.message_count = 0
        self.chunk_count = 0
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self._buf = bytearray()
        self._index: dict[int, list[tuple[int, int]]] = {}
        self._chunk_start = 0
        self._chunk_end = 0
        self._chunk_messages = 0
        self._yaml_dirty = True

        self._emit(rec.MAGIC + rec.header(PROFILE, LIBRARY))
        if self.user_metadata:
            self._emit_metadata(USER_METADATA, self.user_metadata)
        self._write_yaml()

    # --- public API -----------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """The bag: its directory, or the ``.mcap`` file in single-file mode."""
        return self.bag_dir if self.bag_dir is not None else self.mcap_path

    @property
    def bytes_written(self) -> int:
        return self._pos

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def pending_messages(self) -> int:
        """Messages in the open chunk (not on disk yet)."""
        return self._chunk_messages

    def topic_counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for ch in self._unique_channels():
            out[ch.topic] = out.get(ch.topic, 0) + ch.count
        return out

    def add_topic(self, topic: str, msgtype: str, *,
                  offered_qos: Iterable[QoSProfile] = (), type_hash: str | None = None,
                  definition: str | None = None) -> int:
        """Declare a topic before its first message (optional: the first write declares it).

        ``offered_qos``: the profiles its publishers offer, stored for the player.
        ``definition``: the ``ros2msg`` text where the type's ``.msg`` is not installed.
        Returns the channel id. A topic already declared with this type keeps its first
        declaration.
        """
        self._check_open()
        topic = normalize_topic(topic)
        msgtype = normalize_type(msgtype)
        key = (topic, msgtype)
        if key in self._channels:
            return self._channels[key].id
        sid = self._schemas.get(msgtype)
        if sid is None:
            text = definition if definition is not None else msg_definition(msgtype)
            sid = len(self._schemas) + 1
            record = rec.schema(sid, msgtype, 'ros2msg', text.encode('utf-8'))
            self._schemas[msgtype] = sid
            self._schema_records.append(record)
            self._emit(record)
        profiles = list(offered_qos)
        digest = msg_type_hash(msgtype) if type_hash is None else type_hash
        meta = {'offered_qos_profiles': dump_profiles_yaml(profiles)}
        if digest:
            meta['topic_type_hash'] = digest
        cid = len(self._channels) + 1
        if cid > 0xFFFF:
            raise BagError(f'{self.path}: more than 65535 channels')
        record = rec.channel(cid, sid, topic, 'cdr', meta)
        self._channel_records.append(record)
        self._emit(record)
        self._channels[key] = _Channel(cid, TopicRecord(
            name=topic, msgtype=msgtype, type_hash=digest,
            offered_qos=dump_profiles(profiles)))
        self._yaml_dirty = True
        return cid

    def write(self, topic: str, msg: Any, t_ns: int, *,
              publish_time_ns: int | None = None) -> None:
        """Serialize ``msg`` (an rclpy message) and store it on ``topic`` at log time ``t_ns``."""
        ch = self._by_class.get((topic, type(msg)))
        if ch is None:
            msgtype = msgtype_of(msg)
            cid = self.add_topic(topic, msgtype)
            ch = self._channels[(normalize_topic(topic), msgtype)]
            assert ch.id == cid
            self._by_class[(topic, type(msg))] = ch
        data = serialize_message(msg)
        if self.reproducible:
            data = zero_padding(data, type(msg))
        self._add(ch, data, t_ns, publish_time_ns)

    def add_metadata(self, items: dict[str, Any]) -> None:
        """More key/value metadata, known only once recording started (the lockstep runner's
        start of control): the whole updated set is written as another ``rus_bag`` metadata
        record now; readers take the last record of a name (:attr:`rus_bag.BagReader.metadata`;
        a bag cut before it keeps the earlier set)."""
        self._check_open()
        self.user_metadata.update({str(k): _stringify(v) for k, v in items.items()})
        self._emit_metadata(USER_METADATA, dict(self.user_metadata))
        self._yaml_dirty = True

    def write_raw(self, topic: str, msgtype: str, data: bytes, t_ns: int,
                  publish_time_ns: int | None = None) -> None:
        """Store already-serialized CDR ``data`` of type ``msgtype`` on ``topic``."""
        key = (topic, msgtype)
        ch = self._by_name.get(key)
        if ch is None:
            self.add_topic(topic, msgtype)
            ch = self._channels[(normalize_topic(topic), normalize_type(msgtype))]
            self._by_name[key] = ch  # the caller's spelling finds it next time
        self._add(ch, data, t_ns, publish_time_ns)

    def flush_if_due(self, now_ns: int) -> bool:
        """Write the open chunk if its first message is ``chunk_duration_ns`` older than
        ``now_ns`` (a recorder calls this from a timer, so a quiet topic is on disk in time)."""
        if self._chunk_messages and now_ns - self._chunk_start >= self.chunk_duration_ns:
            self.flush()
            return True
        return False

    def flush(self) -> None:
        """Write the open chunk (if any) now."""
        self._check_open()
        self._finish_chunk()

    def close(self) -> None:
        """Finish the file: last chunk, data end, summary, footer; then ``metadata.yaml``."""
        if self._closed:
            return
        try:
            self._finish_chunk()
            rosbag2_meta = {'serialized_metadata': self._yaml_text()}
            self._emit_metadata('rosbag2', rosbag2_meta)
            self._emit(rec.data_end(0))
            self._write_summary()
            if self._fsync:
                os.fsync(self._file.fileno())
        except OSError as exc:
            raise BagError(f'{self.path}: cannot finish the bag: {exc}') from None
        finally:
            self._closed = True
            self._file.close()
        if self.bag_dir is not None:
            write_metadata_yaml(self.bag_dir, self._document())

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # --- internals ------------------------------------------------------------------------

    @staticmethod
    def _compressor(compression: str, level: int) -> Any:
        if compression == 'zstd':
            return zstandard.ZstdCompressor(level=level).compress
        if compression == 'lz4':
            try:
                import lz4.frame
            except ImportError:
                raise BagError("compression 'lz4' needs the lz4 package") from None
            return lz4.frame.compress
        return None

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(f'{self.path}: the bag is closed')

    def _emit(self, data: bytes | bytearray | memoryview) -> None:
        view = memoryview(data)
        try:
            while view:
                n = self._file.write(view)
                view = view[n:]
                self._pos += n
        except OSError as exc:
            raise BagError(f'{self.mcap_path}: write failed: {exc}') from None

    def _emit_metadata(self, name: str, items: dict[str, str]) -> None:
        record = rec.metadata(name, items)
        self._metadata_index.append(rec.metadata_index(self._pos, len(record), name))
        self._emit(record)

    def _add(self, ch: _Channel, data: bytes, t_ns: int, publish_time_ns: int | None) -> None:
        self._check_open()
        t = _ns('t_ns', t_ns)
        pub = t if publish_time_ns is None else _ns('publish_time_ns', publish_time_ns)
        if self._chunk_messages and (max(self._chunk_end, t) - min(self._chunk_start, t)
                                     >= self.chunk_duration_ns):
            self._finish_chunk()
        if not self._chunk_messages:
            self._chunk_start = self._chunk_end = t
        else:
            self._chunk_start = min(self._chunk_start, t)
            self._chunk_end = max(self._chunk_end, t)
        idx = self._index.get(ch.id)
        if idx is None:
            idx = self._index[ch.id] = []
        idx.append((t, len(self._buf)))
        self._buf += rec.message(ch.id, 0, t, pub, data)
        self._chunk_messages += 1
        ch.count += 1
        ch.record.count += 1
        self.message_count += 1
        self.start_ns = t if self.start_ns is None else min(self.start_ns, t)
        self.end_ns = t if self.end_ns is None else max(self.end_ns, t)
        if len(self._buf) >= self.chunk_bytes:
            self._finish_chunk()

    def _finish_chunk(self) -> None:
        if not self._chunk_messages:
            return
        raw = bytes(self._buf)
        name = '' if self.compression == 'none' else self.compression
        packed = self._compress(raw) if self._compress else raw
        chunk = rec.chunk(self._chunk_start, self._chunk_end, raw, name, packed)
        chunk_offset = self._pos
        index_offsets: dict[int, int] = {}
        parts = [chunk]
        pos = chunk_offset + len(chunk)
        for cid, entries in self._index.items():
            index_offsets[cid] = pos
            record = rec.message_index(cid, entries)
            parts.append(record)
            pos += len(record)
        self._chunk_index.append(rec.chunk_index(
            self._chunk_start, self._chunk_end, chunk_offset, len(chunk), index_offsets,
            pos - chunk_offset - len(chunk), name, len(packed), len(raw)))
        # One write: a kill leaves the chunk either whole or cut, never interleaved.
        self._emit(b''.join(parts))
        if self._fsync:
            os.fsync(self._file.fileno())
        self.chunk_count += 1
        self._buf = bytearray()
        self._index = {}
        self._chunk_messages = 0
        if self._yaml_dirty and self.bag_dir is not None:
            self._write_yaml()

    def _write_summary(self) -> None:
        summary_start = self._pos
        groups: list[tuple[int, bytes]] = [
            (rec.OP_SCHEMA, b''.join(self._schema_records)),
            (rec.OP_CHANNEL, b''.join(self._channel_records)),
            (rec.OP_STATISTICS, rec.statistics(
                self.message_count, len(self._schema_records), len(self._channel_records),
                len(self._metadata_index), self.chunk_count, self.start_ns or 0,
                self.end_ns or 0, {ch.id: ch.count for ch in self._unique_channels()})),
            (rec.OP_CHUNK_INDEX, b''.join(self._chunk_index)),
            (rec.OP_METADATA_INDEX, b''.join(self._metadata_index)),
        ]
        body = bytearray()
        offsets = bytearray()
        for opcode, data in groups:
            if data:
                offsets += rec.summary_offset(opcode, summary_start + len(body), len(data))
                body += data
        offset_start = summary_start + len(body)
        body += offsets
        footer_prefix = rec.RECORD_PREFIX.pack(rec.OP_FOOTER, rec.FOOTER.size) + \
            rec.FOOTER.pack(summary_start, offset_start, 0)[:16]
        crc = zlib.crc32(footer_prefix, zlib.crc32(body))
        footer = rec.record(rec.OP_FOOTER, rec.FOOTER.pack(summary_start, offset_start, crc))
        self._emit(bytes(body) + footer + rec.MAGIC)

    def _unique_channels(self) -> list[_Channel]:
        return sorted(self._channels.values(), key=lambda c: c.id)

    def _document(self) -> dict[str, Any]:
        files = [self.mcap_path.name]
        return metadata_document(files, [c.record for c in self._unique_channels()],
                                 self.start_ns, self.end_ns, self.user_metadata)

    def _yaml_text(self) -> str:
        import yaml
        return yaml.safe_dump(self._document()['rosbag2_bagfile_information'],
                              default_flow_style=False, sort_keys=False)

    def _write_yaml(self) -> None:
        if self.bag_dir is None:
            return
        try:
            write_metadata_yaml(self.bag_dir, self._document())
        except OSError as exc:
            raise BagError(f'{self.bag_dir}: cannot write metadata.yaml: {exc}') from None
        self._yaml_dirty = False
