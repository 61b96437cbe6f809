"""Command line: ``python -m amslam_interaction.task_reader train|eval|scene-alternatives``.

    train [--out DIR] [--epochs 8] [--seed 0] [--threads 1] [--limit N]
    eval  (--split S | --data FILE.jsonl.gz) [--checkpoint-dir DIR] [--parsers-dir DIR]
    scene-alternatives [--checkpoint-dir DIR] [--max-count 8] [--coverage 0.9] [--limit N]

``train`` fits on alfred_train without the held-out floor plans of
:data:`.training.TUNE_FLOOR_PLANS`, chooses on those plans, and writes ``task_reader.{pt,json}``
(default: next to the parsers' checkpoints). ``eval`` prints one JSON object: the task reader's
per-task accuracy of the whole subgoal sequence under ``task_reader``, the per-instruction
parsers' on the same tasks under ``parsers``. ``scene-alternatives`` chooses the floor of the
scene alternatives on the tune floor plans (``.training.choose_scene_floor``) and writes it into
the checkpoint's sidecar (``train`` does it too).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch

from ..parsers import alfred_data
from ..parsers.cli import _git_commit
from ..parsers.inference import load_parsers
from ..parsers.tokenizer import Vocabulary
from . import checkpoint
from .constraints import Constraints
from .evaluation import GoldTask, compare, gold_tasks, parser_readings, reader_verdicts
from .evidence import task_evidence
from .goal_model import head_classes
from .reader import SceneAlternatives, TaskReader
from .training import (
    TUNE_FLOOR_PLANS,
    GoalTrainSettings,
    build_bank,
    build_pools,
    choose_scene_floor,
    fit_goal_model,
    goal_examples,
    split_fit_tune,
    tune_weights,
)

TRAIN_SPLIT = 'alfred_train'
VOCAB_MIN_COUNT = 2
FIXED_SAMPLE_STRIDE = 50  # every 50th task of the tune plans, in file order


def _log(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _pairs_list(pairs: dict[int, tuple[str, str]]) -> list[list[Any]]:
    return [[i, t, c] for i, (t, c) in sorted(pairs.items())]


def fixed_sample(reader: TaskReader, tasks: Sequence[GoldTask]) -> dict[str, Any]:
    """The tasks of the fixed sample, their labels and this reader's readings of them."""
    sample = [t for t in tasks if t.goal][::FIXED_SAMPLE_STRIDE]
    readings = reader.read_batch([(t.goal, t.instructions) for t in sample])
    verdicts = reader_verdicts(readings, sample)
    theirs = parser_readings(reader.parser, sample)
    rows = [{'task_id': t.task_id, 'annotation': t.annotation, 'goal': t.goal,
             'instructions': list(t.instructions), 'types': list(t.types),
             'pairs': _pairs_list(dict(t.pairs)),
             'read_types': [s.type for s in r.subgoals],
             'read_pairs': _pairs_list(r.label_pairs)}
            for t, r in zip(sample, readings, strict=True)]
    parser_right = [list(t.types) == types and all(p.get(i) == v for i, v in t.pairs.items())
                    for t, (types, p) in zip(sample, theirs, strict=True)]
    return {'from': f'tune floor plans, every {FIXED_SAMPLE_STRIDE}th task with a goal text',
            'n': len(rows), 'task_accuracy': round(sum(v.right for v in verdicts) / len(rows), 4),
            'parsers_task_accuracy': round(sum(parser_right) / len(rows), 4), 'tasks': rows}


