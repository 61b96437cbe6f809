"""Material families: the colour distributions and surface patterns objects are drawn from.

Every object type belongs to one family (wood furniture, white ceramics, steel appliances,
fabrics, ...) and the family, not the type, decides what an instance can look like: its colour is
drawn from the family's mixture of HSV ranges and its pattern from the family's patterns (names
of :mod:`amslam_sim.render.textures`). Several types share each family, so a colour does not
tell a Cabinet from a Drawer or a Mug from a Bowl. Colours are RGB in [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from amslam_common.objects import TYPE_NAMES


@dataclass(frozen=True)
class Swatch:
    """One component of a colour mixture: weight and HSV ranges (hue in degrees, wraps)."""

    weight: float
    hue: tuple[float, float]
    sat: tuple[float, float]
    val: tuple[float, float]


@dataclass(frozen=True)
class Family:
    """A material family.

    ``swatches``: the colour mixture. ``patterns``: surface patterns an instance may carry (at
    least two). ``contrast``: range of the pattern's brightness swing. ``palette``: how many
    materials a scene keeps per family, and ``shared`` the chance that an instance takes one of
    them (with a small jitter) instead of a fresh draw: the cabinets of one kitchen mostly match.
    """

    name: str
    swatches: tuple[Swatch, ...]
    patterns: tuple[str, ...]
    contrast: tuple[float, float] = (0.1, 0.3)
    palette: int = 1
    shared: float = 0.0


ANY = (0.0, 360.0)
_NATURAL_WOOD = Swatch(0.65, (18, 40), (0.35, 0.75), (0.25, 0.75))
_GREYS = Swatch(0.5, ANY, (0.0, 0.08), (0.15, 0.9))
_WHITES = Swatch(0.6, (20, 60), (0.0, 0.08), (0.8, 0.97))

FAMILIES: dict[str, Family] = {f.name: f for f in (
    Family('wood', (_NATURAL_WOOD, Swatch(0.2, ANY, (0.0, 0.08), (0.6, 0.95)),
                    Swatch(0.15, ANY, (0.2, 0.5), (0.35, 0.8))),
           ('grain_h', 'grain_v', 'planks', 'plain'), (0.15, 0.35), palette=2, shared=0.7),
    Family('stone', (_GREYS, Swatch(0.3, (25, 45), (0.1, 0.35), (0.45, 0.9)),
                     Swatch(0.2, ANY, (0.0, 0.15), (0.08, 0.3))),
           ('speckle', 'mottle', 'tiles_large', 'plain'), (0.15, 0.4), palette=1, shared=0.8),
    Family('ceramic', (_WHITES, Swatch(0.25, ANY, (0.08, 0.3), (0.7, 0.95)),
                       Swatch(0.15, ANY, (0.3, 0.7), (0.3, 0.8))),
           ('plain', 'speckle', 'stripes_h', 'dots'), (0.08, 0.25), palette=2, shared=0.4),
    Family('metal', (Swatch(0.55, (190, 230), (0.0, 0.08), (0.45, 0.85)),
                     Swatch(0.25, ANY, (0.0, 0.1), (0.08, 0.3)),
                     Swatch(0.2, ANY, (0.0, 0.05), (0.8, 0.95))),
           ('brushed', 'plain', 'speckle'), (0.08, 0.25), palette=2, shared=0.5),
    Family('fabric', (Swatch(0.7, ANY, (0.15, 0.7), (0.2, 0.85)),
                      Swatch(0.3, (20, 60), (0.0, 0.2), (0.3, 0.9))),
           ('weave', 'stripes_v', 'checker', 'dots', 'mottle'), (0.15, 0.45)),
    Family('glass', (Swatch(0.7, (150, 220), (0.05, 0.35), (0.45, 0.9)),
                     Swatch(0.3, (20, 150), (0.4, 0.8), (0.15, 0.45))),
           ('plain', 'mottle'), (0.1, 0.3)),
    Family('produce', (Swatch(0.25, (345, 375), (0.6, 0.9), (0.45, 0.85)),
                       Swatch(0.25, (70, 130), (0.45, 0.85), (0.35, 0.8)),
                       Swatch(0.15, (40, 60), (0.55, 0.9), (0.6, 0.95)),
                       Swatch(0.2, (20, 35), (0.4, 0.7), (0.3, 0.6)),
                       Swatch(0.15, (30, 45), (0.15, 0.4), (0.7, 0.95))),
           ('mottle', 'speckle', 'stripes_v'), (0.1, 0.35)),
    Family('paper', (Swatch(0.4, (30, 60), (0.0, 0.06), (0.8, 0.97)),
                     Swatch(0.25, (28, 40), (0.3, 0.55), (0.5, 0.8)),
                     Swatch(0.35, ANY, (0.3, 0.8), (0.3, 0.85))),
           ('plain', 'stripes_h', 'checker', 'mottle'), (0.1, 0.4)),
    Family('plastic', (Swatch(0.6, ANY, (0.3, 0.9), (0.3, 0.9)), _GREYS),
           ('plain', 'speckle', 'stripes_h'), (0.08, 0.3)),
    Family('paint', (Swatch(0.6, (20, 60), (0.0, 0.12), (0.75, 0.95)),
                     Swatch(0.3, ANY, (0.1, 0.3), (0.65, 0.92)),
                     Swatch(0.1, ANY, (0.3, 0.6), (0.35, 0.7))),
           ('plain', 'mottle', 'stripes_v', 'tiles_large', 'tiles_small'), (0.05, 0.25),
           palette=1, shared=0.85),
    Family('flooring', (Swatch(0.45, (18, 40), (0.35, 0.75), (0.25, 0.75)),
                        Swatch(0.35, (25, 45), (0.0, 0.3), (0.3, 0.9)),
                        Swatch(0.2, ANY, (0.1, 0.45), (0.25, 0.7))),
           ('planks', 'tiles_large', 'tiles_small', 'weave', 'speckle', 'checker'), (0.1, 0.4)),
    Family('ceiling', (Swatch(1.0, (20, 60), (0.0, 0.05), (0.82, 0.97)),),
           ('plain', 'speckle'), (0.03, 0.12)),
)}

_MEMBERS: dict[str, tuple[str, ...]] = {
    'wood': ('Door', 'Chair', 'Cart', 'Shelf', 'Drawer', 'Cabinet', 'Dresser', 'DiningTable',
             'SideTable', 'CoffeeTable', 'Desk', 'TVStand', 'Footstool', 'BaseballBat'),
    'stone': ('CounterTop', 'Statue'),
    'ceramic': ('SinkBasin', 'Toilet', 'BathtubBasin', 'Bowl', 'Cup', 'Mug', 'Plate', 'Vase',
                'SaltShaker', 'PepperShaker', 'SoapBar', 'Egg', 'EggCracked'),
    'metal': ('StoveBurner', 'Fridge', 'Pan', 'Pot', 'Kettle', 'Fork', 'Spoon', 'Knife',
              'ButterKnife', 'Spatula', 'Ladle', 'KeyChain', 'Watch', 'Microwave',
              'CoffeeMachine', 'Toaster', 'Faucet', 'StoveKnob', 'GarbageCan', 'Safe',
              'TowelHolder', 'HandTowelHolder', 'ToiletPaperHanger', 'DeskLamp', 'FloorLamp',
              'Laptop'),
    'fabric': ('ArmChair', 'Sofa', 'Bed', 'Ottoman', 'Pillow', 'TeddyBear', 'Cloth', 'HandTowel',
               'Towel', 'LaundryHamper', 'Boots', 'DishSponge'),
    'glass': ('Window', 'Mirror', 'WineBottle', 'Glassbottle', 'Television'),
    'produce': ('Apple', 'Bread', 'Lettuce', 'Potato', 'Tomato', 'AppleSliced', 'BreadSliced',
                'LettuceSliced', 'PotatoSliced', 'TomatoSliced', 'HousePlant'),
    'paper': ('Book', 'Newspaper', 'PaperTowelRoll', 'ToiletPaper', 'TissueBox', 'Box',
              'Painting', 'CD'),
    'plastic': ('SoapBottle', 'SprayBottle', 'CellPhone', 'CreditCard', 'RemoteControl', 'Pen',
                'Pencil', 'AlarmClock', 'Candle', 'WateringCan', 'BasketBall', 'TennisRacket',
                'Plunger', 'ScrubBrush'),
    'paint': ('Wall',), 'flooring': ('Floor',), 'ceiling': ('Ceiling',),
}
FAMILY_OF_TYPE: dict[str, str] = {t: f for f, types in _MEMBERS.items() for t in types}
DEFAULT_FAMILY = 'plastic'


def family_of(object_type: str) -> Family:
    """The family of a type (types not listed are plastic)."""
    return FAMILIES[FAMILY_OF_TYPE.get(object_type, DEFAULT_FAMILY)]


def unassigned_types() -> tuple[str, ...]:
    """Catalogue types that fall back on the default family (for a completeness test)."""
    return tuple(t for t in TYPE_NAMES if t not in FAMILY_OF_TYPE)


def hsv_to_rgb(hsv: np.ndarray) -> np.ndarray:
    """[..., 3] HSV (hue in degrees, s and v in [0, 1]) -> [..., 3] RGB in [0, 1]."""
    h = (hsv[..., 0] % 360.0) / 60.0
    s, v = hsv[..., 1], hsv[..., 2]
    k = np.stack([(5.0 + h) % 6.0, (3.0 + h) % 6.0, (1.0 + h) % 6.0], axis=-1)
    ramp = np.clip(np.minimum(k, 4.0 - k), 0.0, 1.0)
    return v[..., None] - (v * s)[..., None] * ramp


def draw_colour(fam: Family, rng: np.random.Generator) -> np.ndarray:
    """[3] RGB in [0, 1]: one colour from the family's mixture."""
    weights = np.array([s.weight for s in fam.swatches])
    sw = fam.swatches[int(rng.choice(len(weights), p=weights / weights.sum()))]
    hsv = np.array([rng.uniform(*sw.hue), rng.uniform(*sw.sat), rng.uniform(*sw.val)])
    return hsv_to_rgb(hsv)


def jitter(rgb: np.ndarray, rng: np.random.Generator, amount: float = 0.04) -> np.ndarray:
    """[3] RGB in [0, 1]: a colour nudged per channel (instances of a shared material)."""
    return np.clip(rgb * rng.uniform(1 - amount, 1 + amount, 3), 0.0, 1.0)
