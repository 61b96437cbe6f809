"""What every orchestrator command shares: a run folder, signal handling, a probe node."""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any

from amslam_common.dds import use_loopback


class Shutdown(BaseException):
    """Raised in the main thread on SIGINT / SIGTERM so that every finally block runs."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _raise_shutdown(signum: int, _frame: FrameType | None) -> None:
    raise Shutdown(signum)


def install_signal_handlers() -> None:
    """SIGINT and SIGTERM unwind the main thread (children are stopped in finally blocks)."""
    signal.signal(signal.SIGINT, _raise_shutdown)
    signal.signal(signal.SIGTERM, _raise_shutdown)


def make_run_dir(root: Path, command: str) -> Path:
    """A fresh folder ``<root>/<YYYYmmdd-HHMMSS>-<command>[-n]`` for logs and results."""
    stamp = time.strftime('%Y%m%d-%H%M%S')
    for attempt in range(1000):
        suffix = '' if attempt == 0 else f'-{attempt}'
        path = root / f'{stamp}-{command}{suffix}'
        try:
            path.mkdir(parents=True)
        except FileExistsError:
            continue
        return path
    raise RuntimeError(f'could not create a run folder under {root}')


@contextmanager
def probe_node(name: str = 'orchestrator') -> Iterator[Any]:
    """The orchestrator's own rclpy node (graph queries, service clients); rclpy's own
    signal handlers stay off so that ours decide how to stop."""
    use_loopback()
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(f'{name}_{os.getpid()}', start_parameter_services=False)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def log(message: str, prefix: bool = True) -> None:
    """One line of orchestrator progress on stderr (``prefix=False``: the line as it is, for
    a line meant to be copied)."""
    print(f'[orchestrate] {message}' if prefix else message, file=sys.stderr, flush=True)
