"""The object vocabulary: ALFRED's object types and what each can do (its affordances).

Shared by the simulator (which adds appearance, acceptance and door sweeps in
``amslam_sim.world.catalogue``) and the agent's policies (which need to know what is openable,
toggleable, pickupable, ... without reading the simulator). Sizes are nominal, metres
``(sx, sy, sz)``: extent along world x (the object's long horizontal axis by default), along world
y, and height. The table order is append-only: the simulator's flat colours follow it.
"""

from __future__ import annotations

from dataclasses import dataclass

from amslam_common.vocabulary import LARGE_TYPES, STRUCTURE_TYPES, is_large

# Flag letters used in the table below.
#   P pickupable, O openable, T toggleable, S sliceable, R receptacle, M movable receptacle,
#   H heatable, C coolable, L cleanable, D dirtyable (may start dirty), F floor standing (blocks
#   the navigation grid when it stands on the floor), W wall mounted.


@dataclass(frozen=True)
class ObjectKind:
    """What one object type can do, and its nominal size in metres."""

    name: str
    size: tuple[float, float, float]
    pickupable: bool = False
    openable: bool = False
    toggleable: bool = False
    sliceable: bool = False
    receptacle: bool = False
    movable_receptacle: bool = False
    heatable: bool = False
    coolable: bool = False
    cleanable: bool = False
    dirtyable: bool = False
    floor_standing: bool = False
    wall_mounted: bool = False

    @property
    def is_large(self) -> bool:
        """One of the paper's 20 large (map) types, or an alias such as SinkBasin."""
        return is_large(self.name)

    @property
    def is_structure(self) -> bool:
        return self.name in STRUCTURE_TYPES


_FLAG_NAMES = {
    'P': 'pickupable', 'O': 'openable', 'T': 'toggleable', 'S': 'sliceable', 'R': 'receptacle',
    'M': 'movable_receptacle', 'H': 'heatable', 'C': 'coolable', 'L': 'cleanable',
    'D': 'dirtyable', 'F': 'floor_standing', 'W': 'wall_mounted',
}

