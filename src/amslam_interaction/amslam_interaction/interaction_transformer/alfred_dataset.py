"""The interaction dataset: every interaction subgoal of ALFRED's expert trajectories, replayed
in the replica.

    python -m amslam_interaction.interaction_transformer dataset [--split alfred_train]
        [--trajectories N] [--out data/interaction] [--size 64] [--workers 2]

Each trajectory's expert actions run in its replica scene (:mod:`amslam_sim.alfred`) at the
graph's camera size (300 x 300, the varied appearance: the default look). For every interaction
subgoal (PickupObject, PutObject, HeatObject, CoolObject, CleanObject, SliceObject,
ToggleObject) a *record* is kept: per step the frame before the expert's action, the action and
the type of the object its mask points at (PutObject: the receptacle), and one last step with
the frame after the subgoal's last action and the action ``End``. The instructions of the
subgoal (one per annotation) go with the record. Navigation subgoals are replayed without
rendering. Replay stops at the first failed action (the scene would no longer be the expert's):
the subgoal in progress is dropped.

Deterministic in (split, trajectory index, seed); shards are written atomically and the same
command resumes. ALFRED's withheld splits are refused; alfred_dev_unseen may be recorded for the
offline figures, never for training or choosing. The learner reads the shards with
:mod:`.shards` (no simulator).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.progress import Progress, TextSink
from amslam_common.vocabulary import NAVIGATION_ACTIONS
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.replay import select
from amslam_sim.benchmark.registry import EpisodeSpec
from amslam_sim.simulator import SimConfig, Simulator

from .features import (
    ACTION_INDEX,
    ACTIONS,
    END_INDEX,
    FRAME_SIZE,
    NO_TYPE,
    TYPES,
    prepare_frame,
    type_id,
)

FORMAT_VERSION = 1
SPLITS = ('alfred_train', 'alfred_valid_seen', 'alfred_dev_unseen')
NAVIGATION = 'GotoLocation'
CAMERA_SIZE = 300
"""The frames are rendered at the graph's camera size, then area-resized."""


@dataclass(frozen=True)
class DatasetConfig:
    """Everything the content depends on (a resumed run must match it)."""

    split: str = 'alfred_train'
    trajectories: int = 0
    """0: every trajectory of the split; N: N evenly spaced ones."""
    size: int = FRAME_SIZE
    render_size: int = CAMERA_SIZE
    seed: int = 0
    appearance: str = 'varied'
    shard_trajectories: int = 100
    format_version: int = FORMAT_VERSION

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise ValueError(f'split {self.split!r} is not allowed; use one of {", ".join(SPLITS)}'
                             " (ALFRED's withheld splits are never used)")


@dataclass
class SubgoalRecord:
    """One interaction subgoal: per step ``frame`` uint8 [S, S, 3], ``action`` (ACTIONS index)
    and ``object_type`` (TYPES index, NO_TYPE at END)."""

    subgoal: int
    type: str
    frame: list[np.ndarray] = field(default_factory=list)
    action: list[int] = field(default_factory=list)
    object_type: list[int] = field(default_factory=list)


def _frame(sim: Simulator, size: int) -> np.ndarray:
    return prepare_frame(sim.observe().rgb, size)


def _do(sim: Simulator, action: str, object_id: str) -> bool:
    if action in NAVIGATION_ACTIONS:
        return sim.step(action).success
    if object_id not in sim.scene.objects:
        return False
    mask = sim.object_mask(object_id)
    return bool(mask.any()) and sim.step(action, mask).success


