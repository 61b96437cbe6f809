"""Command line of the exploration tools that run the simulator (docs/exploration.md).

    python -m amslam_learning.exploration dataset ...   # the exploration dataset
    python -m amslam_learning.exploration dagger ...    # the module's own navigation, labelled
    python -m amslam_learning.exploration eval ...      # offline metrics on held-out segments
    python -m amslam_learning.exploration areas ...     # how large a close object's mask is
    python -m amslam_learning.exploration prior ...     # the semantic search's location prior

Training and the checkpoint's fixed sample read only the rendered dataset:
``python -m amslam_exploration.learning train|sample``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def _dataset_args(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser('dataset', help='record the exploration dataset (expert navigation)')
    p.add_argument('--split', default='alfred_train')
    p.add_argument('--trajectories', type=int, default=2000,
                   help='trajectories, spread evenly over the split')
    p.add_argument('--out', default='data/exploration', help='git-ignored folder')
    p.add_argument('--size', type=int, default=64, help='stored frame size (pixels, square)')
    p.add_argument('--render-size', type=int, default=128,
                   help='rendered frame size, area-resized to --size (the graph resizes its '
                   '300 px camera)')
    p.add_argument('--appearance', default='varied')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--shard-trajectories', type=int, default=40)
    p.add_argument('--workers', type=int, default=2)
    p.add_argument('--alfred-data', default=None, help='ALFRED data folder (default: searched)')


def _dagger_args(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser('dagger', help="the module's own navigation, labelled by the expert "
                       '(DAgger data beside the dataset)')
    p.add_argument('--checkpoint', default='', help='.pt that drives (default: the shipped one)')
    p.add_argument('--split', default='alfred_train')
    p.add_argument('--trajectories', type=int, default=400,
                   help='trajectories, spread evenly over the split (selection floor plans '
                   'left out)')
    p.add_argument('--beta', type=float, default=0.5,
                   help="probability of executing the expert's action at a policy step")
    p.add_argument('--no-stop-near', action='store_true',
                   help="label Stop only at the expert's end pose, not once the target is near "
                   'and in view')
    p.add_argument('--max-policy-steps', type=int, default=40)
    p.add_argument('--out', default='data/exploration_dagger', help='git-ignored folder')
    p.add_argument('--seed', type=int, default=0)
    p.add_argument('--shard-trajectories', type=int, default=40)
    p.add_argument('--workers', type=int, default=2)
    p.add_argument('--alfred-data', default=None, help='ALFRED data folder (default: searched)')


def _prior_args(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser('prior', help="count the semantic search's location prior")
    p.add_argument('--split', default='alfred_train')
    p.add_argument('--scenes', type=int, default=1000, help='trajectories, spread evenly')
    p.add_argument('--near-m', type=float, default=1.0,
                   help='large objects this close (footprint gap, metres) count as near')
    p.add_argument('--out',
                   default='src/amslam_exploration/amslam_exploration/checkpoints/'
                   'location_prior.json')
    p.add_argument('--alfred-data', default=None)


def _eval_args(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser('eval', help='offline metrics on held-out navigation segments')
    p.add_argument('--checkpoint', default=None, help='.pt (default: the shipped one)')
    p.add_argument('--data', default='data/exploration/alfred_dev_unseen',
                   help='a rendered split for next-action accuracy ("" to skip)')
    p.add_argument('--split', default='alfred_dev_unseen', help='split of the closed-loop runs')
    p.add_argument('--trajectories', type=int, default=120,
                   help='trajectories for the closed-loop runs (0 to skip)')
    p.add_argument('--modes', default='full,partial,none,no-explored',
                   help='ablation modes: full, partial, none, no-explored')
    p.add_argument('--max-subgoal-steps', type=int, default=40)
    p.add_argument('--stop-thresholds', default='checkpoint',
                   help="comma list of the closed loop's p(Stop) thresholds: numbers, "
                   "'checkpoint' (its sidecar's, as in the graph) or 'argmax'")
    p.add_argument('--selection', action='store_true',
                   help="closed loop on alfred_train's selection floor plans only (to choose a "
                   'checkpoint or a threshold; never alfred_dev_unseen)')
    p.add_argument('--render-size', type=int, default=128)
    p.add_argument('--threads', type=int, default=1)
    p.add_argument('--out', default='', help='also write the JSON here')


def _areas_args(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser('areas', help="the masks of objects the experts act on (what close is)")
    p.add_argument('--split', default='alfred_train')
    p.add_argument('--trajectories', type=int, default=400)
    p.add_argument('--out', default='src/amslam_exploration/amslam_exploration/checkpoints/'
                   'close_areas.json')
    p.add_argument('--alfred-data', default=None)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python -m amslam_learning.exploration',
                                     description=__doc__.split('\n\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)
    _dataset_args(sub)
    _dagger_args(sub)
    _eval_args(sub)
    _areas_args(sub)
    _prior_args(sub)
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv
    if args.command == 'dataset':
        from .dataset import main_dataset
        return main_dataset(args)
    if args.command == 'dagger':
        from .dagger import main_dagger
        return main_dagger(args)
    if args.command == 'eval':
        from .offline_eval import main_eval
        return main_eval(args)
    if args.command == 'areas':
        from .close_areas import main_areas
        return main_areas(args)
    if args.command == 'prior':
        from .location_prior import main_prior
        return main_prior(args)
    parser.error(f'unknown command {args.command}')
    return 2
