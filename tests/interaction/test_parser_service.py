"""parser_node: /amslam/parse_instruction answers, and rejects bad input while it keeps serving."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator

import pytest

try:
    from amslam_msgs.srv import ParseInstruction
except ImportError as err:  # the interface is built by the amslam_msgs CMake package
    pytest.skip(f'amslam_msgs.srv.ParseInstruction is not importable yet ({err}); build '
                'amslam_msgs (make venv)', allow_module_level=True)

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from amslam_common.dds import use_loopback
from amslam_interaction.parser_node import SERVICE_NAME, ParserNode

pytestmark = pytest.mark.graph


@pytest.fixture(scope='module')
def client() -> Iterator:
    use_loopback()
    context = Context()
    rclpy.init(args=[], context=context, domain_id=100 + os.getpid() % 100)
    server = ParserNode(context=context)
    caller = rclpy.create_node('parser_test_client', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(server)
    executor.add_node(caller)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    cli = caller.create_client(ParseInstruction, SERVICE_NAME)
    assert cli.wait_for_service(timeout_sec=20.0), 'service did not appear'

    def call(instruction: str, next_instruction: str = '') -> ParseInstruction.Response:
        request = ParseInstruction.Request(instruction=instruction,
                                           next_instruction=next_instruction)
        future = cli.call_async(request)
        deadline = time.monotonic() + 20.0
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.005)
        assert future.done(), 'no answer within 20 s'
        return future.result()

    try:
        yield call
    finally:
        executor.shutdown(timeout_sec=2.0)
        caller.destroy_node()
        server.destroy_node()
        rclpy.shutdown(context=context)
        spinner.join(timeout=5.0)


def test_service_answers(client) -> None:
    r = client('Turn around and walk to the fridge.', 'Open the fridge and put the apple in it.')
    assert r.success and r.message == ''
    assert r.is_navigation and r.subgoal_type == 'GotoLocation'
    assert (r.target, r.container) == ('Fridge', 'None')
    for p in (r.navigation_confidence, r.subgoal_type_confidence, r.target_confidence,
              r.container_confidence):
        assert 0.5 < p <= 1.0
    # The ranked readings: the answer first, then others, most probable first.
    assert (r.candidate_targets[0], r.candidate_containers[0]) == (r.target, r.container)
    assert len(r.candidate_targets) == len(r.candidate_containers) == len(
        r.candidate_probabilities) > 1
    assert list(r.candidate_probabilities[1:]) == sorted(r.candidate_probabilities[1:],
                                                         reverse=True)
    assert r.candidate_probabilities[0] == pytest.approx(
        r.container_confidence * r.target_confidence, rel=1e-3)
    assert len(set(zip(r.candidate_targets, r.candidate_containers, strict=True))) == len(
        r.candidate_targets)
    pick = client('Pick up the apple from the counter.', '')
    assert pick.success and not pick.is_navigation and pick.subgoal_type == 'PickupObject'


def test_service_rejects_bad_input_and_keeps_serving(client) -> None:
    for bad in ('', '    ', '?!.,'):
        r = client(bad, 'Pick up the apple.')
        assert not r.success and r.message, repr(bad)
    again = client('Walk to the sink.', 'Wash the mug in the sink.')
    assert again.success and again.is_navigation and again.target == 'SinkBasin'
