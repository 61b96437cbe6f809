"""Words for the instruction generator: object names and synonyms, plurals, prepositions,
colour words, and the split a word may appear in.

Every name bank maps an ALFRED type to the names annotators would use. Names marked
*unseen-only* appear only in the unseen splits (valid_unseen, test_unseen): a parser trained on
train never saw them. :data:`UNSEEN_ONLY_PHRASES` lists every unseen-only name and phrase of the
generator (names here, templates in :mod:`amslam_sim.language.annotations`); none of them occurs in
a seen name or template (a test checks).
"""

from __future__ import annotations

import re

import numpy as np

from amslam_sim.world.catalogue import colour

UNSEEN_SPLITS: frozenset[str] = frozenset({'valid_unseen', 'test_unseen'})

# type -> (seen names, unseen-only names)
NAMES: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    'ArmChair': (('armchair', 'chair', 'arm chair'), ('recliner',)),
    'Chair': (('chair',), ()),
    'Cart': (('cart', 'trolley'), ()),
    'Sofa': (('sofa', 'couch'), ('settee',)),
    'Shelf': (('shelf', 'shelves', 'shelving unit'), ('bookcase',)),
    'Drawer': (('drawer',), ()),
    'Cabinet': (('cabinet', 'cabinet door'), ('cupboard',)),
    'CounterTop': (('counter', 'countertop', 'kitchen counter', 'counter top'), ('worktop',)),
    'SinkBasin': (('sink', 'sink basin', 'kitchen sink'), ('washbasin',)),
    'StoveBurner': (('stove', 'burner', 'stove top'), ('hob',)),
    'Fridge': (('fridge', 'refrigerator'), ('icebox',)),
    'Bed': (('bed',), ()),
    'Dresser': (('dresser',), ('chest of drawers',)),
    'Toilet': (('toilet',), ('commode',)),
    'BathtubBasin': (('bathtub', 'bath'), ('tub',)),
    'Ottoman': (('ottoman', 'footstool', 'foot rest'), ('pouf',)),
    'DiningTable': (('table', 'dining table', 'kitchen table'), ('dinner table',)),
    'SideTable': (('side table', 'night stand', 'small table', 'nightstand'), ('end table',)),
    'CoffeeTable': (('coffee table', 'table', 'low table'), ('cocktail table',)),
    'Desk': (('desk',), ('writing table',)),
    'Apple': (('apple',), ()),
    'Bread': (('bread', 'loaf of bread', 'loaf'), ()),
    'Egg': (('egg',), ()),
    'Lettuce': (('lettuce', 'head of lettuce'), ()),
    'Potato': (('potato',), ('spud',)),
    'Tomato': (('tomato',), ()),
    'Bowl': (('bowl',), ()),
    'Cup': (('cup', 'glass'), ('tumbler',)),
    'Mug': (('mug', 'coffee mug'), ('coffee cup',)),
    'Plate': (('plate',), ('platter',)),
    'Pan': (('pan', 'frying pan', 'skillet'), ()),
    'Pot': (('pot', 'cooking pot'), ('saucepan',)),
    'Box': (('box', 'cardboard box'), ('carton',)),
    'Kettle': (('kettle', 'tea kettle'), ()),
    'Fork': (('fork',), ()),
    'Spoon': (('spoon',), ()),
    'Knife': (('knife', 'kitchen knife'), ('blade',)),
    'ButterKnife': (('butter knife', 'knife'), ()),
    'Spatula': (('spatula',), ()),
    'Ladle': (('ladle',), ()),
    'SaltShaker': (('salt shaker', 'salt'), ()),
    'PepperShaker': (('pepper shaker', 'pepper'), ()),
    'DishSponge': (('sponge', 'dish sponge'), ()),
    'SoapBottle': (('soap bottle', 'bottle of soap', 'soap'), ()),
    'WineBottle': (('wine bottle', 'bottle of wine'), ()),
    'Glassbottle': (('glass bottle', 'bottle'), ()),
    'PaperTowelRoll': (('paper towels', 'roll of paper towels'), ()),
    'Book': (('book',), ('novel',)),
    'CellPhone': (('cell phone', 'phone', 'cellphone'), ('mobile',)),
    'CreditCard': (('credit card', 'card'), ()),
    'KeyChain': (('keys', 'key chain', 'set of keys'), ('key ring',)),
    'RemoteControl': (('remote', 'remote control', 'tv remote'), ('clicker',)),
    'Laptop': (('laptop', 'computer'), ('notebook computer',)),
    'Pen': (('pen',), ()),
    'Pencil': (('pencil',), ()),
    'Newspaper': (('newspaper', 'paper'), ()),
    'Watch': (('watch', 'wrist watch'), ()),
    'AlarmClock': (('alarm clock', 'clock'), ()),
    'CD': (('cd', 'disc'), ('compact disc',)),
    'Statue': (('statue', 'figurine'), ('sculpture',)),
    'Vase': (('vase',), ()),
    'Candle': (('candle',), ()),
    'Pillow': (('pillow',), ('cushion',)),
    'TissueBox': (('tissue box', 'box of tissues', 'tissues'), ()),
    'TeddyBear': (('teddy bear', 'stuffed bear'), ()),
    'WateringCan': (('watering can',), ()),
    'BasketBall': (('basketball', 'ball'), ()),
    'BaseballBat': (('baseball bat', 'bat'), ()),
    'TennisRacket': (('tennis racket', 'racket'), ()),
    'Cloth': (('cloth', 'wash cloth', 'towel'), ('rag',)),
    'HandTowel': (('hand towel', 'towel'), ()),
    'Towel': (('towel', 'bath towel'), ()),
    'SoapBar': (('soap', 'bar of soap', 'soap bar'), ()),
    'ToiletPaper': (('toilet paper', 'roll of toilet paper'), ('loo roll',)),
    'SprayBottle': (('spray bottle', 'spray'), ('spritzer',)),
    'Plunger': (('plunger',), ()),
    'ScrubBrush': (('scrub brush', 'brush'), ()),
    'Microwave': (('microwave',), ()),
    'CoffeeMachine': (('coffee maker', 'coffee machine'), ()),
    'Toaster': (('toaster',), ()),
    'Faucet': (('faucet', 'tap', 'water'), ()),
    'StoveKnob': (('knob', 'stove knob'), ()),
    'GarbageCan': (('trash can', 'garbage can', 'bin', 'trash'), ('rubbish bin',)),
    'LaundryHamper': (('laundry hamper', 'hamper', 'laundry basket'), ()),
    'Safe': (('safe',), ()),
    'TowelHolder': (('towel rack', 'towel holder'), ()),
    'HandTowelHolder': (('towel ring', 'hand towel holder'), ()),
    'ToiletPaperHanger': (('toilet paper holder',), ()),
    'DeskLamp': (('lamp', 'desk lamp', 'table lamp', 'light'), ('reading lamp',)),
    'FloorLamp': (('lamp', 'floor lamp', 'tall lamp', 'light'), ('standing lamp',)),
    'Television': (('tv', 'television'), ('telly',)),
    'HousePlant': (('plant', 'house plant', 'potted plant'), ()),
    'Painting': (('painting', 'picture'), ('artwork',)),
    'Mirror': (('mirror',), ()),
    'Window': (('window',), ()),
    'Door': (('door', 'doorway'), ()),
}
SLICE_NAMES: dict[str, tuple[str, ...]] = {
    'AppleSliced': ('apple slice', 'slice of apple', 'piece of apple', 'sliced apple'),
    'BreadSliced': ('slice of bread', 'bread slice', 'piece of bread'),
    'LettuceSliced': ('lettuce slice', 'piece of lettuce', 'slice of lettuce'),
    'PotatoSliced': ('potato slice', 'slice of potato', 'piece of potato'),
    'TomatoSliced': ('tomato slice', 'slice of tomato', 'piece of tomato'),
    'EggCracked': ('cracked egg', 'egg'),
}
UNSEEN_SLICE_NAMES: dict[str, tuple[str, ...]] = {
    'AppleSliced': ('wedge of apple',), 'PotatoSliced': ('chunk of potato',),
    'TomatoSliced': ('wedge of tomato',), 'BreadSliced': ('chunk of bread',),
}
IRREGULAR_PLURALS: dict[str, str] = {
    'knife': 'knives', 'shelf': 'shelves', 'loaf': 'loaves', 'tomato': 'tomatoes',
    'potato': 'potatoes', 'glass': 'glasses', 'lettuce': 'heads of lettuce', 'bread': 'loaves',
    'keys': 'sets of keys', 'tissues': 'boxes of tissues', 'paper towels': 'rolls of paper towels',
    'toilet paper': 'rolls of toilet paper', 'salt': 'salt shakers', 'pepper': 'pepper shakers',
    'spray': 'spray bottles', 'soap': 'bars of soap', 'water': 'water', 'cd': 'cds',
}
INSIDE_TYPES: frozenset[str] = frozenset({
    'Fridge', 'Cabinet', 'Drawer', 'Microwave', 'SinkBasin', 'GarbageCan', 'Box', 'Bowl', 'Mug',
    'Cup', 'Pot', 'Safe', 'LaundryHamper', 'BathtubBasin', 'Pan'})
