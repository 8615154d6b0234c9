"""Parameter schemas, ROS-free: one frozen dataclass per node, validated before the core sees it.

A schema field is made with :func:`param`, which records the description, unit, range, allowed
values and whether the parameter is read-only; ``__post_init__`` calls :func:`validate` and may add
cross-field checks. Any problem is a :class:`ParameterValueError` naming the parameter. This module
imports nothing from ROS, so the cores' schemas can be built and tested without rclpy; declaring a
schema on a node is :mod:`rus_common.params`.
"""

from __future__ import annotations

import dataclasses
import math
import reprlib
from collections.abc import Callable, Collection
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar('T')

# A parameter file is a few kB; anything this large is not one to parse.
MAX_PARAMS_FILE_BYTES = 1 << 20

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother = 2, 60, 60
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 4


def describe(value: Any) -> str:
    """A bounded repr of a configured value for an error message: a YAML alias can make a list
    of millions of items, and ``repr`` of an int of more than 4300 digits raises."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 64:
        return f'an integer of {value.bit_length()} bits'
    try:
        return _REPR.repr(value)
    except ValueError:              # a huge int inside a container
        return f'a {type(value).__name__}'


class ParameterValueError(ValueError):
    """A parameter value violates its schema. ``name`` is the parameter's name."""

    def __init__(self, name: str, message: str) -> None:
        self.name = name
        super().__init__(f"parameter '{name}': {message}")


class ConfigError(RuntimeError):
    """Start-up configuration is invalid; the message names the parameter."""


def param(default: Any, description: str, *, unit: str = '', minimum: float | None = None,
          maximum: float | None = None, read_only: bool = False,
          choices: Collection[Any] | Callable[[], Collection[Any]] | None = None) -> Any:
    """A schema field, checked by :func:`validate`.

    ``minimum``/``maximum`` are inclusive. ``choices`` are the allowed values, or a function that
    returns them when the schema is validated (for registries that plug-ins extend).
    """
    return dataclasses.field(default=default, metadata={
        'description': description, 'unit': unit, 'minimum': minimum, 'maximum': maximum,
        'read_only': read_only, 'choices': choices})


def allowed_values(f: dataclasses.Field) -> list[Any] | None:
    """The field's allowed values in a stable order, or None when any value of its type is."""
    choices = f.metadata.get('choices')
    if choices is None:
        return None
    values = choices() if callable(choices) else choices
    return list(values) if isinstance(values, (list, tuple)) else sorted(values)


def validate(instance: Any) -> None:
    """Check every field against its type and range; call from ``__post_init__``."""
    for f in dataclasses.fields(instance):
        value = getattr(instance, f.name)
        kind = type(f.default)
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterValueError(f.name, f'expected a number, got {describe(value)}')
            if isinstance(value, int) and value.bit_length() > 1000:
                raise ParameterValueError(f.name, f'{describe(value)} does not fit a float')
            if not math.isfinite(value):
                raise ParameterValueError(f.name, f'must be finite, got {value!r}')
        elif kind is bool and not isinstance(value, bool):
            raise ParameterValueError(f.name, f'expected true/false, got {describe(value)}')
        elif kind is int and (isinstance(value, bool) or not isinstance(value, int)):
            raise ParameterValueError(f.name, f'expected an integer, got {describe(value)}')
        elif kind is str and not isinstance(value, str):
            raise ParameterValueError(f.name, f'expected a string, got {describe(value)}')
        lo, hi = f.metadata.get('minimum'), f.metadata.get('maximum')
        unit = f" {f.metadata['unit']}" if f.metadata.get('unit') else ''
        if lo is not None and value < lo:
            raise ParameterValueError(f.name, f'{describe(value)}{unit} is below the limit '
                                      f'{lo}{unit}')
        if hi is not None and value > hi:
            raise ParameterValueError(f.name, f'{describe(value)}{unit} exceeds the limit '
                                      f'{hi}{unit}')
        allowed = allowed_values(f)
        if allowed is not None and value not in allowed:
            raise ParameterValueError(f.name, f'{describe(value)} is not one of '
                                      f'{", ".join(map(str, allowed))}')


def from_params_file(schema: type[T], path: str | Path, node: str,
                     overrides: dict[str, Any] | None = None) -> T:
    """Build ``schema`` from a ROS 2 parameter file (``node: ros__parameters: ...``), the way a
    node started with ``--params-file`` would see it, for compositions without ROS (the lockstep
    runner, offline tools). Keys the schema does not have are a :class:`ConfigError`, as on a
    node.

    Every problem is a :class:`ConfigError` whose message starts with the path (and names the
    parameter where there is one): an unreadable file, one over :data:`MAX_PARAMS_FILE_BYTES`,
    not UTF-8, not YAML (libyaml's parser where PyYAML has it, which also caps nesting at 1000
    levels), a document or block that is not a mapping, a parameter name that is not a string,
    an integer too large for a float field, a value the schema refuses. Nothing else is raised,
    whatever the file holds (``benchmarks/fuzz.py --target params``)."""
    from rus_common.params_file import load  # lazily: params_file imports this module

    doc = load(path)
    doc = {} if doc is None else doc
    if not isinstance(doc, dict):
        raise ConfigError(f'{path}: expected a mapping of node names, got {describe(doc)}')
    block = doc.get(node) or doc.get('/' + node) or {}
    if not isinstance(block, dict):
        raise ConfigError(f'{path}: {node}: expected a mapping with ros__parameters, got '
                          f'{describe(block)}')
    values = block.get('ros__parameters') or {}
    if not isinstance(values, dict):
        raise ConfigError(f'{path}: {node}: ros__parameters: expected a mapping of parameter '
                          f'names, got {describe(values)}')
    values = dict(values)
    values.update(overrides or {})
    for k in values:
        if not isinstance(k, str):
            raise ConfigError(f'{path}: {node}: parameter name {describe(k)} is not a string')
    names = {f.name: f for f in dataclasses.fields(schema)}
    unknown = sorted(set(values) - set(names))
    if unknown:
        shown = ', '.join(describe(k)[1:-1] for k in unknown[:8])
        more = f' and {len(unknown) - 8} more' if len(unknown) > 8 else ''
        raise ConfigError(f'{path}: {node}: no such parameter(s): {shown}{more}')
    for k, v in values.items():
        if isinstance(names[k].default, float) and isinstance(v, int) \
                and not isinstance(v, bool):
            try:
                values[k] = float(v)
            except OverflowError:
                raise ConfigError(f"{path}: parameter '{k}': {describe(v)} does not fit a "
                                  'float') from None
    try:
        return schema(**values)
    except ParameterValueError as exc:
        raise ConfigError(f'{path}: {exc}') from exc