def _fit_tune(limit: int) -> tuple[list[Any], list[Any]]:
    """alfred_train's (fit, tune) trajectories; about ``limit`` of them, strided (0: all)."""
    trajs = alfred_data.load(split=TRAIN_SPLIT)
    if limit:
        trajs = trajs[::max(1, len(trajs) // limit)]
    return split_fit_tune(trajs)


def train(args: argparse.Namespace) -> dict[str, Any]:
    start = time.monotonic()
    torch.set_num_threads(args.threads)
    fit, tune = _fit_tune(args.limit)
    _log(f'{len(fit)} fit and {len(tune)} tune trajectories ({time.monotonic() - start:.0f} s)')
    bank, coverage = build_bank(fit)
    consts = alfred_data.constants()
    train_ex, tune_ex = goal_examples(fit), goal_examples(tune)
    vocab = Vocabulary.build([g for g, _ in train_ex], VOCAB_MIN_COUNT)
    settings = GoalTrainSettings(epochs=args.epochs, seed=args.seed, threads=args.threads)
    goal_model, info = fit_goal_model(train_ex, tune_ex, vocab, head_classes(consts['OBJECTS']),
                                      settings)
    checkpoint.round_trip_float16(goal_model.net)
    parser = load_parsers(args.parsers_dir)
    torch.set_num_threads(args.threads)
    reader = TaskReader(parser, goal_model, bank, Constraints.from_constants(consts))
    tasks = gold_tasks(tune)
    tasks = [t for t in tasks if t.goal]
    evidence = task_evidence(parser, [list(t.instructions) for t in tasks])
    goals = goal_model.log_probs([t.goal for t in tasks])
    pools = build_pools(reader, tasks, evidence, goals)
    reader.weights, weight_history = tune_weights(pools, log=_log)
    scene = choose_scene_floor(tasks, evidence)
    reader.scene = SceneAlternatives(scene['floor'], scene['max_count'])
    tune_metrics = compare(reader, tasks)
    sidecar = {
        'command': 'python -m amslam_interaction.task_reader ' + ' '.join(args.argv),
        'git_commit': _git_commit(),
        'torch_version': torch.__version__,
        'seed': args.seed,
        'data': {'train_split': TRAIN_SPLIT, 'tune_floor_plans': list(TUNE_FLOOR_PLANS),
                 'fit_trajectories': len(fit), 'tune_trajectories': len(tune),
                 'tune_tasks': len(tasks), 'limit': args.limit,
                 'never_read': 'alfred_dev_unseen, ALFRED valid_unseen and test',
                 **{f'source_{k}': v for k, v in
                    alfred_data.source_description(TRAIN_SPLIT, None).items()}},
        'parsers': {'directory': str(args.parsers_dir or 'shipped'),
                    'sha256': checkpoint.parser_hashes(args.parsers_dir)},
        'template_coverage': coverage,
        'goal_model_training': info,
        'weight_tuning': {'history': weight_history, 'pooled_readings':
                          sum(len(p.features) for p in pools)},
        'metrics': {'tune': tune_metrics},
        'fixed_sample': fixed_sample(reader, tasks),
        'scene_alternatives': scene,
        'total_seconds': round(time.monotonic() - start, 1),
    }
    out = Path(args.out) if args.out else checkpoint.DEFAULT_DIR
    checkpoint.save(out, reader, sidecar)
    return {'out': str(out), 'total_seconds': sidecar['total_seconds'],
            'goal_model_seconds': info['train_seconds'], 'best_epoch': info['best_epoch'],
            'weights': reader.weights.to_dict(), 'tune': tune_metrics,
            'fixed_sample_task_accuracy': sidecar['fixed_sample']['task_accuracy']}


def evaluate(args: argparse.Namespace) -> dict[str, Any]:
    start = time.monotonic()
    trajs = alfred_data.load(split=args.split, data=args.data)
    parser = load_parsers(args.parsers_dir)
    reader = checkpoint.load_task_reader(args.checkpoint_dir, parser)
    tasks = gold_tasks(trajs)
    source = {'split': args.split} if args.split else {'data': str(args.data)}
    result = {**source, 'trajectories': len(trajs), **compare(reader, tasks)}
    result['checkpoint_dir'] = str(args.checkpoint_dir or checkpoint.DEFAULT_DIR)
    result['seconds'] = round(time.monotonic() - start, 1)
    return result


def scene_alternatives(args: argparse.Namespace) -> dict[str, Any]:
    """Choose the scene alternatives' floor on the tune floor plans; write it into the
    checkpoint's sidecar."""
    start = time.monotonic()
    torch.set_num_threads(args.threads)
    _, tune = _fit_tune(args.limit)
    tasks = [t for t in gold_tasks(tune) if t.goal]
    parser = load_parsers(args.parsers_dir)
    _log(f'{len(tasks)} tune tasks: the target parser on their instructions')
    evidence = task_evidence(parser, [list(t.instructions) for t in tasks])
    scene = choose_scene_floor(tasks, evidence, args.max_count, args.coverage)
    scene.update({'command': 'python -m amslam_interaction.task_reader ' + ' '.join(args.argv),
                  'git_commit': _git_commit(), 'tune_tasks': len(tasks), 'limit': args.limit,
                  'seconds': round(time.monotonic() - start, 1)})
    directory = Path(args.checkpoint_dir) if args.checkpoint_dir else checkpoint.DEFAULT_DIR
    meta = checkpoint.read_sidecar(directory)
    meta['scene_alternatives'] = scene
    side = directory / f'{checkpoint.NAME}.json'
    side.write_text(json.dumps(meta, indent=1) + '\n')
    return {'out': str(side), **scene}


def build_parser() -> argparse.ArgumentParser:
    cli = argparse.ArgumentParser(prog='python -m amslam_interaction.task_reader',
                                  description=__doc__.split('\n')[0])
    sub = cli.add_subparsers(dest='command', required=True)
    tr = sub.add_parser('train', help='train the goal model and tune the weights (CPU)')
    tr.add_argument('--out', help=f'checkpoint directory (default {checkpoint.DEFAULT_DIR})')
    tr.add_argument('--epochs', type=int, default=8)
    tr.add_argument('--seed', type=int, default=0)
    tr.add_argument('--threads', type=int, default=1)
    tr.add_argument('--limit', type=int, default=0,
                    help='about N trajectories, strided over alfred_train (smoke runs)')
    tr.add_argument('--parsers-dir', help='per-instruction parsers (default: shipped)')
    ev = sub.add_parser('eval', help='per-task accuracy, reader and parsers, as JSON')
    which = ev.add_mutually_exclusive_group(required=True)
    which.add_argument('--split', help='ALFRED split name, e.g. alfred_dev_unseen')
    which.add_argument('--data', type=Path, help='any .jsonl.gz file in the data format')
    ev.add_argument('--checkpoint-dir', help='default: the shipped task reader')
    ev.add_argument('--parsers-dir', help='default: the shipped parsers')
    sc = sub.add_parser('scene-alternatives',
                        help="choose the scene alternatives' floor on the tune floor plans")
    sc.add_argument('--checkpoint-dir', help='the sidecar to write (default: the shipped one)')
    sc.add_argument('--max-count', type=int, default=8)
    sc.add_argument('--coverage', type=float, default=0.9)
    sc.add_argument('--threads', type=int, default=1)
    sc.add_argument('--limit', type=int, default=0,
                    help='about N trajectories, strided over alfred_train (smoke runs)')
    sc.add_argument('--parsers-dir', help='per-instruction parsers (default: shipped)')
    return cli


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    commands = {'train': train, 'eval': evaluate, 'scene-alternatives': scene_alternatives}
    result = commands[args.command](args)
    print(json.dumps(result, indent=1))
    return 0
