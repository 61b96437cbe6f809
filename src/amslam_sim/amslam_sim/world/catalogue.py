"""The simulator's object catalogue: door sweeps, the acceptance table and colours.

The types, their affordances and nominal sizes are the shared object vocabulary
(:mod:`amslam_common.objects`); this module adds what only the simulator needs. The catalogue is
the simulator's own data (it never reads ALFRED's files). Colours are RGB uint8, one flat colour
per type, chosen far apart (see ``colour``), in the vocabulary's (append-only) type order.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from amslam_common.objects import TYPE_NAMES, kind

# Door clearance: cells in front of the object that the agent must not stand in to open or close
# it (the door's sweep). Objects not listed open without clearance.
DOOR_SWEEP_CELLS: dict[str, int] = {'Fridge': 2, 'Cabinet': 1, 'Drawer': 1, 'Safe': 1}


def door_sweep_cells(object_type: str) -> int:
    """Depth in 0.25 m cells of the door's sweep in front of an openable object (0: none)."""
    return DOOR_SWEEP_CELLS.get(object_type, 0)


# ---------------------------------------------------------------------------------------------
# Receptacle acceptance: which object types each receptacle type accepts (ALFRED's rules as the
# project restates them for its object set).
_FRUIT_VEG = ('Apple', 'Lettuce', 'Potato', 'Tomato')
_SLICES = ('AppleSliced', 'LettuceSliced', 'PotatoSliced', 'TomatoSliced')
_CUTLERY = ('ButterKnife', 'Fork', 'Knife', 'Ladle', 'Spatula', 'Spoon')
_SMALL_THINGS = ('CD', 'CellPhone', 'CreditCard', 'KeyChain', 'Pen', 'Pencil', 'Watch')
_SOFT = ('BasketBall', 'Book', 'Box', 'CellPhone', 'Cloth', 'CreditCard', 'KeyChain', 'Laptop',
         'Newspaper', 'Pillow', 'RemoteControl')
_TABLE_TOP = (
    'AlarmClock', *_FRUIT_VEG, *_SLICES, 'BaseballBat', 'BasketBall', 'Book', 'Bowl', 'Box',
    'Bread', 'BreadSliced', 'ButterKnife', 'CD', 'Candle', 'CellPhone', 'Cloth', 'CreditCard',
    'Cup', 'DishSponge', 'Egg', 'EggCracked', 'Fork', 'Glassbottle', 'HandTowel', 'Kettle',
    'KeyChain', 'Knife', 'Ladle', 'Laptop', 'Mug', 'Newspaper', 'Pan', 'PaperTowelRoll', 'Pen',
    'Pencil', 'PepperShaker', 'Plate', 'Pot', 'RemoteControl', 'SaltShaker', 'SoapBar',
    'SoapBottle', 'Spatula', 'Spoon', 'SprayBottle', 'Statue', 'TennisRacket', 'TissueBox',
    'ToiletPaper', 'Vase', 'Watch', 'WateringCan', 'WineBottle',
)
_DESK = (
    'AlarmClock', 'BasketBall', 'Book', 'Bowl', 'Box', 'CD', 'Candle', 'CellPhone', 'Cloth',
    'CreditCard', 'Cup', 'Glassbottle', 'KeyChain', 'Laptop', 'Mug', 'Newspaper', 'Pen', 'Pencil',
    'Plate', 'RemoteControl', 'SoapBottle', 'SprayBottle', 'Statue', 'TennisRacket', 'TissueBox',
    'ToiletPaper', 'Vase', 'Watch', 'WateringCan', 'WineBottle',
)
_DRAWER = (
    'Book', 'ButterKnife', 'CD', 'Candle', 'CellPhone', 'Cloth', 'CreditCard', 'DishSponge', 'Fork',
    'HandTowel', 'KeyChain', 'Knife', 'Ladle', 'Newspaper', 'Pen', 'Pencil', 'PepperShaker',
    'RemoteControl', 'SaltShaker', 'SoapBar', 'SoapBottle', 'Spatula', 'Spoon', 'SprayBottle',
    'TissueBox', 'ToiletPaper', 'Watch',
)
_CABINET = (
    'Book', 'Bowl', 'Box', 'CD', 'Candle', 'Cloth', 'Cup', 'DishSponge', 'Glassbottle',
    'HandTowel', 'Kettle', 'Ladle', 'Mug', 'Newspaper', 'Pan', 'PepperShaker', 'Plate', 'Plunger',
    'Pot', 'SaltShaker', 'SoapBar', 'SoapBottle', 'SprayBottle', 'TissueBox', 'ToiletPaper',
    'Vase', 'WateringCan', 'WineBottle',
)
_SHELF = (
    'AlarmClock', 'Book', 'Bowl', 'Box', 'CD', 'Candle', 'CellPhone', 'Cloth', 'CreditCard', 'Cup',
    'DishSponge', 'Glassbottle', 'HandTowel', 'Kettle', 'KeyChain', 'Mug', 'Newspaper',
    'PaperTowelRoll', 'Pen', 'Pencil', 'PepperShaker', 'Plate', 'Pot', 'RemoteControl',
    'SaltShaker', 'SoapBar', 'SoapBottle', 'SprayBottle', 'Statue', 'TissueBox', 'ToiletPaper',
    'Vase', 'Watch', 'WateringCan', 'WineBottle',
)
_COLD = (*_FRUIT_VEG, *_SLICES, 'Bowl', 'Bread', 'BreadSliced', 'Cup', 'Egg', 'EggCracked',
         'Glassbottle', 'Mug', 'Pan', 'Plate', 'Pot', 'WineBottle')
