"""Export expert trajectories for training, in the spirit of ALFRED's traj_data.json.

    python -m amslam_sim.tools.export_dataset --split train --tasks 100 --out data/procedural
    [--frames]

Writes ``OUT/<split>/<task_id>/traj_data.json`` per task (task, PDDL parameters, scene and
arrangement seed, start pose, subgoals with targets / containers, low-level actions with their
subgoal index, goal and step-by-step instructions, L*, the goal conditions after replaying the
actions) and ``OUT/<split>/index.json``. With ``--frames`` also, per trajectory, the frames seen
before each action and after the last (T + 1 of them):

- ``rgb/000000.png`` ... (uint8 RGB, 300 x 300);
- ``frames.npz``: ``depth`` float16 [T+1, H, W] (planar metres), ``instance_ids`` int32
  [T+1, H, W] and ``instance_table.json`` (instance id -> objectId, type);
- ``semantic_map.npz``: ``map`` uint8 [21, 37, 37], the ground-truth top-down semantic map around
  the start pose (channels ``amslam_common.vocabulary.MAP_CHANNELS``, the start at the centre cell
  (18, 18) facing up; :mod:`amslam_sim.render.gt_semantic_map`), and ``channels``.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.progress import Progress
from amslam_common.vocabulary import MAP_CHANNELS, NAVIGATION_ACTIONS
from amslam_sim.benchmark import registry as benchmark
from amslam_sim.benchmark.goals import evaluate
from amslam_sim.benchmark.registry import EpisodeSpec
from amslam_sim.render.gt_semantic_map import semantic_map
from amslam_sim.render.topdown import write_png
from amslam_sim.simulator import Simulator

FORMAT_VERSION = 1


def traj_data(ep: EpisodeSpec) -> dict[str, Any]:
    """The JSON record of one task (without replay results)."""
    task, start = ep.task, ep.scene.agent_start
    return {
        'format_version': FORMAT_VERSION,
        'task_id': task.task_id,
        'task_type': task.task_type,
        'pddl_params': asdict(task.pddl),
        'scene': {
            'split': task.split, 'index': task.index, 'seed': task.seed,
            'scene_id': task.scene_id, 'scene_name': ep.scene.name,
            'room_type': ep.scene.room_type,
            'arrangement_seed': ep.extras.get('arrangement_seed'),
            'agent_start': {'i': start.i, 'j': start.j, 'x': start.i * 0.25,
                            'y': start.j * 0.25, 'rotation_deg': start.rotation_deg,
                            'horizon_deg': start.horizon_deg},
        },
        'plan': {
            'high_pddl': [{'high_idx': sg.index, 'type': sg.type, 'target': sg.target,
                           'container': sg.container, 'receptacle': sg.receptacle,
                           'object_ids': list(sg.object_ids)} for sg in task.subgoals],
            'low_actions': [{'action': a.action, 'object_id': a.object_id,
                             'high_idx': a.subgoal_index} for a in task.expert_actions],
        },
        'turk_annotations': {'anns': [{'task_desc': task.goal_text,
                                       'high_descs': list(task.instructions)}]},
        'expert_steps': task.expert_steps,
    }


def replay_frames(ep: EpisodeSpec, frames: bool) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Replay the expert's actions in a fresh simulator: (replay facts, frame arrays)."""
    sim = Simulator()
    sim.reset_scene(ep.scene, ep.task.split, ep.task.index, ep.task.seed)
    rgb, depth, ids = [], [], []

    def grab() -> None:
        if frames:
            obs = sim.observe()
            rgb.append(obs.rgb)
            depth.append(obs.depth.astype(np.float16))
            ids.append(obs.instance_ids)

    grab()
    failed = -1
    for n, act in enumerate(ep.task.expert_actions):
        if act.action in NAVIGATION_ACTIONS:
            result = sim.step(act.action)
        else:
            result = sim.step(act.action, sim.object_mask(act.object_id))
        if not result.success:
            failed = n
            break
        grab()
    goal = evaluate(sim, ep.task)
    facts = {'goal_conditions_met': goal.met, 'goal_conditions_total': goal.total,
             'success': goal.success and failed < 0, 'first_failed_action': failed}
    arrays = {}
    if frames:
        arrays = {'rgb': np.stack(rgb), 'depth': np.stack(depth),
                  'instance_ids': np.stack(ids)}
        table = {int(k): {'object_id': v.object_id, 'object_type': v.object_type}
                 for k, v in sim.instance_table().items()}
        arrays['instance_table'] = table  # type: ignore[assignment]
    return facts, arrays


def export_task(ep: EpisodeSpec, out_dir: Path, frames: bool) -> dict[str, Any]:
    """Write one trajectory; returns its index entry."""
    task_dir = out_dir / ep.task.task_id
    task_dir.mkdir(parents=True, exist_ok=True)
    data = traj_data(ep)
    facts, arrays = replay_frames(ep, frames)
    data['replay'] = facts
    if frames:
        rgb_dir = task_dir / 'rgb'
        rgb_dir.mkdir(exist_ok=True)
        for t, image in enumerate(arrays['rgb']):
            write_png(rgb_dir / f'{t:06d}.png', image)
        np.savez_compressed(task_dir / 'frames.npz', depth=arrays['depth'],
                            instance_ids=arrays['instance_ids'])
        (task_dir / 'instance_table.json').write_text(
            json.dumps(arrays['instance_table'], indent=1))
        gt = semantic_map(ep.scene).astype(np.uint8)
        np.savez_compressed(task_dir / 'semantic_map.npz', map=gt,
                            channels=np.array(MAP_CHANNELS))
        data['frames'] = {'count': len(arrays['rgb']), 'rgb': 'rgb/{t:06d}.png',
                          'arrays': 'frames.npz', 'semantic_map': 'semantic_map.npz',
                          'frame_t': 'observation before low action t (the last: after all)'}
    (task_dir / 'traj_data.json').write_text(json.dumps(data, indent=1))
    return {'task_id': ep.task.task_id, 'task_type': ep.task.task_type,
            'path': str(task_dir.relative_to(out_dir)), 'expert_steps': ep.task.expert_steps,
            'success': facts['success']}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python -m amslam_sim.tools.export_dataset', description=(
        'Export expert trajectories (traj_data.json, optionally frames and ground-truth maps).'))
    parser.add_argument('--split', default='train')
    parser.add_argument('--tasks', type=int, default=0, help='first N tasks (0: all)')
    parser.add_argument('--start', type=int, default=0)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--out', type=Path, required=True)
    parser.add_argument('--frames', action='store_true',
                        help='also write RGB, depth, instance ids and the 37x37 GT map')
    args = parser.parse_args(argv)
    size = benchmark.provider_for(args.split).size(args.split)
    stop = size if args.tasks <= 0 else min(size, args.start + args.tasks)
    out_dir = args.out / args.split
    out_dir.mkdir(parents=True, exist_ok=True)
    bar = Progress(stop - args.start, f'export {args.split}')
    entries = []
    for index in range(args.start, stop):
        entries.append(export_task(benchmark.episode(args.split, index, args.seed), out_dir,
                                   args.frames))
        bar.update(1)
    bar.close()
    index_doc = {'split': args.split, 'seed': args.seed, 'frames': args.frames,
                 'tasks': entries}
    (out_dir / 'index.json').write_text(json.dumps(index_doc, indent=1))
    ok = sum(e['success'] for e in entries)
    print(json.dumps({'split': args.split, 'written': len(entries), 'replayed_ok': ok,
                      'out': str(out_dir)}))
    return 0 if ok == len(entries) else 1


if __name__ == '__main__':
    sys.exit(main())
