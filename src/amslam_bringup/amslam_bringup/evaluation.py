"""orchestrate.py eval: many episodes on long-lived graphs, side by side, into one results.jsonl.

    orchestrate.py eval --split S --episodes N --variant V --out DIR [--start I] [--stride K]
                        [--workers W] [--shard i/n] [--resume] [--episode-limit SECONDS]
                        [--floor-plans NAMES|segmenter-validation]

The task indices are start, start + stride, ... (N of them), counted within the tasks on
``--floor-plans`` when given (:mod:`task_filter`); ``--shard i/n`` keeps every n-th
of them from the i-th (:mod:`shards`), for running one evaluation as n jobs of a scheduler;
``--resume`` leaves out those already in ``DIR/results.jsonl``. ``--workers W`` starts W worker
processes (:mod:`worker`), each with its own graph, ROS_DOMAIN_ID (consecutive ones) and run
folder (``<run root>/<stamp>-eval/w<k>``), and hands each the next index when it is free. Only
this process writes ``results.jsonl`` (one line per episode, flushed at once) and
``summary.json`` (rewritten after every episode; the node processes' memory and file
descriptors, the throughput and the processes left behind are added at the end);
``status.json`` says which worker runs where (domain, run folder, node pids).
"""

from __future__ import annotations

import argparse
import json
import os
import queue
import subprocess
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from amslam_bringup.dispatch import Dispatch
from amslam_bringup.episodes import chosen_variant, episode_args
from amslam_bringup.graph_run import choose_domain
from amslam_bringup.limits import (
    DEFAULT_EPISODE_LIMIT_S,
    EpisodeError,
    failure_row,
)
from amslam_bringup.parameter_overrides import PARTS_KEY
from amslam_bringup.report import build_summary, format_table, write_summary
from amslam_bringup.resources import left_behind, worst_growth
from amslam_bringup.results import (
    RESULTS,
    Results,
    ResultsError,
    append_row,
    check_same_run,
    done_indices,
    read_results,
    set_aside_broken,
)
from amslam_bringup.runtime import Shutdown, install_signal_handlers, log, make_run_dir
from amslam_bringup.shards import Shard, eval_indices, parse_shard, shard_of
from amslam_bringup.task_filter import floor_plan_filter, floor_plan_tasks
from amslam_bringup.variants import Variant
from amslam_bringup.workers import (
    PIN_CHOICES,
    WorkerConfig,
    WorkerProcess,
    start_worker,
    worker_cpus,
)
from amslam_common.progress import Progress

MAX_RESPAWNS = 2        # per worker slot, after a worker process itself died
LEFTOVER_WAIT_S = 10.0  # how long the end of a run waits for the last processes to go
Event = tuple[int, int, dict[str, Any] | None]


def add_eval_parser(sub: Any, common: Any) -> None:
    parser = sub.add_parser('eval', help='run many episodes on long-lived graphs')
    common(parser)
    episode_args(parser)
    parser.add_argument('--episodes', type=int, required=True,
                        help='how many episodes: task indices start, start+stride, ...')
    parser.add_argument('--start', type=int, default=0, help='first task index')
    parser.add_argument('--stride', type=int, default=1,
                        help='step between task indices (ALFRED splits are sorted by task type: '
                             'a stride spreads a sample over all of them)')
    parser.add_argument('--out', type=Path, required=True,
                        help='results folder: results.jsonl (one line per episode), summary.json')
    parser.add_argument('--floor-plans', default='', metavar='NAMES',
                        help="only the split's tasks on these floor plans (comma-separated; "
                             "'segmenter-validation' = the alfred_train floor plans the learned "
                             'models held out, where agent settings are chosen); --start, '
                             '--stride and --episodes then count within them')
    parser.add_argument('--resume', action='store_true',
                        help='continue the results in --out: run only the episodes not there')
    parser.add_argument('--workers', type=int, default=1,
                        help='graphs side by side, each its own processes and ROS_DOMAIN_ID')
    parser.add_argument('--pin-cpus', choices=PIN_CHOICES, default='auto',
                        help="auto: with 2 or more workers (no more than the CPUs), each "
                        "worker's processes run on their own CPUs; off: the scheduler decides")
    parser.add_argument('--shard', default='0/1', metavar='I/N',
                        help='run shard I (0-based) of N of the selected indices (every N-th, '
                             'from the I-th); merge the shards with `orchestrate.py merge`')
    parser.add_argument('--episode-limit', type=float, default=DEFAULT_EPISODE_LIMIT_S,
                        metavar='SECONDS', help='wall-clock limit of one episode: past it the '
                        'episode is a failure (reason recorded), its stuck node restarted')
    parser.set_defaults(handler=run_eval_command)


