"""Zero the alignment padding of a serialized ROS 2 message (CDR, XCDR1 little/big endian).

``rclpy.serialization.serialize_message`` leaves the padding bytes CDR inserts before an aligned
field (after a string, before a float64) as whatever the buffer held: two serializations of
equal messages can differ in those bytes. A writer that must be reproducible (the lockstep
runner: the same seed gives a byte-identical bag) zeroes them; the message decodes the same.

The walk follows the rclpy class's ``get_fields_and_field_types()`` (the IDL types): primitives
aligned to their size (relative to the end of the 4-byte encapsulation header), strings and
sequences as a 4-aligned uint32 count, then their elements; nested messages field by field.
"""

from __future__ import annotations

import importlib
import re

from rus_bag.errors import BagError

_PRIMITIVE = {
    'boolean': 1, 'octet': 1, 'char': 1, 'byte': 1, 'uint8': 1, 'int8': 1,
    'int16': 2, 'uint16': 2, 'wchar': 2,
    'int32': 4, 'uint32': 4, 'float': 4,
    'int64': 8, 'uint64': 8, 'double': 8, 'long double': 8,
}
_SEQUENCE = re.compile(r'^sequence<(.+?)(?:, *\d+)?>$')
_ARRAY = re.compile(r'^(.+)\[(\d+)\]$')
_STRING = re.compile(r'^w?string(?:<=\d+)?$')

# A class compiles to a flat program: ('block', sizes) runs of primitives (their padding depends
# only on the start offset mod 8, so it is computed once per residue), ('string', unit),
# ('sequence', element program or primitive size), ('array', count, element program).
_PROGRAMS: dict[type, list[tuple]] = {}
_BLOCKS: dict[tuple[tuple[int, ...], int], tuple[tuple[tuple[int, int], ...], int]] = {}


def _element(idl: str, out: list[tuple]) -> None:
    """Append the program of one field of IDL type ``idl`` to ``out``."""
    if idl in _PRIMITIVE:
        size = _PRIMITIVE[idl]
        if out and out[-1][0] == 'block':
            out[-1] = ('block', out[-1][1] + (size,))
        else:
            out.append(('block', (size,)))
        return
    if _STRING.match(idl):
        out.append(('string', 2 if idl.startswith('w') else 1))
        return
    m = _SEQUENCE.match(idl)
    if m:
        inner = m.group(1)
        if inner in _PRIMITIVE:
            out.append(('sequence', _PRIMITIVE[inner]))
        else:
            sub: list[tuple] = []
            _element(inner, sub)
            out.append(('sequence', sub))
        return
    m = _ARRAY.match(idl)
    if m:
        inner, count = m.group(1), int(m.group(2))
        if inner in _PRIMITIVE:
            for _ in range(count):
                _element(inner, out)
        else:
            sub = []
            _element(inner, sub)
            out.append(('array', count, sub))
        return
    if '/' in idl:
        for op in _program(_message_class(idl)):
            if op[0] == 'block' and out and out[-1][0] == 'block':
                out[-1] = ('block', out[-1][1] + op[1])
            else:
                out.append(op)
        return
    raise BagError(f'cdr: unsupported IDL type {idl!r}')


def _message_class(idl: str) -> type:
    pkg, name = idl.split('/')[0], idl.split('/')[-1]
    try:
        return getattr(importlib.import_module(f'{pkg}.msg'), name)
    except (ImportError, AttributeError) as exc:
        raise BagError(f'cdr: message type {idl} is not installed: {exc}') from None


def _program(cls: type) -> list[tuple]:
    prog = _PROGRAMS.get(cls)
    if prog is None:
        prog = []
        for t in cls.get_fields_and_field_types().values():
            _element(t, prog)
        _PROGRAMS[cls] = prog
    return prog


def _block(sizes: tuple[int, ...], residue: int) -> tuple[tuple[tuple[int, int], ...], int]:
    """Padding ranges (relative) and length of a run of primitives starting at ``residue``
    (offset - 4, mod 8)."""
    key = (sizes, residue)
    got = _BLOCKS.get(key)
    if got is None:
        pads: list[tuple[int, int]] = []
        off = residue
        for size in sizes:
            rem = off % size
            if rem:
                pads.append((off - residue, off - residue + size - rem))
                off += size - rem
            off += size
        got = (tuple(pads), off - residue)
        _BLOCKS[key] = got
    return got


