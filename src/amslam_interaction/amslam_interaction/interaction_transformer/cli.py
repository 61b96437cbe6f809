"""Command line: ``dataset``, ``train``, ``eval`` (the subgoal-level evaluation, Table 5) and
``train`` also writes the fixed sample of the checkpoint's test."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from amslam_interaction.learned_masks import MIN_CONFIDENCE, QUERY_THRESHOLD

from .checkpoint import DEFAULT_DIR
from .features import FRAME_SIZE


def _dataset(args: argparse.Namespace) -> int:
    from .alfred_dataset import DatasetConfig, render

    config = DatasetConfig(split=args.split, trajectories=args.trajectories, size=args.size,
                           seed=args.seed, shard_trajectories=args.shard_trajectories)
    index = render(config, Path(args.out), args.workers, args.alfred_data)
    print(json.dumps({'out': str(Path(args.out) / config.split), **index['totals']}))
    return 0


def _train(args: argparse.Namespace) -> int:
    from .training import TrainSettings, parse_overrides, train_command

    overrides, model = parse_overrides(args.set)
    settings = TrainSettings(**{**overrides, 'max_minutes': args.max_minutes,
                                'threads': args.threads, 'device': args.device,
                                'seed': args.seed})
    summary = train_command(Path(args.data), Path(args.out), settings, model,
                            args.limit_shards)
    print(json.dumps(summary, indent=1))
    return 0


def _eval(args: argparse.Namespace) -> int:
    from .alfred_subgoal_eval import main_eval

    return main_eval(args)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='python -m amslam_interaction.interaction_transformer',
                                description=__doc__)
    sub = p.add_subparsers(dest='command', required=True)
    d = sub.add_parser('dataset', help='record the interaction subgoals of a split')
    d.add_argument('--split', default='alfred_train')
    d.add_argument('--trajectories', type=int, default=0,
                   help='0: every trajectory; N: N evenly spaced ones')
    d.add_argument('--out', default='data/interaction')
    d.add_argument('--size', type=int, default=FRAME_SIZE, help='stored frame size (pixels)')
    d.add_argument('--seed', type=int, default=0)
    d.add_argument('--shard-trajectories', type=int, default=100)
    d.add_argument('--workers', type=int, default=2)
    d.add_argument('--alfred-data', default=None, help='ALFRED data directory')
    d.set_defaults(run=_dataset)

    t = sub.add_parser('train', help='train the transformer (imitation at the subgoal level)')
    t.add_argument('--data', default='data/interaction/alfred_train')
    t.add_argument('--out', default=str(DEFAULT_DIR), help='checkpoint folder')
    t.add_argument('--max-minutes', type=float, default=40.0,
                   help='wall-clock budget of the schedule (minutes)')
    t.add_argument('--threads', type=int, default=1, help='torch threads (the host is shared)')
    t.add_argument('--device', default='cpu', help='cpu or cuda')
    t.add_argument('--seed', type=int, default=0)
    t.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                   help='a TrainSettings field or model.<TransformerConfig field>')
    t.add_argument('--limit-shards', type=int, default=None, help='read the first N shards')
    t.set_defaults(run=_train)

    e = sub.add_parser('eval', help="the subgoal-level evaluation (the paper's Table 5)")
    e.add_argument('--split', default='alfred_dev_unseen')
    e.add_argument('--checkpoint', default='', help="the transformer ('': the shipped one)")
    e.add_argument('--mask-checkpoint', default='', help="the segmenter ('': the shipped one)")
    e.add_argument('--policies', default='transformer-learned,transformer-oracle,oracle',
                   help='comma-separated: transformer-learned (learned masks), '
                   'transformer-oracle (ORACLE masks), oracle (ORACLE rule decomposition and '
                   'masks)')
    e.add_argument('--mask-min-confidence', type=float, default=MIN_CONFIDENCE,
                   help="learned masks: execution_node's mask_min_confidence")
    e.add_argument('--mask-query', type=float, default=QUERY_THRESHOLD,
                   help="learned masks: execution_node's mask_query (0: off)")
    e.add_argument('--floor-plans', default='',
                   help='comma-separated floor plans to keep (e.g. the segmenter\'s held-out '
                   'train floor plans: "segmenter-validation"); empty: all')
    e.add_argument('--trajectories', type=int, default=0,
                   help='0: every trajectory; N: N evenly spaced ones')
    e.add_argument('--annotations', type=int, default=0,
                   help='0: every annotation of a trajectory; N: the first N')
    e.add_argument('--out', default='runs/interaction_transformer/eval',
                   help='folder of results.json, subgoals.jsonl and table.md')
    e.add_argument('--threads', type=int, default=1)
    e.add_argument('--alfred-data', default=None)
    e.set_defaults(run=_eval)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    return int(args.run(args))


if __name__ == '__main__':  # pragma: no cover
    sys.exit(main())
