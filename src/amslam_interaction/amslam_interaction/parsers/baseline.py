"""Keyword-matching baseline for both parsers (no learning), to show the learned models' margin.

Object mentions are found by longest-phrase matching against the vocabulary (each CamelCase name
split into words, the name as one word, plurals) and a table of synonyms. Subgoal types come from
verb keywords; the target rule follows ``labels.navigation_target`` using the keyword type of the
next instruction.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence

from .labels import MOVABLE_RECEPTACLES, NAVIGATION, NO_CONTAINER
from .tokenizer import tokenize

SYNONYMS: dict[str, str] = {
    'counter': 'CounterTop', 'island': 'CounterTop', 'kitchen counter': 'CounterTop',
    'table': 'DiningTable', 'kitchen table': 'DiningTable', 'dining table': 'DiningTable',
    'sink': 'SinkBasin', 'basin': 'SinkBasin', 'tub': 'BathtubBasin',
    'bathtub': 'BathtubBasin', 'bath tub': 'BathtubBasin',
    'fridge': 'Fridge', 'refrigerator': 'Fridge', 'freezer': 'Fridge',
    'stove': 'StoveBurner', 'burner': 'StoveBurner', 'oven': 'StoveBurner',
    'night stand': 'SideTable', 'nightstand': 'SideTable', 'end table': 'SideTable',
    'side table': 'SideTable', 'bedside table': 'SideTable', 'stand': 'SideTable',
    'coffee table': 'CoffeeTable', 'couch': 'Sofa', 'tv': 'Television',
    'tv stand': 'TVStand', 'trash': 'GarbageCan', 'trash can': 'GarbageCan',
    'trashcan': 'GarbageCan', 'garbage': 'GarbageCan', 'bin': 'GarbageCan',
    'recycling bin': 'GarbageCan', 'cupboard': 'Cabinet', 'cabinets': 'Cabinet',
    'shelves': 'Shelf', 'bookshelf': 'Shelf', 'drawers': 'Drawer', 'chest': 'Dresser',
    'remote': 'RemoteControl', 'controller': 'RemoteControl', 'remote control': 'RemoteControl',
    'keys': 'KeyChain', 'key': 'KeyChain', 'phone': 'CellPhone', 'cell phone': 'CellPhone',
    'card': 'CreditCard', 'sponge': 'DishSponge', 'rag': 'Cloth', 'spray': 'SprayBottle',
    'soap': 'SoapBar', 'bar of soap': 'SoapBar', 'soap bottle': 'SoapBottle',
    'lotion': 'SoapBottle', 'toilet paper': 'ToiletPaper', 'tissue': 'TissueBox',
    'bat': 'BaseballBat', 'racket': 'TennisRacket', 'racquet': 'TennisRacket',
    'clock': 'AlarmClock', 'coffee maker': 'CoffeeMachine', 'coffee machine': 'CoffeeMachine',
    'frying pan': 'Pan', 'skillet': 'Pan', 'disc': 'CD', 'cd': 'CD', 'towel': 'HandTowel',
    'plant': 'HousePlant', 'bottle': 'Glassbottle', 'glass bottle': 'Glassbottle',
    'cabbage': 'Lettuce', 'laddle': 'Ladle', 'shaker': 'SaltShaker', 'salt': 'SaltShaker',
    'pepper': 'PepperShaker', 'lamp': 'DeskLamp', 'floor lamp': 'FloorLamp',
    'tall lamp': 'FloorLamp', 'light': 'DeskLamp', 'computer': 'Laptop', 'glass': 'Cup',
    'loaf': 'Bread', 'butter knife': 'ButterKnife', 'chair': 'Chair', 'armchair': 'ArmChair',
    'arm chair': 'ArmChair', 'book': 'Book', 'textbook': 'Book', 'paper': 'Newspaper',
    'candle': 'Candle', 'towel holder': 'HandTowelHolder', 'towel rack': 'HandTowelHolder',
    'toilet paper holder': 'ToiletPaperHanger', 'ball': 'BasketBall', 'basketball': 'BasketBall',
    'footstool': 'Ottoman', 'stool': 'Ottoman', 'pencil': 'Pencil', 'pen': 'Pen',
}

_STRONG: tuple[tuple[str, tuple[str, ...]], ...] = (
    ('HeatObject', ('heat', 'heated', 'cook', 'cooked', 'warm', 'warmed', 'microwave it')),
    ('CoolObject', ('cool', 'cooled', 'chill', 'chilled', 'cold')),
    ('CleanObject', ('clean', 'rinse', 'rinsed', 'wash', 'washed', 'cleaned')),
    ('SliceObject', ('slice', 'cut', 'chop')),
    ('ToggleObject', ('turn on', 'switch on', 'turn the lamp on', 'turn the light on',
                      'light on', 'lamp on')),
)
_VERBS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ('PickupObject', ('pick', 'take', 'grab', 'remove', 'get', 'lift', 'retrieve')),
    ('PutObject', ('put', 'place', 'set', 'drop', 'leave', 'insert', 'deposit', 'throw')),
    (NAVIGATION, ('walk', 'go', 'turn left', 'turn right', 'turn around', 'move', 'head',
                  'step', 'carry', 'bring', 'face', 'proceed', 'cross', 'hang')),
)


def _camel_words(name: str) -> list[str]:
    return [w.lower() for w in re.findall(r'[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+', name)]


def _phrases(words: Sequence[str]) -> list[tuple[str, ...]]:
    return [tuple(words), (*words[:-1], words[-1] + 's')]


class KeywordParser:
    """Subgoal type and (target, container) by keywords over an object vocabulary."""

    def __init__(self, objects: Iterable[str], receptacles: Iterable[str]) -> None:
        self.objects = list(objects)
        self.receptacles = frozenset(receptacles) - MOVABLE_RECEPTACLES
        known = set(self.objects)
        self.lexicon: dict[tuple[str, ...], str] = {}
        for name in self.objects:
            for phrase in _phrases(_camel_words(name)) + _phrases([name.lower()]):
                self.lexicon.setdefault(phrase, name)
        for surface, name in SYNONYMS.items():
            if name in known:
                for phrase in _phrases(surface.split()):
                    self.lexicon[phrase] = name
        self.longest = max(len(p) for p in self.lexicon)
        self._strong = [(t, [tuple(k.split()) for k in ks]) for t, ks in _STRONG]
        self._verbs = [(t, [tuple(k.split()) for k in ks]) for t, ks in _VERBS]

    def mentions(self, text: str) -> list[str]:
        """Object types mentioned in a text, in order (longest phrase first at each word)."""
        words, found, i = tokenize(text), [], 0
        while i < len(words):
            for n in range(min(self.longest, len(words) - i), 0, -1):
                name = self.lexicon.get(tuple(words[i:i + n]))
                if name is not None:
                    found.append(name)
                    i += n
                    break
            else:
                i += 1
        return found

    @staticmethod
    def _first_hit(words: list[str], keys: list[tuple[str, ...]]) -> int | None:
        hits = [i for key in keys for i in range(len(words) - len(key) + 1)
                if tuple(words[i:i + len(key)]) == key]
        return min(hits) if hits else None

    def subgoal_type(self, text: str) -> str:
        """Keyword subgoal type: appliance/slice/toggle words anywhere, else the earliest verb."""
        words = tokenize(text)
        for name, keys in self._strong:
            if self._first_hit(words, keys) is not None:
                return name
        best, where = NAVIGATION, len(words) + 1
        for name, keys in self._verbs:
            hit = self._first_hit(words, keys)
            if hit is not None and hit < where:
                best, where = name, hit
        return best

    def target(self, text: str, next_text: str) -> tuple[str, str]:
        """(target, container) of a navigation instruction and the instruction after it."""
        kind = self.subgoal_type(next_text)
        here, there = self.mentions(text), self.mentions(next_text)
        recs_here = [m for m in here if m in self.receptacles]
        fixed = {'HeatObject': 'Microwave', 'CoolObject': 'Fridge', 'CleanObject': 'SinkBasin'}
        if kind in fixed:
            return fixed[kind], NO_CONTAINER
        if kind == 'ToggleObject':
            lamp = next((m for m in there + here if m in ('DeskLamp', 'FloorLamp')), 'DeskLamp')
            return lamp, NO_CONTAINER
        if kind == 'PutObject':
            recs = [m for m in there if m in self.receptacles or m in MOVABLE_RECEPTACLES]
            target = recs[-1] if recs else (here[-1] if here else 'CounterTop')
            return target, NO_CONTAINER
        knives = ('Knife', 'ButterKnife')
        small = [m for m in there if m not in self.receptacles
                 and (kind == 'PickupObject' or m not in knives)]
        if kind in ('PickupObject', 'SliceObject') and small:
            after = there[there.index(small[0]) + 1:]
            recs = [m for m in after if m in self.receptacles] or recs_here
            return small[0], recs[-1] if recs else NO_CONTAINER
        target = there[0] if there else (here[-1] if here else 'CounterTop')
        return target, NO_CONTAINER
