"""Start the graph, run a body against it, always stop it: every orchestrate.py command."""

from __future__ import annotations

import argparse
import os
import random
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from amslam_bringup.launcher import GraphError, GraphLauncher, NodeSpec
from amslam_bringup.runtime import Shutdown, install_signal_handlers, log, make_run_dir, probe_node
from amslam_common.dds import use_loopback

DOMAIN_MAX = 232  # the largest ROS_DOMAIN_ID Fast DDS's port mapping allows


def add_graph_args(parser: argparse.ArgumentParser) -> None:
    """The options every command that starts a graph takes."""
    parser.add_argument('--run-root', type=Path, default=Path('runs'),
                        help='folder for run folders (logs, results); default runs/')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS_DOMAIN_ID for the graph (default: $ROS_DOMAIN_ID when set, '
                             'else a random one)')
    parser.add_argument('--ready-timeout', type=float, default=120.0,
                        help='seconds each node may take to become ready')


def choose_domain(explicit: int | None, env: Mapping[str, str] | None = None,
                  span: int = 1, rng: random.Random | None = None) -> int:
    """The first ROS_DOMAIN_ID of ``span`` consecutive ones: ``explicit``, else the
    environment's ROS_DOMAIN_ID, else a random one; ValueError when out of range."""
    env = os.environ if env is None else env
    if explicit is None and env.get('ROS_DOMAIN_ID', '').strip():
        text = env['ROS_DOMAIN_ID'].strip()
        if not text.isdigit():
            raise ValueError(f"ROS_DOMAIN_ID='{text}' is not a whole number")
        explicit = int(text)
    if explicit is None:
        return (rng or random.SystemRandom()).randint(1, 200 - span + 1)
    if not 0 <= explicit <= DOMAIN_MAX - span + 1:
        raise ValueError(f'ROS_DOMAIN_ID {explicit} with {span} graph(s) needs '
                         f'0 <= id <= {DOMAIN_MAX - span + 1}')
    return explicit


def run_graph(
    args: argparse.Namespace, specs: list[NodeSpec], body: Callable[[Any, GraphLauncher], int]
) -> int:
    """Start ``specs``, wait until ready, run ``body(probe, launcher)``, always stop the graph.

    ``args.run_dir`` (when set) is the run folder to use instead of a fresh one under
    ``args.run_root``.
    """
    install_signal_handlers()
    try:
        domain = choose_domain(args.domain_id)
    except ValueError as error:
        log(f'error: {error}')
        return 2
    run_dir = getattr(args, 'run_dir', None) or make_run_dir(args.run_root, args.command)
    use_loopback(domain_id=domain)  # the orchestrator's own probe joins the graph's domain
    launcher = GraphLauncher(run_dir, domain_id=domain)
    log(f'run folder {run_dir}, ROS_DOMAIN_ID={domain}; to reach this graph from another shell:')
    log(f'export ROS_DOMAIN_ID={domain}', prefix=False)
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
