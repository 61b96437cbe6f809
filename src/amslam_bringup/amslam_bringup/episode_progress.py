"""The progress line of a running episode (``orchestrate.py episode``), free of ROS.

    episode alfred_valid_seen/3 [exploration] step 212 (3 failed)  41.2 s
    episode alfred_valid_seen/3 [execution] step 530 (4 failed)  subgoal 3/7 PickupObject Apple
        63.0 s

The orchestrator feeds it the phase it is in, the agent states and the subgoal the execution
phase works on (``/amslam/execution/subgoal``); it redraws one line in place on a terminal (a
new line per redraw otherwise, at most every ``min_interval_s``) and ends it on :meth:`close`.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO


class EpisodeProgressLine:
    """One line: episode, phase, steps, failures, the current subgoal, elapsed time."""

    def __init__(self, episode: str, stream: TextIO | None = None, min_interval_s: float = 0.25,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.episode = episode
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, 'isatty', lambda: False)())
        self.min_interval_s = min_interval_s if self.tty else max(min_interval_s, 5.0)
        self.clock = clock
        self.started = clock()
        self.phase_name = 'start'
        self.steps = 0
        self.failures = 0
        self.subgoal_text = ''
        self.subgoals_total = 0
        self._last_draw = float('-inf')
        self._last_line = ''

    def phase(self, name: str) -> None:
        self.phase_name = name
        if name != 'execution':
            self.subgoal_text = ''
        self.draw(force=True)

    def state(self, step_count: int, failures: int) -> None:
        self.steps, self.failures = int(step_count), int(failures)

    def subgoal(self, index: int, subgoal_type: str, target: str, total: int = 0) -> None:
        total = total or self.subgoals_total
        where = f'{index + 1}/{total}' if total else f'{index + 1}'
        self.subgoal_text = f'subgoal {where} {subgoal_type} {target}'.rstrip()

    def line(self) -> str:
        parts = [f'episode {self.episode} [{self.phase_name}] step {self.steps}']
        if self.failures:
            parts[0] += f' ({self.failures} failed)'
        if self.subgoal_text:
            parts.append(self.subgoal_text)
        parts.append(f'{self.clock() - self.started:.1f} s')
        return '  '.join(parts)

    def draw(self, force: bool = False) -> None:
        now = self.clock()
        if not force and now - self._last_draw < self.min_interval_s:
            return
        text = self.line()
        if not self.tty and text.split('  ')[:-1] == self._last_line.split('  ')[:-1] \
                and not force:
            return  # in a log: a new line only when something but the time changed
        self._last_draw, self._last_line = now, text
        if self.tty:
            self.stream.write('\r' + text + '\x1b[K')
        else:
            self.stream.write(text + '\n')
        self.stream.flush()

    def close(self) -> None:
        """End the line (the episode's result line follows on the next)."""
        self.draw(force=True)
        if self.tty:
            self.stream.write('\n')
            self.stream.flush()
