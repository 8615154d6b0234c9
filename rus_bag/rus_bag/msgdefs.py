"""Message definitions for bag schemas: the ``ros2msg`` text rosbag2 and Foxglove use.

The complete definition of ``pkg/msg/Type`` is written exactly as rosbag2 writes it
(``rosbag2_cpp``'s ``LocalMessageDefinitionSource``, used by ``rosbag2_storage_mcap``): the type's
``.msg`` file as it is, then for each type its fields use (in sorted order, each dependency's own
dependencies right after it, every type once) a newline, 80 ``=``, ``MSG: <name>`` and that
type's ``.msg`` file. ``<name>`` is the field type as the ``.msg`` writes it: ``std_msgs/Header``,
``pkg/Type`` for a same-package ``Type``, never ``pkg/msg/Type``. Foxglove's parser
(``@foxglove/rosmsg``) looks a field's ``std_msgs/Header`` up under exactly that name, so a
``MSG: std_msgs/msg/Header`` section (what rus_bag wrote before) leaves every message with a
nested type undecodable there; rosbags and mcap_ros2 read both spellings. The bag's schema
*name* stays ``pkg/msg/Type``, as rosbag2 names it.

The ``.msg`` files come from the installed interface packages:
``<prefix>/share/<pkg>/msg/<Type>.msg`` for every prefix on ``AMENT_PREFIX_PATH`` and then this
interpreter's prefix (the venv, where the PyPI wheels and ``rus_interfaces`` install without any
environment variable).
"""

from __future__ import annotations

import functools
import json
import os
import re
import sys
from pathlib import Path

from rus_bag.errors import BagError

DELIMITER = '=' * 80
MAX_DEPTH = 50                  # ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH
PRIMITIVES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring'})
_NAME = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:msg/)?([A-Za-z][A-Za-z0-9_]*)$')


def prefixes() -> list[Path]:
    """Install prefixes searched for interface files, in order, without duplicates."""
    out: list[Path] = []
    for entry in [*os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep), sys.prefix]:
        if entry and (p := Path(entry)) not in out:
            out.append(p)
    return out


def split_type(msgtype: str) -> tuple[str, str]:
    """``'sensor_msgs/msg/Imu'`` or ``'sensor_msgs/Imu'`` -> ``('sensor_msgs', 'Imu')``."""
    m = _NAME.match(msgtype)
    if m is None:
        raise BagError(f'not a message type name: {msgtype!r} (expected pkg/msg/Type)')
    return m.group(1), m.group(2)


def normalize_type(msgtype: str) -> str:
    """The full ``pkg/msg/Type`` spelling of a message type name."""
    pkg, name = split_type(msgtype)
    return f'{pkg}/msg/{name}'


def _interface_file(pkg: str, name: str, suffix: str) -> Path | None:
    for prefix in prefixes():
        path = prefix / 'share' / pkg / 'msg' / f'{name}{suffix}'
        if path.is_file():
            return path
    return None


@functools.cache
def msg_text(msgtype: str) -> str:
    """The installed ``.msg`` text of ``msgtype``, unchanged (no newline translation);
    :class:`BagError` if none is installed."""
    pkg, name = split_type(msgtype)
    path = _interface_file(pkg, name, '.msg')
    if path is None:
        raise BagError(f'no message definition for {normalize_type(msgtype)}: '
                       f'share/{pkg}/msg/{name}.msg is in none of '
                       f'{", ".join(str(p) for p in prefixes())}')
    with open(path, encoding='utf-8', newline='') as f:
        return f.read()


# rosbag2's field type pattern: the first word of a line, before an optional array suffix.
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')


def dependencies(text: str, pkg: str) -> list[str]:
    """The message types the fields of a ``.msg`` text use, named as rosbag2 names them in
    ``MSG:`` lines (``pkg/Type`` as written, ``<pkg>/Type`` for a same-package ``Type``), sorted.

    Two departures from rosbag2, both for files it cannot handle either: ``wstring`` is a
    primitive (rosbag2 looks for a ``wstring.msg`` and falls back to IDL), and a bare ``Header``
    with no ``Header.msg`` in ``pkg`` is ``std_msgs/Header`` (ROS 1 spelling; Foxglove's parser
    resolves it the same way).
    """
    out: set[str] = set()
    for m in _FIELD_TYPE.finditer(text):
        base = m.group(1)
        if base in PRIMITIVES:                          # constants are always primitive
            continue
        if '/' in base:
            out.add(base)
        elif base == 'Header' and _interface_file(pkg, base, '.msg') is None:
            out.add('std_msgs/Header')
        else:
            out.add(f'{pkg}/{base}')                    # same-package reference
    return sorted(out)


@functools.cache
def definition(msgtype: str) -> str:
    """The complete ``ros2msg`` definition of ``msgtype``, byte for byte what rosbag2 records:
    its ``.msg`` text, then each dependency depth first in sorted order, each once."""
    seen: set[str] = set()

    def append(dep: str, depth: int) -> str:
        if depth <= 0:                                  # rosbag2's limit (types are acyclic)
            raise BagError(f'reached the maximum depth resolving the definition of {msgtype}')
        text = msg_text(dep)
        parts = [text]
        for sub in dependencies(text, split_type(dep)[0]):
            if sub not in seen:
                seen.add(sub)
                parts.append(f'\n{DELIMITER}\nMSG: {sub}\n')
                parts.append(append(sub, depth - 1))
        return ''.join(parts)

    return append(normalize_type(msgtype), MAX_DEPTH)


@functools.cache
def type_hash(msgtype: str) -> str:
    """The ``RIHS01_...`` type description hash of ``msgtype`` from its installed ``.json``
    (rosidl's type description), or ``''`` where there is none."""
    pkg, name = split_type(msgtype)
    path = _interface_file(pkg, name, '.json')
    if path is None:
        return ''
    try:
        hashes = json.loads(path.read_text(encoding='utf-8'))['type_hashes']
        full = normalize_type(msgtype)
        return next((h['hash_string'] for h in hashes if h['type_name'] == full), '')
    except (ValueError, KeyError, TypeError):
        return ''
