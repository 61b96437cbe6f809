"""The exploration dataset: ALFRED's expert navigation replayed as exploration phases.

    python -m amslam_learning.exploration dataset [--split alfred_train] [--trajectories 2000]
        [--out data/exploration] [--size 64] [--render-size 128] [--workers 2] [--seed 0]
    python -m amslam_learning.exploration dataset --split alfred_dev_unseen --trajectories 245

Every trajectory replays its expert's low-level actions in the replica (:mod:`amslam_sim.alfred`)
as one exploration phase would see them (docs/exploration.md has the format):

- the **navigation subgoals** (``GotoLocation``) make up the phase: their ``MoveAhead`` /
  ``RotateLeft`` / ``RotateRight`` are the policy's actions (the targets), each followed by
  ``Stop`` at the end of the subgoal; the expert's ``LookUp`` / ``LookDown`` are dropped (the
  paper's "regenerated" trajectories);
- the paper's **augmentation** runs around them in the simulator: the initial ``LookDown`` and
  zigzag pairs, 4 ``RotateRight`` after every 2nd ``MoveAhead``
  (:class:`~amslam_exploration.augmentation.ActionAugmenter`, one augmenter over the whole phase).
  Injected steps are recorded in the *stream* arrays (inputs the model may see, never targets);
- the interaction subgoals between them are executed too (so the scene is in the expert's
  state: a picked-up apple is gone), with the expert's horizon restored around them, but are
  not part of the phase;
- at each **policy step**: the frame at 30 deg at the agent's pose (the zigzag shows every pose
  at 15, 30 and 45), the egocentric explored area as mapping_node makes it (marked at the start
  and after each policy action; injected steps only move the agent), the pose, and the action.

Recording stops at the first failed interaction (the scene would no longer be the expert's).
Deterministic in (split, trajectory index, seed); shards are written atomically and the same
command resumes. ALFRED's withheld splits are refused. The format (its constants and the shard
reader the learners use) lives in :mod:`amslam_exploration.learning.segments`.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.map_frame import START_POSE, MapPose, WorldPose, world_to_map
from amslam_common.progress import Progress, TextSink
from amslam_common.vocabulary import NAVIGATION_ACTIONS
from amslam_exploration.augmentation import ActionAugmenter, AugmentedAction
from amslam_exploration.learning.segments import (
    FORMAT_VERSION,
    NAVIGATION,
    STREAM_ACTIONS,
    STREAM_KINDS,
    VIEW_HORIZONS,
    require_split,
)
from amslam_exploration.multimodal.features import (
    ACTION_INDEX,
    ACTIONS,
    FRAME_HORIZON_DEG,
    START,
    STOP_INDEX,
    prepare_explored,
    prepare_frame,
)
from amslam_mapping.explored_area import ExploredArea
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.replay import select
from amslam_sim.benchmark.registry import EpisodeSpec
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.world.scene import Pose


@dataclass(frozen=True)
class DatasetConfig:
    """Everything the content depends on (a resumed run must match it)."""

    split: str = 'alfred_train'
    trajectories: int = 2000
    size: int = 64
    render_size: int = 128
    seed: int = 0
    appearance: str = 'varied'
    shard_trajectories: int = 40
    format_version: int = FORMAT_VERSION

    def __post_init__(self) -> None:
        require_split(self.split)


@dataclass
class SegmentRecord:
    """One navigation subgoal of a trajectory: steps ``[start, start + length)``."""

    subgoal: int
    start: int
    length: int
    target_type: str
    target_id: str
    target_visible: bool = False
    target_in_frame: bool = False


@dataclass
class TrajectoryRecord:
    """What one trajectory gave (the per-step lists become the shard arrays)."""

    frame: list[np.ndarray] = field(default_factory=list)
    explored: list[np.ndarray] = field(default_factory=list)
    action: list[int] = field(default_factory=list)
    prev_action: list[int] = field(default_factory=list)
    pose: list[MapPose] = field(default_factory=list)
    horizon: list[int] = field(default_factory=list)
    last_success: list[bool] = field(default_factory=list)
    stream_step: list[int] = field(default_factory=list)
    stream_action: list[int] = field(default_factory=list)
    stream_kind: list[int] = field(default_factory=list)
    stream_success: list[bool] = field(default_factory=list)
    stream_policy_step: list[int] = field(default_factory=list)
    segments: list[SegmentRecord] = field(default_factory=list)
    replayed: int = 0
    complete: bool = True


def target_view(sim: Simulator, object_id: str, object_type: str) -> tuple[bool, bool]:
    """(the object within the visibility distance, any object of its type in the frame) at one of
    the zigzag's horizons from the agent's cell and rotation (the pose is restored)."""
    s = sim.state
    i, j = s.cell
    near = in_frame = False
    for h in VIEW_HORIZONS:
        sim.set_agent_pose(Pose(i, j, s.rotation_deg, h))
        seen = sim.visible_objects(max_distance_m=1e9)
        limit = sim.config.visibility_distance_m
        near |= object_id in seen and seen[object_id] <= limit
        in_frame |= any(sim.scene.get(o).object_type == object_type for o in seen)
    sim.set_agent_pose(Pose(i, j, s.rotation_deg, s.horizon_deg))
    return near, in_frame


class PhaseRecorder:
    """Replays one episode's expert as an exploration phase (see the module docstring)."""

    def __init__(self, sim: Simulator, size: int) -> None:
        self.sim = sim
        self.size = size
        self.out = TrajectoryRecord()
        s = sim.state
        self.start = WorldPose(s.x, s.y, s.rotation_deg)
        self.explored = ExploredArea()
        self.explored.update(START_POSE)
        self.augmenter = ActionAugmenter()
        self.started = False
        self.stream_horizon = s.horizon_deg
        self.n_policy = 0

    def map_pose(self) -> MapPose:
        s = self.sim.state
        return world_to_map(WorldPose(s.x, s.y, s.rotation_deg), self.start)

    def frame(self) -> np.ndarray:
        """The frame at the policy horizon at the current pose (teleported there and back)."""
        s = self.sim.state
        i, j = s.cell
        if s.horizon_deg != FRAME_HORIZON_DEG:
            self.sim.set_agent_pose(Pose(i, j, s.rotation_deg, FRAME_HORIZON_DEG))
        rgb = self.sim.observe().rgb
        if s.horizon_deg != FRAME_HORIZON_DEG:
            self.sim.set_agent_pose(Pose(i, j, s.rotation_deg, s.horizon_deg))
        return prepare_frame(rgb, self.size)

    def _set_horizon(self, horizon: int) -> None:
        s = self.sim.state
        if s.horizon_deg != horizon:
            i, j = s.cell
            self.sim.set_agent_pose(Pose(i, j, s.rotation_deg, horizon))

    def _execute(self, a: AugmentedAction) -> bool:
        out = self.out
        success = self.sim.step(a.action).success
        out.stream_action.append(STREAM_ACTIONS.index(a.action))
        out.stream_kind.append(STREAM_KINDS.index(a.kind))
        out.stream_success.append(success)
        out.stream_policy_step.append(self.n_policy - 1 if not a.injected else -1)
        pose = self.map_pose()
        if a.injected:
            self.explored.set_pose(pose)
        else:
            self.explored.update(pose)  # mapping_node marks the answer to every policy command
        return success

    def _policy_step(self, action: int, prev: int, last_success: bool,
                     frame: np.ndarray | None = None, explored: np.ndarray | None = None) -> None:
        """Record one policy step (``frame``, ``explored``: the current pose's, when the caller
        has them already)."""
        out = self.out
        pose = self.map_pose()
        out.frame.append(self.frame() if frame is None else frame)
        out.explored.append(prepare_explored(self.explored.egocentric(pose) if explored is None
                                             else explored))
        out.action.append(action)
        out.prev_action.append(prev)
        out.pose.append(pose)
        out.horizon.append(self.sim.state.horizon_deg)
        out.last_success.append(last_success)
        out.stream_step.append(len(out.stream_action))
        self.n_policy += 1

    def navigation(self, subgoal: int, actions: Sequence[str], target_id: str,
                   target_type: str) -> None:
        """One navigation subgoal: its moves and turns (looks dropped), then Stop."""
        expert_h = self.sim.state.horizon_deg
        self._set_horizon(self.stream_horizon)
        if not self.started:
            for a in self.augmenter.start():
                self._execute(a)
            self.started = True
        seg = SegmentRecord(subgoal, len(self.out.action), 0, target_type, target_id)
        prev, ok = START, True
        for name in actions:
            if name in ('LookUp', 'LookDown'):
                expert_h = min(60, max(-30, expert_h + (15 if name == 'LookDown' else -15)))
                continue
            k = ACTION_INDEX[name]
            self._policy_step(k, prev, ok)
            chunk = self.augmenter.expand(name)
            ok = self._execute(chunk[0])
            for a in chunk[1:]:
                self._execute(a)
            prev = k
        self._policy_step(STOP_INDEX, prev, ok)
        seg.length = len(self.out.action) - seg.start
        if target_id and target_id in self.sim.scene.objects:
            seg.target_visible, seg.target_in_frame = target_view(self.sim, target_id,
                                                                  target_type)
        self.out.segments.append(seg)
        self.stream_horizon = self.sim.state.horizon_deg
        self._set_horizon(expert_h)

    def interaction(self, actions: Sequence[tuple[str, str]]) -> bool:
        """An interaction subgoal as the expert did it; False at the first failed action."""
        sim = self.sim
        for action, object_id in actions:
            if action in NAVIGATION_ACTIONS:
                ok = sim.step(action).success
            elif object_id in sim.scene.objects:
                mask = sim.object_mask(object_id)
                ok = bool(mask.any()) and sim.step(action, mask).success
            else:
                ok = False
            if not ok:
                return False
        return True


