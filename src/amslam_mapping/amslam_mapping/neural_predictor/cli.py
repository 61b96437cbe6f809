"""Command line: ``python -m amslam_mapping.neural_predictor train``.

    train [--data data/perception] [--out CHECKPOINT.pt] [--device cpu|cuda] [--threads 1]
          [--cache data/neural_slam_cache] [--shards N] [--set key=value ...]

``train`` reads alfred_train's pose groups, holds out the validation floor plans
(:func:`~.data.is_validation_floor_plan`) to choose the kept state, and writes the checkpoint
with its sidecar JSON (default: the shipped ``checkpoints/local_map_cnn.pt``). It reads the
rendered dataset only and runs no simulator, so it no longer records the fixed development
sample: ``python -m amslam_learning.local_map sample --checkpoint CHECKPOINT.pt`` renders it
and writes its figures into the sidecar (``fixed_sample``) afterwards.

The figures measured in the simulator moved with it: ``eval`` is now
``python -m amslam_learning.local_map eval`` (same options); given here it prints that and
exits 2.
"""

from __future__ import annotations

import argparse
import json
import platform
import shlex
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import torch

from amslam_common.perception_shards import RENDER_COMMAND
from amslam_common.progress import NullStream, Progress

from . import checkpoint
from .data import (
    VALIDATION_MODULUS,
    is_validation_floor_plan,
    load_groups,
    shard_paths,
    split_train_validation,
)
from .model import LocalMapNet, ModelConfig, count_parameters
from .training import TrainSettings, fit

TRAIN_SPLIT = 'alfred_train'
DEFAULT_CACHE = Path('data/neural_slam_cache')


def parse_value(text: str) -> Any:
    """``3`` -> int, ``0.5`` -> float, ``true``/``false`` -> bool, ``1,2`` -> tuple, else str."""
    if text.lower() in ('true', 'false'):
        return text.lower() == 'true'
    if ',' in text:
        return tuple(parse_value(t) for t in text.split(',') if t)
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def apply_overrides(settings: TrainSettings, config: ModelConfig, items: Sequence[str]
                    ) -> tuple[TrainSettings, ModelConfig]:
    """``key=value`` (TrainSettings) and ``model.key=value`` (ModelConfig); unknown keys raise."""
    train: dict[str, Any] = {}
    model: dict[str, Any] = {}
    train_keys = {f.name for f in fields(TrainSettings)}
    model_keys = {f.name for f in fields(ModelConfig)}
    tuples = {f.name for f in fields(ModelConfig) if isinstance(f.default, tuple)}
    for item in items:
        key, sep, text = item.partition('=')
        if not sep:
            raise ValueError(f'--set expects key=value, got {item!r}')
        if key.startswith('model.') and key[6:] in model_keys:
            value = parse_value(text)
            if key[6:] in tuples and not isinstance(value, tuple):  # '' -> (), 5 -> (5,)
                value = (value,) if text else ()
            model[key[6:]] = value
        elif key in train_keys:
            train[key] = parse_value(text)
        else:
            raise ValueError(f'unknown setting {key!r}; known: {sorted(train_keys)} or '
                             f'model.<{"|".join(sorted(model_keys))}>')
    return replace(settings, **train), replace(config, **model)


