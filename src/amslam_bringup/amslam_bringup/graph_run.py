"""Start the graph, run a body against it, always stop it: every orchestrate.py command."""

from __future__ import annotations

import argparse
import random
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from amslam_bringup.launcher import GraphError, GraphLauncher, NodeSpec
from amslam_bringup.runtime import Shutdown, install_signal_handlers, log, make_run_dir, probe_node
from amslam_common.dds import use_loopback


def add_graph_args(parser: argparse.ArgumentParser) -> None:
    """The options every command that starts a graph takes."""
    parser.add_argument('--run-root', type=Path, default=Path('runs'),
                        help='folder for run folders (logs, results); default runs/')
    parser.add_argument('--domain-id', type=int, default=None,
                        help='ROS_DOMAIN_ID for the graph (default: a random free-looking one)')
    parser.add_argument('--ready-timeout', type=float, default=120.0,
                        help='seconds each node may take to become ready')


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
