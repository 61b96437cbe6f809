"""Procedural splits and the seed spaces their layouts come from.

A layout is named by a :class:`LayoutKey` ``(space, room_type, number)``. Each space has its own
salt, so the random streams of different spaces never coincide: train layouts come from the
'train' space (any number: unlimited training layouts), valid_unseen and test_unseen from their
own spaces. valid_seen reuses the train layouts (new arrangements of small objects, new start
poses: ALFRED's "new tasks in seen scenes").

| split        | scenes | layouts                               | room type of index i  |
|--------------|--------|---------------------------------------|-----------------------|
| train        | 108    | train space, number i % 27            | ROOM_TYPES[i // 27]   |
| valid_seen   | 108    | the same train layouts                | ROOM_TYPES[i // 27]   |
| valid_unseen | 4      | valid_unseen space, number 0          | ROOM_TYPES[i]         |
| test_unseen  | 8      | test_unseen space, number i % 2       | ROOM_TYPES[i // 2]    |
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

ROOM_TYPES: tuple[str, ...] = ('kitchen', 'living_room', 'bedroom', 'bathroom')
SPLITS: dict[str, int] = {'train': 108, 'valid_seen': 108, 'valid_unseen': 4, 'test_unseen': 8}
LAYOUT_SPACE: dict[str, str] = {'train': 'train', 'valid_seen': 'train',
                                'valid_unseen': 'valid_unseen', 'test_unseen': 'test_unseen'}


@dataclass(frozen=True)
class LayoutKey:
    space: str
    room_type: str
    number: int


def _salt(*words: str) -> int:
    return zlib.crc32('/'.join(words).encode())


def layout_key(split: str, index: int) -> LayoutKey:
    """The layout of scene ``index`` of a split. Raises ValueError (via the caller's types)."""
    per_type = SPLITS[split] // len(ROOM_TYPES)
    room = ROOM_TYPES[index // per_type]
    return LayoutKey(LAYOUT_SPACE[split], room, index % per_type)


def layout_rng(key: LayoutKey, attempt: int) -> np.random.Generator:
    """Random stream of a layout (room, furniture, fixtures, clutter); ``attempt`` retries."""
    seq = np.random.SeedSequence([_salt('layout', key.space, key.room_type),
                                  key.number & 0xFFFFFFFF, (key.number >> 32) & 0xFFFFFFFF,
                                  attempt])
    return np.random.default_rng(seq)


def arrangement_rng(split_space: str, key: LayoutKey, seed: int) -> np.random.Generator:
    """Random stream of the small objects, states and start pose of one scene of a split."""
    seq = np.random.SeedSequence([_salt('arrangement', split_space, key.space, key.room_type),
                                  key.number & 0xFFFFFFFF, (key.number >> 32) & 0xFFFFFFFF,
                                  seed & 0xFFFFFFFF, (seed >> 32) & 0xFFFFFFFF])
    return np.random.default_rng(seq)
