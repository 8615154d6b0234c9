"""BagReader / read_bag: messages of a bag in log-time order, one chunk in memory at a time.

The reader parses MCAP itself instead of trusting an index, so a bag whose writer died reads
as far as it is valid. Opening a file scans its record headers (not the compressed data):
schemas, channels and metadata are read, and each chunk is noted with its time range and
position. The scan stops at the footer, or at the first record that runs past the end of the
file or does not parse: everything before that point is read. A chunk cut by the end of the file
is decompressed as far as it goes and its complete messages are kept. A complete chunk whose
data fails its size or CRC check is skipped and counted. :attr:`BagReader.report` then says how
far the reading got (:class:`ReadReport`).

Iteration merges the chunks by log time (a chunk is decompressed when the merge reaches its
start time), so memory holds the chunks that overlap in time: one, for bags this library writes
in time order. Topic names are absolute (``/us/features``); filters may be given either way.
"""

from __future__ import annotations

import functools
import heapq
import importlib
import logging
import os
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO, NamedTuple

import zstandard

from rus_bag import records as rec
from rus_bag.errors import BagError
from rus_bag.layout import USER_METADATA, bag_files, normalize_topic
from rus_bag.msgdefs import split_type

log = logging.getLogger('rus_bag')

_OP_NAMES = {rec.OP_HEADER: 'header', rec.OP_FOOTER: 'footer', rec.OP_SCHEMA: 'schema',
             rec.OP_CHANNEL: 'channel', rec.OP_MESSAGE: 'message', rec.OP_CHUNK: 'chunk',
             rec.OP_MESSAGE_INDEX: 'message index', rec.OP_CHUNK_INDEX: 'chunk index',
             rec.OP_STATISTICS: 'statistics', rec.OP_METADATA: 'metadata',
             rec.OP_METADATA_INDEX: 'metadata index', rec.OP_SUMMARY_OFFSET: 'summary offset',
             rec.OP_DATA_END: 'data end'}
_PREFIX = rec.RECORD_PREFIX.size
_MSG_HEAD = rec.MESSAGE_HEAD.size


@functools.cache
def message_class(msgtype: str) -> Any:
    """The rclpy message class of ``'pkg/msg/Type'`` (imported on first use).

    What ``rosidl_runtime_py.utilities.get_message`` does; that package is not among the PyPI
    wheels of this venv.
    """
    try:
        pkg, name = split_type(msgtype)
        return getattr(importlib.import_module(f'{pkg}.msg'), name)
    except (AttributeError, ImportError, BagError) as exc:
        raise BagError(f'message type {msgtype} is not installed: {exc}') from None


class BagMessage(NamedTuple):
    """One stored message: its topic (absolute), type (``pkg/msg/Type``), log and publish time
    (integer ns) and CDR bytes."""

    topic: str
    msgtype: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes

    def message(self) -> Any:
        """The deserialized rclpy message."""
        from rclpy.serialization import deserialize_message
        return deserialize_message(self.data, message_class(self.msgtype))


@dataclass(frozen=True)
class ReadReport:
    """How far a read got. ``messages``: messages yielded (after filters). ``truncated``: a file
    ended before its footer (a crashed or still-open writer) or has unreadable data.
    ``error``: what stopped the reading or was skipped, ``''`` for a clean bag.
    ``last_log_time_ns``: the latest log time yielded. ``valid_bytes``: bytes of the files that
    parsed; ``corrupt_chunks``: complete chunks skipped for failing their checks, or missing
    from the data section though the summary lists them. ``problems``: the entries of
    ``error``, one per damaged or skipped part."""

    messages: int
    truncated: bool
    error: str
    last_log_time_ns: int | None
    valid_bytes: int = 0
    corrupt_chunks: int = 0
    problems: tuple[str, ...] = ()

    @property
    def intact(self) -> bool:
        """Every file closed and nothing in it damaged, skipped or repaired."""
        return not self.truncated and not self.error


