"""Command line of the exploration learners (docs/exploration.md): ``train`` and ``sample``.

They read the rendered exploration dataset only. The commands that run the simulator moved to
``python -m amslam_learning.exploration dataset|eval|areas|prior``; given here they print where
they went and exit 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def _train_args(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser('train', help='train the multimodal exploration transformer')
    p.add_argument('--data', action='append', default=None,
                   help='a rendered split folder (default data/exploration/alfred_train); give '
                   "it again for more (the DAgger data beside the expert's)")
    p.add_argument('--out', default='src/amslam_exploration/amslam_exploration/checkpoints')
    p.add_argument('--epochs', type=int, default=12)
    p.add_argument('--budget-min', type=float, default=45.0,
                   help='cut the epochs after the first so that training fits (0: no limit)')
    p.add_argument('--threads', type=int, default=1, help='torch threads (1 on a shared host)')
    p.add_argument('--device', default='cpu', help='cpu, or cuda where one is at hand')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--limit-shards', type=int, default=None, help='first N shards (smoke runs)')
    p.add_argument('--init', default=None, metavar='CHECKPOINT',
                   help='fine-tune this checkpoint (.pt or its folder): its weights, vocabulary '
                   'and model are kept (a DAgger round)')
    p.add_argument('--set', action='append', metavar='KEY=VALUE',
                   help='a TrainSettings field, or model.KEY for a ModelConfig field')


def _sample_args(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser('sample', help="write a checkpoint's fixed test sample")
    p.add_argument('--checkpoint', default=None)
    p.add_argument('--data', default='data/exploration/alfred_train')
    p.add_argument('--segments', type=int, default=4)


MOVED = ('dataset', 'eval', 'areas', 'prior')
"""Subcommands that run the simulator: now ``python -m amslam_learning.exploration <command>``."""


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog='python -m amslam_exploration.learning',
        epilog=f'{", ".join(MOVED)}: moved to python -m amslam_learning.exploration')
    sub = parser.add_subparsers(dest='command', required=True)
    _train_args(sub)
    _sample_args(sub)
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in MOVED:
        print(f'python -m amslam_exploration.learning {argv[0]}: moved (it runs the simulator); '
              f'use: python -m amslam_learning.exploration {argv[0]}', file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    args.argv = argv
    if args.command == 'train':
        from .training import main_train
        return main_train(args)
    if args.command == 'sample':
        from .fixed_sample import main_sample
        return main_sample(args)
    parser.error(f'unknown command {args.command}')
    return 2