# (type, sx, sy, sz, flags). Append new types at the end (colours follow the order).
_TABLE: tuple[tuple[str, float, float, float, str], ...] = (
    # structure
    ('Floor', 8.0, 8.0, 0.0, ''), ('Wall', 8.0, 0.1, 2.6, ''), ('Ceiling', 8.0, 8.0, 0.0, ''),
    ('Window', 1.2, 0.03, 1.1, 'W'), ('Door', 0.9, 0.04, 2.05, 'W'),
    # the paper's large types (and the basins that stand for Sink / Bathtub)
    ('ArmChair', 0.8, 0.8, 0.85, 'RF'), ('Chair', 0.45, 0.45, 0.9, 'F'),
    ('Cart', 0.5, 0.5, 0.8, 'RF'), ('Sofa', 2.0, 0.9, 0.85, 'RF'),
    ('Shelf', 1.0, 0.4, 1.6, 'RF'), ('Drawer', 0.5, 0.45, 0.18, 'OR'),
    ('Cabinet', 0.5, 0.6, 0.8, 'ORF'), ('CounterTop', 2.0, 0.7, 0.9, 'RF'),
    ('SinkBasin', 0.5, 0.4, 0.18, 'R'), ('StoveBurner', 0.22, 0.22, 0.02, 'RT'),
    ('Fridge', 0.75, 0.75, 1.8, 'ORF'), ('Bed', 1.75, 2.0, 0.95, 'RF'),
    ('Dresser', 1.2, 0.5, 0.9, 'RF'), ('Toilet', 0.45, 0.7, 0.75, 'RF'),
    ('BathtubBasin', 1.6, 0.75, 0.55, 'RF'), ('Ottoman', 0.5, 0.5, 0.4, 'RF'),
    ('DiningTable', 1.4, 0.9, 0.75, 'RF'), ('SideTable', 0.45, 0.45, 0.6, 'RF'),
    ('CoffeeTable', 1.0, 0.5, 0.45, 'RF'), ('Desk', 1.2, 0.6, 0.75, 'RF'),
    # food (sliceable and their pieces)
    ('Apple', 0.08, 0.08, 0.09, 'PSHCL'), ('Bread', 0.28, 0.14, 0.12, 'PSHC'),
    ('Egg', 0.05, 0.05, 0.06, 'PSHCL'), ('Lettuce', 0.16, 0.16, 0.14, 'PSCL'),
    ('Potato', 0.11, 0.07, 0.07, 'PSHCL'), ('Tomato', 0.08, 0.08, 0.07, 'PSHCL'),
    ('AppleSliced', 0.02, 0.08, 0.09, 'PHCL'), ('BreadSliced', 0.03, 0.14, 0.12, 'PHC'),
    ('EggCracked', 0.06, 0.06, 0.02, 'PHC'), ('LettuceSliced', 0.03, 0.16, 0.14, 'PCL'),
    ('PotatoSliced', 0.02, 0.07, 0.07, 'PHCL'), ('TomatoSliced', 0.02, 0.08, 0.07, 'PHCL'),
    # dishes (movable receptacles) and kitchen tools
    ('Bowl', 0.16, 0.16, 0.07, 'PRMHCLD'), ('Cup', 0.08, 0.08, 0.11, 'PRMHCLD'),
    ('Mug', 0.1, 0.08, 0.1, 'PRMHCLD'), ('Plate', 0.24, 0.24, 0.02, 'PRMHCLD'),
    ('Pan', 0.3, 0.26, 0.06, 'PRMCLD'), ('Pot', 0.24, 0.24, 0.14, 'PRMCLD'),
    ('Box', 0.32, 0.25, 0.2, 'PORMF'), ('Kettle', 0.18, 0.14, 0.2, 'PL'),
    ('Fork', 0.18, 0.03, 0.02, 'PL'), ('Spoon', 0.17, 0.04, 0.02, 'PL'),
    ('Knife', 0.26, 0.03, 0.02, 'PL'), ('ButterKnife', 0.2, 0.025, 0.015, 'PL'),
    ('Spatula', 0.3, 0.07, 0.03, 'PL'), ('Ladle', 0.3, 0.08, 0.06, 'PL'),
    ('SaltShaker', 0.04, 0.04, 0.09, 'P'), ('PepperShaker', 0.04, 0.04, 0.09, 'P'),
    ('DishSponge', 0.1, 0.06, 0.03, 'PL'), ('SoapBottle', 0.07, 0.07, 0.18, 'P'),
    ('WineBottle', 0.08, 0.08, 0.3, 'PC'), ('Glassbottle', 0.07, 0.07, 0.25, 'P'),
    ('PaperTowelRoll', 0.12, 0.12, 0.25, 'P'),
    # office, electronics, decor, sport
    ('Book', 0.22, 0.16, 0.04, 'P'), ('CellPhone', 0.14, 0.07, 0.012, 'P'),
    ('CreditCard', 0.085, 0.055, 0.006, 'P'), ('KeyChain', 0.07, 0.05, 0.02, 'P'),
    ('RemoteControl', 0.18, 0.05, 0.025, 'P'), ('Laptop', 0.34, 0.24, 0.03, 'P'),
    ('Pen', 0.14, 0.012, 0.012, 'P'), ('Pencil', 0.17, 0.01, 0.01, 'P'),
    ('Newspaper', 0.3, 0.22, 0.02, 'P'), ('Watch', 0.05, 0.04, 0.015, 'P'),
    ('AlarmClock', 0.12, 0.07, 0.1, 'P'), ('CD', 0.12, 0.12, 0.005, 'P'),
    ('Statue', 0.1, 0.1, 0.22, 'P'), ('Vase', 0.12, 0.12, 0.25, 'P'),
    ('Candle', 0.07, 0.07, 0.1, 'P'), ('Pillow', 0.45, 0.3, 0.12, 'P'),
    ('TissueBox', 0.2, 0.11, 0.1, 'P'), ('TeddyBear', 0.25, 0.2, 0.3, 'PF'),
    ('WateringCan', 0.3, 0.14, 0.22, 'P'), ('BasketBall', 0.24, 0.24, 0.24, 'PF'),
    ('BaseballBat', 0.8, 0.07, 0.07, 'P'), ('TennisRacket', 0.65, 0.26, 0.04, 'P'),
    # bathroom things
    ('Cloth', 0.25, 0.2, 0.02, 'PL'), ('HandTowel', 0.3, 0.15, 0.04, 'P'),
    ('Towel', 0.5, 0.25, 0.05, 'P'), ('SoapBar', 0.09, 0.06, 0.03, 'PL'),
    ('ToiletPaper', 0.11, 0.11, 0.11, 'P'), ('SprayBottle', 0.1, 0.07, 0.25, 'P'),
    ('Plunger', 0.15, 0.15, 0.45, 'PF'), ('ScrubBrush', 0.12, 0.12, 0.35, 'PF'),
    # appliances and fixtures (not pickupable)
    ('Microwave', 0.5, 0.38, 0.3, 'ORT'), ('CoffeeMachine', 0.25, 0.3, 0.35, 'RT'),
    ('Toaster', 0.28, 0.18, 0.2, 'RT'), ('Faucet', 0.06, 0.2, 0.25, 'T'),
    ('StoveKnob', 0.05, 0.04, 0.05, 'T'), ('GarbageCan', 0.3, 0.3, 0.4, 'RF'),
    ('LaundryHamper', 0.45, 0.35, 0.6, 'RF'), ('Safe', 0.45, 0.45, 0.5, 'ORF'),
    ('TowelHolder', 0.5, 0.08, 0.04, 'RW'), ('HandTowelHolder', 0.22, 0.08, 0.04, 'RW'),
    ('ToiletPaperHanger', 0.16, 0.1, 0.04, 'RW'), ('DeskLamp', 0.18, 0.18, 0.45, 'T'),
    ('FloorLamp', 0.35, 0.35, 1.6, 'TF'), ('Television', 0.9, 0.08, 0.55, 'T'),
    ('HousePlant', 0.3, 0.3, 0.5, 'F'), ('Painting', 0.8, 0.04, 0.6, 'W'),
    ('Mirror', 0.6, 0.03, 0.8, 'W'),
    # types of the ALFRED replica (amslam_sim.alfred.replica) that procedural rooms do not use
    ('TVStand', 1.2, 0.5, 0.6, 'RF'), ('Boots', 0.3, 0.25, 0.3, 'PF'),
    ('Footstool', 0.45, 0.45, 0.45, 'F'),
)


