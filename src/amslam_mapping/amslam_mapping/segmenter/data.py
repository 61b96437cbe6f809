"""The segmenter's view of the perception dataset (docs/perception_dataset.md).

Shards are read with NumPy in the documented format (``rgb``, ``ids``, ``frame_group``,
``group_trajectory`` and the ``trajectories`` JSON with each instance's type index); the mapping
package imports nothing from the simulator. Per frame the segmenter trains on

- the class of every pixel (:data:`~.classes.CLASS_NAMES` index), and
- the instance-boundary flag: the pixel has a 4-neighbour of another instance of the *same*
  non-structure class (the seam between two touching Cabinets), which connected components
  alone cannot cut,

packed into one ``uint8`` per pixel (:data:`~.classes.BOUNDARY_BIT`).

Held out for choosing checkpoints and the confidence calibration: the train floor plans of
:data:`VALIDATION_FLOOR_PLANS` (two of each room type). alfred_dev_unseen (other floor plans) is
for the reported figures only.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.perception_shards import RENDER_COMMAND
from amslam_common.progress import NullStream, Progress, TextSink

from .classes import BOUNDARY_BIT, CLASS_INDEX, INSTANCE_CLASSES, N_CLASSES

VALIDATION_FLOOR_PLANS: frozenset[str] = frozenset({
    'FloorPlan12', 'FloorPlan24', 'FloorPlan211', 'FloorPlan224',
    'FloorPlan313', 'FloorPlan323', 'FloorPlan413', 'FloorPlan423',
})
"""alfred_train floor plans held out of training (kitchens, living rooms, bedrooms, bathrooms)."""

SUBSETS = ('train', 'validation', 'all')

SEGMENTER_VALIDATION = 'segmenter-validation'


def floor_plan_filter(text: str) -> frozenset[str]:
    """``--floor-plans``: comma-separated names, ``segmenter-validation`` standing for
    :data:`VALIDATION_FLOOR_PLANS` (the train floor plans the learned models were not trained on,
    where their settings are chosen); empty = no filter."""
    names: set[str] = set()
    for item in (t.strip() for t in text.split(',')):
        if item == SEGMENTER_VALIDATION:
            names.update(VALIDATION_FLOOR_PLANS)
        elif item:
            names.add(item)
    return frozenset(names)


@dataclass
class Frames:
    """Frames in memory.

    Attributes:
        rgb: ``uint8 [N, S, S, 3]``.
        targets: ``uint8 [N, S, S]`` packed class + boundary flag.
        ids: ``uint16 [N, S, S]`` instance ids (kept for evaluation only, else None).
        floor_plans: the floor plan of each frame, ``[N]``.
    """

    rgb: np.ndarray
    targets: np.ndarray
    ids: np.ndarray | None
    floor_plans: list[str]

    def __len__(self) -> int:
        return int(self.rgb.shape[0])

    @property
    def classes(self) -> np.ndarray:
        """``uint8 [N, S, S]`` class of every pixel."""
        return self.targets & (BOUNDARY_BIT - 1)


def read_index(dataset: Path) -> dict[str, Any]:
    """The dataset's ``index.json``."""
    path = Path(dataset) / 'index.json'
    if not path.is_file():
        raise FileNotFoundError(f'{path} not found: render the dataset first '
                                f'({RENDER_COMMAND})')
    return dict(json.loads(path.read_text()))


def shard_paths(dataset: Path, index: dict[str, Any] | None = None) -> list[Path]:
    """The finished shards listed in ``index.json``, in order."""
    index = read_index(dataset) if index is None else index
    return [Path(dataset) / str(shard['file']) for _, shard in sorted(index['shards'].items())]


def class_lut(type_names: Sequence[str]) -> np.ndarray:
    """``uint8 [T]``: the dataset's type index -> segmenter class (0 for an unknown type)."""
    return np.array([CLASS_INDEX.get(name, 0) for name in type_names], dtype=np.uint8)


def instance_class_tables(trajectories: list[dict[str, Any]], type_lut: np.ndarray
                          ) -> list[np.ndarray]:
    """Per trajectory ``uint8 [max id + 1]``: instance id -> class."""
    tables = []
    for traj in trajectories:
        instances = traj['instances']
        top = max((int(k) for k in instances), default=0)
        table = np.zeros(top + 1, dtype=np.uint8)
        for iid, (_, _, type_index) in instances.items():
            table[int(iid)] = type_lut[int(type_index)]
        tables.append(table)
    return tables