def record_episode(sim: Simulator, spec: EpisodeSpec, size: int) -> TrajectoryRecord:
    """Record an episode already reset in ``sim`` (its TaskSpec gives the expert's actions)."""
    rec = PhaseRecorder(sim, size)
    task = spec.task
    by_subgoal: dict[int, list[tuple[str, str]]] = {}
    for a in task.expert_actions:
        by_subgoal.setdefault(a.subgoal_index, []).append((a.action, a.object_id))
    for sg in task.subgoals:
        actions = by_subgoal.get(sg.index, [])
        if sg.type == NAVIGATION:
            if any(a not in NAVIGATION_ACTIONS for a, _ in actions):
                rec.out.complete = False
                break
            rec.navigation(sg.index, [a for a, _ in actions],
                           sg.object_ids[0] if sg.object_ids else '', sg.target)
        elif not rec.interaction(actions):
            rec.out.complete = False
            break
        rec.out.replayed += len(actions)
    return rec.out


def trajectory_annotations(traj: dict[str, Any]) -> list[dict[str, Any]]:
    """Every annotation of a trajectory: goal text and the instruction of each subgoal."""
    anns = traj.get('turk_annotations', {}).get('anns', [])
    return [{'goal': str(a.get('task_desc', '')).strip(),
             'instructions': [str(t).strip() for t in a.get('high_descs', [])]} for a in anns]


