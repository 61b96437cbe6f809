"""parser_node's /amslam/parse_task on the real graph: it answers one consistent reading of a
task, rejects bad input with BAD_REQUEST, and keeps serving."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator

import pytest

try:
    from amslam_msgs.srv import ParseTask
except ImportError as err:  # the interface is built by the amslam_msgs CMake package
    pytest.skip(f'amslam_msgs.srv.ParseTask is not importable yet ({err}); build amslam_msgs '
                '(make venv)', allow_module_level=True)

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from amslam_common.dds import use_loopback
from amslam_interaction.parser_node import TASK_SERVICE_NAME, ParserNode

pytestmark = pytest.mark.graph

GOAL = 'Put a heated apple on the table.'
STEPS = ['Turn around and walk to the counter.', 'Pick up the apple from the counter.',
         'Turn right and walk to the microwave.', 'Heat the apple in the microwave.',
         'Turn left and walk to the table.', 'Put the apple on the table.']


@pytest.fixture(scope='module')
def client() -> Iterator:
    use_loopback()
    context = Context()
    rclpy.init(args=[], context=context, domain_id=100 + (os.getpid() + 37) % 100)
    server = ParserNode(context=context)
    caller = rclpy.create_node('task_reader_test_client', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(server)
    executor.add_node(caller)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    cli = caller.create_client(ParseTask, TASK_SERVICE_NAME)
    assert cli.wait_for_service(timeout_sec=20.0), 'service did not appear'

    def call(goal: str, instructions: list[str]) -> ParseTask.Response:
        future = cli.call_async(ParseTask.Request(goal_text=goal, instructions=instructions))
        deadline = time.monotonic() + 30.0
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.005)
        assert future.done(), 'no answer within 30 s'
        return future.result()

    try:
        yield call
    finally:
        executor.shutdown(timeout_sec=2.0)
        caller.destroy_node()
        server.destroy_node()
        rclpy.shutdown(context=context)
        spinner.join(timeout=5.0)


def test_service_reads_a_whole_task(client) -> None:
    r = client(GOAL, STEPS)
    assert r.success and r.message == '' and r.error_code == '' and not r.fallback
    assert r.task_type == 'pick_heat_then_place_in_recep' and 0.5 < r.task_type_confidence <= 1
    assert 0.0 < r.reading_confidence <= 1.0
    got = [(s.index, s.type, s.target, s.container, s.receptacle) for s in r.subgoals]
    assert [g[1] for g in got] == ['GotoLocation', 'PickupObject', 'GotoLocation', 'HeatObject',
                                   'GotoLocation', 'PutObject']
    assert got[0][2:4] == ('Apple', 'CounterTop') and got[2][2] == 'Microwave'
    # one object carried through: picked, heated and put
    assert got[1][2] == got[3][2] == got[5][2] == 'Apple'
    assert got[3][4] == 'Microwave' and got[5][4] == got[4][2] == 'DiningTable'
    assert all(s.source == 'task' and not list(s.object_ids) for s in r.subgoals)
    assert [s.instruction for s in r.subgoals] == STEPS
    assert len(r.alternative_subgoal) == len(r.alternative_targets) == len(
        r.alternative_containers)
    navigations = {i for i, s in enumerate(r.subgoals) if s.type == 'GotoLocation'}
    assert set(r.alternative_subgoal) <= navigations


def test_service_rejects_bad_input_and_keeps_serving(client) -> None:
    for goal, steps in (('', STEPS), (GOAL, []), (GOAL, ['?!', *STEPS[1:]])):
        r = client(goal, steps)
        assert not r.success and r.message and r.error_code == ParseTask.Response.BAD_REQUEST
    again = client(GOAL, STEPS)
    assert again.success and len(again.subgoals) == len(STEPS)
