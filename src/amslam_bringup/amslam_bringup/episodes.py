"""orchestrate.py episode: reset, explore, execute, evaluate, through the real graph; the
client that drives one episode (used by every command that runs episodes)."""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from amslam_bringup.episode_progress import EpisodeProgressLine
from amslam_bringup.graph import amslam_graph
from amslam_bringup.graph_run import run_graph
from amslam_bringup.launcher import GraphError, GraphLauncher
from amslam_bringup.limits import Deadline, EpisodeTimeoutError, patient_variant
from amslam_bringup.parameter_overrides import apply_overrides
from amslam_bringup.report import format_episode_line
from amslam_bringup.runtime import log
from amslam_bringup.shards import eval_indices
from amslam_bringup.variants import DEFAULT_VARIANT, VARIANTS, Variant, variant
from amslam_common.calls import ServiceTimeoutError, call, wait_for_service

__all__ = ['EpisodeInputError', 'EpisodeRequest', 'GraphClient', 'ServiceStuckError',
           'add_episode_parser', 'chosen_variant', 'episode_args', 'eval_indices',
           'run_episode_command']

CommonArgs = Callable[[argparse.ArgumentParser], None]
PHASE_TIMEOUT_S = 900.0


def episode_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--split', default='valid_unseen',
                        help='benchmark split, for example train, valid_unseen, alfred_valid_seen')
    parser.add_argument('--variant', default=DEFAULT_VARIANT, choices=sorted(VARIANTS),
                        help=f'agent variant (default {DEFAULT_VARIANT})')
    parser.add_argument('--subgoals', default='oracle', choices=('oracle', 'parser', 'task'),
                        help='subgoal source: ground truth, the learned parsers, or the task '
                             'reader (the whole task at once)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the task and the agent')
    parser.add_argument('--param', action='append', default=[], metavar='NODE.NAME=VALUE',
                        help="a node parameter over the variant's (repeatable; recorded in the "
                        'results), e.g. exploration_node.multimodal_checkpoint=PATH.pt')


def chosen_variant(args: argparse.Namespace) -> Variant:
    """The variant the arguments name: its subgoal source and seed, the patient limits and the
    ``--param`` overrides applied; ValueError explains a bad name or override."""
    return apply_overrides(patient_variant(variant(args.variant, args.subgoals, args.seed)),
                           args.param)


def add_episode_parser(sub: Any, common: CommonArgs) -> None:
    parser = sub.add_parser('episode', help='start the graph and run one episode')
    common(parser)
    episode_args(parser)
    parser.add_argument('--index', type=int, default=0, help='task index within the split')
    parser.add_argument('--json', type=Path, default=None, help='write the result here')
    parser.add_argument('--record-dir', type=Path, default=None,
                        help='save the frames and a picture of the map (PNG) here')
    parser.add_argument('--quiet', action='store_true',
                        help='no progress line while the episode runs (only the result line)')
    parser.set_defaults(handler=run_episode_command)


@dataclass
class EpisodeRequest:
    split: str
    index: int
    seed: int


class ServiceStuckError(GraphError):
    """A service of the graph did not answer in time (``service``: its name)."""

    def __init__(self, message: str, service: str) -> None:
        super().__init__(message)
        self.service = service