# (name, RGB) of the colour words.
COLOUR_WORDS: tuple[tuple[str, tuple[int, int, int]], ...] = (
    ('red', (200, 40, 40)), ('dark red', (130, 30, 30)), ('orange', (230, 140, 40)),
    ('yellow', (225, 215, 50)), ('green', (60, 170, 60)), ('dark green', (30, 100, 40)),
    ('light green', (160, 225, 130)), ('blue', (50, 80, 210)), ('dark blue', (30, 40, 120)),
    ('light blue', (140, 190, 235)), ('purple', (130, 60, 180)), ('pink', (235, 140, 190)),
    ('brown', (130, 85, 45)), ('white', (235, 235, 235)), ('grey', (140, 140, 140)),
    ('black', (35, 35, 35)), ('teal', (40, 150, 150)), ('beige', (215, 200, 160)),
)

UNSEEN_ONLY_NAMES: tuple[str, ...] = tuple(sorted(
    {n for _seen, unseen in NAMES.values() for n in unseen}
    | {n for names in UNSEEN_SLICE_NAMES.values() for n in names}))


def is_unseen(split: str) -> bool:
    return split in UNSEEN_SPLITS


def default_name(object_type: str) -> str:
    """``SprayBottle`` -> ``spray bottle``."""
    return re.sub(r'(?<!^)(?=[A-Z])', ' ', object_type).lower()