def _make_kind(row: tuple[str, float, float, float, str]) -> ObjectKind:
    name, sx, sy, sz, flags = row
    unknown = set(flags) - set(_FLAG_NAMES)
    if unknown:
        raise ValueError(f'catalogue row {name}: unknown flags {sorted(unknown)}')
    return ObjectKind(name, (sx, sy, sz), **{_FLAG_NAMES[f]: True for f in flags})


KINDS: dict[str, ObjectKind] = {row[0]: _make_kind(row) for row in _TABLE}
TYPE_NAMES: tuple[str, ...] = tuple(KINDS)

SMALL_TYPES: tuple[str, ...] = tuple(
    t for t in TYPE_NAMES if t not in LARGE_TYPES and not KINDS[t].is_structure
    and t not in ('SinkBasin', 'BathtubBasin')
)
PICKUPABLE_TYPES: tuple[str, ...] = tuple(t for t in TYPE_NAMES if KINDS[t].pickupable)
MOVABLE_RECEPTACLES: tuple[str, ...] = ('Bowl', 'Box', 'Cup', 'Mug', 'Plate', 'Pan', 'Pot')
KNIFE_TYPES: tuple[str, ...] = ('Knife', 'ButterKnife')
LAMP_TYPES: tuple[str, ...] = ('DeskLamp', 'FloorLamp')

# What slicing an object produces: piece type and number of pieces.
SLICED_INTO: dict[str, tuple[str, int]] = {
    'Apple': ('AppleSliced', 4), 'Bread': ('BreadSliced', 6), 'Egg': ('EggCracked', 1),
    'Lettuce': ('LettuceSliced', 4), 'Potato': ('PotatoSliced', 4),
    'Tomato': ('TomatoSliced', 4),
}

def kind(object_type: str) -> ObjectKind:
    """The catalogue entry of a type; raises KeyError naming the known types on a miss."""
    try:
        return KINDS[object_type]
    except KeyError:
        raise KeyError(f'unknown object type {object_type!r}; known: {", ".join(TYPE_NAMES)}') \
            from None
