"""orchestrate.py as a process: readiness, logs, clean shutdown, a dead node reported by name."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.support.processes import REPO, alive, descendants, ros2, stop, wait_until

pytestmark = pytest.mark.graph


def _up(tmp_path: Path, *nodes: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, str(REPO / 'orchestrate.py'), 'up', '--run-root', str(tmp_path),
         '--domain-id', os.environ['ROS_DOMAIN_ID'], '--only', *nodes],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO,
        start_new_session=True)


def _wait_ready(process: subprocess.Popen[str], timeout_s: float = 90.0) -> list[str]:
    """Lines of stderr until the graph reports ready."""
    lines: list[str] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = process.stderr.readline()
        if not line:
            break
        lines.append(line)
        if 'graph is up' in line:
            return lines
    raise AssertionError('graph never came up:\n' + ''.join(lines))


def test_sigterm_leaves_no_process_behind(tmp_path: Path) -> None:
    process = _up(tmp_path, 'sim_node')
    try:
        _wait_ready(process)
        children = descendants(process.pid)
        assert len(children) >= 1
        assert '/sim_node' in ros2('node', 'list').stdout.split()
        logs = sorted(p.name for p in tmp_path.glob('*-up/logs/*.log'))
        assert logs == ['sim_node.log']
        process.send_signal(signal.SIGTERM)
        process.wait(timeout=20)
        assert wait_until(lambda: not any(alive(pid) for pid in children), 5), \
            [pid for pid in children if alive(pid)]
    finally:
        stop(process)


def test_a_killed_node_is_reported_by_name(tmp_path: Path) -> None:
    process = _up(tmp_path, 'sim_node')
    try:
        _wait_ready(process)
        sim = [pid for pid in descendants(process.pid)
               if 'sim_node' in Path(f'/proc/{pid}/cmdline').read_bytes().decode(errors='replace')]
        assert sim
        os.kill(sim[0], signal.SIGKILL)
        killed_at = time.monotonic()
        report = ''
        while 'died' not in report:
            report = process.stderr.readline()
            assert report, 'stderr closed before the death was reported'
        reported_after = time.monotonic() - killed_at
        assert "node 'sim_node' died (signal 9)" in report
        assert reported_after < 2.0
        code = process.wait(timeout=20)
        assert code != 0
        assert 'sim_node.log' in process.stderr.read()
    finally:
        stop(process)


def test_unknown_node_name_is_refused(tmp_path: Path) -> None:
    result = subprocess.run([sys.executable, str(REPO / 'orchestrate.py'), 'up', '--run-root',
                             str(tmp_path), '--only', 'no_such_node'], capture_output=True,
                            text=True, cwd=REPO, timeout=60)
    assert result.returncode != 0
    assert 'unknown node(s) no_such_node' in result.stderr
