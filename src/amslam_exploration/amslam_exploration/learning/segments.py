"""The exploration dataset's format: its constants and the shard reader.

The dataset is rendered in the simulator by ``python -m amslam_learning.exploration dataset``
(:mod:`amslam_learning.exploration.dataset`, docs/exploration.md has the format); the learners
here (:mod:`.training`, :mod:`.fixed_sample`) only read it, and import no simulator.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

FORMAT_VERSION = 1
SPLITS = ('alfred_train', 'alfred_valid_seen', 'alfred_dev_unseen')
STREAM_ACTIONS: tuple[str, ...] = ('MoveAhead', 'RotateLeft', 'RotateRight', 'LookUp',
                                   'LookDown', 'Stop')
STREAM_KINDS: tuple[str, ...] = ('policy', 'spin', 'zigzag', 'initial')
VIEW_HORIZONS = (15, 30, 45)
NAVIGATION = 'GotoLocation'
SELECTION_FLOOR_PLANS = ('FloorPlan15', 'FloorPlan215', 'FloorPlan315', 'FloorPlan415')
"""Train floor plans held out of training for choosing checkpoints (one per room type)."""


def require_split(split: str) -> None:
    """ValueError unless ``split`` is one the exploration data may be rendered from."""
    if split not in SPLITS:
        raise ValueError(f'split {split!r} is not allowed; use one of {", ".join(SPLITS)}'
                         " (ALFRED's withheld splits are never used)")


@dataclass
class Shard:
    """One loaded shard: its arrays and the trajectories' metadata."""

    arrays: dict[str, np.ndarray]
    trajectories: list[dict[str, Any]]


def load_shard(path: Path) -> Shard:
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files if k != 'trajectories'}
        meta = json.loads(str(z['trajectories']))
    return Shard(arrays, meta)


def shard_paths(root: Path) -> list[Path]:
    """The shard files of a rendered split folder, in order."""
    index = json.loads((root / 'index.json').read_text())
    return [root / name for name in sorted(index['shards'])]


__all__ = ['FORMAT_VERSION', 'NAVIGATION', 'SELECTION_FLOOR_PLANS', 'SPLITS', 'STREAM_ACTIONS',
           'STREAM_KINDS', 'VIEW_HORIZONS', 'Shard', 'load_shard', 'require_split',
           'shard_paths']
