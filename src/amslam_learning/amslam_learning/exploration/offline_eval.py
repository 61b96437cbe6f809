"""Offline metrics of the multimodal exploration transformer on held-out navigation segments.

    python -m amslam_learning.exploration eval [--checkpoint PT]
        [--data data/exploration/alfred_dev_unseen] [--split alfred_dev_unseen]
        [--trajectories 120] [--modes full,partial,none,no-explored] [--out FILE.json]

1. **Next-action accuracy** (teacher forcing) on a rendered split (all its annotations), per
   ablation mode.
2. **Target in view at the end of the segment**, closed loop: the expert is replayed as in the
   dataset; at the start of each navigation subgoal the scene is saved, the policy drives from
   there (its own actions; at most ``max_subgoal_steps`` policy steps or 4 failed actions), the
   target is looked for from where it stopped (at the zigzag's horizons: the objectId within
   1.5 m, and any object of its type in the frame), the scene is restored and the expert goes on.
   Reported beside the expert's own end (the upper bound) and standing still at the segment's
   start (the floor). Only the policy's actions are executed: the augmentation's injected
   actions change neither the pose nor the model's inputs (frames are taken at 30 deg).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from amslam_common.progress import Progress
from amslam_exploration.learning.segments import NAVIGATION, SELECTION_FLOOR_PLANS
from amslam_exploration.learning.training import Modalities, evaluate, load_segments
from amslam_exploration.multimodal import checkpoint
from amslam_exploration.multimodal.features import ACTIONS, FRAME_HORIZON_DEG
from amslam_exploration.multimodal.policy import MultimodalExplorationPolicy
from amslam_exploration.policy import ExplorationObservation, ExplorationSubgoal, ExplorationTask
from amslam_mapping.explored_area import ExploredArea
from amslam_mapping.observations import CameraFrame
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.replay import select
from amslam_sim.simulator import SimConfig, Simulator

from .dataset import PhaseRecorder, target_view, trajectory_annotations

MODES = {'full': Modalities('full', True), 'partial': Modalities('partial', True),
         'none': Modalities('none', True), 'no-explored': Modalities('full', False)}
MAX_FAILURES = 4


@dataclass
class RolloutTally:
    segments: int = 0
    near: int = 0
    in_frame: int = 0
    stopped: int = 0
    policy_steps: int = 0
    failures: int = 0
    per_segment: list[dict[str, Any]] = field(default_factory=list)

    def add(self, near: bool, in_frame: bool, stopped: bool, steps: int, failures: int) -> None:
        self.segments += 1
        self.near += near
        self.in_frame += in_frame
        self.stopped += stopped
        self.policy_steps += steps
        self.failures += failures

    def summary(self) -> dict[str, Any]:
        n = max(self.segments, 1)
        return {'segments': self.segments, 'target_visible': self.near / n,
                'target_type_in_frame': self.in_frame / n, 'stopped_by_policy': self.stopped / n,
                'mean_policy_steps': self.policy_steps / n, 'failures': self.failures}


class EvalRecorder(PhaseRecorder):
    """The dataset's replay, with closed-loop rollouts of policies at each navigation subgoal."""

    def __init__(self, sim: Simulator, size: int, policies: dict[str, MultimodalExplorationPolicy],
                 instructions: list[str], tallies: dict[str, RolloutTally]) -> None:
        super().__init__(sim, size)
        self.policies = policies
        self.instructions = instructions
        self.tallies = tallies

    def navigation(self, subgoal: int, actions: Any, target_id: str, target_type: str) -> None:
        if target_id and target_id in self.sim.scene.objects:
            self._rollouts(subgoal, target_id, target_type)
        super().navigation(subgoal, actions, target_id, target_type)
        seg = self.out.segments[-1]
        self.tallies['expert'].add(seg.target_visible, seg.target_in_frame, True,
                                   seg.length - 1, 0)

    def _rollouts(self, subgoal: int, target_id: str, target_type: str) -> None:
        sim = self.sim
        texts = self.instructions
        sg = ExplorationSubgoal(texts[subgoal] if subgoal < len(texts) else '',
                                texts[subgoal + 1] if subgoal + 1 < len(texts) else None)
        snap = sim.snapshot()
        near, in_frame = target_view(sim, target_id, target_type)
        self.tallies['stand-still'].add(near, in_frame, True, 0, 0)
        for name, policy in self.policies.items():
            explored = ExploredArea.from_allocentric(self.explored.allocentric(False),
                                                     self.explored.pose)
            policy.reset(ExplorationTask(subgoals=(sg,)))
            steps = failures = 0
            stopped = False
            while steps < policy.max_subgoal_steps + 1 and failures < MAX_FAILURES:
                pose = self.map_pose()
                obs = ExplorationObservation(pose, self.sim.state.horizon_deg,
                                             explored.egocentric(pose),
                                             frame=CameraFrame(FRAME_HORIZON_DEG, self.frame()))
                action = policy.act(obs)
                if action == 'Stop':
                    stopped = steps < policy.max_subgoal_steps
                    break
                ok = sim.step(action).success
                failures += not ok
                steps += 1
                explored.update(self.map_pose())
            near, in_frame = target_view(sim, target_id, target_type)
            self.tallies[name].add(near, in_frame, stopped, steps, failures)
            sim.restore(snap)