def record_episode(sim: Simulator, spec: EpisodeSpec, size: int) -> tuple[list[SubgoalRecord],
                                                                          bool]:
    """Records of an episode already reset in ``sim``; and whether every action succeeded."""
    task = spec.task
    types = {sg.index: sg.type for sg in task.subgoals}
    out: list[SubgoalRecord] = []
    current: SubgoalRecord | None = None
    for action in task.expert_actions:
        sg_type = types.get(action.subgoal_index, NAVIGATION)
        if current is not None and current.subgoal != action.subgoal_index:
            _close(sim, current, size, out)
            current = None
        if sg_type != NAVIGATION and current is None:
            current = SubgoalRecord(action.subgoal_index, sg_type)
        if current is not None:
            if action.action not in ACTION_INDEX or action.object_id not in sim.scene.objects:
                return out, False
            current.frame.append(_frame(sim, size))
            current.action.append(ACTION_INDEX[action.action])
            current.object_type.append(type_id(sim.scene.get(action.object_id).object_type))
        if not _do(sim, action.action, action.object_id):
            return out, False
    if current is not None:
        _close(sim, current, size, out)
    return out, True


def _close(sim: Simulator, rec: SubgoalRecord, size: int, out: list[SubgoalRecord]) -> None:
    rec.frame.append(_frame(sim, size))
    rec.action.append(END_INDEX)
    rec.object_type.append(NO_TYPE)
    out.append(rec)


def subgoal_instructions(traj: dict[str, Any], subgoal: int) -> list[str]:
    """The instruction of subgoal ``subgoal`` in every annotation that has one."""
    anns = traj.get('turk_annotations', {}).get('anns', [])
    out = []
    for ann in anns:
        descs = ann.get('high_descs', [])
        if subgoal < len(descs):
            out.append(str(descs[subgoal]).strip())
    return out


def shard_arrays(records: list[tuple[int, dict[str, Any], list[SubgoalRecord]]],
                 size: int) -> dict[str, Any]:
    """The arrays of one shard: per step ``frame``, ``action``, ``object_type``; per record
    ``rec_start``, ``rec_length`` and the JSON ``records`` (trajectory, subgoal, type,
    instructions, floor plan, task type)."""
    frames: list[np.ndarray] = []
    actions: list[int] = []
    objects: list[int] = []
    starts: list[int] = []
    lengths: list[int] = []
    meta: list[dict[str, Any]] = []
    for index, facts, recs in records:
        for rec in recs:
            instructions = subgoal_instructions(facts['traj'], rec.subgoal)
            starts.append(len(actions))
            lengths.append(len(rec.action))
            frames += rec.frame
            actions += rec.action
            objects += rec.object_type
            meta.append({'trajectory': index, 'task_id': facts['task_id'],
                         'floor_plan': facts['floor_plan'], 'task_type': facts['task_type'],
                         'subgoal': rec.subgoal, 'type': rec.type,
                         'instructions': instructions})
    out: dict[str, Any] = {
        'frame': (np.stack(frames).astype(np.uint8) if frames
                  else np.zeros((0, size, size, 3), np.uint8)),
        'action': np.array(actions, dtype=np.int8),
        'object_type': np.array(objects, dtype=np.int16),
        'rec_start': np.array(starts, dtype=np.int32),
        'rec_length': np.array(lengths, dtype=np.int16),
        'records': json.dumps(meta),
    }
    return out


def render_shard(job: tuple[DatasetConfig, list[int], str | None, Path]) -> dict[str, Any]:
    """Record one shard's trajectories and write it atomically; its index entry."""
    config, indices, directory, path = job
    provider = alfred_replica.provider(directory)
    refs = provider.trajectory_refs(config.split)
    sim = Simulator(SimConfig(width=config.render_size, height=config.render_size,
                              appearance=config.appearance, max_steps=10**6,
                              max_failures=10**6))
    records = []
    incomplete = 0
    for k in indices:
        traj = provider.store.trajectory(refs[k])
        spec = provider.trajectory_episode(traj, config.split, k, seed=config.seed)
        sim.reset_scene(spec.scene, config.split, k, config.seed, copy=False)
        recs, complete = record_episode(sim, spec, config.size)
        incomplete += int(not complete)
        facts = {'task_id': traj['task_id'], 'floor_plan': traj['scene']['floor_plan'],
                 'task_type': traj['task_type'], 'traj': traj}
        records.append((k, facts, recs))
    arrays = shard_arrays(records, config.size)
    tmp = path.with_suffix('.tmp')
    with open(tmp, 'wb') as f:
        np.savez_compressed(f, **arrays)
    os.replace(tmp, path)
    return {'file': path.name, 'trajectories': indices, 'steps': len(arrays['action']),
            'records': len(arrays['rec_start']), 'incomplete': incomplete,
            'bytes': path.stat().st_size}


