"""A short-lived node for inspecting the ROS graph, with a wait for discovery."""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from amslam_common.dds import use_loopback

T = TypeVar('T')
HIDDEN_PREFIX = '_ros2cli_'


@contextmanager
def cli_node(name: str = 'node') -> Iterator[Any]:
    """An rclpy node (hidden name) on the loopback profile; shuts rclpy down afterwards."""
    use_loopback()
    import rclpy

    rclpy.init(args=[])
    node = rclpy.create_node(f'{HIDDEN_PREFIX}{name}_{os.getpid()}', start_parameter_services=False)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def settle(
    node: Any, query: Callable[[], T], minimum_s: float = 1.0, stable_s: float = 0.5,
    maximum_s: float = 2.5,
) -> T:
    """Poll a graph query until its answer stops changing (discovery has no daemon here)."""
    import rclpy

    start = time.monotonic()
    last = query()
    last_change = start
    while True:
        rclpy.spin_once(node, timeout_sec=0.05)
        now = time.monotonic()
        current = query()
        if current != last:
            last, last_change = current, now
        if now - start >= maximum_s:
            return last
        if now - start >= minimum_s and now - last_change >= stable_s:
            return last


def wait_for(node: Any, predicate: Callable[[], bool], timeout_s: float) -> bool:
    """Spin until predicate() is true or the timeout passes."""
    import rclpy

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return predicate()


def visible_nodes(node: Any) -> list[tuple[str, str]]:
    """(name, namespace) of every node except ros2-command helpers, sorted."""
    return sorted(
        (name, ns) for name, ns in node.get_node_names_and_namespaces()
        if not name.startswith(HIDDEN_PREFIX)
    )


def full_node_name(name: str, namespace: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


class ServiceTimeoutError(TimeoutError):
    """A service that did not appear, or did not answer, in time."""


def call_service(node: Any, srv_type: Any, name: str, request: Any,
                 timeout_s: float | None = None, ready_timeout_s: float | None = None) -> Any:
    """Wait for a service, call it and wait for the response (forever when timeout_s is None).

    ``ready_timeout_s`` bounds the wait for the service to appear (default: ``timeout_s``).
    Raises :class:`ServiceTimeoutError` naming what did not happen in time.
    """
    import rclpy

    client = node.create_client(srv_type, name)
    try:
        ready_s = timeout_s if ready_timeout_s is None else ready_timeout_s
        if not wait_for(node, client.service_is_ready,
                        float('inf') if ready_s is None else ready_s):
            raise ServiceTimeoutError(f'service {name} not available after {ready_s:g} s')
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout_s)
        if not future.done():
            raise ServiceTimeoutError(f'no response from {name} within {timeout_s:g} s')
        return future.result()
    finally:
        node.destroy_client(client)
