"""ALFRED's object tables (constants.json), read from the data directory at run time.

``VAL_RECEPTACLE_OBJECTS`` (which receptacle type accepts which object types) is stored in the
file as the text of a Python dict literal; it is parsed with :func:`ast.literal_eval`.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from amslam_sim.alfred import data as alfred_data
from amslam_sim.world.scene import SceneRules

# Pieces SliceObject makes in a replica, per sliceable type: the piece type and how many. The
# counts are the highest piece index ALFRED's experts use in train + valid_seen (AppleSliced_2,
# BreadSliced_8, LettuceSliced_7, PotatoSliced_8, TomatoSliced_6) plus one, so every piece an
# expert handles exists.
SLICE_PIECES: dict[str, tuple[str, int]] = {
    'Apple': ('AppleSliced', 3), 'Bread': ('BreadSliced', 9), 'Egg': ('EggCracked', 1),
    'Lettuce': ('LettuceSliced', 8), 'Potato': ('PotatoSliced', 9),
    'Tomato': ('TomatoSliced', 7),
}


# ALFRED's table has one entry, TableTop, for every kind of table.
TABLE_ALIASES: dict[str, str] = {'DiningTable': 'TableTop', 'CoffeeTable': 'TableTop',
                                 'SideTable': 'TableTop'}
# What AI2-THOR accepted beyond VAL_RECEPTACLE_OBJECTS (which ALFRED uses to generate goals):
# after slicing, ALFRED's experts put the knife down in these receptacles (411 of 12,007 expert
# puts in train + valid_seen), and AI2-THOR took it every time.
EXTRA_ACCEPTS: dict[str, tuple[str, ...]] = {
    receptacle: ('Knife', 'ButterKnife')
    for receptacle in ('Fridge', 'Microwave', 'Cabinet', 'GarbageCan')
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


def scene_rules(t: AlfredTables) -> SceneRules:
    """Interaction rules of a replica scene: ALFRED's acceptance table, no door sweeps (AI2-THOR
    as ALFRED ran it never refused to open a door next to the agent: experts open fridges from
    0.3 m in front of them) and the replica's slice counts."""
    return SceneRules(accepts=t.accepts, door_sweep_cells={}, sliced_into=SLICE_PIECES)


def _table(value: Any) -> dict[str, list[str]]:
    return ast.literal_eval(value) if isinstance(value, str) else dict(value)


@lru_cache(maxsize=4)
def tables(directory: str | None = None) -> AlfredTables:
    """ALFRED's tables from ``constants.json`` of a data directory."""
    c = alfred_data.constants(directory)
    actions = _table(c['VAL_ACTION_OBJECTS'])
    raw = _table(c['VAL_RECEPTACLE_OBJECTS'])
    accepts = {k: frozenset(v) for k, v in raw.items()}
    for name, alias in TABLE_ALIASES.items():
        if alias in raw:
            accepts[name] = accepts.get(name, frozenset()) | frozenset(raw[alias])
    for name, extra in EXTRA_ACCEPTS.items():
        accepts[name] = accepts.get(name, frozenset()) | frozenset(extra)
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