class _Group(NamedTuple):
    """A chunk (or one message outside any chunk) found by the scan."""

    start_ns: int
    end_ns: int
    order: int
    offset: int              # file offset of the compressed records (or the message content)
    size: int                # bytes available there
    compression: str | None  # None: a single message record outside chunks
    uncompressed_size: int
    crc: int
    partial: bool            # cut by the end of the file


class _Channel(NamedTuple):
    id: int
    topic: str
    msgtype: str
    metadata: dict[str, str]


class McapScan:
    """The scan of one MCAP file: its schemas, channels, chunks and how it ends."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.schemas: dict[int, str] = {}
        self.channels: dict[int, _Channel] = {}
        self.groups: list[_Group] = []
        self.metadata: dict[str, dict[str, str]] = {}
        self.statistics: dict[int, int] | None = None
        self.complete = False
        self.problem = ''
        self.notes: list[str] = []
        self.valid_bytes = 0
        self.chunk_records = 0          # chunk records the scan found
        self.indexed_chunks = 0         # chunk index records in the summary
        self.lost_chunks = 0            # listed in the summary, not found: a damaged header
        self._summary_records: list[tuple[int, bytes]] = []
        try:
            with open(path, 'rb') as f:
                self.size = os.fstat(f.fileno()).st_size
                self._scan(f)
        except OSError as exc:
            raise BagError(f'{path}: cannot read: {exc}') from None

    # The schema/channel records found in chunks while reading also land here.
    def add_schema(self, content: bytes) -> None:
        s = rec.parse_schema(content)
        if s.encoding not in ('ros2msg', 'ros2idl', ''):
            return
        self.schemas[s.id] = s.name

    def add_channel(self, content: bytes) -> None:
        c = rec.parse_channel(content)
        if c.id in self.channels:
            return
        msgtype = self.schemas.get(c.schema_id, '')
        self.channels[c.id] = _Channel(c.id, c.topic, msgtype, c.metadata)

    def _scan(self, f: BinaryIO) -> None:
        head = f.read(len(rec.MAGIC))
        if head != rec.MAGIC:
            if len(head) < len(rec.MAGIC) and rec.MAGIC.startswith(head):
                self.problem = f'{self.path}: cut after {len(head)} bytes (no MCAP header)'
                return
            raise BagError(f'{self.path}: not an MCAP file (bad magic bytes)')
        pos = len(rec.MAGIC)
        in_summary = False
        while True:
            self.valid_bytes = pos
            if pos == self.size:
                self.problem = (f'{self.path}: ends at byte {pos} without a footer '
                                '(the writer did not close it)')
                return
            prefix = f.read(_PREFIX)
            if len(prefix) < _PREFIX:
                self.problem = f'{self.path}: cut inside a record header at byte {pos}'
                return
            op, length = rec.RECORD_PREFIX.unpack(prefix)
            name = _OP_NAMES.get(op, f'opcode 0x{op:02x}')
            body = pos + _PREFIX
            if body + length > self.size:
                where = f'cut inside a {name} record at byte {pos} of {self.size}'
                if op == rec.OP_CHUNK:
                    self._partial_chunk(f, body, pos)
                    where += ' (its complete messages are kept)'
                elif in_summary:
                    where += ' (in the summary: every message is present)'
                self.problem = f'{self.path}: {where}'
                return
            try:
                if op == rec.OP_CHUNK:
                    h = rec.parse_chunk_head(f.read(min(length, 4096)))
                    if h.data_offset + h.compressed_size != length:
                        raise rec.RecordError('chunk length does not match its data')
                    self.groups.append(_Group(h.start_ns, h.end_ns, len(self.groups),
                                              body + h.data_offset, h.compressed_size,
                                              h.compression, h.uncompressed_size,
                                              h.uncompressed_crc, False))
                    self.chunk_records += 1
                elif op == rec.OP_CHUNK_INDEX:
                    self.indexed_chunks += 1
                elif op == rec.OP_MESSAGE and not in_summary:
                    content = f.read(min(length, _MSG_HEAD))
                    if len(content) < _MSG_HEAD:
                        raise rec.RecordError('message record too short')
                    t = rec.MESSAGE_HEAD.unpack(content)[2]
                    self.groups.append(_Group(t, t, len(self.groups), body, length, None,
                                              length, 0, False))
                elif op in (rec.OP_SCHEMA, rec.OP_CHANNEL):
                    content = f.read(length)
                    if in_summary:
                        self._summary_records.append((op, content))
                    (self.add_schema if op == rec.OP_SCHEMA else self.add_channel)(content)
                elif op == rec.OP_METADATA:
                    key, items = rec.parse_metadata(f.read(length))
                    self.metadata[key] = items
                elif op == rec.OP_STATISTICS:
                    self.statistics = _parse_statistics(f.read(length))
                elif op == rec.OP_DATA_END:
                    in_summary = True
                elif op == rec.OP_FOOTER:
                    summary_start, _, crc = rec.parse_footer(f.read(length))
                    self._trust_summary(f, summary_start, body + 16, crc)
                    f.seek(body + length)
                    tail = f.read(len(rec.MAGIC))
                    if tail != rec.MAGIC:
                        self.valid_bytes = body + length
                        self.problem = (f'{self.path}: footer at byte {pos} is not followed by '
                                        'the closing magic bytes')
                        return
                    self.valid_bytes = self.size
                    self.complete = True
                    self._check_chunk_count()
                    if body + length + len(tail) != self.size:
                        self.problem = f'{self.path}: data after the closing magic bytes'
                    return
            except rec.RecordError as exc:
                self.problem = f'{self.path}: {name} record at byte {pos} is corrupt ({exc})'
                return
            pos = body + length
            f.seek(pos)

    def _check_chunk_count(self) -> None:
        """A chunk whose record header is damaged (its opcode turned into another, or a
        length before it that skips it) is passed over by the scan like any record it does not
        read; the summary's chunk index says it was there."""
        if self.indexed_chunks > self.chunk_records:
            self.lost_chunks = self.indexed_chunks - self.chunk_records
            self.notes.append(f'{self.path}: the summary lists {self.indexed_chunks} chunks, the '
                              f'data section holds {self.chunk_records}: {self.lost_chunks} '
                              'chunk(s) with a damaged record header and their messages missing')

    def _trust_summary(self, f: BinaryIO, summary_start: int, crc_end: int, crc: int) -> None:
        """Schema and channel records outside chunks carry no CRC of their own; the summary's
        copies are covered by the footer's CRC. When it checks out, a data-section record that
        differs from the summary's (a damaged topic name or type) is replaced by it."""
        if not crc or not self._summary_records or not 0 < summary_start < crc_end:
            return
        f.seek(summary_start)
        if zlib.crc32(f.read(crc_end - summary_start)) != crc:
            self.notes.append(f'{self.path}: the summary fails its CRC; its schema and channel '
                              'records were not used to check the data section')
            return
        schemas, channels = dict(self.schemas), dict(self.channels)
        for op, content in self._summary_records:
            if op == rec.OP_SCHEMA:
                sc = rec.parse_schema(content)
                if sc.encoding in ('ros2msg', 'ros2idl', ''):
                    schemas[sc.id] = sc.name
        for op, content in self._summary_records:
            if op == rec.OP_CHANNEL:
                c = rec.parse_channel(content)
                channels[c.id] = _Channel(c.id, c.topic, schemas.get(c.schema_id, ''),
                                          c.metadata)
        fixed = sorted(cid for cid, ch in channels.items() if self.channels.get(cid) != ch)
        fixed += sorted(sid for sid, name in schemas.items() if self.schemas.get(sid) != name)
        if fixed:
            self.notes.append(f'{self.path}: {len(fixed)} damaged schema/channel record(s) in '
                              "the data section replaced by the summary's (CRC-checked) copies")
        self.schemas, self.channels = schemas, channels

    def _partial_chunk(self, f: BinaryIO, body: int, pos: int) -> None:
        f.seek(body)
        try:
            h = rec.parse_chunk_head(f.read(min(self.size - body, 4096)))
        except rec.RecordError:
            return
        start = body + h.data_offset
        if start < self.size:
            self.groups.append(_Group(h.start_ns, h.end_ns, len(self.groups), start,
                                      self.size - start, h.compression, h.uncompressed_size,
                                      h.uncompressed_crc, True))


