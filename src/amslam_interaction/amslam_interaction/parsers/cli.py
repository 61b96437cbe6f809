"""Command line: ``python -m amslam_interaction.parsers train|eval``.

    train [--out DIR] [--which both|subgoal|target] [--epochs 10] [--limit N]
    eval  (--split S | --data FILE.jsonl.gz) [--checkpoint-dir DIR] [--no-baseline] [--by-next-type]

``train`` uses alfred_train for training and alfred_dev_unseen for model selection, and writes
``subgoal_parser.{pt,json}`` and ``target_parser.{pt,json}``. ``eval`` prints one JSON object: the
learned parsers' metrics at the top level, the keyword baseline's under ``baseline``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import torch

from . import alfred_data, checkpoint, evaluation
from .alfred_spatial import floor_plan_object_types
from .baseline import KeywordParser
from .hashing import examples_sha256
from .inference import LoadedParser, load_parsers
from .labels import (
    DEFAULT_RULES,
    LABEL_RULES,
    TargetRules,
    rules_of,
    subgoal_examples,
    target_examples,
)
from .model import ParserConfig
from .tokenizer import Vocabulary
from .training import Task, TrainSettings, fit, subgoal_task, target_task

TRAIN_SPLIT = 'alfred_train'
DEV_SPLIT = 'alfred_dev_unseen'
FIXED_SAMPLE_SPLIT = DEV_SPLIT
FIXED_SAMPLE_TRAJECTORIES = 60  # the first 60 trajectories of alfred_dev_unseen, in file order
VOCAB_MIN_COUNT = 2
# Per-parser departures from TrainSettings' defaults, as the shipped checkpoints were trained
# (`train --set` adds to them). The target parser reads no word dropout: 0.866 instead of 0.858
# target-and-container accuracy on alfred_dev_unseen over 10 epochs (docs/parsers.md).
SETTINGS_OVERRIDES: dict[str, dict[str, Any]] = {'target_parser': {'word_dropout': 0.0}}


def apply_overrides(settings: TrainSettings, overrides: Sequence[str]) -> TrainSettings:
    """``key=value`` settings from the command line; ``model.key=value`` sets a ParserConfig size.

    Values are parsed as int, then float, else kept as text. Unknown keys are a ValueError.
    """
    model_fields = set(ParserConfig.__dataclass_fields__) - {'vocab_size', 'step_classes'}
    model = dict(settings.model)
    changes: dict[str, Any] = {}
    for item in overrides:
        key, sep, text = item.partition('=')
        if not sep or not key:
            raise ValueError(f'--set expects key=value, got {item!r}')
        value: Any = text
        for kind in (int, float):
            try:
                value = kind(text)
                break
            except ValueError:
                pass
        if key.startswith('model.'):
            name = key[len('model.'):]
            if name not in model_fields:
                raise ValueError(f'unknown model setting {name!r}; known: {sorted(model_fields)}')
            model[name] = value
        elif key in TrainSettings.__dataclass_fields__ and key != 'model':
            changes[key] = value
        else:
            known = sorted(set(TrainSettings.__dataclass_fields__) - {'model'})
            raise ValueError(f'unknown training setting {key!r}; known: {known} or model.<size>')
    return replace(settings, model=model, **changes)


def _git_commit() -> str | None:
    try:
        out = subprocess.run(['git', 'rev-parse', 'HEAD'], capture_output=True, text=True,
                             cwd=Path(__file__).parent, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def fixed_sample(rules: TargetRules = DEFAULT_RULES) -> tuple[list[Any], list[Any]]:
    """Subgoal and target examples of the fixed development sample the shipped metrics cite."""
    trajs = alfred_data.first_trajectories(FIXED_SAMPLE_SPLIT, FIXED_SAMPLE_TRAJECTORIES)
    return subgoal_examples(trajs), target_examples(trajs, rules)


def keyword_baseline() -> evaluation.BaselinePredictor:
    consts = alfred_data.constants()
    return evaluation.BaselinePredictor(KeywordParser(consts['OBJECTS'], consts['RECEPTACLES']))


def _rounded(metrics: dict[str, Any]) -> dict[str, Any]:
    return {k: round(v, 6) if isinstance(v, float) else v for k, v in metrics.items()}


def _train_one(task: Task, train_rows: list[Any], dev_rows: list[Any], sample_rows: list[Any],
               vocab_texts: list[str], settings: TrainSettings, out: Path,
               provenance: dict[str, Any], overrides: Sequence[str] = ()) -> dict[str, Any]:
    if task.uses_next:
        def metrics_of(p: LoadedParser, rows: list[Any]) -> dict[str, float]:
            return evaluation.target_metrics(evaluation.LearnedPredictor(None, p), rows)

        def select(p: LoadedParser) -> tuple[float, dict[str, float]]:
            m = _rounded(metrics_of(p, dev_rows))
            return m['target_and_container_accuracy'], m
    else:
        def metrics_of(p: LoadedParser, rows: list[Any]) -> dict[str, float]:
            return evaluation.subgoal_metrics(evaluation.LearnedPredictor(p, None), rows)

        def select(p: LoadedParser) -> tuple[float, dict[str, float]]:
            m = _rounded(metrics_of(p, dev_rows))
            return (m['subgoal_nav_accuracy'] + m['subgoal_type_accuracy']) / 2, m

    settings = replace(settings, **SETTINGS_OVERRIDES.get(task.name, {}))
    settings = apply_overrides(settings, overrides)
    vocab = Vocabulary.build(vocab_texts, VOCAB_MIN_COUNT, settings.tokenizer)
    model, info = fit(task, train_rows, vocab, select, settings, label=task.name)
    checkpoint.round_trip_float16(model)  # measure exactly what ships
    shipped = LoadedParser(model, vocab, task.step_names, {}, task.uses_next)
    sidecar = {
        **provenance,
        'data': {**provenance['data'], 'train_examples_sha256': examples_sha256(train_rows),
                 'n_train_examples': len(train_rows)},
        'training': info,
        'metrics': {
            DEV_SPLIT: {**_rounded(metrics_of(shipped, dev_rows)), 'n': len(dev_rows)},
            'fixed_sample': {**_rounded(metrics_of(shipped, sample_rows)), 'n': len(sample_rows),
                             'split': FIXED_SAMPLE_SPLIT,
                             'first_trajectories': FIXED_SAMPLE_TRAJECTORIES},
        },
    }
    checkpoint.save(out, task.name, model, vocab, task.step_names, sidecar)
    return {'name': task.name, 'train_seconds': info['train_seconds'],
            'train_cpu_seconds': info['train_cpu_seconds'],
            'best_epoch': info['best_epoch'], 'parameters': info['parameters'],
            **sidecar['metrics']}


def train(args: argparse.Namespace) -> dict[str, Any]:
    out = Path(args.out) if args.out else checkpoint.DEFAULT_DIR
    t0 = time.monotonic()
    train_trajs = alfred_data.load(split=TRAIN_SPLIT)
    if args.limit:
        train_trajs = train_trajs[:args.limit]
    dev_trajs = alfred_data.load(split=DEV_SPLIT)
    print(f'loaded {len(train_trajs)} train and {len(dev_trajs)} dev trajectories '
          f'in {time.monotonic() - t0:.1f}s', file=sys.stderr)
    sub_train = subgoal_examples(train_trajs)
    vocab_texts = [r.text for r in sub_train]  # every aligned training instruction
    sample_sub, sample_tgt = fixed_sample()
    settings = TrainSettings(epochs=args.epochs, seed=args.seed)
    provenance = {
        'command': 'python -m amslam_interaction.parsers ' + ' '.join(args.argv),
        'git_commit': _git_commit(),
        'torch_version': torch.__version__,
        'data': {'train_split': TRAIN_SPLIT, 'dev_split': DEV_SPLIT,
                 'held_out_floor_plans': sorted(alfred_data.held_out_floor_plans()),
                 'train_trajectories': len(train_trajs),
                 **{f'source_{k}': v
                    for k, v in alfred_data.source_description(TRAIN_SPLIT, None).items()}},
        'vocab_min_count': VOCAB_MIN_COUNT,
    }
    results = {}
    if args.which in ('both', 'subgoal'):
        results['subgoal_parser'] = _train_one(
            subgoal_task(), sub_train, subgoal_examples(dev_trajs), sample_sub, vocab_texts,
            settings, out, provenance, args.set)
    if args.which in ('both', 'target'):
        task = target_task(alfred_data.constants()['OBJECTS'])
        results['target_parser'] = _train_one(
            task, target_examples(train_trajs), target_examples(dev_trajs), sample_tgt,
            vocab_texts, settings, out,
            {**provenance, 'label_rules': DEFAULT_RULES.to_dict()}, args.set)
    return {'out': str(out), **results}


def evaluate(args: argparse.Namespace) -> dict[str, Any]:
    t0 = time.monotonic()
    trajs = alfred_data.load(split=args.split, data=args.data)
    parser = load_parsers(args.checkpoint_dir)
    # by default, the rules the target parser was trained with (recorded in its sidecar)
    rules = LABEL_RULES[args.labels] if args.labels else rules_of(parser.target.meta)
    subs, tgts = subgoal_examples(trajs), target_examples(trajs, rules)
    learned = evaluation.LearnedPredictor.of(parser)
    source = {'split': args.split} if args.split else {'data': str(args.data)}
    result: dict[str, Any] = {**source, 'trajectories': len(trajs), 'label_rules': rules.to_dict(),
                              **_rounded(evaluation.evaluate(learned, subs, tgts))}
    floor_plans = {t['task_id']: t.get('scene', {}).get('floor_plan', '') for t in trajs}
    # a known shortfall is reported here, where it is measured (not by a test that cannot fail)
    result['targets'] = evaluation.against_targets(result)
    result['ranked'] = _rounded(evaluation.ranked_metrics(
        parser.target, tgts, lambda row: floor_plan_object_types(floor_plans[row.trajectory])))
    if args.by_next_type:
        result['by_next_subgoal_type'] = {
            k: _rounded(v) for k, v in evaluation.by_next_type(learned, tgts).items()}
    if not args.no_baseline:
        base = keyword_baseline()
        result['baseline'] = _rounded(evaluation.evaluate(base, subs, tgts))
        if args.by_next_type:
            result['baseline']['by_next_subgoal_type'] = {
                k: _rounded(v) for k, v in evaluation.by_next_type(base, tgts).items()}
    result['checkpoint_dir'] = str(args.checkpoint_dir or checkpoint.DEFAULT_DIR)
    result['seconds'] = round(time.monotonic() - t0, 1)
    return result


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='python -m amslam_interaction.parsers',
                                     description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)
    tr = sub.add_parser('train', help='train both parsers from scratch on alfred_train (CPU)')
    tr.add_argument('--out', help=f'checkpoint directory (default {checkpoint.DEFAULT_DIR})')
    tr.add_argument('--which', choices=('both', 'subgoal', 'target'), default='both')
    tr.add_argument('--epochs', type=int, default=10)
    tr.add_argument('--seed', type=int, default=0)
    tr.add_argument('--limit', type=int, default=0,
                    help='train on the first N trajectories only (smoke runs)')
    tr.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                    help='override a training setting (word_dropout=0, label_smoothing=0.1, '
                         'model.d_model=192, ...); repeatable')
    ev = sub.add_parser('eval', help='print accuracies (learned and baseline) as JSON')
    which = ev.add_mutually_exclusive_group(required=True)
    which.add_argument('--split', help='ALFRED split name, e.g. alfred_dev_unseen')
    which.add_argument('--data', type=Path, help='any .jsonl.gz file in the data format')
    ev.add_argument('--checkpoint-dir', help='default: the shipped checkpoints')
    ev.add_argument('--no-baseline', action='store_true')
    ev.add_argument('--labels', choices=sorted(LABEL_RULES), default=None,
                    help="target label rules (default: the ones the target parser's sidecar "
                         "records): shipped (spatial containers, PutObject without container) "
                         "or first (the first checkpoints' rules)")
    ev.add_argument('--by-next-type', action='store_true',
                    help='also split the target metrics by the next subgoal type')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    cli = build_parser()
    args = cli.parse_args(argv)
    args.argv = argv
    if args.command == 'train':
        try:
            apply_overrides(TrainSettings(), args.set)
        except ValueError as exc:
            cli.error(str(exc))
    result = train(args) if args.command == 'train' else evaluate(args)
    print(json.dumps(result, indent=1))
    return 0
