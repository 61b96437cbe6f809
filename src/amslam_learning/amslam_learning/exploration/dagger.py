"""DAgger for the multimodal exploration module: its own navigation, labelled by the expert.

    python -m amslam_learning.exploration dagger [--checkpoint PT] [--trajectories 400]
        [--beta 0.5] [--out data/exploration_dagger] [--workers 2] [--seed 0]
    python -m amslam_exploration.learning train --data data/exploration/alfred_train \\
        --data data/exploration_dagger/alfred_train ...

The dataset (:mod:`.dataset`) holds the expert's states only. In closed loop the module's own
errors take it where the expert never was, and it never saw how to get back (docs/exploration.md:
RotateLeft/Right recall about 0.4; in the graph it wanders). This command replays alfred_train
trajectories as the dataset does, but in every navigation subgoal the *module* drives:

- at each policy step the action executed is the module's (greedy, with its checkpoint's stop
  threshold) or, with probability ``beta``, the expert's (the DAgger mixture);
- every policy step is **labelled with the expert's action from where the agent is**: the first
  action of a shortest path (the simulator's navigable grid) to the pose the expert's subgoal
  ends at, or ``Stop`` once there, or (``stop_near``) once the subgoal's target object is within
  the visibility distance and in the frame at one of the zigzag's horizons
  (:func:`~.dataset.target_view`);
- the paper's augmentation runs around the executed actions as in the graph (one augmenter
  over the phase); the module's inputs are the dataset's (the frame at 30 deg, the egocentric
  explored area, the previous *executed* action and its success, the subgoal's instruction
  and the next one of the trajectory's first annotation);
- a subgoal ends at an executed ``Stop`` or after ``min(max_policy_steps, 2 x the expert's
  moves + 10)`` policy steps; the agent is then put at the expert's end pose, so that the
  interaction subgoals replay as the expert did them (recording stops at the first one that
  fails, as in the dataset).

Trajectories of the selection floor plans (:data:`SELECTION_FLOOR_PLANS`) are skipped: they
choose the checkpoint on the expert's states alone. The shards have the dataset's format
(same arrays and index), so the trainer reads them beside the expert's with a second ``--data``.
Deterministic in (checkpoint, trajectories, beta, seed); the same command resumes.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.progress import Progress
from amslam_exploration.learning.segments import (
    FORMAT_VERSION,
    NAVIGATION,
    SELECTION_FLOOR_PLANS,
    require_split,
)
from amslam_exploration.learning.training import file_sha256
from amslam_exploration.multimodal import checkpoint
from amslam_exploration.multimodal.features import (
    ACTION_INDEX,
    ACTIONS,
    FRAME_HORIZON_DEG,
    START,
    STOP_INDEX,
)
from amslam_exploration.multimodal.policy import MultimodalExplorationPolicy
from amslam_exploration.policy import ExplorationObservation, ExplorationSubgoal, ExplorationTask
from amslam_mapping.observations import CameraFrame
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.replay import select
from amslam_sim.expert.demonstrations import current_pose, distance_field
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.world.scene import Pose

from .dataset import (
    PhaseRecorder,
    SegmentRecord,
    TrajectoryRecord,
    load_index,
    shard_arrays,
    target_view,
    trajectory_annotations,
    write_index,
)

LOOKS = ('LookUp', 'LookDown')


@dataclass(frozen=True)
class DaggerConfig:
    """Everything the content depends on (a resumed run must match it)."""

    checkpoint_sha256: str
    split: str = 'alfred_train'
    trajectories: int = 400
    beta: float = 0.5
    stop_near: bool = True
    max_policy_steps: int = 40
    size: int = 64
    render_size: int = 128
    seed: int = 0
    appearance: str = 'varied'
    shard_trajectories: int = 40
    format_version: int = FORMAT_VERSION

    def __post_init__(self) -> None:
        require_split(self.split)
        if not 0.0 <= self.beta <= 1.0:
            raise ValueError(f'beta must be in [0, 1], got {self.beta}')


class DaggerRecorder(PhaseRecorder):
    """The dataset's replay with the module driving each navigation subgoal (module docstring)."""

    def __init__(self, sim: Simulator, size: int, policy: MultimodalExplorationPolicy,
                 instructions: list[str], rng: np.random.Generator, config: DaggerConfig
                 ) -> None:
        super().__init__(sim, size)
        self.policy = policy
        self.instructions = instructions
        self.rng = rng
        self.config = config
        self.executed_by = {'policy': 0, 'expert': 0}
        self.ends = {'stop': 0, 'cap': 0}

    def expert_end(self, actions: list[str]) -> Pose:
        """The pose the expert's navigation ends at (played from a snapshot, then undone)."""
        snap = self.sim.snapshot()
        for name in actions:
            self.sim.step(name)
        goal = current_pose(self.sim)
        self.sim.restore(snap)
        return goal

    def label(self, goal: Pose, target_id: str, target_type: str) -> int:
        """The expert's action from the current pose (module docstring)."""
        sim = self.sim
        s = sim.state
        i, j = s.cell
        if (i, j, s.rotation_deg % 360) == (goal.i, goal.j, goal.rotation_deg % 360):
            return STOP_INDEX
        if self.config.stop_near and target_id in sim.scene.objects \
                and target_view(sim, target_id, target_type)[0]:
            return STOP_INDEX
        try:
            path = distance_field(sim).actions_to(goal.i, goal.j, goal.rotation_deg)
        except ValueError:  # the expert's end is not reachable from here
            return STOP_INDEX
        return ACTION_INDEX[path[0]] if path else STOP_INDEX

    def navigation(self, subgoal: int, actions: Any, target_id: str, target_type: str) -> None:
        sim = self.sim
        actions = list(actions)
        goal = self.expert_end(actions)
        moves = sum(a not in LOOKS for a in actions)
        limit = min(self.config.max_policy_steps, 2 * moves + 10)
        self._set_horizon(self.stream_horizon)
        if not self.started:
            for a in self.augmenter.start():
                self._execute(a)
            self.started = True
        seg = SegmentRecord(subgoal, len(self.out.action), 0, target_type, target_id)
        texts = self.instructions
        self.policy.reset(ExplorationTask(subgoals=(ExplorationSubgoal(
            texts[subgoal] if subgoal < len(texts) else '',
            texts[subgoal + 1] if subgoal + 1 < len(texts) else None),)))
        prev, ok = START, True
        ended = 'cap'
        for _ in range(limit):
            target = self.label(goal, target_id, target_type)
            frame = self.frame()
            pose = self.map_pose()
            ego = self.explored.egocentric(pose)
            decided = self.policy.act(ExplorationObservation(
                pose, sim.state.horizon_deg, ego, frame=CameraFrame(FRAME_HORIZON_DEG, frame)))
            by_expert = bool(self.rng.random() < self.config.beta)
            executed = ACTIONS[target] if by_expert else decided
            self.executed_by['expert' if by_expert else 'policy'] += 1
            self._policy_step(target, prev, ok, frame=frame, explored=ego)
            self.policy.executed(executed)
            if executed == 'Stop':
                ended = 'stop'
                break
            chunk = self.augmenter.expand(executed)
            ok = self._execute(chunk[0])
            for a in chunk[1:]:
                self._execute(a)
            prev = ACTION_INDEX[executed]
        self.ends[ended] += 1
        seg.length = len(self.out.action) - seg.start
        if target_id and target_id in sim.scene.objects:
            seg.target_visible, seg.target_in_frame = target_view(sim, target_id, target_type)
        self.out.segments.append(seg)
        self.stream_horizon = sim.state.horizon_deg
        sim.set_agent_pose(goal)  # where the expert's interaction subgoals begin
        self.explored.set_pose(self.map_pose())


