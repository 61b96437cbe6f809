"""Stamps as integers: ``builtin_interfaces/Time`` <-> nanoseconds, for exact matching.

Every message of one simulator step carries the same ``header.stamp``; nodes match them by
:func:`stamp_ns`, the one conversion the graph uses.
"""

from __future__ import annotations

from typing import Any, Protocol

NS_PER_S = 1_000_000_000


class TimeLike(Protocol):
    sec: int
    nanosec: int


def stamp_ns(stamp: TimeLike) -> int:
    """A ``builtin_interfaces/Time`` (anything with ``sec`` and ``nanosec``) in nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def header_ns(msg: Any) -> int:
    """The stamp of a message's ``header`` in nanoseconds."""
    return stamp_ns(msg.header.stamp)


def split_ns(ns: int) -> tuple[int, int]:
    """Nanoseconds -> (sec, nanosec), for building a ``builtin_interfaces/Time``."""
    return ns // NS_PER_S, ns % NS_PER_S
