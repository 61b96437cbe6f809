"""A message type's full ``ros2msg`` definition text, as rosbag2's MCAP storage writes schemas.

The type's own ``.msg`` file, then every type it uses (depth first, each once, in name order per
file), each after a line of 80 ``=`` and ``MSG: pkg/Type``. Foxglove, the ``mcap`` CLI and
``mcap_ros2`` decode CDR messages with this text alone.
"""

from __future__ import annotations

from functools import cache

from amslam_ros2cli.interfaces import PRIMITIVES, definition_file, field_base_type, split_type

SEPARATOR = '=' * 80
SCHEMA_ENCODING = 'ros2msg'


def dependencies(text: str, package: str) -> list[str]:
    """The 'pkg/Type' names of the non-primitive field types of a .msg text, sorted."""
    found: set[str] = set()
    for line in text.splitlines():
        base = field_base_type(line)
        if base is None or base in PRIMITIVES:
            continue
        found.add(base if '/' in base else f'{package}/{base}')
    return sorted(found)


@cache
def _msg_text(package: str, name: str) -> str:
    return definition_file(f'{package}/msg/{name}').read_text()


def message_definition(type_name: str) -> str:
    """The full definition text of 'pkg/msg/Type' (InterfaceError if a file is missing)."""
    package, kind, name = split_type(type_name)
    if kind != 'msg':
        raise ValueError(f'{type_name} is not a message type')
    seen: set[str] = set()

    def expand(pkg: str, type_: str) -> str:
        text = _msg_text(pkg, type_)
        out = text
        for dep in dependencies(text, pkg):
            if dep in seen:
                continue
            seen.add(dep)
            dep_pkg, _, dep_name = dep.partition('/')
            out += f'\n{SEPARATOR}\nMSG: {dep}\n' + expand(dep_pkg, dep_name)
        return out

    return expand(package, name)
