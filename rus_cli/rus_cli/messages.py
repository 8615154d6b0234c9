"""Messages to and from YAML, and interface classes by name (no ROS import of its own).

What ``rosidl_runtime_py`` gives ros2cli (``message_to_yaml``, ``set_message_fields``,
``get_message``, ``get_service``); that package is not among the PyPI wheels of this venv. It
works on any rosidl-generated Python class through what every one has:
``get_fields_and_field_types()`` and its attributes. The message packages themselves are
imported by name, when a command needs one.
"""

from __future__ import annotations

import importlib
from typing import Any

import yaml

from rus_cli.errors import EXIT_USAGE, BadValue, CliError
from rus_cli.values import dump_yaml

DEFAULT_TRUNCATE = 128        # ros2 topic echo's --truncate-length
FLOAT_TYPES = frozenset({'float', 'double', 'long double'})
_WORD = {'msg': 'message', 'srv': 'service'}


def split_type(type_name: str, kind: str = 'msg') -> tuple[str, str]:
    """``(package, name)`` of ``pkg/msg/Name`` (or ``pkg/Name``); ``kind`` is ``msg``/``srv``."""
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == kind and parts[0] and parts[2]:
        return parts[0], parts[2]
    if len(parts) == 2 and all(parts):
        return parts[0], parts[1]
    example = 'std_srvs/srv/Trigger' if kind == 'srv' else 'std_msgs/msg/String'
    raise CliError(f"'{type_name}' is not a {_WORD[kind]} type name (expected "
                   f'pkg/{kind}/Name, e.g. {example})', EXIT_USAGE)


def interface_class(type_name: str, kind: str = 'msg') -> type:
    """The Python class of a message (``kind='msg'``) or service (``'srv'``) type."""
    pkg, name = split_type(type_name, kind)
    try:
        module = importlib.import_module(f'{pkg}.{kind}')
    except ImportError as exc:
        raise CliError(f"unknown {_WORD[kind]} type '{type_name}': no {kind} package "
                       f"'{pkg}' is installed here ({exc})") from None
    cls = getattr(module, name, None)
    ok = isinstance(cls, type) and (hasattr(cls, 'Request') if kind == 'srv'
                                    else hasattr(cls, 'get_fields_and_field_types'))
    if not ok:
        raise CliError(f"unknown {_WORD[kind]} type '{type_name}': package '{pkg}' has no "
                       f'{_WORD[kind]} {name}')
    return cls


def is_message(value: Any) -> bool:
    return hasattr(value, 'get_fields_and_field_types') and not isinstance(value, type)


_INT_RANGES = {f'{sign}int{bits}': ((0, 2 ** bits - 1) if sign else
                                    (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1))
               for sign in ('', 'u') for bits in (8, 16, 32, 64)}


def _shape(field_type: str) -> tuple[str, int | None, str | None, int | None]:
    """``(element, string bound, container, size)`` of a field type string.

    ``double`` -> (double, None, None, None); ``string<=8`` -> (string, 8, None, None);
    ``double[36]`` -> (double, None, 'array', 36); ``sequence<int32, 3>`` -> (int32, None,
    'sequence', 3); ``sequence<geometry_msgs/Point>`` -> (geometry_msgs/Point, None,
    'sequence', None).
    """
    t = field_type.strip()
    container = size = None
    if t.startswith('sequence<') and t.endswith('>'):
        inner, _, bound = t[len('sequence<'):-1].partition(',')
        t, container, size = inner.strip(), 'sequence', int(bound) if bound.strip() else None
    elif t.endswith(']') and '[' in t:
        t, container, size = t[:t.index('[')], 'array', int(t[t.index('[') + 1:-1])
    element, _, str_bound = t.partition('<=')
    return element, int(str_bound) if str_bound else None, container, size


