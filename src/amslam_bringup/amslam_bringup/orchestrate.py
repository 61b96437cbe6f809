"""orchestrate.py: start the AMSLAM graph and drive it (there is no ros2 launch on PyPI).

    python orchestrate.py up       [--run-root runs] [--domain-id N]
    python orchestrate.py episode  --split S --index I --variant V [--json PATH] [--record-dir D]
    python orchestrate.py eval     --split S --episodes N --variant V --out DIR [--resume]
                                   [--workers W] [--shard i/n] [--episode-limit SECONDS]
    python orchestrate.py merge    DIR... --out DIR

Every node is its own process started through ``ros2 run``; logs go to
``<run-root>/<stamp>-<command>/logs/<node>.log``. Ctrl-C or SIGTERM stops every node. The
graph's ROS_DOMAIN_ID is ``--domain-id``, else $ROS_DOMAIN_ID, else a random one; the
orchestrator prints the ``export ROS_DOMAIN_ID=...`` line for other shells.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from amslam_bringup import episodes, evaluation, merge, worker
from amslam_bringup.graph import amslam_graph
from amslam_bringup.graph_run import add_graph_args, run_graph
from amslam_bringup.launcher import GraphLauncher, NodeSpec
from amslam_bringup.runtime import log


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='orchestrate.py', description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='command', required=True,
                                metavar='{up,episode,eval,merge}')
    up = sub.add_parser('up', help='start the whole graph and keep it running (Ctrl-C stops)')
    add_graph_args(up)
    up.add_argument('--only', nargs='+', metavar='NODE', default=None,
                    help='start only these nodes of the graph (for debugging)')
    episodes.add_episode_parser(sub, add_graph_args)
    evaluation.add_eval_parser(sub, add_graph_args)
    merge.add_merge_parser(sub)
    worker.add_worker_parser(sub, add_graph_args)
    return parser


def select_nodes(specs: list[NodeSpec], names: list[str] | None) -> list[NodeSpec]:
    """The specs named (all when ``names`` is None); SystemExit listing the known names."""
    if names is None:
        return specs
    known = {spec.name: spec for spec in specs}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise SystemExit(f"orchestrate.py: unknown node(s) {', '.join(unknown)} "
                         f"(known: {', '.join(known)})")
    return [known[n] for n in names]


def _keep_up(_probe: Any, launcher: GraphLauncher) -> int:
    log('graph is up; Ctrl-C stops it')
    for name, pid in launcher.pids().items():
        log(f'  {name} (pid {pid})')
    while True:
        launcher.check()
        time.sleep(0.1)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == 'up':
        return run_graph(args, select_nodes(amslam_graph(), args.only), _keep_up)
    return args.handler(args)


if __name__ == '__main__':
    sys.exit(main())
