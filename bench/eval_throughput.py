"""Evaluation throughput: episodes per hour of `orchestrate.py eval`, 1 and 2 workers, as JSON.

    .venv/bin/python bench/eval_throughput.py [--split alfred_dev_unseen] [--episodes 12]
        [--stride 19] [--workers 1 2] [--variant oracle-random-explore ...]
        [--subgoals oracle|parser] [--repo PATH ...] [--repeats 1] [--out DIR]

Each measurement runs a checkout's own ``orchestrate.py eval`` with that checkout's own venv
(``PATH/.venv/bin/python``; ``--repo`` may name several, this checkout is the default), as a
fresh process, on the same tasks, one after another (back to back), and reads the results it
wrote. Per run: ``episodes_per_hour`` over the whole command (graph start-up and the
simulator's first data read included, as a user sees it) and ``episodes_per_hour_warm`` (each
worker's first episode and start-up left out). A checkout whose eval has no ``--workers`` is
measured with one worker only. ``--repeats R`` alternates the checkouts R times (a loaded
machine drifts). The last object printed has the ratios: 2 vs 1 workers of the first checkout,
and the first checkout vs each other one at 1 worker.

Variants: ``--variant`` (repeatable) takes any name `orchestrate.py eval --variant` knows;
LEARNED_VARIANTS below lists the learned ones to add as they arrive (``--learned`` runs them).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_VARIANTS = ('oracle-random-explore',)
# (variant, subgoal source) of the learned agents; add each as it lands.
LEARNED_VARIANTS: tuple[tuple[str, str], ...] = (
    ('oracle-random-explore', 'parser'),   # the learned subgoal and target parsers
    ('oracle-random-explore', 'task'),     # the learned task reader
    ('multimodal-explore', 'oracle'),      # the multimodal exploration transformer
    ('learned-perception', 'parser'),      # segmenter + local-map CNN, no ground truth
)


def python_of(repo: Path) -> Path:
    python = repo / '.venv' / 'bin' / 'python'
    if not python.exists():
        raise SystemExit(f'{repo}: no .venv/bin/python (run `make venv` there)')
    return python


def supports_workers(repo: Path) -> bool:
    """Whether that checkout's eval has --workers."""
    done = subprocess.run([str(python_of(repo)), str(repo / 'orchestrate.py'), 'eval', '--help'],
                          capture_output=True, text=True, cwd=repo, timeout=120)
    return '--workers' in done.stdout


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def warm_rate(rows: list[dict[str, Any]]) -> float | None:
    """Episodes per hour with each worker's first episode left out: the workers run in
    parallel, so the slowest worker's episode time decides."""
    by_worker: dict[int, list[float]] = defaultdict(list)
    for row in rows:
        by_worker[int(row.get('worker', 0))].append(float(row['wall_time_s']))
    counted = sum(len(walls) - 1 for walls in by_worker.values())
    busiest = max((sum(walls[1:]) for walls in by_worker.values()), default=0.0)
    return round(3600.0 * counted / busiest, 1) if counted and busiest > 0 else None


def measure(repo: Path, args: argparse.Namespace, variant: str, subgoals: str, workers: int,
            scratch: Path) -> dict[str, Any]:
    out = scratch / f'{repo.name}-{variant}-{subgoals}-w{workers}-{time.time_ns()}'
    command = [str(python_of(repo)), str(repo / 'orchestrate.py'), 'eval', '--split', args.split,
               '--episodes', str(args.episodes), '--start', str(args.start), '--stride',
               str(args.stride), '--variant', variant, '--subgoals', subgoals, '--out', str(out),
               '--run-root', str(out / 'runs')]
    if workers > 1:
        command += ['--workers', str(workers)]
    env = dict(os.environ)
    env.pop('ROS_DOMAIN_ID', None)  # each run draws its own
    before = load()
    started = time.monotonic()
    done = subprocess.run(command, capture_output=True, text=True, cwd=repo, env=env,
                          timeout=args.timeout)
    wall = time.monotonic() - started
    rows = [json.loads(line) for line in (out / 'results.jsonl').read_text().splitlines()
            if line.strip()] if (out / 'results.jsonl').is_file() else []
    result: dict[str, Any] = {
        'repo': str(repo), 'variant': variant, 'subgoals': subgoals, 'workers': workers,
        'episodes': len(rows), 'exit_code': done.returncode, 'wall_s': round(wall, 1),
        'episodes_per_hour': round(3600.0 * len(rows) / wall, 1) if rows else 0.0,
        'episodes_per_hour_warm': warm_rate(rows),
        'mean_episode_s': round(sum(r['wall_time_s'] for r in rows) / len(rows), 2)
        if rows else None,
        'successes': sum(bool(r['success']) for r in rows),
        'load_before': before, 'load_after': load(), 'out': str(out),
    }
    if done.returncode != 0:
        result['stderr_tail'] = done.stderr[-2000:]
    return result