_HOT = ('Apple', 'AppleSliced', 'Bowl', 'Bread', 'BreadSliced', 'Cup', 'Egg', 'EggCracked',
        'Glassbottle', 'Mug', 'Plate', 'Potato', 'PotatoSliced', 'Tomato', 'TomatoSliced')
_SINK = (*_FRUIT_VEG, *_SLICES, *_CUTLERY, 'Bowl', 'Cloth', 'Cup', 'DishSponge', 'Egg',
         'EggCracked', 'Glassbottle', 'HandTowel', 'Kettle', 'Mug', 'Pan', 'Plate', 'Pot',
         'SoapBar')
_IN_PAN = (*_FRUIT_VEG, *_SLICES, *_CUTLERY, 'DishSponge', 'Egg', 'EggCracked')
_BOWL = (*_FRUIT_VEG, *_SLICES, *_CUTLERY, *_SMALL_THINGS, 'Candle', 'Cloth', 'DishSponge', 'Egg',
         'EggCracked', 'Mug', 'RemoteControl')
_PLATE = (*_BOWL, 'AlarmClock', 'Book', 'Bread', 'BreadSliced', 'Glassbottle', 'TissueBox')
_GARBAGE = (*_FRUIT_VEG, *_SLICES, 'Bread', 'BreadSliced', 'CD', 'Cloth', 'DishSponge', 'Egg',
            'EggCracked', 'HandTowel', 'Newspaper', 'Pen', 'Pencil', 'SoapBar', 'SoapBottle',
            'SprayBottle', 'TissueBox', 'ToiletPaper', 'WineBottle')
_CART = ('Candle', 'Cloth', 'DishSponge', 'HandTowel', 'Mug', 'PaperTowelRoll', 'Plunger',
         'SoapBar', 'SoapBottle', 'SprayBottle', 'Statue', 'TissueBox', 'ToiletPaper', 'Vase')
_TOILET = ('Candle', 'Cloth', 'DishSponge', 'HandTowel', 'Newspaper', 'SoapBar', 'SoapBottle',
           'SprayBottle', 'TissueBox', 'ToiletPaper')

