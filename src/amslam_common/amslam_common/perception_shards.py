"""The perception dataset's shard format, written by :mod:`amslam_sim.tools.perception_dataset`,
read by the learners (the local-map CNN's :mod:`amslam_mapping.neural_predictor.data`).

A shard ``OUT/<split>/shard_NNNNN.npz`` holds the arrays docs/perception_dataset.md describes and
``trajectories``: a JSON list with one dict per trajectory (its ``instances`` table among them).
Reading one needs numpy only, no simulator.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

RENDER_COMMAND = 'python -m amslam_sim.tools.perception_dataset render'
"""The command that writes the dataset (docs/perception_dataset.md), for the readers' errors."""


@dataclass
class Shard:
    """One shard read back: the arrays by name (docs/perception_dataset.md) and the
    trajectories' metadata (``trajectories``: list of dicts with ``instances``)."""

    arrays: dict[str, np.ndarray]
    trajectories: list[dict[str, Any]]

    def types(self, frame: int) -> np.ndarray:
        """int16 [S, S]: the type index (``index.json`` ``types``) of every pixel of a frame."""
        group = int(self.arrays['frame_group'][frame])
        table = self.trajectories[int(self.arrays['group_trajectory'][group])]['instances']
        ids = self.arrays['ids'][frame]
        lut = np.zeros(int(ids.max()) + 1, dtype=np.int16)
        for iid, (_, _, type_index) in table.items():
            if int(iid) < len(lut):
                lut[int(iid)] = type_index
        return lut[ids]


def load_shard(path: Path) -> Shard:
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files if k != 'trajectories'}
        meta = json.loads(str(data['trajectories']))
    return Shard(arrays, meta)


__all__ = ['Shard', 'load_shard']
