"""The perception dataset: frames of ALFRED's floor plans for the segmenter and the local-map CNN.

    python -m amslam_sim.tools.perception_dataset render [--split alfred_train]
        [--out data/perception] [--trajectories 1000] [--sampled-poses 8] [--size 128]
        [--workers 2] [--seed 0]
    python -m amslam_sim.tools.perception_dataset info [--split alfred_train] [--out ...]

``render`` replays ``--trajectories`` expert trajectories spread evenly over the split in the
replica (the varied appearance by default) and records pose groups
(:mod:`amslam_sim.tools.dataset_recorder`): the 3-horizon zigzag at every distinct (x, y, r) of
the expert and at ``--sampled-poses`` random poses per trajectory, each with the ground-truth
21 x 10 x 7 egocentric patch. It writes shards of ``--shard-trajectories`` trajectories to
``OUT/<split>/shard_NNNNN.npz`` and ``OUT/<split>/index.json`` (docs/perception_dataset.md
describes every array). Deterministic in its arguments (not in ``--workers``); resumable: run
the same command again and finished shards are kept. ALFRED's withheld splits are refused;
alfred_dev_unseen (the held-out floor plans) may be rendered for evaluation only.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.objects import TYPE_NAMES
from amslam_common.perception_shards import Shard, load_shard
from amslam_common.progress import NullStream, Progress
from amslam_common.vocabulary import MAP_CHANNELS
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.replay import select
from amslam_sim.render.appearance import APPEARANCES
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.tools.dataset_recorder import HORIZONS, TYPE_INDEX, Recording, record

FORMAT_VERSION = 1
SPLITS = ('alfred_train', 'alfred_valid_seen', 'alfred_dev_unseen')


@dataclass(frozen=True)
class DatasetConfig:
    """Everything the content depends on (a resumed run must match it)."""

    split: str = 'alfred_train'
    trajectories: int = 1000
    sampled_poses: int = 8
    size: int = 128
    seed: int = 0
    appearance: str = 'varied'
    shard_trajectories: int = 10
    horizons: tuple[int, ...] = HORIZONS
    format_version: int = FORMAT_VERSION

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise ValueError(f'split {self.split!r} is not allowed; use one of {", ".join(SPLITS)}'
                             ' (ALFRED\'s withheld splits are never used)')


def plan_shards(config: DatasetConfig, n_refs: int) -> list[list[int]]:
    """Trajectory indices of every shard (evenly spread over the split, in order)."""
    chosen = select(n_refs, None, config.trajectories)
    k = config.shard_trajectories
    return [chosen[s:s + k] for s in range(0, len(chosen), k)]


def shard_arrays(recordings: list[tuple[int, dict[str, Any], Recording]]) -> dict[str, Any]:
    """The arrays of one shard from its trajectories' recordings (see the docs for each)."""
    arrays: dict[str, list[Any]] = {k: [] for k in (
        'rgb', 'ids', 'frame_group', 'frame_horizon', 'group_trajectory', 'group_cell',
        'group_rotation', 'group_source', 'group_expert_step', 'patch', 'seen')}
    meta, offset = [], 0
    for t, (index, facts, rec) in enumerate(recordings):
        arrays['rgb'] += rec.rgb
        arrays['ids'] += rec.ids
        arrays['frame_group'] += [g + offset for g in rec.frame_group]
        arrays['frame_horizon'] += rec.frame_horizon
        arrays['group_trajectory'] += [t] * len(rec.pose)
        arrays['group_cell'] += [p[:2] for p in rec.pose]
        arrays['group_rotation'] += [p[2] for p in rec.pose]
        arrays['group_source'] += rec.source
        arrays['group_expert_step'] += rec.expert_step
        arrays['patch'] += rec.patch
        arrays['seen'] += rec.seen
        offset += len(rec.pose)
        table = {str(i): [oid, otype, TYPE_INDEX[otype]] for i, (oid, otype) in
                 sorted(rec.table.items())}
        meta.append({**facts, 'index': index, 'replayed': rec.replayed, 'instances': table})
    dtypes = {'rgb': np.uint8, 'ids': np.uint16, 'frame_group': np.int32,
              'frame_horizon': np.int8, 'group_trajectory': np.int16, 'group_cell': np.int16,
              'group_rotation': np.int16, 'group_source': np.uint8,
              'group_expert_step': np.int16, 'patch': np.uint8, 'seen': np.bool_}
    out: dict[str, Any] = {k: np.array(v, dtype=dtypes[k]) for k, v in arrays.items()}
    out['trajectories'] = json.dumps(meta)
    return out


def render_shard(job: tuple[DatasetConfig, list[int], str | None, Path]) -> dict[str, Any]:
    """Record one shard's trajectories and write it (atomically); its index entry."""
    config, indices, directory, path = job
    provider = alfred_replica.provider(directory)
    refs = provider.trajectory_refs(config.split)
    sim = Simulator(SimConfig(width=config.size, height=config.size, appearance=config.appearance,
                              max_steps=10**6, max_failures=10**6))
    recordings = []
    for k in indices:
        traj = provider.store.trajectory(refs[k])
        spec = provider.trajectory_episode(traj, config.split, k, seed=config.seed)
        sim.reset_scene(spec.scene, config.split, k, config.seed, copy=False)
        actions = [(a.action, a.object_id) for a in spec.task.expert_actions]
        rec = record(sim, actions, config.sampled_poses, (config.split, k, config.seed))
        facts = {'task_id': traj['task_id'], 'floor_plan': traj['scene']['floor_plan'],
                 'task_type': traj['task_type'], 'expert_steps': len(actions)}
        recordings.append((k, facts, rec))
    arrays = shard_arrays(recordings)
    tmp = path.with_suffix('.tmp')
    with open(tmp, 'wb') as f:
        np.savez_compressed(f, **arrays)
    os.replace(tmp, path)
    return {'file': path.name, 'trajectories': indices, 'frames': len(arrays['rgb']),
            'groups': len(arrays['patch']), 'bytes': path.stat().st_size}


