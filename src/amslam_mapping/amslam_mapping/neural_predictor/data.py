"""The perception dataset as the local-map CNN reads it: pose groups of 3 resized frames.

One *group* is one ``(x, y, r)`` of a shard (docs/perception_dataset.md): its frames at the
horizons of :attr:`ModelConfig.horizons`, resized to ``image_size`` (``uint8 [G, K, 3, S, S]``,
``present bool [G, K]``), the ground-truth patch ``uint8 [G, 21, 10, 7]``, ``seen bool
[G, 10, 7]`` and its trajectory's floor plan. Resized shards are cached as ``.npy`` files under
``--cache`` (git-ignored ``data/``), keyed by the source shard's size and time, so a second run
skips the decoding.

Checkpoints are chosen on a held-out slice of the *train* floor plans
(:func:`is_validation_floor_plan`: about 1 in 10, by a hash of the name, so the slice does not
depend on which shards exist); alfred_dev_unseen's floor plans are for the reported figures
only.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from amslam_common.perception_shards import load_shard

from .frames import resize_rgb, slot_of

VALIDATION_MODULUS = 10
"""A train floor plan is in the validation slice when its hash is 0 modulo this."""
_ARRAYS = ('images', 'present', 'patch', 'seen', 'plan_index', 'source')


@dataclass
class GroupSet:
    """Pose groups (module docstring); ``floor_plans[plan_index[g]]`` is group g's floor plan."""

    images: np.ndarray
    present: np.ndarray
    patch: np.ndarray
    seen: np.ndarray
    plan_index: np.ndarray
    source: np.ndarray
    floor_plans: list[str]

    def __len__(self) -> int:
        return len(self.patch)

    def subset(self, rows: np.ndarray) -> GroupSet:
        """The groups at ``rows`` (copies)."""
        return GroupSet(self.images[rows], self.present[rows], self.patch[rows], self.seen[rows],
                        self.plan_index[rows], self.source[rows], list(self.floor_plans))

    def group_floor_plans(self) -> list[str]:
        return [self.floor_plans[int(i)] for i in self.plan_index]


def is_validation_floor_plan(floor_plan: str) -> bool:
    """True for the train floor plans held out to choose checkpoints."""
    digest = hashlib.sha256(floor_plan.encode('utf-8')).hexdigest()
    return int(digest[:8], 16) % VALIDATION_MODULUS == 0


def shard_groups(path: Path, image_size: int, horizons: Sequence[int]) -> GroupSet:
    """The groups of one dataset shard, frames resized and placed in their horizon slots."""
    shard = load_shard(path)
    a = shard.arrays
    n_groups = len(a['patch'])
    images = np.zeros((n_groups, len(horizons), 3, image_size, image_size), dtype=np.uint8)
    present = np.zeros((n_groups, len(horizons)), dtype=bool)
    small = resize_rgb(a['rgb'], image_size)
    for f, (g, h) in enumerate(zip(a['frame_group'], a['frame_horizon'], strict=True)):
        slot = slot_of(horizons, int(h))
        if slot is not None:
            images[g, slot] = small[f]
            present[g, slot] = True
    plans = [t['floor_plan'] for t in shard.trajectories]
    return GroupSet(images, present, a['patch'].astype(np.uint8), a['seen'].astype(bool),
                    a['group_trajectory'].astype(np.int32), a['group_source'].astype(np.uint8),
                    plans)


def _cache_key(path: Path, image_size: int, horizons: Sequence[int]) -> str:
    stat = path.stat()
    text = f'{path.name}:{stat.st_size}:{stat.st_mtime_ns}:{image_size}:{list(horizons)}'
    return hashlib.sha256(text.encode('utf-8')).hexdigest()[:16]


def cached_shard_groups(path: Path, cache_dir: Path | None, image_size: int,
                        horizons: Sequence[int]) -> GroupSet:
    """:func:`shard_groups`, read from / written to ``cache_dir`` when given."""
    if cache_dir is None:
        return shard_groups(path, image_size, horizons)
    folder = cache_dir / f'{path.stem}-{_cache_key(path, image_size, horizons)}'
    meta = folder / 'floor_plans.json'
    if meta.is_file():
        arrays = {k: np.load(folder / f'{k}.npy') for k in _ARRAYS}
        return GroupSet(**arrays, floor_plans=json.loads(meta.read_text()))
    groups = shard_groups(path, image_size, horizons)
    folder.mkdir(parents=True, exist_ok=True)
    for k in _ARRAYS:
        np.save(folder / f'{k}.npy', getattr(groups, k))
    meta.write_text(json.dumps(groups.floor_plans))  # written last: marks the folder complete
    return groups


def shard_paths(split_dir: Path, limit: int | None = None) -> list[tuple[Path, int]]:
    """The finished shards listed in ``index.json`` with their group counts, in order (at most
    ``limit``)."""
    index = json.loads((split_dir / 'index.json').read_text())
    shards = [(split_dir / name, int(entry['groups']))
              for name, entry in sorted(index['shards'].items())
              if (split_dir / name).is_file()]
    return shards[:limit] if limit is not None else shards


def load_groups(shards: Sequence[tuple[Path, int]], cache_dir: Path | None, image_size: int,
                horizons: Sequence[int],
                on_shard: Callable[[int], None] | None = None) -> GroupSet:
    """The groups of several shards ``(path, groups)`` in one GroupSet, filled in place (the
    frames are the bulk: 37 KB per group at 64 px)."""
    total = sum(n for _, n in shards)
    k, s = len(horizons), image_size
    out = GroupSet(np.zeros((total, k, 3, s, s), np.uint8), np.zeros((total, k), bool),
                   np.zeros((total, 21, 10, 7), np.uint8), np.zeros((total, 10, 7), bool),
                   np.zeros(total, np.int32), np.zeros(total, np.uint8), [])
    where: dict[str, int] = {}
    row = 0
    for path, _ in shards:
        part = cached_shard_groups(path, cache_dir, image_size, horizons)
        rows = slice(row, row + len(part))
        for name in ('images', 'present', 'patch', 'seen', 'source'):
            getattr(out, name)[rows] = getattr(part, name)
        lut = np.array([where.setdefault(n, len(where)) for n in part.floor_plans] or [0],
                       dtype=np.int32)
        out.plan_index[rows] = lut[part.plan_index]
        row += len(part)
        if on_shard is not None:
            on_shard(len(part))
    out.floor_plans = list(where)
    if row != total:
        raise ValueError(f'index.json lists {total} groups, the shards hold {row}')
    return out


def split_train_validation(groups: GroupSet) -> tuple[np.ndarray, np.ndarray]:
    """Row indices of the training groups and of the held-out floor plans' groups."""
    held = np.array([is_validation_floor_plan(n) for n in groups.floor_plans] or [False])
    is_val = held[groups.plan_index]
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)
