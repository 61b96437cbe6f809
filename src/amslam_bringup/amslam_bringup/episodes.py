"""orchestrate.py episode / eval: reset, explore, execute, evaluate, through the real graph."""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from amslam_bringup.graph import amslam_graph
from amslam_bringup.graph_run import run_graph
from amslam_bringup.launcher import GraphError, GraphLauncher
from amslam_bringup.report import format_episode_line, format_table, summarise_results
from amslam_bringup.runtime import log
from amslam_bringup.variants import DEFAULT_VARIANT, VARIANTS, Variant, variant
from amslam_common.calls import ServiceTimeoutError, call, wait_for_service
from amslam_common.progress import Progress

CommonArgs = Callable[[argparse.ArgumentParser], None]
PHASE_TIMEOUT_S = 900.0


def _episode_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--split', default='valid_unseen',
                        help='benchmark split, for example train, valid_unseen, alfred_valid_seen')
    parser.add_argument('--variant', default=DEFAULT_VARIANT, choices=sorted(VARIANTS),
                        help=f'agent variant (default {DEFAULT_VARIANT})')
    parser.add_argument('--subgoals', default='oracle', choices=('oracle', 'parser'),
                        help='subgoal source: ground truth, or the learned parsers')
    parser.add_argument('--seed', type=int, default=0, help='seed of the task and the agent')


def add_episode_parser(sub: Any, common: CommonArgs) -> None:
    parser = sub.add_parser('episode', help='start the graph and run one episode')
    common(parser)
    _episode_args(parser)
    parser.add_argument('--index', type=int, default=0, help='task index within the split')
    parser.add_argument('--json', type=Path, default=None, help='write the result here')
    parser.add_argument('--record-dir', type=Path, default=None,
                        help='save the frames and a picture of the map (PNG) here')
    parser.set_defaults(handler=run_episode_command)


def add_eval_parser(sub: Any, common: CommonArgs) -> None:
    parser = sub.add_parser('eval', help='run many episodes on one long-lived graph')
    common(parser)
    _episode_args(parser)
    parser.add_argument('--episodes', type=int, required=True,
                        help='how many episodes: task indices start, start+stride, ...')
    parser.add_argument('--start', type=int, default=0, help='first task index')
    parser.add_argument('--stride', type=int, default=1,
                        help='step between task indices (ALFRED splits are sorted by task type: '
                             'a stride spreads a sample over all of them)')
    parser.add_argument('--out', type=Path, required=True,
                        help='results folder: results.jsonl (one line per episode), summary.json')
    parser.add_argument('--resume', action='store_true', help='skip episodes already in --out')
    parser.set_defaults(handler=run_eval_command)


@dataclass
class EpisodeRequest:
    split: str
    index: int
    seed: int


class GraphClient:
    """Service clients of the orchestrator, spun by one executor on the probe node."""

    def __init__(self, probe: Any, launcher: GraphLauncher) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from std_srvs.srv import Trigger

        from amslam_msgs.srv import Evaluate, Execute, Explore, Reset

        self.probe = probe
        self.launcher = launcher
        self.executor = SingleThreadedExecutor(context=probe.context)
        self.executor.add_node(probe)
        self._types = {'Reset': Reset, 'Explore': Explore, 'Execute': Execute,
                       'Evaluate': Evaluate, 'Trigger': Trigger}
        self.mapping_reset = probe.create_client(Trigger, '/amslam/mapping/reset')
        self.reset = probe.create_client(Reset, '/sim/reset')
        self.explore = probe.create_client(Explore, '/amslam/exploration/run')
        self.execute = probe.create_client(Execute, '/amslam/execution/run')
        self.evaluate = probe.create_client(Evaluate, '/sim/evaluate')
        for client in (self.mapping_reset, self.reset, self.explore, self.execute, self.evaluate):
            if not wait_for_service(self.executor, client, 30.0):
                raise GraphError(f'service {client.srv_name} is not available')

    def _call(self, client: Any, request: Any, timeout_s: float, attempts: int = 1) -> Any:
        """One service call; ``attempts`` > 1 asks again after a timeout (idempotent services
        only: a reply can be lost when the server has not yet matched the client's reply reader,
        which Fast DDS reports as "failed to send response (timeout)" on a loaded host)."""
        for attempt in range(1, attempts + 1):
            try:
                return call(self.executor, client, request, timeout_s, self.launcher.check)
            except ServiceTimeoutError as error:
                if attempt == attempts:
                    raise GraphError(str(error)) from error
                log(f'{error}; asking again ({attempt + 1}/{attempts})')
        raise AssertionError('unreachable')

    def run(self, request: EpisodeRequest, chosen: Variant) -> dict[str, Any]:
        """One episode: reset the map and the simulator, explore, execute, evaluate."""
        start = time.monotonic()
        reply = self._call(self.mapping_reset, self._types['Trigger'].Request(), 15.0,
                           attempts=3)
        if not reply.success:
            raise GraphError(f'mapping reset failed: {reply.message}')
        reset = self._call(self.reset, self._types['Reset'].Request(
            split=request.split, index=request.index, seed=request.seed), 60.0, attempts=2)
        if not reset.success:
            raise EpisodeInputError(reset.message)
        task = reset.task
        explored = self._call(self.explore, self._types['Explore'].Request(task=task),
                              PHASE_TIMEOUT_S)
        executed = self._call(self.execute, self._types['Execute'].Request(task=task),
                              PHASE_TIMEOUT_S)
        judged = self._call(self.evaluate, self._types['Evaluate'].Request(), 30.0, attempts=2)
        return _result(request, chosen, task, explored, executed, judged,
                       time.monotonic() - start)


