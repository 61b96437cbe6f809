"""An rclpy executor that does less per message: callbacks run in the spinning thread, only the
services of a node's own callback groups go to a thread pool.

rclpy's executors (Jazzy, rclpy 7.1) wrap every callback in a Task whose end triggers a guard
condition, so each message costs the executor two or three passes of its Python loop (gather
the entities, build a wait set, wait, look up what is ready), and the multi-threaded one also
hands every callback to a thread pool and back. In the lock-step graph, where each agent step
sends about twenty messages, that loop was the largest single cost of an episode (about half
of all CPU, docs/evaluation.md).

:class:`LeanExecutor` waits once per pass and runs what is ready in the spinning thread, with
the same callback-group rules (a group that is busy keeps its entities out of the wait set) and
without waking itself for callbacks it ran itself. With ``num_threads > 0``, a service whose
callback group is not the node's default group (a node made it to block: the exploration phase,
the planner waiting for a map, the execution phase) runs in a pool of that many threads, and
its end wakes the loop; subscriptions, clients, timers, guard conditions and the parameter
services stay in the spinning thread, so a blocked service callback still gets the messages it
waits for. Callbacks that run in the spinning thread must not block (in amslam they store a
message and notify).

A subscription marked with :func:`defer` is read in batches while none of the node's pooled
services runs: it joins the wait set at most once per its period, and then every message that
waited is taken in order (a KEEP_LAST history of ``depth`` keeps them; a latched depth-1 topic
gives its newest). A pooled service of the node starts only once they have been read (so it
sees every message that arrived before its request, as without deferring), and while it runs
(the node's phase, or a request that needs the topic now) they are read at every pass. The
planner and execution nodes, idle through the exploration phase, and the exploration node,
idle through the execution phase, so stop waking for every step's messages.

Tasks (coroutines awaiting futures, ``create_task``) run in the spinning thread as rclpy's own
executors run them. ``AMSLAM_EXECUTOR=rclpy`` (:func:`stock_rclpy`) gives the nodes rclpy's own
executors and QoS event handlers instead (to compare, or if a newer rclpy changes what this
relies on).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from concurrent.futures import Future as PoolFuture
from concurrent.futures import ThreadPoolExecutor
from contextlib import suppress
from typing import Any

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.executors import Executor, ExternalShutdownException, TimeoutObject, await_or_execute
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.service import Service
from rclpy.subscription import Subscription
from rclpy.task import Task
from rclpy.utilities import timeout_sec_to_nsec
from rclpy.waitable import NumberOfEntities

EXECUTOR_ENV = 'AMSLAM_EXECUTOR'
# Groups whose can_execute does not depend on the entity: asked once per pass.
_PLAIN_GROUPS = (MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup)
# The attribute :func:`defer` sets on a subscription: its batch period in seconds.
_DEFER_ATTR = '_amslam_defer_s'
DEFAULT_DEFER_S = 0.1


def defer(subscription: Any, period_s: float = DEFAULT_DEFER_S) -> Any:
    """Mark ``subscription`` to be read in batches, at most every ``period_s``, while none of
    its node's pooled services runs (:class:`LeanExecutor`; rclpy's own executors ignore the
    mark). Its QoS history must hold what is published in one period (``STEP_QOS`` keeps 50
    steps). Returns the subscription."""
    if period_s <= 0:
        raise ValueError(f'defer period must be positive, got {period_s}')
    setattr(subscription, _DEFER_ATTR, float(period_s))
    return subscription


def deferred_period(entity: Any) -> float | None:
    """The batch period :func:`defer` gave ``entity``, or None."""
    return getattr(entity, _DEFER_ATTR, None)


class _NoWake:
    """The guard a handler run in the spinning thread triggers: nothing to wake."""

    def trigger(self) -> None:
        pass


def _handler(executor: Executor, entity: Any, take: Callable[[Any], Any], guard: Any) -> Task:
    """rclpy's callback task (Executor._make_handler) with the guard to trigger given."""
    entity._executor_event = True

    async def handler(entity: Any, gc: Any, is_shutdown: bool, work_tracker: Any) -> None:
        if is_shutdown or not entity.callback_group.beginning_execution(entity):
            entity._executor_event = False
            gc.trigger()
            return
        with work_tracker:
            call_coroutine = take(entity)
            entity._executor_event = False
            gc.trigger()
            try:
                if call_coroutine is not None:
                    await call_coroutine()
            finally:
                entity.callback_group.ending_execution(entity)
                with suppress(InvalidHandle):
                    gc.trigger()

    return Task(handler, (entity, guard, executor._is_shutdown, executor._work_tracker),
                executor=executor)


