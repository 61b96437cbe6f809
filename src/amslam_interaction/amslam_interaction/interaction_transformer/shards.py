"""The interaction dataset's shards as the learner reads them (no simulator).

The shards are written by :mod:`.alfred_dataset` (``python -m
amslam_interaction.interaction_transformer dataset``, which replays ALFRED in the replica);
:mod:`.data` reads them with :func:`load_shard` and :func:`shard_paths`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class Shard:
    """One loaded shard: its arrays and the records' metadata."""

    arrays: dict[str, np.ndarray]
    records: list[dict[str, Any]]


def load_shard(path: Path) -> Shard:
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files if k != 'records'}
        meta = json.loads(str(z['records']))
    return Shard(arrays, meta)


def shard_paths(root: Path) -> list[Path]:
    """The shard files of a rendered split folder, in order."""
    index = json.loads((root / 'index.json').read_text())
    return [root / name for name in sorted(index['shards'])]