def _run(prog: list[tuple], data: memoryview, offset: int, pads: list, endian: str) -> int:
    for op in prog:
        kind = op[0]
        if kind == 'block':
            rel, length = _block(op[1], (offset - 4) % 8)
            for a, b in rel:
                pads.append((offset + a, offset + b))
            offset += length
        elif kind == 'string':
            offset = _align(offset, 4, pads)
            offset += 4 + op[1] * _u32(data, offset, endian)
        elif kind == 'sequence':
            offset = _align(offset, 4, pads)
            n = _u32(data, offset, endian)
            offset += 4
            if isinstance(op[1], int):              # primitives: one alignment, then packed
                if n:
                    offset = _align(offset, op[1], pads) + n * op[1]
            else:
                for _ in range(n):
                    offset = _run(op[1], data, offset, pads, endian)
        else:                                        # array of non-primitives
            for _ in range(op[1]):
                offset = _run(op[2], data, offset, pads, endian)
    return offset


def _align(offset: int, size: int, pads: list) -> int:
    rem = (offset - 4) % size
    if rem:
        end = offset + size - rem
        pads.append((offset, end))
        return end
    return offset


_LAYOUTS: dict[tuple, tuple[tuple[tuple[int, int], ...], int]] = {}
_COUNT_AT: dict[type, int | None] = {}


def _count_offset(cls: type, prog: list[tuple]) -> int | None:
    """Where the count of a program's first string or sequence lies (its prefix is fixed), or
    None if it has none."""
    if cls not in _COUNT_AT:
        offset, at = 4, None
        for op in prog:
            if op[0] == 'block':
                offset += _block(op[1], (offset - 4) % 8)[1]
            elif op[0] in ('string', 'sequence'):
                at = _align(offset, 4, [])
                break
            else:
                break
        _COUNT_AT[cls] = at
    return _COUNT_AT[cls]


def _variable(prog: list[tuple]) -> int:
    """How many strings and sequences a program holds (an array of structs counts as many)."""
    n = 0
    for op in prog:
        if op[0] in ('string', 'sequence'):
            n += 2 if op[0] == 'sequence' and not isinstance(op[1], int) else 1
        elif op[0] == 'array':
            n += 2 * _variable(op[2]) if _variable(op[2]) else 0
    return n


def _u32(data: memoryview, offset: int, endian: str) -> int:
    return int.from_bytes(data[offset:offset + 4], endian)


def zero_padding(data: bytes, cls: type) -> bytes:
    """``data`` (a CDR-serialized ``cls``) with every padding byte set to 0.

    ``BagError`` when the data is too short for the layout the type implies."""
    if len(data) < 4:
        raise BagError('cdr: shorter than the encapsulation header')
    endian = 'little' if data[1] & 1 else 'big'
    prog = _program(cls)
    # With at most one string or sequence, its count (at a fixed offset) fixes the layout.
    key = None
    if _variable(prog) <= 1:
        at = _count_offset(cls, prog)
        key = (cls, endian, len(data), -1 if at is None or at + 4 > len(data)
               else _u32(memoryview(data), at, endian))
    cached = _LAYOUTS.get(key) if key is not None else None
    if cached is None:
        pads: list[tuple[int, int]] = []
        offset = _run(prog, memoryview(data), 4, pads, endian)
        if key is not None and offset <= len(data):
            _LAYOUTS[key] = (tuple(pads), offset)
    else:
        pads, offset = cached
    if offset > len(data):
        raise BagError(f'cdr: {cls.__name__} needs {offset} bytes, the data has {len(data)}')
    if not pads and len(data) == offset:
        return data
    out = bytearray(data)
    for a, b in pads:
        out[a:b] = bytes(b - a)
    # CDR may pad the end to a multiple of 4; those bytes are padding too.
    if len(out) > offset:
        out[offset:] = bytes(len(out) - offset)
    return bytes(out)
