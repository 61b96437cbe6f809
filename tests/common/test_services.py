"""service_handler / topic_handler: an unexpected exception is answered, logged, survived."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from amslam_common.services import service_handler, topic_handler


class Logger:
    def __init__(self) -> None:
        self.errors: list[str] = []

    def error(self, text: str) -> None:
        self.errors.append(text)


@dataclass
class PlanResponse:
    INTERNAL: ClassVar[str] = 'INTERNAL'
    success: bool = True
    message: str = ''
    error_code: str = ''


@dataclass
class ExploreResponse:
    STOP_ERROR: ClassVar[str] = 'error'
    success: bool = True
    message: str = ''
    stop_reason: str = ''


@dataclass
class Node:
    logger: Logger = field(default_factory=Logger)
    seen: list[Any] = field(default_factory=list)

    def get_logger(self) -> Logger:
        return self.logger

    @service_handler
    def on_request(self, request: Any, response: Any) -> Any:
        if request == 'boom':
            raise KeyError('boom')
        response.message = 'fine'
        return response

    @topic_handler
    def on_message(self, msg: Any) -> None:
        if msg is None:
            raise ValueError('garbage')
        self.seen.append(msg)


def test_an_unexpected_exception_becomes_an_internal_error_response() -> None:
    node = Node()
    reply = node.on_request('boom', PlanResponse())
    assert not reply.success and reply.error_code == 'INTERNAL'
    assert reply.message == "internal error: KeyError: 'boom'"
    assert 'Traceback' in node.logger.errors[0]
    explore = node.on_request('boom', ExploreResponse())
    assert explore.stop_reason == 'error'
    assert node.on_request('ok', PlanResponse()).message == 'fine'


def test_a_topic_callback_that_raises_drops_the_message_and_goes_on() -> None:
    node = Node()
    node.on_message(None)
    node.on_message(3)
    assert node.seen == [3] and 'garbage' in node.logger.errors[0]
