"""Wall-clock time per stage of a repeated piece of work (time.perf_counter), for node logs.

    timer = StageTimer()
    with timer('predict'):
        ...
    timer.count()                       # one unit of work (a frame, a step) done
    if timer.units % 100 == 0:
        log(timer.report())             # 'per frame over 100: predict 4.1 ms, ...'; resets
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager


class StageTimer:
    """Accumulates seconds per named stage and the number of units of work."""

    def __init__(self, unit: str = 'frame') -> None:
        self.unit = unit
        self.seconds: dict[str, float] = {}
        self.units = 0

    @contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[stage] = self.seconds.get(stage, 0.0) + time.perf_counter() - start

    def add(self, stage: str, seconds: float) -> None:
        """Add time measured elsewhere (e.g. a message's age) to a stage."""
        self.seconds[stage] = self.seconds.get(stage, 0.0) + seconds

    def count(self, n: int = 1) -> None:
        self.units += n

    def mean_ms(self) -> dict[str, float]:
        """Milliseconds per unit of every stage (insertion order)."""
        n = max(self.units, 1)
        return {stage: 1000.0 * s / n for stage, s in self.seconds.items()}

    def report(self, reset: bool = True, total: bool = True) -> str:
        """``per frame over N: a 1.2 ms, b 0.3 ms (total 1.5 ms)``; then starts afresh."""
        means = self.mean_ms()
        parts = ', '.join(f'{k} {v:.2f} ms' for k, v in means.items())
        text = f'per {self.unit} over {self.units}: {parts}'
        if total:
            text += f' (total {sum(means.values()):.2f} ms)'
        if reset:
            self.seconds, self.units = {}, 0
        return text