class EpisodeInputError(ValueError):
    """The simulator refused the reset (unknown split, index out of range)."""


def _result(request: EpisodeRequest, chosen: Variant, task: Any, explored: Any, executed: Any,
            judged: Any, wall_s: float) -> dict[str, Any]:
    return {
        'split': request.split, 'index': request.index, 'seed': request.seed,
        'task_id': task.task_id, 'task_type': task.task_type, 'scene_id': task.scene_id,
        'goal': task.goal_text,
        'variant': chosen.name, 'parts': chosen.parts,
        'parameters': {node: dict(p) for node, p in chosen.overrides.items()},
        'success': bool(judged.task_success),
        'goal_conditions_met': judged.goal_conditions_met,
        'goal_conditions_total': judged.goal_conditions_total,
        'steps': judged.steps, 'failures': judged.failures, 'expert_steps': judged.expert_steps,
        'exploration': {
            'ok': explored.success, 'message': explored.message,
            'stop_reason': explored.stop_reason, 'steps': explored.steps,
            'policy_steps': explored.policy_steps, 'failures': explored.failures,
            'coverage': explored.coverage,
            'coverage_efficiency': round(float(explored.coverage_efficiency), 4),
        },
        'execution': {
            'ok': executed.success, 'message': executed.message,
            'stop_reason': executed.stop_reason, 'subgoals_total': executed.subgoals_total,
            'subgoals_completed': executed.subgoals_completed, 'log': list(executed.log),
        },
        'waypoints': [{'row': w.row, 'col': w.col, 'rotation': w.rotation, 'horizon': w.horizon,
                       'source': w.source, 'reason': w.reason} for w in executed.waypoints],
        'wall_time_s': round(wall_s, 3),
    }


def run_episode_command(args: argparse.Namespace) -> int:
    chosen = variant(args.variant, args.subgoals, args.seed)
    request = EpisodeRequest(args.split, args.index, args.seed)

    def body(probe: Any, launcher: GraphLauncher) -> int:
        client = GraphClient(probe, launcher)
        recorder = None
        if args.record_dir is not None:
            from amslam_bringup.recorder import EpisodeRecorder

            recorder = EpisodeRecorder(probe, args.record_dir)
        try:
            result = client.run(request, chosen)
        except EpisodeInputError as error:
            log(f'error: {error}')
            return 2
        if recorder is not None:
            recorder.finish(client.executor, result)
        print(format_episode_line(result), flush=True)
        if args.json is not None:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(result, indent=2) + '\n')
        return 0

    specs = amslam_graph(chosen.overrides, with_parser=args.subgoals == 'parser')
    return run_graph(args, specs, body)


def _finished(results_path: Path) -> set[tuple[str, int, int]]:
    done: set[tuple[str, int, int]] = set()
    if not results_path.is_file():
        return done
    for line in results_path.read_text().splitlines():
        try:
            row = json.loads(line)
            done.add((row['split'], row['index'], row['seed']))
        except (json.JSONDecodeError, KeyError):
            continue  # a line cut short by a crash: that episode runs again
    return done


def _append(path: Path, row: dict[str, Any]) -> None:
    with path.open('a', encoding='utf-8') as stream:
        stream.write(json.dumps(row) + '\n')
        stream.flush()
        os.fsync(stream.fileno())


def eval_indices(start: int, episodes: int, stride: int, done: set[int]) -> list[int]:
    """Task indices start, start + stride, ... (``episodes`` of them) that are not yet done."""
    if episodes < 1 or stride < 1 or start < 0:
        raise ValueError('--episodes and --stride must be at least 1, --start at least 0')
    return [i for i in range(start, start + episodes * stride, stride) if i not in done]


def run_eval_command(args: argparse.Namespace) -> int:
    chosen = variant(args.variant, args.subgoals, args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    results_path = args.out / 'results.jsonl'
    if results_path.exists() and not args.resume:
        log(f'error: {results_path} exists; pass --resume to continue it or choose another --out')
        return 2
    done = _finished(results_path) if args.resume else set()
    try:
        indices = eval_indices(args.start, args.episodes, args.stride,
                               {i for split, i, seed in done
                                if (split, seed) == (args.split, args.seed)})
    except ValueError as error:
        log(f'error: {error}')
        return 2
    log(f'{len(indices)} episodes to run ({len(done)} already in {results_path})')

    def body(probe: Any, launcher: GraphLauncher) -> int:
        client = GraphClient(probe, launcher)
        bar = Progress(len(indices), label=f'eval {args.split} {chosen.name}')
        for index in indices:
            try:
                row = client.run(EpisodeRequest(args.split, index, args.seed), chosen)
            except EpisodeInputError as error:
                log(f'error at index {index}: {error}')
                return 2
            _append(results_path, row)
            bar.update(1, f"{'ok' if row['success'] else '--'} {row['task_type']}")
            _write_summary(args.out, results_path, chosen)
        bar.close()
        summary = _write_summary(args.out, results_path, chosen)
        print(format_table(summary), flush=True)
        return 0

    specs = amslam_graph(chosen.overrides, with_parser=args.subgoals == 'parser')
    return run_graph(args, specs, body)


def _write_summary(out: Path, results_path: Path, chosen: Variant) -> dict[str, Any]:
    rows = [json.loads(line) for line in results_path.read_text().splitlines() if line.strip()]
    summary = summarise_results(rows)
    summary['variant'] = chosen.name
    summary['parts'] = chosen.parts
    (out / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    return summary