def _parse_statistics(content: bytes) -> dict[int, int]:
    c = rec.Cursor(content)
    c.take(8 + 2 + 4 + 4 + 4 + 4 + 8 + 8)
    size = c.u32()
    end = c.pos + size
    counts: dict[int, int] = {}
    while c.pos < end:
        cid = c.u16()
        counts[cid] = c.u64()
    return counts


def _decompress(compression: str, data: bytes, partial: bool) -> bytes:
    if compression == '':
        return data
    if compression == 'zstd':
        # A streaming decompressor also returns what a cut frame holds so far.
        return zstandard.ZstdDecompressor().decompressobj().decompress(data)
    if compression == 'lz4':
        import lz4.frame
        if partial:
            return lz4.frame.LZ4FrameDecompressor().decompress(data)
        return lz4.frame.decompress(data)
    raise ValueError(f'unsupported chunk compression {compression!r}')


class _Run:
    """Counters of one pass over the messages."""

    def __init__(self) -> None:
        self.messages = 0
        self.last: int | None = None
        self.corrupt = 0
        self.notes: list[str] = []


class BagReader:
    """A bag opened for reading: ``path`` is a bag directory or an ``.mcap`` file.

    Raises :class:`BagError` (naming the path) for a missing path, a directory without MCAP
    files, or a file that is not MCAP. Nothing else: damage inside a file ends or skips the
    reading and is described by :attr:`report`.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.files = bag_files(self.path)
        self.scans = [McapScan(p) for p in self.files]
        self._run = _Run()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        return None

    @property
    def truncated(self) -> bool:
        """Some file has no valid footer (the writer died or has not finished)."""
        return any(not s.complete for s in self.scans)

    @property
    def topics(self) -> dict[str, str]:
        """Topic -> message type of the channels known so far (every channel this library's
        writer declared; a foreign file's in-chunk channels appear once read)."""
        return {c.topic: c.msgtype for s in self.scans for c in s.channels.values()}

    @property
    def channel_metadata(self) -> dict[str, dict[str, str]]:
        """Topic -> channel metadata (``offered_qos_profiles``, ``topic_type_hash``)."""
        return {c.topic: c.metadata for s in self.scans for c in s.channels.values()}

    @property
    def metadata(self) -> dict[str, str]:
        """The key/value metadata given to :class:`rus_bag.BagWriter` (``rus_bag`` record)."""
        out: dict[str, str] = {}
        for s in self.scans:
            out.update(s.metadata.get(USER_METADATA, {}))
        return out

    @property
    def start_time_ns(self) -> int | None:
        starts = [g.start_ns for s in self.scans for g in s.groups]
        return min(starts) if starts else None

    @property
    def end_time_ns(self) -> int | None:
        """Latest log time the chunk headers claim (a cut chunk may hold less)."""
        ends = [g.end_ns for s in self.scans for g in s.groups]
        return max(ends) if ends else None

    @property
    def report(self) -> ReadReport:
        """The last (or current) pass of :meth:`messages`."""
        r = self._run
        problems = [s.problem for s in self.scans if s.problem]
        problems += [n for s in self.scans for n in s.notes]
        problems += r.notes
        corrupt = r.corrupt + sum(s.lost_chunks for s in self.scans)
        return ReadReport(
            messages=r.messages, truncated=self.truncated or corrupt > 0,
            error='; '.join(problems), last_log_time_ns=r.last,
            valid_bytes=sum(s.valid_bytes for s in self.scans), corrupt_chunks=corrupt,
            problems=tuple(problems))

    @property
    def chunk_count(self) -> int:
        """Chunks of the files: those the scan found (a cut one too) and those the summary
        lists but a damaged record header hid."""
        return sum(sum(g.compression is not None for g in s.groups) + s.lost_chunks
                   for s in self.scans)

    @property
    def summary_message_count(self) -> int | None:
        """The message count the writer put in the files' statistics records (``None`` when a
        file has none: not closed, or a foreign writer). A claim, not what can be read."""
        if any(s.statistics is None for s in self.scans):
            return None
        return sum(sum(s.statistics.values()) for s in self.scans)

    def messages(self, topics: Iterable[str] | None = None, *, start_ns: int | None = None,
                 stop_ns: int | None = None) -> Iterator[BagMessage]:
        """Messages on ``topics`` (all if None) with ``start_ns <= log time < stop_ns``, in
        log-time order (ties in file order), file after file."""
        wanted = None if topics is None else {normalize_topic(t) for t in topics}
        self._run = run = _Run()
        for scan in self.scans:
            yield from self._file_messages(scan, wanted, start_ns, stop_ns, run)

    def _file_messages(self, scan: McapScan, wanted: set[str] | None, start_ns: int | None,
                       stop_ns: int | None, run: _Run) -> Iterator[BagMessage]:
        # A chunk header's times are not covered by its CRC. One that contradicts itself
        # (start after end) is read first, so its messages still come out in order.
        groups = []
        for g in scan.groups:
            if g.start_ns > g.end_ns:
                run.notes.append(f'{scan.path}: chunk at byte {g.offset} has start time after '
                                 'end time; read first, whatever its times')
                g = g._replace(start_ns=-1, end_ns=2**64)
            if (start_ns is None or g.end_ns >= start_ns) \
                    and (stop_ns is None or g.start_ns < stop_ns):
                groups.append(g)
        groups.sort(key=lambda g: (g.start_ns, g.order))
        loaded: set[int] = set()
        heap: list[tuple[int, int, int, BagMessage]] = []
        try:
            f = open(scan.path, 'rb')
        except OSError as exc:
            raise BagError(f'{scan.path}: cannot read: {exc}') from None
        with f:
            gi = 0
            while True:
                if gi < len(groups) and (not heap or groups[gi].start_ns <= heap[0][0]):
                    g = groups[gi]
                    gi += 1
                    loaded.add(g.order)
                    late = 0
                    for k, m in enumerate(self._load(f, scan, g, loaded, run)):
                        if (wanted is None or m.topic in wanted) \
                                and (start_ns is None or m.log_time_ns >= start_ns) \
                                and (stop_ns is None or m.log_time_ns < stop_ns):
                            if run.last is not None and m.log_time_ns < run.last:
                                late += 1              # its header claimed a later start
                                continue
                            heapq.heappush(heap, (m.log_time_ns, g.order, k, m))
                    if late:
                        run.notes.append(f'{scan.path}: chunk at byte {g.offset} starts before '
                                         f'its header says; {late} messages older than ones '
                                         'already read skipped')
                    continue
                if not heap:
                    return
                m = heapq.heappop(heap)[3]
                run.messages += 1
                run.last = m.log_time_ns if run.last is None else max(run.last, m.log_time_ns)
                yield m

    def _records(self, f: BinaryIO, scan: McapScan, g: _Group,
                 run: _Run) -> tuple[bytes, bool]:
        """The uncompressed records of a group and whether they may end mid-record."""
        f.seek(g.offset)
        data = f.read(g.size)
        if g.compression is None:
            return rec.RECORD_PREFIX.pack(rec.OP_MESSAGE, len(data)) + data, False
        try:
            raw = _decompress(g.compression, data, g.partial)
        except Exception as exc:  # zstd/lz4 raise their own error types on corrupt data
            if not g.partial:
                run.corrupt += 1
                run.notes.append(f'{scan.path}: chunk at byte {g.offset} skipped: {exc}')
            return b'', True
        if not g.partial and (len(raw) != g.uncompressed_size
                              or (g.crc and zlib.crc32(raw) != g.crc)):
            run.corrupt += 1
            run.notes.append(f'{scan.path}: chunk at byte {g.offset} skipped: '
                             'size or CRC check failed')
            return b'', True
        return raw, g.partial

    def _load(self, f: BinaryIO, scan: McapScan, g: _Group, loaded: set[int],
              run: _Run) -> list[BagMessage]:
        raw, partial = self._records(f, scan, g, run)
        out: list[BagMessage] = []
        view = memoryview(raw)
        pos, n = 0, len(raw)
        unpack_prefix = rec.RECORD_PREFIX.unpack_from
        unpack_head = rec.MESSAGE_HEAD.unpack_from
        channels = scan.channels
        broken = False
        while pos + _PREFIX <= n:
            op, length = unpack_prefix(raw, pos)
            body = pos + _PREFIX
            end = body + length
            if end > n:
                break                          # the cut end of a partial chunk
            try:
                if op == rec.OP_MESSAGE:
                    if length < _MSG_HEAD:
                        raise rec.RecordError('message record too short')
                    cid, _seq, t, pub = unpack_head(raw, body)
                    ch = channels.get(cid)
                    if ch is None:
                        self._harvest(f, scan, g, loaded, run)
                        ch = channels.get(cid)
                    if ch is None:
                        run.notes.append(f'{scan.path}: message on unknown channel {cid} '
                                         'skipped')
                    else:
                        out.append(BagMessage(ch.topic, ch.msgtype, t, pub,
                                              bytes(view[body + _MSG_HEAD:end])))
                elif op == rec.OP_SCHEMA:
                    scan.add_schema(bytes(view[body:end]))
                elif op == rec.OP_CHANNEL:
                    scan.add_channel(bytes(view[body:end]))
            except rec.RecordError as exc:
                run.notes.append(f'{scan.path}: record in the chunk at byte {g.offset} is '
                                 f'corrupt ({exc}); rest of the chunk skipped')
                broken = True
                break
            pos = end
        if not partial and not broken and pos != n:
            run.notes.append(f'{scan.path}: chunk at byte {g.offset} ends mid-record')
        return out

    def _harvest(self, f: BinaryIO, scan: McapScan, g: _Group, loaded: set[int],
                 run: _Run) -> None:
        """Schemas and channels from chunks earlier in the file that the merge has not loaded
        yet (a foreign writer may declare a channel in a chunk that starts later in time)."""
        here = f.tell()
        for other in scan.groups:
            if other.order >= g.order:
                break
            if other.order in loaded or other.compression is None:
                continue
            raw, _ = self._records(f, scan, other, run)
            pos = 0
            while pos + _PREFIX <= len(raw):
                op, length = rec.RECORD_PREFIX.unpack_from(raw, pos)
                end = pos + _PREFIX + length
                if end > len(raw):
                    break
                try:
                    if op == rec.OP_SCHEMA:
                        scan.add_schema(raw[pos + _PREFIX:end])
                    elif op == rec.OP_CHANNEL:
                        scan.add_channel(raw[pos + _PREFIX:end])
                except rec.RecordError:
                    break
                pos = end
        f.seek(here)


def read_bag(path: str | os.PathLike, topics: Iterable[str] | None = None, *,
             start_ns: int | None = None, stop_ns: int | None = None) -> Iterator[BagMessage]:
    """Generator over a bag's messages in log-time order (see :meth:`BagReader.messages`).

    A truncated or damaged bag yields what is valid and logs one warning (logger ``rus_bag``)
    with the report at the end; use :class:`BagReader` to get the report as a value.
    """
    reader = BagReader(path)           # a missing or non-bag path raises here, not on next()

    def generate() -> Iterator[BagMessage]:
        yield from reader.messages(topics, start_ns=start_ns, stop_ns=stop_ns)
        report = reader.report
        if not report.intact:
            log.warning('%s: read %d messages up to log time %s ns; %s', path,
                        report.messages, report.last_log_time_ns, report.error)

    return generate()