def _index_path(out: Path) -> Path:
    return out / 'index.json'


def load_index(out: Path, config: DatasetConfig) -> dict[str, Any]:
    """The index of a (partly) rendered dataset, or a fresh one; ValueError on another config."""
    path = _index_path(out)
    if not path.exists():
        return {'config': asdict(config), 'types': list(TYPE_NAMES),
                'map_channels': list(MAP_CHANNELS), 'shards': {}}
    index = json.loads(path.read_text())
    if index['config'] != json.loads(json.dumps(asdict(config))):
        raise ValueError(f'{path} was rendered with {index["config"]}; use another --out or '
                         'the same arguments to resume')
    return index


def write_index(out: Path, index: dict[str, Any]) -> None:
    shards = index['shards'].values()
    index['totals'] = {k: sum(s[k] for s in shards) for k in ('frames', 'groups', 'bytes')}
    index['totals']['shards'] = len(index['shards'])
    tmp = _index_path(out).with_suffix('.tmp')
    tmp.write_text(json.dumps(index, indent=1))
    os.replace(tmp, _index_path(out))


def render(config: DatasetConfig, out_root: Path, workers: int = 2,
           directory: str | None = None, progress: bool = True) -> dict[str, Any]:
    """Render (or finish rendering) a dataset; returns its index."""
    out = out_root / config.split
    out.mkdir(parents=True, exist_ok=True)
    index = load_index(out, config)
    refs = alfred_replica.provider(directory).trajectory_refs(config.split)
    plan = plan_shards(config, len(refs))
    jobs = [(config, indices, directory, out / f'shard_{s:05d}.npz')
            for s, indices in enumerate(plan)
            if f'shard_{s:05d}.npz' not in index['shards']
            or not (out / f'shard_{s:05d}.npz').exists()]
    bar = Progress(len(plan), f'dataset {config.split}', stream=None if progress else NullStream())
    bar.update(len(plan) - len(jobs))
    start = time.monotonic()
    for entry in _run(jobs, workers):
        index['shards'][entry['file']] = entry
        write_index(out, index)
        bar.update(1, f"{index['totals']['frames']} frames "
                      f"{index['totals']['bytes'] / 1e9:.2f} GB")
    bar.close()
    write_index(out, index)
    index['seconds'] = round(time.monotonic() - start, 1)
    return index


def _run(jobs: list[Any], workers: int) -> Iterator[dict[str, Any]]:
    if workers <= 1 or len(jobs) <= 1:
        yield from map(render_shard, jobs)
        return
    with multiprocessing.get_context('fork').Pool(workers) as pool:
        yield from pool.imap_unordered(render_shard, jobs)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='python -m amslam_sim.tools.perception_dataset',
                                description=__doc__.split('\n\n')[0])
    sub = p.add_subparsers(dest='command', required=True)
    r = sub.add_parser('render', help='render (or resume rendering) a dataset')
    i = sub.add_parser('info', help='print the index totals of a dataset')
    d = DatasetConfig()
    for c in (r, i):
        c.add_argument('--split', default=d.split, choices=SPLITS)
        c.add_argument('--out', type=Path, default=Path('data/perception'))
    r.add_argument('--trajectories', type=int, default=d.trajectories)
    r.add_argument('--sampled-poses', type=int, default=d.sampled_poses)
    r.add_argument('--size', type=int, default=d.size, help='frame size in pixels')
    r.add_argument('--seed', type=int, default=d.seed)
    r.add_argument('--appearance', default=d.appearance, choices=APPEARANCES)
    r.add_argument('--shard-trajectories', type=int, default=d.shard_trajectories)
    r.add_argument('--workers', type=int, default=2, help='processes (does not change the data)')
    r.add_argument('--data', default=None, help='ALFRED data directory')
    r.add_argument('--quiet', action='store_true', help='no progress bar')
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == 'info':
        index = json.loads(_index_path(args.out / args.split).read_text())
        print(json.dumps({'config': index['config'], 'totals': index.get('totals', {})},
                         indent=2))
        return 0
    config = DatasetConfig(args.split, args.trajectories, args.sampled_poses, args.size,
                           args.seed, args.appearance, args.shard_trajectories)
    try:
        index = render(config, args.out, args.workers, args.data, not args.quiet)
    except ValueError as error:
        print(f'perception_dataset: {error}', file=sys.stderr)
        return 2
    print(json.dumps({'out': str(args.out / args.split), 'totals': index['totals'],
                      'seconds': index['seconds']}, indent=2))
    return 0


__all__ = ['DatasetConfig', 'Shard', 'load_shard', 'main', 'render']

if __name__ == '__main__':
    sys.exit(main())
