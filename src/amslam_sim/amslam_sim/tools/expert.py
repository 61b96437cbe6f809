"""``python -m amslam_sim.tools.expert --split valid_unseen --tasks 20``: the expert on a split.

Runs the expert (:mod:`amslam_sim.expert.demonstrations`) from the start state of each task in a
fresh simulator, or replays its recorded demonstration (``--mode replay``), checks the goal
conditions and prints JSON (``solved``, ``total``, ``per_type``, ``failures``, ...), with a
progress bar on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from amslam_common.progress import Progress
from amslam_sim.benchmark import registry as benchmark
from amslam_sim.expert.demonstrations import run_episode


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python -m amslam_sim.tools.expert', description=(
        'Run the expert on the tasks of a split from their start states and check the goal '
        'conditions; prints JSON.'))
    parser.add_argument('--split', default='valid_unseen')
    parser.add_argument('--tasks', type=int, default=0, help='first N tasks (0: all)')
    parser.add_argument('--start', type=int, default=0)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--mode', choices=('replan', 'replay'), default='replan',
                        help='replan: run the expert afresh from the start state; replay: '
                             'replay the recorded demonstration')
    args = parser.parse_args(argv)
    provider = benchmark.provider_for(args.split)
    size = provider.size(args.split)
    stop = size if args.tasks <= 0 else min(size, args.start + args.tasks)
    indices = range(args.start, stop)
    bar = Progress(len(indices), f'expert {args.split}')
    t0 = time.monotonic()
    solved, same, lengths, failures = 0, 0, [], []
    per_type: dict[str, list[int]] = {}
    for index in indices:
        ep = benchmark.episode(args.split, index, args.seed)
        ok, n_actions, message, identical = run_episode(ep.scene, ep.task, args.mode, ep.extras)
        solved += ok
        same += identical
        lengths.append(n_actions)
        per_type.setdefault(ep.task.task_type, [0, 0, 0])
        per_type[ep.task.task_type][0] += ok
        per_type[ep.task.task_type][1] += 1
        per_type[ep.task.task_type][2] += int(ep.task.pddl.object_sliced)
        if not ok:
            failures.append({'index': index, 'task_id': ep.task.task_id, 'message': message})
        bar.update(1, f'solved {solved}/{len(lengths)}')
    bar.close()
    out: dict[str, object] = {
        'split': args.split, 'seed': args.seed, 'mode': args.mode, 'solved': solved,
        'total': len(lengths), 'success_rate': solved / max(len(lengths), 1),
        'same_actions_as_recorded': same,
        'mean_expert_steps': float(np.mean(lengths)) if lengths else 0.0,
        'per_type': {t: {'solved': v[0], 'total': v[1], 'sliced': v[2]}
                     for t, v in sorted(per_type.items())},
        'failures': failures[:20], 'seconds': round(time.monotonic() - t0, 2),
    }
    stats = getattr(provider, 'sampling_stats', None)
    if callable(stats):
        out['sampling'] = stats(args.split)
    json.dump(out, sys.stdout, indent=2)
    sys.stdout.write('\n')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
