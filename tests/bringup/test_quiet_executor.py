"""The node executors: a service callback that waits for a subscription still gets its messages
(the pattern of the exploration, planner and execution nodes); QuietMultiThreadedExecutor hands
every callback to the thread pool once (rclpy's executor hands a queued one out again and
again); LeanExecutor runs timers, clients, guard conditions and tasks in its own thread."""

from __future__ import annotations

import threading
import time

import pytest
from std_msgs.msg import Int32
from std_srvs.srv import Trigger

from amslam_common.executors import QuietMultiThreadedExecutor
from amslam_common.lean_executor import LeanExecutor


def test_a_waiting_service_gets_its_messages_and_each_callback_is_submitted_once() -> None:
    _waiting_service(lambda ctx: QuietMultiThreadedExecutor(num_threads=2, context=ctx),
                     count_submits=True)


def test_the_lean_executor_runs_a_blocking_service_beside_its_subscriptions() -> None:
    _waiting_service(lambda ctx: LeanExecutor(num_threads=2, context=ctx), count_submits=False)


def _waiting_service(make_executor, count_submits: bool) -> None:  # type: ignore[no-untyped-def]
    import rclpy
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    server_ctx, client_ctx = Context(), Context()
    rclpy.init(context=server_ctx)
    rclpy.init(context=client_ctx)
    try:
        node = rclpy.create_node('quiet_server', context=server_ctx)
        seen: list[int] = []
        cv = threading.Condition()

        def on_msg(msg: Int32) -> None:
            with cv:
                seen.append(msg.data)
                cv.notify_all()

        def on_call(_req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
            with cv:  # waits for messages that only another thread can deliver
                res.success = cv.wait_for(lambda: len(seen) >= 20, timeout=30.0)
            res.message = str(len(seen))
            return res

        node.create_subscription(Int32, '/quiet/n', on_msg, 50,
                                 callback_group=MutuallyExclusiveCallbackGroup())
        node.create_service(Trigger, '/quiet/wait', on_call,
                            callback_group=MutuallyExclusiveCallbackGroup())
        executor = make_executor(server_ctx)
        submitted: list[object] = []
        if count_submits:
            original = executor._executor.submit

            def counting_submit(fn, *args):  # type: ignore[no-untyped-def]
                submitted.append(args[0] if args else fn)
                return original(fn, *args)

            executor._executor.submit = counting_submit
        executor.add_node(node)
        spinner = threading.Thread(target=executor.spin, daemon=True)
        spinner.start()

        peer = rclpy.create_node('quiet_client', context=client_ctx)
        peer_exec = SingleThreadedExecutor(context=client_ctx)
        peer_exec.add_node(peer)
        pub = peer.create_publisher(Int32, '/quiet/n', 50)
        client = peer.create_client(Trigger, '/quiet/wait')
        assert client.wait_for_service(timeout_sec=30.0)
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            peer_exec.spin_once(timeout_sec=0.05)
        future = client.call_async(Trigger.Request())
        for i in range(20):
            pub.publish(Int32(data=i))
        peer_exec.spin_until_future_complete(future, timeout_sec=60.0)
        assert future.done() and future.result().success, seen
        assert seen == list(range(20))
        handed = [h for h in submitted if h is not None]
        assert len(handed) == len({id(h) for h in handed})     # no task submitted twice
        executor.shutdown()
        spinner.join(timeout=10.0)
    finally:
        rclpy.try_shutdown(context=client_ctx)
        rclpy.try_shutdown(context=server_ctx)


def test_the_lean_executor_runs_timers_guards_clients_and_tasks() -> None:
    import rclpy
    from rclpy.context import Context

    ctx = Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node('lean_all', context=ctx)
        executor = LeanExecutor(context=ctx)
        executor.add_node(node)
        fired: list[str] = []
        timer = node.create_timer(0.01, lambda: fired.append('timer'))
        guard = node.create_guard_condition(lambda: fired.append('guard'))
        node.create_service(Trigger, '/lean/ping',
                            lambda _q, res: setattr(res, 'success', True) or res)
        client = node.create_client(Trigger, '/lean/ping')
        guard.trigger()

        async def coroutine() -> str:
            reply = await client.call_async(Trigger.Request())
            return 'answered' if reply.success else 'refused'

        assert client.wait_for_service(timeout_sec=30.0)
        task = executor.create_task(coroutine)
        executor.spin_until_future_complete(task, timeout_sec=30.0)
        assert task.result() == 'answered'
        deadline = time.monotonic() + 30.0
        while not {'timer', 'guard'} <= set(fired) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        assert {'timer', 'guard'} <= set(fired)
        timer.cancel()
        executor.shutdown()
    finally:
        rclpy.try_shutdown(context=ctx)


def test_a_deferred_subscription_is_read_in_batches_and_caught_up_before_a_service() -> None:
    import rclpy
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
    from rclpy.context import Context
    from rclpy.duration import Duration
    from rclpy.executors import SingleThreadedExecutor

    from amslam_common.lean_executor import defer

    server_ctx, client_ctx = Context(), Context()
    rclpy.init(context=server_ctx)
    rclpy.init(context=client_ctx)
    try:
        node = rclpy.create_node('deferred_server', context=server_ctx)
        seen: list[int] = []
        at_call: list[int] = []

        def on_call(_req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
            at_call.append(len(seen))  # no waiting: what was read before the call began
            res.success = True
            return res

        topics = MutuallyExclusiveCallbackGroup()
        sub = defer(node.create_subscription(Int32, '/deferred/n', lambda m: seen.append(m.data),
                                             50, callback_group=topics), period_s=30.0)
        node.create_service(Trigger, '/deferred/call', on_call,
                            callback_group=MutuallyExclusiveCallbackGroup())
        executor = LeanExecutor(num_threads=2, context=server_ctx)
        passes = [0]
        original_wait = executor._wait

        def counting_wait(timeout_nsec: int):  # type: ignore[no-untyped-def]
            passes[0] += 1
            return original_wait(timeout_nsec)

        executor._wait = counting_wait  # type: ignore[method-assign]
        executor.add_node(node)
        spinner = threading.Thread(target=executor.spin, daemon=True)
        spinner.start()

        peer = rclpy.create_node('deferred_client', context=client_ctx)
        peer_exec = SingleThreadedExecutor(context=client_ctx)
        peer_exec.add_node(peer)
        pub = peer.create_publisher(Int32, '/deferred/n', 50)
        client = peer.create_client(Trigger, '/deferred/call')
        assert client.wait_for_service(timeout_sec=30.0)
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            peer_exec.spin_once(timeout_sec=0.05)
        pub.publish(Int32(data=0))  # the first after a quiet spell is read at once
        deadline = time.monotonic() + 30.0
        while not seen and time.monotonic() < deadline:
            peer_exec.spin_once(timeout_sec=0.01)
        assert seen == [0]
        before = passes[0]
        for i in range(1, 30):  # one message per 5 ms: without deferring, a pass for each
            pub.publish(Int32(data=i))
            peer_exec.spin_once(timeout_sec=0.005)
        assert pub.wait_for_all_acked(Duration(seconds=30))  # all 30 wait in the history
        assert passes[0] - before <= 3 and seen == [0]  # none read: the period is 30 s
        future = client.call_async(Trigger.Request())
        peer_exec.spin_until_future_complete(future, timeout_sec=60.0)
        assert future.done() and future.result().success
        assert at_call == [30] and seen == list(range(30))  # caught up, in order
        executor.shutdown()
        spinner.join(timeout=10.0)
        with pytest.raises(ValueError):
            defer(sub, period_s=0.0)
    finally:
        rclpy.try_shutdown(context=client_ctx)
        rclpy.try_shutdown(context=server_ctx)
