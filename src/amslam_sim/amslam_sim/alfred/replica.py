"""The ALFRED replica benchmark: ALFRED's tasks and human language in replica floor plans.

Registered with :mod:`amslam_sim.benchmark.registry` (which imports this module lazily), so
``/sim/reset`` and ``orchestrate.py episode / eval`` accept its splits:

- ``alfred_train``: ALFRED's train split minus the four floor plans of ``splits.json``;
- ``alfred_dev_unseen``: those four floor plans (the unseen-scene development split);
- ``alfred_valid_seen``; and ``alfred_<name>`` for any further ``<name>.jsonl.gz`` (with its
  floor plans' files in ``layouts/``) in the data directory.

Task index: trajectories in file order, and within a trajectory its annotations in order: task
``index`` is annotation ``a`` of trajectory ``t`` where ``index = (annotations of trajectories
0..t-1) + a``. ``seed`` does not change anything (ALFRED fixes the scene of a task); it is kept
in the TaskSpec. See docs/alfred_replica.md for how the scenes are built.
"""

from __future__ import annotations

import bisect
import threading
import time
from dataclasses import dataclass
from itertools import accumulate
from typing import Any

from amslam_sim.alfred import data as alfred_data
from amslam_sim.alfred.data import AlfredDataError
from amslam_sim.alfred.fit import fit
from amslam_sim.alfred.rules import tables
from amslam_sim.alfred.scene import build_scene
from amslam_sim.alfred.spec import FloorPlanModel
from amslam_sim.alfred.store import AlfredStore, TrajectoryRef, store
from amslam_sim.alfred.tasks import task_spec
from amslam_sim.benchmark import registry as benchmark
from amslam_sim.benchmark.registry import EpisodeSpec, TaskIndexError
from amslam_sim.errors import SimError

DEFAULT_SPLITS = ('alfred_dev_unseen', 'alfred_train', 'alfred_valid_seen')


class AlfredUnavailableError(SimError):
    """The ALFRED data directory is missing, or the split is not in it."""


@dataclass(frozen=True)
class TaskRef:
    trajectory: TrajectoryRef
    annotation: int


class AlfredReplicaProvider:
    """:class:`~amslam_sim.benchmark.registry.TaskProvider` of the ``alfred_*`` splits."""

    def __init__(self, directory: str | None = None) -> None:
        self.directory = directory
        self._store: AlfredStore | None = None
        self._models: dict[str, FloorPlanModel] = {}
        self._offsets: dict[str, list[int]] = {}
        self._lock = threading.Lock()
        self._store_lock = threading.Lock()

    # -- data -----------------------------------------------------------------------------------
    @property
    def store(self) -> AlfredStore:
        with self._store_lock:  # one reader when a preload and a reset ask at once
            if self._store is None:
                try:
                    self._store = store(self.directory)
                except AlfredDataError as error:
                    raise AlfredUnavailableError(str(error)) from error
            return self._store

    def preload(self) -> None:
        """Read the data and index every split now (what the first reset would do)."""
        for split in self.store.split_names():
            self.size(split)

    @property
    def data_directory(self) -> str:
        return str(self.store.root)

    def model(self, floor_plan: str) -> FloorPlanModel:
        """The fitted replica of a floor plan (cached)."""
        with self._lock:
            if floor_plan not in self._models:
                self._models[floor_plan] = fit(self.store.evidence(floor_plan))
            return self._models[floor_plan]

    # -- TaskProvider ---------------------------------------------------------------------------
    def splits(self) -> list[str]:
        if self._store is not None:
            return self._store.split_names()
        try:
            return alfred_data.split_names(self.directory)
        except AlfredDataError:
            return list(DEFAULT_SPLITS)

    def trajectory_refs(self, split: str) -> list[TrajectoryRef]:
        try:
            return self.store.refs(split)
        except AlfredDataError as error:
            raise AlfredUnavailableError(str(error)) from error

    def _cumulative(self, split: str) -> list[int]:
        if split not in self._offsets:
            counts = [r.n_annotations for r in self.trajectory_refs(split)]
            self._offsets[split] = [0, *accumulate(counts)]
        return self._offsets[split]

    def size(self, split: str) -> int:
        return self._cumulative(split)[-1]

    def locate(self, split: str, index: int) -> TaskRef:
        """(trajectory, annotation) of task ``index`` of a split."""
        offsets = self._cumulative(split)
        if not 0 <= index < offsets[-1]:
            raise TaskIndexError(f"index {index} is out of range for split '{split}' "
                                 f'(0..{offsets[-1] - 1})')
        t = bisect.bisect_right(offsets, index) - 1
        return TaskRef(self.trajectory_refs(split)[t], index - offsets[t])

    def episode(self, split: str, index: int, seed: int = 0) -> EpisodeSpec:
        ref = self.locate(split, index)
        traj = self.store.trajectory(ref.trajectory)
        return self.trajectory_episode(traj, split, index, ref.annotation, seed)

    def trajectory_episode(self, traj: dict[str, Any], split: str, index: int,
                           annotation: int = 0, seed: int = 0) -> EpisodeSpec:
        """Scene and task of one annotation of a trajectory."""
        model = self.model(traj['scene']['floor_plan'])
        scene = build_scene(traj, model, tables(self.data_directory))
        task = task_spec(traj, annotation, split, index, seed, scene, self.data_directory)
        extras: dict[str, object] = {
            'floor_plan': traj['scene']['floor_plan'], 'alfred_task_id': traj['task_id'],
            'annotation': annotation, 'source_path': traj.get('source_path', ''),
        }
        return EpisodeSpec(scene, task, extras)


class BackgroundPreload:
    """Reads a provider's data in a background thread (sim_node does it at start, so that the
    first ALFRED reset does not take the whole read). A failure is kept in ``error`` and the
    reset that needs the data reports it then."""

    def __init__(self, replica: AlfredReplicaProvider) -> None:
        self.replica = replica
        self.error = ''
        self.seconds = 0.0
        self._started = 0.0
        self._thread = threading.Thread(target=self._run, name='alfred-preload', daemon=True)

    def start(self) -> BackgroundPreload:
        self._started = time.monotonic()
        self._thread.start()
        return self

    @property
    def running(self) -> bool:
        return self._thread.is_alive()

    def running_for_s(self) -> float:
        return time.monotonic() - self._started

    def wait(self) -> None:
        self._thread.join()

    def _run(self) -> None:
        try:
            self.replica.preload()
        except SimError as error:
            self.error = str(error)
        self.seconds = time.monotonic() - self._started


_PROVIDERS: dict[str | None, AlfredReplicaProvider] = {}


def provider(directory: str | None = None) -> AlfredReplicaProvider:
    """The provider of a data directory (default: resolved by :mod:`amslam_sim.alfred.data`)."""
    if directory not in _PROVIDERS:
        _PROVIDERS[directory] = AlfredReplicaProvider(directory)
    return _PROVIDERS[directory]


benchmark.register(lambda: provider())
