"""Command line: ``python -m amslam_mapping.segmenter train|calibrate|eval|sample``.

    train  [--dataset data/perception/alfred_train] [--out CHECKPOINT.pt] [--device cpu|cuda]
           [--threads 1] [--steps N] [--max-minutes M] [--batch B] [--every K] [--seed S]
           [--init CHECKPOINT.pt]
    calibrate --checkpoint PATH --out CHECKPOINT.pt [--dataset data/perception/alfred_train]
    eval   [--checkpoint PATH] [--dataset data/perception/alfred_dev_unseen] [--every K]
           [--plot PNG] [--json FILE]
    sample [--dataset data/perception/alfred_dev_unseen] --frames N --out FILE.npz

``train`` trains on the alfred_train floor plans except :data:`~.data.VALIDATION_FLOOR_PLANS`,
chooses the checkpoint and fits the calibration on those, and writes the checkpoint (default:
the shipped one) with a sidecar JSON beside it (command, data, settings, seed, metrics, time).
``calibrate`` fits a checkpoint's confidence calibration again on the same held-out floor plans
(the network unchanged; for a checkpoint of an earlier calibration's features) and writes it
with its sidecar updated. ``eval`` prints one JSON object (AP50, mIoU, per-type table,
calibration). ``sample`` writes a small fixed sample of frames (rgb, ids, classes) for the
tests.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from . import data as seg_data
from .evaluation import evaluate
from .inference import (
    SHIPPED_CHECKPOINT,
    Segmenter,
    checkpoint_path,
    load_network,
    save_checkpoint,
)
from .plots import reliability_png
from .postprocess import FEATURES, PRIOR_CALIBRATION
from .training import TrainSettings, calibrate, train

TRAIN_DATASET = Path('data/perception/alfred_train')
DEV_DATASET = Path('data/perception/alfred_dev_unseen')
WITHHELD = ('valid_unseen', 'test', 'tests_')


def _threads(n: int) -> None:
    torch.set_num_threads(max(1, n))


def _command(argv: list[str] | None) -> str:
    args = sys.argv[1:] if argv is None else argv
    return 'python -m amslam_mapping.segmenter ' + ' '.join(args)


def cmd_train(args: argparse.Namespace, argv: list[str] | None) -> int:
    _threads(args.threads)
    started, cpu_started = time.monotonic(), time.process_time()
    settings = TrainSettings(steps=args.steps, max_minutes=args.max_minutes, clock=args.clock,
                             max_wall_minutes=args.max_wall_minutes, batch=args.batch,
                             crop=args.crop, lr=args.lr, seed=args.seed)
    out = sys.stderr
    # the shards finished now (a render may still be adding some): the same for both subsets
    shards = len(seg_data.shard_paths(args.dataset))
    if args.limit_shards is not None:
        shards = min(shards, args.limit_shards)
    frames = seg_data.load_frames(args.dataset, 'train', every=args.every, limit_shards=shards,
                                  stream=out)
    validation = seg_data.load_frames(args.dataset, 'validation', every=args.validation_every,
                                      keep_ids=True, limit_shards=shards, stream=out)
    if not len(frames) or not len(validation):
        print(f'no frames: {len(frames)} train, {len(validation)} validation', file=sys.stderr)
        return 1
    load_s = time.monotonic() - started
    print(f'{len(frames)} training frames, {len(validation)} validation frames '
          f'({load_s:.0f} s)', file=sys.stderr)
    init = None
    if args.init:
        start_from = Segmenter.load(args.init).net
        if start_from.config.widths != settings.widths:
            raise SystemExit(f'--init {args.init}: widths {start_from.config.widths}, not '
                             f'{settings.widths}')
        init = start_from.state_dict()
    result = train(frames, validation, settings, args.device, stream=out, init=init)
    total_s = time.monotonic() - started
    summary = {k: v for k, v in result.validation.items() if k != 'per_type'}
    sidecar: dict[str, Any] = {
        'command': _command(argv),
        'data': {**seg_data.describe(args.dataset, shards),
                 'training_frames': len(frames), 'validation_frames': len(validation),
                 'every': args.every, 'validation_every': args.validation_every,
                 'validation_floor_plans': sorted(seg_data.VALIDATION_FLOOR_PLANS)},
        'seed': args.seed, 'settings': settings.to_dict(), 'init': args.init or None,
        'model': {**result.net.config.to_dict(), 'parameters': result.net.n_parameters()},
        'training': {'steps': result.steps, 'images': result.images,
                     'history': result.history},
        'calibration': _rounded(result.calibration),
        'metrics': {'validation (held-out train floor plans)': summary},
        'time': {'load_s': round(load_s, 1), 'train_s': result.seconds,
                 'train_clock': settings.clock, 'train_wall_s': result.wall_seconds,
                 'total_wall_s': round(total_s, 1),
                 'total_cpu_s': round(time.process_time() - cpu_started, 1), 'device': args.device,
                 'threads': torch.get_num_threads(), 'torch': torch.__version__,
                 'machine': platform.machine()},
    }
    save_checkpoint(args.out, result.net, result.calibration,
                    {'settings': settings.to_dict(), 'command': sidecar['command']})
    sidecar['checkpoint_bytes'] = args.out.stat().st_size
    args.out.with_suffix('.json').write_text(json.dumps(sidecar, indent=1) + '\n')
    print(json.dumps(summary, indent=1))
    print(f'wrote {args.out} and {args.out.with_suffix(".json")} ({total_s / 60:.1f} min)',
          file=sys.stderr)
    return 0


def _rounded(weights: np.ndarray) -> list[list[float]]:
    return [[round(float(w), 5) for w in row] for row in np.asarray(weights)]


def cmd_calibrate(args: argparse.Namespace, argv: list[str] | None) -> int:
    _threads(args.threads)
    started = time.monotonic()
    source = checkpoint_path(args.checkpoint or None)
    net, payload = load_network(source)
    validation = seg_data.load_frames(args.dataset, 'validation', every=args.validation_every,
                                      keep_ids=True, stream=sys.stderr)
    if not len(validation):
        print(f'{args.dataset}: no frames of the held-out floor plans', file=sys.stderr)
        return 1
    weights, acc = calibrate(Segmenter(net, PRIOR_CALIBRATION), validation, sys.stderr)
    report = acc.report()
    summary = {k: v for k, v in report.items() if k != 'per_type'}
    side_in = source.with_suffix('.json')
    sidecar: dict[str, Any] = json.loads(side_in.read_text()) if side_in.is_file() else {}
    sidecar['calibration'] = _rounded(weights)
    sidecar.setdefault('metrics', {})['validation (held-out train floor plans)'] = summary
    sidecar['recalibration'] = {
        'command': 'python -m amslam_mapping.segmenter ' + ' '.join(
            sys.argv[1:] if argv is None else argv),
        'from': str(source), 'features': list(FEATURES),
        'validation_frames': len(validation), 'validation_every': args.validation_every,
        'seconds': round(time.monotonic() - started, 1)}
    save_checkpoint(args.out, net, weights, payload.get('extra'))
    sidecar['checkpoint_bytes'] = args.out.stat().st_size
    args.out.with_suffix('.json').write_text(json.dumps(sidecar, indent=1) + '\n')
    print(json.dumps(summary, indent=1))
    print(f'wrote {args.out} and {args.out.with_suffix(".json")}', file=sys.stderr)
    return 0


def _refuse_withheld(dataset: Path) -> None:
    name = dataset.name.lower()
    if any(w in name for w in WITHHELD):
        raise SystemExit(f'{dataset}: ALFRED\'s withheld splits are never used')


def cmd_eval(args: argparse.Namespace) -> int:
    _threads(args.threads)
    _refuse_withheld(args.dataset)
    segmenter = Segmenter.load(args.checkpoint or None)
    frames = seg_data.load_frames(args.dataset, args.subset, every=args.every, keep_ids=True,
                                  limit_shards=args.limit_shards, stream=sys.stderr)
    start = time.monotonic()
    report = evaluate(segmenter, frames, stream=sys.stderr).report()
    out = {'checkpoint': str(checkpoint_path(args.checkpoint or None)),
           'dataset': seg_data.describe(args.dataset, args.limit_shards), 'subset': args.subset,
           'every': args.every, 'seconds': round(time.monotonic() - start, 1), **report}
    text = json.dumps(out, indent=1)
    print(text)
    if args.json:
        args.json.write_text(text + '\n')
    if args.plot:
        reliability_png(report['calibration'], args.plot,
                        f'segmenter on {args.dataset.name}, {report["frames"]} frames')
        print(f'wrote {args.plot}', file=sys.stderr)
    return 0


def cmd_sample(args: argparse.Namespace) -> int:
    _refuse_withheld(args.dataset)
    frames = seg_data.load_frames(args.dataset, 'all', every=1, keep_ids=True,
                                  limit_shards=args.limit_shards, stream=sys.stderr)
    pick = np.linspace(0, len(frames) - 1, args.frames).round().astype(np.int64)
    assert frames.ids is not None
    np.savez_compressed(args.out, rgb=frames.rgb[pick], ids=frames.ids[pick],
                        targets=frames.targets[pick],
                        floor_plans=np.array([frames.floor_plans[i] for i in pick]))
    print(f'wrote {args.out}: {len(pick)} frames, {args.out.stat().st_size} bytes',
          file=sys.stderr)
    return 0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='python -m amslam_mapping.segmenter',
                                description='the learned instance segmenter')
    sub = p.add_subparsers(dest='command', required=True)
    t = sub.add_parser('train', help='train on alfred_train (held-out floor plans for choosing)')
    t.add_argument('--dataset', type=Path, default=TRAIN_DATASET)
    t.add_argument('--out', type=Path, default=SHIPPED_CHECKPOINT)
    t.add_argument('--device', default='cpu', help='cpu (default) or cuda')
    t.add_argument('--threads', type=int, default=1,
                   help='torch CPU threads (1 by default: the machine is shared)')
    d = TrainSettings()
    t.add_argument('--steps', type=int, default=d.steps)
    t.add_argument('--max-minutes', type=float, default=d.max_minutes,
                   help='the optimisation budget on --clock; loading and calibration come on top')
    t.add_argument('--clock', default=d.clock, choices=('cpu', 'wall'),
                   help="cpu: the process's CPU time (a shared machine's load does not shorten "
                   'the run); wall: wall-clock time')
    t.add_argument('--max-wall-minutes', type=float, default=d.max_wall_minutes)
    t.add_argument('--crop', type=int, default=d.crop, help='training window (0: whole frames)')
    t.add_argument('--batch', type=int, default=d.batch)
    t.add_argument('--lr', type=float, default=d.lr)
    t.add_argument('--every', type=int, default=3, help='every K-th training frame')
    t.add_argument('--validation-every', type=int, default=2)
    t.add_argument('--limit-shards', type=int, default=None)
    t.add_argument('--seed', type=int, default=0)
    t.add_argument('--init', default='', help='start from the weights of this checkpoint '
                   "(a warm start; '': random)")
    c = sub.add_parser('calibrate', help="fit a checkpoint's confidence calibration again on "
                       'the held-out train floor plans')
    c.add_argument('--checkpoint', default='', help="'' (default): the shipped checkpoint")
    c.add_argument('--out', type=Path, required=True)
    c.add_argument('--dataset', type=Path, default=TRAIN_DATASET)
    c.add_argument('--validation-every', type=int, default=2)
    c.add_argument('--threads', type=int, default=1)
    e = sub.add_parser('eval', help='metrics on held-out frames (alfred_dev_unseen)')
    e.add_argument('--checkpoint', default='', help="'' (default): the shipped checkpoint")
    e.add_argument('--dataset', type=Path, default=DEV_DATASET)
    e.add_argument('--subset', default='all', choices=seg_data.SUBSETS)
    e.add_argument('--every', type=int, default=4, help='every K-th frame')
    e.add_argument('--limit-shards', type=int, default=None)
    e.add_argument('--threads', type=int, default=1)
    e.add_argument('--json', type=Path, default=None, help='also write the JSON here')
    e.add_argument('--plot', type=Path, default=None, help='reliability diagram PNG')
    s = sub.add_parser('sample', help='a small fixed sample of frames for the tests')
    s.add_argument('--dataset', type=Path, default=DEV_DATASET)
    s.add_argument('--frames', type=int, default=20)
    s.add_argument('--limit-shards', type=int, default=None)
    s.add_argument('--out', type=Path, required=True)
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == 'train':
        return cmd_train(args, argv)
    if args.command == 'calibrate':
        return cmd_calibrate(args, argv)
    if args.command == 'eval':
        return cmd_eval(args)
    return cmd_sample(args)