def ratios(results: list[dict[str, Any]], first: Path) -> dict[str, Any]:
    """2 vs 1 workers (first checkout) and first checkout vs the others at 1 worker, per
    variant, from the mean episodes per hour over the repeats."""
    rate: dict[tuple[str, str, str, int], list[float]] = defaultdict(list)
    for r in results:
        if r['episodes']:
            rate[(r['repo'], r['variant'], r['subgoals'], r['workers'])].append(
                r['episodes_per_hour'])
    mean = {k: sum(v) / len(v) for k, v in rate.items()}
    out: dict[str, Any] = {}
    for (repo, variant, subgoals, workers), value in mean.items():
        label = f'{variant}/{subgoals}'
        one = mean.get((repo, variant, subgoals, 1))
        if repo == str(first) and workers > 1 and one:
            out[f'{label}: {workers} workers vs 1'] = round(value / one, 2)
        if repo != str(first) and workers == 1:
            ours = mean.get((str(first), variant, subgoals, 1))
            if ours:
                out[f'{label}: {first.name} vs {Path(repo).name}, 1 worker'] = \
                    round(ours / value, 2)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--split', default='alfred_dev_unseen')
    parser.add_argument('--episodes', type=int, default=12)
    parser.add_argument('--start', type=int, default=0)
    parser.add_argument('--stride', type=int, default=19)
    parser.add_argument('--workers', type=int, nargs='+', default=[1, 2])
    parser.add_argument('--variant', action='append', default=None)
    parser.add_argument('--subgoals', default='oracle', choices=('oracle', 'parser'))
    parser.add_argument('--learned', action='store_true', help='also run LEARNED_VARIANTS')
    parser.add_argument('--repo', type=Path, action='append', default=None,
                        help='checkout to measure (repeatable; default this one)')
    parser.add_argument('--repeats', type=int, default=1)
    parser.add_argument('--timeout', type=float, default=3600.0)
    parser.add_argument('--out', type=Path, default=None, help='keep the results folders here')
    args = parser.parse_args()
    repos = [r.resolve() for r in (args.repo or [ROOT])]
    variants = [(v, args.subgoals) for v in (args.variant or DEFAULT_VARIANTS)]
    if args.learned:
        variants += [v for v in LEARNED_VARIANTS if v not in variants]
    plans = [(repo, workers) for repo in repos
             for workers in (args.workers if supports_workers(repo) else [1])]
    scratch = args.out or Path(tempfile.mkdtemp(prefix='eval-throughput-'))
    scratch.mkdir(parents=True, exist_ok=True)
    results = []
    for _ in range(args.repeats):
        for variant, subgoals in variants:
            for repo, workers in plans:
                result = measure(repo, args, variant, subgoals, workers, scratch)
                print(json.dumps(result), flush=True)
                results.append(result)
    print(json.dumps({'split': args.split, 'episodes': args.episodes, 'stride': args.stride,
                      'cpus': os.cpu_count(), 'ratios': ratios(results, repos[0]),
                      'runs': len(results)}), flush=True)
    return 0 if all(r['exit_code'] == 0 for r in results) else 1


if __name__ == '__main__':
    sys.exit(main())