def _scalar(element: str, str_bound: int | None, value: Any) -> Any:
    """``value`` as a field of basic type ``element`` takes it; ValueError says why not."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if element == 'boolean':
        if not isinstance(value, bool):
            raise ValueError('expected true or false')
        return value
    if element in FLOAT_TYPES:
        if not number:
            raise ValueError('expected a number')
        return float(value)
    if element in _INT_RANGES:
        lo, hi = _INT_RANGES[element]
        if not (isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi):
            raise ValueError(f'expected an integer in [{lo}, {hi}]')
        return value
    if element in ('string', 'wstring'):
        if not isinstance(value, str):
            raise ValueError('expected a string (quote a number or a bool to give one)')
        if str_bound is not None and len(value) > str_bound:
            raise ValueError(f'longer than {str_bound} characters')
        return value
    if element in ('octet', 'byte'):
        if isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 255:
            return bytes([value])
        raise ValueError('expected a byte (an integer in [0, 255])')
    if element == 'char':
        if isinstance(value, str) and len(value) == 1:
            return value
        raise ValueError('expected one character')
    return value


def to_plain(value: Any, truncate_length: int | None = None) -> Any:
    """Plain Python data (dicts in field order, lists, scalars) of a message or field value.

    Strings and sequences longer than ``truncate_length`` are cut and end in ``'...'``.
    """
    if is_message(value):
        return {name: to_plain(getattr(value, name), truncate_length)
                for name in value.get_fields_and_field_types()}
    if isinstance(value, str):
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + '...'
        return value
    if isinstance(value, (bool, int, float)):
        return value
    if isinstance(value, (bytes, bytearray)):
        value = list(value)
    elif hasattr(value, 'tolist'):          # array.array, numpy arrays and numpy scalars
        value = value.tolist()
        if not isinstance(value, list):
            return value
    if isinstance(value, (list, tuple)):
        cut = truncate_length is not None and len(value) > truncate_length
        items = [to_plain(v, truncate_length) for v in value[:truncate_length if cut else None]]
        return items + ['...'] if cut else items
    return value


def message_to_yaml(msg: Any, truncate_length: int | None = None,
                    flow_style: bool = False) -> str:
    """A message as YAML, fields in definition order (``ros2 topic echo``'s layout)."""
    return dump_yaml(to_plain(msg, truncate_length), flow_style=flow_style)


def field_value(msg: Any, path: str) -> Any:
    """The field at dotted ``path`` (``header.stamp.sec``); :class:`CliError` if there is none."""
    value = msg
    for i, name in enumerate(path.split('.')):
        if not is_message(value) or name not in value.get_fields_and_field_types():
            where = '.'.join(path.split('.')[:i]) or type(msg).__name__
            fields = ', '.join(value.get_fields_and_field_types()) if is_message(value) else ''
            raise CliError(f"{type(msg).__name__} has no field '{path}': {where} "
                           + (f'has fields {fields}' if fields else 'is not a message'),
                           EXIT_USAGE)
        value = getattr(value, name)
    return value


def _field(field_type: str, current: Any, value: Any, where: str) -> Any:
    """The value to assign to a field of ``field_type`` (now ``current``) from YAML data."""
    element, str_bound, container, size = _shape(field_type)
    if container is None:
        if is_message(current):
            new = type(current)()
            set_fields(new, value, where)
            return new
        return _scalar(element, str_bound, value)
    if not isinstance(value, list):
        raise ValueError('expected a list')
    if container == 'array' and len(value) != size:
        raise ValueError(f'expected exactly {size} elements, got {len(value)}')
    if container == 'sequence' and size is not None and len(value) > size:
        raise ValueError(f'expected at most {size} elements, got {len(value)}')
    if '/' in element:                                   # a sequence of messages
        cls = interface_class(element if element.count('/') == 2 else
                              element.replace('/', '/msg/', 1))
        items = []
        for i, item in enumerate(value):
            items.append(cls())
            set_fields(items[-1], item, f'{where}[{i}]')
        return items
    out = []
    for i, item in enumerate(value):
        try:
            out.append(_scalar(element, str_bound, item))
        except ValueError as exc:
            raise ValueError(f'element {i}: {exc}') from None
    return out


def set_fields(msg: Any, values: Any, path: str = '') -> None:
    """Set ``msg``'s fields from a mapping (a request's YAML), nested messages included.

    Values are checked against the field types here (rclpy's own checks are off by default
    in Jazzy); :class:`BadValue` names the field when a name is unknown or a value does not
    fit. Ints are taken where floats are expected (``{x: 1}``).
    """
    if not isinstance(values, dict):
        raise BadValue(f'{path or type(msg).__name__}: expected a mapping of field names, '
                       f'got {values!r}')
    types = msg.get_fields_and_field_types()
    for name, value in values.items():
        where = f'{path}.{name}' if path else str(name)
        if name not in types:
            raise BadValue(f"{type(msg).__name__} has no field '{where}' (fields: "
                           f'{", ".join(types) or "none"})')
        try:
            setattr(msg, name, _field(types[name], getattr(msg, name), value, where))
        except CliError:
            raise
        except (AssertionError, TypeError, ValueError, OverflowError) as exc:
            detail = f': {exc}' if str(exc) else ''
            raise BadValue(f"field '{where}' ({types[name]}) cannot take {value!r}"
                           f'{detail}') from None


def parse_mapping(text: str | None) -> dict:
    """The YAML mapping of a request or message on the command line (empty: ``{}``)."""
    if text is None or not text.strip():
        return {}
    try:
        loaded = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        raise BadValue(f'{text!r} is not YAML ({problem}); give a mapping, e.g. '
                       "'{data: true}'") from None
    if loaded is None:
        return {}
    if not isinstance(loaded, dict):
        raise BadValue(f'{text!r} is not a YAML mapping of field names, e.g. '
                       "'{data: true}'")
    return loaded