def record_dagger_episode(sim: Simulator, spec: Any, size: int,
                          policy: MultimodalExplorationPolicy, instructions: list[str],
                          rng: np.random.Generator, config: DaggerConfig
                          ) -> tuple[TrajectoryRecord, DaggerRecorder]:
    """One episode already reset in ``sim``, its navigation driven by ``policy``."""
    rec = DaggerRecorder(sim, size, policy, instructions, rng, config)
    by_subgoal: dict[int, list[tuple[str, str]]] = {}
    for a in spec.task.expert_actions:
        by_subgoal.setdefault(a.subgoal_index, []).append((a.action, a.object_id))
    for sg in spec.task.subgoals:
        actions = by_subgoal.get(sg.index, [])
        if sg.type == NAVIGATION:
            rec.navigation(sg.index, [a for a, _ in actions],
                           sg.object_ids[0] if sg.object_ids else '', sg.target)
        elif not rec.interaction(actions):
            rec.out.complete = False
            break
        rec.out.replayed += len(actions)
    return rec.out, rec


_POLICY: dict[str, MultimodalExplorationPolicy] = {}


def _policy(path: str, config: DaggerConfig) -> MultimodalExplorationPolicy:
    """The module, loaded once per worker process."""
    if path not in _POLICY:
        import torch

        torch.set_num_threads(1)
        model, vocab, meta = checkpoint.load(path or None)
        threshold = meta.get('stop_threshold')
        _POLICY[path] = MultimodalExplorationPolicy(
            model, vocab, max_subgoal_steps=config.max_policy_steps,
            stop_threshold=None if threshold is None else float(threshold))
    return _POLICY[path]


