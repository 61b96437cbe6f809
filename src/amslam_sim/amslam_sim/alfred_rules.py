"""ALFRED's object tables (constants.json), read from the data directory at run time.

``VAL_RECEPTACLE_OBJECTS`` (which receptacle type accepts which object types) is stored in the
file as the text of a Python dict literal; it is parsed with :func:`ast.literal_eval`.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from amslam_sim import alfred_data

# Pieces SliceObject makes in a replica, per sliceable type: the piece type and how many. The
# counts are the highest piece index ALFRED's experts use (``AppleSliced_2`` ... ``TomatoSliced_6``)
# plus one, so every piece an expert handles exists.
SLICE_PIECES: dict[str, tuple[str, int]] = {
    'Apple': ('AppleSliced', 3), 'Bread': ('BreadSliced', 7), 'Egg': ('EggCracked', 1),
    'Lettuce': ('LettuceSliced', 8), 'Potato': ('PotatoSliced', 8),
    'Tomato': ('TomatoSliced', 7),
}


@dataclass(frozen=True)
class AlfredTables:
    """The parts of constants.json that drive affordances."""

    accepts: dict[str, frozenset[str]]
    openable: frozenset[str]
    heatable: frozenset[str]
    coolable: frozenset[str]
    cleanable: frozenset[str]
    sliceable: frozenset[str]
    toggleable: frozenset[str]
    movable_receptacles: frozenset[str]
    receptacles: frozenset[str]
    visibility_distance_m: float

    def accepts_type(self, receptacle_type: str, object_type: str) -> bool:
        return object_type in self.accepts.get(receptacle_type, frozenset())


def _table(value: Any) -> dict[str, list[str]]:
    return ast.literal_eval(value) if isinstance(value, str) else dict(value)


@lru_cache(maxsize=4)
def tables(directory: str | None = None) -> AlfredTables:
    """ALFRED's tables from ``constants.json`` of a data directory."""
    c = alfred_data.constants(directory)
    actions = _table(c['VAL_ACTION_OBJECTS'])
    accepts = {k: frozenset(v) for k, v in _table(c['VAL_RECEPTACLE_OBJECTS']).items()}
    return AlfredTables(
        accepts=accepts,
        openable=frozenset(c['OPENABLE_CLASS_LIST']),
        heatable=frozenset(actions['Heatable']), coolable=frozenset(actions['Coolable']),
        cleanable=frozenset(actions['Cleanable']), sliceable=frozenset(actions['Sliceable']),
        toggleable=frozenset(actions['Toggleable']),
        movable_receptacles=frozenset(c['MOVABLE_RECEPTACLES']),
        receptacles=frozenset(c['RECEPTACLES']),
        visibility_distance_m=float(c['VISIBILITY_DISTANCE']),
    )
