"""The evaluation's side of a worker process (:mod:`amslam_bringup.worker`): start it, send it
task indices, read its events, stop it and make sure it is gone."""

from __future__ import annotations

import contextlib
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from amslam_bringup.launcher import tail

STOP_GRACE_S = 30.0  # a worker stops its graph (up to 3 x 3 s per node) before it exits


@dataclass
class WorkerConfig:
    """What every worker of one evaluation shares."""

    split: str
    variant: str
    subgoals: str
    seed: int
    episode_limit_s: float
    ready_timeout_s: float
    slot_cpus: tuple[frozenset[int] | None, ...] = ()
    """Per worker slot, the CPUs its processes run on (None or missing: any)."""
    params: tuple[str, ...] = ()
    """The ``--param NODE.NAME=VALUE`` overrides, passed on to every worker."""

    def cpus_of(self, slot: int) -> frozenset[int] | None:
        return self.slot_cpus[slot] if slot < len(self.slot_cpus) else None


@dataclass
class WorkerProcess:
    """One worker: its process, its domain, its run folder and the node pids it reported."""

    slot: int
    domain_id: int
    run_dir: Path
    process: subprocess.Popen[str]
    started_at: float
    node_pids: dict[str, int] = field(default_factory=dict)
    all_pids: set[int] = field(default_factory=set)
    ready_at: float | None = None
    closed: bool = False

    @property
    def log_path(self) -> Path:
        return self.run_dir / 'worker.log'

    def send_index(self, index: int) -> None:
        self._write({'op': 'episode', 'index': index})

    def _write(self, message: dict[str, Any]) -> None:
        assert self.process.stdin is not None
        self.process.stdin.write(json.dumps(message) + '\n')
        self.process.stdin.flush()

    def close_input(self) -> None:
        """No more work: the worker records its end figures, stops its graph and exits."""
        if not self.closed:
            self.closed = True
            with contextlib.suppress(OSError, ValueError):
                assert self.process.stdin is not None
                self.process.stdin.close()

    def log_tail(self, lines: int = 15) -> str:
        return tail(self.log_path, lines)

    def note_pids(self, pids: dict[str, int]) -> None:
        self.node_pids.update(pids)
        self.all_pids.update(pids.values())

    def stop(self, grace_s: float = STOP_GRACE_S) -> int | None:
        """SIGTERM (the worker stops its graph), then SIGKILL of its group; its exit code."""
        self.close_input()
        for sig, wait_s in ((signal.SIGTERM, grace_s), (signal.SIGKILL, 5.0)):
            if self.process.poll() is not None:
                break
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.process.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(timeout=wait_s)
        return self.process.poll()


def worker_argv(config: WorkerConfig, slot: int, domain_id: int, run_dir: Path) -> list[str]:
    return [sys.executable, '-m', 'amslam_bringup.orchestrate', 'worker',
            '--split', config.split, '--variant', config.variant, '--subgoals', config.subgoals,
            '--seed', str(config.seed), '--worker', str(slot), '--domain-id', str(domain_id),
            '--run-dir', str(run_dir), '--run-root', str(run_dir.parent),
            '--episode-limit', str(config.episode_limit_s),
            '--ready-timeout', str(config.ready_timeout_s),
            *(a for pair in config.params for a in ('--param', pair))]


PIN_CHOICES = ('auto', 'off')


def worker_cpus(workers: int, available: set[int] | frozenset[int], pin: str = 'auto'
                ) -> tuple[frozenset[int] | None, ...]:
    """The CPUs of each worker slot: with ``pin='auto'`` and 2 <= workers <= CPUs, each
    worker gets its own share of the available CPUs (an agent step is a lock-step chain of
    processes, so one graph keeps about one core busy; left to the scheduler, the processes of
    two graphs wait for each other's cores at every hand-off); otherwise no pinning."""
    if pin not in PIN_CHOICES:
        raise ValueError(f'pin must be one of {PIN_CHOICES}, got {pin!r}')
    cores = sorted(available)
    if pin == 'off' or workers < 2 or workers > len(cores):
        return tuple(None for _ in range(workers))
    share = len(cores) // workers
    return tuple(frozenset(cores[i * share:(i + 1) * share]) for i in range(workers))


def _child_setup(cpus: frozenset[int] | None) -> Callable[[], None]:
    """The worker child's preexec: the parent-death signal and its CPUs (its nodes inherit
    them)."""
    from amslam_bringup.launcher import _set_parent_death_signal as set_signal

    def setup() -> None:
        set_signal()
        if cpus:
            os.sched_setaffinity(0, cpus)

    return setup


def start_worker(config: WorkerConfig, slot: int, domain_id: int, run_dir: Path,
                 events: queue.Queue[tuple[int, int, dict[str, Any] | None]],
                 generation: int) -> WorkerProcess:
    """Start a worker; its events go to ``events`` as (slot, generation, event), with None
    for the end of its output."""
    run_dir.mkdir(parents=True, exist_ok=True)
    log_file = (run_dir / 'worker.log').open('a', encoding='utf-8')
    process = subprocess.Popen(
        worker_argv(config, slot, domain_id, run_dir), stdin=subprocess.PIPE,
        stdout=subprocess.PIPE, stderr=log_file, text=True, bufsize=1,
        start_new_session=True, preexec_fn=_child_setup(config.cpus_of(slot)))
    log_file.close()
    worker = WorkerProcess(slot, domain_id, run_dir, process, time.monotonic())
    assert process.stdout is not None
    threading.Thread(target=_read_events, args=(process.stdout, slot, generation, events),
                     name=f'worker-{slot}-events', daemon=True).start()
    return worker


def _read_events(stream: IO[str], slot: int, generation: int,
                 events: queue.Queue[tuple[int, int, dict[str, Any] | None]]) -> None:
    for line in stream:
        line = line.strip()
        if not line:
            continue
        try:
            event = json.loads(line)
        except json.JSONDecodeError:
            event = {'event': 'garbled', 'line': line[:500]}
        events.put((slot, generation, event))
    events.put((slot, generation, None))
