"""ALFRED's object tables as constraints on a task reading (``constants.json``).

- which receptacle accepts which object types (``VAL_RECEPTACLE_OBJECTS``; ALFRED's table names
  every table ``TableTop``: DiningTable, CoffeeTable and SideTable are looked up under it);
- which objects can be heated, cooled, cleaned, sliced, toggled (``VAL_ACTION_OBJECTS``);
- the movable receptacles (``MOVABLE_RECEPTACLES``).

On alfred_train, every task's parent receptacle accepts its object (or its movable receptacle),
every movable receptacle accepts its object, and every heated / cooled / cleaned / sliced object
is of an allowed type: those are hard constraints of the reader. Where an object stands at the
start is not always a receptacle the table allows (1.4% of the start locations the labels give:
a remote control on a TV stand, a candle on a bathtub's rim): a soft one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .templates import KNIVES

TABLE_ALIASES: dict[str, str] = {'DiningTable': 'TableTop', 'CoffeeTable': 'TableTop',
                                 'SideTable': 'TableTop'}
ACTION_SETS: dict[str, str] = {'HeatObject': 'Heatable', 'CoolObject': 'Coolable',
                               'CleanObject': 'Cleanable', 'SliceObject': 'Sliceable',
                               'ToggleObject': 'Toggleable'}


@dataclass(frozen=True)
class Constraints:
    """The tables, as sets (see the module docstring)."""

    receptacle_objects: Mapping[str, frozenset[str]]
    action_objects: Mapping[str, frozenset[str]]
    movable: frozenset[str]

    @classmethod
    def from_constants(cls, constants: Mapping[str, Any]) -> Constraints:
        return cls({k: frozenset(v) for k, v in constants['VAL_RECEPTACLE_OBJECTS'].items()},
                   {k: frozenset(v) for k, v in constants['VAL_ACTION_OBJECTS'].items()},
                   frozenset(constants['MOVABLE_RECEPTACLES']))

    def to_constants(self) -> dict[str, Any]:
        """The tables in ``constants.json``'s format (for a checkpoint's sidecar)."""
        return {'VAL_RECEPTACLE_OBJECTS': {k: sorted(v) for k, v in
                                           sorted(self.receptacle_objects.items())},
                'VAL_ACTION_OBJECTS': {k: sorted(v) for k, v in
                                       sorted(self.action_objects.items())},
                'MOVABLE_RECEPTACLES': sorted(self.movable)}

    def accepts(self, receptacle: str, object_type: str) -> bool | None:
        """Whether ``receptacle`` takes ``object_type``; None where the table does not say."""
        table = self.receptacle_objects.get(TABLE_ALIASES.get(receptacle, receptacle))
        return None if table is None else object_type in table

    def allows(self, action: str, object_type: str) -> bool:
        """Whether ``action`` (Heat/Cool/Clean/Slice/ToggleObject) can act on the type."""
        group = ACTION_SETS.get(action)
        return True if group is None else object_type in self.action_objects.get(group, ())

    def role_allows(self, role: str, object_type: str, actions: Sequence[tuple[str, bool]]
                    ) -> bool:
        """A type for a role: knives for the knife, movable receptacles for the movable one,
        and every ``(action, sliced)`` the role's object undergoes allowed."""
        if role == 'knife' and object_type not in KNIVES:
            return False
        if role == 'mrecep' and object_type not in self.movable:
            return False
        for action, sliced in actions:
            name = object_type + 'Sliced' if sliced and action != 'SliceObject' else object_type
            if not self.allows(action, name):
                return False
        return True