def select_indices(start: int, episodes: int, stride: int, shard: Shard,
                   done: set[int], candidates: Sequence[int] | None = None) -> list[int]:
    """The shard's part of the selected indices, less those done (sharding comes first, so a
    resumed shard is still the same shard). With ``candidates`` (``--floor-plans``), start,
    stride and episodes count positions in that list, past its end nothing."""
    positions = eval_indices(start, episodes, stride)
    chosen = positions if candidates is None else [
        candidates[p] for p in positions if p < len(candidates)]
    return [i for i in shard_of(chosen, shard) if i not in done]


def _prepare(args: argparse.Namespace, chosen: Variant) -> tuple[Results, list[int]]:
    """The results already there and the indices to run; ValueError / ResultsError explain."""
    shard = parse_shard(args.shard)
    if args.workers < 1:
        raise ValueError(f'--workers must be at least 1, got {args.workers}')
    if args.episode_limit <= 0:
        raise ValueError(f'--episode-limit must be positive, got {args.episode_limit}')
    results_path = args.out / RESULTS
    if results_path.exists() and not args.resume:
        raise ResultsError(f'{results_path} exists; pass --resume to continue it or choose '
                           'another --out')
    results = read_results(results_path)
    done: set[int] = set()
    if args.resume:
        check_same_run(results.rows, chosen.name, args.subgoals,
                       chosen.parts.get(PARTS_KEY, ''))
        moved = set_aside_broken(results)
        if moved is not None:
            log(f'{len(results.broken)} broken line(s) of {results_path} moved to {moved} '
                f'({results.describe_broken()}); those episodes run again')
        done = done_indices(results.rows, args.split, args.seed)
    floor_plans = floor_plan_filter(getattr(args, 'floor_plans', ''))
    candidates = floor_plan_tasks(args.split, floor_plans) if floor_plans else None
    return results, select_indices(args.start, args.episodes, args.stride, shard, done,
                                   candidates)


def run_eval_command(args: argparse.Namespace) -> int:
    try:
        chosen = chosen_variant(args)
        args.out.mkdir(parents=True, exist_ok=True)
        results, indices = _prepare(args, chosen)
    except (ValueError, ResultsError) as error:
        log(f'error: {error}')
        return 2
    log(f'{len(indices)} episodes to run ({len(results.rows)} already in {results.path}), '
        f'shard {args.shard}, {min(args.workers, max(len(indices), 1))} worker(s)')
    return Evaluation(args, chosen, results, indices).run()


