"""ROS interface types by name: import their classes, find and expand their definitions."""

from __future__ import annotations

import importlib
import os
import re
import sys
from pathlib import Path
from typing import Any

_TYPE_RE = re.compile(r'^([A-Za-z_][\w]*)/(msg|srv|action)/([A-Z][\w]*)$')
_SHORT_TYPE_RE = re.compile(r'^([A-Za-z_][\w]*)/([A-Z][\w]*)$')
PRIMITIVES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring', 'float', 'double', 'octet', 'boolean',
    'long', 'short', 'long long', 'unsigned long', 'unsigned short', 'unsigned long long',
})


class InterfaceError(ValueError):
    """A type name that does not name an installed interface."""


def split_type(name: str, default_kind: str = 'msg') -> tuple[str, str, str]:
    """'pkg/msg/Name' or 'pkg/Name' -> (pkg, kind, Name)."""
    match = _TYPE_RE.match(name)
    if match:
        return match.group(1), match.group(2), match.group(3)
    match = _SHORT_TYPE_RE.match(name)
    if match:
        return match.group(1), default_kind, match.group(2)
    raise InterfaceError(f"The passed interface type '{name}' is invalid")


def import_type(name: str, default_kind: str = 'msg') -> Any:
    """The Python class of a message or service type."""
    package, kind, type_name = split_type(name, default_kind)
    try:
        module = importlib.import_module(f'{package}.{kind}')
    except ImportError as error:
        raise InterfaceError(f"Unknown package '{package}'") from error
    try:
        return getattr(module, type_name)
    except AttributeError as error:
        raise InterfaceError(f"Unknown {kind} type '{name}'") from error


def full_name(cls: Any) -> str:
    """'pkg/msg/Name' for a message or service class."""
    module = cls.__module__.split('.')
    return f'{module[0]}/{module[1]}/{cls.__name__}'


def prefixes() -> list[Path]:
    """Install prefixes holding share/<pkg>/<kind>/<Name>.<kind> files."""
    found = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    found.append(Path(sys.prefix))
    return found


def definition_file(name: str, default_kind: str = 'msg') -> Path:
    """The .msg / .srv / .action file defining a type."""
    package, kind, type_name = split_type(name, default_kind)
    for prefix in prefixes():
        path = prefix / 'share' / package / kind / f'{type_name}.{kind}'
        if path.is_file():
            return path
    raise InterfaceError(f"Could not find the interface '{package}/{kind}/{type_name}'")


def field_base_type(line: str) -> str | None:
    """The type of a field line ('pkg/Name', 'Name' or a primitive), or None for constants."""
    code = line.split('#', 1)[0].strip()
    if not code:
        return None
    parts = code.split()
    if len(parts) < 2 or '=' in parts[1] or (len(parts) > 2 and parts[2].startswith('=')):
        return None
    base = re.sub(r'\[.*\]$', '', parts[0])
    base = re.sub(r'<=\d+$', '', base)
    return base


def _expand(
    text: str, package: str, depth: int, show_comments: bool, nested_comments: bool
) -> list[str]:
    lines: list[str] = []
    indent = '\t' * depth
    for raw in text.splitlines():
        line = raw.rstrip()
        if not show_comments:
            code = line.split('#', 1)[0].rstrip()
            if not code.strip():
                continue
            line = code
        lines.append(indent + line)
        base = field_base_type(raw)
        if base is None or base in PRIMITIVES:
            continue
        nested = base if '/' in base else f'{package}/{base}'
        nested_pkg, _, nested_name = nested.partition('/')
        nested_text = definition_file(f'{nested_pkg}/msg/{nested_name}').read_text()
        lines += _expand(nested_text, nested_pkg, depth + 1, nested_comments, nested_comments)
    return lines


def show(name: str, all_comments: bool = False) -> str:
    """ros2 interface show: the definition, nested types expanded and indented by tabs."""
    package, _, _ = split_type(name)
    text = definition_file(name).read_text()
    out: list[str] = []
    for index, part in enumerate(text.split('\n---\n')):
        if index:
            out.append('---')
        out += _expand(part, package, 0, True, all_comments)
    return '\n'.join(out)
