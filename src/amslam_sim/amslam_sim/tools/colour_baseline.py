"""The colour-only baseline: how much of an object's type its colour gives away.

    python -m amslam_sim.tools.colour_baseline fit --appearance varied    # alfred_train frames
    python -m amslam_sim.tools.colour_baseline eval --appearance varied   # alfred_dev_unseen
    python -m amslam_sim.tools.colour_baseline report                     # fit + eval, both looks

Frames are rendered along ALFRED's expert trajectories in the replica (every ``--every``-th
frame of ``--trajectories`` trajectories spread evenly over the split, ``--size`` pixels square)
with the chosen appearance. ``fit`` counts, over alfred_train frames, which type each quantised
colour (32 levels per channel) shows most often (:mod:`amslam_sim.tools.colour_table`) and saves
the table (default ``data/colour_baseline/<appearance>.npz``, outside git); ``eval`` classifies
every pixel of alfred_dev_unseen frames by its colour alone and prints JSON: ``mean_iou`` over
the types present in the ground truth (also over large and small types), pixel accuracy, and
the IoU of every type. alfred_dev_unseen floor plans never enter the fit. Progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.objects import SMALL_TYPES, TYPE_NAMES
from amslam_common.progress import NullStream, Progress
from amslam_common.vocabulary import NAVIGATION_ACTIONS, is_large
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.replay import select
from amslam_sim.render.appearance import APPEARANCES
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.tools.colour_table import ColourCounts, Confusion, classify

FIT_SPLIT, EVAL_SPLIT = 'alfred_train', 'alfred_dev_unseen'
TYPE_INDEX = {name: k for k, name in enumerate(TYPE_NAMES)}


@dataclass(frozen=True)
class Sampling:
    """Which frames: ``trajectories`` spread evenly over the split, every ``every``-th frame of
    each (the frame before each expert action and the last), ``size`` x ``size`` pixels."""

    trajectories: int
    every: int = 2
    size: int = 128


FIT_SAMPLING = Sampling(160)
EVAL_SAMPLING = Sampling(80)


def type_image(sim: Simulator, ids: np.ndarray, lookup: dict[int, int]) -> np.ndarray:
    """int16 [H, W]: the type index (in TYPE_NAMES) of every pixel of an instance-id image."""
    table = sim.instance_table()
    for iid in np.unique(ids):
        if int(iid) not in lookup:
            lookup[int(iid)] = TYPE_INDEX[table[int(iid)].object_type]
    lut = np.zeros(max(lookup) + 1, dtype=np.int16)
    lut[list(lookup)] = list(lookup.values())
    return lut[ids]


def expert_frames(split: str, sampling: Sampling, appearance: str,
                  directory: str | None = None,
                  progress: bool = True) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """(rgb uint8 [S, S, 3], type indices int16 [S, S]) along the expert trajectories of a split;
    the replay stops at a trajectory's first failed action."""
    provider = alfred_replica.provider(directory)
    refs = provider.trajectory_refs(split)
    chosen = select(len(refs), None, sampling.trajectories)
    sim = Simulator(SimConfig(width=sampling.size, height=sampling.size, appearance=appearance))
    bar = Progress(len(chosen), f'{split} {appearance}',
                   stream=None if progress else NullStream())
    for k in chosen:
        spec = provider.trajectory_episode(provider.store.trajectory(refs[k]), split, k)
        sim.reset_scene(spec.scene, split, k, copy=False)
        lookup: dict[int, int] = {}
        for t, act in enumerate((*spec.task.expert_actions, None)):
            if t % sampling.every == 0:
                obs = sim.observe()
                yield obs.rgb, type_image(sim, obs.instance_ids, lookup)
            if act is None or not _step(sim, act.action, act.object_id):
                break
        bar.update(1)
    bar.close()


def _step(sim: Simulator, action: str, object_id: str) -> bool:
    if action in NAVIGATION_ACTIONS:
        return sim.step(action).success
    if object_id not in sim.scene.objects:
        return False
    mask = sim.object_mask(object_id)
    return bool(mask.any()) and sim.step(action, mask).success


def fit(appearance: str, sampling: Sampling = FIT_SAMPLING, directory: str | None = None,
        progress: bool = True) -> tuple[np.ndarray, dict[str, Any]]:
    """(table int16 [32768], facts): the colour table of alfred_train frames."""
    counts, frames, start = ColourCounts(len(TYPE_NAMES)), 0, time.monotonic()
    for rgb, types in expert_frames(FIT_SPLIT, sampling, appearance, directory, progress):
        counts.add(rgb, types)
        frames += 1
    table = counts.table()
    facts = {'split': FIT_SPLIT, 'appearance': appearance, 'frames': frames,
             'trajectories': sampling.trajectories, 'every': sampling.every,
             'size': sampling.size, 'bins_seen': int((table >= 0).sum()),
             'seconds': round(time.monotonic() - start, 1)}
    return table, facts


