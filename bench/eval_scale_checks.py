"""The evaluation-at-scale checks of docs/evaluation.md, rerunnable on any machine; prints JSON.

    .venv/bin/python bench/eval_scale_checks.py endurance [--split alfred_dev_unseen]
        [--episodes 100] [--stride 7] [--workers 2] [--kill mapping_node] [--kill-after 30]
    .venv/bin/python bench/eval_scale_checks.py shards [--split alfred_dev_unseen]
        [--episodes 20] [--stride 38] [--shards 2]

``endurance``: one ``orchestrate.py eval`` of ``--episodes`` episodes; after ``--kill-after``
results it kills (SIGKILL) ``--kill`` of worker 0 (its pid from the run's status.json). Reports
the number of results, the failed episodes and why, every node's RSS and open fds after its
first episode and at the end with the growth (the largest one too), the restarts, and the
processes left behind (summary.json, then /proc once more).

``shards``: the same selection as one unsharded eval and as ``--shards`` evals with
``--shard i/n``, all started at once as separate processes (as a scheduler's array would),
then ``orchestrate.py merge``; reports whether every episode's result is the same (timing
fields aside) and the summaries' metrics side by side.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from amslam_bringup.resources import alive
from amslam_bringup.results import comparable, read_results

ROOT = Path(__file__).resolve().parents[1]

METRICS = ('episodes', 'sr', 'gc', 'plw_sr', 'plw_gc', 'coverage', 'coverage_efficiency')


def orchestrate(*args: str | Path, log: Path) -> subprocess.Popen[str]:
    stream = log.open('w')
    env = dict(os.environ)
    env.pop('ROS_DOMAIN_ID', None)
    return subprocess.Popen([sys.executable, str(ROOT / 'orchestrate.py'), *map(str, args)],
                            stdout=subprocess.DEVNULL, stderr=stream, text=True, cwd=ROOT,
                            env=env, start_new_session=True)


def count_rows(out: Path) -> int:
    path = out / 'results.jsonl'
    return len(path.read_text().splitlines()) if path.is_file() else 0


def endurance(args: argparse.Namespace, scratch: Path) -> dict[str, Any]:
    out, log = scratch / 'endurance', scratch / 'endurance.log'
    started = time.monotonic()
    process = orchestrate('eval', '--split', args.split, '--episodes', str(args.episodes),
                          '--stride', str(args.stride), '--variant', args.variant,
                          '--workers', str(args.workers), '--out', out,
                          '--run-root', scratch / 'runs', log=log)
    killed: dict[str, Any] = {}
    while process.poll() is None:
        if not killed and count_rows(out) >= args.kill_after:
            status = json.loads((out / 'status.json').read_text())
            pid = int(status['workers']['0']['node_pids'][args.kill])
            os.kill(pid, signal.SIGKILL)
            killed = {'node': args.kill, 'worker': 0, 'pid': pid,
                      'after_results': count_rows(out)}
        time.sleep(0.5)
    wall = time.monotonic() - started
    summary = json.loads((out / 'summary.json').read_text())
    rows = read_results(out / 'results.jsonl').rows
    every_pid = {r['pid'] for nodes in summary['resources'].values()
                 for runs in nodes.values() for r in runs}
    growth = {f'{worker}/{node}': [r.get('growth_pct') for r in runs]
              for worker, nodes in summary['resources'].items() for node, runs in nodes.items()}
    return {
        'check': 'endurance', 'split': args.split, 'episodes': args.episodes,
        'stride': args.stride, 'workers': args.workers, 'exit_code': process.returncode,
        'wall_s': round(wall, 1), 'results': len(rows),
        'distinct_indices': len({r['index'] for r in rows}),
        'killed': killed, 'errors': summary.get('errors', {}),
        'failed_episodes': summary.get('failed_episodes', []),
        'sr': summary.get('sr'), 'gc': summary.get('gc'),
        'leak': summary.get('leak'), 'growth_pct': growth,
        'episodes_per_node_process': {f'{w}/{n}': [r.get('episodes', 0) for r in runs]
                                      for w, nodes in summary['resources'].items()
                                      for n, runs in nodes.items()},
        'processes_left': summary.get('processes_left'),
        'node_pids_alive_now': sorted(p for p in every_pid if alive(p)),
        'run': summary.get('runs', [{}])[-1], 'out': str(out),
        'load_after': [round(x, 2) for x in os.getloadavg()],
    }


def shards(args: argparse.Namespace, scratch: Path) -> dict[str, Any]:
    selection = ('--split', args.split, '--episodes', str(args.episodes), '--stride',
                 str(args.stride), '--variant', args.variant)
    runs = {'whole': ()} | {f'shard{i}': ('--shard', f'{i}/{args.shards}')
                            for i in range(args.shards)}
    processes = {}
    started = time.monotonic()
    base = random.SystemRandom().randint(1, 200 - len(runs))
    for offset, (name, extra) in enumerate(runs.items()):
        domain = str(base + offset)  # each graph its own domain (one host)
        processes[name] = orchestrate('eval', *selection, *extra, '--out', scratch / name,
                                      '--run-root', scratch / 'runs', '--domain-id', domain,
                                      log=scratch / f'{name}.log')
    codes = {name: p.wait() for name, p in processes.items()}
    merged = scratch / 'merged'
    merge = orchestrate('merge', *[scratch / n for n in runs if n != 'whole'], '--out', merged,
                        log=scratch / 'merge.log')
    codes['merge'] = merge.wait()
    whole = sorted(read_results(scratch / 'whole' / 'results.jsonl').rows,
                   key=lambda r: r['index'])
    joined = read_results(merged / 'results.jsonl').rows
    differing = [a['index'] for a, b in zip(whole, joined, strict=False)
                 if comparable(a) != comparable(b)]
    summaries = {name: json.loads((path / 'summary.json').read_text())
                 for name, path in (('whole', scratch / 'whole'), ('merged', merged))}
    return {
        'check': 'shards', 'split': args.split, 'episodes': args.episodes,
        'stride': args.stride, 'shards': args.shards, 'exit_codes': codes,
        'wall_s': round(time.monotonic() - started, 1),
        'indices_whole': [r['index'] for r in whole],
        'indices_merged': [r['index'] for r in joined],
        'same_results': not differing and len(whole) == len(joined) == args.episodes,
        'differing_indices': differing,
        'metrics': {name: {k: s.get(k) for k in METRICS} for name, s in summaries.items()},
        'out': str(scratch),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='check', required=True)
    for name, episodes, stride in (('endurance', 100, 7), ('shards', 20, 38)):
        p = sub.add_parser(name)
        p.add_argument('--split', default='alfred_dev_unseen')
        p.add_argument('--episodes', type=int, default=episodes)
        p.add_argument('--stride', type=int, default=stride)
        p.add_argument('--variant', default='oracle-random-explore')
        p.add_argument('--out', type=Path, default=None)
    sub.choices['endurance'].add_argument('--workers', type=int, default=2)
    sub.choices['endurance'].add_argument('--kill', default='mapping_node')
    sub.choices['endurance'].add_argument('--kill-after', type=int, default=30)
    sub.choices['shards'].add_argument('--shards', type=int, default=2)
    args = parser.parse_args()
    scratch = args.out or Path(tempfile.mkdtemp(prefix=f'eval-{args.check}-'))
    scratch.mkdir(parents=True, exist_ok=True)
    report = endurance(args, scratch) if args.check == 'endurance' else shards(args, scratch)
    print(json.dumps(report, indent=2), flush=True)
    ok = report.get('exit_code', 0) == 0 and all(c == 0 for c in
                                                   report.get('exit_codes', {}).values())
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