def shard_arrays(records: list[tuple[int, dict[str, Any], TrajectoryRecord]],
                 size: int) -> dict[str, Any]:
    """The arrays of one shard (docs/exploration.md describes each)."""
    step: dict[str, list[Any]] = {k: [] for k in (
        'frame', 'explored', 'action', 'prev_action', 'pose', 'horizon', 'last_success',
        'stream_step', 'step_segment')}
    stream: dict[str, list[Any]] = {k: [] for k in (
        'stream_action', 'stream_kind', 'stream_success', 'stream_policy_step',
        'stream_trajectory')}
    seg: dict[str, list[Any]] = {k: [] for k in (
        'seg_trajectory', 'seg_subgoal', 'seg_start', 'seg_length', 'seg_target_visible',
        'seg_target_in_frame')}
    meta = []
    offset = stream_offset = 0
    for t, (index, facts, rec) in enumerate(records):
        for s in rec.segments:
            step['step_segment'] += [len(seg['seg_start'])] * s.length
            seg['seg_trajectory'].append(t)
            seg['seg_subgoal'].append(s.subgoal)
            seg['seg_start'].append(s.start + offset)
            seg['seg_length'].append(s.length)
            seg['seg_target_visible'].append(s.target_visible)
            seg['seg_target_in_frame'].append(s.target_in_frame)
        for key in ('frame', 'explored', 'action', 'prev_action', 'pose', 'horizon',
                    'last_success'):
            step[key] += getattr(rec, key)
        step['stream_step'] += [k + stream_offset for k in rec.stream_step]
        for key in ('stream_action', 'stream_kind', 'stream_success'):
            stream[key] += getattr(rec, key)
        stream['stream_policy_step'] += [k + offset if k >= 0 else -1
                                         for k in rec.stream_policy_step]
        stream['stream_trajectory'] += [t] * len(rec.stream_action)
        meta.append({**facts, 'index': index, 'replayed': rec.replayed, 'complete': rec.complete,
                     'segments': [{'subgoal': s.subgoal, 'target': s.target_type,
                                   'object_id': s.target_id} for s in rec.segments]})
        offset += len(rec.action)
        stream_offset += len(rec.stream_action)
    dtypes = {'frame': np.uint8, 'explored': np.uint8, 'action': np.int8,
              'prev_action': np.int8, 'pose': np.int16, 'horizon': np.int8,
              'last_success': np.bool_, 'stream_step': np.int32, 'step_segment': np.int32,
              'stream_action': np.int8, 'stream_kind': np.int8, 'stream_success': np.bool_,
              'stream_policy_step': np.int32, 'stream_trajectory': np.int32,
              'seg_trajectory': np.int32, 'seg_subgoal': np.int16, 'seg_start': np.int32,
              'seg_length': np.int16, 'seg_target_visible': np.bool_,
              'seg_target_in_frame': np.bool_}
    out: dict[str, Any] = {k: np.array(v, dtype=dtypes[k])
                           for part in (step, stream, seg) for k, v in part.items()}
    if not len(out['frame']):
        out['frame'] = np.zeros((0, size, size, 3), np.uint8)
        out['explored'] = np.zeros((0, 37, 37), np.uint8)
        out['pose'] = np.zeros((0, 3), np.int16)
    out['trajectories'] = json.dumps(meta)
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
    for k in indices:
        traj = provider.store.trajectory(refs[k])
        spec = provider.trajectory_episode(traj, config.split, k, seed=config.seed)
        sim.reset_scene(spec.scene, config.split, k, config.seed, copy=False)
        rec = record_episode(sim, spec, config.size)
        facts = {'task_id': traj['task_id'], 'floor_plan': traj['scene']['floor_plan'],
                 'task_type': traj['task_type'], 'annotations': trajectory_annotations(traj)}
        records.append((k, facts, rec))
    arrays = shard_arrays(records, config.size)
    tmp = path.with_suffix('.tmp')
    with open(tmp, 'wb') as f:
        np.savez_compressed(f, **arrays)
    os.replace(tmp, path)
    return {'file': path.name, 'trajectories': indices, 'steps': len(arrays['action']),
            'segments': len(arrays['seg_start']), 'bytes': path.stat().st_size}