def evaluate(table: np.ndarray, appearance: str, sampling: Sampling = EVAL_SAMPLING,
             directory: str | None = None, progress: bool = True) -> dict[str, Any]:
    """The table's mean IoU over types (and per type) on alfred_dev_unseen frames."""
    conf, frames, start = Confusion(len(TYPE_NAMES)), 0, time.monotonic()
    for rgb, types in expert_frames(EVAL_SPLIT, sampling, appearance, directory, progress):
        conf.add(types, classify(table, rgb))
        frames += 1
    iou = {TYPE_NAMES[t]: v for t, v in conf.iou().items()}
    small = set(SMALL_TYPES)

    def mean(names: list[str]) -> float | None:
        return round(float(np.mean([iou[n] for n in names])), 4) if names else None

    return {
        'split': EVAL_SPLIT, 'appearance': appearance, 'frames': frames,
        'trajectories': sampling.trajectories, 'every': sampling.every, 'size': sampling.size,
        'mean_iou': mean(list(iou)), 'types': len(iou),
        'mean_iou_large': mean([n for n in iou if is_large(n)]),
        'mean_iou_small': mean([n for n in iou if n in small]),
        'pixel_accuracy': round(conf.pixel_accuracy(), 4),
        'per_type': {n: round(v, 4) for n, v in sorted(iou.items(), key=lambda kv: -kv[1])},
        'seconds': round(time.monotonic() - start, 1),
    }


def default_table_path(appearance: str) -> Path:
    return Path('data') / 'colour_baseline' / f'{appearance}.npz'


def save(path: Path, table: np.ndarray, facts: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, table=table, types=np.array(TYPE_NAMES),
                        facts=json.dumps(facts))


def load(path: Path) -> np.ndarray:
    """The table saved by ``fit``; raises ValueError when it was made for other type names."""
    with np.load(path) as data:
        if tuple(data['types']) != TYPE_NAMES:
            raise ValueError(f'{path}: fitted for another type vocabulary; fit it again')
        return data['table']


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='python -m amslam_sim.tools.colour_baseline',
                                description=__doc__.split('\n\n')[0])
    sub = p.add_subparsers(dest='command', required=True)
    for name in ('fit', 'eval', 'report'):
        c = sub.add_parser(name)
        if name != 'report':
            c.add_argument('--appearance', choices=APPEARANCES, default='varied')
            c.add_argument('--table', type=Path, default=None,
                           help='table file (default data/colour_baseline/<appearance>.npz)')
        c.add_argument('--trajectories', type=int, default=None,
                       help='trajectories to render (fit: 160 of alfred_train, eval: 80 of '
                       'alfred_dev_unseen; report: both scaled by this / 160)')
        c.add_argument('--every', type=int, default=2, help='every n-th frame of a trajectory')
        c.add_argument('--size', type=int, default=128, help='frame size in pixels')
        c.add_argument('--data', default=None, help='ALFRED data directory')
        c.add_argument('--quiet', action='store_true', help='no progress bar')
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    progress = not args.quiet

    def sampling(default: Sampling, n: int | None) -> Sampling:
        return Sampling(n or default.trajectories, args.every, args.size)

    if args.command == 'fit':
        table, facts = fit(args.appearance, sampling(FIT_SAMPLING, args.trajectories),
                           args.data, progress)
        path = args.table or default_table_path(args.appearance)
        save(path, table, facts)
        out: dict[str, Any] = {**facts, 'table': str(path)}
    elif args.command == 'eval':
        table = load(args.table or default_table_path(args.appearance))
        out = evaluate(table, args.appearance, sampling(EVAL_SAMPLING, args.trajectories),
                       args.data, progress)
    else:
        scale = (args.trajectories or FIT_SAMPLING.trajectories) / FIT_SAMPLING.trajectories
        fit_s = sampling(FIT_SAMPLING, max(1, round(FIT_SAMPLING.trajectories * scale)))
        eval_s = sampling(EVAL_SAMPLING, max(1, round(EVAL_SAMPLING.trajectories * scale)))
        out = {}
        for appearance in ('flat', 'varied'):
            table, facts = fit(appearance, fit_s, args.data, progress)
            out[appearance] = {'fit': facts,
                               **evaluate(table, appearance, eval_s, args.data, progress)}
        out['summary'] = {a: out[a]['mean_iou'] for a in ('flat', 'varied')}
    json.dump(out, sys.stdout, indent=2)
    sys.stdout.write('\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
