"""orchestrate.py worker: one long-lived graph that runs the episodes an evaluation sends it.

Started by ``orchestrate.py eval`` (one per ``--workers``), never by hand. The evaluation writes
one request per line on the worker's stdin, ``{"op": "episode", "index": I}``; end of input
ends the worker. The worker answers one JSON event per line on its stdout (anything else the
process prints goes to stderr, which the evaluation sends to ``<run folder>/worker.log``):

- ``ready``: the graph is up and the simulator has the split's data (``pids`` of its nodes,
  ``warm_up_s``: the simulator's first reset, to the first task sent, so that no step-0 state of
  another task is still on its way when the episode starts);
- ``result``: one episode's results row (a failure row when it ran out of time or lost a node);
- ``restarted``: a node was started again (``node``, ``pid``);
- ``input_error``: the simulator refused the task (index out of range): nothing more to do;
- ``resources``: at the end, RSS and open fds of every node process (:mod:`resources`).

The graph starts once, and the simulator reads the split's data once, before the first episode
(both part of the worker's start-up, never of an episode); between episodes a node that died is
started again, and a node whose service did not answer within the episode's limit is killed and
started again.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from amslam_bringup.episodes import (
    EpisodeInputError,
    EpisodeRequest,
    GraphClient,
    ServiceStuckError,
    chosen_variant,
    episode_args,
)
from amslam_bringup.graph import amslam_graph
from amslam_bringup.graph_run import run_graph
from amslam_bringup.launcher import GraphError, GraphLauncher, NodeDiedError, NodeSpec, tail
from amslam_bringup.limits import (
    DEFAULT_EPISODE_LIMIT_S,
    Deadline,
    EpisodeError,
    EpisodeTimeoutError,
    failure_row,
)
from amslam_bringup.resources import ResourceLog
from amslam_bringup.runtime import log
from amslam_bringup.variants import Variant

GONE_TIMEOUT_S = 15.0  # a killed node leaves the DDS graph when its lease (10 s) runs out
WARM_UP_TIMEOUT_S = 900.0  # the simulator's first read of a split's data, on a loaded host


def add_worker_parser(sub: Any, common: Any) -> None:
    parser = sub.add_parser('worker', description='one graph serving an evaluation (internal)')
    common(parser)
    episode_args(parser)
    parser.add_argument('--worker', type=int, default=0, help='worker number (for results)')
    parser.add_argument('--run-dir', type=Path, default=None, help='run folder to use')
    parser.add_argument('--episode-limit', type=float, default=DEFAULT_EPISODE_LIMIT_S)
    parser.set_defaults(handler=run_worker_command)


def _requested_indices(requests: IO[str]) -> Iterator[int]:
    """The task indices of the evaluation's requests, until end of input or another op."""
    for line in requests:
        if not line.strip():
            continue
        request = json.loads(line)
        if request.get('op') != 'episode':
            return
        yield int(request['index'])


def owner_of(service: str, specs: dict[str, NodeSpec]) -> str:
    """The node that serves ``service``: the one that lists it, else the one whose services
    share its namespace (``/sim/evaluate`` -> sim_node); '' if none."""
    for name, spec in specs.items():
        if service in spec.ready_services:
            return name
    space = service.rsplit('/', 1)[0]
    for name, spec in specs.items():
        if any(s.rsplit('/', 1)[0] == space for s in spec.ready_services):
            return name
    return ''


class Channel:
    """The worker's events, one JSON object per line on what was stdout (now private: fd 1 is
    pointed at stderr so that nothing else lands in the protocol)."""

    def __init__(self) -> None:
        self._out: IO[str] = os.fdopen(os.dup(1), 'w', encoding='utf-8')
        os.dup2(2, 1)
        sys.stdout = sys.stderr

    def send(self, event: str, **fields: Any) -> None:
        self._out.write(json.dumps({'event': event, **fields}) + '\n')
        self._out.flush()