def _git_commit() -> str | None:
    try:
        out = subprocess.run(['git', 'rev-parse', 'HEAD'], capture_output=True, text=True,
                             cwd=Path(__file__).parent, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _device(name: str) -> torch.device:
    if name == 'cuda' and not torch.cuda.is_available():
        raise SystemExit('--device cuda: no CUDA device here')
    return torch.device(name)


def _load(split_dir: Path, cache: Path | None, config: ModelConfig, shards: int | None,
          quiet: bool) -> Any:
    paths = shard_paths(split_dir, shards)
    if not paths:
        raise SystemExit(f'no finished shards in {split_dir} (render the perception dataset: '
                         f'{RENDER_COMMAND})')
    bar = Progress(len(paths), f'reading {split_dir.name}',
                   stream=NullStream() if quiet else None)
    groups = load_groups(paths, cache / split_dir.name if cache else None, config.image_size,
                         config.horizons, on_shard=lambda n: bar.update(1, f'{n} groups'))
    bar.close()
    return groups, paths


def train(args: argparse.Namespace) -> int:
    started = time.time()
    torch.set_num_threads(args.threads)
    settings, config = apply_overrides(TrainSettings(), ModelConfig(), args.set)
    device = _device(args.device)
    cache = None if args.no_cache else args.cache
    split_dir = args.data / TRAIN_SPLIT
    groups, paths = _load(split_dir, cache, config, args.shards, args.quiet)
    train_rows, val_rows = split_train_validation(groups)
    held = sorted(n for n in groups.floor_plans if is_validation_floor_plan(n))
    log = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
    log(f'{len(train_rows)} training groups, {len(val_rows)} validation groups '
        f'({len(held)} held-out floor plans), {len(paths)} shards')
    torch.manual_seed(settings.seed)
    model = LocalMapNet(config)
    result = fit(model, groups, train_rows, val_rows, settings, device, not args.quiet, log)
    index = json.loads((split_dir / 'index.json').read_text())
    sidecar: dict[str, Any] = {
        'command': 'python -m amslam_mapping.neural_predictor ' + shlex.join(sys.argv[1:]),
        'model': 'the Neural SLAM local-map CNN (docs/neural_slam.md)',
        'data': {'split': TRAIN_SPLIT, 'folder': str(split_dir), 'config': index['config'],
                 'shards': len(paths), 'groups': len(groups), 'training_groups': len(train_rows),
                 'validation_groups': len(val_rows),
                 'validation_floor_plans': held,
                 'validation_rule': f'sha256(floor_plan)[:8] % {VALIDATION_MODULUS} == 0'},
        'seed': settings.seed,
        'settings': settings.to_dict(),
        'model_config': config.to_dict(),
        'parameters': count_parameters(model),
        'kept': {k: v for k, v in result.best.items() if k != 'validation'},
        'validation_metrics': result.best.get('validation'),
        'history': [{k: v for k, v in h.items() if k != 'validation'} for h in result.history],
        'time': {'training_s': round(result.seconds, 1),
                 'total_s': round(time.time() - started, 1), 'steps': result.steps,
                 'finished': time.strftime('%Y-%m-%dT%H:%M:%S%z')},
        'machine': {'device': str(device), 'torch_threads': args.threads,
                    'torch': torch.__version__, 'python': platform.python_version()},
        'git_commit': _git_commit(),
    }
    checkpoint.save(args.out, model, result.state_dict, sidecar)
    print(json.dumps({'checkpoint': str(args.out), 'kept': sidecar['kept'],
                      'time': sidecar['time']}, indent=1))
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='python -m amslam_mapping.neural_predictor',
                                description=__doc__.split('\n\n')[0])
    sub = p.add_subparsers(dest='command', required=True)
    t = sub.add_parser('train', help='train the local-map CNN')
    t.add_argument('--data', type=Path, default=Path('data/perception'),
                   help='the perception dataset folder')
    t.add_argument('--cache', type=Path, default=DEFAULT_CACHE,
                   help='resized pose groups are cached here')
    t.add_argument('--no-cache', action='store_true')
    t.add_argument('--device', default='cpu', choices=('cpu', 'cuda'))
    t.add_argument('--threads', type=int, default=1,
                   help='torch threads (1: the machine is shared)')
    t.add_argument('--shards', type=int, default=None, help='only the first N shards')
    t.add_argument('--quiet', action='store_true', help='no progress bars')
    t.add_argument('--out', type=Path, default=checkpoint.DEFAULT_CHECKPOINT)
    t.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                   help='a TrainSettings field, or model.<field> of ModelConfig')
    return p


MOVED = {'eval': 'python -m amslam_learning.local_map eval'}
"""Subcommands that run the simulator, and where they are now."""


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in MOVED:
        print(f'python -m amslam_mapping.neural_predictor {argv[0]}: moved (it runs the '
              f'simulator); use: {MOVED[argv[0]]} (same options)', file=sys.stderr)
        return 2
    return train(parser().parse_args(argv))