def boundary_flags(ids: np.ndarray, classes: np.ndarray) -> np.ndarray:
    """``bool [..., H, W]``: pixels with a 4-neighbour of another instance of the same
    instance class (structure classes never count)."""
    out = np.zeros(ids.shape, dtype=bool)
    for axis in (-1, -2):
        n = ids.shape[axis]
        a = [slice(None)] * ids.ndim
        b = [slice(None)] * ids.ndim
        a[axis], b[axis] = slice(0, n - 1), slice(1, n)
        ta, tb = tuple(a), tuple(b)
        seam = (ids[ta] != ids[tb]) & (classes[ta] == classes[tb])
        out[ta] |= seam
        out[tb] |= seam
    instance = np.zeros(N_CLASSES, dtype=bool)
    instance[list(INSTANCE_CLASSES)] = True
    return out & instance[classes]


def pack_targets(ids: np.ndarray, tables: list[np.ndarray], frame_trajectory: np.ndarray
                 ) -> np.ndarray:
    """``uint8 [N, S, S]`` packed targets of frames with ids ``uint16 [N, S, S]``."""
    classes = np.empty(ids.shape, dtype=np.uint8)
    for t in np.unique(frame_trajectory):
        sel = np.flatnonzero(frame_trajectory == t)
        table = tables[int(t)]
        frame_ids = ids[sel]
        if frame_ids.size and int(frame_ids.max()) >= len(table):
            table = np.pad(table, (0, int(frame_ids.max()) + 1 - len(table)))
        classes[sel] = table[frame_ids]
    packed = classes | (boundary_flags(ids, classes).astype(np.uint8) * BOUNDARY_BIT)
    return packed.astype(np.uint8)


def read_shard(path: Path, type_lut: np.ndarray, subset: str = 'all', every: int = 1,
               offset: int = 0, keep_ids: bool = False) -> Frames:
    """The frames of one shard in ``subset`` (by floor plan), every ``every``-th from
    ``offset``."""
    if subset not in SUBSETS:
        raise ValueError(f'subset {subset!r}: one of {", ".join(SUBSETS)}')
    with np.load(path) as data:
        meta = json.loads(str(data['trajectories']))
        group_traj = data['group_trajectory']
        frame_traj = group_traj[data['frame_group']].astype(np.int64)
        plans = [meta[int(t)]['floor_plan'] for t in frame_traj]
        held = np.array([p in VALIDATION_FLOOR_PLANS for p in plans], dtype=bool)
        keep = np.ones(len(plans), dtype=bool) if subset == 'all' else (
            held if subset == 'validation' else ~held)
        keep &= (np.arange(len(plans)) % every) == (offset % every)
        sel = np.flatnonzero(keep)
        rgb = data['rgb'][sel] if len(sel) else np.zeros((0, *data['rgb'].shape[1:]), np.uint8)
        ids = data['ids'][sel]
    tables = instance_class_tables(meta, type_lut)
    targets = pack_targets(ids, tables, frame_traj[sel])
    return Frames(rgb, targets, ids if keep_ids else None, [plans[i] for i in sel])


def concat(parts: list[Frames], size: int) -> Frames:
    """One :class:`Frames` of several."""
    keep_ids = bool(parts) and all(p.ids is not None for p in parts)
    if not parts:
        return Frames(np.zeros((0, size, size, 3), np.uint8), np.zeros((0, size, size), np.uint8),
                      np.zeros((0, size, size), np.uint16) if keep_ids else None, [])
    ids = np.concatenate([p.ids for p in parts if p.ids is not None]) if keep_ids else None
    return Frames(np.concatenate([p.rgb for p in parts]),
                  np.concatenate([p.targets for p in parts]), ids,
                  [plan for p in parts for plan in p.floor_plans])


def load_frames(dataset: Path, subset: str = 'all', every: int = 1, keep_ids: bool = False,
                limit_shards: int | None = None, stream: TextSink | None = None) -> Frames:
    """Frames of a dataset folder: ``subset`` by floor plan, every ``every``-th frame of each
    shard (the offset turns with the shard, so all three horizons are taken)."""
    index = read_index(dataset)
    lut = class_lut(index['types'])
    paths = shard_paths(dataset, index)[:limit_shards]
    bar = Progress(len(paths), f'read {Path(dataset).name} ({subset})',
                   stream=stream if stream is not None else NullStream())
    parts = []
    for k, path in enumerate(paths):
        parts.append(read_shard(path, lut, subset, every, k, keep_ids))
        bar.update(postfix=f'{sum(len(p) for p in parts)} frames')
    bar.close()
    return concat(parts, int(index['config']['size']))


def describe(dataset: Path, limit_shards: int | None = None) -> dict[str, Any]:
    """The dataset as a sidecar names it: path, config, shard count, frames."""
    index = read_index(dataset)
    shards = [shard for _, shard in sorted(index['shards'].items())][:limit_shards]
    return {'path': str(dataset), 'config': index['config'], 'shards': len(shards),
            'frames': int(sum(int(s['frames']) for s in shards))}
