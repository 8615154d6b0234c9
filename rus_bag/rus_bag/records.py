"""MCAP records: opcodes, encoders and decoders (https://mcap.dev/spec), plain ``struct``.

Only what the writer emits and the reader needs. Every record is ``opcode u8, length u64,
content``; strings are ``u32 length + UTF-8``, byte arrays ``u32`` or ``u64 length + bytes``, maps
``u32 byte length + entries``. All integers are little-endian. Decoders raise
:class:`RecordError` on content that does not parse (a cut or corrupt record).
"""

from __future__ import annotations

import struct
import zlib
from typing import NamedTuple

MAGIC = b'\x89MCAP0\r\n'

OP_HEADER = 0x01
OP_FOOTER = 0x02
OP_SCHEMA = 0x03
OP_CHANNEL = 0x04
OP_MESSAGE = 0x05
OP_CHUNK = 0x06
OP_MESSAGE_INDEX = 0x07
OP_CHUNK_INDEX = 0x08
OP_STATISTICS = 0x0B
OP_METADATA = 0x0C
OP_METADATA_INDEX = 0x0D
OP_SUMMARY_OFFSET = 0x0E
OP_DATA_END = 0x0F

RECORD_PREFIX = struct.Struct('<BQ')            # opcode, content length
MESSAGE_HEAD = struct.Struct('<HIQQ')           # channel id, sequence, log time, publish time
CHUNK_HEAD = struct.Struct('<QQQI')             # start, end, uncompressed size, uncompressed crc
FOOTER = struct.Struct('<QQI')                  # summary start, summary offset start, crc
_U16 = struct.Struct('<H')
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')


class RecordError(ValueError):
    """A record's content does not parse."""


# --- encoding -------------------------------------------------------------------------------

def record(opcode: int, content: bytes) -> bytes:
    return RECORD_PREFIX.pack(opcode, len(content)) + content


def string(text: str) -> bytes:
    raw = text.encode('utf-8')
    return _U32.pack(len(raw)) + raw


def string_map(items: dict[str, str]) -> bytes:
    body = b''.join(string(k) + string(v) for k, v in items.items())
    return _U32.pack(len(body)) + body


def header(profile: str, library: str) -> bytes:
    return record(OP_HEADER, string(profile) + string(library))


def schema(schema_id: int, name: str, encoding: str, data: bytes) -> bytes:
    return record(OP_SCHEMA, _U16.pack(schema_id) + string(name) + string(encoding)
                  + _U32.pack(len(data)) + data)


def channel(channel_id: int, schema_id: int, topic: str, message_encoding: str,
            metadata: dict[str, str]) -> bytes:
    return record(OP_CHANNEL, _U16.pack(channel_id) + _U16.pack(schema_id) + string(topic)
                  + string(message_encoding) + string_map(metadata))


def message(channel_id: int, sequence: int, log_time_ns: int, publish_time_ns: int,
            data: bytes) -> bytes:
    return (RECORD_PREFIX.pack(OP_MESSAGE, MESSAGE_HEAD.size + len(data))
            + MESSAGE_HEAD.pack(channel_id, sequence, log_time_ns, publish_time_ns) + data)


def chunk(start_ns: int, end_ns: int, uncompressed: bytes, compression: str,
          compressed: bytes) -> bytes:
    return record(OP_CHUNK, CHUNK_HEAD.pack(start_ns, end_ns, len(uncompressed),
                                            zlib.crc32(uncompressed))
                  + string(compression) + _U64.pack(len(compressed)) + compressed)


def message_index(channel_id: int, entries: list[tuple[int, int]]) -> bytes:
    body = b''.join(struct.pack('<QQ', t, off) for t, off in entries)
    return record(OP_MESSAGE_INDEX, _U16.pack(channel_id) + _U32.pack(len(body)) + body)


def chunk_index(start_ns: int, end_ns: int, chunk_offset: int, chunk_length: int,
                index_offsets: dict[int, int], index_length: int, compression: str,
                compressed_size: int, uncompressed_size: int) -> bytes:
    offsets = b''.join(struct.pack('<HQ', cid, off) for cid, off in index_offsets.items())
    return record(OP_CHUNK_INDEX, struct.pack('<QQQQ', start_ns, end_ns, chunk_offset,
                                              chunk_length)
                  + _U32.pack(len(offsets)) + offsets + _U64.pack(index_length)
                  + string(compression) + _U64.pack(compressed_size)
                  + _U64.pack(uncompressed_size))


