"""Where an episode's time goes, end to end, through the real graph: prints JSON.

    .venv/bin/python bench/profile_episode.py [--split alfred_dev_unseen] [--indices 19,38,57]
        [--variant oracle-random-explore] [--py-spy PATH] [--rate 100]

Starts the graph once, runs one warm-up episode (the simulator's first data read, every cache),
then the episodes named. Reports, per agent step (simulator steps of both phases):

- ``wall_ms_per_step`` per phase (the orchestrator's clock: reset, exploration, execution,
  evaluation);
- ``cpu_ms_per_step`` of every node process and its threads (``/proc/<pid>/task/*/stat``), so
  that CPU beyond the wall clock shows work in parallel and wall beyond CPU shows waiting
  (DDS delivery, service round trips, scheduling on a busy machine);
- with ``--py-spy`` (the path of a py-spy binary: ``pip install py-spy``), a sampling profile
  of every node while the episodes run (``--gil``: only samples that hold the GIL, i.e. Python
  CPU), each sample put in one category by its innermost frame that names one: render,
  simulation, mapping, planning, exploration, execution, message conversion, DDS transport
  (publish = serialise + send, take = receive + deserialise), the rclpy executor, other Python.
- the nodes' own stage timers (``timing_log_every``): their last line each;
- with ``--idle-s``, each thread's CPU per second of an idle graph afterwards: what runs on a
  clock (Fast DDS heartbeats and announcements, executor wake-ups) rather than per step.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

from amslam_bringup.episodes import EpisodeRequest, GraphClient
from amslam_bringup.graph import amslam_graph
from amslam_bringup.graph_run import run_graph
from amslam_bringup.launcher import GraphLauncher
from amslam_bringup.variants import DEFAULT_VARIANT, VARIANTS, Variant, variant

TICKS = os.sysconf('SC_CLK_TCK')
TIMED_NODES = ('mapping_node', 'exploration_node')
# First match wins, innermost frame first: (category, substrings of a py-spy frame).
CATEGORIES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ('DDS publish (serialise + send)', ('Publisher.publish', 'Service.send_response',
                                        'Client.call_async')),
    ('DDS take (receive + deserialise)', ('Executor._take_', )),
    ('message conversion', ('amslam_common/conversions', 'amslam_mapping/map_messages',
                            'amslam_sim/sim_node.py')),
    ('render', ('amslam_sim/render/',)),
    ('simulation', ('amslam_sim/',)),
    ('mapping', ('amslam_mapping/',)),
    ('planning', ('amslam_planning/',)),
    ('exploration', ('amslam_exploration/',)),
    ('execution', ('amslam_interaction/',)),
    ('rclpy executor', ('rclpy/',)),
)


def cpu_seconds(pid: int) -> dict[str, float]:
    """CPU seconds (user + system) of every thread of ``pid``, by thread name."""
    out: dict[str, float] = defaultdict(float)
    for task in Path(f'/proc/{pid}/task').iterdir():
        try:
            stat = (task / 'stat').read_text()
        except OSError:
            continue
        name = stat[stat.index('(') + 1:stat.rindex(')')]
        fields = stat.rsplit(')', 1)[1].split()
        out[name] += (int(fields[11]) + int(fields[12])) / TICKS
    return dict(out)


def cpu_ms_per(before: dict[str, dict[str, float]], after: dict[str, dict[str, float]],
               units: float) -> dict[str, Any]:
    """Per process: milliseconds of CPU per unit (agent step, second) between two
    :func:`cpu_seconds` readings, in all and by thread."""
    out: dict[str, Any] = {}
    for name, now in after.items():
        threads = {t: s - before[name].get(t, 0.0) for t, s in now.items()}
        out[name] = {'total': round(1000 * sum(threads.values()) / units, 2),
                     'threads': {t: round(1000 * s / units, 2)
                                 for t, s in sorted(threads.items()) if s > 0}}
    return out


def category(stack: list[str]) -> str:
    for frame in reversed(stack):
        for name, needles in CATEGORIES:
            if any(needle in frame for needle in needles):
                return name
    return 'other Python'


def categorise(raw: Path) -> dict[str, int]:
    """py-spy raw output (``frame;frame;... count`` per line) as samples per category."""
    counts: Counter[str] = Counter()
    for line in raw.read_text(errors='replace').splitlines():
        stack, _, n = line.rpartition(' ')
        if stack and n.isdigit():
            counts[category(stack.split(';')[1:])] += int(n)
    return dict(counts)


def with_timing(chosen: Variant, every: int) -> Variant:
    overrides = {node: dict(params) for node, params in chosen.overrides.items()}
    for node in TIMED_NODES:
        overrides.setdefault(node, {})['timing_log_every'] = every
    return Variant(chosen.name, chosen.purpose, overrides, chosen.parts)


def last_timing(log_dir: Path) -> dict[str, str]:
    out = {}
    for node in TIMED_NODES:
        lines = (log_dir / f'{node}.log').read_text(errors='replace').splitlines()
        timed = [line.split('timing ', 1)[1] for line in lines if 'timing per ' in line]
        if timed:
            out[node] = timed[-1]
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--split', default='alfred_dev_unseen')
    parser.add_argument('--indices', default='19,38,57,76,95')
    parser.add_argument('--warmup-index', type=int, default=0)
    parser.add_argument('--variant', default=DEFAULT_VARIANT, choices=sorted(VARIANTS))
    parser.add_argument('--py-spy', default=None, help='path of a py-spy binary')
    parser.add_argument('--rate', type=int, default=100, help='py-spy samples per second')
    parser.add_argument('--run-root', type=Path, default=Path('runs'))
    parser.add_argument('--domain-id', type=int, default=None)
    parser.add_argument('--ready-timeout', type=float, default=120.0)
    parser.add_argument('--idle-s', type=float, default=0.0,
                        help='then measure each thread\'s CPU for this long with no episode '
                             'running (ms of CPU per second: the cost that runs on a clock)')
    args = parser.parse_args()
    args.command = 'profile'
    chosen = with_timing(variant(args.variant), 100)
    indices = [int(i) for i in args.indices.split(',')]
    report: dict[str, Any] = {'split': args.split, 'variant': chosen.name, 'indices': indices}

    def body(probe: Any, launcher: GraphLauncher) -> int:
        client = GraphClient(probe, launcher)
        report['warm_up_s'] = round(client.warm_up(args.split, args.warmup_index, 0, 900.0), 2)
        client.run(EpisodeRequest(args.split, args.warmup_index, 0), chosen)
        pids = launcher.pids()
        spies: dict[str, tuple[subprocess.Popen[bytes], Path]] = {}
        if args.py_spy:
            for name, pid in pids.items():
                raw = launcher.run_dir / f'py-spy-{name}.txt'
                spies[name] = (subprocess.Popen(
                    [args.py_spy, 'record', '--pid', str(pid), '--format', 'raw', '--gil',
                     '--rate', str(args.rate), '--output', str(raw)],
                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL), raw)
            time.sleep(1.0)  # py-spy attaches (a fixed pause only in this benchmark)
        load_before = os.getloadavg()
        cpu_before = {name: cpu_seconds(pid) for name, pid in pids.items()}
        own_before = time.process_time()
        rows = [client.run(EpisodeRequest(args.split, i, 0), chosen) for i in indices]
        own = time.process_time() - own_before
        cpu_after = {name: cpu_seconds(pid) for name, pid in pids.items()}
        for process, _ in spies.values():
            process.send_signal(2)
        for process, _ in spies.values():
            process.wait(timeout=60)
        steps = sum(r['steps'] for r in rows)
        phases: Counter[str] = Counter()
        for r in rows:
            phases.update(r['phase_s'])
        wall = sum(r['wall_time_s'] for r in rows)
        report['agent_steps'] = steps
        report['wall_s'] = round(wall, 2)
        report['wall_ms_per_step'] = {p: round(1000 * s / steps, 2) for p, s in phases.items()}
        report['wall_ms_per_step']['total'] = round(1000 * wall / steps, 2)
        cpu = cpu_ms_per(cpu_before, cpu_after, steps)
        cpu['orchestrator'] = {'total': round(1000 * own / steps, 2)}
        report['cpu_ms_per_step'] = cpu
        report['cpu_ms_per_step_all'] = round(sum(v['total'] for v in cpu.values()), 2)
        if spies:
            profile: dict[str, Any] = {}
            for name, (_, raw) in spies.items():
                counts = categorise(raw) if raw.is_file() else {}
                total = sum(counts.values()) or 1
                node_ms = cpu[name]['total']
                profile[name] = {k: round(node_ms * v / total, 2) for k, v in
                                 sorted(counts.items(), key=lambda kv: -kv[1])}
            report['cpu_ms_per_step_by_category'] = profile
            overall: Counter[str] = Counter()
            for per_node in profile.values():
                overall.update(per_node)
            report['cpu_ms_per_step_by_category_all'] = {
                k: round(v, 2) for k, v in overall.most_common()}
        if args.idle_s > 0:
            idle_before = {name: cpu_seconds(pid) for name, pid in pids.items()}
            start = time.monotonic()
            time.sleep(args.idle_s)  # the measurement itself: CPU spent while nothing happens
            elapsed = time.monotonic() - start
            idle_after = {name: cpu_seconds(pid) for name, pid in pids.items()}
            idle = cpu_ms_per(idle_before, idle_after, elapsed)
            report['idle_cpu_ms_per_s'] = idle
            report['idle_cpu_ms_per_s_all'] = round(sum(v['total'] for v in idle.values()), 2)
        report['stage_timers'] = last_timing(launcher.log_dir)
        report['load_before'] = [round(x, 2) for x in load_before]
        report['load_after'] = [round(x, 2) for x in os.getloadavg()]
        report['run_dir'] = str(launcher.run_dir)
        return 0

    code = run_graph(args, amslam_graph(chosen.overrides, with_parser=False), body)
    print(json.dumps(report, indent=2), flush=True)
    return code


if __name__ == '__main__':
    sys.exit(main())