class Worker:
    """Runs episodes on one graph; heals it between episodes."""

    def __init__(self, probe: Any, launcher: GraphLauncher, chosen: Variant,
                 args: argparse.Namespace, channel: Channel) -> None:
        self.probe, self.launcher, self.chosen = probe, launcher, chosen
        self.args, self.channel = args, channel
        self.client = GraphClient(probe, launcher)
        self.resources = ResourceLog()
        self.episodes = 0
        self.stuck: set[str] = set()  # nodes to kill and start again before the next episode

    def spin(self, timeout_s: float) -> None:
        self.client.executor.spin_once(timeout_sec=timeout_s)

    def serve(self, requests: IO[str]) -> int:
        indices = _requested_indices(requests)
        first = next(indices, None)
        if first is not None:
            try:
                warm_up_s = self.client.warm_up(self.args.split, first, self.args.seed,
                                                WARM_UP_TIMEOUT_S)
            except EpisodeInputError as error:
                self.channel.send('input_error', index=first, message=str(error))
                return 2
            log(f'simulator ready for {self.args.split} in {warm_up_s:.1f} s')
        self.resources.take('ready', self.launcher.pids())
        self.channel.send('ready', worker=self.args.worker, pids=self.launcher.pids(),
                          run_dir=str(self.launcher.run_dir),
                          warm_up_s=round(warm_up_s, 2) if first is not None else 0.0)
        for index in itertools.chain([first] if first is not None else [], indices):
            row = self.episode(index)
            if row is None:
                return 2
            self.channel.send('result', row=row)
        self.resources.take('end', self.launcher.pids())
        self.channel.send('resources', worker=self.args.worker, nodes=self.resources.report())
        return 0

    def episode(self, index: int) -> dict[str, Any] | None:
        """One episode's row (a failure row if it did not finish); None on bad input."""
        self.heal(index)
        args = self.args
        request = EpisodeRequest(args.split, index, args.seed)
        start = time.monotonic()
        try:
            row = self.client.run(request, self.chosen, Deadline(args.episode_limit))
        except EpisodeInputError as error:
            self.channel.send('input_error', index=index, message=str(error))
            return None
        except NodeDiedError as died:
            row = self._failed(EpisodeError('node_died', str(died).splitlines()[0], died.node,
                                            died.log_tail), start)
        except (EpisodeTimeoutError, ServiceStuckError) as stuck:
            row = self._stuck(stuck, start)
        except GraphError as error:
            row = self._failed(EpisodeError('graph_error', str(error)), start, self.client.judge())
        row['worker'] = args.worker
        self.episodes += 1
        pids = self.launcher.pids()
        self.resources.count_episode(pids)
        self.resources.take_missing('first_episode', pids)
        return row

    def _failed(self, error: EpisodeError, start: float,
                judged: dict[str, int] | None = None) -> dict[str, Any]:
        log(f'episode failed ({error.kind}): {error.reason}')
        return failure_row(self.client.known, error, time.monotonic() - start, judged)

    def _stuck(self, stuck: EpisodeTimeoutError | ServiceStuckError, start: float) -> dict:
        node = owner_of(stuck.service, self.launcher.specs())
        log_tail = tail(self.launcher.log_dir / f'{node}.log') if node else ''
        judged = self.client.judge() if node != 'sim_node' else None
        if node:
            self.stuck.add(node)
        return self._failed(EpisodeError('timeout', str(stuck), node, log_tail), start, judged)

    def heal(self, index: int) -> None:
        """Start again every node that died, or did not answer in time, since the last
        episode (``index``: the episode that comes next)."""
        dead = set(self.launcher.dead)
        for name in sorted(dead):
            self.restart(name, index, why='died')
        for name in sorted(self.stuck - dead):
            self.restart(name, index, why='did not answer in time')
        self.stuck.clear()

    def restart(self, name: str, index: int, why: str) -> None:
        log(f"restarting node '{name}' ({why})")
        self.launcher.kill(name)
        if not self.launcher.wait_gone(self.probe, name, GONE_TIMEOUT_S, spin=self.spin):
            log(f"node '{name}' still in the graph after {GONE_TIMEOUT_S:.0f} s; starting anyway")
        pid = self.launcher.restart(name)
        self.launcher.wait_ready(self.probe, self.args.ready_timeout, names=[name],
                                 spin=self.spin)
        self.client.wait_services()
        if name == 'sim_node':  # a new simulator reads the split's data again
            self.client.warm_up(self.args.split, index, self.args.seed, WARM_UP_TIMEOUT_S)
        self.resources.take('ready', {name: pid})
        self.channel.send('restarted', worker=self.args.worker, node=name, pid=pid,
                          starts=self.launcher.starts(name))


def run_worker_command(args: argparse.Namespace) -> int:
    chosen = chosen_variant(args)
    channel = Channel()

    def body(probe: Any, launcher: GraphLauncher) -> int:
        return Worker(probe, launcher, chosen, args, channel).serve(sys.stdin)

    specs = amslam_graph(chosen.overrides, with_parser=args.subgoals != 'oracle',
                         preload_alfred=False)
    return run_graph(args, specs, body)
