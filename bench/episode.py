"""Episode benchmark: agent steps per second through the real node graph.

    .venv/bin/python bench/episode.py [--split valid_unseen] [--episodes 3]
                                      [--variant oracle-random-explore] [--timing 100]
                                      [--appearance varied|flat]

Starts the whole graph (every node its own process, loopback DDS, a private ROS_DOMAIN_ID),
runs the episodes one after another and prints one JSON object: agent steps (simulator steps,
exploration and execution together) per second of wall time, per episode and overall, and the
graph's start-up time. Target: agent_steps_per_s >= 20. With ``--timing N`` mapping_node and
exploration_node log their mean time per frame / step of each stage every N, and the report adds
each node's last such line (``timing``) and the machine's load average.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from amslam_bringup.episodes import EpisodeRequest, GraphClient
from amslam_bringup.graph import amslam_graph
from amslam_bringup.graph_run import run_graph
from amslam_bringup.launcher import GraphLauncher
from amslam_bringup.variants import DEFAULT_VARIANT, VARIANTS, Variant, variant

TIMED_NODES = ('mapping_node', 'exploration_node')


def with_timing(chosen: Variant, every: int, appearance: str = '') -> Variant:
    """The variant with ``timing_log_every`` set on the timed nodes (0: unchanged) and the
    simulator's ``appearance`` ('' : its default)."""
    overrides = {node: dict(params) for node, params in chosen.overrides.items()}
    if every > 0:
        for node in TIMED_NODES:
            overrides.setdefault(node, {})['timing_log_every'] = every
    if appearance:
        overrides.setdefault('sim_node', {})['appearance'] = appearance
    return Variant(chosen.name, chosen.purpose, overrides, chosen.parts)


def last_timing_lines(log_dir: Path) -> dict[str, str]:
    """The last ``timing per ...`` line of each timed node's log."""
    out: dict[str, str] = {}
    for node in TIMED_NODES:
        path = log_dir / f'{node}.log'
        lines = path.read_text(errors='replace').splitlines() if path.is_file() else []
        timed = [line.split('timing ', 1)[1] for line in lines if 'timing per ' in line]
        if timed:
            out[node] = timed[-1]
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--split', default='valid_unseen')
    parser.add_argument('--episodes', type=int, default=3)
    parser.add_argument('--variant', default=DEFAULT_VARIANT, choices=sorted(VARIANTS))
    parser.add_argument('--run-root', type=Path, default=Path('runs'))
    parser.add_argument('--domain-id', type=int, default=None)
    parser.add_argument('--ready-timeout', type=float, default=120.0)
    parser.add_argument('--timing', type=int, default=0, metavar='N',
                        help='nodes log their time per stage every N frames / steps')
    parser.add_argument('--appearance', choices=('varied', 'flat'), default='',
                        help="the camera's look (default: sim_node's, varied)")
    args = parser.parse_args()
    args.command = 'bench-episode'
    chosen = with_timing(variant(args.variant), args.timing, args.appearance)
    started = time.monotonic()
    report: dict[str, Any] = {'split': args.split, 'variant': chosen.name,
                              'appearance': args.appearance or 'default', 'episodes': []}

    def body(probe: Any, launcher: GraphLauncher) -> int:
        report['graph_startup_s'] = round(time.monotonic() - started, 2)
        report['run_dir'] = str(launcher.run_dir)
        client = GraphClient(probe, launcher)
        for index in range(args.episodes):
            row = client.run(EpisodeRequest(args.split, index, 0), chosen)
            report['episodes'].append({
                'index': index, 'task_type': row['task_type'], 'steps': row['steps'],
                'wall_time_s': row['wall_time_s'],
                'agent_steps_per_s': round(row['steps'] / row['wall_time_s'], 2),
                'success': row['success'],
            })
        return 0

    code = run_graph(args, amslam_graph(chosen.overrides, with_parser=False, preload_alfred=False),
                     body)
    if code != 0:
        return code
    steps = sum(e['steps'] for e in report['episodes'])
    wall = sum(e['wall_time_s'] for e in report['episodes'])
    report['agent_steps'] = steps
    report['wall_time_s'] = round(wall, 2)
    report['agent_steps_per_s'] = round(steps / wall, 2) if wall > 0 else 0.0
    report['target_met'] = report['agent_steps_per_s'] >= 20.0
    report['load_average'] = [round(v, 2) for v in os.getloadavg()]
    report['cpus'] = os.cpu_count()
    if args.timing > 0:
        report['timing'] = last_timing_lines(Path(report['run_dir']) / 'logs')
    print(json.dumps(report, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