class Evaluation:
    """Runs the indices on worker processes and keeps the results folder up to date."""

    def __init__(self, args: argparse.Namespace, chosen: Variant, results: Results,
                 indices: list[int]) -> None:
        self.args, self.chosen = args, chosen
        self.out: Path = args.out
        self.results_path = results.path
        self.rows: list[dict[str, Any]] = list(results.rows)
        self.indices = indices
        self.dispatch = Dispatch(indices)
        self.events: queue.Queue[Event] = queue.Queue()
        self.workers: dict[int, WorkerProcess] = {}
        self.generation: Counter[int] = Counter()
        self.ended: set[int] = set()
        self.resources: dict[str, Any] = {}
        self.startup_s: dict[str, float] = {}
        self.all_pids: set[int] = set()
        self.code = 0
        self.ran = 0
        self.prior_runs = _prior_runs(self.out) if args.resume else []
        count = min(args.workers, max(len(indices), 1))
        self.config = WorkerConfig(args.split, chosen.name, args.subgoals, args.seed,
                                   args.episode_limit, args.ready_timeout,
                                   worker_cpus(count, os.sched_getaffinity(0),
                                               getattr(args, 'pin_cpus', 'auto')),
                                   tuple(args.param))
        self.bar = Progress(len(indices), label=f'eval {args.split} {chosen.name}')

    # -- the run --------------------------------------------------------------------------------
    def run(self) -> int:
        install_signal_handlers()
        started = time.monotonic()
        count = min(self.args.workers, max(len(self.indices), 1)) if self.indices else 0
        try:
            if count:
                self.base_domain = choose_domain(self.args.domain_id, span=count)
                self.run_root = make_run_dir(self.args.run_root, 'eval')
                for slot in range(count):
                    self._spawn(slot)
                self._loop()
        except ValueError as error:
            log(f'error: {error}')
            self.code = 2
        except Shutdown as signal_name:
            log(f'{signal_name}: stopping the workers')
            self.code = 130
        finally:
            for worker in self.workers.values():
                worker.stop()
            left = self._left_behind()
            summary = self._write_summary(time.monotonic() - started, final=True, left=left)
        self.bar.close()
        print(format_table(summary), flush=True)
        if left:
            log(f'error: processes left behind: {left}')
        return self.code or (1 if left else 0)

    def _spawn(self, slot: int) -> None:
        self.generation[slot] += 1
        gen = self.generation[slot]
        name = f'w{slot}' if gen == 1 else f'w{slot}-{gen}'
        domain = self.base_domain + slot
        worker = start_worker(self.config, slot, domain, self.run_root / name, self.events, gen)
        self.workers[slot] = worker
        self.all_pids.add(worker.process.pid)
        self._feed(slot)  # its first task now: the worker warms its simulator up with it
        cpus = self.config.cpus_of(slot)
        log(f'worker {slot}: ROS_DOMAIN_ID={domain}, run folder {worker.run_dir} '
            f'(export ROS_DOMAIN_ID={domain} to look at it)'
            + (f', CPUs {",".join(map(str, sorted(cpus)))}' if cpus else ''))
        self._write_status()

    def _loop(self) -> None:
        while len(self.ended) < len(self.workers):
            try:
                slot, gen, event = self.events.get(timeout=1.0)
            except queue.Empty:
                continue
            if gen != self.generation[slot]:
                continue  # a replaced worker's last words
            if event is None:
                self._on_exit(slot)
            else:
                self._on_event(slot, event)

    def _on_event(self, slot: int, event: dict[str, Any]) -> None:
        worker = self.workers[slot]
        kind = event.get('event')
        if kind == 'ready':
            worker.ready_at = time.monotonic()
            worker.note_pids(event.get('pids', {}))
            self.all_pids.update(worker.all_pids)
            self.startup_s[worker.run_dir.name] = round(worker.ready_at - worker.started_at, 2)
            log(f'worker {slot} ready in {worker.ready_at - worker.started_at:.1f} s (the '
                f"simulator's first reset {event.get('warm_up_s', 0):.1f} s of it)")
            self._write_status()
        elif kind == 'result':
            self._record(slot, event['row'])
            self._feed(slot)
        elif kind == 'restarted':
            worker.note_pids({event['node']: event['pid']})
            self.all_pids.update(worker.all_pids)
            log(f"worker {slot}: node '{event['node']}' started again (pid {event['pid']})")
            self._write_status()
        elif kind == 'input_error':
            log(f"error at index {event['index']}: {event['message']}; nothing more is started")
            self.dispatch.lost(slot)
            self.dispatch.cancel_pending()
            self.code = 2
        elif kind == 'resources':
            self.resources[worker.run_dir.name] = event.get('nodes', {})
        else:
            log(f'worker {slot} said something unexpected: {event}')

    def _feed(self, slot: int) -> None:
        index = self.dispatch.next_for(slot)
        if index is None:
            self.workers[slot].close_input()
        else:
            self.workers[slot].send_index(index)

    def _record(self, slot: int, row: dict[str, Any]) -> None:
        self.dispatch.finished(slot, int(row['index']))
        append_row(self.results_path, row)
        self.rows.append(row)
        self.ran += 1
        verdict = 'ok' if row['success'] else ('!!' if row.get('error') else '--')
        self.bar.update(1, f"{verdict} {row['task_type']}")
        self._write_summary(None)

    def _on_exit(self, slot: int) -> None:
        worker = self.workers[slot]
        code: int | None
        try:
            code = worker.process.wait(timeout=30)
        except subprocess.TimeoutExpired:  # its output ended but it does not exit
            code = worker.stop()
        lost = self.dispatch.lost(slot)
        if lost is None and worker.closed:
            self.ended.add(slot)
            return
        reason = (f'worker {slot} (pid {worker.process.pid}) exited with code {code}'
                  + ('' if worker.ready_at else ' before its graph was ready'))
        log(f'{reason}; the end of {worker.log_path}:\n{worker.log_tail()}')
        if lost is not None:
            error = EpisodeError('worker_died', reason, '', worker.log_tail())
            base = {'split': self.args.split, 'index': lost, 'seed': self.args.seed,
                    'variant': self.chosen.name, 'parts': self.chosen.parts,
                    'parameters': {n: dict(p) for n, p in self.chosen.overrides.items()}}
            row = failure_row(base, error, 0.0)
            row['worker'] = slot
            self.dispatch.in_flight[slot] = lost
            self._record(slot, row)
        if self.dispatch.pending and self.generation[slot] <= MAX_RESPAWNS and self.code == 0:
            self._spawn(slot)
        else:
            self.ended.add(slot)
            if self.dispatch.pending and not set(self.workers) - self.ended:
                log('error: no worker left; the rest of the episodes did not run')
                self.dispatch.cancel_pending()
                self.code = self.code or 1

    # -- bookkeeping ----------------------------------------------------------------------------
    def _left_behind(self) -> list[int]:
        deadline = time.monotonic() + LEFTOVER_WAIT_S
        left = left_behind(self.all_pids)
        while left and time.monotonic() < deadline:
            time.sleep(0.2)
            left = left_behind(self.all_pids)
        return left

    def _run_info(self, wall_s: float | None) -> dict[str, Any]:
        info: dict[str, Any] = {
            'workers': len(self.workers), 'shard': self.args.shard,
            'floor_plans': getattr(self.args, 'floor_plans', ''),
            'episodes_selected': len(self.indices), 'episodes_run': self.ran,
            'episode_limit_s': self.args.episode_limit,
            'domain_ids': {w.run_dir.name: w.domain_id for w in self.workers.values()},
            'run_dirs': {w.run_dir.name: str(w.run_dir) for w in self.workers.values()},
            'startup_s': dict(self.startup_s),
        }
        if wall_s is not None:
            info['wall_s'] = round(wall_s, 2)
            info['episodes_per_hour'] = round(3600.0 * self.ran / wall_s, 1) if wall_s else 0.0
        return info

    def _write_summary(self, wall_s: float | None, final: bool = False,
                       left: list[int] | None = None) -> dict[str, Any]:
        summary = build_summary(self.rows)
        summary.setdefault('variant', self.chosen.name)
        summary.setdefault('parts', self.chosen.parts)
        summary['runs'] = [*self.prior_runs, self._run_info(wall_s)]
        if final:
            summary['resources'] = self.resources
            summary['leak'] = worst_growth(self.resources.values())
            summary['processes_left'] = left or []
        write_summary(self.out, summary)
        return summary

    def _write_status(self) -> None:
        status = {str(slot): {'pid': w.process.pid, 'domain_id': w.domain_id,
                              'run_dir': str(w.run_dir), 'node_pids': w.node_pids,
                              'ready': w.ready_at is not None}
                  for slot, w in self.workers.items()}
        tmp = self.out / 'status.json.tmp'
        tmp.write_text(json.dumps({'workers': status}, indent=2) + '\n', encoding='utf-8')
        tmp.replace(self.out / 'status.json')


def _prior_runs(out: Path) -> list[dict[str, Any]]:
    """The ``runs`` of an earlier summary.json in ``out`` (a resumed evaluation adds its own)."""
    try:
        summary = json.loads((out / 'summary.json').read_text(encoding='utf-8'))
    except (OSError, json.JSONDecodeError):
        return []
    runs = summary.get('runs', [])
    return runs if isinstance(runs, list) else []
