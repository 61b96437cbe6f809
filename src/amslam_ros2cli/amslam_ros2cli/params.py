"""ros2 param's pure part: rcl_interfaces parameter values <-> text, and its output shapes.

No rclpy here (only the rcl_interfaces message classes): the verbs in
:mod:`amslam_ros2cli.verbs.param` do the service calls and print what these functions return.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from typing import Any

import yaml
from rcl_interfaces.msg import ParameterDescriptor, ParameterType, ParameterValue

SEPARATOR = '.'
"""Parameter names nest at dots in a ``ros__parameters`` file (rclpy's separator)."""

# type -> (field of ParameterValue, ros2cli's type name, ros2 param get's label)
_TYPES: dict[int, tuple[str | None, str, str]] = {
    ParameterType.PARAMETER_NOT_SET: (None, 'not set', 'Parameter not set.'),
    ParameterType.PARAMETER_BOOL: ('bool_value', 'boolean', 'Boolean value is:'),
    ParameterType.PARAMETER_INTEGER: ('integer_value', 'integer', 'Integer value is:'),
    ParameterType.PARAMETER_DOUBLE: ('double_value', 'double', 'Double value is:'),
    ParameterType.PARAMETER_STRING: ('string_value', 'string', 'String value is:'),
    ParameterType.PARAMETER_BYTE_ARRAY: ('byte_array_value', 'byte array', 'Byte values are:'),
    ParameterType.PARAMETER_BOOL_ARRAY: ('bool_array_value', 'boolean array',
                                         'Boolean values are:'),
    ParameterType.PARAMETER_INTEGER_ARRAY: ('integer_array_value', 'integer array',
                                            'Integer values are:'),
    ParameterType.PARAMETER_DOUBLE_ARRAY: ('double_array_value', 'double array',
                                           'Double values are:'),
    ParameterType.PARAMETER_STRING_ARRAY: ('string_array_value', 'string array',
                                           'String values are:'),
}


class ParameterTypeError(ValueError):
    """A ParameterValue whose type is none of rcl_interfaces' types."""


def absolute_node_name(name: str) -> str:
    """'/mapping_node' for 'mapping_node' or '/mapping_node' (ros2cli's rule)."""
    return name if name.startswith('/') else f'/{name}'


def type_name(parameter_type: int) -> str:
    """ros2cli's name of a parameter type: 'boolean', 'integer array', 'not set'..."""
    return _entry(parameter_type)[1]


def _entry(parameter_type: int) -> tuple[str | None, str, str]:
    try:
        return _TYPES[int(parameter_type)]
    except KeyError as error:
        raise ParameterTypeError(f"Unknown parameter type '{parameter_type}'") from error


def python_value(value: ParameterValue) -> Any:
    """The plain Python value of a ParameterValue (lists for arrays, None when not set)."""
    field = _entry(value.type)[0]
    if field is None:
        return None
    raw = getattr(value, field)
    if isinstance(raw, (bytes, bytearray)):
        return list(raw)
    if isinstance(raw, str) or not hasattr(raw, '__iter__'):
        return raw
    return [item if not isinstance(item, bytes) else item[0] for item in raw]


def value_from_string(text: str) -> ParameterValue:
    """The ParameterValue a command-line string means, typed the way ros2cli guesses it.

    YAML decides: ``true`` is a bool, ``3`` an integer, ``0.5`` a double, ``[1, 2]`` an integer
    array; anything else (and a list of mixed types) is the string itself.
    """
    value = ParameterValue()
    try:
        parsed = yaml.safe_load(text)
    except yaml.YAMLError:
        parsed = text
    if isinstance(parsed, list) and parsed:
        _fill_array(value, parsed, text)
    elif isinstance(parsed, bool):
        value.type, value.bool_value = ParameterType.PARAMETER_BOOL, parsed
    elif isinstance(parsed, int):
        value.type, value.integer_value = ParameterType.PARAMETER_INTEGER, parsed
    elif isinstance(parsed, float):
        value.type, value.double_value = ParameterType.PARAMETER_DOUBLE, parsed
    else:
        value.type, value.string_value = ParameterType.PARAMETER_STRING, text
    return value


def _fill_array(value: ParameterValue, items: list[Any], text: str) -> None:
    if all(isinstance(v, bool) for v in items):
        value.type, value.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, items
    elif all(isinstance(v, int) and not isinstance(v, bool) for v in items):
        value.type, value.integer_array_value = ParameterType.PARAMETER_INTEGER_ARRAY, items
    elif all(isinstance(v, float) for v in items):
        value.type, value.double_array_value = ParameterType.PARAMETER_DOUBLE_ARRAY, items
    elif all(isinstance(v, str) for v in items):
        value.type, value.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, items
    else:
        value.type, value.string_value = ParameterType.PARAMETER_STRING, text


def get_line(value: ParameterValue, hide_type: bool = False) -> str:
    """What ``ros2 param get`` prints: 'String value is: oracle' (or only the value)."""
    _, _, label = _entry(value.type)
    plain = python_value(value)
    if hide_type:
        return str(plain)
    return label if plain is None else f'{label} {plain}'


def list_lines(names: Iterable[str], types: Mapping[str, int] | None = None,
               pattern: str | None = None) -> list[str]:
    """``ros2 param list`` lines of one node: '  name' or '  name (type: double)', sorted."""
    regex = re.compile(pattern) if pattern else None
    lines = []
    for name in sorted(names):
        if regex is not None and not regex.search(name):
            continue
        if types is None:
            lines.append(f'  {name}')
        else:
            lines.append(f'  {name} (type: {type_name(types.get(name, 0))})')
    return lines


def describe_lines(descriptor: ParameterDescriptor) -> list[str]:
    """``ros2 param describe`` lines of one parameter."""
    lines = [f'Parameter name: {descriptor.name}', f'  Type: {type_name(descriptor.type)}']
    if descriptor.description:
        lines.append(f'  Description: {descriptor.description}')
    lines.append('  Constraints:')
    if descriptor.read_only:
        lines.append('    Read only: true')
    if descriptor.dynamic_typing:
        lines.append('    Dynamic typing: true')
    ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
    if ranges:
        lines += [f'    Min value: {ranges[0].from_value}', f'    Max value: {ranges[0].to_value}']
        if ranges[0].step:
            lines.append(f'    Step: {ranges[0].step}')
    if descriptor.additional_constraints:
        lines.append(f'    Additional constraints: {descriptor.additional_constraints}')
    return lines


def nest(values: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted names as nested mappings ('a.b': 1 -> {'a': {'b': 1}}), names sorted."""
    tree: dict[str, Any] = {}
    for name in sorted(values):
        parts = name.split(SEPARATOR)
        node = tree
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):  # 'a' and 'a.b' both set: keep 'a' as it is
                break
            node = child
        else:
            node[parts[-1]] = values[name]
    return tree


def dump_yaml(node_name: str, values: Mapping[str, Any]) -> str:
    """``ros2 param dump``: ``/node:\\n  ros__parameters:\\n    name: value ...``."""
    document = {absolute_node_name(node_name): {'ros__parameters': nest(values)}}
    return yaml.safe_dump(document, default_flow_style=False, sort_keys=False)
