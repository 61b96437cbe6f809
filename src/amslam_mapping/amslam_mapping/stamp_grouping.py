"""Grouping the messages of one simulator step by their exact stamp (for mapping_node).

Stamps are integers (:func:`amslam_common.stamps.stamp_ns`).

The simulator publishes every message of a step with the same ``header.stamp`` (strictly
increasing from step to step). Messages of different topics may arrive in any order, so a
consumer collects them per stamp and handles a step once every required stream has delivered.
:class:`StampGrouper` does that, handing groups out in stamp order. A group that is still
incomplete when ``max_waiting`` newer groups are complete is given up (the caller logs it):
with reliable QoS nothing is lost, so this only happens when a publisher never sends a stream
(for example ground truth switched off).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any


@dataclass
class StampGroup:
    """The messages of one stamp collected so far, by stream name."""

    stamp: int
    items: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class GroupingResult:
    """What one :meth:`StampGrouper.add` produced: complete groups in stamp order, and the
    stamps of incomplete groups that were given up."""

    ready: list[StampGroup]
    dropped: list[int]


class StampGrouper:
    """Collects items of the ``required`` streams per exact stamp; releases complete groups.

    Args:
        required: stream names that make a group complete.
        max_waiting: complete groups allowed to wait behind an older incomplete one before that
            one is dropped.
        max_pending: incomplete groups kept at most (the oldest are dropped beyond).
    """

    def __init__(self, required: Iterable[str], max_waiting: int = 3,
                 max_pending: int = 64) -> None:
        self.required = frozenset(required)
        if not self.required:
            raise ValueError('at least one required stream')
        self.max_waiting = max_waiting
        self.max_pending = max_pending
        self._groups: dict[int, StampGroup] = {}
        self._released = -1

    def clear(self) -> None:
        """Forget everything pending (the release order starts again)."""
        self._groups.clear()
        self._released = -1

    @property
    def pending(self) -> int:
        """Groups held (complete or not)."""
        return len(self._groups)

    def add(self, stream: str, stamp: int, item: Any) -> GroupingResult:
        """Add one message; returns the groups that became releasable.

        An item for a stamp already released is dropped silently (a duplicate or a straggler);
        a second item of the same stream and stamp replaces the first.
        """
        if stamp <= self._released:
            return GroupingResult([], [])
        group = self._groups.setdefault(stamp, StampGroup(stamp))
        group.items[stream] = item
        dropped = self._trim()
        ready, more_dropped = self._release()
        return GroupingResult(ready, dropped + more_dropped)

    def _complete(self, group: StampGroup) -> bool:
        return self.required <= group.items.keys()

    def _trim(self) -> list[int]:
        dropped = []
        while len(self._groups) > self.max_pending:
            oldest = min(self._groups)
            del self._groups[oldest]
            dropped.append(oldest)
        return dropped

    def _release(self) -> tuple[list[StampGroup], list[int]]:
        ready: list[StampGroup] = []
        dropped: list[int] = []
        while self._groups:
            stamps = sorted(self._groups)
            head = self._groups[stamps[0]]
            if self._complete(head):
                ready.append(self._pop(head.stamp))
                continue
            waiting = sum(1 for s in stamps[1:] if self._complete(self._groups[s]))
            if waiting < self.max_waiting:
                break
            self._pop(head.stamp)
            dropped.append(head.stamp)
        return ready, dropped

    def _pop(self, stamp: int) -> StampGroup:
        self._released = max(self._released, stamp)
        return self._groups.pop(stamp)


class StampedHistory:
    """The last few items of a stream that is not published every step (e.g. a latched table).

    :meth:`latest` answers "the newest item stamped at or before S" and, for the first frame of
    an episode, "... and after the previous episode's start" so that a frame is never paired
    with the previous episode's item.
    """

    def __init__(self, keep: int = 8) -> None:
        self.keep = keep
        self._items: list[tuple[int, Any]] = []

    def clear(self) -> None:
        self._items.clear()

    def add(self, stamp: int, item: Any) -> None:
        self._items.append((stamp, item))
        self._items.sort(key=lambda p: p[0])
        del self._items[:-self.keep]

    def newest_stamp(self) -> int:
        """The stamp of the newest item (-1 when there is none)."""
        return self._items[-1][0] if self._items else -1

    def latest(self, at_or_before: int, after: int | None = None) -> Any | None:
        """Newest item with ``after < stamp <= at_or_before`` (None if there is none)."""
        for stamp, item in reversed(self._items):
            if stamp <= at_or_before:
                return item if after is None or stamp > after else None
        return None