class GraphClient:
    """Service clients of the orchestrator, spun by one executor on the probe node.

    :meth:`run` drives one episode; with a :class:`~amslam_bringup.limits.Deadline` every call
    waits at most for what is left of the episode's limit. :attr:`known` holds what is known of
    the episode in progress (its task once the reset answered), for the result of an episode
    that does not finish.
    """

    deadline: Deadline | None = None
    progress: EpisodeProgressLine | None = None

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
        self.known: dict[str, Any] = {}
        self.wait_services()

    def watch(self, progress: EpisodeProgressLine) -> None:
        """Feed ``progress`` from the agent states and the execution phase's current subgoal
        while an episode runs (the probe spins during every service call)."""
        from amslam_common.qos import LATCHED_QOS, STEP_QOS
        from amslam_msgs.msg import AgentState, Subgoal

        self.progress = progress
        self.probe.create_subscription(
            AgentState, '/amslam/agent_state',
            lambda m: progress.state(m.step_count, m.failure_count), STEP_QOS)
        self.probe.create_subscription(
            Subgoal, '/amslam/execution/subgoal',
            lambda m: progress.subgoal(m.index, m.type, m.target), LATCHED_QOS)

    def _while_waiting(self) -> None:
        self.launcher.check()
        if self.progress is not None:
            self.progress.draw()

    def _phase(self, name: str) -> None:
        if self.progress is not None:
            self.progress.phase(name)

    def wait_services(self, timeout_s: float = 30.0) -> None:
        """Wait until every service the orchestrator calls has a server (after a restart)."""
        for client in (self.mapping_reset, self.reset, self.explore, self.execute, self.evaluate):
            if not wait_for_service(self.executor, client, timeout_s):
                raise GraphError(f'service {client.srv_name} is not available')

    def _call(self, client: Any, request: Any, timeout_s: float, attempts: int = 1,
              phase: str = '') -> Any:
        """One service call; ``attempts`` > 1 asks again after a timeout (idempotent services
        only: a reply can be lost when the server has not yet matched the client's reply reader,
        which Fast DDS reports as "failed to send response (timeout)" on a loaded host).
        Within an episode's deadline a call waits at most for what is left of it."""
        name = getattr(client, 'srv_name', '?')
        for attempt in range(1, attempts + 1):
            wait_s = timeout_s if self.deadline is None \
                else self.deadline.budget(timeout_s, phase, name)
            try:
                return call(self.executor, client, request, wait_s, self._while_waiting)
            except ServiceTimeoutError as error:
                if self.deadline is not None and self.deadline.expired():
                    raise EpisodeTimeoutError(self.deadline.limit_s, phase, name) from error
                if attempt == attempts:
                    raise ServiceStuckError(str(error), name) from error
                log(f'{error}; asking again ({attempt + 1}/{attempts})')
        raise AssertionError('unreachable')

    def run(self, request: EpisodeRequest, chosen: Variant,
            deadline: Deadline | None = None) -> dict[str, Any]:
        """One episode: reset the map and the simulator, explore, execute, evaluate. The row's
        ``phase_s`` has the wall time of each phase."""
        start = time.monotonic()
        self.deadline = deadline
        self.known = _known(request, chosen)
        phases = PhaseClock()
        try:
            with phases('reset'):
                self._phase('reset')
                reply = self._call(self.mapping_reset, self._types['Trigger'].Request(), 15.0,
                                   attempts=3, phase='reset')
                if not reply.success:
                    raise GraphError(f'mapping reset failed: {reply.message}')
                reset = self._call(self.reset, self._types['Reset'].Request(
                    split=request.split, index=request.index, seed=request.seed), 60.0,
                    attempts=2, phase='reset')
            if not reset.success:
                raise EpisodeInputError(reset.message)
            task = reset.task
            self.known.update(_task_fields(task))
            if self.progress is not None:
                self.progress.subgoals_total = len(task.instructions)
            with phases('exploration'):
                self._phase('exploration')
                explored = self._call(self.explore, self._types['Explore'].Request(task=task),
                                      PHASE_TIMEOUT_S, phase='exploration')
            with phases('execution'):
                self._phase('execution')
                executed = self._call(self.execute, self._types['Execute'].Request(task=task),
                                      PHASE_TIMEOUT_S, phase='execution')
            with phases('evaluation'):
                self._phase('evaluation')
                judged = self._call(self.evaluate, self._types['Evaluate'].Request(), 30.0,
                                    attempts=2, phase='evaluation')
        finally:
            self.deadline = None
        row = _result(request, chosen, task, explored, executed, judged,
                      time.monotonic() - start)
        row['phase_s'] = phases.rounded()
        return row

    def warm_up(self, split: str, index: int, seed: int, timeout_s: float) -> float:
        """Reset the simulator once to the task that comes next (it reads the split's data
        then, or waits for its background read): part of a graph's start-up, not of its first
        episode. Returns the seconds it took."""
        start = time.monotonic()
        reply = self._call(self.reset, self._types['Reset'].Request(split=split, index=index,
                                                                    seed=seed), timeout_s)
        if not reply.success:
            raise EpisodeInputError(reply.message)
        return time.monotonic() - start

    def judge(self, timeout_s: float = 5.0) -> dict[str, int] | None:
        """The simulator's verdict on the episode as it stands (None if it cannot say)."""
        try:
            judged = call(self.executor, self.evaluate, self._types['Evaluate'].Request(),
                          timeout_s, self.launcher.check)
        except (ServiceTimeoutError, GraphError):
            return None
        if not judged.success:
            return None
        return {'goal_conditions_met': judged.goal_conditions_met,
                'goal_conditions_total': judged.goal_conditions_total,
                'steps': judged.steps, 'failures': judged.failures,
                'expert_steps': judged.expert_steps}


class PhaseClock:
    """Wall time of each named phase of an episode."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    @contextmanager
    def __call__(self, phase: str) -> Iterator[None]:
        start = time.monotonic()
        try:
            yield
        finally:
            self.seconds[phase] = self.seconds.get(phase, 0.0) + time.monotonic() - start

    def rounded(self) -> dict[str, float]:
        return {phase: round(s, 3) for phase, s in self.seconds.items()}


class EpisodeInputError(ValueError):
    """The simulator refused the reset (unknown split, index out of range)."""


def _known(request: EpisodeRequest, chosen: Variant) -> dict[str, Any]:
    return {'split': request.split, 'index': request.index, 'seed': request.seed,
            'variant': chosen.name, 'parts': chosen.parts,
            'parameters': {node: dict(p) for node, p in chosen.overrides.items()}}


def _task_fields(task: Any) -> dict[str, Any]:
    return {'task_id': task.task_id, 'task_type': task.task_type, 'scene_id': task.scene_id,
            'goal': task.goal_text, 'expert_steps': int(task.expert_steps)}


def _result(request: EpisodeRequest, chosen: Variant, task: Any, explored: Any, executed: Any,
            judged: Any, wall_s: float) -> dict[str, Any]:
    fields = _task_fields(task)
    fields.pop('expert_steps')
    return {
        'split': request.split, 'index': request.index, 'seed': request.seed,
        **fields,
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
    try:
        chosen = chosen_variant(args)
    except ValueError as error:
        log(f'error: {error}')
        return 2
    request = EpisodeRequest(args.split, args.index, args.seed)

    def body(probe: Any, launcher: GraphLauncher) -> int:
        client = GraphClient(probe, launcher)
        progress = None
        if not args.quiet:
            progress = EpisodeProgressLine(f'{args.split}/{args.index}')
            client.watch(progress)
        recorder = None
        if args.record_dir is not None:
            from amslam_bringup.recorder import EpisodeRecorder

            recorder = EpisodeRecorder(probe, args.record_dir)
        try:
            result = client.run(request, chosen)
        except EpisodeInputError as error:
            log(f'error: {error}')
            return 2
        finally:
            if progress is not None:
                progress.close()
        if recorder is not None:
            recorder.finish(client.executor, result)
        print(format_episode_line(result), flush=True)
        if args.json is not None:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(result, indent=2) + '\n')
        return 0

    specs = amslam_graph(chosen.overrides, with_parser=args.subgoals != 'oracle',
                         preload_alfred=False)
    return run_graph(args, specs, body)
