"""Word tokenizer and vocabulary for ALFRED's instructions.

Text is lower-cased and split into runs of letters and runs of digits; everything else
(punctuation, whitespace) separates tokens. Words seen fewer than ``min_count`` times in the
training instructions map to ``<unk>``.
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


def tokenize(text: str) -> list[str]:
    """Lower-cased word tokens of a text."""
    return _WORD.findall(text.lower())


@dataclass
class Vocabulary:
    """Token <-> id; ids 0..3 are the special tokens."""

    tokens: list[str] = field(default_factory=lambda: list(SPECIALS))

    def __post_init__(self) -> None:
        if tuple(self.tokens[:len(SPECIALS)]) != SPECIALS:
            raise ValueError(f'a vocabulary starts with {SPECIALS}')
        if len(set(self.tokens)) != len(self.tokens):
            raise ValueError('duplicate tokens in vocabulary')
        self._index = {t: i for i, t in enumerate(self.tokens)}

    @classmethod
    def build(cls, texts: Iterable[str], min_count: int = 2) -> Vocabulary:
        """Vocabulary of the words seen at least ``min_count`` times, most frequent first."""
        counts = Counter(tok for text in texts for tok in tokenize(text))
        words = sorted((w for w, c in counts.items() if c >= min_count),
                       key=lambda w: (-counts[w], w))
        return cls([*SPECIALS, *words])

    def __len__(self) -> int:
        return len(self.tokens)

    def __contains__(self, token: str) -> bool:
        return token in self._index

    def id(self, token: str) -> int:
        return self._index.get(token, UNK_ID)

    def encode(self, text: str) -> list[int]:
        """Ids of a text's tokens (no special tokens added)."""
        return [self.id(tok) for tok in tokenize(text)]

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
