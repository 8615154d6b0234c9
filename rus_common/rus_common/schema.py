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
from collections.abc import Callable, Collection
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar('T')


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
                raise ParameterValueError(f.name, f'expected a number, got {value!r}')
            if not math.isfinite(value):
                raise ParameterValueError(f.name, f'must be finite, got {value!r}')
        elif kind is bool and not isinstance(value, bool):
            raise ParameterValueError(f.name, f'expected true/false, got {value!r}')
        elif kind is int and (isinstance(value, bool) or not isinstance(value, int)):
            raise ParameterValueError(f.name, f'expected an integer, got {value!r}')
        elif kind is str and not isinstance(value, str):
            raise ParameterValueError(f.name, f'expected a string, got {value!r}')
        lo, hi = f.metadata.get('minimum'), f.metadata.get('maximum')
        unit = f" {f.metadata['unit']}" if f.metadata.get('unit') else ''
        if lo is not None and value < lo:
            raise ParameterValueError(f.name, f'{value}{unit} is below the limit {lo}{unit}')
        if hi is not None and value > hi:
            raise ParameterValueError(f.name, f'{value}{unit} exceeds the limit {hi}{unit}')
        allowed = allowed_values(f)
        if allowed is not None and value not in allowed:
            raise ParameterValueError(f.name, f'{value!r} is not one of '
                                      f'{", ".join(map(str, allowed))}')


def from_params_file(schema: type[T], path: str | Path, node: str,
                     overrides: dict[str, Any] | None = None) -> T:
    """Build ``schema`` from a ROS 2 parameter file (``node: ros__parameters: ...``), the way a
    node started with ``--params-file`` would see it, for compositions without ROS (the lockstep
    runner, offline tools). Keys the schema does not have are a :class:`ConfigError`, as on a
    node."""
    import yaml  # a lazy import: the node half never needs it

    with open(path, encoding='utf-8') as f:
        doc = yaml.safe_load(f) or {}
    block = doc.get(node) or doc.get('/' + node) or {}
    values = dict(block.get('ros__parameters') or {})
    values.update(overrides or {})
    names = {f.name: f for f in dataclasses.fields(schema)}
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ConfigError(f'{path}: {node}: no such parameter(s): {", ".join(unknown)}')
    for k, v in values.items():
        if isinstance(names[k].default, float) and isinstance(v, int) \
                and not isinstance(v, bool):
            values[k] = float(v)
    try:
        return schema(**values)
    except ParameterValueError as exc:
        raise ConfigError(f'{path}: {exc}') from exc
