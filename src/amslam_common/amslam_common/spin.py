"""Every node's main(): loopback DDS, init, spin until Ctrl-C or shutdown, clean up.

A node whose parameters are not allowed (:class:`amslam_common.params.ParameterError`) stops at
start with one line naming the parameter and what is allowed, and exit code 2.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from amslam_common.dds import use_loopback
from amslam_common.params import ParameterError

EXIT_BAD_PARAMETER = 2


def spin_node(make_node: Callable[[], Any], args: list[str] | None = None,
              threads: int = 1) -> None:
    """Run one node until interrupted, in :func:`amslam_common.lean_executor.node_executor`
    (``threads > 1``: services of the node's own callback groups run in a pool of that many
    threads, for nodes whose service callbacks wait on their own subscriptions)."""
    use_loopback()
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from amslam_common.executors import drop_default_event_handlers, restore_event_handlers
    from amslam_common.lean_executor import node_executor, stock_rclpy

    rclpy.init(args=args)
    executor = node_executor(threads)
    node = None
    dropped: list[Any] = []
    failed: ParameterError | None = None
    try:
        node = make_node()
        if not stock_rclpy():
            dropped = drop_default_event_handlers(node)
        executor.add_node(node)
        executor.spin()
    except ParameterError as error:
        failed = error
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        if node is not None:
            restore_event_handlers(node, dropped)
            node.destroy_node()
        rclpy.try_shutdown()
    if failed is not None:
        name = getattr(make_node, '__name__', 'node')
        print(f'[{name}] error: {failed}', file=sys.stderr, flush=True)
        sys.exit(EXIT_BAD_PARAMETER)
