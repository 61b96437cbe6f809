"""Helpers of the evaluation tests: orchestrate.py eval / merge as processes, results read back."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from tests.support.processes import REPO


def domain(offset: int) -> str:
    """A ROS_DOMAIN_ID near this test run's own, ``offset`` apart (each graph needs its own)."""
    base = int(os.environ['ROS_DOMAIN_ID'])
    return str((base + offset - 1) % 200 + 1)


def orchestrate(*args: str | Path, log: Path) -> subprocess.Popen[str]:
    """``orchestrate.py ARGS`` in its own session; stderr to ``log``, stdout captured."""
    stream = log.open('w')
    return subprocess.Popen([sys.executable, str(REPO / 'orchestrate.py'), *map(str, args)],
                            stdout=subprocess.PIPE, stderr=stream, text=True, cwd=REPO,
                            start_new_session=True)


def rows(out: Path) -> list[dict]:
    path = out / 'results.jsonl'
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def finish(process: subprocess.Popen[str], log: Path, timeout_s: float = 900.0) -> str:
    """Wait for the process; its stdout; AssertionError with the end of its log if it failed."""
    stdout, _ = process.communicate(timeout=timeout_s)
    assert process.returncode == 0, log.read_text()[-4000:]
    return stdout
