"""Instance id -> object type tables, as oracles receive them from the simulator."""

from __future__ import annotations

import re
from collections.abc import Mapping

IdTableEntry = str | tuple[str, str]
"""An entry: an object type (``'Apple'``), an ALFRED objectId (``'Apple|-1.0|0.9|0.2'``), or a
``(objectId, object_type)`` pair."""

_SLICE_SUFFIX = re.compile(r'^([A-Za-z]+)_\d+$')


def parse_entry(entry: IdTableEntry) -> tuple[str, str | None]:
    """``(object_type, object_id or None)`` of one id-table entry.

    An objectId's type is its first ``|`` field, except for ALFRED's derived instances whose last
    field is ``Name_k`` (``'Apple|...|AppleSliced_0'`` -> ``'AppleSliced'``).
    """
    if isinstance(entry, tuple):
        object_id, object_type = entry
        return object_type, object_id
    if '|' not in entry:
        return entry, None
    fields = entry.split('|')
    m = _SLICE_SUFFIX.match(fields[-1])
    return (m.group(1) if m else fields[0]), entry


def types_of(table: Mapping[int, IdTableEntry]) -> dict[int, str]:
    """``{instance id: object_type}`` of a table."""
    return {int(k): parse_entry(v)[0] for k, v in table.items()}
