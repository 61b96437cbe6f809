"""Less executor work per message: a multi-threaded executor that does not spin while a callback
waits for a worker thread, and nodes without the default QoS event handlers.

rclpy's :class:`~rclpy.executors.MultiThreadedExecutor` (Jazzy, rclpy 7.1) hands each ready
callback to a thread pool as a task and keeps the task in its list until it is done. Until a
worker thread has started it, every pass of the executor's loop yields the same task again, and
the loop submits it again, rebuilds the wait set and goes round: the main thread runs flat out,
holding the GIL the worker needs to start. On a loaded 2-core host that made an idle
subscription to the agent state cost about 4 ms of CPU per message instead of about 1 ms (the
planner, exploration and execution nodes each spent more CPU on this than on their work;
docs/evaluation.md has the profile).

:class:`QuietMultiThreadedExecutor` submits each task once and, when the loop yields a task that
is submitted but not yet started, waits until a worker starts it instead of going round. A task
that has started and is suspended (a coroutine awaiting a future) is handed out again as before.

:func:`drop_default_event_handlers`: rclpy gives every publisher and subscription handlers for
the "incompatible QoS" and "incompatible type" events (two waitables each: sim_node has 20), and
every executor wake-up adds each to a new wait set and asks it whether it is ready, in Python.
They only log a warning when a peer's QoS or type cannot match, which in this graph (one QoS
table, amslam_common.qos, and one message package) does not happen; ``ros2 topic info -v``
shows both ends' QoS when one wants to check.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from rclpy.executors import (
    ConditionReachedException,
    ExternalShutdownException,
    MultiThreadedExecutor,
    ShutdownException,
    TimeoutException,
    TimeoutObject,
)

# How long the loop waits for a queued task to start before it looks at the graph again.
QUEUED_WAIT_S = 0.05


class QuietMultiThreadedExecutor(MultiThreadedExecutor):
    """MultiThreadedExecutor without the busy loop over tasks that wait for a worker."""

    def __init__(self, num_threads: int | None = None, *, context: Any = None) -> None:
        super().__init__(num_threads=num_threads, context=context)
        self._started = threading.Condition()
        self._queued: set[int] = set()

    def _run(self, handler: Any) -> None:
        with self._started:
            self._queued.discard(id(handler))
            self._started.notify_all()
        handler()

    def _spin_once_impl(self, timeout_sec: float | TimeoutObject | None = None,
                        wait_condition: Callable[[], bool] = lambda: False) -> None:
        try:
            handler: Any = self.wait_for_ready_callbacks(timeout_sec, None, wait_condition)[0]
        except (ExternalShutdownException, ShutdownException, TimeoutException,
                ConditionReachedException):
            return
        key = id(handler)
        with self._started:
            if key in self._queued:  # handed out again before a worker started it
                self._started.wait_for(lambda: key not in self._queued, QUEUED_WAIT_S)
                return
            self._queued.add(key)
        self._executor.submit(self._run, handler)
        self._futures.append(handler)
        for future in self._futures[:]:
            if future.done():
                self._futures.remove(future)
                future.result()  # raise any exceptions


def drop_default_event_handlers(node: Any) -> list[Any]:
    """Take the QoS event handlers rclpy made by default out of ``node``'s waitables (before
    it is spun); returns them (give them back with :func:`restore_event_handlers` before
    ``destroy_node``, which removes each). Handlers a node created itself with callbacks stay."""
    from rclpy.event_handler import EventHandler

    dropped = []
    for entity in [*node.publishers, *node.subscriptions]:
        for handler in getattr(entity, 'event_handlers', []):
            if isinstance(handler, EventHandler) and _is_default(handler) \
                    and handler in node.waitables:
                node.remove_waitable(handler)
                dropped.append(handler)
    return dropped


def restore_event_handlers(node: Any, handlers: list[Any]) -> None:
    """Put handlers :func:`drop_default_event_handlers` took out back into ``node``'s waitables:
    rclpy's ``destroy_node`` removes every publisher's and subscription's handlers and raises
    ``ValueError`` on one it does not find, leaving the node's DDS entities behind."""
    for handler in handlers:
        if handler not in node.waitables:
            node.add_waitable(handler)


def _is_default(handler: Any) -> bool:
    """Whether the handler's callback is one of rclpy's default loggers
    (``_default_incompatible_qos_callback``, ``_default_incompatible_type_callback``)."""
    return '_default_' in getattr(getattr(handler, 'callback', None), '__qualname__', '')
