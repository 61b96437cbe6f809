"""QuietMultiThreadedExecutor: a service callback that waits for a subscription still gets its
messages (the pattern of the exploration, planner and execution nodes), and every callback is
handed to the thread pool once (rclpy's executor hands a queued one out again and again)."""

from __future__ import annotations

import threading
import time

from std_msgs.msg import Int32
from std_srvs.srv import Trigger

from amslam_common.executors import QuietMultiThreadedExecutor


def test_a_waiting_service_gets_its_messages_and_each_callback_is_submitted_once() -> None:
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
        executor = QuietMultiThreadedExecutor(num_threads=2, context=server_ctx)
        submitted: list[object] = []
        original = executor._executor.submit

        def counting_submit(fn, *args):  # type: ignore[no-untyped-def]
            submitted.append(args[0] if args else fn)
            return original(fn, *args)

        executor._executor.submit = counting_submit  # type: ignore[method-assign]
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
