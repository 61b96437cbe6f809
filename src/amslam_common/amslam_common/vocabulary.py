"""Object type vocabulary shared by the simulator, the map and the parsers.

Type names are ALFRED's (CamelCase). The paper's 20 large object types are the channels of the
semantic map, in the order of its appendix; the last channel is the navigable area.
"""

from __future__ import annotations

LARGE_TYPES: tuple[str, ...] = (
    'ArmChair', 'Chair', 'Cart', 'Sofa', 'Shelf', 'Drawer', 'Cabinet', 'CounterTop', 'Sink',
    'StoveBurner', 'Fridge', 'Bed', 'Dresser', 'Toilet', 'Bathtub', 'Ottoman', 'DiningTable',
    'SideTable', 'CoffeeTable', 'Desk',
)
N_LARGE = len(LARGE_TYPES)
NAVIGABLE_CHANNEL = N_LARGE
MAP_CHANNELS: tuple[str, ...] = (*LARGE_TYPES, 'Navigable')

# Parts that ALFRED names separately but the map draws as their large object.
_MAP_ALIASES = {'SinkBasin': 'Sink', 'BathtubBasin': 'Bathtub'}

STRUCTURE_TYPES: tuple[str, ...] = ('Floor', 'Wall', 'Ceiling', 'Window', 'Door')

NAVIGATION_ACTIONS: tuple[str, ...] = (
    'MoveAhead', 'RotateLeft', 'RotateRight', 'LookUp', 'LookDown',
)
INTERACTION_ACTIONS: tuple[str, ...] = (
    'PickupObject', 'PutObject', 'OpenObject', 'CloseObject', 'ToggleObjectOn', 'ToggleObjectOff',
    'SliceObject',
)
SUBGOAL_TYPES: tuple[str, ...] = (
    'GotoLocation', 'PickupObject', 'PutObject', 'CoolObject', 'HeatObject', 'CleanObject',
    'SliceObject', 'ToggleObject',
)
TASK_TYPES: tuple[str, ...] = (
    'pick_and_place_simple', 'pick_two_obj_and_place', 'look_at_obj_in_light',
    'pick_clean_then_place_in_recep', 'pick_heat_then_place_in_recep',
    'pick_cool_then_place_in_recep', 'pick_and_place_with_movable_recep',
)


def map_type(object_type: str) -> str:
    """The large type an object is drawn as on the map (itself, or its alias)."""
    return _MAP_ALIASES.get(object_type, object_type)


def is_large(object_type: str) -> bool:
    """True for the paper's large types (and their aliases such as SinkBasin)."""
    return map_type(object_type) in LARGE_TYPES


def map_channel(object_type: str) -> int | None:
    """Semantic-map channel of a type, or None for small types and structure."""
    name = map_type(object_type)
    return LARGE_TYPES.index(name) if name in LARGE_TYPES else None
