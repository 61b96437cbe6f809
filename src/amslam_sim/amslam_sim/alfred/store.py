"""The trajectories of every split file in an ALFRED data directory, read once per process.

Reading ``train.jsonl.gz`` (6,574 trajectories, about 160 MB of JSON) takes seconds, so the store
reads each split file once, keeps every line zlib-compressed in memory (about the size of the
file) and parses a trajectory again only when it is asked for. The result of a read is kept on
disk (:mod:`amslam_sim.alfred.store_cache`), so that the next process loads it in a fraction of
a second. While reading, it hands every
parsed trajectory to the floor-plan evidence collector (:mod:`amslam_sim.alfred.evidence`): the
replica of a floor plan is built from all of that floor plan's trajectories, in every split file.

Split names follow :mod:`amslam_sim.alfred.data`: ``alfred_train`` (train.jsonl.gz minus the
floor plans of splits.json), ``alfred_dev_unseen`` (those floor plans), ``alfred_<name>`` for
``<name>.jsonl.gz``. Order: trajectories in file order.
"""

from __future__ import annotations

import gzip
import json
import threading
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import amslam_common.alfred_ids
import amslam_sim.world.geometry
from amslam_sim.alfred import coords, evidence, store_cache
from amslam_sim.alfred import data as alfred_data
from amslam_sim.alfred.data import SPLIT_PREFIX, AlfredDataError
from amslam_sim.alfred.evidence import EvidenceCollector, FloorPlanEvidence

Trajectory = dict[str, Any]
_CODE = (alfred_data, coords, evidence, store_cache, amslam_sim.world.geometry,
         amslam_common.alfred_ids)
"""The modules (besides this one) whose source makes a read: part of the cache key."""


@dataclass(frozen=True)
class TrajectoryRef:
    """One trajectory of a split: where it is, and what a task index needs without parsing it."""

    file: str
    line: int
    floor_plan: str
    task_id: str
    task_type: str
    n_annotations: int


@dataclass
class AlfredStore:
    """Every split file of one data directory (see the module docstring)."""

    root: Path
    held_out: frozenset[str]
    _lines: dict[str, list[bytes]] = field(default_factory=dict)
    _refs: dict[str, list[TrajectoryRef]] = field(default_factory=dict)
    _evidence: dict[str, FloorPlanEvidence] = field(default_factory=dict)

    @classmethod
    def load(cls, root: Path) -> AlfredStore:
        """The store of ``root``: from the disk cache when it holds this data (see
        :mod:`amslam_sim.alfred.store_cache`), else read (and cached); :meth:`read` never uses
        the cache."""
        return store_cache.cached(
            root, [Path(m.__file__ or '') for m in _CODE] + [Path(__file__)],
            lambda: cls.read(root),
            lambda value: isinstance(value, AlfredStore) and value.root == root)

    @classmethod
    def read(cls, root: Path) -> AlfredStore:
        """Every split file of ``root`` read and parsed (10-20 s for ALFRED's)."""
        held_out = alfred_data.held_out_floor_plans(str(root))
        store = cls(root, held_out)
        collector = EvidenceCollector(root)
        for path in sorted(root.glob('*.jsonl.gz')):
            store._read(path, collector)
        store._evidence = collector.finish()
        return store

    def _read(self, path: Path, collector: EvidenceCollector) -> None:
        name = path.name[: -len('.jsonl.gz')]
        lines: list[bytes] = []
        refs: list[TrajectoryRef] = []
        with gzip.open(path, 'rb') as stream:
            for raw in stream:
                if not raw.strip():
                    continue
                traj = json.loads(raw)
                collector.add(traj)
                refs.append(TrajectoryRef(name, len(lines), traj['scene']['floor_plan'],
                                          traj['task_id'], traj['task_type'],
                                          len(traj['turk_annotations']['anns'])))
                lines.append(zlib.compress(raw, 1))
        self._lines[name] = lines
        self._refs[name] = refs

    # -- splits ---------------------------------------------------------------------------------
    def split_names(self) -> list[str]:
        names = {SPLIT_PREFIX + n for n in self._refs}
        if 'train' in self._refs:
            names.add(SPLIT_PREFIX + 'dev_unseen')
        return sorted(names)

    def refs(self, split: str) -> list[TrajectoryRef]:
        """The trajectories of a split, in file order; AlfredDataError for an unknown split."""
        if split not in self.split_names():
            raise AlfredDataError(f"unknown ALFRED split '{split}' (known: "
                                  f"{', '.join(self.split_names())}; data directory {self.root})")
        name = split[len(SPLIT_PREFIX):]
        if name == 'train':
            return [r for r in self._refs['train'] if r.floor_plan not in self.held_out]
        if name == 'dev_unseen':
            return [r for r in self._refs['train'] if r.floor_plan in self.held_out]
        return list(self._refs[name])

    def trajectory(self, ref: TrajectoryRef) -> Trajectory:
        return json.loads(zlib.decompress(self._lines[ref.file][ref.line]))

    def evidence(self, floor_plan: str) -> FloorPlanEvidence:
        try:
            return self._evidence[floor_plan]
        except KeyError:
            raise AlfredDataError(f'no trajectories of {floor_plan} in {self.root}') from None

    def floor_plans(self) -> list[str]:
        return sorted(self._evidence)


_STORES: dict[Path, AlfredStore] = {}
_LOCK = threading.Lock()


def store(directory: str | Path | None = None) -> AlfredStore:
    """The store of a data directory (default: :func:`alfred_data.data_dir`), built on first use."""
    root = alfred_data.data_dir(directory).resolve()
    with _LOCK:
        if root not in _STORES:
            _STORES[root] = AlfredStore.load(root)
        return _STORES[root]