def plan_shards(config: Any, n_refs: int) -> list[list[int]]:
    """Trajectory indices of every shard (evenly spread over the split, in order)."""
    chosen = select(n_refs, None, config.trajectories)
    k = config.shard_trajectories
    return [chosen[s:s + k] for s in range(0, len(chosen), k)]


def load_index(out: Path, config: Any) -> dict[str, Any]:
    """The index of a (partly) rendered dataset, or a fresh one; ValueError on another config
    (``config``: a dataclass, :class:`DatasetConfig` or the DAgger command's)."""
    path = out / 'index.json'
    if not path.exists():
        return {'config': asdict(config), 'actions': list(ACTIONS),
                'stream_actions': list(STREAM_ACTIONS), 'stream_kinds': list(STREAM_KINDS),
                'shards': {}}
    index: dict[str, Any] = json.loads(path.read_text())
    if index['config'] != json.loads(json.dumps(asdict(config))):
        raise ValueError(f'{path} was rendered with {index["config"]}; use another --out or '
                         'the same arguments to resume')
    return index


def write_index(out: Path, index: dict[str, Any]) -> None:
    shards = index['shards'].values()
    index['totals'] = {k: sum(s[k] for s in shards) for k in ('steps', 'segments', 'bytes')}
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
    bar = Progress(len(shards), f'exploration dataset {config.split}', stream=stream)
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
    bar.update(1, f"{totals['steps']} steps, {totals['bytes'] / 1e9:.2f} GB")


def main_dataset(args: Any) -> int:
    config = DatasetConfig(split=args.split, trajectories=args.trajectories, size=args.size,
                           render_size=args.render_size, seed=args.seed,
                           appearance=args.appearance, shard_trajectories=args.shard_trajectories)
    index = render(config, Path(args.out), args.workers, args.alfred_data)
    print(json.dumps({'out': str(Path(args.out) / config.split), **index['totals']}))
    return 0


__all__ = ['DatasetConfig', 'PhaseRecorder', 'SegmentRecord', 'load_index', 'main_dataset',
           'plan_shards', 'record_episode', 'render', 'shard_arrays', 'target_view',
           'trajectory_annotations', 'write_index']

if __name__ == '__main__':  # pragma: no cover
    sys.exit('use: python -m amslam_learning.exploration dataset ...')
