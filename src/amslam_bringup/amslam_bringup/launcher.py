"""Start a node graph as child processes, like ros2 launch: readiness, logs, clean shutdown.

Every node runs as its own process through ``ros2 run <package> <executable> --ros-args ...``,
in its own process group, with its output in ``<run_dir>/logs/<name>.log``. A monitor thread
notices a node that exits while the graph is up, reports its name and last log lines, and marks
the graph failed. :meth:`GraphLauncher.stop` stops every child (SIGINT, then SIGTERM, then
SIGKILL) and leaves no process behind; children also get SIGTERM if this process dies
(``PR_SET_PDEATHSIG``).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from amslam_common.dds import child_environment

ParameterValue = bool | int | float | str | list[str] | list[int] | list[float]
Spin = Callable[[float], None]
_PR_SET_PDEATHSIG = 1


class GraphError(RuntimeError):
    """A node failed to start, to become ready, or died."""


class NodeDiedError(GraphError):
    """A node of the graph exited while the graph was up: its name and its last log lines."""

    def __init__(self, node: str, how: str, log_path: Path, log_tail: str) -> None:
        super().__init__(f"node '{node}' died ({how}); the last lines of {log_path}:\n{log_tail}")
        self.node = node
        self.how = how
        self.log_tail = log_tail


@dataclass(frozen=True)
class NodeSpec:
    """One node of the graph and what it must offer before it counts as ready."""

    name: str
    package: str
    executable: str
    parameters: Mapping[str, ParameterValue] = field(default_factory=dict)
    ready_services: tuple[str, ...] = ()
    ready_topics: tuple[str, ...] = ()

    def argv(self, ros2: str) -> list[str]:
        """The ros2 run command line, with the node name and parameters as --ros-args."""
        args = [ros2, 'run', self.package, self.executable, '--ros-args',
                '-r', f'__node:={self.name}']
        for key, value in self.parameters.items():
            args += ['-p', f'{key}:={format_parameter(value)}']
        return args


def format_parameter(value: ParameterValue) -> str:
    """A parameter value as rcl's ``-p name:=value`` expects it (YAML)."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, list):
        return '[' + ','.join(format_parameter(v) for v in value) + ']'
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return repr(value)


