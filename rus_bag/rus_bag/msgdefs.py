"""Message definitions for bag schemas: the ``ros2msg`` text rosbag2 and Foxglove use.

The complete definition of ``pkg/msg/Type`` is its ``.msg`` text followed by each type it uses,
recursively, once, each after a two-line delimiter (80 ``=`` and ``MSG: pkg/msg/Dep``); see
rosbag2's ``docs/message_definition_encoding.md``. The ``.msg`` files come from the installed
interface packages: ``<prefix>/share/<pkg>/msg/<Type>.msg`` for every prefix on
``AMENT_PREFIX_PATH`` and then this interpreter's prefix (the venv, where the PyPI wheels and
``rus_interfaces`` install without any environment variable).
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
    """The installed ``.msg`` text of ``msgtype``; :class:`BagError` if none is installed."""
    pkg, name = split_type(msgtype)
    path = _interface_file(pkg, name, '.msg')
    if path is None:
        raise BagError(f'no message definition for {normalize_type(msgtype)}: '
                       f'share/{pkg}/msg/{name}.msg is in none of '
                       f'{", ".join(str(p) for p in prefixes())}')
    return path.read_text(encoding='utf-8')


def field_types(text: str, pkg: str) -> list[str]:
    """The non-primitive field types of a ``.msg`` text, as ``pkg/msg/Type``, in order."""
    out: list[str] = []
    for line in text.splitlines():
        code = line.split('#', 1)[0].strip()
        if not code:
            continue
        token = code.split()[0]
        base = token.split('[', 1)[0].split('<=', 1)[0]
        if base in PRIMITIVES:                          # constants are always primitive
            continue
        if '/' in base:
            dep = normalize_type(base)
        elif base == 'Header':                         # ROS 1 spelling, still seen in old files
            dep = 'std_msgs/msg/Header'
        else:
            dep = f'{pkg}/msg/{base}'                  # same-package reference
        if dep not in out:
            out.append(dep)
    return out


@functools.cache
def definition(msgtype: str) -> str:
    """The complete ``ros2msg`` definition of ``msgtype`` (itself first, then its dependencies,
    depth first, each once)."""
    root = normalize_type(msgtype)
    seen = [root]
    parts = [msg_text(root).rstrip('\n')]
    stack = list(reversed(field_types(parts[0], split_type(root)[0])))
    while stack:
        dep = stack.pop()
        if dep in seen:
            continue
        seen.append(dep)
        text = msg_text(dep).rstrip('\n')
        parts.append(f'{DELIMITER}\nMSG: {dep}\n{text}')
        stack.extend(reversed([d for d in field_types(text, split_type(dep)[0])
                               if d not in seen]))
    return '\n'.join(parts) + '\n'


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
