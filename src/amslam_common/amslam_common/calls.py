"""Blocking service calls from a node that is spun by the caller.

``rclpy.spin_until_future_complete`` costs about 4 ms per call here (it builds a timer and a
wait set each time); spinning a long-lived executor until the future is done costs about 0.5 ms.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any


class ServiceTimeoutError(TimeoutError):
    """A service did not answer in time."""


def call(
    executor: Any, client: Any, request: Any, timeout_s: float = 10.0,
    while_waiting: Callable[[], None] | None = None,
) -> Any:
    """Call a service and spin ``executor`` until it answers; ServiceTimeoutError otherwise.

    ``while_waiting`` runs between spins (for example a check that raises when a node died).
    """
    future = client.call_async(request)
    deadline = time.monotonic() + timeout_s
    while not future.done():
        if while_waiting is not None:
            while_waiting()
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            client.remove_pending_request(future)
            raise ServiceTimeoutError(f'{client.srv_name} did not answer within {timeout_s:.1f} s')
        executor.spin_once(timeout_sec=min(remaining, 0.1))
    return future.result()


def wait_for_service(executor: Any, client: Any, timeout_s: float) -> bool:
    """Spin until the service is available or the timeout passes."""
    deadline = time.monotonic() + timeout_s
    while not client.service_is_ready():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)
    return True