def metadata(name: str, items: dict[str, str]) -> bytes:
    return record(OP_METADATA, string(name) + string_map(items))


def metadata_index(offset: int, length: int, name: str) -> bytes:
    return record(OP_METADATA_INDEX, _U64.pack(offset) + _U64.pack(length) + string(name))


def statistics(message_count: int, schema_count: int, channel_count: int, metadata_count: int,
               chunk_count: int, start_ns: int, end_ns: int,
               channel_counts: dict[int, int]) -> bytes:
    counts = b''.join(struct.pack('<HQ', cid, n) for cid, n in channel_counts.items())
    return record(OP_STATISTICS, struct.pack('<QHIIIIQQ', message_count, schema_count,
                                             channel_count, 0, metadata_count, chunk_count,
                                             start_ns, end_ns)
                  + _U32.pack(len(counts)) + counts)


def summary_offset(group_opcode: int, start: int, length: int) -> bytes:
    return record(OP_SUMMARY_OFFSET, struct.pack('<BQQ', group_opcode, start, length))


def data_end(crc: int = 0) -> bytes:
    return record(OP_DATA_END, _U32.pack(crc))


# --- decoding -------------------------------------------------------------------------------

class Cursor:
    """Reads fields from one record's content; any overrun is a :class:`RecordError`."""

    __slots__ = ('buf', 'pos')

    def __init__(self, buf: bytes | memoryview, pos: int = 0) -> None:
        self.buf = buf
        self.pos = pos

    def take(self, n: int) -> bytes:
        end = self.pos + n
        if n < 0 or end > len(self.buf):
            raise RecordError(f'field of {n} bytes runs past the record')
        out = bytes(self.buf[self.pos:end])
        self.pos = end
        return out

    def unpack(self, fmt: struct.Struct) -> tuple:
        if self.pos + fmt.size > len(self.buf):
            raise RecordError('record too short')
        out = fmt.unpack_from(self.buf, self.pos)
        self.pos += fmt.size
        return out

    def u16(self) -> int:
        return self.unpack(_U16)[0]

    def u32(self) -> int:
        return self.unpack(_U32)[0]

    def u64(self) -> int:
        return self.unpack(_U64)[0]

    def string(self) -> str:
        try:
            return self.take(self.u32()).decode('utf-8')
        except UnicodeDecodeError as exc:
            raise RecordError(f'string is not UTF-8: {exc}') from None

    def string_map(self) -> dict[str, str]:
        size = self.u32()
        end = self.pos + size
        if end > len(self.buf):
            raise RecordError('map runs past the record')
        out = {}
        while self.pos < end:
            key = self.string()
            out[key] = self.string()
        if self.pos != end:
            raise RecordError('map entries overrun the map')
        return out


class SchemaRecord(NamedTuple):
    id: int
    name: str
    encoding: str
    data: bytes


class ChannelRecord(NamedTuple):
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]


class ChunkHead(NamedTuple):
    """A chunk record's fields before its compressed records; ``data_offset`` is relative."""

    start_ns: int
    end_ns: int
    uncompressed_size: int
    uncompressed_crc: int
    compression: str
    compressed_size: int
    data_offset: int


def parse_schema(content: bytes) -> SchemaRecord:
    c = Cursor(content)
    sid = c.u16()
    name, encoding = c.string(), c.string()
    return SchemaRecord(sid, name, encoding, c.take(c.u32()))


def parse_channel(content: bytes) -> ChannelRecord:
    c = Cursor(content)
    cid, sid = c.u16(), c.u16()
    topic, encoding = c.string(), c.string()
    return ChannelRecord(cid, sid, topic, encoding, c.string_map())


def parse_metadata(content: bytes) -> tuple[str, dict[str, str]]:
    c = Cursor(content)
    return c.string(), c.string_map()


def parse_chunk_head(content: bytes | memoryview) -> ChunkHead:
    """The fixed part of a chunk record; ``content`` may stop anywhere after it."""
    c = Cursor(content)
    start, end, size, crc = c.unpack(CHUNK_HEAD)
    compression = c.string()
    compressed_size = c.u64()
    return ChunkHead(start, end, size, crc, compression, compressed_size, c.pos)


def parse_footer(content: bytes) -> tuple[int, int, int]:
    if len(content) != FOOTER.size:
        raise RecordError(f'footer of {len(content)} bytes, expected {FOOTER.size}')
    return FOOTER.unpack(content)
