"""Declaring a parameter schema (:mod:`rus_common.schema`) on a node.

:func:`declare` declares every field on a node with a matching ``ParameterDescriptor``, reads the
values (defaults overridden by ``--params-file`` / ``-p``) and builds the dataclass. Any problem is
a :class:`ConfigError` naming the parameter, raised before the core sees a value; node mains turn it
into a fatal log line and a non-zero exit. :func:`on_update` validates run-time changes.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    Parameter,
    ParameterDescriptor,
    ParameterType,
    ParameterValue,
    SetParametersResult,
)

from rus_common.schema import ConfigError, ParameterValueError, allowed_values

__all__ = ['ConfigError', 'ParameterValueError', 'declare', 'on_update', 'parameter_messages']

T = TypeVar('T')

# Declared by rclpy itself on every node.
_BUILTIN_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})


def _as_schema_type(template: Any, value: Any) -> Any:
    """An integer given for a float field ("rate_hz: 125") as a float; anything else as is."""
    if isinstance(template, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def _descriptor(f: dataclasses.Field) -> ParameterDescriptor:
    kind = type(f.default)
    types = {float: ParameterType.PARAMETER_DOUBLE, bool: ParameterType.PARAMETER_BOOL,
             int: ParameterType.PARAMETER_INTEGER, str: ParameterType.PARAMETER_STRING}
    if kind not in types:
        raise TypeError(f'schema field {f.name}: unsupported type {kind.__name__}')
    meta = f.metadata
    unit = f" [{meta['unit']}]" if meta.get('unit') else ''
    desc = ParameterDescriptor(
        name=f.name, type=types[kind], description=meta.get('description', '') + unit,
        read_only=bool(meta.get('read_only', False)),
        # Ints may be written where floats are expected ("rate_hz: 125"); the schema checks type.
        dynamic_typing=kind is float)
    lo, hi = meta.get('minimum'), meta.get('maximum')
    bounds = [f'>= {lo}'] if lo is not None else []
    bounds += [f'<= {hi}'] if hi is not None else []
    allowed = allowed_values(f)
    if allowed is not None:
        bounds.append('one of ' + ', '.join(map(str, allowed)))
    if bounds:
        desc.additional_constraints = ' and '.join(bounds) + unit
    if lo is not None and hi is not None:
        if kind is float:
            desc.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                            to_value=float(hi), step=0.0)]
        elif kind is int:
            desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    return desc


def declare(node: Any, schema: type[T]) -> T:
    """Declare ``schema``'s fields on ``node`` and return the validated instance.

    Raises :class:`ConfigError` naming the parameter on a wrong type, an out-of-range value, a
    failed cross-field check, or an override for a parameter the schema does not have (a typo in
    a YAML file must not silently fall back to a default).
    """
    values: dict[str, Any] = {}
    for f in dataclasses.fields(schema):
        try:
            node.declare_parameter(f.name, f.default, _descriptor(f))
        except Exception as exc:  # rclpy raises several exception types for bad overrides
            raise ConfigError(f"parameter '{f.name}': {exc}") from exc
        values[f.name] = _as_schema_type(f.default, node.get_parameter(f.name).value)
    overrides = getattr(node, '_parameter_overrides', {})
    unknown = sorted(set(overrides) - set(values) - _BUILTIN_PARAMETERS)
    if unknown:
        raise ConfigError(f"parameter '{unknown[0]}': not a parameter of {node.get_name()} "
                          f'(known: {", ".join(sorted(values))})')
    try:
        return schema(**values)
    except ParameterValueError as exc:
        raise ConfigError(str(exc)) from exc


def on_update(node: Any, current: Callable[[], T], apply: Callable[[T], None]) -> None:
    """Validate run-time parameter changes against the schema before they take effect.

    ``current()`` returns the schema instance in force; ``apply(new)`` installs an accepted one.
    Read-only parameters are refused by rclpy itself.
    """
    def callback(parameters: list) -> SetParametersResult:
        old = current()
        names = {f.name for f in dataclasses.fields(old)}
        changes = {}
        for p in parameters:
            if p.name in names:
                changes[p.name] = _as_schema_type(getattr(old, p.name), p.value)
        if not changes:
            return SetParametersResult(successful=True)
        try:
            new = dataclasses.replace(old, **changes)
        except ParameterValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        apply(new)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)


def parameter_messages(values: dict[str, Any]) -> list[Any]:
    """rcl_interfaces ``Parameter`` messages for a set_parameters request: bool, int, float and
    str values, in the order given (``None`` values are left out)."""
    kinds = [(bool, ParameterType.PARAMETER_BOOL, 'bool_value'),
             (int, ParameterType.PARAMETER_INTEGER, 'integer_value'),
             (float, ParameterType.PARAMETER_DOUBLE, 'double_value'),
             (str, ParameterType.PARAMETER_STRING, 'string_value')]
    out = []
    for name, value in values.items():
        if value is None:
            continue
        kind = next((k for k in kinds if isinstance(value, k[0])), None)
        if kind is None:
            raise TypeError(f'parameter {name}: unsupported value {value!r}')
        out.append(Parameter(name=name, value=ParameterValue(type=kind[1],
                                                             **{kind[2]: value})))
    return out