def render_shard(job: tuple[DaggerConfig, str, list[int], str | None, Path]) -> dict[str, Any]:
    """Record one shard's trajectories and write it atomically; its index entry."""
    config, ckpt, indices, directory, path = job
    provider = alfred_replica.provider(directory)
    refs = provider.trajectory_refs(config.split)
    sim = Simulator(SimConfig(width=config.render_size, height=config.render_size,
                              appearance=config.appearance, max_steps=10**6,
                              max_failures=10**6))
    policy = _policy(ckpt, config)
    records = []
    executed = {'policy': 0, 'expert': 0}
    ends = {'stop': 0, 'cap': 0}
    for k in indices:
        traj = provider.store.trajectory(refs[k])
        spec = provider.trajectory_episode(traj, config.split, k, seed=config.seed)
        sim.reset_scene(spec.scene, config.split, k, config.seed, copy=False)
        anns = trajectory_annotations(traj)
        rng = np.random.default_rng([config.seed, k])
        rec, recorder = record_dagger_episode(sim, spec, config.size, policy,
                                              anns[0]['instructions'] if anns else [], rng,
                                              config)
        for key in executed:
            executed[key] += recorder.executed_by[key]
        for key in ends:
            ends[key] += recorder.ends[key]
        facts = {'task_id': traj['task_id'], 'floor_plan': traj['scene']['floor_plan'],
                 'task_type': traj['task_type'], 'annotations': anns}
        records.append((k, facts, rec))
    arrays = shard_arrays(records, config.size)
    tmp = path.with_suffix('.tmp')
    with open(tmp, 'wb') as f:
        np.savez_compressed(f, **arrays)
    os.replace(tmp, path)
    return {'file': path.name, 'trajectories': indices, 'steps': len(arrays['action']),
            'segments': len(arrays['seg_start']), 'bytes': path.stat().st_size,
            'executed_by': executed, 'segment_ends': ends}


def chosen_trajectories(config: DaggerConfig, directory: str | None) -> list[list[int]]:
    """The shards' trajectory indices: spread evenly over the split, the selection floor
    plans left out."""
    provider = alfred_replica.provider(directory)
    refs = provider.trajectory_refs(config.split)
    keep = [k for k in select(len(refs), None, config.trajectories)
            if provider.store.trajectory(refs[k])['scene']['floor_plan']
            not in SELECTION_FLOOR_PLANS]
    n = config.shard_trajectories
    return [keep[s:s + n] for s in range(0, len(keep), n)]


def render(config: DaggerConfig, ckpt: str, out_root: Path, workers: int = 2,
           directory: str | None = None) -> dict[str, Any]:
    """Record (or resume) the DAgger data into ``out_root/<split>``; returns its index."""
    out = out_root / config.split
    out.mkdir(parents=True, exist_ok=True)
    index = load_index(out, config)
    index['checkpoint'] = str(checkpoint.paths(ckpt or None)[0])
    shards = chosen_trajectories(config, directory)
    jobs = [(config, ckpt, indices, directory, out / f'shard_{s:05d}.npz')
            for s, indices in enumerate(shards)
            if not (f'shard_{s:05d}.npz' in index['shards'] and (out / f'shard_{s:05d}.npz')
                    .exists())]
    bar = Progress(len(shards), f'dagger {config.split}')
    bar.update(len(shards) - len(jobs))
    t0 = time.monotonic()

    def done(entry: dict[str, Any]) -> None:
        index['shards'][entry['file']] = entry
        write_index(out, index)
        totals = index['totals']
        bar.update(1, f"{totals['steps']} steps, {totals['segments']} segments")

    if workers > 1 and len(jobs) > 1:
        ctx = multiprocessing.get_context('fork')
        with ctx.Pool(workers) as pool:
            for entry in pool.imap_unordered(render_shard, jobs):
                done(entry)
    else:
        for job in jobs:
            done(render_shard(job))
    bar.close(f'{len(shards)} shards in {out} ({time.monotonic() - t0:.0f} s)')
    write_index(out, index)
    return index


def main_dagger(args: Any) -> int:
    weights = checkpoint.paths(args.checkpoint or None)[0]
    if not weights.is_file():
        print(f'error: no checkpoint at {weights}', file=sys.stderr)
        return 2
    config = DaggerConfig(checkpoint_sha256=file_sha256(weights), split=args.split,
                          trajectories=args.trajectories, beta=args.beta,
                          stop_near=not args.no_stop_near,
                          max_policy_steps=args.max_policy_steps, seed=args.seed,
                          shard_trajectories=args.shard_trajectories)
    index = render(config, args.checkpoint or '', Path(args.out), args.workers,
                   args.alfred_data)
    shards = index['shards'].values()
    summary = {'out': str(Path(args.out) / config.split), **index['totals'],
               'executed_by': {k: sum(s['executed_by'][k] for s in shards)
                               for k in ('policy', 'expert')},
               'segment_ends': {k: sum(s['segment_ends'][k] for s in shards)
                                for k in ('stop', 'cap')}}
    print(json.dumps(summary))
    return 0


__all__ = ['DaggerConfig', 'DaggerRecorder', 'main_dagger', 'record_dagger_episode', 'render']