def selection_trajectories(split: str) -> list[int]:
    """Indices of ``split``'s trajectories on the selection floor plans (alfred_train only)."""
    if split != 'alfred_train':
        raise ValueError(f'the selection floor plans are train floor plans: --selection needs '
                         f'--split alfred_train, not {split!r}')
    provider = alfred_replica.provider()
    refs = provider.trajectory_refs(split)
    return [k for k, ref in enumerate(refs)
            if provider.store.trajectory(ref)['scene']['floor_plan'] in SELECTION_FLOOR_PLANS]


def closed_loop(policies: dict[str, MultimodalExplorationPolicy], split: str, n: int,
                render_size: int, size: int, seed: int = 0,
                among: list[int] | None = None) -> dict[str, Any]:
    """Closed-loop rollouts of ``n`` trajectories spread evenly over the split (or over the
    indices ``among``)."""
    provider = alfred_replica.provider()
    refs = provider.trajectory_refs(split)
    sim = Simulator(SimConfig(width=render_size, height=render_size, max_steps=10**6,
                              max_failures=10**6))
    tallies = {k: RolloutTally() for k in ('expert', 'stand-still', *policies)}
    pool = list(range(len(refs))) if among is None else among
    chosen = [pool[i] for i in select(len(pool), None, n)]
    bar = Progress(len(chosen), f'closed loop {split}')
    for k in chosen:
        traj = provider.store.trajectory(refs[k])
        spec = provider.trajectory_episode(traj, split, k, seed=seed)
        sim.reset_scene(spec.scene, split, k, seed, copy=False)
        anns = trajectory_annotations(traj)
        rec = EvalRecorder(sim, size, policies, anns[0]['instructions'] if anns else [],
                           tallies)
        _replay(rec, spec)
        bar.update(1, f"{tallies['expert'].segments} segments")
    bar.close()
    return {name: t.summary() for name, t in tallies.items()}


def _replay(rec: PhaseRecorder, spec: Any) -> None:
    by_subgoal: dict[int, list[tuple[str, str]]] = {}
    for a in spec.task.expert_actions:
        by_subgoal.setdefault(a.subgoal_index, []).append((a.action, a.object_id))
    for sg in spec.task.subgoals:
        actions = by_subgoal.get(sg.index, [])
        if sg.type == NAVIGATION:
            rec.navigation(sg.index, [a for a, _ in actions],
                           sg.object_ids[0] if sg.object_ids else '', sg.target)
        elif not rec.interaction(actions):
            break


def stop_thresholds(spec: str, checkpoint_threshold: float | None) -> dict[str, float | None]:
    """``'checkpoint,argmax,0.3'`` -> {name: threshold (None: argmax over the actions)}."""
    out: dict[str, float | None] = {}
    for item in (s.strip() for s in spec.split(',') if s.strip()):
        if item == 'checkpoint':
            out[item] = None if checkpoint_threshold is None else float(checkpoint_threshold)
        elif item == 'argmax':
            out[item] = None
        else:
            try:
                tau = float(item)
            except ValueError:
                raise ValueError(f"stop threshold {item!r}: a number, 'checkpoint' or "
                                 "'argmax'") from None
            if not 0.0 < tau <= 1.0:
                raise ValueError(f'stop threshold {tau} outside (0, 1]')
            out[item] = tau
    if not out:
        raise ValueError('no stop threshold given')
    return out


def policy_name(mode: str, threshold: str, n_thresholds: int) -> str:
    """A closed-loop row's name: the mode, and the threshold when several are compared."""
    return mode if n_thresholds == 1 else f'{mode}@{threshold}'


def main_eval(args: Any) -> int:
    torch.set_num_threads(args.threads)
    t0 = time.monotonic()
    model, vocab, meta = checkpoint.load(args.checkpoint)
    modes = [m for m in args.modes.split(',') if m]
    try:  # bad arguments end here, before any work
        thresholds = stop_thresholds(args.stop_thresholds, meta.get('stop_threshold'))
        among = (selection_trajectories(args.split) if args.selection and args.trajectories > 0
                 else None)
    except ValueError as err:
        raise SystemExit(f'python -m amslam_learning.exploration eval: {err}') from None
    out: dict[str, Any] = {'checkpoint': str(checkpoint.paths(args.checkpoint)[0]),
                           'split': args.split, 'actions': list(ACTIONS)}
    if args.data and Path(args.data, 'index.json').exists():
        data = load_segments(Path(args.data))
        segs = np.arange(len(data.start))
        out['next_action'] = {m: {k: v for k, v in evaluate(
            model, data, segs, vocab, MODES[m], meta['settings']['max_steps'],
            annotations='all').items() if k != 'confusion'} for m in modes}
    if args.trajectories > 0:
        policies = {policy_name(m, name, len(thresholds)): MultimodalExplorationPolicy(
                        model, vocab, MODES[m].language, MODES[m].explored,
                        args.max_subgoal_steps, tau)
                    for m in modes for name, tau in thresholds.items()}
        out['closed_loop'] = closed_loop(policies, args.split, args.trajectories,
                                         args.render_size, model.config.frame_size,
                                         among=among)
        out['closed_loop_trajectories'] = args.trajectories
        out['closed_loop_stop_thresholds'] = thresholds
        out['closed_loop_floor_plans'] = (list(SELECTION_FLOOR_PLANS) if args.selection
                                          else 'all')
    out['time_s'] = round(time.monotonic() - t0, 1)
    out['command'] = 'python -m amslam_learning.exploration ' + ' '.join(args.argv)
    text = json.dumps(out, indent=1)
    if args.out:
        Path(args.out).write_text(text + '\n')
    print(text)
    return 0
