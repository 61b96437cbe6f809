"""Which worker runs which task index next: one episode in flight per worker, taken in order
from one queue, so that faster workers take more (episodes differ in length by 10x)."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable


class Dispatch:
    """The task indices still to run and the one each worker is running."""

    def __init__(self, indices: Iterable[int]) -> None:
        self.pending: deque[int] = deque(indices)
        self.in_flight: dict[int, int] = {}  # worker -> index

    def next_for(self, worker: int) -> int | None:
        """The index ``worker`` runs next (None when nothing is left); it must not be busy."""
        if worker in self.in_flight:
            raise ValueError(f'worker {worker} is still running index {self.in_flight[worker]}')
        if not self.pending:
            return None
        index = self.pending.popleft()
        self.in_flight[worker] = index
        return index

    def finished(self, worker: int, index: int) -> None:
        """``worker`` reported the result of ``index``."""
        if self.in_flight.get(worker) != index:
            raise ValueError(f'worker {worker} reported index {index}, '
                             f'but was running {self.in_flight.get(worker)}')
        del self.in_flight[worker]

    def lost(self, worker: int) -> int | None:
        """``worker`` is gone: the index it was running (None if it was idle)."""
        return self.in_flight.pop(worker, None)

    def cancel_pending(self) -> list[int]:
        """Run nothing more (the in-flight episodes still finish); the indices dropped."""
        dropped = list(self.pending)
        self.pending.clear()
        return dropped

    @property
    def done(self) -> bool:
        return not self.pending and not self.in_flight
