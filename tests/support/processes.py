"""Start and stop test processes: own process group, always killed, output captured."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
VENV_BIN = Path(sys.executable).parent
ROS2 = str(VENV_BIN / 'ros2')


def start(argv: Sequence[str], log: Path, env: dict[str, str] | None = None) -> subprocess.Popen:
    """A child in its own session (so the whole group can be killed), output to ``log``."""
    stream = log.open('w')
    return subprocess.Popen(list(argv), stdout=stream, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True,
                            env=env or dict(os.environ), cwd=REPO)


def stop(process: subprocess.Popen, timeout_s: float = 5.0) -> None:
    """SIGINT, then SIGKILL to the process group; waits."""
    for sig in (signal.SIGINT, signal.SIGKILL):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, sig)
        try:
            process.wait(timeout=timeout_s)
            break
        except subprocess.TimeoutExpired:
            continue
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(process.pid, signal.SIGKILL)


@contextlib.contextmanager
def running(argv: Sequence[str], log: Path) -> Iterator[subprocess.Popen]:
    process = start(argv, log)
    try:
        yield process
    finally:
        stop(process)


def ros2(*args: str, timeout_s: float = 30.0) -> subprocess.CompletedProcess[str]:
    """Run the project's ros2 command and capture its output."""
    return subprocess.run([ROS2, *args], capture_output=True, text=True, timeout=timeout_s,
                          cwd=REPO)


def wait_until(predicate, timeout_s: float, interval_s: float = 0.1) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval_s)
    return predicate()


def descendants(pid: int) -> list[int]:
    """Every live process whose ancestry includes ``pid`` (from /proc)."""
    parents: dict[int, int] = {}
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
        except OSError:
            continue
        fields = stat.rsplit(')', 1)[1].split()
        if fields[0] != 'Z':
            parents[int(entry.name)] = int(fields[1])
    found, frontier = [], [pid]
    while frontier:
        current = frontier.pop()
        children = [p for p, parent in parents.items() if parent == current]
        found += children
        frontier += children
    return found


def alive(pid: int) -> bool:
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return False
    return stat.rsplit(')', 1)[1].split()[0] != 'Z'
