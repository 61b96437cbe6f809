"""Messages to YAML text (as ros2 topic echo prints them) and YAML requests to messages."""

from __future__ import annotations

import array
import importlib
from collections.abc import Mapping
from typing import Any

import numpy as np
import yaml

DEFAULT_TRUNCATE = 128


class _Dumper(yaml.SafeDumper):
    """Block-style YAML with insertion-ordered keys."""


def _represent_dict(dumper: yaml.SafeDumper, data: dict[str, Any]) -> yaml.Node:
    return dumper.represent_mapping('tag:yaml.org,2002:map', data.items())


_Dumper.add_representer(dict, _represent_dict)


def _is_message(value: Any) -> bool:
    return hasattr(value, 'get_fields_and_field_types')


def _sequence_note(field_type: str, length: int) -> str:
    inner = field_type
    if inner.startswith('sequence<'):
        inner = inner[len('sequence<'):-1]
    inner = inner.split('[', 1)[0]
    return f'<sequence type: {inner}, length: {length}>'


def to_plain(
    value: Any, field_type: str = '', truncate: int | None = DEFAULT_TRUNCATE, no_arr: bool = False
) -> Any:
    """A message (or field value) as plain Python data; long numeric arrays abbreviated."""
    if _is_message(value):
        return {
            name: to_plain(getattr(value, name), ftype, truncate, no_arr)
            for name, ftype in value.get_fields_and_field_types().items()
        }
    if isinstance(value, (array.array, np.ndarray, list, tuple, bytes)):
        items = list(value)
        numeric = not items or (not _is_message(items[0]) and not isinstance(items[0], str))
        if (no_arr or (truncate is not None and len(items) > truncate)) and numeric:
            return _sequence_note(field_type, len(items))
        inner = field_type[len('sequence<'):-1] if field_type.startswith('sequence<') else ''
        return [to_plain(item, inner, truncate, no_arr) for item in items]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, str) and truncate is not None and len(value) > truncate:
        return value[:truncate] + '...'
    return value


def to_yaml(msg: Any, truncate: int | None = DEFAULT_TRUNCATE, no_arr: bool = False) -> str:
    """YAML text of a message, like ``ros2 topic echo`` prints it (without the '---')."""
    data = to_plain(msg, truncate=truncate, no_arr=no_arr)
    return yaml.dump(
        data, Dumper=_Dumper, default_flow_style=False, width=10_000, allow_unicode=True
    )


def get_field(msg: Any, path: str) -> Any:
    """The value at a dotted field path ('header.stamp.sec'); KeyError names the bad part."""
    value = msg
    for part in path.split('.'):
        if not _is_message(value) or part not in value.get_fields_and_field_types():
            raise KeyError(f"Invalid field '{path}': '{part}' is not a field of this message")
        value = getattr(value, part)
    return value


def field_to_yaml(value: Any, truncate: int | None = DEFAULT_TRUNCATE, no_arr: bool = False) -> str:
    """YAML text of one field value (message or scalar)."""
    data = to_plain(value, truncate=truncate, no_arr=no_arr)
    if isinstance(data, (dict, list)):
        return yaml.dump(data, Dumper=_Dumper, default_flow_style=False, width=10_000)
    return yaml.dump(data, Dumper=_Dumper, default_flow_style=False, width=10_000).replace(
        '\n...\n', '\n')


def set_fields(msg: Any, values: Mapping[str, Any]) -> Any:
    """Fill a message from a mapping (as parsed from YAML); raises ValueError on a bad field."""
    if not isinstance(values, Mapping):
        raise ValueError(f'expected a mapping of field names to values, got {values!r}')
    fields = msg.get_fields_and_field_types()
    for name, value in values.items():
        if name not in fields:
            known = ', '.join(fields)
            raise ValueError(f"'{type(msg).__name__}' has no field '{name}' (fields: {known})")
        current = getattr(msg, name)
        field_type = fields[name]
        try:
            if _is_message(current):
                set_fields(current, value)
            elif field_type.startswith('sequence<') and '/' in field_type:
                element_cls = _element_class(field_type)
                setattr(msg, name, [set_fields(element_cls(), item) for item in value])
            else:
                setattr(msg, name, value)
        except (AssertionError, TypeError, ValueError) as error:
            raise ValueError(f"Failed to populate field '{name}': {error}") from error
    return msg


def _element_class(field_type: str) -> Any:
    inner = field_type[len('sequence<'):].rstrip('>')
    inner = inner.split(',')[0]
    package, _, type_name = inner.partition('/')
    return getattr(importlib.import_module(f'{package}.msg'), type_name)
