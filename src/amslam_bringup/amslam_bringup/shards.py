"""Which task indices an evaluation runs: start, stride, a shard of them, what is left to do.

``--shard i/n`` takes every n-th index of the selected list, starting with the i-th (0-based):
the shards are disjoint, together they are the whole list, and each is spread over the whole
range (ALFRED splits are sorted by task type, so a contiguous block would be one or two types).
The split depends only on the selected list, so every machine of a scheduler's array computes
the same shards.
"""

from __future__ import annotations

import re
from collections.abc import Collection, Sequence
from dataclasses import dataclass

_SHARD = re.compile(r'^\s*(\d+)\s*/\s*(\d+)\s*$')


@dataclass(frozen=True)
class Shard:
    """Shard ``index`` of ``count`` (0 <= index < count)."""

    index: int
    count: int

    def __str__(self) -> str:
        return f'{self.index}/{self.count}'


WHOLE = Shard(0, 1)


def parse_shard(text: str) -> Shard:
    """``'i/n'`` as a Shard; ValueError saying what is expected."""
    match = _SHARD.match(text)
    if match is None:
        raise ValueError(f"--shard '{text}': expected i/n with whole numbers, for example 0/8")
    index, count = int(match.group(1)), int(match.group(2))
    if count < 1:
        raise ValueError(f"--shard '{text}': the number of shards n must be at least 1")
    if not 0 <= index < count:
        raise ValueError(f"--shard '{text}': the shard i must be in 0..{count - 1} (0-based)")
    return Shard(index, count)


def eval_indices(start: int, episodes: int, stride: int, done: Collection[int] = ()) -> list[int]:
    """Task indices start, start + stride, ... (``episodes`` of them) that are not yet done."""
    if episodes < 1 or stride < 1 or start < 0:
        raise ValueError('--episodes and --stride must be at least 1, --start at least 0')
    return [i for i in range(start, start + episodes * stride, stride) if i not in done]


def shard_of(indices: Sequence[int], shard: Shard) -> list[int]:
    """The shard's part of ``indices`` (every count-th, from the index-th)."""
    return list(indices[shard.index::shard.count])
