"""Command line: ``python -m amslam_learning.local_map eval|sample`` (the local-map CNN in the
simulator; docs/neural_slam.md).

    eval   [--checkpoint PATH] [--data data/perception] [--split alfred_dev_unseen]
           [--tasks 8] [--stride 95] [--max-steps 500] [--drivers oracle[,neural]]
           [--no-map] [--no-patch] [--fixed-sample] [--device cpu|cuda]
    sample [--checkpoint PATH] [--threads 1] [--quiet]

``eval`` prints one JSON object: the patch metrics on the split's pose groups and, unless
``--no-map``, the aggregated 37 x 37 maps after random explorations of a few of its tasks, for
this predictor and the ORACLE one. ``sample`` renders the fixed alfred_dev_unseen sample
(:func:`~.evaluation.fixed_sample`), measures the checkpoint on it and writes the figures into
its sidecar (``fixed_sample``: what the shipped checkpoint's test checks); run it after
``python -m amslam_mapping.neural_predictor train``, which reads the rendered dataset only.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch

from amslam_mapping.neural_predictor import checkpoint
from amslam_mapping.neural_predictor.cli import DEFAULT_CACHE
from amslam_mapping.neural_predictor.predictor import NeuralLocalPredictor

PROG = 'python -m amslam_learning.local_map'
EVAL_SPLIT = 'alfred_dev_unseen'


def evaluate(args: argparse.Namespace) -> int:
    from .evaluation import evaluate_command

    torch.set_num_threads(args.threads)
    print(json.dumps(evaluate_command(args), indent=1))
    return 0


def write_fixed_sample(path: str | Path | None, quiet: bool = True, command: str | None = None
                       ) -> dict[str, Any]:
    """Measure the checkpoint at ``path`` ('' or None: the shipped one) on the fixed development
    sample and record the figures as its sidecar's ``fixed_sample`` (replaced atomically), with
    the ``command`` that did it."""
    from .evaluation import fixed_sample, fixed_sample_metrics

    weights = checkpoint.resolve(path or None)
    if not quiet:
        print('rendering the fixed development sample', file=sys.stderr)
    began = time.monotonic()
    model = checkpoint.load(weights)
    metrics = fixed_sample_metrics(NeuralLocalPredictor(model, threads=None), fixed_sample())
    if command:
        metrics['command'] = command
    metrics['seconds'] = round(time.monotonic() - began, 1)
    sidecar = checkpoint.read_sidecar(weights)
    sidecar['fixed_sample'] = metrics
    side = checkpoint.sidecar_path(weights)
    tmp = side.with_suffix('.json.tmp')
    tmp.write_text(json.dumps(sidecar, indent=1) + '\n')
    tmp.replace(side)
    return metrics


def sample(args: argparse.Namespace) -> int:
    torch.set_num_threads(args.threads)
    metrics = write_fixed_sample(args.checkpoint, args.quiet,
                                 f'{PROG} ' + shlex.join(sys.argv[1:]))
    print(json.dumps({'checkpoint': str(checkpoint.resolve(args.checkpoint or None)),
                      'fixed_sample': metrics}, indent=1))
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split('\n\n')[0])
    sub = p.add_subparsers(dest='command', required=True)
    e = sub.add_parser('eval', help='patch and aggregated-map metrics (JSON)')
    e.add_argument('--data', type=Path, default=Path('data/perception'),
                   help='the perception dataset folder')
    e.add_argument('--cache', type=Path, default=DEFAULT_CACHE,
                   help='resized pose groups are cached here')
    e.add_argument('--no-cache', action='store_true')
    e.add_argument('--device', default='cpu', choices=('cpu', 'cuda'))
    e.add_argument('--threads', type=int, default=1,
                   help='torch threads (1: the machine is shared)')
    e.add_argument('--shards', type=int, default=None, help='only the first N shards')
    e.add_argument('--quiet', action='store_true', help='no progress bars')
    e.add_argument('--checkpoint', default='', help="'' = the shipped checkpoint")
    e.add_argument('--split', default=EVAL_SPLIT)
    e.add_argument('--tasks', type=int, default=8, help='explorations for the map metrics')
    e.add_argument('--stride', type=int, default=95, help='task index stride over the split')
    e.add_argument('--max-steps', type=int, default=500, help='exploration budget per task')
    e.add_argument('--no-map', action='store_true', help='patch metrics only')
    e.add_argument('--no-patch', action='store_true', help='map metrics only')
    e.add_argument('--fixed-sample', action='store_true',
                   help='also the fixed 300 px sample the sidecar cites')
    e.add_argument('--drivers', default='oracle',
                   help="whose map drives the explorations: 'oracle' (both predictors map the "
                        "same frames), 'neural' (closed loop) or 'oracle,neural'")
    e.set_defaults(run=evaluate)
    s = sub.add_parser('sample', help="write the fixed dev sample's metrics into the sidecar")
    s.add_argument('--checkpoint', default='', help="'' = the shipped checkpoint")
    s.add_argument('--threads', type=int, default=1,
                   help='torch threads (1: the machine is shared)')
    s.add_argument('--quiet', action='store_true', help='no progress messages')
    s.set_defaults(run=sample)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    return int(args.run(args))
