"""The latest message of a topic kept serialized, and decoded only when a node needs it.

A node that subscribes to a large topic of every step but reads it only now and then (the
planner reads the semantic map when a plan is asked for, a few times per episode; the map comes
50 times a second during exploration) paid for every message: rclpy turns each one into Python
objects and the node into arrays, off the agent's critical path but on the CPU that a second
evaluation graph needs. With a raw subscription (``create_subscription(..., raw=True)``) the
callback receives the serialized bytes; :class:`LatestSerialized` keeps the last of them and
decodes it once, when asked.

A message that fails to decode is reported once (``on_error``) and the last good one stays the
answer, as a node that drops a malformed message and keeps its previous state would do.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

T = TypeVar('T')


class LatestSerialized(Generic[T]):
    """The last serialized message received, decoded on demand (not thread-safe: callers lock)."""

    def __init__(self, decode: Callable[[bytes], T],
                 on_error: Callable[[Exception], None] | None = None) -> None:
        self._decode = decode
        self._on_error = on_error
        self._raw: bytes | None = None
        self.arrivals = 0
        self._tried = 0  # the arrival last decoded (or failed)
        self._good: T | None = None

    def put(self, data: bytes) -> None:
        self._raw = bytes(data)
        self.arrivals += 1

    def latest(self) -> T | None:
        """The newest message that decodes (None before the first)."""
        if self._raw is not None and self._tried != self.arrivals:
            self._tried = self.arrivals
            try:
                self._good = self._decode(self._raw)
            except Exception as err:  # a malformed message: keep the last good one
                if self._on_error is not None:
                    self._on_error(err)
        return self._good


def rclpy_decoder(msg_type: type, convert: Callable[[object], T]) -> Callable[[bytes], T]:
    """A decoder for :class:`LatestSerialized`: deserialize with rclpy, then ``convert``."""
    from rclpy.serialization import deserialize_message

    return lambda data: convert(deserialize_message(data, msg_type))