def _set_parent_death_signal() -> None:
    """In the child: get SIGTERM when the parent dies, so no orphan outlives a killed parent."""
    try:
        libc = ctypes.CDLL('libc.so.6', use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass


@dataclass
class _Child:
    spec: NodeSpec
    process: subprocess.Popen[bytes]
    log_path: Path
    log_file: IO[str]
    starts: int = 1


def tail(path: Path, lines: int = 15) -> str:
    """The last lines of a log file."""
    try:
        text = path.read_text(errors='replace')
    except OSError:
        return ''
    return '\n'.join(text.splitlines()[-lines:])


NODE_MALLOC = {'MALLOC_MMAP_THRESHOLD_': '1048576', 'MALLOC_TRIM_THRESHOLD_': '33554432',
               'MALLOC_ARENA_MAX': '2'}
"""glibc settings of every node process (set unless the environment has them): a fixed
threshold of 1 MB for mapping a block instead of glibc's sliding one (which rises to 32 MB after
the first free of a large block, so that every large array came from the heap and fragmented
it); the top of the heap given back to the kernel only past 32 MB free (a fixed mapping
threshold leaves the trim threshold at 128 KB, and each step's arrays were trimmed away and
faulted in again); and 2 malloc arenas instead of 8 per core for the DDS threads. With glibc's
defaults the mapping node's resident memory grew 28 % over 66 episodes of one graph, still
rising. A mapping threshold of 128 KB (every 300 x 300 image mapped and unmapped) held growth
under 4 % over 100 episodes, but spent a third of an episode's CPU in the kernel faulting in
fresh pages (docs/evaluation.md, endurance and profile)."""


class GraphLauncher:
    """Owns the node processes of one graph."""

    def __init__(
        self, run_dir: Path, domain_id: int | None = None,
        on_failure: Callable[[str], None] | None = None,
    ) -> None:
        self.run_dir = run_dir
        self.log_dir = run_dir / 'logs'
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.env = child_environment(domain_id)
        self.env.setdefault('PYTHONUNBUFFERED', '1')
        for key, value in NODE_MALLOC.items():
            self.env.setdefault(key, value)
        self._children: dict[str, _Child] = {}
        self._stopping = threading.Event()
        self._lock = threading.Lock()
        self.failure: str | None = None
        self.dead: dict[str, NodeDiedError] = {}
        self._on_failure = on_failure
        self._monitor = threading.Thread(target=self._watch, name='graph-monitor', daemon=True)
        self._monitor_started = False

    @property
    def ros2(self) -> str:
        """The ros2 command of this environment."""
        return str(Path(sys.executable).parent / 'ros2')

    def start(self, specs: Iterable[NodeSpec]) -> None:
        """Start every node (not waiting for readiness); starts the monitor."""
        for spec in specs:
            self._add(spec)
        if not self._monitor_started:
            self._monitor.start()
            self._monitor_started = True

    def _start_one(self, spec: NodeSpec, mode: str = 'w') -> _Child:
        log_path = self.log_dir / f'{spec.name}.log'
        log_file = log_path.open(mode, encoding='utf-8')
        argv = spec.argv(self.ros2)
        log_file.write('$ ' + ' '.join(argv) + '\n')
        log_file.flush()
        process = subprocess.Popen(
            argv, stdout=log_file, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            env=self.env, start_new_session=True, preexec_fn=_set_parent_death_signal,
        )
        return _Child(spec, process, log_path, log_file)

    def _add(self, spec: NodeSpec) -> None:
        if spec.name in self._children:
            raise GraphError(f"node '{spec.name}' started twice")
        self._children[spec.name] = self._start_one(spec)

    def restart(self, name: str) -> int:
        """Kill node ``name`` (dead, hung or alive) and start it again; its log continues.

        Returns the new process id. The caller waits for it (:meth:`wait_ready`).
        """
        with self._lock:
            child = self._children[name]
            _kill_group(child.process)
            child.log_file.write(f'--- {name} restarted by the orchestrator ---\n')
            child.log_file.close()
            fresh = self._start_one(child.spec, 'a')
            fresh.starts = child.starts + 1
            self._children[name] = fresh
            self.dead.pop(name, None)
            if not self.dead:
                self.failure = None
            return fresh.process.pid

    def pids(self) -> dict[str, int]:
        """Process id of every node."""
        return {name: child.process.pid for name, child in self._children.items()}

    def specs(self) -> dict[str, NodeSpec]:
        """The spec of every node, by name."""
        return {name: child.spec for name, child in self._children.items()}

    def starts(self, name: str) -> int:
        """How many times node ``name`` was started (1 + restarts)."""
        return self._children[name].starts

    def check(self) -> None:
        """Raise NodeDiedError if a node has died (called by loops that drive the graph)."""
        with self._lock:
            died = next(iter(self.dead.values()), None)
        if died is not None:
            raise died

    def wait_ready(self, probe: Any, timeout_s: float = 60.0,
                   names: Iterable[str] | None = None, spin: Spin | None = None) -> None:
        """Wait until every node (or those named) offers its services and topics; GraphError
        names the laggard.

        ``probe`` is an rclpy node used for graph queries; ``spin(timeout_s)`` spins it (default:
        rclpy's global executor; pass the executor the probe already belongs to, since adding a
        node to another executor takes it out of its own).
        """
        spin = spin or _global_spin(probe)
        deadline = time.monotonic() + timeout_s
        pending = {n: c for n, c in self._children.items() if names is None or n in names}
        while pending:
            self.check()
            services = {name for name, _ in probe.get_service_names_and_types()}
            topics = {name for name, _ in probe.get_topic_names_and_types()}
            for name, child in list(pending.items()):
                spec = child.spec
                if set(spec.ready_services) <= services and set(spec.ready_topics) <= topics:
                    del pending[name]
            if not pending:
                return
            if time.monotonic() > deadline:
                name, child = next(iter(pending.items()))
                missing = [s for s in child.spec.ready_services if s not in services]
                missing += [t for t in child.spec.ready_topics if t not in topics]
                raise GraphError(
                    f"node '{name}' not ready after {timeout_s:.0f} s (missing: "
                    f"{', '.join(missing)}); its log {child.log_path} ends with:\n"
                    f'{tail(child.log_path)}'
                )
            spin(0.05)

    def kill(self, name: str) -> None:
        """Kill node ``name``'s process group (dead, hung or alive) and reap it."""
        with self._lock:
            _kill_group(self._children[name].process)

    def wait_gone(self, probe: Any, name: str, timeout_s: float,
                  spin: Spin | None = None) -> bool:
        """Wait until no node called ``name`` is in the graph any more (a killed node stays in
        the DDS graph until its lease runs out); False if one still is after ``timeout_s``."""
        spin = spin or _global_spin(probe)
        deadline = time.monotonic() + timeout_s
        while any(n == name for n, _ in probe.get_node_names_and_namespaces()):
            if time.monotonic() > deadline:
                return False
            spin(0.1)
        return True

    def _watch(self) -> None:
        while not self._stopping.is_set():
            with self._lock:
                children = list(self._children.items())
                for name, child in children:
                    code = child.process.poll()
                    if code is not None and name not in self.dead \
                            and not self._stopping.is_set():
                        self._report_death(name, child, code)
            self._stopping.wait(0.1)

    def _report_death(self, name: str, child: _Child, code: int) -> None:
        child.log_file.flush()
        how = f'signal {-code}' if code < 0 else f'exit code {code}'
        died = NodeDiedError(name, how, child.log_path, tail(child.log_path))
        self.dead[name] = died
        if self.failure is None:
            self.failure = str(died)
        print(f'[orchestrate] {died}', file=sys.stderr, flush=True)
        if self._on_failure is not None:
            self._on_failure(str(died))

    def stop(self, grace_s: float = 3.0) -> None:
        """Stop every node and wait for it; idempotent."""
        with self._lock:
            self._stopping.set()
            children = list(self._children.values())
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
                alive = [c for c in children if c.process.poll() is None]
                for child in alive:
                    with contextlib.suppress(ProcessLookupError, PermissionError):
                        os.killpg(child.process.pid, sig)
                deadline = time.monotonic() + (grace_s if sig != signal.SIGKILL else 5.0)
                while time.monotonic() < deadline and any(c.process.poll() is None for c in alive):
                    time.sleep(0.05)
            for child in children:
                # A node may have left helpers in its group: clear the group too.
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(child.process.pid, signal.SIGKILL)
                child.log_file.close()


def _global_spin(probe: Any) -> Spin:
    import rclpy

    return lambda timeout_s: rclpy.spin_once(probe, timeout_sec=timeout_s)


def _kill_group(process: subprocess.Popen[bytes], wait_s: float = 5.0) -> None:
    """SIGKILL a child's whole process group (it may be stopped or hung) and reap it."""
    for sig in (signal.SIGKILL, signal.SIGCONT):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, sig)
    with contextlib.suppress(subprocess.TimeoutExpired):
        process.wait(timeout=wait_s)