RECEPTACLE_ACCEPTS: dict[str, frozenset[str]] = {
    name: frozenset(types) for name, types in {
        'ArmChair': _SOFT, 'Sofa': _SOFT, 'Ottoman': _SOFT,
        'Bed': ('BaseballBat', 'BasketBall', 'Book', 'CellPhone', 'Laptop', 'Newspaper', 'Pillow',
                'TennisRacket', 'TeddyBear'),
        'BathtubBasin': ('Cloth', 'DishSponge', 'HandTowel', 'SoapBar'),
        'Bowl': _BOWL, 'Plate': _PLATE, 'Pan': _IN_PAN, 'Pot': _IN_PAN,
        'Box': ('AlarmClock', 'Book', 'CD', 'Candle', 'CellPhone', 'Cloth', 'CreditCard',
                'DishSponge', 'Glassbottle', 'KeyChain', 'Mug', 'Pen', 'Pencil', 'RemoteControl',
                'Statue', 'TissueBox', 'Vase', 'Watch'),
        'Cup': ('ButterKnife', 'Fork', 'Spoon'),
        'Mug': ('ButterKnife', 'Fork', 'KeyChain', 'Knife', 'Pen', 'Pencil', 'Spoon', 'Watch'),
        'Cabinet': _CABINET, 'Cart': _CART, 'CoffeeMachine': ('Mug',),
        'CounterTop': _TABLE_TOP, 'DiningTable': _TABLE_TOP, 'SideTable': _TABLE_TOP,
        'CoffeeTable': _TABLE_TOP, 'Desk': _DESK, 'Dresser': _DESK, 'Drawer': _DRAWER,
        'Fridge': _COLD, 'Microwave': _HOT, 'SinkBasin': _SINK, 'GarbageCan': _GARBAGE,
        'HandTowelHolder': ('HandTowel',), 'TowelHolder': ('Towel',),
        'ToiletPaperHanger': ('ToiletPaper',), 'LaundryHamper': ('Cloth',),
        'Safe': ('CD', 'CellPhone', 'CreditCard', 'KeyChain', 'Statue', 'Vase', 'Watch'),
        'Shelf': _SHELF, 'StoveBurner': ('Kettle', 'Pan', 'Pot'), 'Toaster': ('BreadSliced',),
        'Toilet': _TOILET,
    }.items()
}


def accepts(receptacle_type: str, object_type: str) -> bool:
    """True when a receptacle of this type takes an object of that type."""
    return object_type in RECEPTACLE_ACCEPTS.get(receptacle_type, frozenset())


def receptacles_accepting(object_type: str) -> tuple[str, ...]:
    """Receptacle types that take an object type, in catalogue order."""
    return tuple(r for r in TYPE_NAMES if accepts(r, object_type))


# ---------------------------------------------------------------------------------------------
# Colours: one flat RGB colour per type, far apart from each other.
_STRUCTURE_COLOURS = {
    'Floor': (150, 124, 96), 'Wall': (206, 200, 186), 'Ceiling': (236, 236, 232),
    'Window': (150, 200, 235), 'Door': (120, 80, 50),
}


@cache
def _palette() -> dict[str, tuple[int, int, int]]:
    """Greedy farthest-point colours from an RGB lattice, in catalogue order (deterministic)."""
    levels = np.linspace(30, 235, 9)
    grid = np.stack(np.meshgrid(levels, levels, levels, indexing='ij'), -1).reshape(-1, 3)
    fixed = np.array(list(_STRUCTURE_COLOURS.values()), dtype=float)
    dist = np.min(np.linalg.norm(grid[:, None] - fixed[None], axis=-1), axis=1)
    colours = dict(_STRUCTURE_COLOURS)
    for name in TYPE_NAMES:
        if name in colours:
            continue
        best = int(np.argmax(dist))
        r, g, b = (int(c) for c in grid[best])
        colours[name] = (r, g, b)
        dist = np.minimum(dist, np.linalg.norm(grid - grid[best], axis=1))
    return colours


def colour(object_type: str) -> tuple[int, int, int]:
    """Flat RGB colour of a type (uint8 values)."""
    kind(object_type)
    return _palette()[object_type]