def names(object_type: str, unseen: bool) -> list[str]:
    """Names of a type usable in a split (unseen splits: the seen ones and the unseen-only)."""
    if object_type in SLICE_NAMES:
        seen = list(SLICE_NAMES[object_type])
        extra = list(UNSEEN_SLICE_NAMES.get(object_type, ()))
    else:
        seen_t, extra_t = NAMES.get(object_type, ((default_name(object_type),), ()))
        seen, extra = list(seen_t), list(extra_t)
    return seen + extra if unseen else seen


def pick_name(object_type: str, rng: np.random.Generator, unseen: bool,
              unseen_weight: float = 0.6) -> str:
    """A name for a type: the first (most common) name weighs double; unseen-only names get
    ``unseen_weight`` each in the unseen splits."""
    seen = names(object_type, False)
    options = names(object_type, unseen)
    w = np.array([2.0 if k == 0 else 1.0 if k < len(seen) else unseen_weight
                  for k in range(len(options))])
    return options[int(rng.choice(len(options), p=w / w.sum()))]


def plural(name: str) -> str:
    if name in IRREGULAR_PLURALS:
        return IRREGULAR_PLURALS[name]
    head, _, last = name.rpartition(' ')
    if name.startswith(('slice of ', 'piece of ', 'loaf of ', 'head of ', 'bar of ', 'roll of ',
                        'box of ', 'bottle of ', 'set of ', 'wedge of ', 'chunk of ')):
        first, _, rest = name.partition(' ')
        return plural(first) + ' ' + rest
    if last in IRREGULAR_PLURALS:
        return f'{head} {IRREGULAR_PLURALS[last]}'.strip()
    if last.endswith(('s', 'x', 'ch', 'sh')):
        return name + 'es'
    if last.endswith('y') and last[-2:-1] not in 'aeiou':
        return name[:-1] + 'ies'
    return name + 's'


def article(name: str) -> str:
    return 'an' if name[:1] in 'aeiou' else 'a'


def preposition(receptacle_type: str, rng: np.random.Generator) -> str:
    """in / into for containers, on / onto for surfaces."""
    if receptacle_type in INSIDE_TYPES:
        return 'in' if rng.random() < 0.7 else 'into'
    return 'on' if rng.random() < 0.8 else 'onto'


def colour_word(object_type: str) -> str:
    """The colour word nearest the type's flat render colour."""
    rgb = np.array(colour(object_type), dtype=float)
    best = min(COLOUR_WORDS, key=lambda cw: float(np.sum((np.array(cw[1]) - rgb) ** 2)))
    return best[0]
