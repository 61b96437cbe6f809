"""orchestrate.py: start the AMSLAM graph and drive it (there is no ros2 launch on PyPI).

    python orchestrate.py up       [--run-root runs] [--domain-id N]
    python orchestrate.py episode  --split S --index I --variant V [--json PATH] [--record-dir D]
    python orchestrate.py eval     --split S --episodes N --variant V --out DIR [--resume]

Every node is its own process started through ``ros2 run``; logs go to
``<run-root>/<stamp>-<command>/logs/<node>.log``. Ctrl-C or SIGTERM stops every node.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from amslam_bringup.graph import amslam_graph
from amslam_bringup.launcher import GraphError, GraphLauncher, NodeSpec
from amslam_bringup.runtime import Shutdown, install_signal_handlers, log, make_run_dir, probe_node
from amslam_common.dds import use_loopback


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--run-root', type=Path, default=Path('runs'),
                        help='folder for run folders (logs, results); default runs/')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS_DOMAIN_ID for the graph (default: a random free-looking one)')
    parser.add_argument('--ready-timeout', type=float, default=120.0,
                        help='seconds each node may take to become ready')


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='orchestrate.py', description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='command', required=True)
    up = sub.add_parser('up', help='start the whole graph and keep it running (Ctrl-C stops)')
    _common(up)
    up.add_argument('--only', nargs='+', metavar='NODE', default=None,
                    help='start only these nodes of the graph (for debugging)')
    from amslam_bringup import episodes

    episodes.add_episode_parser(sub, _common)
    episodes.add_eval_parser(sub, _common)
    return parser


def run_graph(
    args: argparse.Namespace, specs: list[NodeSpec], body: Callable[[Any, GraphLauncher], int]
) -> int:
    """Start ``specs``, wait until ready, run ``body(probe, launcher)``, always stop the graph."""
    install_signal_handlers()
    domain = args.domain_id if args.domain_id is not None else random.randint(1, 200)
    run_dir = make_run_dir(args.run_root, args.command)
    use_loopback(domain_id=domain)  # the orchestrator's own probe joins the graph's domain
    launcher = GraphLauncher(run_dir, domain_id=domain)
    log(f'run folder {run_dir}, ROS_DOMAIN_ID={domain}')
    try:
        with probe_node() as probe:
            launcher.start(specs)
            start = time.monotonic()
            launcher.wait_ready(probe, timeout_s=args.ready_timeout)
            log(f'{len(specs)} nodes ready in {time.monotonic() - start:.1f} s')
            return body(probe, launcher)
    except GraphError as error:
        log(f'error: {error}')
        return 1
    except Shutdown as signal_name:
        log(f'{signal_name}: stopping the graph')
        return 130
    finally:
        launcher.stop()
        log('graph stopped')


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