def _take_all(sub: Any) -> Callable[[], Any] | None:
    """Take every message waiting on ``sub`` (oldest first): one callback call for each."""
    messages = []
    try:
        with sub.handle:
            while (info := sub.handle.take_message(sub.msg_type, sub.raw)) is not None:
                messages.append((info[0],) if sub._callback_type is
                                Subscription.CallbackType.MessageOnly else info)
    except InvalidHandle:
        return None
    if not messages:
        return None

    async def _execute() -> None:
        for args in messages:
            await await_or_execute(sub.callback, *args)

    return _execute


class LeanExecutor(Executor):
    """One wait per pass, callbacks in the spinning thread, blocking services in a pool."""

    def __init__(self, num_threads: int = 0, *, context: Any = None) -> None:
        super().__init__(context=context)
        self._pool = ThreadPoolExecutor(num_threads) if num_threads > 0 else None
        self._pooled: list[PoolFuture[None]] = []
        self._no_wake = _NoWake()
        self._owner_signature: tuple[tuple[int, ...], ...] = ()
        self._owner: dict[int, Any] = {}
        self._deferred_due = 0.0  # monotonic time the deferred subscriptions are read next

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        done = super().shutdown(timeout_sec)
        if self._pool is not None:
            self._pool.shutdown(wait=False)
        return done

    def spin_once(self, timeout_sec: float | None = None) -> None:
        self._spin_once_impl(timeout_sec)

    def spin_once_until_future_complete(self, future: Any,
                                        timeout_sec: float | TimeoutObject | None = None) -> None:
        future.add_done_callback(lambda _: self.wake())
        self._spin_once_impl(timeout_sec, future.done)

    def _spin_once_impl(self, timeout_sec: float | TimeoutObject | None = None,
                        wait_condition: Callable[[], bool] = lambda: False) -> None:
        self._run_tasks()
        if wait_condition() or self._is_shutdown:
            return
        seconds = timeout_sec.timeout if isinstance(timeout_sec, TimeoutObject) else timeout_sec
        for entity, node, take in self._wait(timeout_sec_to_nsec(seconds)):
            if not entity.callback_group.can_execute(entity):
                continue
            if self._pool is not None and isinstance(entity, Service) \
                    and entity.callback_group is not node.default_callback_group:
                self._catch_up(node)  # the service sees every message that arrived before it
                self._pooled.append(self._pool.submit(_handler(self, entity, take, self._guard)))
                continue
            task = _handler(self, entity, take, self._no_wake)
            task()
            if not task.done():  # a coroutine waiting for a future: resumed by _run_tasks
                with self._tasks_lock:
                    self._tasks.append((task, entity, node))
            elif task.exception() is not None:
                raise task.exception()
        self._reap_pooled()

    def _catch_up(self, node: Any) -> None:
        """Take what waits on ``node``'s deferred subscriptions now, in the spinning thread."""
        for sub in node.subscriptions:
            if deferred_period(sub) is None or sub._executor_event:
                continue
            task = _handler(self, sub, _take_all, self._no_wake)
            task()
            if task.done() and task.exception() is not None:
                raise task.exception()

    def _run_tasks(self) -> None:
        """Run the tasks that wait to run or to resume (a task waiting for a future resumes
        once per pass: the future's end wakes the wait)."""
        with self._tasks_lock:
            tasks = [t for t in self._tasks if not t[0].executing() and not t[0].done()]
        for task, _, _ in tasks:
            task()
        with self._tasks_lock:
            self._tasks = [t for t in self._tasks if not t[0].done()]
        for task, _, _ in tasks:
            if task.done() and task.exception() is not None:
                raise task.exception()

    def _reap_pooled(self) -> None:
        for future in [f for f in self._pooled if f.done()]:
            self._pooled.remove(future)
            future.result()

    def _group_free(self, entity: Any, free: dict[int, bool]) -> bool:
        """can_execute, asking each mutually exclusive or reentrant group once per pass."""
        if entity._executor_event:
            return False
        group = entity.callback_group
        if type(group) not in _PLAIN_GROUPS:
            return bool(group.can_execute(entity))
        key = id(group)
        if key not in free:
            free[key] = bool(group.can_execute(entity))
        return free[key]

    def _owners(self, nodes: list[Any]) -> dict[int, Any]:
        """Entity id -> its node, rebuilt when the nodes or their entities change."""
        signature = tuple((id(n), len(n._subscriptions), len(n._timers), len(n._clients),
                           len(n._services), len(n._guards), len(list(n.waitables)))
                          for n in nodes)
        if signature != self._owner_signature:
            self._owner_signature = signature
            self._owner = {id(e): node for node in nodes
                           for e in (*node.timers, *node.subscriptions, *node.guards,
                                     *node.clients, *node.services, *node.waitables)}
        return self._owner

    def _wait(self, timeout_nsec: int) -> list[tuple[Any, Any, Callable[[Any], Any]]]:
        """Wait for work; what is ready, in rclpy's order (timers, subscriptions, guard
        conditions, clients, services, waitables)."""
        nodes = self.get_nodes()
        free: dict[int, bool] = {}
        now = time.monotonic()
        # deferred subscriptions: every pass while a pooled service runs, else once per period
        read_deferred = bool(self._pooled) or now >= self._deferred_due
        deferred_left_out = False
        subs: list[Any] = []
        timers: list[Any] = []
        clients: list[Any] = []
        services: list[Any] = []
        guards: list[Any] = []
        waitables: list[Any] = []
        left_out: set[int] = set()  # the QoS event handlers of deferred subscriptions left out
        for node in nodes:
            for e in node.subscriptions:
                period = deferred_period(e)
                if period is not None and not read_deferred:
                    # (Fast DDS wakes a wait set holding a subscription's events on its data)
                    deferred_left_out = True
                    left_out.update(id(h) for h in getattr(e, 'event_handlers', ()))
                elif self._group_free(e, free):
                    subs.append(e)
            timers += [e for e in node.timers if self._group_free(e, free)]
            clients += [e for e in node.clients if self._group_free(e, free)]
            services += [e for e in node.services if self._group_free(e, free)]
            waitables += [e for e in node.waitables
                          if id(e) not in left_out and self._group_free(e, free)]
            for gc in node.guards:
                if self._group_free(gc, free):
                    if gc._executor_triggered:
                        gc.trigger()
                    guards.append(gc)
        own_guards = [g for g in (self._guard, self._sigint_gc) if g is not None]
        held: list[Any] = []  # handles held (not destroyable) while the wait set uses them
        try:
            live = {kind: _hold(entities, held) for kind, entities in (
                ('sub', subs), ('timer', timers), ('client', clients), ('service', services),
                ('guard', guards + own_guards))}
            count = NumberOfEntities(len(live['sub']), len(live['guard']), len(live['timer']),
                                     len(live['client']), len(live['service']))
            live_waitables = []
            for waitable in waitables:
                try:
                    waitable.__enter__()
                except InvalidHandle:
                    continue
                held.append(waitable)
                count += waitable.get_num_entities()
                live_waitables.append(waitable)
            context_handle: Any = self._context.handle
            context_handle.__enter__()
            held.append(context_handle)
            wait_set = _rclpy.WaitSet(count.num_subscriptions, count.num_guard_conditions,
                                      count.num_timers, count.num_clients, count.num_services,
                                      count.num_events, self._context.handle)
            wait_set.clear_entities()
            for entity in live['sub']:
                wait_set.add_subscription(entity.handle)
            for entity in live['client']:
                wait_set.add_client(entity.handle)
            for entity in live['service']:
                wait_set.add_service(entity.handle)
            for entity in live['timer']:
                wait_set.add_timer(entity.handle)
            for entity in live['guard']:
                wait_set.add_guard_condition(entity.handle)
            for waitable in live_waitables:
                waitable.add_to_wait_set(wait_set)
            if deferred_left_out:  # wake when they are due
                due_nsec = max(0, int((self._deferred_due - now) * 1e9))
                timeout_nsec = due_nsec if timeout_nsec < 0 else min(timeout_nsec, due_nsec)
            wait_set.wait(timeout_nsec)
            if self._is_shutdown:
                return []
            if not self._context.ok():
                raise ExternalShutdownException()
            ready_subs = set(wait_set.get_ready_entities('subscription'))
            ready_guards = set(wait_set.get_ready_entities('guard_condition'))
            ready_timers = set(wait_set.get_ready_entities('timer'))
            ready_clients = set(wait_set.get_ready_entities('client'))
            ready_services = set(wait_set.get_ready_entities('service'))
            for gc in guards:
                if gc.handle.pointer in ready_guards:
                    gc._executor_triggered = True
            ready_waitables = [w for w in live_waitables if w.is_ready(wait_set)]
        finally:
            for handle in reversed(held):
                handle.__exit__(None, None, None)
        owner = self._owners(nodes)
        ready: list[tuple[Any, Any, Callable[[Any], Any]]] = []
        for tmr in live['timer']:
            if tmr.handle.pointer in ready_timers and tmr.handle.is_timer_ready():
                ready.append((tmr, owner[id(tmr)], self._take_timer))
        periods: list[float] = []  # of the deferred subscriptions read in this pass
        for sub in live['sub']:
            if sub.handle.pointer in ready_subs:
                period = deferred_period(sub)
                if period is None:
                    ready.append((sub, owner[id(sub)], self._take_subscription))
                else:
                    ready.append((sub, owner[id(sub)], _take_all))
                    periods.append(period)
        if periods and not self._pooled:  # the next batch after the shortest period
            self._deferred_due = time.monotonic() + min(periods)
        ready += [(g, owner[id(g)], self._take_guard_condition) for g in guards
                  if g._executor_triggered]
        ready += [(c, owner[id(c)], self._take_client) for c in live['client']
                  if c.handle.pointer in ready_clients]
        ready += [(s, owner[id(s)], self._take_service) for s in live['service']
                  if s.handle.pointer in ready_services]
        ready += [(w, owner[id(w)], self._take_waitable) for w in ready_waitables]
        return ready


def _hold(entities: list[Any], held: list[Any]) -> list[Any]:
    """The entities whose handle could be held (a destroyed one is left out)."""
    live = []
    for entity in entities:
        try:
            entity.handle.__enter__()
        except InvalidHandle:
            continue
        held.append(entity.handle)
        live.append(entity)
    return live


def stock_rclpy() -> bool:
    """True when ``AMSLAM_EXECUTOR=rclpy`` asks for rclpy's own executors and event handlers."""
    return os.environ.get(EXECUTOR_ENV, '').strip() == 'rclpy'


def node_executor(threads: int = 1, context: Any = None) -> Executor:
    """The executor a node spins in: :class:`LeanExecutor` (``threads > 1``: its blocking
    services in a pool of that many threads), or rclpy's own with ``AMSLAM_EXECUTOR=rclpy``."""
    if stock_rclpy():
        from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor

        if threads > 1:
            return MultiThreadedExecutor(num_threads=threads, context=context)
        return SingleThreadedExecutor(context=context)
    return LeanExecutor(num_threads=threads if threads > 1 else 0, context=context)
