"""Replay ALFRED's expert in the replica and measure how often it reaches the goal.

    python -m amslam_sim.alfred.replay --split alfred_valid_seen
    python -m amslam_sim.alfred.replay --split alfred_train --sample 500

Each trajectory's low-level actions run in its replica scene. An interaction's mask is the mask
of the expert's target object in the current frame (``Simulator.object_mask``; PutObject aims at
the receptacle). After the last action the task's goal conditions are counted
(:func:`amslam_sim.benchmark.goals.goal_conditions`). Prints JSON: ``replayed``, ``success``
(fraction with
every goal condition met), ``goal_conditions`` (pooled fraction of met conditions), ``by_reason``
(how many trajectories failed first for each reason; ``goal_unmet`` when every action succeeded
but a condition is not met) and ``examples`` (a few failures per reason). Progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from amslam_common.progress import NullStream, Progress
from amslam_common.vocabulary import INTERACTION_ACTIONS
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.coords import interaction_target
from amslam_sim.benchmark.goals import goal_conditions
from amslam_sim.render.drawlist import is_hidden
from amslam_sim.simulator import SimConfig, Simulator

EXAMPLES_PER_REASON = 3


@dataclass
class ReplayResult:
    """Outcome of replaying one trajectory."""

    task_id: str
    floor_plan: str
    task_type: str
    success: bool
    met: int
    total: int
    reason: str = ''
    step: int = -1
    detail: str = ''


def _reason(message: str) -> str:
    """A short cause from a failed step's message."""
    text = message.lower()
    for key, reason in (('movehead blocked', 'move_blocked'), ('moveahead blocked', 'move_blocked'),
                        ('m away', 'too_far'), ('sweep', 'door_sweep'),
                        ('does not accept', 'not_accepted'), ('no free space', 'no_space'),
                        ('is closed', 'receptacle_closed'), ('already', 'state'),
                        ('bad interact mask', 'bad_mask'), ('horizon', 'horizon_limit')):
        if key in text:
            return reason
    return 'other'


def _invisible_reason(sim: Simulator, object_id: str) -> str:
    obj = sim.scene.get(object_id)
    if is_hidden(sim.scene, obj):
        return 'hidden'
    return 'not_in_frame'


def replay(sim: Simulator, traj: dict[str, Any], split: str = 'alfred', index: int = 0) -> \
        ReplayResult:
    """Run the expert's low-level actions of a trajectory in its replica scene."""
    spec = alfred_replica.provider().trajectory_episode(traj, split, index)
    sim.reset_scene(spec.scene, split, index)
    first: tuple[str, int, str] | None = None
    for k, low in enumerate(traj['plan']['low_actions']):
        action = low['api_action']['action']
        mask = None
        if action in INTERACTION_ACTIONS:
            target = interaction_target(low)
            if target not in sim.scene.objects:
                first = first or ('unknown_object', k, f'{action} {target}')
                continue
            mask = sim.object_mask(target)
            if not mask.any():
                first = first or (_invisible_reason(sim, target), k, f'{action} {target}')
                mask = np.zeros_like(mask)
                mask[0, 0] = True
        result = sim.step(action, mask)
        if result.error:
            first = first or ('episode_over', k, result.message)
            break
        if not result.success:
            first = first or (_reason(result.message), k, result.message)
    visible = None
    if spec.task.task_type == 'look_at_obj_in_light':
        visible = set(sim.visible_objects())
    met, total = goal_conditions(spec.task.task_type, spec.task.pddl, sim.scene,
                                 sim.state.held_object, visible)
    ok = met == total
    out = ReplayResult(traj['task_id'], traj['scene']['floor_plan'], traj['task_type'], ok, met,
                       total)
    if first is not None:
        out.reason, out.step, out.detail = first
    elif not ok:
        out.reason = 'goal_unmet'
    return out


@dataclass
class Summary:
    split: str
    results: list[ReplayResult] = field(default_factory=list)
    seconds: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        n = len(self.results)
        reasons = Counter(r.reason for r in self.results if not r.success)
        examples: dict[str, list[str]] = defaultdict(list)
        for r in self.results:
            if not r.success and len(examples[r.reason]) < EXAMPLES_PER_REASON:
                examples[r.reason].append(f'{r.task_id} {r.floor_plan} step {r.step}: {r.detail}')
        met = sum(r.met for r in self.results)
        total = sum(r.total for r in self.results)
        by_type: dict[str, list[int]] = defaultdict(lambda: [0, 0])
        for r in self.results:
            by_type[r.task_type][0] += int(r.success)
            by_type[r.task_type][1] += 1
        return {
            'split': self.split, 'replayed': n,
            'success': round(sum(r.success for r in self.results) / max(n, 1), 4),
            'goal_conditions': round(met / max(total, 1), 4),
            'by_reason': dict(reasons.most_common()),
            'by_task_type': {k: f'{s}/{t}' for k, (s, t) in sorted(by_type.items())},
            'seconds': round(self.seconds, 1),
            'examples': dict(examples),
        }


def select(n_total: int, limit: int | None, sample: int | None) -> list[int]:
    """Indices to replay: the first ``limit``, or ``sample`` evenly spaced ones, or all."""
    if sample is not None and sample < n_total:
        return sorted({round(k * n_total / sample) for k in range(sample)})
    if limit is not None:
        return list(range(min(limit, n_total)))
    return list(range(n_total))


def run(split: str, limit: int | None = None, sample: int | None = None,
        directory: str | None = None, quiet: bool = False,
        config: SimConfig | None = None) -> Summary:
    provider = alfred_replica.provider(directory)
    refs = provider.trajectory_refs(split)
    chosen = select(len(refs), limit, sample)
    sim = Simulator(config)
    summary = Summary(split)
    bar = Progress(len(chosen), f'replay {split}', stream=None if not quiet else NullStream())
    start = time.monotonic()
    for k in chosen:
        traj = provider.store.trajectory(refs[k])
        summary.results.append(replay(sim, traj, split, k))
        ok = sum(r.success for r in summary.results)
        bar.update(1, f'success {ok}/{len(summary.results)}')
    bar.close()
    summary.seconds = time.monotonic() - start
    return summary


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--split', required=True, help='alfred_valid_seen, alfred_train, ...')
    parser.add_argument('--limit', type=int, default=None, help='replay the first N trajectories')
    parser.add_argument('--sample', type=int, default=None,
                        help='replay N trajectories evenly spaced over the split')
    parser.add_argument('--data', default=None, help='ALFRED data directory (default: resolved '
                        'by amslam_sim.alfred.data)')
    parser.add_argument('--eye-height', type=float, default=None,
                        help='camera height in metres (default: SimConfig\'s, the project\'s '
                        '1.5 m); for measuring how much the camera height matters')
    parser.add_argument('--results', default=None, help='also write per-trajectory results '
                        '(JSON lines) here')
    args = parser.parse_args(argv)
    config = SimConfig() if args.eye_height is None else SimConfig(eye_height_m=args.eye_height)
    summary = run(args.split, args.limit, args.sample, args.data, config=config)
    if args.results:
        with open(args.results, 'w') as out:
            for r in summary.results:
                out.write(json.dumps(r.__dict__) + '\n')
    json.dump(summary.as_dict(), sys.stdout, indent=2)
    sys.stdout.write('\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
