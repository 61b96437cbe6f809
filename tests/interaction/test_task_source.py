"""The task subgoal source: it is given the task's language and nothing else, and turns the
reader's answer into subgoals (no ROS graph)."""

from __future__ import annotations

import inspect
from types import SimpleNamespace
from typing import Any

import pytest

from amslam_interaction.parts import PARSE_TASK, SUBGOAL_SOURCES, services_of
from amslam_interaction.subgoal_source import SubgoalSourceError, TaskSubgoalSource

GOAL = 'Put a clean knife in the drawer.'
STEPS = ['Walk to the counter.', 'Pick up the knife.', 'Go to the sink.', 'Wash the knife.',
         'Go to the drawer.', 'Put the knife in the drawer.']


def msg(index: int, kind: str, target: str = '', container: str = '', receptacle: str = '',
        object_ids: tuple[str, ...] = ()) -> SimpleNamespace:
    return SimpleNamespace(index=index, type=kind, target=target, container=container,
                           receptacle=receptacle, object_ids=list(object_ids),
                           instruction='', source='task')


def reply(**fields: Any) -> SimpleNamespace:
    base = dict(success=True, message='', subgoals=[
        msg(0, 'GotoLocation', 'Knife', 'CounterTop'), msg(1, 'PickupObject', 'Knife',
                                                           'CounterTop'),
        msg(2, 'GotoLocation', 'SinkBasin'), msg(3, 'CleanObject', 'Knife', '', 'SinkBasin'),
        msg(4, 'GotoLocation', 'Drawer'), msg(5, 'PutObject', 'Knife', '', 'Drawer')],
        alternative_subgoal=[0, 0, 4], alternative_targets=['ButterKnife', 'Knife', 'Cabinet'],
        alternative_containers=['CounterTop', 'DiningTable', ''])
    return SimpleNamespace(**{**base, **fields})


class Recorder:
    def __init__(self, answer: Any) -> None:
        self.answer, self.calls = answer, []

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        self.calls.append((args, kwargs))
        return self.answer


def test_the_source_is_handed_language_only() -> None:
    # the interface: a goal text and instructions in, nothing about the scene or the plan
    from amslam_msgs.srv import ParseTask

    assert ParseTask.Request.get_fields_and_field_types() == {
        'goal_text': 'string', 'instructions': 'sequence<string>'}
    assert list(inspect.signature(TaskSubgoalSource.subgoals).parameters) == [
        'self', 'instructions', 'goal_text']
    # the registered part calls the task reader's service and no ORACLE (/sim/gt/...) service
    assert services_of(SUBGOAL_SOURCES, 'task') == (PARSE_TASK,)
    parse = Recorder(reply())
    got = TaskSubgoalSource(parse).subgoals(STEPS, GOAL)
    assert parse.calls == [((GOAL, STEPS), {})]
    assert all(sg.source == 'task' and sg.object_ids == () for sg in got)


def test_execution_node_builds_the_request_from_the_language() -> None:
    from amslam_interaction.execution_node import ExecutionNode
    from amslam_msgs.srv import ParseTask

    calls = Recorder('answer')
    fake = SimpleNamespace(calls=calls)
    assert ExecutionNode.parse_task(fake, GOAL, STEPS) == 'answer'  # type: ignore[arg-type]
    (srv, name, request), _ = calls.calls[0]
    assert (srv, name) == (ParseTask, PARSE_TASK)
    assert (request.goal_text, list(request.instructions)) == (GOAL, STEPS)


def test_subgoals_with_their_readings() -> None:
    got = TaskSubgoalSource(Recorder(reply())).subgoals(STEPS, GOAL)
    assert [sg.type for sg in got] == ['GotoLocation', 'PickupObject', 'GotoLocation',
                                       'CleanObject', 'GotoLocation', 'PutObject']
    assert [sg.instruction for sg in got] == STEPS
    assert (got[0].target, got[0].container) == ('Knife', 'CounterTop')
    assert got[0].alternatives == (('ButterKnife', 'CounterTop'), ('Knife', 'DiningTable'))
    assert got[4].alternatives == (('Cabinet', ''),) and got[2].alternatives == ()
    assert got[5].receptacle == 'Drawer' and got[3].receptacle == 'SinkBasin'


def test_ground_truth_in_a_reply_is_not_passed_on() -> None:
    leaky = reply(subgoals=[msg(0, 'GotoLocation', 'Knife', object_ids=('Knife|1|2|3',)),
                            *reply().subgoals[1:]])
    got = TaskSubgoalSource(Recorder(leaky)).subgoals(STEPS, GOAL)
    assert got[0].object_ids == ()


def test_a_task_without_a_goal_text_is_read_from_its_instructions() -> None:
    parse = Recorder(reply())
    TaskSubgoalSource(parse).subgoals(STEPS, '  ')
    assert parse.calls[0][0][0] == ' '.join(STEPS)


def test_errors_are_clear() -> None:
    with pytest.raises(SubgoalSourceError, match='no step-by-step instructions'):
        TaskSubgoalSource(Recorder(reply())).subgoals(['', ' '], GOAL)
    with pytest.raises(SubgoalSourceError, match='could not be read: bad goal'):
        TaskSubgoalSource(Recorder(reply(success=False, message='bad goal'))).subgoals(STEPS,
                                                                                      GOAL)
    with pytest.raises(SubgoalSourceError, match='6 subgoals for 2 instructions'):
        TaskSubgoalSource(Recorder(reply())).subgoals(STEPS[:2], GOAL)
    odd = reply(subgoals=[msg(i, 'Dance') for i in range(6)])
    with pytest.raises(SubgoalSourceError, match='unknown type'):
        TaskSubgoalSource(Recorder(odd)).subgoals(STEPS, GOAL)
