"""Parameter values as ``ros2 param`` reads, prints and dumps them (no ROS).

A value is a ``(kind, value)`` pair; the kind names the ``rcl_interfaces/ParameterValue`` field
that holds it (``double`` -> ``double_value``, ``string_array`` -> ``string_array_value``).
:func:`parse_value` reads a command-line value as YAML, as ``ros2 param set`` does: ``true`` is a
bool, ``2`` an integer, ``2.0`` a double, ``[1.0, 2]`` a double array, ``probe`` a string;
``1e-3`` is a double too (YAML 1.2; PyYAML's YAML 1.1 would want ``1.0e-3``).
"""

from __future__ import annotations

import math
import re
import sys
from typing import Any

import yaml

from rus_cli.errors import BadValue

KINDS = ('bool', 'integer', 'double', 'string', 'byte_array', 'bool_array', 'integer_array',
         'double_array', 'string_array')
INT64_MIN, INT64_MAX = -(2 ** 63), 2 ** 63 - 1

# What `param get` prints before the value (ros2param's words).
_GET_LABEL = {
    'bool': 'Boolean value is:', 'integer': 'Integer value is:', 'double': 'Double value is:',
    'string': 'String value is:', 'byte_array': 'Byte values are:',
    'bool_array': 'Boolean values are:', 'integer_array': 'Integer values are:',
    'double_array': 'Double values are:', 'string_array': 'String values are:',
}
# YAML 1.2 floats that PyYAML's YAML 1.1 reads as strings: '1e-3', '2E+5' (no dot).
_EXPONENT_FLOAT = re.compile(r'[-+]?[0-9]+[eE][-+]?[0-9]+')
_QUOTE_HINT = "quote it to give a string, e.g. '\"a: b\"'"


def _check_int(value: int, text: str) -> int:
    if not INT64_MIN <= value <= INT64_MAX:
        raise BadValue(f'{text!r}: {value} does not fit a 64-bit integer parameter')
    return value


def classify(value: Any, text: str = '') -> tuple[str, Any]:
    """``(kind, value)`` of a YAML-loaded ``value``; :class:`BadValue` if no parameter holds it.

    Lists must be of one element type; ints and floats together make a double array. ``text``
    is the original text, for messages.
    """
    text = text or repr(value)
    if isinstance(value, bool):
        return 'bool', value
    if isinstance(value, int):
        return 'integer', _check_int(value, text)
    if isinstance(value, float):
        return 'double', value
    if isinstance(value, str):
        return 'string', value
    if isinstance(value, list):
        if not value:
            raise BadValue(f'{text!r}: an empty list has no element type (bool, integer, '
                           'double or string array)')
        if all(isinstance(v, bool) for v in value):
            return 'bool_array', list(value)
        if all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            return 'integer_array', [_check_int(v, text) for v in value]
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            return 'double_array', [float(v) for v in value]
        if all(isinstance(v, str) for v in value):
            return 'string_array', list(value)
        raise BadValue(f'{text!r}: a parameter array holds one type (all bools, integers, '
                       'numbers or strings)')
    if value is None:
        raise BadValue(f'{text!r} is no value; give one ("" is the empty string)')
    if isinstance(value, dict):
        raise BadValue(f'{text!r} is a mapping, not a parameter value; {_QUOTE_HINT}')
    raise BadValue(f'{text!r} reads as a YAML {type(value).__name__}, not a parameter '
                   f'value; {_QUOTE_HINT}')


def parse_value(text: str) -> tuple[str, Any]:
    """``(kind, value)`` of a command-line parameter value, read as YAML like ``ros2 param``."""
    try:
        loaded = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        problem = getattr(exc, 'problem', None) or str(exc).splitlines()[0]
        raise BadValue(f'{text!r} is not a YAML value ({problem}); {_QUOTE_HINT}') from None
    if isinstance(loaded, str) and _EXPONENT_FLOAT.fullmatch(text.strip()):
        loaded = float(loaded)
    return classify(loaded, text)


def describe(kind: str, value: Any) -> str:
    """The line ``param get`` prints, e.g. ``Double value is: 3.0``."""
    if kind not in _GET_LABEL:
        raise ValueError(f'unknown parameter kind {kind!r}')
    return f'{_GET_LABEL[kind]} {value}'


def file_key(node: str) -> str:
    """The node's key in a parameter file: ``/force_admittance`` -> ``force_admittance``.

    The project's ``config/*.yaml`` write root-namespace nodes without the slash; a namespaced
    node keeps its full name (``/arm/fr5_bridge``), which rcl's parser reads the same way.
    """
    name = node if node.startswith('/') else '/' + node
    return name[1:] if name.count('/') == 1 else name


def nest(params: dict[str, Any]) -> dict[str, Any]:
    """Dotted names as nested mappings (``a.b: 1`` -> ``a: {b: 1}``), as ``ros2 param dump``.

    A name under a prefix that is itself a parameter (``a.b`` beside ``a``) stays dotted.
    """
    out: dict[str, Any] = {}
    for name in sorted(params):
        parts = name.split('.')
        if len(parts) == 1 or any('.'.join(parts[:i]) in params for i in range(1, len(parts))):
            out[name] = params[name]
            continue
        at = out
        for part in parts[:-1]:
            at = at.setdefault(part, {})
        at[parts[-1]] = params[name]
    return out


def _yaml_float(dumper: yaml.SafeDumper, value: float) -> yaml.ScalarNode:
    # repr keeps every digit (4488.0, 0.0873); YAML's own spelling for the non-finite.
    if math.isnan(value):
        text = '.nan'
    elif math.isinf(value):
        text = '.inf' if value > 0 else '-.inf'
    else:
        text = repr(value)
    return dumper.represent_scalar('tag:yaml.org,2002:float', text)


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(float, _yaml_float)


def dump_yaml(data: Any, flow_style: bool = False) -> str:
    """YAML of plain data, keys in insertion order, no line wrapping."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True,
                     default_flow_style=flow_style, width=sys.maxsize)


def param_file(node: str, params: dict[str, Any]) -> str:
    """A ROS 2 parameter file for one node: ``{node: {ros__parameters: {...}}}`` as YAML."""
    return dump_yaml({file_key(node): {'ros__parameters': nest(params)}})
