"""Service and topic callbacks that never take a node down.

``@service_handler`` wraps a node's service callback ``(self, request, response) -> response``:
an unexpected exception is logged with its traceback and answered with ``success = false``, a
message naming the exception and, where the service type defines them, ``error_code =
INTERNAL`` or ``stop_reason = STOP_ERROR``; the node keeps serving.
Expected failures stay the callback's business (typed errors mapped to the codes of the .srv).
``@topic_handler`` does the same for subscription callbacks ``(self, *args)``: the message is
dropped and the error logged.
"""

from __future__ import annotations

import functools
import traceback
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar('F', bound=Callable[..., Any])


def internal_error(response: Any, error: BaseException) -> Any:
    """Fill ``response`` for an unexpected exception (see the module docstring)."""
    response.success = False
    response.message = f'internal error: {type(error).__name__}: {error}'
    code = getattr(type(response), 'INTERNAL', None)
    if code is not None and hasattr(response, 'error_code'):
        response.error_code = code
    stop = getattr(type(response), 'STOP_ERROR', None)
    if stop is not None and hasattr(response, 'stop_reason'):
        response.stop_reason = stop
    return response


def service_handler(callback: F) -> F:
    @functools.wraps(callback)
    def guarded(self: Any, request: Any, response: Any) -> Any:
        try:
            return callback(self, request, response)
        except Exception as error:
            self.get_logger().error(f'{callback.__name__}: unexpected {type(error).__name__}: '
                                    f'{error}\n{traceback.format_exc()}')
            return internal_error(response, error)
    return guarded  # type: ignore[return-value]


def topic_handler(callback: F) -> F:
    @functools.wraps(callback)
    def guarded(self: Any, *args: Any) -> None:
        try:
            callback(self, *args)
        except Exception as error:
            self.get_logger().error(f'{callback.__name__}: message dropped after unexpected '
                                    f'{type(error).__name__}: {error}\n{traceback.format_exc()}')
    return guarded  # type: ignore[return-value]