def plan_shards(config: DatasetConfig, n_refs: int) -> list[list[int]]:
    """Trajectory indices of every shard (evenly spread over the split, in order)."""
    chosen = select(n_refs, None, config.trajectories or None)
    k = config.shard_trajectories
    return [chosen[s:s + k] for s in range(0, len(chosen), k)]


def load_index(out: Path, config: DatasetConfig) -> dict[str, Any]:
    """The index of a (partly) rendered dataset, or a fresh one; ValueError on another config."""
    path = out / 'index.json'
    if not path.exists():
        return {'config': asdict(config), 'actions': list(ACTIONS), 'types': list(TYPES),
                'shards': {}}
    index: dict[str, Any] = json.loads(path.read_text())
    if index['config'] != json.loads(json.dumps(asdict(config))):
        raise ValueError(f'{path} was rendered with {index["config"]}; use another --out or '
                         'the same arguments to resume')
    return index


def write_index(out: Path, index: dict[str, Any]) -> None:
    shards = index['shards'].values()
    index['totals'] = {k: sum(s[k] for s in shards)
                       for k in ('steps', 'records', 'incomplete', 'bytes')}
    tmp = out / 'index.json.tmp'
    tmp.write_text(json.dumps(index, indent=1))
    os.replace(tmp, out / 'index.json')


def _jobs(config: DatasetConfig, shards: list[list[int]], directory: str | None, out: Path,
          index: dict[str, Any]) -> Iterator[tuple[DatasetConfig, list[int], str | None, Path]]:
    for s, indices in enumerate(shards):
        name = f'shard_{s:05d}.npz'
        if name in index['shards'] and (out / name).exists():
            continue
        yield config, indices, directory, out / name


def render(config: DatasetConfig, out_root: Path, workers: int = 2,
           directory: str | None = None, stream: TextSink | None = None) -> dict[str, Any]:
    """Render (or resume) a dataset into ``out_root/<split>``; returns its index."""
    out = out_root / config.split
    out.mkdir(parents=True, exist_ok=True)
    index = load_index(out, config)
    provider = alfred_replica.provider(directory)
    shards = plan_shards(config, len(provider.trajectory_refs(config.split)))
    jobs = list(_jobs(config, shards, directory, out, index))
    bar = Progress(len(shards), f'interaction dataset {config.split}', stream=stream)
    bar.update(len(shards) - len(jobs))
    t0 = time.monotonic()
    if workers > 1 and len(jobs) > 1:
        ctx = multiprocessing.get_context('fork')  # the forked workers share the loaded data
        with ctx.Pool(workers) as pool:
            for entry in pool.imap_unordered(render_shard, jobs):
                _done(index, entry, out, bar)
    else:
        for job in jobs:
            _done(index, render_shard(job), out, bar)
    bar.close(f'{len(shards)} shards in {out} ({time.monotonic() - t0:.0f} s)')
    write_index(out, index)
    return index


def _done(index: dict[str, Any], entry: dict[str, Any], out: Path, bar: Progress) -> None:
    index['shards'][entry['file']] = entry
    write_index(out, index)
    totals = index['totals']
    bar.update(1, f"{totals['records']} subgoals, {totals['steps']} steps, "
                  f"{totals['bytes'] / 1e6:.0f} MB")
