"""Word tokenizer and vocabulary for ALFRED's instructions.

Text is lower-cased and split into runs of letters and runs of digits; everything else
(punctuation, whitespace) separates tokens. Words seen fewer than ``min_count`` times in the
training instructions map to ``<unk>``.

A vocabulary also names its word normalisation (``scheme``):

- ``words``: the tokens as they are (the first shipped checkpoints);
- ``folded``: each token is folded to a simple singular (``apples`` -> ``apple``, ``boxes`` ->
  ``box``, ``knives`` -> ``knife``; words of up to three letters and endings such as ``-ss``,
  ``-us``, ``-is`` are kept), then a closed compound is split into its words (``countertop`` ->
  ``counter top``, ``nightstand`` -> ``night stand``). The compounds are ALFRED's multi-word
  object names (:data:`OBJECT_NAMES`) written as one word, and a few common ones
  (:data:`EXTRA_COMPOUNDS`).
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

PAD, UNK, CLS, SEP = '<pad>', '<unk>', '<cls>', '<sep>'
SPECIALS: tuple[str, ...] = (PAD, UNK, CLS, SEP)
PAD_ID, UNK_ID, CLS_ID, SEP_ID = 0, 1, 2, 3
_WORD = re.compile(r'[a-z]+|[0-9]+')
SCHEMES: tuple[str, ...] = ('words', 'folded')
# The multi-word names among ALFRED's object types (constants.json OBJECTS; a test checks them).
OBJECT_NAMES: tuple[str, ...] = (
    'AlarmClock', 'ArmChair', 'BaseballBat', 'BasketBall', 'BathtubBasin', 'ButterKnife',
    'CellPhone', 'CoffeeMachine', 'CoffeeTable', 'CounterTop', 'CreditCard', 'DeskLamp',
    'DiningTable', 'DishSponge', 'FloorLamp', 'GarbageCan', 'HandTowel', 'HandTowelHolder',
    'HousePlant', 'KeyChain', 'LaundryHamper', 'LaundryHamperLid', 'LightSwitch', 'PaperTowel',
    'PaperTowelRoll', 'PepperShaker', 'RemoteControl', 'SaltShaker', 'ScrubBrush', 'ShowerDoor',
    'ShowerGlass', 'SideTable', 'SinkBasin', 'SoapBar', 'SoapBottle', 'SprayBottle',
    'StoveBurner', 'StoveKnob', 'TeddyBear', 'TennisRacket', 'TissueBox', 'ToiletPaper',
    'ToiletPaperHanger', 'ToiletPaperRoll', 'TowelHolder', 'TVStand', 'WateringCan', 'WineBottle',
)
EXTRA_COMPOUNDS: dict[str, tuple[str, ...]] = {
    'nightstand': ('night', 'stand'), 'bathtub': ('bath', 'tub'), 'bookshelf': ('book', 'shelf'),
    'bookcase': ('book', 'case'), 'trashcan': ('trash', 'can'), 'tabletop': ('table', 'top'),
    'stovetop': ('stove', 'top'), 'endtable': ('end', 'table'),
}
_KEEP_ENDINGS = ('ss', 'us', 'is')
_IRREGULAR = {'knives': 'knife', 'shelves': 'shelf', 'loaves': 'loaf', 'leaves': 'leaf',
              'halves': 'half', 'potatoes': 'potato', 'tomatoes': 'tomato'}


def camel_words(name: str) -> tuple[str, ...]:
    """Lower-cased words of a CamelCase name (``TVStand`` -> ``('tv', 'stand')``)."""
    return tuple(w.lower() for w in re.findall(r'[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+', name))


COMPOUNDS: dict[str, tuple[str, ...]] = {
    **{''.join(camel_words(n)): camel_words(n) for n in OBJECT_NAMES},
    **EXTRA_COMPOUNDS,
}


def singular(word: str) -> str:
    """A simple singular: ``-ies`` -> ``-y``; ``-xes``, ``-ches``, ``-shes``, ``-sses`` drop
    ``es``; else a final ``s`` is dropped, except after ``s``, ``u`` or ``i``. Words of up to
    three letters are kept, and a few irregular plurals are listed."""
    if word in _IRREGULAR:
        return _IRREGULAR[word]
    if len(word) <= 3 or not word.endswith('s') or word.endswith(_KEEP_ENDINGS):
        return word
    if word.endswith('ies') and len(word) > 4:
        return word[:-3] + 'y'
    if word.endswith(('xes', 'ches', 'shes', 'sses')):
        return word[:-2]
    return word[:-1]


def tokenize(text: str, scheme: str = 'words') -> list[str]:
    """Lower-cased word tokens of a text, normalised by ``scheme`` (see the module docstring)."""
    words = _WORD.findall(text.lower())
    if scheme == 'words':
        return words
    if scheme != 'folded':
        raise ValueError(f'unknown tokenizer scheme {scheme!r} (known: {", ".join(SCHEMES)})')
    out: list[str] = []
    for word in words:
        word = singular(word)
        out.extend(COMPOUNDS.get(word, (word,)))
    return out


@dataclass
class Vocabulary:
    """Token <-> id; ids 0..3 are the special tokens. ``scheme``: the word normalisation."""

    tokens: list[str] = field(default_factory=lambda: list(SPECIALS))
    scheme: str = 'words'

    def __post_init__(self) -> None:
        if self.scheme not in SCHEMES:
            raise ValueError(f'unknown tokenizer scheme {self.scheme!r} '
                             f'(known: {", ".join(SCHEMES)})')
        if tuple(self.tokens[:len(SPECIALS)]) != SPECIALS:
            raise ValueError(f'a vocabulary starts with {SPECIALS}')
        if len(set(self.tokens)) != len(self.tokens):
            raise ValueError('duplicate tokens in vocabulary')
        self._index = {t: i for i, t in enumerate(self.tokens)}

    @classmethod
    def build(cls, texts: Iterable[str], min_count: int = 2, scheme: str = 'words'
              ) -> Vocabulary:
        """Vocabulary of the words seen at least ``min_count`` times, most frequent first."""
        counts = Counter(tok for text in texts for tok in tokenize(text, scheme))
        words = sorted((w for w, c in counts.items() if c >= min_count),
                       key=lambda w: (-counts[w], w))
        return cls([*SPECIALS, *words], scheme)

    def __len__(self) -> int:
        return len(self.tokens)

    def __contains__(self, token: str) -> bool:
        return token in self._index

    def id(self, token: str) -> int:
        return self._index.get(token, UNK_ID)

    def tokenize(self, text: str) -> list[str]:
        """The text's tokens under this vocabulary's scheme."""
        return tokenize(text, self.scheme)

    def encode(self, text: str) -> list[int]:
        """Ids of a text's tokens (no special tokens added)."""
        return [self.id(tok) for tok in tokenize(text, self.scheme)]

    def encode_pair(self, first: str, second: str | None = None, max_len: int = 128
                    ) -> tuple[list[int], list[int]]:
        """``<cls> first <sep> [second <sep>]`` ids and segment ids (0, then 1), cut to max_len.

        Each part is cut to its share so that neither sentence can push the other out.
        """
        a = self.encode(first)
        b = self.encode(second) if second is not None else None
        budget = max_len - (3 if b is not None else 2)
        if b is not None:
            keep_b = min(len(b), max(budget // 2, budget - len(a)))
            a, b = a[:budget - keep_b], b[:keep_b]
        else:
            a = a[:budget]
        ids = [CLS_ID, *a, SEP_ID]
        segments = [0] * len(ids)
        if b is not None:
            ids += [*b, SEP_ID]
            segments += [1] * (len(b) + 1)
        return ids, segments

    def decode(self, ids: Sequence[int]) -> list[str]:
        """Tokens of ids (special tokens kept as their names)."""
        return [self.tokens[i] for i in ids]
