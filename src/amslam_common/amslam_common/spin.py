"""Every node's main(): loopback DDS, init, spin until Ctrl-C or shutdown, clean up."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from amslam_common.dds import use_loopback


def spin_node(make_node: Callable[[], Any], args: list[str] | None = None,
              threads: int = 1) -> None:
    """Run one node until interrupted. ``threads > 1`` uses a MultiThreadedExecutor (for nodes
    whose service callbacks wait on their own subscriptions)."""
    use_loopback()
    import rclpy
    from rclpy.executors import (
        ExternalShutdownException,
        MultiThreadedExecutor,
        SingleThreadedExecutor,
    )

    rclpy.init(args=args)
    executor = MultiThreadedExecutor(num_threads=threads) if threads > 1 \
        else SingleThreadedExecutor()
    node = None
    try:
        node = make_node()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
